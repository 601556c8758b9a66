"""In-place strategies (paper III): what they add, when the hip switches phase, and that an
in-place success keeps the feet where they were (checked from the MCAP log)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

from pushlab.control import hip as H
from pushlab.log.mcap_log import read_mcap, write_mcap
from pushlab.model.names import JOINT_NAMES
from pushlab.sim.push import PushSpec
from pushlab.sim.state import SimState
from pushlab.trials.run import run_trial, stance_pose
from pushlab.trials.spec import TrialSpec


def _push(direction_deg: float, impulse_kgms: float) -> PushSpec:
    return PushSpec(direction_deg, impulse_kgms / 0.2)


@dataclass
class _Index:
    kp: np.ndarray = field(default_factory=lambda: np.full(30, 100.0))
    total_mass_kg: float = 75.0

    def joint_index(self, name: str) -> int:
        from pushlab.model.names import JOINT_NAMES

        return JOINT_NAMES.index(name)


@dataclass
class _State:
    """Just what the hip strategy's phase logic reads."""

    com_vel: np.ndarray
    time_s: float = 0.0
    com: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    ix: _Index = field(default_factory=_Index)


def test_hip_yields_until_the_com_velocity_turns_then_regains_over_beta1() -> None:
    hip = H.HipStrategy(stance_pose("nominal"))
    state = _State(com_vel=np.array([0.4, 0.0, 0.0]))
    hip.reset(state)
    hip.activate(state)
    flex, waist = hip._hip_flex, hip._waist_flex
    assert hip.phase == "yield"
    for t, v in ((0.1, 0.3), (0.2, 0.05)):
        state.time_s, state.com_vel = t, np.array([v, 0.02, 0.0])
        scale = hip.kp_scale(state)
        assert scale[flex] == pytest.approx(H.HIP_YIELD_KP_FRACTION)
        assert scale[waist] == pytest.approx(H.WAIST_YIELD_KP_FRACTION)
    state.time_s, state.com_vel = 0.3, np.array([-0.001, 0.02, 0.0])
    scale = hip.kp_scale(state)
    assert hip.phase == "recovery" and scale[flex] == pytest.approx(H.HIP_YIELD_KP_FRACTION)
    assert [e[0] for e in hip.events()] == ["hip_mode", "phase_switch"]
    for dt, expected in ((H.HIP_REGAIN_S / 2, 0.6), (H.HIP_REGAIN_S, 1.0), (3 * H.HIP_REGAIN_S, 1.0)):
        state.time_s = 0.3 + dt
        assert hip.kp_scale(state)[flex] == pytest.approx(expected)
    others = np.delete(np.arange(30), flex)
    assert np.all(hip.kp_scale(state)[others] == 1.0)


@pytest.mark.parametrize("heading_deg, share", [
    (0.0, H.WAIST_SYNERGY), (H.WAIST_CONE_DEG / 2, H.WAIST_SYNERGY / 2),
    (-H.WAIST_CONE_DEG / 2, H.WAIST_SYNERGY / 2), (-H.WAIST_CONE_DEG, 0.0), (40.0, 0.0)])
def test_the_waist_joins_the_synergy_straight_ahead_and_fades_out_towards_the_diagonal(
        heading_deg: float, share: float) -> None:
    hip = H.HipStrategy(stance_pose("nominal"))
    a = np.radians(heading_deg)
    state = _State(com_vel=0.4 * np.array([np.cos(a), np.sin(a), 0.0]))
    hip.reset(state)
    hip.activate(state)
    assert hip.phase == "yield" and hip.waist_share == pytest.approx(share, abs=1e-12)


def test_the_synergy_acts_only_against_the_initial_com_velocity(model, settled, ix) -> None:
    """III-B's synergy is for forward motion: with the Eq. 1 force along ṗ_0 (the CoM
    swinging back in recovery) it is zero; against ṗ_0 it flexes both hips, and while
    yielding the waist carries their sum times the waist share."""
    state = SimState(model, settled, ix)
    hip = H.HipStrategy(stance_pose("nominal"))
    hip.reset(state)
    hip.activate(state)
    hip._phase, hip.v0, hip.waist_share = "yield", np.array([0.4, 0.0]), H.WAIST_SYNERGY
    share = np.array([0.5, 0.5])
    assert not hip._synergy(state, np.array([50.0, 0.0]), share).any()
    tau = hip._synergy(state, np.array([-50.0, 0.0]), share)
    hips = tau[hip._hip_flex]
    assert np.all(hips > 0) and hips == pytest.approx(hips[::-1], rel=0.05)
    assert tau[hip._waist_flex] == pytest.approx(H.WAIST_SYNERGY * hips.sum())
    assert np.count_nonzero(tau) == 3
    hip._phase = "recovery"
    assert hip._synergy(state, np.array([-50.0, 0.0]), share)[hip._waist_flex] == 0.0


