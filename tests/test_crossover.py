"""The crossover step (control/crossover_step.py): a sideways push beyond the single and
double steps' reach is caught by the far foot crossing in front of the stance foot and
landing beyond it, a larger one also by the trailing foot uncrossing behind it, and a
mirrored push gives mirrored feet."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from pushlab.model import names as N
from pushlab.model.builder import load
from pushlab.sim.push import PushSpec
from pushlab.trials.run import run_trial
from pushlab.trials.spec import TrialSpec

SIDEWAYS_KGMS = 52.0
"""Beyond the mixed controller's sideways max without the crossover (46.25 kg m/s) and
the single step's (43.75)."""
UNCROSSING_KGMS = 64.0
"""Beyond the crossed stance's reach without the uncrossing catch (58 kg m/s; from 58 the
catch is taken, and up to 62 it lands within 0.08 m of the crossing foot or inside it)."""
GRAZE_S = 0.02
"""Longest foot-on-foot contact of the swing that counts as a graze (measured 10-12 ms at
52-64 kg m/s, none at 44 and 48), not a collision that stops the foot."""


def _crossing(direction_deg: float):
    result = run_trial(TrialSpec("crossover", PushSpec(direction_deg, SIDEWAYS_KGMS / 0.2, 0.2)))
    return result.record, result.episode


@pytest.fixture(scope="module")
def rightward():
    return _crossing(-90.0)


def test_the_far_foot_crosses_without_running_into_the_stance_leg_and_lands_beyond_it(rightward) -> None:
    """Pushed to the right the left foot steps. From reaction start to its landing no thigh
    or shank of one leg touches the other leg (the paper's open issue, VII), and the feet
    at most graze (less than GRAZE_S: the swinging sole passes 5 cm over the stance
    forefoot, which the raised arm leaves less pivoted on its heel); it lands wholly outside
    the right foot (the soles' widths apart) and outward of the capture point at its
    landing, and the body stops without the uncrossing catch."""
    record, episode = rightward
    assert record["recovered"], record["failure_reason"]
    assert "catch" not in [name for _, name, _ in episode.events]
    crossing = record["touchdowns"][-1]
    assert crossing["side"] == "left"
    reaction = next(t for t, name, _ in episode.events if name == "reaction_start")
    start, landed = np.searchsorted(episode.time_s, [reaction, crossing["time_s"]])
    contacts = _leg_contacts(episode.qpos[start:landed], episode.time_s[start:landed + 1])
    feet = {"left_foot", "left_toes", "right_foot", "right_toes"}
    assert {pair for pair in contacts if not set(pair) <= feet} == set()
    assert all(seconds < GRAZE_S for seconds in contacts.values()), contacts
    right = N.SIDES.index("right")
    assert crossing["position_m"][1] < episode.foot_pos_m[landed, right, 1] - 0.1
    assert crossing["position_m"][1] < episode.capture_point_m()[landed, 1]


def _leg_contacts(qpos: np.ndarray, time_s: np.ndarray) -> dict[tuple[str, str], float]:
    """Pairs of bodies, one of each leg, in contact, with how long they touch [s] (a
    sample's configuration lasts until the next sample's ``time_s``)."""
    model, _ = load("nominal")
    data = mujoco.MjData(model)
    legs = {side: {model.body(N.side_name(side, part)).id for part in ("thigh", "shank", "foot", "toes")}
            for side in N.SIDES}
    found: dict[tuple[str, str], float] = {}
    for q, span_s in zip(qpos, np.diff(time_s), strict=True):
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        touching = set()
        for c in data.contact[:data.ncon]:
            a, b = model.geom_bodyid[c.geom1], model.geom_bodyid[c.geom2]
            if (a in legs["left"] and b in legs["right"]) or (a in legs["right"] and b in legs["left"]):
                touching.add((model.body(a).name, model.body(b).name))
        for pair in touching:
            found[pair] = found.get(pair, 0.0) + float(span_s)
    return found


def test_a_push_the_crossed_feet_cannot_hold_is_caught_by_uncrossing() -> None:
    """At UNCROSSING_KGMS the capture point nears the crossed stance's edge: the right
    (trailing) foot takes the catch, passes behind the crossing foot and lands outward of
    it, with the arms swinging against it (the catching side's shoulder opposite to its
    hip, the other with it), and the body stops between the uncrossed feet."""
    result = run_trial(TrialSpec("crossover", PushSpec(-90.0, UNCROSSING_KGMS / 0.2, 0.2)))
    record, episode = result.record, result.episode
    assert record["recovered"], record["failure_reason"]
    assert "catch" in [name for _, name, _ in episode.events]
    steps = [info for _, name, info in episode.events if name == "touchdown"]
    assert [(step["step"], step["side"]) for step in steps] == [(1, "left"), (2, "right")]
    catch, crossing = steps[1]["position_m"], steps[0]["position_m"]
    assert catch[0] < crossing[0] and catch[1] < crossing[1] - 0.05
    began = next(t for t, name, _ in episode.events if name == "catch")
    caught = [t for t, name, _ in episode.events if name == "touchdown"][1]
    start, landed = np.searchsorted(episode.time_s, [began, caught])
    model, _ = load("nominal")
    moved = {joint: float(np.diff(episode.qpos[[start, landed], model.joint(joint).qposadr[0]])[0])
             for joint in ("right_hip_flex", "right_shoulder_flex", "left_shoulder_flex")}
    hip = moved["right_hip_flex"]
    assert abs(hip) > 0.1
    assert moved["right_shoulder_flex"] * hip < 0 < moved["left_shoulder_flex"] * hip
    left, right = episode.foot_pos_m[-1, :, 1]
    assert left > episode.com_m[-1, 1] > right


@pytest.mark.parametrize(("impulse_kgms", "recovers"), [(70.0, True), (80.0, False)])
def test_the_mixed_controller_holds_the_sideways_target_and_not_far_beyond_it(
        impulse_kgms: float, recovers: bool) -> None:
    """Table I's sideways push, 70 kg m/s at -90° (above the 0.90 m/s x 75 kg = 67.5 kg m/s
    target of its issue), is recovered by the mixed controller through the crossover; 80
    kg m/s, beyond every hull, is not. (Since the servo loop 67.5 and 68 fall between 66 and
    69, which recover: a hole docs/mixed.md reports.)"""
    result = run_trial(TrialSpec("mixed", PushSpec(-90.0, impulse_kgms / 0.2, 0.2)))
    assert result.record["total_mass_kg"] == pytest.approx(75.0, abs=0.5)
    assert result.record["recovered"] is recovers, result.record["failure_reason"]
    picks = [info["strategy"] for _, name, info in result.episode.events if name == "strategy_pick"]
    assert picks == (["crossover"] if recovers else ["double-step"])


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
