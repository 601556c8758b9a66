"""Double-support inverse dynamics as a quadratic program (departure from paper IV-B).

Phases 2 and 3 of a step (IV-B) ask for a CoM motion (Eq. 1: damping, then the spring to
the planner's upright pose) with both feet on the ground. The paper realises it by joint
PD plus virtual forces (Eq. 2), a static mapping; measured on this model that mapping's
CoP misses the commanded one by ~3 cm once the legs are splayed (the joint PD on the
frozen stance knees and the trunk's momentum push back), the CoM then creeps out of the
support polygon it had stopped in, and a lightly loaded trailing foot is spun or lifted
by the pelvis hold. Here the same goals are solved with the floating-base dynamics and
the feet as contacts (the standard whole-body formulation of legged robotics):

    min_{q̈, λ}  w_c |J_c q̈ - a_c|² + w_p |J_ω q̈ - α_p|² + w_q |q̈_j - a_q|² + w_λ |λ|²
    s.t.        M_b q̈ + h_b = J_b^T λ                 (the unactuated root: 6 rows)
                J_f q̈ + J̇_f q̇ = -k_f J_f q̇          (each foot stays where it is)
                λ_f in each sole's wrench cone        (unilateral, friction, CoP, torsion)

with a_c the CoM acceleration (Eq. 1 divided by M, plus a height spring), α_p a PD on the
pelvis orientation (the J̇ q̇ terms of these two tasks are left out: small at the speeds
of Phases 2-3, and the PDs absorb them), a_q a PD on the strategy's joint targets (the
posture, lowest weight), λ_f = (force, torque) of foot f about the point under its
ankle. The torques are then τ = M_j q̈ + h_j - J_j^T λ. The CoM task is met as far as
the contact constraints allow; what they do not allow is given up, not pushed into a foot
that would roll or lift.
"""

from __future__ import annotations

from dataclasses import dataclass

import daqp
import mujoco
import numpy as np

from pushlab.control.torso import rotation_error
from pushlab.sim.state import SimState

COM_WEIGHT = 1000.0
"""Weight of the CoM acceleration task."""
PELVIS_WEIGHT = 100.0
"""Weight of the pelvis orientation task."""
POSTURE_WEIGHT = 1.0
"""Weight of the joint posture task (it only fills the null space of the others)."""
WRENCH_WEIGHT = 1e-5
"""Weight on the contact wrenches: among equal solutions, the gentlest push."""
UNLOAD_WEIGHT = 1e-3
"""Weight on the normal force of a foot being unloaded (``WholeBodyGoal.unload_foot``)."""
REGULARISATION = 1e-6
"""Added to the whole Hessian so it is positive definite."""
PELVIS_OMEGA_RADPS = 10.0
"""Pelvis orientation PD, critically damped: kp = ω², kd = 2ω [1/s², 1/s]."""
POSTURE_OMEGA_RADPS = 10.0
"""Joint posture PD, critically damped, scaled per joint by the strategy (β2 regain)."""
FOOT_DAMPING_PER_S = 20.0
"""A foot's commanded acceleration cancels its velocity at this rate (it is meant to be
still; contacts are soft, so it moves a little)."""
MIN_NORMAL_FORCE_N = 20.0
"""Each foot presses at least this hard: an unloaded foot is one the body can lift."""
FRICTION_COEFF = 0.5
"""Tangential force per unit normal force along each sole axis: the pyramid inside the
soles' friction cone (mu = 0.9, so 0.5 < 0.9 / sqrt 2)."""
TORSION_M = 0.03
"""Yaw torque per unit normal force a flat sole may carry (its contacts' spread)."""
SOLE_MARGIN_M = 0.02
"""Each foot's CoP is kept this far inside its rear sole (heel to toe joint, edges)."""
NU_WRENCH = 6
"""Force and torque per foot."""
CONE_ROWS = 11
"""Inequality rows per foot (:func:`_wrench_cone`), the first its normal force's."""
DAQP_EQUALITY = 5
"""daqp's constraint sense for an equality row."""


