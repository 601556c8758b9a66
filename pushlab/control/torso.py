"""Holding the pelvis upright in the world frame through the stance hip (as SIMBICON does,
Yin, Loken & van de Panne 2007).

"Hold the torso in the world frame, not relative to the pelvis: the stance hip's torque is
what is left after the torso and swing hip torques (τ_stance = -τ_torso - τ_swing)." The
pelvis orientation error to upright (a rotation vector) and its angular velocity give a
world torque τ_w = kp e - kd ω that the pelvis must receive; every joint attached to the
pelvis pushes on it with minus its torque along its axis, so the stance hip's three
joint torques solve A τ = -(τ_w + τ_swing + τ_waist), A's columns being the stance hip
axes.

Departure (SIMBICON gives no detail): the other joints' torques enter the reaction as
the actuators will deliver them, i.e. clipped to their limits, and a stance hip solution
beyond its limits is scaled down as a whole rather than clipped per joint. Per-joint
clipping of a solution over non-orthogonal hip axes turns a pitch demand into a spurious
yaw torque that spins the stance foot on the floor. For the same reason the stance hip's
rotation torque is capped at STANCE_YAW_NM, about what the friction of a loaded foot on
its toes can hold, and the yaw it cannot deliver goes to the waist rotation (the trunk
counter-rotates, suggestion of the previous round) rather than the stance foot spinning.
:func:`support_hip_torques` shares the hold over both hips by load share (Phase 2).
"""

from __future__ import annotations

import mujoco
import numpy as np

from pushlab.model import names as N
from pushlab.sim.state import SimState

KP_NM_PER_RAD = np.array([150.0, 1200.0, 300.0])
"""Pelvis hold stiffness about the heading frame's (roll, pitch, yaw) axes. Roll is soft:
with the CoM 0.19 m medial of the stance foot the body must tip toward the swing side as
a whole, and a stiff roll hold makes the stance leg push its foot outward (a lateral
hip-strategy force that speeds the fall and slides the foot). 150 (was 300) measured
better on forward single-step grids; the KD is kp / 10."""
STANCE_YAW_NM = 10.0
"""Cap on the stance hip's rotation torque (the floor's yaw friction limit). A pushed
stance foot is on its toes during the swing (2-5 contacts near the toe joint), where
40 N*m spun it 30-50° and slid it 0.15 m outward; with 10 N*m it stays within a few
degrees and the pelvis's yaw demand goes to the waist (WAIST_YAW_SHARE)."""
WAIST_YAW_SHARE = 1.0
"""Share of the pelvis yaw demand beyond the hips' cap that the waist rotation takes."""


def rotation_error(current_wxyz: np.ndarray, yaw_rad: float, pitch_rad: float = 0.0,
                   roll_rad: float = 0.0) -> np.ndarray:
    """Rotation vector taking the current orientation to heading ``yaw_rad``, a forward
    pitch of ``pitch_rad`` and a roll of ``roll_rad`` about the pitched x axis (the
    senses of :func:`heading_tilt`; level by default)."""
    target = _target_quat(yaw_rad, pitch_rad)
    if roll_rad:
        rolled = np.zeros(4)
        mujoco.mju_mulQuat(rolled, target, np.array([np.cos(roll_rad / 2), np.sin(roll_rad / 2), 0.0, 0.0]))
        target = rolled
    inv = np.zeros(4)
    mujoco.mju_negQuat(inv, current_wxyz)
    diff = np.zeros(4)
    mujoco.mju_mulQuat(diff, target, inv)
    err = np.zeros(3)
    mujoco.mju_quat2Vel(err, diff, 1.0)
    return err


_LAST_TARGET: list = [None, None]
"""The last (yaw, pitch) asked of :func:`_target_quat` and its quaternion: a controller
holds one heading and pitch over many steps."""


def _target_quat(yaw_rad: float, pitch_rad: float) -> np.ndarray:
    """The orientation at heading ``yaw_rad`` with forward pitch ``pitch_rad``, no roll."""
    key = (yaw_rad, pitch_rad)
    if _LAST_TARGET[0] != key:
        yaw_q = np.array([np.cos(yaw_rad / 2), 0.0, 0.0, np.sin(yaw_rad / 2)])
        pitch_q = np.array([np.cos(pitch_rad / 2), 0.0, np.sin(pitch_rad / 2), 0.0])
        target = np.zeros(4)
        mujoco.mju_mulQuat(target, yaw_q, pitch_q)
        _LAST_TARGET[:] = [key, target]
    return _LAST_TARGET[1]


def body_yaw(state: SimState, body: int) -> float:
    """Heading of a body's x axis [rad]."""
    frame = state.data.xmat[body]
    return float(np.arctan2(frame[3], frame[0]))


