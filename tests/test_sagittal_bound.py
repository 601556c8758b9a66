"""The sagittal optimal-control bound: its body, its dynamics and the bound's ordering."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from pushlab.search import sagittal_bound
from pushlab.search.limits import stance_support
from pushlab.search.sagittal_bound import (
    com_velocity,
    dynamics,
    holding_torques_nm,
    in_place_bound,
    sagittal_body,
    solve_nested,
    stance_torques,
)
from pushlab.sim.push import PushSpec
from pushlab.trials.run import run_trial
from pushlab.trials.spec import TrialSpec

NODES = 60
"""A coarse mesh (50 ms) keeps a solve to a few seconds; README numbers use 150 (20 ms)."""


@pytest.fixture(scope="module")
def body():
    return sagittal_body()


@pytest.fixture(scope="module")
def model(body):
    return dynamics(body)


def test_the_chain_carries_the_whole_body_and_its_com(body) -> None:
    com, _ = stance_support()
    assert body.total_mass_kg == pytest.approx(75.0, abs=1e-9)
    chain_x = (body.mass_kg @ body.com_m[:, 0] + body.feet_mass_kg * body.feet_com_x_m) / body.total_mass_kg
    assert chain_x == pytest.approx(com[0], abs=1e-9)


def test_holding_torques_put_the_cop_under_the_com(body, model) -> None:
    """Static equilibrium: with the torques that cancel every acceleration the floor carries
    the weight, with no horizontal force, at the CoM's projection."""
    theta = np.array([0.05, -0.02, 0.1, 0.2])
    zero = np.zeros(4)
    hold = holding_torques_nm(model, theta)
    accel, fx, fz, moment, com_x, _, _ = (np.array(v).ravel() for v in model(theta, zero, hold, 0.0))
    assert np.abs(accel).max() < 1e-9
    assert float(fx[0]) == pytest.approx(0.0, abs=1e-9)
    assert float(fz[0]) == pytest.approx(body.total_mass_kg * body.gravity_mps2, rel=1e-12)
    assert -float(moment[0]) / float(fz[0]) == pytest.approx(float(com_x[0]), abs=1e-12)


def _rk4(rate, x: np.ndarray, dt: float, steps: int) -> list[np.ndarray]:
    """Classic Runge-Kutta from ``x``: the states after each of ``steps`` steps of ``dt``."""
    out = []
    for _ in range(steps):
        k1 = rate(x)
        k2 = rate(x + 0.5 * dt * k1)
        k3 = rate(x + 0.5 * dt * k2)
        k4 = rate(x + dt * k3)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(x)
    return out


def test_free_motion_conserves_energy(model) -> None:
    """Unactuated and unpushed, the chain's Lagrange equations keep its energy (RK4, 1 ms)."""
    state = np.array([0.05, -0.1, 0.15, -0.05, 0.0, 0.0, 0.0, 0.0])
    zero = np.zeros(4)

    def rate(x: np.ndarray) -> np.ndarray:
        return np.concatenate([x[4:], np.array(model(x[:4], x[4:], zero, 0.0)[0]).ravel()])

    states = [state, *_rk4(rate, state, 1e-3, 300)]
    energy = [float(model(x[:4], x[4:], zero, 0.0)[6]) for x in states]
    assert np.abs(states[-1][4:]).max() > 0.5   # it did fall
    assert np.ptp(energy) < 1e-6 * abs(energy[0])


def _stance_push_end(body, model, impulse_kgms: float, duration_s: float = 0.2) -> tuple[float, float]:
    """RK4 (1 ms) of the chain under the stance controller and a forward chest push: the
    CoM velocity [m/s] and the CoP ahead of the ankles [m] when the push ends."""
    stance = stance_torques(body, model)
    force = impulse_kgms / duration_s
    dt = 1e-3

    def rate(x: np.ndarray) -> np.ndarray:
        tau = np.array(stance(x[:4], x[4:])).ravel()
        return np.concatenate([x[4:], np.array(model(x[:4], x[4:], tau, force)[0]).ravel()])

    x = _rk4(rate, np.zeros(8), dt, round(duration_s / dt))[-1]
    com_vel = float(com_velocity(model)(x[:4], x[4:]))
    out = model(x[:4], x[4:], np.array(stance(x[:4], x[4:])).ravel(), force)
    return com_vel, -float(out[3]) / float(out[2]) - body.joint_m[0][0]


def test_the_stance_model_holds_the_pose_and_resists_a_lean(body, model) -> None:
    hold = holding_torques_nm(model)
    stance = stance_torques(body, model)
    assert np.array(stance(np.zeros(4), np.zeros(4))).ravel() == pytest.approx(hold, abs=1e-9)
    leaning = np.array(stance(np.full(4, 0.05), np.zeros(4))).ravel()
    assert leaning[0] < hold[0]                                  # the ankle pushes back


def test_the_push_phase_moves_the_com_as_the_3d_stance_does(body, model) -> None:
    """The stance controller's response to the push is what the bound starts from: its CoM
    velocity at push end must be the 3-D model's (a rigid pinned body gives 1.23 ΔP/M)."""
    impulse = 20.0
    trial = run_trial(TrialSpec("stance", PushSpec(direction_deg=0.0, force_n=impulse / 0.2)))
    measured = trial.record["com_vel_at_push_end_mps"][0]
    com_vel, cop_m = _stance_push_end(body, model, impulse)
    assert com_vel == pytest.approx(measured, rel=0.02)
    assert 0.0 < cop_m < body.toe_x_m - body.joint_m[0][0]      # the ankles resist on the sole


