"""Virtual CoM force and its joint torques (paper III-A, Eqs. 1 and 2).

Eq. 1: f = kp (p_desired - p) - kd ṗ, a horizontal force on the CoM.
Eq. 2: τ_v = f × r with r from the CoM to the joint, mapped to joint torque by the joint
axis (τ_j = R τ_v, here a_j · τ_v). For a stance leg this is the Jacobian transpose of f:
with the foot fixed, turning joint j moves the CoM by a_j × ρ_j, ρ_j = (c - p_j) -
(m_sub / M)(c_sub - p_j), where c_sub, m_sub belong to the joint's distal subtree (which
stays with the foot). Eq. 2 is this with the distal mass neglected; we keep it, so the
mapping is exact for a rigid stance foot. The torque acts on the joint's proximal side,
hence the sign: τ_j = -(a_j × ρ_j) · f, shared between the legs by their weight shares.
"""

from __future__ import annotations

import numpy as np

from pushlab.control.gravity import SupportSplit
from pushlab.sim.state import SimState


def com_force(p: np.ndarray, pdot: np.ndarray, p_desired: np.ndarray, kp_npm: float,
              kd_nspm: float) -> np.ndarray:
    """Eq. 1, horizontal components only (z is left to the pose PD) [N]."""
    f = kp_npm * (p_desired - p) - kd_nspm * pdot
    f[2] = 0.0
    return f


def stance_leg_levers(state: SimState) -> np.ndarray:
    """ρ_j per joint (30, 3): the lever from joint j to the CoM that the foot-fixed chain moves."""
    d, ix = state.data, state.ix
    anchor = d.xanchor[ix.joint_slice]
    frac = (ix.subtree_mass_kg / ix.total_mass_kg)[:, None]
    return (state.com - anchor) - frac * (d.subtree_com[ix.joint_body_ids] - anchor)


def com_force_jacobian(state: SimState) -> np.ndarray:
    """(30, 3) rows ∂c/∂θ_j = a_j × ρ_j of the stance-foot-fixed chain (leg joints only)."""
    axis = state.data.xaxis[state.ix.joint_slice]
    rows = np.cross(axis, stance_leg_levers(state))
    rows[state.ix.leg_side < 0] = 0.0
    return rows


def leg_torques(state: SimState, force_n: np.ndarray, support: SupportSplit) -> np.ndarray:
    """Joint torques [N*m] that make the stance legs push the CoM with ``force_n`` (Eq. 2)."""
    ix = state.ix
    share = support.share[np.maximum(ix.leg_side, 0)] * (ix.leg_side >= 0)
    return -share * (com_force_jacobian(state) @ force_n)
