"""The hip strategy (paper III-B), layered on the ankle strategy (III-A).

For a push that moves the CoM forward the hip flexes with the synergy τ_v-hip = s τ_v-ankle
(s = 3): the trunk pitches into the push, and the angular momentum it gains lets the ground
push the CoM back harder than the CoP alone allows (the CMP leaves the sole). The hip kp
yields to 20 % until the CoM velocity has turned by more than 90° (ṗ_t · ṗ_0 <= 0) and
regains linearly over β1 = 2 s. Other pushes fall back to the ankle strategy.

Departures from the paper, each needed for the mechanism to work on this model:

- The hip servo holds the pelvis pitch in the world frame (as SIMBICON holds the torso), with
  both hips' gains, instead of the hip joint angle; the yield and the regain apply to it.
  With a joint-space hip the synergy folds the trunk onto the thighs instead of turning
  the upper body about its CoM.
- The stance ankles comply while the hip acts (kp 0, kd 30 %, regaining with the hip):
  the hip's reaction must swing the legs back so the pelvis moves back under the trunk;
  a stiff ankle passes it to the feet and pulls the CoP back from the toes.
- The waist bends with the hips: while yielding its flexion carries the hips' summed
  synergy torque (WAIST_SYNERGY), so the synergy's torques on the pelvis cancel and it
  pitches the trunk above the waist against the legs; the waist kp yields
  (WAIST_YIELD_KP_FRACTION) and regains with the hips'. The trunk above the waist is the
  larger flywheel (the in-place optimal-control bound, :mod:`pushlab.search.sagittal_bound`,
  rises from 1.23x to 1.6x the ankle-only bound when the waist is free). The waist's part
  fades out as the CoM heading at reaction start leaves straight ahead
  (WAIST_CONE_DEG): on a diagonal push the foot on the pusher's side carries little load
  and the bow's reaction slides it.
- The synergy acts only while the Eq. 1 force opposes the initial CoM velocity
  (f · ṗ_0 < 0). Once the CoM swings back in the recovery phase the force points forward,
  and the same synergy would extend the hips and throw the trunk back over the heels:
  the paper's hip strategy is for forward CoM motion only.
"""

from __future__ import annotations

import numpy as np

from pushlab.control.ankle import AnkleStrategy, com_force
from pushlab.control.pd import pd_torques
from pushlab.control.ramp import ramp
from pushlab.control.support import cop_for_force, force_for_cop, split_for_cop, support_torques
from pushlab.model import names as N
from pushlab.sim.state import SimState

HIP_SYNERGY = 3.0
"""s in τ_v-hip = s τ_v-ankle (III-B)."""
HIP_YIELD_KP_FRACTION = 0.2
"""Hip kp during the yielding phase (III-B)."""
HIP_REGAIN_S = 2.0
"""β1: the hip kp regains linearly over this time in the recovery phase (III-B)."""
HIP_FORWARD_CONE_DEG = 45.0
"""The hip strategy is used when the CoM velocity at reaction start points within this
angle of straight ahead (+x); other pushes fall back to the ankle strategy (III-B)."""
WAIST_SYNERGY = 1.0
"""Waist flexion torque while yielding, as a multiple of the hips' summed synergy torque."""
WAIST_YIELD_KP_FRACTION = 0.0
"""Waist flexion kp during the yielding phase; it regains with the hip kp."""
WAIST_CONE_DEG = 22.5
"""The waist's synergy falls linearly from straight ahead to zero at this CoM heading."""
ANKLE_YIELD_KP_FRACTION = 0.0
ANKLE_YIELD_KD_FRACTION = 0.3
"""Stance ankle gains while the hip acts; they regain with the hip kp."""


def pelvis_pitch(state: SimState) -> tuple[float, float]:
    """World pitch of the pelvis [rad] (forward lean > 0) and its rate [rad/s]."""
    rot = state.data.xmat[state.ix.pelvis_body].reshape(3, 3)
    omega_world = rot @ state.data.qvel[3:6]
    return float(np.arctan2(rot[0, 2], rot[2, 2])), float(omega_world[1])


