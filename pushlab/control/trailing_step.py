"""The double step's second step: the trailing foot brought next to the stepping foot.

Paper IV intro: the double step "steps twice, and brings the trailing foot next to the
stepping foot when returning to the upright posture"; read here as after Phase 2 has
stopped the CoM (:mod:`pushlab.control.stepping`). The mechanics of that step:

- The shift: with both feet down the CoM is carried over the front foot's rear sole
  (:func:`shift_goal_xy`, the contact QP's CoM task with the trailing foot unloaded), and
  the trailing foot lifts once the CoM is over that sole and the foot is light
  (:func:`ready_to_lift`). Lifting it with the CoM between the feet tipped the body onto it.
- The swing: departure from IV-A's joint-space PCG poses, for this step only. The ankle
  follows a path (:class:`FootPath`) to the aim beside the front foot, placed so that
  the two soles straddle the CoM (:func:`trailing_aim`), through a Cartesian PD on the
  hip's three joints (:func:`foot_path_torques`); the knee follows the PCG's poses
  (``configs/pcg/trailing_step.yaml``; a Jacobian through a straight knee is singular).
  After the shift
  the pelvis is over the front foot and the aim lies about 0.2 m out from the trailing
  hip; the thigh's abduction then tilts the knee's plane, and with joint-space hip poses
  bending the knee threw the foot 0.15-0.25 m inward of the aim.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from pushlab.control.ramp import ramp
from pushlab.control.support import clip_to_sole, weight_n
from pushlab.sim.state import SimState

WIDTH_M = 0.3
"""The trailing ankle lands this far beside the front one (about the quiescent stance
width, 0.38 m, less the inward drift of the pelvis)."""
AIM_BACK_M = 0.15
AIM_AHEAD_M = 0.05
"""Bounds on the trailing foot's aim behind / ahead of level with the front foot. Level,
the CoM (which sits near the front sole's middle after the shift and drifts back a few cm
in the swing) ended at the heels of the side-by-side feet, and Phase 3 could not bring
it forward."""
SHIFT_S = 0.3
"""The shift's CoM goal moves from where Phase 2 stopped it to the middle of the front
foot's rear sole over this time."""
SHIFT_OMEGA_RADPS = 4.0
"""The shift's CoM spring, critically damped (Eq. 1 with kp = M ω², kd = 2 M ω)."""
RELEASE_SHARE = 0.1
"""The trailing foot lifts once its measured load is below this share of the weight."""
RELEASE_MARGIN_M = 0.02
"""... and only with the CoM this far inside the front foot's rear sole."""
CLEARANCE_M = 0.11
"""The trailing ankle's path rises this high above the straight line to the aim (at 8 cm
the toes of a foot lifted from a long lunge scuffed the floor)."""
LIFT_FRACTION = 0.3
"""The path only rises for this fraction of its time before it moves toward the aim (a
foot that moves at once scuffs the floor; at 0.2 it still did from a long lunge)."""
DESCENT_FRACTION = 0.4
"""The path comes down over this last fraction of its time, reaching the aim's height at
rest (a foot still descending at 1 m/s bounced off the floor)."""
PRESS_M = 0.01
"""After its path the ankle is aimed this far below the aim until the foot touches."""
FOOT_OMEGA_RADPS = 15.0
FOOT_MASS_KG = 10.0
"""The ankle's Cartesian PD: kp = m ω², kd = 2 m ω (critically damped for a leg of about
this effective mass)."""
STANCE_OMEGA_RADPS = 3.0
"""During the swing the stance foot holds the CoM at the shift's goal with the ankle
strategy's Eq. 1 (critically damped spring)."""
STANCE_YAW_NM = 50.0
"""Cap on the stance hip's rotation torque during the swing. The stance foot is flat and
carries the weight, so its yaw friction is about mu M g times the rear sole box's corner
radius (MuJoCo's box-plane contact is its four corners; condim 3 adds no torsion):
0.9 x 735 N x 0.107 m = 71 N*m. The first step's 10 N*m (a foot on its toes) let the
pelvis yaw 38 deg during a forward 44 kg m/s push's trailing swing, and Phase 3 then
fought the twist and fell."""
RISE_S = 1.0
"""Phase 3 after this step: the CoM height goal rises from the touchdown height to the
quiescent stance's over this time. The feet stand side by side as in the stance; holding
the lunge's crouched height (as after a single step) left the QP keeping the trailing
foot at its 20 N floor while the CoM drifted back off the front foot."""


def shift_goal_xy(state: SimState, front: int) -> np.ndarray:
    """The middle of the front foot's rear sole (heel to toe joint) on the floor, at the
    sole box's centre (:attr:`ModelIndex.sole_centre_m`)."""
    ix = state.ix
    heading = state.data.xmat[ix.foot_body[front]].reshape(3, 3)[:2, 0]
    return state.foot_position(front)[:2] + ix.sole_centre_m[0] * heading / np.linalg.norm(heading)