@pytest.fixture(scope="module")
def bounds() -> dict:
    nested = solve_nested([(0.0, "ankle", None), (0.0, "ankle+hip", 45.0), (0.0, "ankle+hip", None),
                           (180.0, "ankle", None)], nodes=NODES)
    out = {(r["direction_deg"], r["joints"], "latency", r["hip_flex_max_deg"]): r for r in nested}
    out[0.0, "ankle", "instant", 120.0] = in_place_bound(0.0, "ankle", nodes=NODES, reaction="instant")
    return out


def test_more_freedom_recovers_more(bounds) -> None:
    impulse = {k: r["max_impulse_kgms"] for k, r in bounds.items()}
    ankle = impulse[0.0, "ankle", "latency", 120.0]
    assert 0.0 < impulse[180.0, "ankle", "latency", 120.0] < ankle
    assert ankle < impulse[0.0, "ankle+hip", "latency", 45.0] < impulse[0.0, "ankle+hip", "latency", 120.0]
    assert ankle < impulse[0.0, "ankle", "instant", 120.0]
    hip_peak = bounds[0.0, "ankle+hip", "latency", 45.0]["peak_flexion_deg"]["hip"]
    assert hip_peak == pytest.approx(45.0, abs=0.5)
    assert bounds[0.0, "ankle", "latency", 120.0]["peak_flexion_deg"]["hip"] < 10.0


def test_nested_solves_never_fall_below_a_narrower_case(monkeypatch) -> None:
    """A wider case whose cold solve ends in a worse local optimum is solved again from the
    narrower motion; if that ends lower too, the narrower motion is its result."""
    cold = {("ankle", None): 25.0, ("ankle+hip", 30.0): 28.0, ("ankle+hip", None): 27.0,
            ("all", None): 20.0}
    warm = {("ankle+hip", None): 31.0, ("all", None): 30.0}
    calls = []

    def fake(direction, joints, *, hip_flex_max_deg, warm_start, **_):
        calls.append((joints, hip_flex_max_deg, warm_start is not None))
        table = cold if warm_start is None else warm
        peak = 5.0 if joints == "ankle" else (hip_flex_max_deg or 120.0)
        return {"direction_deg": direction, "joints": joints, "hip_flex_max_deg": hip_flex_max_deg or 120.0,
                "max_impulse_kgms": table[joints, hip_flex_max_deg], "peak_flexion_deg": {"hip": peak}}

    monkeypatch.setattr(sagittal_bound, "in_place_bound", fake)
    out = list(solve_nested([(0.0, "ankle", None), (0.0, "ankle+hip", 30.0), (0.0, "ankle+hip", None),
                             (0.0, "all", None)]))
    assert [r["max_impulse_kgms"] for r in out] == [25.0, 28.0, 31.0, 31.0]
    started = {"joints": "ankle+hip", "hip_flex_max_deg": 30.0}
    assert [r["warm_start"] for r in out[:3]] == [None, None, started]
    assert out[3]["motion_of"] == {"joints": "ankle+hip", "hip_flex_max_deg": 120.0}
    assert out[3]["joints"] == "all" and out[3]["warm_start"] is None
    assert calls.count(("ankle", None, True)) == 0     # nothing narrower to start from


def test_the_ankle_strategy_meets_its_bound_from_below(bounds) -> None:
    """The 3-D ankle strategy falls just above the ankle-only bound and recovers just below
    it: the bound bounds, and IPOPT's optimum is not far below the physical one."""
    bound = bounds[0.0, "ankle", "latency", 120.0]["max_impulse_kgms"]

    def recovered(impulse: float) -> bool:
        push = PushSpec(direction_deg=0.0, force_n=impulse / 0.2)
        return run_trial(TrialSpec("ankle", push)).outcome.recovered

    assert not recovered(1.05 * bound)
    assert recovered(0.95 * bound)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"direction_deg": 90.0}, "direction 0 or 180"),
    ({"joints": "knee"}, "joints must be one of"),
    ({"duration_s": 0.205}, "whole intervals"),
    ({"reaction": "late"}, "reaction must be one of"),
    ({"hip_flex_max_deg": 130.0}, "hip_flex_max_deg must lie in"),
])
def test_bad_arguments_are_refused(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        in_place_bound(**kwargs)


@pytest.mark.parametrize(("args", "named"), [
    (["--reaction", "late"], "late"),
    (["--hip-max-deg", "150"], "150"),
    (["--joints", "knee"], "knee"),
    (["--joints", ","], "--joints"),
    (["--directions", "90"], "90"),
    (["--nodes", "40"], "40"),
])
def test_the_cli_refuses_bad_input_naming_it(args: list[str], named: str) -> None:
    out = subprocess.run([sys.executable, "-m", "pushlab", "sagittal-bound", *args], capture_output=True,
                         text=True, env={**os.environ, "MUJOCO_GL": "egl"}, timeout=120)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and named in lines[0] and out.stdout == ""