class HipStrategy(AnkleStrategy):
    """Ankle strategy plus the III-B hip/ankle synergy, the yielding hip and waist."""

    name = "hip"

    def __init__(self, q_stance: np.ndarray, synergy: float = HIP_SYNERGY) -> None:
        super().__init__(q_stance)
        self.synergy = synergy
        self.v0 = np.zeros(2)
        self.recovery_start_s = 0.0
        self.waist_share = 0.0
        self._hip_flex = np.zeros(0, dtype=int)
        self._ankle_flex = np.zeros(0, dtype=int)
        self._waist_flex = 0
        self._pitch_ref: float | None = None

    def reset(self, state: SimState) -> None:
        super().reset(state)
        self._hip_flex, self._ankle_flex = (
            np.array([state.ix.joint_index(N.side_name(s, dof)) for s in N.SIDES])
            for dof in ("hip_flex", "ankle_flex"))
        self._waist_flex = state.ix.joint_index("waist_flex")
        self._pitch_ref = None

    def activate(self, state: SimState) -> None:
        super().activate(state)
        self.v0 = state.com_vel[:2].copy()
        heading_deg = abs(float(np.degrees(np.arctan2(self.v0[1], self.v0[0]))))
        forward = self.v0[0] > 0 and heading_deg <= HIP_FORWARD_CONE_DEG
        self.waist_share = WAIST_SYNERGY * max(0.0, 1.0 - heading_deg / WAIST_CONE_DEG)
        self._phase = "yield" if forward else "ankle"
        self._events.append(("hip_mode", {"mode": self._phase, "com_vel_mps": self.v0.tolist()}))

    def _regain(self, state: SimState) -> float:
        """0 while yielding, rising linearly to 1 over β1 in recovery; switches the phase."""
        if self._phase == "yield" and float(state.com_vel[:2] @ self.v0) <= 0.0:
            self._phase = "recovery"
            self.recovery_start_s = state.time_s
            self._events.append(("phase_switch", {"from": "yield", "to": "recovery"}))
        if self._phase == "yield":
            return 0.0
        return ramp(state.time_s, self.recovery_start_s, HIP_REGAIN_S)

    def kp_scale(self, state: SimState) -> np.ndarray | None:
        """Hip kp (applied to the world pitch servo), waist and ankle kp while yielding."""
        if self._phase not in ("yield", "recovery"):
            return None
        regain = self._regain(state)
        scale = np.ones(len(state.ix.kp))
        for joints, fraction in ((self._hip_flex, HIP_YIELD_KP_FRACTION),
                                 (self._waist_flex, WAIST_YIELD_KP_FRACTION),
                                 (self._ankle_flex, ANKLE_YIELD_KP_FRACTION)):
            scale[joints] = fraction + (1.0 - fraction) * regain
        return scale

    def torques(self, state: SimState) -> np.ndarray:
        """Stance PD with yielding hip, waist and compliant ankles, the Eq. 1 force through
        the legs, the world pitch servo and the synergy on the hips and the waist."""
        if self._pitch_ref is None:
            self._pitch_ref = pelvis_pitch(state)[0]
        scale = self.kp_scale(state)
        if scale is None:
            return super().torques(state)
        ix = state.ix
        regain = self._regain(state)
        kd = ix.kd.astype(float)
        kd[self._ankle_flex] *= ANKLE_YIELD_KD_FRACTION + (1.0 - ANKLE_YIELD_KD_FRACTION) * regain
        tau = pd_torques(state.q, state.qdot, self.q_desired, ix.kp * scale, kd)
        force = com_force(state.com, state.com_vel, self.p_desired, self.kp_npm, self.kd_nspm)
        split = split_for_cop(state, cop_for_force(state, force))
        pitch, rate = pelvis_pitch(state)
        hips = self._hip_flex
        trunk = (scale[hips[0]] * ix.kp[hips].sum() * (self._pitch_ref - pitch)
                 - ix.kd[hips].sum() * rate)
        tau[hips] = trunk * split.share
        tau += support_torques(state, split, force_for_cop(state, split.cop_xy))
        return tau + self._synergy(state, force, split.share)

    def _synergy(self, state: SimState, force: np.ndarray, share: np.ndarray) -> np.ndarray:
        """τ_v-hip = s τ_v-ankle per stance leg on hip flexion (III-B), and their sum times
        ``waist_share`` on the waist while yielding; zero unless f · ṗ_0 < 0.

        The ankle's Eq. 2 virtual torque is τ_v = (c - p_ankle) × f; s times it flexes the
        hip, pitching the trunk into a forward push.
        """
        tau = np.zeros(len(state.ix.kp))
        if float(force[:2] @ self.v0) >= 0.0:
            return tau
        d, ix = state.data, state.ix
        r = state.com - d.xanchor[ix.joint_slice][self._ankle_flex]
        axes = d.xaxis[ix.joint_slice][self._hip_flex]
        fx, fy = force[0], force[1]
        # r × (fx, fy, 0) by components, per stance leg (np.cross is slow on 3-vectors)
        tau_v = np.column_stack([-r[:, 2] * fy, r[:, 2] * fx, r[:, 0] * fy - r[:, 1] * fx])
        tau_v *= share[:, None]
        along = axes[:, 0] * tau_v[:, 0] + axes[:, 1] * tau_v[:, 1] + axes[:, 2] * tau_v[:, 2]
        tau[self._hip_flex] = self.synergy * along
        if self._phase == "yield":
            tau[self._waist_flex] = self.waist_share * tau[self._hip_flex].sum()
        return tau
