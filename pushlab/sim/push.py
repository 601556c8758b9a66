"""Push primitives (docs/design.md push protocol): a force pulse at the chest, a velocity kick."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np

from pushlab.sim.index import ModelIndex

PushKind = Literal["force", "kick"]


@dataclass(frozen=True)
class PushSpec:
    """A horizontal push. ``direction_deg`` is where the force points, CCW from +x.

    ``force`` applies ``force_n`` at the chest site for ``duration_s``; ``kick`` adds the
    same impulse at once as a uniform velocity change ΔP / M of the whole body (a
    mass-independent push model). ``start_s`` is trial time.
    """

    direction_deg: float
    force_n: float
    duration_s: float = 0.2
    start_s: float = 0.2
    kind: PushKind = "force"

    def __post_init__(self) -> None:
        if not math.isfinite(self.direction_deg):
            raise ValueError(f"direction_deg must be finite, got {self.direction_deg}")
        if not (math.isfinite(self.force_n) and self.force_n >= 0):
            raise ValueError(f"force_n must be >= 0, got {self.force_n}")
        if not (math.isfinite(self.duration_s) and self.duration_s > 0):
            raise ValueError(f"duration_s must be > 0, got {self.duration_s}")
        if self.kind not in ("force", "kick"):
            raise ValueError(f"push kind must be 'force' or 'kick', got {self.kind!r}")

    @property
    def impulse_kgms(self) -> float:
        """ΔP = force · duration [kg m/s]."""
        return self.force_n * self.duration_s

    @property
    def end_s(self) -> float:
        return self.start_s + self.duration_s

    @property
    def unit(self) -> np.ndarray:
        """Horizontal unit vector of the force."""
        a = math.radians(self.direction_deg)
        return np.array([math.cos(a), math.sin(a), 0.0])

    def mirrored(self) -> PushSpec:
        """The same push reflected through the sagittal plane (y -> -y)."""
        return PushSpec(-self.direction_deg, self.force_n, self.duration_s, self.start_s,
                        self.kind)


def polar_force(fx_n: float, fy_n: float) -> tuple[float, float]:
    """(direction [deg] CCW from +x, magnitude [N]) of a horizontal force's components;
    the direction rounded to 1e-9 deg, so a force grid's pushes keep stable trial ids."""
    return round(math.degrees(math.atan2(fy_n, fx_n)), 9), math.hypot(fx_n, fy_n)


STEP_SNAP = 1e-9
"""A step share within this of 0 or 1 is 0 or 1: the step grid ``k * dt`` and the pulse's
ends differ by rounding only (a pulse of whole steps on the grid covers whole steps)."""


def step_share(push: PushSpec, step_start_s: float, dt_s: float) -> float:
    """The fraction of the step ``[step_start_s, step_start_s + dt_s)`` the force pulse
    covers. Scaling the step's force by it makes the steps deliver exactly
    ``force_n * duration_s``, also for a pulse that is not a whole number of steps (its
    last, or first, step gets the partial share)."""
    overlap = min(step_start_s + dt_s, push.end_s) - max(step_start_s, push.start_s)
    share = min(max(overlap / dt_s, 0.0), 1.0)
    return 0.0 if share < STEP_SNAP else 1.0 if share > 1.0 - STEP_SNAP else share


def apply_push(push: PushSpec, model: mujoco.MjModel, data: mujoco.MjData, ix: ModelIndex,
               step_start_s: float, dt_s: float) -> np.ndarray:
    """Set this step's push on ``data`` and return the chest force [N] (zeros when off).

    A force pulse is the world wrench at the thorax CoM equivalent to the force at the
    chest site: f and (p_site - p_com) × f, scaled by the step's
    :func:`step_share`. A kick changes the root's linear velocity once, at the step
    containing ``start_s``.
    """
    data.xfrc_applied[ix.thorax_body] = 0.0
    if push.kind == "kick":
        if step_start_s <= push.start_s < step_start_s + dt_s:
            data.qvel[0:3] += push.unit * push.impulse_kgms / ix.total_mass_kg
        return np.zeros(3)
    share = step_share(push, step_start_s, dt_s)
    if share == 0.0:
        return np.zeros(3)
    force = (push.force_n * share if share < 1.0 else push.force_n) * push.unit
    lever = data.site_xpos[ix.chest_site] - data.xipos[ix.thorax_body]
    data.xfrc_applied[ix.thorax_body, :3] = force
    data.xfrc_applied[ix.thorax_body, 3:] = np.cross(lever, force)
    return force


def apply_pushes(pushes: Sequence[PushSpec], model: mujoco.MjModel, data: mujoco.MjData,
                 ix: ModelIndex, step_start_s: float, dt_s: float) -> np.ndarray:
    """:func:`apply_push` for several pushes at once (pushes during the gait, paper IV-C):
    the wrenches of the active ones add up; returns their summed chest force [N]."""
    if len(pushes) == 1:
        return apply_push(pushes[0], model, data, ix, step_start_s, dt_s)
    total, wrench = np.zeros(3), np.zeros(6)
    for push in pushes:
        total += apply_push(push, model, data, ix, step_start_s, dt_s)
        wrench += data.xfrc_applied[ix.thorax_body]
    data.xfrc_applied[ix.thorax_body] = wrench
    return total
