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

import time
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
    points = state.data.xpos[list(state.ix.foot_body)]
    points[:, 2] = 0.0
    return points


class _Workspace:
    """Arrays of one model's QP, allocated once and refilled in place every solve (the
    structure of the problem is fixed: only the numbers change)."""

    def __init__(self, nv: int, n_root: int) -> None:
        nl = 2 * NU_WRENCH
        n_var = nv + nl
        self.joints = np.arange(n_root, nv)
        self.joint_diagonal = self.joints * (n_var + 1)
        """Flat indices of the joints' diagonal entries of the Hessian."""
        n_eq = n_root + nl
        self.mass = np.zeros((nv, nv))
        self.jac_dot = np.zeros((NU_WRENCH, nv))
        self.feet = np.zeros((nl, nv))
        self.feet_acc = np.zeros(nl)
        self.com_jac = np.zeros((3, nv))
        self.pelvis_jac = np.zeros((3, nv))
        self.hessian_base = REGULARISATION * np.eye(n_var)
        self.hessian_base[nv:, nv:] += WRENCH_WEIGHT * np.eye(nl)
        self.a = np.zeros((n_eq + 2 * CONE_ROWS, n_var))
        self.upper = np.full(n_eq + 2 * CONE_ROWS, np.inf)
        self.lower = np.zeros(n_eq + 2 * CONE_ROWS)
        self.lower[n_eq::CONE_ROWS] = MIN_NORMAL_FORCE_N
        self.sense = np.concatenate([np.full(n_eq, DAQP_EQUALITY),
                                     np.zeros(2 * CONE_ROWS)]).astype(np.int32)
        self.n_eq = n_eq


_WORKSPACES: dict[tuple[int, int], _Workspace] = {}


def _workspace(nv: int, n_root: int) -> _Workspace:
    key = (nv, n_root)
    if key not in _WORKSPACES:
        _WORKSPACES[key] = _Workspace(nv, n_root)
    return _WORKSPACES[key]


def _foot_jacobians(state: SimState, ws: _Workspace) -> tuple[np.ndarray, np.ndarray]:
    """(12, nv) Jacobian of both feet (linear at the floor point, angular) and the (12,)
    accelerations that keep them still (in ``ws``'s arrays)."""
    m, d = state.model, state.data
    jdot, qvel = ws.jac_dot, d.qvel
    for k, (body, point) in enumerate(zip(state.ix.foot_body, foot_points_m(state), strict=True)):
        r = NU_WRENCH * k
        j = ws.feet[r:r + NU_WRENCH]
        mujoco.mj_jac(m, d, ws.feet[r:r + 3], ws.feet[r + 3:r + NU_WRENCH], point, body)
        mujoco.mj_jacDot(m, d, jdot[:3], jdot[3:], point, body)
        ws.feet_acc[r:r + NU_WRENCH] = -jdot @ qvel - FOOT_DAMPING_PER_S * (j @ qvel)
    return ws.feet, ws.feet_acc


def _wrench_cone(state: SimState, out: np.ndarray, offset: int) -> None:
    """Fill ``out`` (2 CONE_ROWS rows, zero outside the wrench columns from ``offset``) with
    the rows A of A x >= b (b: MIN_NORMAL_FORCE_N on each foot's first row, else 0) that
    keep each foot's wrench, read in its sole frame, unilateral (f_z >= MIN_NORMAL_FORCE_N),
    inside the friction pyramid, with its CoP inside the rear sole and its yaw torque within
    TORSION_M f_z.

    Written per entry in floats (22 short rows cost more as array operations); each entry
    is the row's expression evaluated at that column, the zeros of the other half of the
    wrench included, so the matrix is the one the rows' vector form gives, bit for bit."""
    ix = state.ix
    heel, toe = ix.sole_heel_x_m + SOLE_MARGIN_M, ix.sole_mtp_x_m - SOLE_MARGIN_M
    half = ix.sole_half_width_m - SOLE_MARGIN_M
    mu = FRICTION_COEFF
    frames = state.data.xmat[list(ix.foot_body)].tolist()
    for k, frame in enumerate(frames):
        base = offset + NU_WRENCH * k
        block = out[CONE_ROWS * k:CONE_ROWS * (k + 1), base:base + NU_WRENCH]
        for i in range(3):  # the world x, y, z components of the sole's axes
            x, y, z = frame[3 * i], frame[3 * i + 1], frame[3 * i + 2]
            block[:, i] = (z, mu * z - x, mu * z + x, mu * z - y, mu * z + y,
                           -0.0 - heel * z, toe * z + 0.0, half * z - 0.0, half * z + 0.0,
                           TORSION_M * z - 0.0, TORSION_M * z + 0.0)
            block[:, 3 + i] = (0.0, mu * 0.0 - 0.0, mu * 0.0 + 0.0, mu * 0.0 - 0.0, mu * 0.0 + 0.0,
                               -y - heel * 0.0, toe * 0.0 + y, half * 0.0 - x, half * 0.0 + x,
                               TORSION_M * 0.0 - z, TORSION_M * 0.0 + z)