@dataclass(frozen=True)
class WholeBodyGoal:
    """What Phases 2-3 ask of the body."""

    com_acc_mps2: np.ndarray
    """(3,) CoM acceleration."""
    pelvis_yaw_rad: float
    pelvis_pitch_rad: float
    """The pelvis is held at this heading and forward pitch, with no roll."""
    q_target_rad: np.ndarray
    """Joint targets of the posture task, controller joint order."""
    posture_gain: np.ndarray
    """Per joint, in [0, 1]: scales the posture PD (at 0 the task only asks the joint not
    to accelerate, and the other tasks move it)."""
    unload_foot: int | None = None
    """A foot (0 left, 1 right) whose normal force is pressed toward MIN_NORMAL_FORCE_N
    (UNLOAD_WEIGHT), e.g. before it lifts; otherwise the wrench weight, which prefers
    equal loads, leaves it a share even with the CoM over the other foot."""


@dataclass(frozen=True)
class ContactSolution:
    """The QP's answer."""

    torque_nm: np.ndarray
    """Joint torques, controller order, within the torque limits."""
    qacc: np.ndarray
    """(nv,) generalised accelerations the torques were computed for."""
    wrench: np.ndarray
    """(2, 6) force [N] and torque [N*m] of each foot (left, right) on the body, world
    frame, about the point on the floor under its ankle."""


def foot_points_m(state: SimState) -> np.ndarray:
    """(2, 3) the floor points under the ankles, about which the foot wrenches are taken."""
    points = np.array([state.foot_position(side) for side in (0, 1)])
    points[:, 2] = 0.0
    return points


def _foot_jacobians(state: SimState) -> tuple[np.ndarray, np.ndarray]:
    """(12, nv) Jacobian of both feet (linear at the floor point, angular) and the (12,)
    accelerations that keep them still."""
    m, d = state.model, state.data
    jac = np.zeros((2 * NU_WRENCH, m.nv))
    acc = np.zeros(2 * NU_WRENCH)
    for k, (body, point) in enumerate(zip(state.ix.foot_body, foot_points_m(state), strict=True)):
        rows = slice(NU_WRENCH * k, NU_WRENCH * (k + 1))
        j, jdot = np.zeros((NU_WRENCH, m.nv)), np.zeros((NU_WRENCH, m.nv))
        mujoco.mj_jac(m, d, j[:3], j[3:], point, body)
        mujoco.mj_jacDot(m, d, jdot[:3], jdot[3:], point, body)
        jac[rows] = j
        acc[rows] = -jdot @ d.qvel - FOOT_DAMPING_PER_S * (j @ d.qvel)
    return jac, acc


