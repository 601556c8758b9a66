"""Strategy domains (paper V, Fig. 3) as the mixed controller uses them online: each
strategy's max push per direction, the convex hulls H(S_i) of those points in the force
plane and in the CoM-velocity plane, and the pick Ω(S_i) = H(S_i) − H(S_i−1).

Strategies are ordered by capability (in-place, single step, double step), then the
lateral crossover step, this model's addition (:mod:`pushlab.control.crossover_step`).
Only the right half-plane is measured; the left half is its mirror (lateral symmetry,
paper V). The points are measured offline by :func:`pushlab.search.domains.build_domains`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull, Delaunay

import pushlab
from pushlab.artifact import load_json, save_json

DEFAULT_DOMAINS = Path(__file__).resolve().parents[2] / "policies" / "domains.json"
"""The shipped domains (made by ``pushlab domains``)."""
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
hull reaches furthest in the push's direction (the crossover between -45° and -135°). The
multi-step walk (paper IV-C) recovered 2 of 71 of them (docs/mixed.md "The pick")."""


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


