"""The Phase 3 kinematic planner (paper IV-B): an upright pose over the current feet.

"A kinematic planner calculates desired ankle and hip angles, based on the current foot
configuration and straightened knees." The pelvis is placed upright (no pitch or roll,
the feet's mean heading) above the midpoint of the two ankles, as high as the farther
leg reaches with a straight knee; the nearer leg bends its knee just enough to reach its
foot. Hip flexion/abduction point each leg at its ankle, and the ankles undo the leg's
tilt so the soles stay flat. Arms, trunk and neck keep the quiescent stance pose. The
stepping controllers servo the soles level in the world in Phase 3 instead of using this
pose's ankle angles (``LEVEL_FEET_PHASES`` in :mod:`pushlab.control.stepping`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pushlab.model import names as N
from pushlab.model.builder import segment_geometry
from pushlab.model.params import HumanoidParams


@dataclass(frozen=True)
class UprightPose:
    """Joint targets [rad] (JOINT_NAMES keys) and the pelvis pose they put the body in."""

    joints: dict[str, float]
    pelvis_pos_m: np.ndarray
    pelvis_yaw_rad: float


def _rot(axis: int, angle: float) -> np.ndarray:
    """Rotation by ``angle`` about the x (0), y (1) or z (2) axis."""
    c, s = math.cos(angle), math.sin(angle)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    r = np.eye(3)
    r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
    return r


def _flat_foot_ankle(shank_rot: np.ndarray, left: bool) -> tuple[float, float]:
    """Ankle flexion (about +y) and inversion that make the sole level under ``shank_rot``.

    The foot turns by R_y(flex) R_x(∓inv) (inversion is about -x on the left, +x on the
    right); its up axis must be the world's: with u = shank_rotᵀ ẑ, flex = atan2(u_x, u_z)
    and inv = ±asin(u_y).
    """
    u = shank_rot.T @ np.array([0.0, 0.0, 1.0])
    inv = math.asin(float(np.clip(u[1] if left else -u[1], -1.0, 1.0)))
    return math.atan2(u[0], u[2]), inv


def upright_pose(params: HumanoidParams, ankles_m: np.ndarray, feet_yaw_rad: np.ndarray,
                 base: dict[str, float]) -> UprightPose:
    """The Phase 3 pose for ankle positions (2, 3) [left, right] and foot headings (2,)."""
    geo = segment_geometry(params)
    thigh, shank = geo.length_m["thigh"], geo.length_m["shank"]
    reach = thigh + shank
    yaw = float(np.mean(feet_yaw_rad))
    rot = _rot(2, yaw)
    hips_local = np.array([[0.0, params.hip_half_width_m, 0.0],
                           [0.0, -params.hip_half_width_m, 0.0]])
    mid = ankles_m.mean(axis=0)
    heights = []
    for side in (0, 1):
        horiz = ankles_m[side, :2] - (mid[:2] + (rot @ hips_local[side])[:2])
        heights.append(ankles_m[side, 2] + math.sqrt(max(reach ** 2 - horiz @ horiz, 0.0)))
    pelvis = np.array([mid[0], mid[1], min(heights)])
    joints = dict(base)
    for side, name in enumerate(N.SIDES):
        hip = pelvis + rot @ hips_local[side]
        leg = rot.T @ (ankles_m[side] - hip)
        dist = float(np.linalg.norm(leg))
        d = leg / dist
        abd = math.asin(float(np.clip(d[1] if name == "left" else -d[1], -1, 1)))
        flex = math.atan2(d[0], -d[2])
        knee = 0.0
        if dist < reach - 1e-9:
            alpha = math.acos(np.clip((thigh ** 2 + dist ** 2 - shank ** 2) / (2 * thigh * dist), -1, 1))
            inner = math.acos(np.clip((thigh ** 2 + shank ** 2 - dist ** 2) / (2 * thigh * shank), -1, 1))
            flex += alpha
            knee = math.pi - inner
        foot_yaw = float(feet_yaw_rad[side]) - yaw
        left = name == "left"
        sign = 1.0 if left else -1.0
        shank_rot = (rot @ _rot(1, -flex) @ _rot(0, sign * abd) @ _rot(2, foot_yaw)
                     @ _rot(1, knee))
        ankle_flex, ankle_inv = _flat_foot_ankle(shank_rot, left)
        joints |= {N.side_name(name, "hip_flex"): flex, N.side_name(name, "hip_abd"): abd,
                   N.side_name(name, "hip_rot"): sign * foot_yaw,
                   N.side_name(name, "knee"): knee, N.side_name(name, "ankle_flex"): ankle_flex,
                   N.side_name(name, "ankle_inv"): ankle_inv, N.side_name(name, "toe"): 0.0}
    return UprightPose(joints, pelvis, yaw)
