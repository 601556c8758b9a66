"""The double step's catch: a second step taken at once when Phase 2 cannot stop the CoM.

The paper's double step "steps twice, and brings the trailing foot next to the stepping
foot" (IV intro). :mod:`pushlab.control.trailing_step` takes that second step once Phase 2
has stopped the CoM. When, at the first touchdown, the LIPM capture point (x + ẋ/ω) already
lies outside the support polygon of both feet, Phase 2 cannot stop it, and waiting only
lets the body fall over the edge. The catch instead swings the trailing foot at once, with
the same foot path (:class:`trailing_step.FootPath`), so that its rear sole's centre lands
where the capture point will be then:

    ξ(T) = p + (ξ(0) - p) e^{ωT},

the LIPM with its CoP p held at the front sole's point nearest the capture point (where
the swing phase puts it) for the path's remaining time T, predicted again every step of
the swing, and OFFSET_M outward. After its touchdown Phase 2 damps the CoM with kd = M ω,
which brings it to rest at the capture point, between the feet. Sideways this is the
human side-step sequence (the medial first step, then the loaded foot stepping out),
forward a walking step past the front foot. It is taken only when it lands further from
the front ankle than the quiet second step would (trailing_step.WIDTH_M); nearer, Phase 2
still stops the body and the quiet step follows. The paper's double step is the quiet
one; the catch is a departure, made because the quiet step cannot absorb more momentum
than the first step alone (README "Stepping").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
from scipy.spatial import ConvexHull

from pushlab.control.support import clip_to_sole
from pushlab.control.trailing_step import WIDTH_M, FootPath, heading_axes, trailing_released
from pushlab.sim import queries as Q
from pushlab.sim.state import SimState

REACH_M = 0.8
"""The catch lands at most this far from the front foot's CoP (about the leg's length)."""
UNLOAD_S = 0.05
"""The trailing foot lifts when it is released (trailing_step.RELEASE_SHARE of the
weight, or off the floor), or this long after the catch began if the QP has not
unloaded it by then."""
OFFSET_M = 0.5 * WIDTH_M
"""The catch lands this far outward of the predicted capture point (half the quiet
step's width, 0.15 m), so that the feet straddle the CoM's path as in stance: on the capture
point itself, the diagonal feet left the CoM outside their polygon once Phase 2 had
stopped it behind the front foot."""
COP_MARGIN_M = 0.02
"""The front foot's CoP is kept this far inside its rear sole (heel to toe joint), as in the
first step's swing (stepping.STANCE_COP_MARGIN_M)."""


def omega_radps(state: SimState) -> float:
    """The LIPM's natural frequency sqrt(g / z) at the CoM's height [1/s]."""
    return float(np.sqrt(state.ix.gravity_mps2 / state.com[2]))


def capture_point_xy(state: SimState) -> np.ndarray:
    """The instantaneous capture point on the floor [m] (xy)."""
    return Q.capture_point(state.com, state.com_vel, state.ix.gravity_mps2)[:2]


def outside_support_m(state: SimState, point_xy: np.ndarray) -> float:
    """How far ``point_xy`` lies outside the convex hull of both feet's soles [m] (the
    largest facet distance; negative inside)."""
    corners = Q.sole_corners_m(state.model, state.data, np.concatenate(state.ix.foot_geoms))
    eq = ConvexHull(corners).equations
    return float((eq[:, :2] @ point_xy + eq[:, 2]).max())


def stance_cop_xy(state: SimState, front: int) -> np.ndarray:
    """The front foot's CoP during the catch: its rear sole's point nearest the capture
    point (the most the foot can brake the CoM with)."""
    return clip_to_sole(state, front, capture_point_xy(state), COP_MARGIN_M, state.ix.sole_mtp_x_m)


def catch_aim(state: SimState, front: int, duration_s: float, heading_rad: float) -> np.ndarray:
    """Where the trailing ankle goes [m] (xyz): its rear sole's centre on the capture point
    predicted for the end of a swing of ``duration_s`` (module docstring), at most REACH_M
    from the front CoP, moved OFFSET_M outward (the trailing foot's side of
    ``heading_rad``), at the front ankle's height.

    The sole's centre, not the ankle: the heel is only 5 cm behind the ankle, so a
    backward catch with the ankle on the capture point left the CoP 3 cm to stop the CoM
    with (backward 49 kg m/s: it crept over the heel and fell)."""
    return aim_past_capture_point(state, stance_cop_xy(state, front), duration_s, front, heading_rad)


def aim_past_capture_point(state: SimState, cop_xy: np.ndarray, duration_s: float, foot: int,
                           heading_rad: float, away_from_xy: np.ndarray | None = None) -> np.ndarray:
    """The swing ankle [m] (xyz) whose rear sole centre lies OFFSET_M past the capture
    point predicted ``duration_s`` ahead with the CoP at ``cop_xy``: outward of the heading
    on foot ``foot``'s side, or away from ``away_from_xy`` when given; the foot along the
    heading, at foot ``foot``'s ankle height."""
    xi = predicted_capture_point_xy(state, cop_xy, duration_s)
    ahead, outward = heading_axes(foot, heading_rad)
    if away_from_xy is not None:
        outward = (xi - away_from_xy) / max(float(np.linalg.norm(xi - away_from_xy)), 1e-9)
    return ankle_for_sole_centre(state, xi + OFFSET_M * outward, ahead, foot)


def ankle_for_sole_centre(state: SimState, sole_xy: np.ndarray, ahead_xy: np.ndarray,
                          level_with: int) -> np.ndarray:
    """The ankle position [m] (xyz) that puts a swing foot's rear sole centre at
    ``sole_xy`` with the foot along ``ahead_xy``, at foot ``level_with``'s ankle height."""
    ankle = sole_xy - state.ix.sole_centre_m[0] * ahead_xy
    return np.append(ankle, state.foot_position(level_with)[2])


def predicted_capture_point_xy(state: SimState, cop_xy: np.ndarray, duration_s: float) -> np.ndarray:
    """The LIPM capture point ``duration_s`` from now with the CoP held at ``cop_xy``,
    ξ(T) = p + (ξ(0) - p) e^{ωT} [m], at most REACH_M from p."""
    reach = (capture_point_xy(state) - cop_xy) * np.exp(omega_radps(state) * duration_s)
    length = float(np.linalg.norm(reach))
    if length > REACH_M:
        reach *= REACH_M / length
    return cop_xy + reach


def reaim(state: SimState, path: FootPath, aim_for: Callable[[float], np.ndarray]) -> FootPath:
    """``path`` aimed again, from now, at ``aim_for(time left)`` (:func:`catch_aim` for the
    double step): the front foot brakes the CoM harder than the LIPM's fixed CoP says
    (forward 60 kg m/s, a capture point 0.15 m short of the first prediction)."""
    left_s = max(0.0, path.start_s + path.duration_s - state.time_s)
    return replace(path, aim_m=aim_for(left_s))


def needs_catch(state: SimState, front: int, duration_s: float, heading_rad: float) -> bool:
    """At the first touchdown: the capture point is outside the support polygon and the
    catch would land further than WIDTH_M from the front ankle."""
    if outside_support_m(state, capture_point_xy(state)) <= 0.0:
        return False
    aim = catch_aim(state, front, duration_s, heading_rad)
    return float(np.linalg.norm(aim[:2] - state.foot_position(front)[:2])) > WIDTH_M


def ready_to_lift(state: SimState, front: int, since_s: float) -> bool:
    """The trailing foot is released (:func:`trailing_step.trailing_released`: light or
    off the floor), or UNLOAD_S has passed since ``since_s``."""
    return trailing_released(state, front) or state.time_s - since_s >= UNLOAD_S