@dataclass
class SolveTally:
    """Calls of :func:`double_support_torques` and the wall-clock seconds they took, summed
    in this process (read by ``pushlab bench``; no result depends on it)."""

    calls: int = 0
    seconds: float = 0.0


TALLY = SolveTally()


def double_support_torques(state: SimState, goal: WholeBodyGoal) -> ContactSolution | None:
    """Joint torques that realise ``goal`` with both feet held as contacts (module
    docstring); None if the QP has no solution (e.g. a goal no wrench cone allows)."""
    t0 = time.perf_counter()
    solution = _solve(state, goal)
    TALLY.calls += 1
    TALLY.seconds += time.perf_counter() - t0
    return solution


def _solve(state: SimState, goal: WholeBodyGoal) -> ContactSolution | None:
    m, d, ix = state.model, state.data, state.ix
    nv, n_root = m.nv, ix.dof_slice.start
    ws = _workspace(nv, n_root)
    mass = ws.mass
    mujoco.mj_fullM(m, d, mass)
    bias = d.qfrc_bias - d.qfrc_passive
    feet, feet_acc = _foot_jacobians(state, ws)
    qvel = d.qvel

    hessian = ws.hessian_base.copy()
    linear = np.zeros(nv + 2 * NU_WRENCH)
    top, head = hessian[:nv, :nv], linear[:nv]

    com_jac = ws.com_jac
    mujoco.mj_jacSubtreeCom(m, d, com_jac, ix.pelvis_body)
    weighted = COM_WEIGHT * com_jac.T
    top += weighted @ com_jac
    head -= weighted @ goal.com_acc_mps2
    pelvis_jac = ws.pelvis_jac
    mujoco.mj_jacBody(m, d, None, pelvis_jac, ix.pelvis_body)
    err = rotation_error(d.xquat[ix.pelvis_body], goal.pelvis_yaw_rad, goal.pelvis_pitch_rad)
    w = PELVIS_OMEGA_RADPS
    weighted = PELVIS_WEIGHT * pelvis_jac.T
    top += weighted @ pelvis_jac
    head -= weighted @ (w * w * err - 2.0 * w * (pelvis_jac @ qvel))
    w = POSTURE_OMEGA_RADPS
    posture_acc = goal.posture_gain * (w * w * (goal.q_target_rad - state.q) - 2.0 * w * state.qdot)
    hessian.flat[ws.joint_diagonal] += POSTURE_WEIGHT
    linear[n_root:nv] -= POSTURE_WEIGHT * posture_acc
    if goal.unload_foot is not None:
        normal = nv + NU_WRENCH * goal.unload_foot + 2
        hessian[normal, normal] += UNLOAD_WEIGHT

    a, n_eq = ws.a, ws.n_eq
    a[:n_root, :nv] = mass[:n_root]
    a[:n_root, nv:] = -feet[:, :n_root].T
    a[n_root:n_eq, :nv] = feet
    _wrench_cone(state, a[n_eq:], nv)
    upper, lower = ws.upper, ws.lower
    upper[:n_root] = -bias[:n_root]
    upper[n_root:n_eq] = feet_acc
    lower[:n_eq] = upper[:n_eq]
    x, _, flag, _ = daqp.solve(hessian, linear, a, upper, lower, ws.sense)
    if flag != 1:
        return None
    qacc, wrench = x[:nv], x[nv:]
    torque = mass[n_root:] @ qacc + bias[n_root:] - feet[:, ws.joints].T @ wrench
    limit = ix.torque_limit
    return ContactSolution(np.minimum(np.maximum(torque, -limit), limit), qacc,
                           wrench.reshape(2, NU_WRENCH))
