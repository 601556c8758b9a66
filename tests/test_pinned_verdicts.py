"""Regression: the verdicts of a fixed set of trials, every strategy, both sides of each
Table I edge and of each strategy's own forward (or sideways, backward) edge.

The pins are the verdicts (recovered, failure reason, and the steps taken where they are
part of the verdict: a success, or a failure for the wrong step count) these trials had
when the servo loop came (a strategy asked for torques every 2 ms until the reaction and
while stepping, every 10 ms otherwise, docs/performance.md "The control rate"); the loop
before it, which asked every physics step, kept its own set of 26 pins from daf62e0 to
then, and the ``control-1khz`` variant of the servo loop kept those. A change that is
meant to leave the numerics alone must keep every one; a change that moves the numerics
and flips one must say so, with Table I, the domains and the verification map measured
again. Each edge is the last pair a 1 kg m/s bisection evaluated (Table I's: ``mixed`` at
0, -90 and 180 deg; the max push recovered and a failure within 1 kg m/s above it);
``multi-step`` is not monotone forward, so its pins are the impulses around its largest
recovery. Run on two worker processes (the campaign engine's pool).
"""

from __future__ import annotations

import pytest

from pushlab.engine.executor import make_executor, run_in_order
from pushlab.sim.push import PushSpec
from pushlab.trials.spec import TrialSpec

PINNED: tuple[tuple[str, float, float, bool, str | None, int | None], ...] = (
    # strategy, direction [deg], impulse [kg m/s], recovered, failure reason, steps taken
    # (None: not part of the verdict, the touchdowns of a fall)
    ("mixed", 0.0, 69.375, True, None, 2),           # Table I forward
    ("mixed", 0.0, 70.0, False, "pelvis_low", None),
    ("mixed", -90.0, 70.0, True, None, 3),           # Table I sideways
    ("mixed", -90.0, 70.625, False, "pelvis_low", None),
    ("mixed", 180.0, 50.625, True, None, 3),         # Table I backward
    ("mixed", 180.0, 51.25, False, "pelvis_low", None),
    ("mixed-oracle", 0.0, 40.0, True, None, 1),
    ("stance", -90.0, 35.625, True, None, 0),
    ("stance", -90.0, 36.25, False, "stepped", None),
    ("ankle", 0.0, 25.625, True, None, 0),
    ("ankle", 0.0, 26.25, False, "pelvis_low", None),
    ("hip", 0.0, 31.25, True, None, 0),
    ("hip", 0.0, 31.875, False, "pelvis_low", None),
    ("single-step", 0.0, 70.0, True, None, 1),
    ("single-step", 0.0, 70.625, False, "pelvis_low", None),
    ("double-step", 180.0, 21.875, True, None, 2),
    ("double-step", 180.0, 22.5, False, "wrong_step_count", 3),
    ("crossover", -90.0, 70.0, True, None, 3),
    ("crossover", -90.0, 70.625, False, "pelvis_low", None),
    ("ppo", 0.0, 23.75, True, None, 0),
    ("ppo", 0.0, 24.375, False, "pelvis_low", None),
    ("none", 0.0, 5.0, False, "pelvis_low", None),
    ("multi-step", 0.0, 60.0, False, "pelvis_low", None),
    ("multi-step", 0.0, 85.0, True, None, 14),       # issue 30's 85 kg m/s
    ("multi-step", 0.0, 90.0, False, "pelvis_low", None),
    ("multi-step-regulated", 0.0, 40.0, True, None, 4),
    ("multi-step-regulated", 0.0, 60.0, False, "pelvis_low", None),
)


BEFORE_THE_SERVO: tuple[tuple[str, float, float, bool, str | None, int | None], ...] = (
    # strategy, direction [deg], impulse [kg m/s], recovered, failure reason, steps taken
    # (None: not part of the verdict, the touchdowns of a fall)
    ("mixed", 0.0, 71.875, True, None, 2),           # Table I forward
    ("mixed", 0.0, 72.5, False, "pelvis_low", None),
    ("mixed", -90.0, 70.0, True, None, 3),           # Table I sideways
    ("mixed", -90.0, 70.625, False, "pelvis_low", None),
    ("mixed", 180.0, 50.625, True, None, 2),         # Table I backward
    ("mixed", 180.0, 51.25, False, "pelvis_low", None),
    ("mixed-oracle", 0.0, 40.0, True, None, 1),
    ("stance", -90.0, 35.0, True, None, 0),
    ("stance", -90.0, 36.25, False, "stepped", None),
    ("ankle", 0.0, 25.625, True, None, 0),
    ("ankle", 0.0, 27.0, False, "pelvis_low", None),
    ("hip", 0.0, 31.25, True, None, 0),
    ("hip", 0.0, 32.5, False, "pelvis_low", None),
    ("single-step", 0.0, 62.5, True, None, 1),
    ("single-step", 0.0, 64.0, False, "wrong_step_count", 2),
    ("double-step", 180.0, 51.25, False, "pelvis_low", None),
    ("double-step", 180.0, 53.0, True, None, 2),
    ("crossover", -90.0, 70.0, True, None, 3),
    ("crossover", -90.0, 71.0, False, "pelvis_low", None),
    ("ppo", 0.0, 21.875, True, None, 0),
    ("ppo", 0.0, 25.0, False, "pelvis_low", None),
    ("none", 0.0, 5.0, False, "pelvis_low", None),
    ("multi-step", 0.0, 78.75, True, None, 9),       # its forward max (at 1e8b537)
    ("multi-step", 0.0, 80.0, False, "pelvis_low", None),
    ("multi-step-regulated", 0.0, 40.0, True, None, 5),
    ("multi-step-regulated", 0.0, 60.0, False, "pelvis_low", None),
)
"""The 26 pins of the loop that asked every strategy for torques every physics step (from
daf62e0, the multi-step ones from 1e8b537, until the servo loop): the ``control-1khz``
variant, a control instant every step, keeps them."""


def _run(pins: tuple, variant: str) -> list[dict]:
    specs = [TrialSpec(s, PushSpec(d, impulse / 0.2), variant=variant) for s, d, impulse, *_ in pins]
    executor = make_executor("local", 2)
    try:
        return run_in_order(executor, specs)
    finally:
        executor.shutdown()


@pytest.fixture(scope="module")
def records() -> list[dict]:
    return _run(PINNED, "nominal")


@pytest.fixture(scope="module")
def records_1khz() -> list[dict]:
    return _run(BEFORE_THE_SERVO, "control-1khz")


def test_every_strategy_is_pinned() -> None:
    from pushlab.trials.registry import STRATEGIES

    assert {p[0] for p in PINNED} == set(STRATEGIES)


def _check(pin: tuple, r: dict) -> None:
    *_, recovered, reason, steps = pin
    assert (r["recovered"], r["failure_reason"]) == (recovered, reason)
    if steps is not None:
        assert r["steps_taken"] == steps


@pytest.mark.parametrize("k", range(len(PINNED)), ids=[f"{p[0]}@{p[1]:g}/{p[2]:g}" for p in PINNED])
def test_the_verdict_is_the_pinned_one(records: list[dict], k: int) -> None:
    _check(PINNED[k], records[k])


def test_every_physics_step_a_control_instant_is_the_loop_before_the_servo(records_1khz: list[dict]) -> None:
    """The convergence reference (docs/performance.md "The control rate"): at a 1 ms
    control period the servo loop gives every verdict the per-step loop gave."""
    for pin, r in zip(BEFORE_THE_SERVO, records_1khz, strict=True):
        _check(pin, r)
