"""The balance quantities a recording draws, computed once from a finished Episode.

Per physics step (vectorised over the flat contact arrays): the centre of pressure, each
foot's normal force and centre of pressure, the capture point (x + ẋ/ω, Eq. of the
linear inverted pendulum, docs/design.md "Conventions"). At the drawn steps only: the support
polygon (convex hull of the loaded contacts) and the stability margin, the capture
point's signed distance to that polygon's edge (positive inside).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pushlab.sim.episode import Episode
from pushlab.sim.queries import capture_point, support_polygon, weighted_mean_by_step


@dataclass(frozen=True)
class Balance:
    """Balance tracks of one Episode; ``steps`` are the physics steps drawn."""

    steps: np.ndarray
    time_s: np.ndarray
    com_m: np.ndarray
    """(N, 3) whole-body CoM."""
    capture_point_m: np.ndarray
    """(N, 3) on the ground (z = 0)."""
    cop_m: np.ndarray
    """(N, 3) combined centre of pressure; NaN rows when nothing is loaded."""
    foot_force_n: np.ndarray
    """(N, 2) summed normal force under the left and right foot."""
    foot_cop_m: np.ndarray
    """(N, 2, 3) each foot's centre of pressure; NaN where the foot carries no load."""
    support: list[np.ndarray]
    """Per drawn step, the support polygon (V, 2), counter-clockwise; V < 3 is a segment
    or a point, V = 0 nothing loaded."""
    margin_m: np.ndarray
    """(N,) stability margin: signed distance of the capture point to the support polygon's
    edge [m], positive inside; NaN when nothing is loaded."""


def signed_edge_distance_m(point_xy: np.ndarray, polygon: np.ndarray) -> float:
    """Distance from a point to a counter-clockwise polygon's boundary, positive inside;
    a polygon of fewer than 3 vertices has no inside; NaN for an empty one."""
    if len(polygon) == 0:
        return float("nan")
    if len(polygon) == 1:
        return -float(np.linalg.norm(point_xy - polygon[0]))
    a = polygon
    b = np.roll(polygon, -1, axis=0)
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", point_xy - a, ab) / np.maximum(
        np.einsum("ij,ij->i", ab, ab), 1e-12), 0.0, 1.0)
    dist = float(np.linalg.norm(a + t[:, None] * ab - point_xy, axis=1).min())
    if len(polygon) < 3:
        return -dist
    cross = ab[:, 0] * (point_xy[1] - a[:, 1]) - ab[:, 1] * (point_xy[0] - a[:, 0])
    return dist if (cross >= 0).all() else -dist


def foot_load(ep: Episode) -> tuple[np.ndarray, np.ndarray]:
    """Per physics step, each foot's (T, 2) normal force [N] and (T, 2, 3) centre of pressure
    (NaN where that foot carries no load)."""
    side = ep.info.foot_side_of_geom(ep.contact_geom)
    forces, cops = [], []
    for s in (0, 1):
        on = side == s
        total, mean = weighted_mean_by_step(ep.contact_step[on], ep.contact_pos_m[on],
                                     ep.contact_force_n[on], ep.n_steps)
        forces.append(total)
        cops.append(mean)
    return np.stack(forces, axis=1), np.stack(cops, axis=1)


_last: list[tuple[Episode, bytes, Balance]] = []
"""The last result of :func:`balance`: the MCAP and rerun writers draw the same steps."""


def balance(ep: Episode, steps: np.ndarray) -> Balance:
    """The balance tracks of ``ep`` at the physics ``steps`` (the last call's are reused)."""
    steps = np.asarray(steps, dtype=int)
    if _last and _last[0][0] is ep and _last[0][1] == steps.tobytes():
        return _last[0][2]
    out = _balance(ep, steps)
    _last[:] = [(ep, steps.tobytes(), out)]
    return out


def _balance(ep: Episode, steps: np.ndarray) -> Balance:
    cop = ep.cop_m()[steps]
    forces, cops = foot_load(ep)
    com = ep.com_m[steps]
    cp = capture_point(com, ep.com_vel_mps[steps], ep.info.gravity_mps2)
    lo = np.searchsorted(ep.contact_step, steps)
    hi = np.searchsorted(ep.contact_step, steps + 1)
    support = [support_polygon(ep.contact_pos_m[a:b], ep.contact_force_n[a:b])
               for a, b in zip(lo.tolist(), hi.tolist(), strict=True)]
    margin = np.array([signed_edge_distance_m(p[:2], poly) for p, poly in
                       zip(cp, support, strict=True)])
    return Balance(steps, ep.time_s[steps], com, cp, cop, forces[steps], cops[steps], support,
                   margin)


def drawn_steps(ep: Episode, rate_hz: float) -> np.ndarray:
    """Samples at ``rate_hz`` in time: the first at or after each tick of that clock from
    the first sample (always included); all of them where they are sparser."""
    t = ep.time_s
    if len(t) == 0:
        return np.zeros(0, dtype=int)
    ticks = np.arange(t[0], t[-1] + 0.5 / rate_hz, 1.0 / rate_hz)
    return np.unique(np.searchsorted(t, ticks - 1e-9).clip(0, len(t) - 1))
