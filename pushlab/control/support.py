"""Ground-reaction control through the stance legs (paper Eqs. 1-2, III-A).

Virtual-force gravity compensation, as the paper's Eq. 2 is the Jacobian transpose of a force at
the CoM.

The joint torques that make the feet push on the ground with a chosen wrench:

    τ = h - Σ_feet J_f(s_f)^T F_f,      F_f = w_f (f_x, f_y, M g),

with h the torque that holds each joint's distal subtree against gravity, s_f the point
where foot f pushes, and w_f its share of the load. For a hinge with anchor p and axis a,
J_f^T F enters as a · ((s_f - p) × F), only for the joints on that foot's chain (hip, knee,
ankle, and the toe joint when s_f lies on the toes).

With f = 0 and the combined CoP under the CoM this is gravity compensation by virtual
forces (the stance controller). With a horizontal CoM force f (Eq. 1) the CoP moves to
p = c - f h / (M g), which makes the reaction's moment about the CoM vanish, so the
CoM is pushed without turning the body: this is Eq. 2 (τ_v = f × r for ankles, knees and
hips) written as the Jacobian transpose of the ground reaction that realises f. The load
is shared between the feet to put the CoP where it must be, so a sideways force shifts
weight from one leg to the other instead of rolling one foot; points are clipped to the
soles, so a demand the feet cannot meet saturates instead of lifting a heel or an edge.

The mapping is static, so in double support the loads the feet actually carry are set by
the body's momentum, not by the split: after a sideways push the roll momentum leaves the
far foot at a few tens of newtons while the split asks it for hundreds.
:func:`regulate_load` closes that loop on the measured foot loads (a departure from the
paper, whose Eq. 2 is open loop): a stance foot carrying too little is commanded more, so
its leg presses it down rather than letting the rolling pelvis lift it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pushlab.sim.index import ModelIndex
from pushlab.sim.state import SimState

SOLE_MARGIN_M = 0.01
"""How far inside a sole's edge the pushing point is kept."""
MIN_LOAD_SHARE = 0.15
"""With both feet down, each carries at least this share of the weight: an in-place
strategy must not unload a foot (a lift-off is a step, docs/design.md "Recovered")."""
MIN_MEASURED_LOAD_SHARE = 0.35
"""Below this measured share of the weight a stance foot's commanded share is raised
(:func:`regulate_load`); quiet stance (0.5 each) leaves it idle."""
LOAD_FEEDBACK_GAIN = 10.0
"""Commanded share added per unit of measured share below MIN_MEASURED_LOAD_SHARE."""


@dataclass(frozen=True)
class SupportSplit:
    """How the feet push: load shares (left, right) and pushing points (2, 2) [m]."""

    share: np.ndarray
    point_xy: np.ndarray

    @property
    def cop_xy(self) -> np.ndarray:
        """The combined centre of pressure of the split."""
        return self.share @ self.point_xy


def _cross_z(axis: np.ndarray, lever: np.ndarray) -> np.ndarray:
    """(a × r)_z = a_x r_y - a_y r_x per row."""
    return axis[:, 0] * lever[:, 1] - axis[:, 1] * lever[:, 0]


def clip_to_sole(state: SimState, side: int, point_xy: np.ndarray,
                 margin_m: float = SOLE_MARGIN_M, toe_x_m: float | None = None) -> np.ndarray:
    """``point_xy`` moved inside foot ``side``'s sole (heel to toe tip, its width), kept
    ``margin_m`` inside its edges; ``toe_x_m`` (foot frame, from the ankle) replaces the toe
    tip as the front edge, e.g. the toe joint to keep a loaded foot off its toes."""
    ix = state.ix
    body = ix.foot_body[side]
    ox, oy = state.data.xpos[body, :2].tolist()
    fx, fy = state.data.xmat[body, 0:4:3].tolist()
    norm = max((fx * fx + fy * fy) ** 0.5, 1e-9)
    fx, fy = fx / norm, fy / norm
    px, py = float(point_xy[0]), float(point_xy[1])
    rx, ry = px - ox, py - oy
    front = ix.sole_toe_x_m if toe_x_m is None else toe_x_m
    x = min(max(rx * fx + ry * fy, ix.sole_heel_x_m + margin_m), front - margin_m)
    half = ix.sole_half_width_m - margin_m
    y = min(max(-rx * fy + ry * fx, -half), half)
    return np.array([ox + x * fx - y * fy, oy + x * fy + y * fx])


def split_for_cop(state: SimState, cop_xy: np.ndarray,
                  feet_down: tuple[bool, bool] | None = None,
                  toe_x_m: float | None = None,
                  min_share: float = MIN_LOAD_SHARE) -> SupportSplit:
    """Load shares and pushing points whose combined CoP is ``cop_xy``, or the nearest
    the feet on the ground can do.

    With both feet down the share is the CoP's position along the right-to-left ankle
    line, clipped to [min_share, 1 - min_share]; both feet push at their ankle
    plus the CoP's offset from that line, each clipped to its sole. One foot down carries
    everything. ``feet_down`` overrides the sensed contacts (a stepping controller carries
    the body on its stance foot while the swing foot is still touching); ``toe_x_m``
    is the soles' front edge (:func:`clip_to_sole`).
    """
    left_down, right_down = state.feet_in_contact if feet_down is None else feet_down
    if not (left_down or right_down):
        return SupportSplit(np.zeros(2), np.tile(cop_xy, (2, 1)))
    if left_down != right_down:
        side = 0 if left_down else 1
        share = np.array([1.0, 0.0]) if left_down else np.array([0.0, 1.0])
        point = clip_to_sole(state, side, cop_xy, toe_x_m=toe_x_m)
        return SupportSplit(share, np.tile(point, (2, 1)))
    left, right = state.foot_position(0)[:2], state.foot_position(1)[:2]
    line = left - right
    t = min(max(float((cop_xy - right) @ line / max(line @ line, 1e-12)), min_share),
            1.0 - min_share)
    offset = cop_xy - (right + t * line)
    points = np.array([clip_to_sole(state, 0, left + offset, toe_x_m=toe_x_m),
                       clip_to_sole(state, 1, right + offset, toe_x_m=toe_x_m)])
    return SupportSplit(np.array([t, 1.0 - t]), points)


