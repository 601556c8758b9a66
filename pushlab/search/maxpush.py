"""Max recoverable push per direction (paper V, Fig. 3a: "the maximum push in each
direction that the controller can withstand is recorded"; reported in VI, Table I).

:func:`max_impulse` is generic over a ``recovers(impulse_kgms) -> bool`` predicate:
geometric bracketing, bisection to a tolerance, then a grid from one grid step up to a
little past the bisection's answer. The grid gives the robust max (every grid impulse
below it recovers) and the islands, recovered impulses above the first failure, which a
single bisection can land on when the response is not monotone (resonant).
:func:`maxpush_direction` binds the predicate to physics trials and
:func:`maxpush` runs directions in parallel processes.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass
from functools import partial

from pushlab.engine.executor import LocalPool
from pushlab.engine.ordered import map_in_order
from pushlab.model.builder import load
from pushlab.sim.index import ModelIndex
from pushlab.sim.push import PushSpec
from pushlab.trials.run import run_trial
from pushlab.trials.spec import TrialSpec

_KEY_DIGITS = 9
"""Impulses are memoised rounded to this many decimals, so k * grid hits the same key."""


@dataclass(frozen=True)
class SearchResult:
    """The outcome of a max-impulse search [kg m/s]."""

    max_impulse_kgms: float
    """Bisection answer: recovered, and a failure lies within the tolerance above it."""
    robust_max_impulse_kgms: float
    """Largest evaluated impulse below the smallest failure, so every grid impulse below it
    recovers; at most ``max_impulse_kgms``."""
    islands_kgms: list[tuple[float, float]]
    """Contiguous runs (first, last) of recovered evaluations above the smallest failure."""
    trials: int
    """Number of distinct impulses evaluated."""
    evaluations: list[tuple[float, bool]]
    """Every (impulse, recovered) evaluated, sorted by impulse."""
    capped: bool
    """True when ``max_kgms`` itself recovered: the true max may be higher."""


class _Memo:
    """A predicate that evaluates each (rounded) impulse at most once."""

    def __init__(self, recovers: Callable[[float], bool]) -> None:
        self._recovers = recovers
        self.results: dict[float, bool] = {}

    def __call__(self, impulse_kgms: float) -> bool:
        key = round(impulse_kgms, _KEY_DIGITS)
        if key not in self.results:
            self.results[key] = bool(self._recovers(key))
        return self.results[key]


def _islands(evaluations: list[tuple[float, bool]],
             first_fail_kgms: float) -> list[tuple[float, float]]:
    runs: list[tuple[float, float]] = []
    start: float | None = None
    last = 0.0
    for impulse, ok in evaluations:
        if impulse <= first_fail_kgms:
            continue
        if ok:
            start = impulse if start is None else start
            last = impulse
        elif start is not None:
            runs.append((start, last))
            start = None
    if start is not None:
        runs.append((start, last))
    return runs


def max_impulse(recovers: Callable[[float], bool], *, start_kgms: float = 10.0,
                tol_kgms: float = 1.0, max_kgms: float = 400.0, grid_kgms: float = 5.0,
                margin_steps: int = 2, floor_kgms: float = 0.0) -> SearchResult:
    """Largest impulse [kg m/s] that ``recovers``, and its robust form (paper V, Fig. 3a).

    Doubles from ``start_kgms`` until a failure or ``max_kgms``, then bisects the bracket to
    ``tol_kgms``; if ``start_kgms`` already fails it bisects [0, start] (0 when nothing
    above ``tol_kgms`` recovers). Then every multiple of ``grid_kgms`` up to the answer
    plus ``margin_steps`` grid steps (at most ``max_kgms``) is evaluated too.

    ``floor_kgms`` > 0 restricts the grid and the robust max to impulses above it: a
    stepping strategy is measured above the in-place maximum it takes over from (paper V,
    the domain Ω(S_i) = H(S_i) − H(S_i−1)), where stepping for a small push is not asked of it.
    """
    if not 0 < start_kgms <= max_kgms:
        raise ValueError(f"need 0 < start_kgms <= max_kgms, got {start_kgms}, {max_kgms}")
    if tol_kgms <= 0 or grid_kgms <= 0 or margin_steps < 0:
        raise ValueError(f"tol_kgms, grid_kgms must be > 0 and margin_steps >= 0, got "
                         f"{tol_kgms}, {grid_kgms}, {margin_steps}")
    f = _Memo(recovers)
    lo: float
    hi: float | None
    if f(start_kgms):
        lo, hi = start_kgms, None
        while hi is None and lo < max_kgms:
            x = min(2.0 * lo, max_kgms)
            lo, hi = (x, None) if f(x) else (lo, x)
    else:
        lo, hi = min(floor_kgms, start_kgms), start_kgms
    if hi is not None:
        while hi - lo > tol_kgms:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if f(mid) else (lo, mid)
    top_kgms = min(lo + margin_steps * grid_kgms, max_kgms)
    for k in range(1, math.floor(top_kgms / grid_kgms + 1e-9) + 1):
        if k * grid_kgms > floor_kgms:
            f(k * grid_kgms)
    evaluations = [(i, ok) for i, ok in sorted(f.results.items()) if i > floor_kgms]
    if floor_kgms > 0 and lo <= floor_kgms:
        lo = 0.0  # nothing above the floor recovered
    first_fail = min((i for i, ok in evaluations if not ok), default=math.inf)
    robust = max((i for i, ok in evaluations if ok and i < first_fail), default=0.0)
    return SearchResult(max_impulse_kgms=lo, robust_max_impulse_kgms=min(robust, lo),
                        islands_kgms=_islands(evaluations, first_fail),
                        trials=len(evaluations), evaluations=evaluations, capped=hi is None)


def maxpush_direction(strategy: str, direction_deg: float, *, variant: str = "nominal",
                      duration_s: float = 0.2, tol_kgms: float = 1.0, grid_kgms: float = 5.0,
                      start_kgms: float = 10.0, max_kgms: float = 400.0,
                      options: dict | None = None, floor_kgms: float = 0.0) -> dict:
    """The max push of ``strategy`` in one direction, as the JSON object the CLI prints.

    Each evaluation is a physics trial (docs/design.md "Push protocol") of a force pulse of
    ``impulse / duration_s`` newtons for ``duration_s``. Per-mass values are the paper's
    "maximum CoM velocity" ΔP / M (VI).
    """
    records: dict[float, dict] = {}

    def recovers(impulse_kgms: float) -> bool:
        push = PushSpec(direction_deg, impulse_kgms / duration_s, duration_s)
        spec = TrialSpec(strategy, push, variant=variant, options=options or {})
        records[impulse_kgms] = run_trial(spec).record
        return bool(records[impulse_kgms]["recovered"])

    res = max_impulse(recovers, start_kgms=start_kgms, tol_kgms=tol_kgms, max_kgms=max_kgms,
                      grid_kgms=grid_kgms, floor_kgms=floor_kgms)
    mass_kg = ModelIndex.of(load(variant)[0]).total_mass_kg
    best = records.get(res.max_impulse_kgms)
    above = min((i for i, ok in res.evaluations if not ok and i > res.max_impulse_kgms),
                default=None)
    return {
        "direction_deg": direction_deg,
        "strategy": strategy,
        "variant": variant,
        "duration_s": duration_s,
        "max_impulse_kgms": res.max_impulse_kgms,
        "max_impulse_per_mass_mps": round(res.max_impulse_kgms / mass_kg, 6),
        "robust_max_impulse_kgms": res.robust_max_impulse_kgms,
        "robust_max_impulse_per_mass_mps": round(res.robust_max_impulse_kgms / mass_kg, 6),
        "islands_kgms": [list(run) for run in res.islands_kgms],
        "capped": res.capped,
        "trials": res.trials,
        "com_vel_at_push_end_mps": None if best is None else best["com_vel_at_push_end_mps"],
        "failure_reason_above": None if above is None else records[above]["failure_reason"],
        "tol_kgms": tol_kgms,
        "grid_kgms": grid_kgms,
        "floor_kgms": floor_kgms,
    }


def maxpush(strategy: str, directions_deg: list[float], *, variant: str = "nominal",
            workers: int | None = None, progress: Callable[[dict], None] | None = None,
            duration_s: float = 0.2, tol_kgms: float = 1.0, grid_kgms: float = 5.0,
            start_kgms: float = 10.0, max_kgms: float = 400.0,
            options: dict | None = None, floors_kgms: list[float] | None = None,
            executor: Executor | None = None) -> list[dict]:
    """:func:`maxpush_direction` for each direction, in the given order (paper V, Fig. 3a).

    Directions run in ``workers`` processes (default: all CPUs; 1 runs serially in this
    process), or on ``executor`` if one is given (a caller's pool; ``workers`` is then
    ignored). ``progress`` is called with each direction's result as it finishes.
    ``floors_kgms`` (per direction) measures above a lower strategy's max (see
    :func:`max_impulse`); the search then starts one grid step above the floor.
    """
    floors = floors_kgms or [0.0] * len(directions_deg)
    if len(floors) != len(directions_deg):
        raise ValueError(f"need one floor per direction, got {len(floors)} for {len(directions_deg)}")

    common = dict(variant=variant, duration_s=duration_s, tol_kgms=tol_kgms, grid_kgms=grid_kgms,
                  max_kgms=max_kgms, options=options)
    jobs = [partial(maxpush_direction, strategy, d, floor_kgms=floor,
                    start_kgms=start_kgms if floor <= 0 else floor + grid_kgms, **common)
            for d, floor in zip(directions_deg, floors, strict=True)]
    if workers is not None and workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if executor is not None:
        return map_in_order(executor, _call, jobs, progress)
    n_workers = min(workers or os.cpu_count() or 1, len(directions_deg))
    results: list[dict] = []
    if n_workers <= 1:
        for job in jobs:
            results.append(job())
            if progress is not None:
                progress(results[-1])
        return results
    with LocalPool(n_workers, (variant,)) as pool:
        return map_in_order(pool, _call, jobs, progress)


def _call(job: Callable[[], dict]) -> dict:
    """Run one bound job (module level, so a process pool can pickle it)."""
    return job()
