"""Strategy domains (paper V, Fig. 3): each strategy's max push per direction, the convex
hulls H(S_i) of those points in the force plane, and Ω(S_i) = H(S_i) − H(S_i−1).

Strategies are ordered by capability (in-place, single step, double step), then the
lateral crossover step, this model's addition (:mod:`pushlab.control.crossover_step`).
Only the right half-plane is searched; the left half is its mirror (lateral symmetry,
paper V). Each max push also carries the CoM velocity at push end, the state the mixed
controller picks a strategy from, so the same hulls exist in the velocity plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull, Delaunay

import pushlab
from pushlab.search.artifact import load_json, save_json

DOMAINS_FORMAT = 1
ORDER = ("hip", "single-step", "double-step", "crossover")
"""The mixed controller's strategies, lowest capability first (paper V), then this model's
addition: the crossover, measured above the double step, takes only the sideways pushes
beyond it and leaves the paper's three domains as they were."""
BEYOND_EVERY_HULL = "double-step"
"""The pick for a push outside every hull: the paper's most capable strategy, not the
crossover, which recovers little beyond its own sideways reach (at -90° 71 and 72 kg m/s
fall) and little in other directions. On the verification grid (README) 18 of the 60
pushes outside the hulls recover so, against 8 when the pick went to the strategy whose
hull reaches furthest in the push's direction (the crossover between -45° and -135°)."""


@dataclass(frozen=True)
class DomainPoint:
    """A strategy's max push in one direction."""

    direction_deg: float
    max_impulse_kgms: float
    force_n: tuple[float, float]
    com_vel_mps: tuple[float, float]


def mirrored(points: list[DomainPoint]) -> list[DomainPoint]:
    """The points and their mirror images across the sagittal plane (y → −y)."""
    out = list(points)
    for p in points:
        if abs(math.sin(math.radians(p.direction_deg))) > 1e-9:
            out.append(DomainPoint(-p.direction_deg, p.max_impulse_kgms,
                                   (p.force_n[0], -p.force_n[1]), (p.com_vel_mps[0], -p.com_vel_mps[1])))
    return out


@dataclass
class Domains:
    """Per strategy, its max-push points over the right half-plane (mirrored on use)."""

    variant: str
    duration_s: float
    points: dict[str, list[DomainPoint]]
    pushlab_version: str = pushlab.__version__
    format: int = DOMAINS_FORMAT

    def save(self, path: str | Path) -> Path:
        return save_json(self, path)

    @staticmethod
    def load(path: str | Path) -> Domains:
        raw = load_json(path, "domains", DOMAINS_FORMAT)
        points = {name: [DomainPoint(p["direction_deg"], p["max_impulse_kgms"], tuple(p["force_n"]),
                                     tuple(p["com_vel_mps"])) for p in pts]
                  for name, pts in raw["points"].items()}
        return Domains(raw["variant"], raw["duration_s"], points, raw["pushlab_version"], raw["format"])

    def hull(self, strategy: str, plane: str = "force") -> np.ndarray:
        """H(S) as a counter-clockwise polygon (V, 2) in the force [N] or velocity [m/s]
        plane, from the mirrored points and the origin."""
        pts = mirrored(self.points[strategy])
        xy = np.array([p.force_n if plane == "force" else p.com_vel_mps for p in pts] + [(0.0, 0.0)])
        return xy[ConvexHull(xy).vertices]

    def pick(self, point_xy: np.ndarray, plane: str = "velocity", margin: float = 1.0) -> str:
        """The lowest strategy whose hull in ``plane``, scaled by ``margin``, holds the
        point (a CoM velocity at push end, or for the paper's pick a push force); else the
        lowest whose full hull holds it (a push at the edge of every domain goes to a
        strategy measured to recover it, not to one whose domain ends before it); when no
        hull does, BEYOND_EVERY_HULL if it has a domain, else the most capable one. A
        strategy after the first is a candidate only where it was measured to reach further
        than the one before it (:meth:`reaches_further`)."""
        names = [n for n in ORDER if n in self.points]
        xy = np.asarray(point_xy, dtype=float)[:2]
        candidates = [n for k, n in enumerate(names)
                      if k == 0 or self.reaches_further(n, names[k - 1], xy, plane)]
        for scale in (margin, 1.0):
            for name in candidates:
                if Delaunay(scale * self.hull(name, plane)).find_simplex(xy) >= 0:
                    return name
        return BEYOND_EVERY_HULL if BEYOND_EVERY_HULL in names else names[-1]

    def reaches_further(self, name: str, before: str, point_xy: np.ndarray, plane: str = "velocity") -> bool:
        """Strategy ``name``'s max push exceeds ``before``'s in the sampled direction nearest
        ``point_xy``'s heading in ``plane``. Between two sampled directions a hull is a
        straight edge: the crossover, whose only gain over the double step is sideways,
        would otherwise hold the diagonal pushes between -45° and -90°, where its edge runs
        outside the double step's and the double step, not the crossover, recovers them
        (README "Table I")."""
        ours, theirs = mirrored(self.points[name]), mirrored(self.points[before])
        heading = math.atan2(point_xy[1], point_xy[0])
        def gap(p: DomainPoint) -> float:
            x, y = p.force_n if plane == "force" else p.com_vel_mps
            return abs(math.remainder(math.atan2(y, x) - heading, math.tau))
        nearest = min(ours, key=gap)
        below = next(p for p in theirs if math.isclose(p.direction_deg, nearest.direction_deg))
        return nearest.max_impulse_kgms > below.max_impulse_kgms


def push_end_velocity_mps(direction_deg: float, impulse_kgms: float, variant: str = "nominal",
                          duration_s: float = 0.2) -> tuple[float, float]:
    """CoM velocity at push end [m/s]: the same for every strategy (none reacts before the
    push ends), so it is taken from a ``stance`` trial."""
    from pushlab.sim.push import PushSpec
    from pushlab.sim.trial import TrialSpec, run_trial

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
