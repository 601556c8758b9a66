"""LIPM capturability bound with 0 steps: formula, integration, and this model's geometry."""

from __future__ import annotations

import itertools
import math

import mujoco
import numpy as np
import pytest

from pushlab.model.builder import load
from pushlab.search.limits import (
    capture_extent_m,
    edge_distance_m,
    instant_impulse_kgms,
    limits,
    lipm_bound,
    stance_support,
    zero_step_impulse_kgms,
)
from pushlab.sim.index import ModelIndex
from pushlab.sim.queries import sole_corners_m
from pushlab.trials.run import settled_state

G = 9.81
MASS_KG = 70.0


def _dcm_euler_m(impulse_kgms: float, omega: float, edge_m: float, duration_s: float,
                 latency_s: float, dt_s: float = 1e-5) -> float:
    """ξ = x + ẋ/ω at max(push end, reaction start), by semi-implicit Euler of the LIPM."""
    accel = impulse_kgms / (MASS_KG * duration_s)
    x = v = 0.0
    for k in range(round(max(duration_s, latency_s) / dt_s)):
        t = (k + 0.5) * dt_s
        cop = edge_m if t >= latency_s else 0.0
        v += (omega**2 * (x - cop) + (accel if t < duration_s else 0.0)) * dt_s
        x += v * dt_s
    return x + v / omega


def test_edge_distance_of_a_synthetic_polygon() -> None:
    square = np.array([[-1.0, -0.5], [2.0, -0.5], [2.0, 0.5], [-1.0, 0.5]])
    origin = np.zeros(2)
    assert edge_distance_m(square, origin, 0.0) == pytest.approx(2.0)
    assert edge_distance_m(square, origin, 180.0) == pytest.approx(1.0)
    assert edge_distance_m(square, origin, -90.0) == pytest.approx(0.5)
    assert edge_distance_m(square, origin, 45.0) == pytest.approx(0.5 * math.sqrt(2.0))
    with pytest.raises(ValueError, match="outside"):
        edge_distance_m(square, np.array([3.0, 0.0]), 0.0)


def test_bounds_scale_with_edge_and_omega() -> None:
    omega = math.sqrt(G / 1.0)
    base = instant_impulse_kgms(MASS_KG, omega, 0.1)
    assert base == pytest.approx(MASS_KG * omega * 0.1)
    assert instant_impulse_kgms(MASS_KG, omega, 0.2) == pytest.approx(2.0 * base)
    assert instant_impulse_kgms(MASS_KG, math.sqrt(G / 0.25), 0.1) == pytest.approx(2.0 * base)
    slow = zero_step_impulse_kgms(MASS_KG, omega, 0.1, 0.2, 0.2)
    assert zero_step_impulse_kgms(MASS_KG, omega, 0.2, 0.2, 0.2) == pytest.approx(2.0 * slow)
    for latency_s in (0.2, 0.35):  # closed form for a reaction after the push
        wT = omega * 0.2
        expect = (MASS_KG * 0.2 * omega**2 * 0.1
                  / ((math.exp(wT) - 1.0) * math.exp(omega * (latency_s - 0.2))))
        assert zero_step_impulse_kgms(MASS_KG, omega, 0.1, 0.2, latency_s) == pytest.approx(
            expect)
    assert zero_step_impulse_kgms(MASS_KG, omega, 0.1, 1e-7, 0.0) == pytest.approx(base,
                                                                                 rel=1e-5)


@pytest.mark.parametrize("latency_s", [0.0, 0.1, 0.2, 0.3])
def test_bound_puts_the_capture_point_on_the_edge(latency_s: float) -> None:
    omega, edge_m, duration_s = math.sqrt(G / 0.95), 0.15, 0.2
    impulse = zero_step_impulse_kgms(MASS_KG, omega, edge_m, duration_s, latency_s)
    xi = _dcm_euler_m(impulse, omega, edge_m, duration_s, latency_s)
    assert xi == pytest.approx(edge_m, rel=1e-3)


