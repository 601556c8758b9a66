"""The side-by-side table: per strategy and direction, the max-push search
(:func:`pushlab.search.maxpush.maxpush_direction`) and the success rate over a fixed,
seeded push set, every evaluation an ordinary trial (:func:`pushlab.trials.run.run_trial`)."""

from __future__ import annotations

import os
from collections.abc import Callable

import numpy as np

from pushlab.engine.executor import make_executor
from pushlab.search.maxpush import maxpush_direction
from pushlab.sim.push import PushSpec
from pushlab.trials.run import run_trial
from pushlab.trials.spec import TrialSpec


def push_set(n: int, seed: int, low_kgms: float, high_kgms: float) -> list[float]:
    """``n`` impulses [kg m/s] uniform in [low, high] from ``seed``, sorted; the same for
    every strategy and direction."""
    rng = np.random.default_rng(seed)
    return sorted(round(float(x), 3) for x in rng.uniform(low_kgms, high_kgms, n))


def _recovers(strategy: str, direction_deg: float, impulse_kgms: float, variant: str,
              duration_s: float, options: dict) -> bool:
    push = PushSpec(direction_deg, impulse_kgms / duration_s, duration_s)
    spec = TrialSpec(strategy, push, variant=variant, options=options)
    return bool(run_trial(spec).record["recovered"])


def compare(strategies: list[str], directions_deg: list[float], *, impulses_kgms: list[float],
            variant: str = "nominal", duration_s: float = 0.2, tol_kgms: float = 1.0,
            grid_kgms: float = 5.0, workers: int | None = None,
            progress: Callable[[], None] | None = None,
            options: dict[str, dict] | None = None) -> list[dict]:
    """One row per strategy and direction: the max-push search's fields plus
    ``success_rate`` over ``impulses_kgms`` and the impulses recovered and failed;
    ``options`` are per-strategy options (e.g. ``{"ppo": {"policy": PATH}}``)."""
    options = options or {}
    search = {"variant": variant, "duration_s": duration_s, "tol_kgms": tol_kgms,
              "grid_kgms": grid_kgms}
    jobs: dict[tuple, tuple] = {(s, d, None): (maxpush_direction, (s, d),
                                                {**search, "options": options.get(s)})
                                for s in strategies for d in directions_deg}
    jobs.update({(s, d, i): (_recovers, (s, d, i, variant, duration_s, options.get(s, {})), {})
                 for s in strategies for d in directions_deg for i in impulses_kgms})
    with make_executor("local", min(workers or os.cpu_count() or 1, len(jobs))) as pool:
        futures = {}
        for key, (fn, args, kwargs) in jobs.items():
            futures[key] = pool.submit(fn, *args, **kwargs)
            if progress is not None:  # at once when it ran inline (one worker)
                futures[key].add_done_callback(lambda _: progress())
        results = {key: future.result() for key, future in futures.items()}
    rows = []
    for s in strategies:
        for d in directions_deg:
            ok = [i for i in impulses_kgms if results[(s, d, i)]]
            rows.append({**results[(s, d, None)], "success_rate": len(ok) / len(impulses_kgms),
                         "push_set_kgms": list(impulses_kgms), "recovered_kgms": ok})
    return rows
