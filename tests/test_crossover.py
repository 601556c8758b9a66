"""The crossover step (control/crossover_step.py): a sideways push beyond the single and
double steps' reach is caught by the far foot crossing in front of the stance foot and
landing beyond it, and a mirrored push gives mirrored feet."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from pushlab.model import names as N
from pushlab.model.builder import load
from pushlab.sim.push import PushSpec
from pushlab.sim.trial import TrialSpec, run_trial

SIDEWAYS_KGMS = 52.0
"""Beyond the mixed controller's sideways max without the crossover (46.25 kg m/s) and
the single step's (43.75)."""


def _crossing(direction_deg: float):
    result = run_trial(TrialSpec("crossover", PushSpec(direction_deg, SIDEWAYS_KGMS / 0.2, 0.2)))
    return result.record, result.episode


@pytest.fixture(scope="module")
def rightward():
    return _crossing(-90.0)


def test_the_far_foot_crosses_without_touching_the_stance_leg_and_lands_beyond_it(rightward) -> None:
    """Pushed to the right the left foot steps. From reaction start to its landing no left
    leg segment touches a right one (the paper's open issue, VII); it lands wholly outside
    the right foot (the soles' widths apart) and outward of the capture point at its
    landing, and the body stops."""
    record, episode = rightward
    assert record["recovered"], record["failure_reason"]
    crossing = record["touchdowns"][-1]
    assert crossing["side"] == "left"
    reaction = next(t for t, name, _ in episode.events if name == "reaction_start")
    start, landed = np.searchsorted(episode.time_s, [reaction, crossing["time_s"]])
    assert _leg_contacts(episode.qpos[start:landed]) == set()
    right = N.SIDES.index("right")
    assert crossing["position_m"][1] < episode.foot_pos_m[landed, right, 1] - 0.1
    assert crossing["position_m"][1] < episode.capture_point_m()[landed, 1]


def _leg_contacts(qpos: np.ndarray) -> set[tuple[str, str]]:
    """Pairs of bodies, one of each leg, in contact in any of the configurations."""
    model, _ = load("nominal")
    data = mujoco.MjData(model)
    legs = {side: {model.body(N.side_name(side, part)).id for part in ("thigh", "shank", "foot", "toes")}
            for side in N.SIDES}
    found = set()
    for q in qpos:
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        for c in data.contact[:data.ncon]:
            a, b = model.geom_bodyid[c.geom1], model.geom_bodyid[c.geom2]
            if (a in legs["left"] and b in legs["right"]) or (a in legs["right"] and b in legs["left"]):
                found.add((model.body(a).name, model.body(b).name))
    return found


def test_a_mirrored_push_crosses_the_mirrored_way(rightward) -> None:
    record, _ = rightward
    mirror, _ = _crossing(90.0)
    assert mirror["recovered"], mirror["failure_reason"]
    assert len(mirror["touchdowns"]) == len(record["touchdowns"])
    for ours, theirs in zip(record["touchdowns"], mirror["touchdowns"], strict=True):
        assert ours["side"] != theirs["side"]
        assert ours["position_m"][0] == pytest.approx(theirs["position_m"][0], abs=0.02)
        assert ours["position_m"][1] == pytest.approx(-theirs["position_m"][1], abs=0.02)


def test_the_shipped_domains_give_the_sideways_push_to_the_crossover(rightward) -> None:
    """Beyond the double step's hull sideways the mixed controller picks the crossover, and
    from then on is the crossover bit for bit."""
    record, episode = rightward
    mixed = run_trial(TrialSpec("mixed", PushSpec(-90.0, SIDEWAYS_KGMS / 0.2, 0.2)))
    picks = [e[2]["strategy"] for e in mixed.episode.events if e[1] == "strategy_pick"]
    assert picks == ["crossover"]
    assert mixed.record["recovered"] == record["recovered"]
    assert np.array_equal(mixed.episode.qpos, episode.qpos)
