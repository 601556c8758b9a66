"""Gravity compensation by virtual forces (FIELD-NOTES; paper Eq. 2 applied to m_i g).

For a hinge with world anchor p and axis a, the torque that holds the part of the body
on one side of it against gravity is a · (r × F) with r from p to that part's CoM and
F = -m g ẑ. Arm, trunk and neck joints hold their distal subtree. A leg joint holds the
*proximal* rest of the body in proportion to the weight share w its foot carries, and its
own distal subtree with share 1 - w (a swing leg, w = 0, just holds itself up). This is
the Jacobian-transpose of the segment weights for the stance chain, evaluated in closed
form per joint, so the PD gains can stay compliant.
"""

from __future__ import annotations

import numpy as np

from pushlab.sim.state import SimState


def _hold_torque(axis: np.ndarray, lever: np.ndarray, mass_kg: np.ndarray, g: float) -> np.ndarray:
    """a · (r × (-m g ẑ)) negated: the joint torque that cancels gravity on that part."""
    return mass_kg * g * (axis[:, 0] * lever[:, 1] - axis[:, 1] * lever[:, 0])


def gravity_torques(state: SimState, weight_share: np.ndarray) -> np.ndarray:
    """Joint torques [N*m] that support the body's weight, JOINT_NAMES order.

    ``weight_share`` is (left, right): the fraction of body weight each foot carries.
    """
    m, d, ix = state.model, state.data, state.ix
    axis = d.xaxis[ix.joint_ids]
    anchor = d.xanchor[ix.joint_ids]
    sub_mass = m.body_subtreemass[ix.joint_body_ids]
    sub_com = d.subtree_com[ix.joint_body_ids]
    hold_distal = _hold_torque(axis, sub_com - anchor, sub_mass, ix.gravity_mps2)
    prox_mass = ix.total_mass_kg - sub_mass
    prox_com = (ix.total_mass_kg * state.com - sub_mass[:, None] * sub_com) / prox_mass[:, None]
    hold_proximal = -_hold_torque(axis, prox_com - anchor, prox_mass, ix.gravity_mps2)
    share = np.where(ix.leg_side >= 0, weight_share[np.maximum(ix.leg_side, 0)], 0.0)
    return share * hold_proximal + (1.0 - share) * hold_distal


def weight_share_from_com(state: SimState) -> np.ndarray:
    """Weight share (left, right) from the CoM's position along the line between the feet.

    A foot off the ground carries nothing; with both down the share is the CoM's
    projection onto the right-to-left foot line, clipped to [0, 1].
    """
    left_down, right_down = state.feet_in_contact
    if left_down != right_down:
        return np.array([1.0, 0.0]) if left_down else np.array([0.0, 1.0])
    if not left_down:
        return np.zeros(2)
    right = state.foot_position(1)[:2]
    line = state.foot_position(0)[:2] - right
    t = float(np.clip(np.dot(state.com[:2] - right, line) / max(np.dot(line, line), 1e-9), 0, 1))
    return np.array([t, 1.0 - t])