def _wrench_cone(state: SimState, n_var: int, offset: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows A and lower bounds b (A x >= b) that keep each foot's wrench, read in its
    sole frame, unilateral (f_z >= MIN_NORMAL_FORCE_N), inside the friction pyramid, with
    its CoP inside the rear sole and its yaw torque within TORSION_M f_z."""
    ix = state.ix
    heel, toe = ix.sole_heel_x_m + SOLE_MARGIN_M, ix.sole_mtp_x_m - SOLE_MARGIN_M
    half = ix.sole_half_width_m - SOLE_MARGIN_M
    rows = []
    for k, body in enumerate(ix.foot_body):
        frame = state.data.xmat[body].reshape(3, 3)
        base = offset + NU_WRENCH * k

        def axis(i: int, torque: bool, base: int = base, frame: np.ndarray = frame) -> np.ndarray:
            row = np.zeros(n_var)
            start = base + (3 if torque else 0)
            row[start:start + 3] = frame[:, i]
            return row

        fx, fy, fz = axis(0, False), axis(1, False), axis(2, False)
        tx, ty, tz = axis(0, True), axis(1, True), axis(2, True)
        mu = FRICTION_COEFF
        rows += [fz, mu * fz - fx, mu * fz + fx, mu * fz - fy, mu * fz + fy,
                 -ty - heel * fz, toe * fz + ty, half * fz - tx, half * fz + tx,
                 TORSION_M * fz - tz, TORSION_M * fz + tz]
    lower = np.zeros(len(rows))
    lower[::CONE_ROWS] = MIN_NORMAL_FORCE_N
    return np.array(rows), lower


def double_support_torques(state: SimState, goal: WholeBodyGoal) -> ContactSolution | None:
    """Joint torques that realise ``goal`` with both feet held as contacts (module
    docstring); None if the QP has no solution (e.g. a goal no wrench cone allows)."""
    m, d, ix = state.model, state.data, state.ix
    nv, nl = m.nv, 2 * NU_WRENCH
    n_var = nv + nl
    mass = np.zeros((nv, nv))
    mujoco.mj_fullM(m, d, mass)
    bias = d.qfrc_bias - d.qfrc_passive
    feet, feet_acc = _foot_jacobians(state)

    hessian = REGULARISATION * np.eye(n_var)
    linear = np.zeros(n_var)

    def task(jac: np.ndarray, target: np.ndarray, weight: float) -> None:
        hessian[:nv, :nv] += weight * jac.T @ jac
        linear[:nv] -= weight * jac.T @ target

    com_jac = np.zeros((3, nv))
    mujoco.mj_jacSubtreeCom(m, d, com_jac, ix.pelvis_body)
    task(com_jac, goal.com_acc_mps2, COM_WEIGHT)
    pelvis_jac = np.zeros((3, nv))
    mujoco.mj_jacBody(m, d, None, pelvis_jac, ix.pelvis_body)
    err = rotation_error(d.xquat[ix.pelvis_body], goal.pelvis_yaw_rad, goal.pelvis_pitch_rad)
    w = PELVIS_OMEGA_RADPS
    task(pelvis_jac, w * w * err - 2.0 * w * (pelvis_jac @ d.qvel), PELVIS_WEIGHT)
    w = POSTURE_OMEGA_RADPS
    posture_acc = goal.posture_gain * (w * w * (goal.q_target_rad - state.q) - 2.0 * w * state.qdot)
    joints = np.arange(ix.dof_slice.start, ix.dof_slice.stop)
    hessian[joints, joints] += POSTURE_WEIGHT
    linear[joints] -= POSTURE_WEIGHT * posture_acc
    hessian[nv:, nv:] += WRENCH_WEIGHT * np.eye(nl)
    if goal.unload_foot is not None:
        normal = nv + NU_WRENCH * goal.unload_foot + 2
        hessian[normal, normal] += UNLOAD_WEIGHT

    root = slice(0, ix.dof_slice.start)
    eq = np.zeros((ix.dof_slice.start + nl, n_var))
    eq[root, :nv] = mass[root]
    eq[root, nv:] = -feet[:, root].T
    eq[ix.dof_slice.start:, :nv] = feet
    eq_rhs = np.concatenate([-bias[root], feet_acc])
    cone, cone_lo = _wrench_cone(state, n_var, nv)
    a = np.vstack([eq, cone])
    upper = np.concatenate([eq_rhs, np.full(len(cone_lo), np.inf)])
    lower = np.concatenate([eq_rhs, cone_lo])
    sense = np.concatenate([np.full(len(eq_rhs), DAQP_EQUALITY),
                            np.zeros(len(cone_lo))]).astype(np.int32)
    x, _, flag, _ = daqp.solve(hessian, linear, a, upper, lower, sense)
    if flag != 1:
        return None
    qacc, wrench = x[:nv], x[nv:]
    torque = mass[joints] @ qacc + bias[joints] - feet[:, joints].T @ wrench
    return ContactSolution(np.clip(torque, -ix.torque_limit, ix.torque_limit), qacc,
                           wrench.reshape(2, NU_WRENCH))
