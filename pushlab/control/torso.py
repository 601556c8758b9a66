"""Holding the pelvis upright in the world frame through the stance hip (FIELD-NOTES).

"Hold the torso in the world frame, not relative to the pelvis: the stance hip's torque is
what is left after the torso and swing hip torques (τ_stance = -τ_torso - τ_swing)." The
pelvis orientation error to upright (a rotation vector) and its angular velocity give a
world torque τ_w = kp e - kd ω that the pelvis must receive; every joint attached to the
pelvis pushes on it with minus its torque along its axis, so the stance hip's three
joint torques solve A τ = -(τ_w + τ_swing + τ_waist), A's columns being the stance hip
axes.
"""

from __future__ import annotations

import mujoco
import numpy as np

from pushlab.model import names as N
from pushlab.sim.state import SimState

KP_NM_PER_RAD = 1200.0
KD_NMS_PER_RAD = 120.0


def _rotation_error(current_wxyz: np.ndarray, yaw_rad: float) -> np.ndarray:
    """Rotation vector taking the current orientation to upright with heading ``yaw_rad``."""
    target = np.array([np.cos(yaw_rad / 2), 0.0, 0.0, np.sin(yaw_rad / 2)])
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


def stance_hip_torques(state: SimState, tau: np.ndarray, stance: str, yaw_rad: float) -> np.ndarray:
    """Replace the stance hip's entries of ``tau`` so the pelvis is held upright."""
    d, ix = state.data, state.ix
    body = ix.pelvis_body
    err = _rotation_error(d.xquat[body], yaw_rad)
    omega = d.cvel[body, :3]
    tau_w = KP_NM_PER_RAD * err - KD_NMS_PER_RAD * omega
    axes = d.xaxis[ix.joint_slice]
    stance_idx = [ix.joint_index(N.side_name(stance, j)) for j in ("hip_flex", "hip_abd", "hip_rot")]
    swing = "left" if stance == "right" else "right"
    others = [ix.joint_index(N.side_name(swing, j)) for j in ("hip_flex", "hip_abd", "hip_rot")]
    others += [ix.joint_index(j) for j in ("waist_flex", "waist_lat", "waist_rot")]
    reaction = axes[others].T @ tau[others]
    out = tau.copy()
    out[stance_idx] = np.linalg.solve(axes[stance_idx].T, -(tau_w + reaction))
    return out
