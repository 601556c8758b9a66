"""Push trials end to end: verdicts, determinism, mirror symmetry, the push itself."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pushlab.sim.push import PushSpec
from pushlab.sim.trial import TrialSpec, run_trial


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


def test_passive_body_falls_without_a_push() -> None:
    rec = run_trial(TrialSpec("none", _push(0, 0))).record
    assert not rec["recovered"] and rec["failure_reason"] in ("pelvis_low", "non_foot_contact")


@pytest.mark.parametrize("direction_deg", [0, 45, 90, 135, 180, -135, -90, -45])
def test_huge_push_is_not_recovered_in_any_direction(direction_deg: float) -> None:
    rec = run_trial(TrialSpec("stance", _push(direction_deg, 150))).record
    assert not rec["recovered"]


def test_the_push_delivers_force_times_duration(small) -> None:
    ep = small.episode
    delivered = ep.push_force_n.sum(axis=0) * ep.info.timestep_s
    assert delivered == pytest.approx([5.0, 0.0, 0.0], abs=1e-9)
    on = np.flatnonzero(ep.push_force_n[:, 0] > 0)
    assert ep.time_s[on[0]] == pytest.approx(0.2) and ep.time_s[on[-1]] == pytest.approx(0.399)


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

    from pushlab.control.ppo import DEFAULT_POLICY_DIR, META_FILE
    from pushlab.search.controls import ControlSample, ControlTable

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