def regulate_load(state: SimState, split: SupportSplit) -> SupportSplit:
    """``split`` with each foot's share raised by LOAD_FEEDBACK_GAIN times its measured
    load deficit below MIN_MEASURED_LOAD_SHARE of the weight, renormalised to sum 1.

    For a split of two stance feet (the caller holds both down, whatever they sense) and
    only with a measurement (``state.foot_load_n``); the pushing points stay, so the
    combined CoP moves toward the unloaded foot. Physiologically this is load feedback
    from the legs' force receptors (Duysens, Clarac & Cruse, Physiol. Rev. 80:83-133, 2000).
    """
    load = state.foot_load_n
    if load is None:
        return split
    weight = weight_n(state)
    share = [w + LOAD_FEEDBACK_GAIN * max(0.0, MIN_MEASURED_LOAD_SHARE - f / weight)
             for w, f in zip(split.share.tolist(), load.tolist(), strict=True)]  # two feet: floats
    total = share[0] + share[1]
    return SupportSplit(np.array([share[0] / total, share[1] / total]), split.point_xy)


def support_torques(state: SimState, split: SupportSplit, force_xy_n: np.ndarray) -> np.ndarray:
    """Joint torques [N*m] for the ground reaction (w_f f, w_f M g) at each foot's point.

    The chain of a foot is its hip, knee and ankle, and its toe joint when the point lies
    on the toes: the reaction then enters the body through the toe segment, and a toe
    joint left to its PD bends under it and lets the heel rise.

    a · (r × F) is written out as F · (a × r) with the cross product by components (this
    runs every physics step).
    """
    d, ix = state.data, state.ix
    axis = d.xaxis[ix.joint_slice]
    anchor = d.xanchor[ix.joint_slice]
    g = -state.model.opt.gravity[2]
    tau = (g * ix.subtree_mass_kg) * _cross_z(axis, d.subtree_com[ix.joint_body_ids] - anchor)
    leg, on_chain = _chains(ix, _on_toes(state, 0, split.point_xy[0]),
                            _on_toes(state, 1, split.point_xy[1]))
    on_leg = on_chain * split.share[leg]
    point = split.point_xy[leg]
    rx, ry, rz = point[:, 0] - anchor[:, 0], point[:, 1] - anchor[:, 1], -anchor[:, 2]
    ax, ay, az = axis.T
    fx, fy, fz = force_xy_n[0], force_xy_n[1], g * ix.total_mass_kg
    moment = fx * (ay * rz - az * ry) + fy * (az * rx - ax * rz) + fz * (ax * ry - ay * rx)
    return tau - on_leg * moment


_CHAINS: dict[tuple[bool, bool], tuple[ModelIndex, np.ndarray, np.ndarray]] = {}


def _chains(ix: ModelIndex, left_on_toes: bool, right_on_toes: bool) -> tuple[np.ndarray, np.ndarray]:
    """Per joint: the foot whose reaction passes through it (0 for a joint on no chain) and
    whether it is on a chain, the toe joint of a foot pushing on its toes joining it
    (remembered for the last index asked)."""
    key = (left_on_toes, right_on_toes)
    cached = _CHAINS.get(key)
    if cached is None or cached[0] is not ix:
        chain = ix.leg_side.copy()
        for side, on_toes in enumerate(key):
            if on_toes:
                chain[ix.toe_joint[side]] = side
        cached = _CHAINS[key] = (ix, np.maximum(chain, 0), chain >= 0)
    return cached[1], cached[2]


def _on_toes(state: SimState, side: int, point_xy: np.ndarray) -> bool:
    """The pushing point lies ahead of foot ``side``'s toe joint, on its toe segment."""
    body = state.ix.foot_body[side]
    frame = state.data.xmat[body]
    rx, ry = point_xy[0] - state.data.xpos[body, 0], point_xy[1] - state.data.xpos[body, 1]
    return bool(rx * frame[0] + ry * frame[3] > state.ix.sole_mtp_x_m)


def weight_n(state: SimState) -> float:
    """Body weight M g [N] under the model's current gravity."""
    return state.ix.total_mass_kg * -state.model.opt.gravity[2]


def com_height_m(state: SimState) -> float:
    """CoM height above the floor (z = 0)."""
    return float(state.com[2])


def cop_for_force(state: SimState, force_xy_n: np.ndarray) -> np.ndarray:
    """The CoP that makes a horizontal CoM force with no moment about the CoM (LIPM)."""
    return state.com[:2] - force_xy_n * com_height_m(state) / weight_n(state)


def force_for_cop(state: SimState, cop_xy: np.ndarray) -> np.ndarray:
    """The horizontal CoM force [N] that a CoP at ``cop_xy`` gives (inverse of the above)."""
    return (state.com[:2] - cop_xy) * weight_n(state) / com_height_m(state)