def pelvis_yaw(state: SimState) -> float:
    """Heading of the pelvis's x axis [rad]."""
    return body_yaw(state, state.ix.pelvis_body)


def stance_hip_torques(state: SimState, tau: np.ndarray, stance: str, yaw_rad: float,
                       pitch_rad: float = 0.0, roll_rad: float = 0.0) -> np.ndarray:
    """Replace the stance hip's entries of ``tau`` so the pelvis is held at heading
    ``yaw_rad``, pitch ``pitch_rad`` (e.g. the quiescent stance's pitch) and roll
    ``roll_rad`` (level by default)."""
    shares = (1.0, 0.0) if stance == "left" else (0.0, 1.0)
    return support_hip_torques(state, tau, shares, yaw_rad, pitch_rad, roll_rad=roll_rad)


def support_hip_torques(state: SimState, tau: np.ndarray, shares: tuple[float, float],
                        yaw_rad: float, pitch_rad: float = 0.0,
                        kp: np.ndarray = KP_NM_PER_RAD,
                        waist_yaw_share: float = WAIST_YAW_SHARE,
                        yaw_cap_nm: float = STANCE_YAW_NM, roll_rad: float = 0.0) -> np.ndarray:
    """The pelvis hold shared by the loaded hips: hip f (left, right) delivers
    ``shares[f]`` of the pelvis's demand (a hip with share 0 is a swing hip, its torque
    part of the reaction). Each hip's rotation torque is capped at its share of
    ``yaw_cap_nm`` (friction follows the load); the yaw left over is put on the waist
    rotation (``waist_yaw_share`` of it), so the trunk counter-rotates instead of the
    stance foot spinning. ``kp`` is the (roll, pitch, yaw) stiffness, kd = kp / 10;
    ``roll_rad`` the pelvis's roll target (:func:`rotation_error`).
    """
    d, ix = state.data, state.ix
    body = ix.pelvis_body
    err = rotation_error(d.xquat[body], yaw_rad, pitch_rad, roll_rad)
    omega = d.cvel[body, :3]
    c, s_ = np.cos(yaw_rad), np.sin(yaw_rad)
    to_heading = np.array([[c, s_, 0.0], [-s_, c, 0.0], [0.0, 0.0, 1.0]])
    tau_w = to_heading.T @ (kp * (to_heading @ err) - 0.1 * kp * (to_heading @ omega))
    axes = d.xaxis[ix.joint_slice]
    limit = ix.torque_limit
    loaded = [(side, w) for side, w in zip(N.SIDES, shares, strict=True) if w > 0.0]
    hip_idx = {side: [ix.joint_index(N.side_name(side, j)) for j in ("hip_flex", "hip_abd", "hip_rot")]
               for side in N.SIDES}
    others = [i for side, w in zip(N.SIDES, shares, strict=True) if w <= 0.0 for i in hip_idx[side]]
    waist = [ix.joint_index(j) for j in ("waist_flex", "waist_lat", "waist_rot")]
    others += waist
    reaction = axes[others].T @ np.clip(tau[others], -limit[others], limit[others])
    demand = -(tau_w + reaction)
    out = tau.copy()
    delivered = np.zeros(3)
    total = sum(w for _, w in loaded)
    for side, w in loaded:
        idx = hip_idx[side]
        part = demand * (w / total)
        a = axes[idx].T
        hip = np.linalg.solve(a, part)
        cap = yaw_cap_nm * w
        hip[2] = float(np.clip(hip[2], -cap, cap))
        hip[:2] = np.linalg.lstsq(a[:, :2], part - a[:, 2] * hip[2], rcond=None)[0]
        over = float(np.max(np.abs(hip[:2]) / limit[idx[:2]]))
        hip[:2] /= max(1.0, over)
        out[idx] = hip
        delivered += a @ hip
    rot = waist[2]
    a_rot = axes[rot]
    extra = float((demand - delivered) @ a_rot / max(a_rot @ a_rot, 1e-9))
    out[rot] = float(np.clip(tau[rot] + extra * waist_yaw_share, -limit[rot], limit[rot]))
    return out


def heading_tilt(state: SimState, body: int) -> tuple[float, float]:
    """A body's (pitch, roll) [rad] in its heading frame: the rotations about the heading
    frame's y (nose down positive) and x axes that tilt its z axis from vertical."""
    frame = state.data.xmat[body].tolist()  # row-major 3x3, as floats
    yaw = float(np.arctan2(frame[3], frame[0]))  # body_yaw
    c, s = float(np.cos(yaw)), float(np.sin(yaw))
    zx, zy, zz = c * frame[2] + s * frame[5], -s * frame[2] + c * frame[5], frame[8]
    return float(np.arctan2(zx, zz)), float(np.arctan2(-zy, zz))