def ready_to_lift(state: SimState, front: int) -> bool:
    """The CoM is over the front foot's rear sole (RELEASE_MARGIN_M inside its edges) and
    the trailing foot carries less than RELEASE_SHARE of the weight, or has already lost
    the floor."""
    com = state.com[:2]
    inside = clip_to_sole(state, front, com, RELEASE_MARGIN_M, state.ix.sole_mtp_x_m)
    if np.linalg.norm(inside - com) > 1e-9:
        return False
    return trailing_released(state, front)


def trailing_released(state: SimState, front: int) -> bool:
    """The trailing foot carries less than RELEASE_SHARE of the weight, or has already lost
    the floor."""
    load = state.foot_load_n
    light = load is not None and float(load[1 - front]) < RELEASE_SHARE * weight_n(state)
    return light or not state.feet_in_contact[1 - front]


def trailing_aim(state: SimState, front: int, heading_rad: float) -> np.ndarray:
    """Where the trailing ankle goes (no search): WIDTH_M beside the front ankle on the
    trailing foot's side, at its height, and along the heading where the two rear soles'
    middles straddle the CoM (within AIM_BACK_M behind and AIM_AHEAD_M ahead of level)."""
    ankle = state.foot_position(front)
    heading, outward = heading_axes(front, heading_rad)
    along = 2.0 * float((state.com[:2] - shift_goal_xy(state, front)) @ heading)
    along = float(np.clip(along, -AIM_BACK_M, AIM_AHEAD_M))
    return np.append(ankle[:2] + outward * WIDTH_M + along * heading, ankle[2])


def heading_axes(front: int, heading_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit xy vectors along ``heading_rad`` and outward on the trailing foot's side
    (right of the heading when the front foot is the left one, 0)."""
    heading = np.array([np.cos(heading_rad), np.sin(heading_rad)])
    left = np.array([-heading[1], heading[0]])
    return heading, -left if front == 0 else left


def _smoothstep(x: float) -> float:
    """3x² - 2x³: 0 to 1 on [0, 1] with zero slope at both ends."""
    return x * x * (3.0 - 2.0 * x)


def _smoothstep_rate(x: float) -> float:
    """d/dx of :func:`_smoothstep`."""
    return 6.0 * x * (1.0 - x)


@dataclass(frozen=True)
class FootPath:
    """The swing ankle's path from ``start_m`` to ``aim_m`` over ``duration_s``; with
    ``via_xy_m`` its horizontal part is the quadratic Bézier curve with that control
    point instead of the straight line (a route around the stance foot)."""

    start_m: np.ndarray
    aim_m: np.ndarray
    start_s: float
    duration_s: float
    via_xy_m: np.ndarray | None = None

    def at(self, time_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Goal position [m] and velocity [m/s]: it rises over the first LIFT_FRACTION,
        moves to the aim, and comes down to the aim's height over the last
        DESCENT_FRACTION, arriving at rest; then PRESS_M below the aim."""
        frac = ramp(time_s, self.start_s, self.duration_s)
        late = min(1.0, max(0.0, (frac - LIFT_FRACTION) / (1.0 - LIFT_FRACTION)))
        step = self.aim_m - self.start_m
        along, rate = _smoothstep(late), _smoothstep_rate(late) / ((1.0 - LIFT_FRACTION) * self.duration_s)
        goal = self.start_m + along * step
        vel = rate * step
        if self.via_xy_m is not None:
            lead, tail = self.via_xy_m - self.start_m[:2], self.aim_m[:2] - self.via_xy_m
            goal[:2] = self.start_m[:2] + 2.0 * along * lead + along * along * (tail - lead)
            vel[:2] = 2.0 * rate * ((1.0 - along) * lead + along * tail)
        rise = min(1.0, frac / LIFT_FRACTION)
        fall = min(1.0, (1.0 - frac) / DESCENT_FRACTION)
        up, down = _smoothstep(rise), _smoothstep(fall)
        if up < down:
            vel[2] += CLEARANCE_M * _smoothstep_rate(rise) / (LIFT_FRACTION * self.duration_s)
        else:
            vel[2] -= CLEARANCE_M * _smoothstep_rate(fall) / (DESCENT_FRACTION * self.duration_s)
        goal[2] += CLEARANCE_M * min(up, down) - (PRESS_M if frac >= 1.0 else 0.0)
        return goal, vel


def foot_path_torques(state: SimState, side: int, path: FootPath,
                      hip_joints: np.ndarray) -> np.ndarray:
    """Torques [N*m] of the swing hip's joints (controller order) that pull its ankle
    onto ``path`` now: J^T f with f the ankle's Cartesian PD."""
    m, d = state.model, state.data
    goal, goal_vel = path.at(state.time_s)
    jac = np.zeros((3, m.nv))
    point = state.foot_position(side)
    mujoco.mj_jac(m, d, jac, None, point, state.ix.foot_body[side])
    w = FOOT_OMEGA_RADPS
    force = FOOT_MASS_KG * (w * w * (goal - point) + 2.0 * w * (goal_vel - jac @ d.qvel))
    return jac[:, state.ix.dof_adr[hip_joints]].T @ force
