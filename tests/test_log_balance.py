"""The balance tracks the recordings draw: vectorised CoP equal to the per-step one, the
stability margin's sign and size, the verdict's moment."""

from __future__ import annotations

import numpy as np
import pytest

from pushlab.log.balance import balance, drawn_steps, signed_edge_distance_m
from pushlab.log.story import rounded, verdict
from pushlab.sim.outcome import PELVIS_LOW_FRACTION
from pushlab.sim.push import PushSpec
from pushlab.sim.queries import center_of_pressure
from pushlab.trials.run import run_trial
from pushlab.trials.spec import TrialSpec

SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])  # counter-clockwise


@pytest.mark.parametrize(("point", "want"), [((0.5, 0.5), 0.5), ((0.9, 0.5), 0.1),
                                             ((1.5, 0.5), -0.5), ((2.0, 2.0), -np.sqrt(2))])
def test_margin_is_signed_distance_to_the_edge(point: tuple, want: float) -> None:
    assert signed_edge_distance_m(np.array(point), SQUARE) == pytest.approx(want)


def test_margin_of_a_segment_or_nothing() -> None:
    assert signed_edge_distance_m(np.array([0.5, 0.0]), SQUARE[:2]) == pytest.approx(0.0)
    assert signed_edge_distance_m(np.array([0.5, 0.2]), SQUARE[:2]) == pytest.approx(-0.2)
    assert np.isnan(signed_edge_distance_m(np.zeros(2), np.zeros((0, 2))))


@pytest.fixture(scope="module")
def fall():
    return run_trial(TrialSpec("none", PushSpec(direction_deg=0, force_n=100.0), settle_s=1.0))


def test_vectorised_cop_equals_the_cop_of_each_step(fall) -> None:
    ep = fall.episode
    per_step = np.array([center_of_pressure(*ep.contacts_at(k)[1:]) for k in range(ep.n_steps)])
    np.testing.assert_allclose(ep.cop_m(), per_step, atol=1e-12)


def test_standing_capture_point_is_inside_support_and_feet_carry_the_load(fall) -> None:
    ep = fall.episode
    bal = balance(ep, drawn_steps(ep, 100.0))
    assert bal.margin_m[0] > 0.01  # quiescent: the capture point is under the CoM, inside
    assert bal.foot_force_n[0].sum() == pytest.approx(ep.contacts_at(0)[2].sum())
    assert (bal.foot_force_n[0] > 0).all()
    assert balance(ep, drawn_steps(ep, 100.0)) is bal  # both writers share one computation


def test_fall_verdict_is_timed_when_the_fall_became_certain(fall) -> None:
    ep = fall.episode
    v = verdict(fall)
    assert not v.recovered and v.level == "ERROR" and v.short.startswith("FELL")
    k = int(np.searchsorted(ep.time_s, v.time_s))
    low = ep.pelvis_z_m < PELVIS_LOW_FRACTION * ep.info.standing_pelvis_z_m
    assert low[k] or fall.outcome.failure_reason == "non_foot_contact"
    assert not low[:k].any()


def test_rounded_payloads() -> None:
    assert rounded({"a": [0.123456, np.float64(2.0004)], "b": np.int64(3), "c": float("nan")}) \
        == {"a": [0.123, 2.0], "b": 3, "c": None}