@pytest.fixture(scope="module")
def bounds() -> dict[float, dict]:
    return {b["direction_deg"]: b for b in limits([0.0, 45.0, -45.0, -90.0, -135.0, 180.0])}


def test_model_bound_fields(bounds: dict[float, dict]) -> None:
    com, _ = stance_support()
    ix = ModelIndex.of(load("nominal")[0])
    for b in bounds.values():
        assert b["steps"] == 0 and b["latency_s"] == b["duration_s"] == 0.2
        assert b["com_height_m"] == pytest.approx(com[2])
        assert b["omega_radps"] == pytest.approx(math.sqrt(ix.gravity_mps2 / com[2]))
        assert b["max_impulse_per_mass_mps"] == pytest.approx(
            b["max_impulse_kgms"] / ix.total_mass_kg)
        assert b["instant_impulse_kgms"] == pytest.approx(
            ix.total_mass_kg * b["omega_radps"] * b["edge_distance_m"])


def test_latency_aware_bound_is_below_instant(bounds: dict[float, dict]) -> None:
    for b in bounds.values():
        assert 0.0 < b["max_impulse_kgms"] < b["instant_impulse_kgms"]
    assert lipm_bound(0.0, latency_s=0.1)["max_impulse_kgms"] > bounds[0.0]["max_impulse_kgms"]


def test_forward_bound_exceeds_backward(bounds: dict[float, dict]) -> None:
    assert bounds[0.0]["max_impulse_kgms"] > bounds[180.0]["max_impulse_kgms"]
    assert bounds[0.0]["edge_distance_m"] > bounds[180.0]["edge_distance_m"]


def test_lateral_bound_uses_outer_edge_of_right_foot(bounds: dict[float, dict]) -> None:
    model, _ = load("nominal")
    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, settled_state("nominal")[0],
                       mujoco.mjtState.mjSTATE_INTEGRATION)
    mujoco.mj_forward(model, data)
    right = sole_corners_m(model, data, ModelIndex.of(model).foot_geoms[1])
    com, _ = stance_support()
    reach_y = com[1] - bounds[-90.0]["edge_distance_m"]
    assert reach_y == pytest.approx(right[:, 1].min(), abs=1e-3)
    assert reach_y < right[:, 1].mean()  # the outer side, beyond the foot's midline


def test_mirrored_directions_give_equal_bounds(bounds: dict[float, dict]) -> None:
    for key in ("edge_distance_m", "max_impulse_kgms", "instant_impulse_kgms"):
        assert bounds[45.0][key] == pytest.approx(bounds[-45.0][key], abs=1e-6)


def test_each_step_extends_the_bound_toward_the_n_step_limit() -> None:
    values = [lipm_bound(0.0, steps=s)["max_impulse_kgms"] for s in (0, 1, 2, 3, 8)]
    limit = lipm_bound(0.0, steps=None)["max_impulse_kgms"]
    assert all(a < b for a, b in itertools.pairwise(values))
    assert values[-1] < limit
    assert values[-1] == pytest.approx(limit, rel=1e-3)


def test_one_step_capture_region_by_hand() -> None:
    """d_1 = e + L exp(-w T): after the swing the capture point is e + (xi - e) e^{wT} and
    must be within e of the new foot, L further on."""
    e, L, w, T = 0.1, 0.7, 3.2, 0.3
    xi = capture_extent_m(e, L, w, T, 1)
    assert e + (xi - e) * math.exp(w * T) == pytest.approx(L + e)
    assert capture_extent_m(e, L, w, T, 0) == e
    assert capture_extent_m(e, 0.0, w, T, None) == pytest.approx(e)


def test_negative_steps_are_rejected() -> None:
    with pytest.raises(ValueError, match="steps"):
        lipm_bound(0.0, steps=-1)
