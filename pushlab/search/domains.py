"""Measuring the strategy domains (paper V, Fig. 3): each strategy's robust max push per
direction, above the one before it, as the points of :class:`pushlab.control.domains.Domains`.
"""

from __future__ import annotations

import math

from pushlab.control.domains import ORDER, DomainPoint, Domains


def push_end_velocity_mps(direction_deg: float, impulse_kgms: float, variant: str = "nominal",
                          duration_s: float = 0.2) -> tuple[float, float]:
    """CoM velocity at push end [m/s]: the same for every strategy (none reacts before the
    push ends), so it is taken from a ``stance`` trial."""
    from pushlab.sim.push import PushSpec
    from pushlab.trials.run import run_trial
    from pushlab.trials.spec import TrialSpec

    push = PushSpec(direction_deg, impulse_kgms / duration_s, duration_s)
    record = run_trial(TrialSpec("stance", push, variant=variant, settle_s=0.1)).record
    vx, vy = record["com_vel_at_push_end_mps"]
    return float(vx), float(vy)


def build_domains(strategies: tuple[str, ...] = ORDER,
                  directions_deg: tuple[float, ...] = (0, -45, -90, -135, 180),
                  variant: str = "nominal", duration_s: float = 0.2, workers: int | None = None,
                  progress=None) -> tuple[Domains, list[dict]]:
    """Each strategy's robust max push per direction (:func:`pushlab.search.maxpush.maxpush`)
    as domain points; also returns the max-push results. The robust max (every smaller
    grid impulse recovers) is used so a domain never holds an unrecovered island gap; where
    a strategy recovers nothing above the one before, its point is that one's (the hulls
    nest, paper Fig. 3b). Each
    strategy after the first is measured above the one before it (``floors_kgms``, the
    domain Ω(S_i) = H(S_i) − H(S_i−1)): a stepping strategy is not asked to step for a push
    the in-place one already recovers."""
    from pushlab.search.maxpush import maxpush

    points: dict[str, list[DomainPoint]] = {}
    results: list[dict] = []
    floors: list[float] | None = None
    velocity: dict[tuple[float, float], tuple[float, float]] = {}
    """CoM velocity at push end by (direction, impulse): strategy-independent, so a search's
    own measurement or a lower strategy's point is reused instead of simulated again."""
    for name in strategies:
        found = maxpush(name, list(directions_deg), variant=variant, workers=workers,
                        duration_s=duration_s, progress=progress, floors_kgms=floors)
        floors = [max(float(r["robust_max_impulse_kgms"]), floor)
                  for r, floor in zip(found, floors or [0.0] * len(found), strict=True)]
        results += found
        points[name] = []
        for r, impulse in zip(found, floors, strict=True):
            d = float(r["direction_deg"])
            if r["com_vel_at_push_end_mps"] is not None:
                velocity.setdefault((d, r["max_impulse_kgms"]), tuple(r["com_vel_at_push_end_mps"]))
            angle = math.radians(d)
            force = (impulse / duration_s * math.cos(angle), impulse / duration_s * math.sin(angle))
            if (d, impulse) not in velocity:
                velocity[(d, impulse)] = push_end_velocity_mps(d, impulse, variant, duration_s)
            vel = velocity[(d, impulse)]
            points[name].append(DomainPoint(d, impulse, force, vel))
    return Domains(variant, duration_s, points), results
