"""What a recording says in words and marks: the verdict, readable event lines, footsteps.

Both loggers read these from a finished trial, so the rerun and MCAP files tell the same
story: the verdict (docs/design.md "The verdict") with the moment it became known, the strategy's
events with rounded numbers, and the footsteps planned (the swing ankle's aim; the capture
point at touchdown) beside the ones taken (the rear sole's centre, as in the trial record).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from pushlab.sim.outcome import PELVIS_LOW_FRACTION
from pushlab.sim.queries import capture_point
from pushlab.trials.run import TrialResult

_DECIMALS = 3


@dataclass(frozen=True)
class Verdict:
    time_s: float
    """When the verdict was known: the fall became certain, or the CoM came to rest."""
    recovered: bool
    short: str
    """A few words for a recording's name: ``recovered`` or ``FELL (pelvis_low)``."""
    text: str
    level: str
    """TextLog level: INFO when recovered, ERROR for a fall, WARN for other failures."""


@dataclass(frozen=True)
class Line:
    time_s: float
    name: str
    text: str
    level: str


FootstepKind = Literal["aim", "capture_point", "actual"]


@dataclass(frozen=True)
class Footstep:
    time_s: float
    kind: FootstepKind
    label: str
    position_m: np.ndarray
    """On the ground (z = 0)."""


def _fall_time_s(result: TrialResult) -> float:
    """First step a non-foot geom touches the floor or the pelvis is low (outcome.classify)."""
    ep = result.episode
    non_foot = ep.contact_step[ep.info.foot_side_of_geom(ep.contact_geom) < 0]
    low = np.flatnonzero(ep.pelvis_z_m < PELVIS_LOW_FRACTION * ep.info.standing_pelvis_z_m)
    firsts = ([int(non_foot.min())] if len(non_foot) else []) + ([int(low[0])] if len(low) else [])
    return float(ep.time_s[min(firsts, default=ep.n_steps - 1)])


def verdict(result: TrialResult) -> Verdict:
    """The trial's verdict and the time it was known."""
    out, spec, end_s = result.outcome, result.spec, float(result.episode.time_s[-1])
    steps = f"{out.steps_taken} step{'s' if out.steps_taken != 1 else ''}"
    touchdowns = f"{out.steps_taken} touchdown{'s' if out.steps_taken != 1 else ''}"
    if out.recovered:
        settle = out.time_to_settle_s or 0.0
        return Verdict(spec.push.end_s + settle, True, "recovered",
                       f"RECOVERED: {steps}, at rest {settle:.2f} s after the push ended", "INFO")
    reason = out.failure_reason or "unknown"
    if reason in ("non_foot_contact", "pelvis_low"):
        return Verdict(_fall_time_s(result), False, f"FELL ({reason})",
                       f"FELL: {reason.replace('_', ' ')} ({touchdowns})", "ERROR")
    return Verdict(end_s, False, f"FAILED ({reason})",
                   f"FAILED: {reason.replace('_', ' ')} ({touchdowns})", "WARN")


def rounded(x: object) -> object:
    """A copy with every float rounded to 3 decimals (numpy to Python)."""
    if isinstance(x, dict):
        return {k: rounded(v) for k, v in x.items()}
    if isinstance(x, list | tuple | np.ndarray):
        return [rounded(v) for v in x]
    if isinstance(x, float | np.floating):
        return round(float(x), _DECIMALS) + 0.0 if math.isfinite(x) else None
    return x.item() if isinstance(x, np.generic) else x


def _vec(v: object) -> str:
    return "(" + ", ".join(f"{c:.{_DECIMALS}f}" for c in np.asarray(v, dtype=float)) + ")"


def _describe(name: str, data: dict, result: TrialResult, time_s: float) -> str:
    if name == "push_start":
        return (f"push: {data['force_n']:g} N toward {data['direction_deg']:g} deg "
                f"for {result.spec.push.duration_s:g} s")
    if name == "touchdown":
        ep = result.episode
        k = min(int(np.searchsorted(ep.time_s, time_s)), ep.n_steps - 1)
        sole = ep.sole_pos_m[k, 0 if data["side"] == "left" else 1]
        return f"touchdown: {data['side']} foot, step {data['step']}, sole at {_vec(sole)} m"
    parts = []
    for key, value in rounded(data).items():  # type: ignore[union-attr]
        parts.append(f"{key}={_vec(value) if isinstance(value, list) else value}")
    return f"{name}: {' '.join(parts)}" if parts else name


def event_lines(result: TrialResult) -> list[Line]:
    """The strategy's and the protocol's events as readable lines, then the verdict."""
    lines = [Line(t, name, _describe(name, data, result, t), "INFO")
             for t, name, data in result.episode.events]
    v = verdict(result)
    lines.append(Line(v.time_s, "verdict", v.text, v.level))
    return sorted(lines, key=lambda line: line.time_s)


def _ground(p: object) -> np.ndarray:
    out = np.zeros(3)
    out[:2] = np.asarray(p, dtype=float)[:2]
    return out


def footsteps(result: TrialResult) -> list[Footstep]:
    """Planned aims (from ``trailing_aim`` / ``crossover_aim`` events), the capture point at
    each touchdown and the touchdowns themselves, in time order."""
    ep = result.episode
    out = [Footstep(t, "aim", f"aim {i + 1}", _ground(d["position_m"]))
           for i, (t, d) in enumerate((t, d) for t, n, d in ep.events
                                      if n in ("trailing_aim", "crossover_aim"))]
    for i, td in enumerate(result.outcome.touchdowns):
        k = min(int(np.searchsorted(ep.time_s, td.time_s)), ep.n_steps - 1)
        cp = capture_point(ep.com_m[k], ep.com_vel_mps[k], ep.info.gravity_mps2)
        out.append(Footstep(td.time_s, "capture_point", f"CP {i + 1}", _ground(cp)))
        out.append(Footstep(td.time_s, "actual", f"step {i + 1}",
                            _ground(td.position_m)))
    return sorted(out, key=lambda f: f.time_s)
