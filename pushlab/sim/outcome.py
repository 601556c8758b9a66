"""The verdict of a trial, exactly as docs/design.md defines "recovered".

Within ``settle_s`` after the push ends: no geom but the feet ever touches the ground,
the pelvis never drops below 70 % of its standing height, and at the end the horizontal
CoM speed is under 0.05 m/s and the trunk is within 20° of upright. In-place strategies
must also keep both feet where they were (no lift-off, slide under 3 cm, read at the
centre of the sole so that a foot rolling onto an edge or its toes is not a slide); stepping
strategies must take exactly their number of steps (a single step is one touchdown).
A touchdown counts if the other foot was down during the swing (both feet in the air is
the body thrown, not a step) and until the fall (the first non-foot contact or low pelvis):
feet that hit the floor as the body goes down are not steps; ``stepping_foot`` is the first foot to lift
of a trial that took a step, None for one that took none.

:func:`classify` is a pure function of a :class:`Trace`, so the verdict can be re-derived
from any log that holds these arrays (the MCAP test does exactly that).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

PELVIS_LOW_FRACTION = 0.70
SETTLED_COM_SPEED_MPS = 0.05
UPRIGHT_TILT_DEG = 20.0
IN_PLACE_SLIDE_M = 0.03
LIFTOFF_MIN_S = 0.02
"""A foot must be off the floor this long for its landing to count as a step."""

FAILURE_REASONS = ("sim_unstable", "non_foot_contact", "pelvis_low", "not_settled", "stepped",
                   "wrong_step_count")


@dataclass(frozen=True)
class Trace:
    """The arrays the verdict is computed from (step-indexed unless stated)."""

    time_s: np.ndarray
    pelvis_z_m: np.ndarray
    com_vel_mps: np.ndarray
    torso_up_z: np.ndarray
    sole_pos_m: np.ndarray
    """(T, 2, 3): left and right rear soles' bottom centres (:attr:`Episode.sole_pos_m`);
    a foot's slide and its touchdown position are read here."""
    contact_step: np.ndarray
    contact_foot_side: np.ndarray
    """Per floor contact: 0 left foot, 1 right foot, -1 any other geom."""
    push_start_s: float
    push_end_s: float
    """When the last push ends (a trial may carry several): the verdict is judged after it."""
    standing_pelvis_z_m: float
    in_place: bool
    unstable: bool
    required_steps: int | None = None
    """Touchdowns a success must have (a single-step recovery takes exactly one); None: any."""


@dataclass(frozen=True)
class Touchdown:
    time_s: float
    side: str
    position_m: tuple[float, float, float]


@dataclass(frozen=True)
class Outcome:
    recovered: bool
    failure_reason: str | None
    time_to_settle_s: float | None
    steps_taken: int
    stepping_foot: str | None
    max_foot_displacement_m: float
    touchdowns: tuple[Touchdown, ...] = field(default_factory=tuple)


def _first_time(mask: np.ndarray, time_s: np.ndarray) -> float:
    idx = np.flatnonzero(mask)
    return float(time_s[idx[0]]) if len(idx) else math.inf


def _foot_down(trace: Trace) -> np.ndarray:
    """(T, 2) bool: each foot touches the floor at each step."""
    down = np.zeros((len(trace.time_s), 2), dtype=bool)
    for side in (0, 1):
        steps = trace.contact_step[trace.contact_foot_side == side]
        down[np.unique(steps).astype(int), side] = True
    return down


def _touchdowns(trace: Trace, down: np.ndarray) -> tuple[list[Touchdown], str | None]:
    """Landings after a lift-off of at least LIFTOFF_MIN_S while the other foot was down
    (both feet in the air is the body thrown, not a step), and the first foot to lift.

    A lift-off is a run of samples with the foot off; it lasts from its first sample to
    the next sample (the landing), so it is measured in time whatever the sampling."""
    t = trace.time_s
    after = np.flatnonzero(t >= trace.push_start_s)
    touchdowns: list[Touchdown] = []
    first_lift = (math.inf, None)
    for side, name in ((0, "left"), (1, "right")):
        off = np.zeros(len(t) + 1, dtype=bool)
        off[after] = ~down[after, side]
        edges = np.flatnonzero(np.diff(np.concatenate([[False], off]).astype(np.int8)))
        for start, end in zip(edges[0::2].tolist(), edges[1::2].tolist(), strict=False):
            lands = end < len(t)
            end_s = t[end] if lands else t[-1] + (t[-1] - t[-2] if len(t) > 1 else 0.0)
            if end_s - t[start] < LIFTOFF_MIN_S - 1e-9:
                continue
            if t[start] < first_lift[0]:
                first_lift = (float(t[start]), name)
            if lands and down[start:end, 1 - side].any():
                sole = tuple(map(float, trace.sole_pos_m[end, side]))
                touchdowns.append(Touchdown(float(t[end]), name, sole))
    touchdowns.sort(key=lambda td: td.time_s)
    return touchdowns, first_lift[1]


def _time_to_settle(t: np.ndarray, still: np.ndarray, push_end_s: float) -> float | None:
    """Time after the push ends from which the CoM stays still to the end (None if never)."""
    if len(t) == 0 or not still[-1] or t[-1] < push_end_s:
        return None
    moving = np.flatnonzero((t >= push_end_s) & ~still)
    return float(t[moving[-1] + 1] - push_end_s) if len(moving) else 0.0


def classify(trace: Trace) -> Outcome:
    """The outcome of a trial from its trace (docs/design.md "Recovered")."""
    t = trace.time_s
    feet0 = trace.sole_pos_m[np.searchsorted(t, trace.push_start_s).clip(0, len(t) - 1)]
    slide = np.linalg.norm(trace.sole_pos_m[:, :, :2] - feet0[None, :, :2], axis=2)
    max_disp = float(slide[t >= trace.push_start_s].max(initial=0.0))
    down = _foot_down(trace)
    non_foot = trace.contact_step[trace.contact_foot_side < 0]
    t_non_foot = float(t[int(non_foot.min())]) if len(non_foot) else math.inf
    t_low = _first_time(trace.pelvis_z_m < PELVIS_LOW_FRACTION * trace.standing_pelvis_z_m, t)
    t_fall = min(t_non_foot, t_low)
    touchdowns, first_lift = _touchdowns(trace, down)
    touchdowns = [td for td in touchdowns if td.time_s < t_fall]
    stepping_foot = first_lift if touchdowns else None
    speed = np.linalg.norm(trace.com_vel_mps[:, :2], axis=1)
    still = speed < SETTLED_COM_SPEED_MPS
    time_to_settle = _time_to_settle(t, still, trace.push_end_s)

    def done(reason: str | None) -> Outcome:
        return Outcome(reason is None, reason, time_to_settle if reason is None else None,
                       len(touchdowns), stepping_foot, max_disp, tuple(touchdowns))

    if trace.unstable or not np.all(np.isfinite(trace.pelvis_z_m)):
        return done("sim_unstable")
    if math.isfinite(t_fall):
        return done("non_foot_contact" if t_non_foot <= t_low else "pelvis_low")
    upright = trace.torso_up_z[-1] >= math.cos(math.radians(UPRIGHT_TILT_DEG))
    if not (still[-1] and upright and t[-1] >= trace.push_end_s):
        return done("not_settled")
    if trace.in_place:
        lifted = ~down[t >= trace.push_start_s].all()
        if lifted or max_disp >= IN_PLACE_SLIDE_M:
            return done("stepped")
    if trace.required_steps is not None and len(touchdowns) != trace.required_steps:
        return done("wrong_step_count")
    return done(None)