def test_the_hip_strategy_recovers_a_forward_push_the_ankle_strategy_does_not() -> None:
    """29 kg m/s forward: 1.13x the ankle strategy's max (25.6), 0.92x the hip's (31.6)."""
    push = _push(0, 29)
    assert not run_trial(TrialSpec("ankle", push)).record["recovered"]
    hip = run_trial(TrialSpec("hip", push))
    assert hip.record["recovered"], hip.record["failure_reason"]
    assert hip.record["steps_taken"] == 0
    waist = hip.episode.qpos[:, 7 + JOINT_NAMES.index("waist_flex")]
    assert waist.max() - waist[0] > np.radians(30)


def test_mirrored_diagonal_pushes_bend_the_waist_alike_and_mirror_the_com_path() -> None:
    """±15°, 30 kg m/s: inside the waist's cone, where its share depends on |heading|."""
    a, b = (run_trial(TrialSpec("hip", _push(d, 30))) for d in (15, -15))
    assert a.record["recovered"] and b.record["recovered"]
    n = min(a.episode.n_steps, b.episode.n_steps)
    ca, cb = a.episode.com_m[:n], b.episode.com_m[:n]
    assert cb[:, 0] == pytest.approx(ca[:, 0], abs=1e-3)
    assert cb[:, 1] == pytest.approx(-ca[:, 1], abs=1e-3)
    waist = 7 + JOINT_NAMES.index("waist_flex")
    assert b.episode.qpos[:n, waist] == pytest.approx(a.episode.qpos[:n, waist], abs=1e-2)
    assert a.episode.qpos[:n, waist].max() > np.radians(20)


def test_hip_falls_back_to_the_ankle_strategy_for_other_than_forward_pushes() -> None:
    hip = H.HipStrategy(stance_pose("nominal"))
    state = _State(com_vel=np.array([-0.3, 0.1, 0.0]))
    hip.reset(state)
    hip.activate(state)
    assert hip.phase == "ankle" and hip.kp_scale(state) is None
    hip_run = run_trial(TrialSpec("hip", _push(180, 8)))
    ankle_run = run_trial(TrialSpec("ankle", _push(180, 8)))
    assert np.array_equal(hip_run.episode.qpos, ankle_run.episode.qpos)


def test_the_ankle_strategy_recovers_what_the_stance_pd_does_not() -> None:
    stance = run_trial(TrialSpec("stance", _push(0, 19))).record
    ankle = run_trial(TrialSpec("ankle", _push(0, 19))).record
    assert not stance["recovered"]
    assert ankle["recovered"], ankle["failure_reason"]


def test_a_sideways_push_leaves_both_feet_loaded_in_place() -> None:
    """30 kg m/s to the right: before the feet were held, the left foot lifted from 21.8."""
    push = _push(-90, 30)
    result = run_trial(TrialSpec("ankle", push))
    assert result.record["recovered"], result.record["failure_reason"]
    e = result.episode
    side = e.info.foot_side_of_geom(e.contact_geom)
    steps = np.flatnonzero((e.time_s >= push.start_s) & (e.time_s <= push.end_s + 0.5))
    left_load = np.bincount(e.contact_step[side == 0], e.contact_force_n[side == 0],
                            minlength=e.n_steps)[steps]
    assert left_load.min() > 0.0


def test_in_place_success_never_moves_a_foot_per_the_log(tmp_path) -> None:
    result = run_trial(TrialSpec("ankle", _push(0, 14)))
    assert result.record["recovered"]
    log = read_mcap(write_mcap(tmp_path / "ankle.mcap", result))
    states = log.messages["/pushlab/state"]
    for side in ("left", "right"):
        pos = np.array([s["feet"][side]["sole_m"] for s in states])
        assert np.linalg.norm(pos[:, :2] - pos[0, :2], axis=1).max() < 0.03
        touching = [any(c["geom"].startswith(side) for c in s["contacts"]) for s in states]
        assert all(touching)
