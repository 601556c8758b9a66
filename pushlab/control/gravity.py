"""Gravity compensation by virtual forces (FIELD-NOTES; paper Eq. 2 applied to m_i g).

The joint torques that hold the body still against gravity while the feet carry it:
τ = h - J_feet^T F_feet, with h the torque that holds each joint's distal subtree and
F the vertical ground reactions the feet should carry. For a hinge with world anchor p
and axis a, a vertical force F_z at point s enters as F_z (a × (s - p))_z, so

    τ_j = g m_sub (a × (c_sub - p))_z - Σ_feet w_f g M (a × (s_f - p))_z,

the sum over the feet whose leg chain holds joint j. The weight shares w_f and support
points s_f are chosen so their weighted mean lies under the CoM (moment balance). Arm,
trunk and neck joints only hold their subtree; a swing leg (w = 0) just holds itself up.
This lets the PD gains stay compliant while the pose holds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pushlab.sim.state import SimState


@dataclass(frozen=True)
class SupportSplit:
    """How the body weight is shared by the feet: shares (left, right), points (2, 2) [m]."""

    share: np.ndarray
    point_xy: np.ndarray


def _cross_z(axis: np.ndarray, lever: np.ndarray) -> np.ndarray:
    """(a × r)_z = a_x r_y - a_y r_x per row: how a vertical force at r turns axis a."""
    return axis[:, 0] * lever[:, 1] - axis[:, 1] * lever[:, 0]


def gravity_torques(state: SimState, support: SupportSplit) -> np.ndarray:
    """Joint torques [N*m] that support the body's weight, JOINT_NAMES order."""
    d, ix = state.data, state.ix
    axis = d.xaxis[ix.joint_slice]
    anchor = d.xanchor[ix.joint_slice]
    g = -state.model.opt.gravity[2]
    hold_distal = (g * ix.subtree_mass_kg) * _cross_z(axis, d.subtree_com[ix.joint_body_ids]
                                                      - anchor)
    leg = np.maximum(ix.leg_side, 0)
    share = support.share[leg] * (ix.leg_side >= 0)
    lever = support.point_xy[leg] - anchor[:, :2]
    return hold_distal - share * (g * ix.total_mass_kg) * _cross_z(axis, lever)


def support_from_com(state: SimState) -> SupportSplit:
    """Weight shares and support points that put the combined CoP under the CoM.

    A foot off the ground carries nothing; a single stance foot carries all, under the
    CoM. With both down, the share is the CoM's projection onto the right-to-left foot
    line (clipped to [0, 1]) and each foot's support point is its ankle shifted by the
    CoM's offset from that line.
    """
    left_down, right_down = state.feet_in_contact
    cx, cy, _ = state.com
    under_com = np.array([[cx, cy], [cx, cy]])
    if left_down != right_down:
        return SupportSplit(np.array([1.0, 0.0] if left_down else [0.0, 1.0]), under_com)
    if not left_down:
        return SupportSplit(np.zeros(2), under_com)
    lx, ly, _ = state.foot_position(0)
    rx, ry, _ = state.foot_position(1)
    dx, dy = lx - rx, ly - ry
    t = ((cx - rx) * dx + (cy - ry) * dy) / max(dx * dx + dy * dy, 1e-9)
    t = min(max(t, 0.0), 1.0)
    ox, oy = cx - (rx + t * dx), cy - (ry + t * dy)
    return SupportSplit(np.array([t, 1.0 - t]),
                        np.array([[lx + ox, ly + oy], [rx + ox, ry + oy]]))
