"""The multi-step strategy (paper IV-C): the walk's graph, the step-to-step model, the walk."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pushlab.control.multi_step import WALK_PCG, fit_step_model, solve_controls
from pushlab.control.pcg import PcgRunner, PoseControlGraph
from pushlab.sim.push import PushSpec
from pushlab.trials.run import run_trial
from pushlab.trials.spec import TrialSpec

CONFIGS = Path(__file__).resolve().parents[1] / "configs" / "pcg"


def test_a_linear_step_map_is_fit_and_inverted_exactly() -> None:
    """On RV = r + B u (a synthetic step-to-step map) the preview fit recovers B and r from
    three evaluations, and the controls it solves for reach the target."""
    rng = np.random.default_rng(3)
    gain, offset = rng.normal(size=(2, 2)), rng.normal(size=2)
    calls = []

    def step(u: np.ndarray) -> np.ndarray:
        calls.append(u.copy())
        return offset + gain @ u

    u0 = np.array([0.02, -0.01])
    model = fit_step_model(step, u0)
    assert len(calls) == 3
    np.testing.assert_allclose(model.gain, gain, atol=1e-9)
    np.testing.assert_allclose(model.rv0, offset + gain @ u0, atol=1e-12)
    target = offset + gain @ np.array([0.03, 0.04])
    u = solve_controls(model, target, np.array([1.0, 1.0]))
    np.testing.assert_allclose(step(u), target, atol=1e-9)
    bounded = solve_controls(model, target, np.array([0.01, 0.01]))
    assert np.all(np.abs(bounded) <= 0.01 + 1e-12)


def test_a_nonlinear_map_is_fit_to_first_order() -> None:
    """With a quadratic term the forward differences err by O(δ): the fit is the local
    linear model, not an exact one."""
    def step(u: np.ndarray) -> np.ndarray:
        return np.array([u[0] + 5.0 * u[0] ** 2, -u[1]])

    model = fit_step_model(step, np.zeros(2), delta=0.01)
    assert model.gain[0, 0] == pytest.approx(1.05, abs=1e-9)
    assert model.gain[1, 1] == pytest.approx(-1.0, abs=1e-9)


def test_the_walk_graph_is_cyclic_and_hands_the_roles_over_on_contact() -> None:
    graph = PoseControlGraph.load(CONFIGS / f"{WALK_PCG}.yaml")
    run = PcgRunner(graph)
    run.start(0.0)
    t, steps = 0.0, []
    for _ in range(3):
        while run.mirrors == len(steps):
            t += 0.01
            run.update(t, swing_contact=t % 0.5 > 0.3, com_speed_mps=1.0)
        steps.append(t)
    assert not run.finished and run.current == graph.start and run.mirrors == 3
    assert np.all(np.diff(steps) > 0)


def test_mirror_must_be_a_flag() -> None:
    bad = {"name": "bad", "states": [{"name": "a", "until": {"time_s": 0.1}, "mirror": "yes"}]}
    with pytest.raises(ValueError, match="'mirror' must be true or false"):
        PoseControlGraph.from_dict(bad)


def _walk(direction_deg: float, impulse_kgms: float, *later: PushSpec) -> dict:
    return run_trial(TrialSpec("multi-step", PushSpec(direction_deg, impulse_kgms / 0.2),
                               also_push=tuple(later))).record


def test_a_push_whose_capture_point_stays_inside_the_soles_takes_no_step() -> None:
    """The number of steps is decided online, down to none: a 10 kg m/s push leaves the
    capture point inside the rear soles, and the walk's Phases 2 and 3 stand it out."""
    result = run_trial(TrialSpec("multi-step", PushSpec(-90.0, 10.0 / 0.2)))
    assert result.record["recovered"], result.record["failure_reason"]
    assert result.record["steps_taken"] == 0
    assert [name for _, name, _ in result.episode.events if name in ("walk_end", "upright")] == [
        "walk_end", "upright"]


@pytest.mark.slow
def test_a_forward_push_beyond_the_double_step_is_walked_off() -> None:
    """The issue's acceptance: 85 kg m/s forward (1.13 m/s) recovers in three or more
    steps, ending with both feet down, side by side about a stance width apart."""
    record = _walk(0.0, 85.0)
    assert record["recovered"], record["failure_reason"]
    assert record["steps_taken"] >= 3
    last = {td["side"]: np.array(td["position_m"]) for td in record["touchdowns"]}
    apart = last["left"] - last["right"]
    assert 0.2 < apart[1] < 0.6 and abs(apart[0]) < 0.25


@pytest.mark.slow
def test_a_second_push_during_the_walk_is_absorbed() -> None:
    """60 kg m/s forward, then 30 kg m/s to the left 0.8 s after it ended, mid-walk."""
    record = _walk(0.0, 60.0, PushSpec(90.0, 30.0 / 0.2, 0.2, 1.0))
    assert record["recovered"], record["failure_reason"]
    assert len(record["pushes"]) == 2 and record["steps_taken"] >= 2


@pytest.mark.slow
def test_mirrored_pushes_give_mirrored_walks() -> None:
    ours, theirs = _walk(-20.0, 60.0), _walk(20.0, 60.0)
    assert ours["recovered"] == theirs["recovered"]
    assert len(ours["touchdowns"]) == len(theirs["touchdowns"])
    for a, b in zip(ours["touchdowns"], theirs["touchdowns"], strict=True):
        assert a["side"] != b["side"]
        assert a["position_m"][0] == pytest.approx(b["position_m"][0], abs=0.02)
        assert a["position_m"][1] == pytest.approx(-b["position_m"][1], abs=0.02)
