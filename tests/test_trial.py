"""Push trials end to end: verdicts, determinism, mirror symmetry, the push itself."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from pushlab.model.builder import load
from pushlab.sim.index import ModelIndex
from pushlab.sim.push import PushSpec
from pushlab.trials.run import run_trial
from pushlab.trials.spec import TrialSpec


def _push(direction_deg: float, impulse_kgms: float, **kw) -> PushSpec:
    return PushSpec(direction_deg, impulse_kgms / 0.2, **kw)


@pytest.fixture(scope="module")
def small() -> object:
    return run_trial(TrialSpec("stance", _push(0, 5)))


def test_small_push_is_recovered_in_place(small) -> None:
    rec = small.record
    assert rec["recovered"] and rec["failure_reason"] is None
    assert rec["steps_taken"] == 0 and rec["max_foot_displacement_m"] < 0.005
    assert rec["impulse_kgms"] == pytest.approx(5.0)
    assert rec["impulse_per_mass_mps"] == pytest.approx(5.0 / rec["total_mass_kg"], abs=1e-6)


def _rolled(episode, side: int, pivot_in_foot_m: np.ndarray, axis: np.ndarray, angle_rad: float,
            shift_m: np.ndarray):
    """The episode with one foot held in its step-0 pose rolled by ``angle_rad`` about a
    line through ``pivot_in_foot_m`` along ``axis`` (both in the foot frame), then shifted
    by ``shift_m`` (world)."""
    xpos, xquat = episode.xpos.copy(), episode.xquat.copy()
    body = episode.info.foot_bodies[side]
    q0, p0 = xquat[0, body].copy(), xpos[0, body].copy()
    pivot, axis_world, turn, arm, q1 = (np.empty(n) for n in (3, 3, 4, 3, 4))
    mujoco.mju_rotVecQuat(pivot, pivot_in_foot_m, q0)
    mujoco.mju_rotVecQuat(axis_world, axis, q0)
    mujoco.mju_axisAngle2Quat(turn, axis_world, angle_rad)
    mujoco.mju_rotVecQuat(arm, -pivot, turn)
    mujoco.mju_mulQuat(q1, turn, q0)
    xpos[:, body] = p0 + pivot + arm + shift_m
    xquat[:, body] = q1
    return dataclasses.replace(episode, xpos=xpos, xquat=xquat)


def test_a_foot_rolling_onto_its_toes_or_edge_is_no_slide_but_a_shift_is(small) -> None:
    """Slides are read at the sole's centre: a 15 degree heel rise about the toe joint or
    a roll onto the inner edge moves the ankle origin 2-3 cm but the sole centre a few mm;
    a 3.1 cm shift moves both by 3.1 cm."""
    ep, ix = small.episode, ModelIndex.of(load("nominal")[0])
    centre = np.array(ix.sole_centre_m)
    toe_line = np.array([ix.sole_mtp_x_m, 0.0, centre[2]])
    inner_edge = np.array([centre[0], -ix.sole_half_width_m, centre[2]])
    for pivot, axis in ((toe_line, [0.0, 1.0, 0.0]), (inner_edge, [1.0, 0.0, 0.0])):
        rolled = _rolled(ep, 0, pivot, np.array(axis), np.radians(15), np.zeros(3))
        ankle = np.linalg.norm(rolled.foot_pos_m[0, 0, :2] - ep.foot_pos_m[0, 0, :2])
        sole = np.linalg.norm(rolled.sole_pos_m[0, 0, :2] - ep.sole_pos_m[0, 0, :2])
        assert ankle > 0.015 and sole < 0.006, (ankle, sole)
    shift = np.array([0.031, 0.0, 0.0])
    moved = _rolled(ep, 0, centre, np.array([0.0, 0.0, 1.0]), 0.0, shift)
    assert moved.sole_pos_m[-1, 0] - ep.sole_pos_m[0, 0] == pytest.approx(shift, abs=1e-9)


def test_passive_body_falls_without_a_push() -> None:
    rec = run_trial(TrialSpec("none", _push(0, 0))).record
    assert not rec["recovered"] and rec["failure_reason"] in ("pelvis_low", "non_foot_contact")


@pytest.mark.parametrize("direction_deg", [0, 45, 90, 135, 180, -135, -90, -45])
def test_huge_push_is_not_recovered_in_any_direction(direction_deg: float) -> None:
    rec = run_trial(TrialSpec("stance", _push(direction_deg, 150))).record
    assert not rec["recovered"]


def test_the_push_delivers_force_times_duration(small) -> None:
    """Every physics step counted (the Episode samples each control period, the push acts
    on every step); the samples see the force from its start to its last period."""
    ep = small.episode
    assert ep.push_impulse_kgms == pytest.approx(5.0, abs=1e-9)
    assert small.record["delivered_impulse_kgms"] == pytest.approx(5.0, abs=1e-9)
    pushed = (ep.time_s > 0.2 - 1e-9) & (ep.time_s < 0.4 - 1e-9)
    assert pushed.any() and np.array_equal(ep.push_force_n[:, 0] > 0, pushed)


def test_com_velocity_at_push_end_is_close_to_impulse_over_mass(small) -> None:
    """Friction and the stance torques act during the push, so only roughly ΔP / M."""
    vx, vy = small.record["com_vel_at_push_end_mps"]
    assert vx == pytest.approx(5.0 / 75.0, rel=0.3) and abs(vy) < 1e-6


def test_same_spec_same_bits(small) -> None:
    again = run_trial(small.spec)
    assert again.record == small.record
    for field in ("qpos", "qvel", "ctrl", "contact_force_n"):
        assert np.array_equal(getattr(again.episode, field), getattr(small.episode, field))


def test_trial_id_is_a_hash_of_the_spec(small) -> None:
    assert small.spec.trial_id == TrialSpec("stance", _push(0, 5)).trial_id
    other = dataclasses.replace(small.spec, seed=1)
    assert other.trial_id != small.spec.trial_id


def test_trial_id_follows_the_contents_of_the_files_a_strategy_reads(tmp_path) -> None:
    """A journal must not reuse a trial whose control table or policy has changed."""
    import shutil

    from pushlab.control.mlp_policy import META_FILE
    from pushlab.control.ppo import DEFAULT_POLICY_DIR
    from pushlab.control.tables import ControlSample, ControlTable

    path = tmp_path / "table.json"

    def table_id(controls: tuple[float, float]) -> str:
        sample = ControlSample(0.0, 30.0, (0.4, 0.0), controls, 0.2, 3)
        ControlTable("single-step", "nominal", [sample]).save(path)
        return TrialSpec("single-step", _push(0, 150), options={"table": str(path)}).trial_id

    first = table_id((0.35, 0.3))
    assert table_id((0.35, 0.3)) == first
    assert table_id((0.4, 0.3)) != first
    policy = shutil.copytree(DEFAULT_POLICY_DIR, tmp_path / "ppo")
    spec = TrialSpec("ppo", _push(0, 150), options={"policy": str(policy)})
    before = spec.trial_id
    (policy / META_FILE).write_text((policy / META_FILE).read_text() + "\n")
    assert spec.trial_id != before


@pytest.mark.parametrize("direction_deg", [45, 90, 135])
def test_mirrored_pushes_give_mirrored_com_paths(direction_deg: float) -> None:
    a = run_trial(TrialSpec("stance", _push(direction_deg, 8)))
    b = run_trial(TrialSpec("stance", _push(-direction_deg, 8)))
    assert a.record["recovered"] == b.record["recovered"]
    n = min(a.episode.n_steps, b.episode.n_steps)
    ca, cb = a.episode.com_m[:n], b.episode.com_m[:n]
    assert cb[:, 0] == pytest.approx(ca[:, 0], abs=1e-4)
    assert cb[:, 1] == pytest.approx(-ca[:, 1], abs=1e-4)
    assert np.abs(ca[:, 1]).max() > 1e-3


@pytest.mark.parametrize("variant", ["limb-mass-95", "limb-mass-90", "shank-106"])
def test_every_model_variant_settles_and_recovers_a_small_push(variant: str) -> None:
    record = run_trial(TrialSpec("stance", PushSpec(0.0, 25.0, 0.2), variant=variant)).record
    assert record["recovered"] and record["model_variant"] == variant
