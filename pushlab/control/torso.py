"""Holding the pelvis upright in the world frame through the stance hip (FIELD-NOTES).

"Hold the torso in the world frame, not relative to the pelvis: the stance hip's torque is
what is left after the torso and swing hip torques (τ_stance = -τ_torso - τ_swing)." The
pelvis orientation error to upright (a rotation vector) and its angular velocity give a
world torque τ_w = kp e - kd ω that the pelvis must receive; every joint attached to the
pelvis pushes on it with minus its torque along its axis, so the stance hip's three
joint torques solve A τ = -(τ_w + τ_swing + τ_waist), A's columns being the stance hip
axes.

Departure (FIELD-NOTES give no detail): the other joints' torques enter the reaction as
the actuators will deliver them, i.e. clipped to their limits, and a stance hip solution
beyond its limits is scaled down as a whole rather than clipped per joint. Per-joint
clipping of a solution over non-orthogonal hip axes turns a pitch demand into a spurious
yaw torque that spins the stance foot on the floor. For the same reason the stance hip's
rotation torque is capped at STANCE_YAW_NM, about what the friction of a flat loaded sole
can hold (μ N times the sole's half length); the pelvis then yields in yaw to the swing
leg's reaction instead of the foot spinning.
"""

from __future__ import annotations

import mujoco
import numpy as np

from pushlab.model import names as N
from pushlab.sim.state import SimState

KP_NM_PER_RAD = np.array([300.0, 1200.0, 300.0])
"""Pelvis hold stiffness about the heading frame's (roll, pitch, yaw) axes. Roll is soft:
with the CoM 0.19 m medial of the stance foot the body must tip toward the swing side as
a whole, and a stiff roll hold makes the stance leg push its foot outward (a lateral
hip-strategy force that speeds the fall and slides the foot)."""
KD_NMS_PER_RAD = 0.1 * KP_NM_PER_RAD
STANCE_YAW_NM = 40.0
"""Cap on the stance hip's rotation torque (the floor's yaw friction limit)."""


def _rotation_error(current_wxyz: np.ndarray, yaw_rad: float, pitch_rad: float = 0.0) -> np.ndarray:
    """Rotation vector taking the current orientation to heading ``yaw_rad``, no roll and
    a forward pitch of ``pitch_rad``."""
    yaw_q = np.array([np.cos(yaw_rad / 2), 0.0, 0.0, np.sin(yaw_rad / 2)])
    pitch_q = np.array([np.cos(pitch_rad / 2), 0.0, np.sin(pitch_rad / 2), 0.0])
    target = np.zeros(4)
    mujoco.mju_mulQuat(target, yaw_q, pitch_q)
    inv = np.zeros(4)
    mujoco.mju_negQuat(inv, current_wxyz)
    diff = np.zeros(4)
    mujoco.mju_mulQuat(diff, target, inv)
    err = np.zeros(3)
    mujoco.mju_quat2Vel(err, diff, 1.0)
    return err


def pelvis_yaw(state: SimState) -> float:
    """Heading of the pelvis's x axis [rad]."""
    x = state.data.xmat[state.ix.pelvis_body].reshape(3, 3)[:, 0]
    return float(np.arctan2(x[1], x[0]))


def stance_hip_torques(state: SimState, tau: np.ndarray, stance: str, yaw_rad: float,
                       pitch_rad: float = 0.0) -> np.ndarray:
    """Replace the stance hip's entries of ``tau`` so the pelvis is held level in roll at
    heading ``yaw_rad`` and pitch ``pitch_rad`` (e.g. the quiescent stance's pitch)."""
    d, ix = state.data, state.ix
    body = ix.pelvis_body
    err = _rotation_error(d.xquat[body], yaw_rad, pitch_rad)
    omega = d.cvel[body, :3]
    c, s_ = np.cos(yaw_rad), np.sin(yaw_rad)
    to_heading = np.array([[c, s_, 0.0], [-s_, c, 0.0], [0.0, 0.0, 1.0]])
    tau_w = to_heading.T @ (KP_NM_PER_RAD * (to_heading @ err) - KD_NMS_PER_RAD * (to_heading @ omega))
    axes = d.xaxis[ix.joint_slice]
    stance_idx = [ix.joint_index(N.side_name(stance, j)) for j in ("hip_flex", "hip_abd", "hip_rot")]
    swing = "left" if stance == "right" else "right"
    others = [ix.joint_index(N.side_name(swing, j)) for j in ("hip_flex", "hip_abd", "hip_rot")]
    others += [ix.joint_index(j) for j in ("waist_flex", "waist_lat", "waist_rot")]
    limit = ix.torque_limit
    reaction = axes[others].T @ np.clip(tau[others], -limit[others], limit[others])
    demand = -(tau_w + reaction)
    a = axes[stance_idx].T
    hip = np.linalg.solve(a, demand)
    hip[2] = float(np.clip(hip[2], -STANCE_YAW_NM, STANCE_YAW_NM))
    hip[:2] = np.linalg.lstsq(a[:, :2], demand - a[:, 2] * hip[2], rcond=None)[0]
    over = float(np.max(np.abs(hip[:2]) / limit[stance_idx[:2]]))
    hip[:2] /= max(1.0, over)
    out = tau.copy()
    out[stance_idx] = hip
    return out


def heading_tilt(state: SimState, body: int) -> tuple[float, float]:
    """A body's (pitch, roll) [rad] in its heading frame: the rotations about the heading
    frame's y (nose down positive) and x axes that tilt its z axis from vertical."""
    frame = state.data.xmat[body].reshape(3, 3)
    yaw = float(np.arctan2(frame[1, 0], frame[0, 0]))
    c, s = np.cos(yaw), np.sin(yaw)
    zx, zy, zz = c * frame[0, 2] + s * frame[1, 2], -s * frame[0, 2] + c * frame[1, 2], frame[2, 2]
    return float(np.arctan2(zx, zz)), float(np.arctan2(-zy, zz))
