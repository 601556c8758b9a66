"""Several pushes in one trial (paper IV-C: "multiple pushes sustained during the gait")."""

from __future__ import annotations

import mujoco
import numpy as np

from pushlab.campaign.config import parse_config
from pushlab.campaign.plan import make_plan
from pushlab.sim.index import ModelIndex
from pushlab.sim.push import PushSpec, apply_push, apply_pushes
from pushlab.trials.run import run_trial
from pushlab.trials.spec import TrialSpec


def test_overlapping_pushes_add_their_wrenches(model: mujoco.MjModel, settled: mujoco.MjData,
                                               ix: ModelIndex) -> None:
    a, b = PushSpec(0.0, 100.0, start_s=0.2), PushSpec(90.0, 50.0, start_s=0.3)
    mujoco.mj_forward(model, settled)
    wrench = {}
    for name, pushes in (("a", (a,)), ("b", (b,)), ("both", (a, b))):
        force = apply_pushes(pushes, model, settled, ix, 0.35, 0.001)
        wrench[name] = (force, settled.xfrc_applied[ix.thorax_body].copy())
    np.testing.assert_allclose(wrench["both"][0], wrench["a"][0] + wrench["b"][0])
    np.testing.assert_allclose(wrench["both"][1], wrench["a"][1] + wrench["b"][1])
    assert np.allclose(wrench["both"][0], [100.0, 50.0, 0.0])
    off = apply_pushes((a, b), model, settled, ix, 0.6, 0.001)
    assert not off.any() and not settled.xfrc_applied.any()
    np.testing.assert_array_equal(apply_pushes((a,), model, settled, ix, 0.25, 0.001),
                                  apply_push(a, model, settled, ix, 0.25, 0.001))


def test_a_single_push_spec_keeps_its_trial_id_fields() -> None:
    """No ``also_push`` key in a one-push spec: ids of specs from before it are kept."""
    spec = TrialSpec("stance", PushSpec(0.0, 25.0))
    assert "also_push" not in spec.to_dict()
    later = TrialSpec("stance", PushSpec(0.0, 25.0), also_push=(PushSpec(90.0, 25.0, start_s=1.0),))
    assert later.trial_id != spec.trial_id and later.end_s == 1.2 + later.settle_s


def test_the_verdict_waits_for_the_last_push() -> None:
    """The trial runs settle_s past the last push, which the body feels (the CoM moves
    along it) and the record lists."""
    second = PushSpec(90.0, 50.0, start_s=1.0)
    spec = TrialSpec("ankle", PushSpec(0.0, 25.0), settle_s=0.6, also_push=(second,))
    result = run_trial(spec)
    ep = result.episode
    assert ep.time_s[-1] >= second.end_s + 0.6 - 2 * ep.info.control_period_s
    during = (ep.time_s > second.start_s + 2e-3) & (ep.time_s < second.end_s - 2e-3)
    assert np.allclose(ep.push_force_n[during][:, 1], 50.0)
    felt_mps = ep.com_vel_mps[np.searchsorted(ep.time_s, second.end_s), 1]
    assert felt_mps > 0.25 * second.impulse_kgms / ep.info.total_mass_kg  # the ankles resist the rest
    pushes = result.record["pushes"]
    assert [p["start_s"] for p in pushes] == [0.2, 1.0] and pushes[1]["direction_deg"] == 90.0
    assert result.record["direction_deg"] == 0.0 and result.record["impulse_kgms"] == 5.0


def test_a_campaign_gives_every_trial_its_later_pushes() -> None:
    config = parse_config({"name": "t", "strategies": ["stance"],
                           "pushes": [{"directions_deg": [0, 90], "impulses_kgms": [5]}],
                           "also_push": [{"start_s": 1.0, "direction_deg": 90, "impulse_kgms": 30}]})
    specs = [t.spec for t in make_plan(config).trials]
    assert len(specs) == 2
    assert all(s.also_push == (PushSpec(90.0, 150.0, 0.2, 1.0),) for s in specs)
    assert "also_push" not in parse_config({**config.to_dict(), "also_push": []}).to_dict()
