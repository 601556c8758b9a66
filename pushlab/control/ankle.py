"""The ankle strategy (paper III-A) and the hip strategy (III-B), layered on the stance PD.

Gains (Eq. 1) are set for the whole-body CoM as a critically damped mass-spring:
kp = M ω², kd = 2 ζ M ω with ω = 3 rad/s and ζ = 1 (M from the model), so a displaced
CoM returns in about a second without overshoot, well inside what the feet can push.
"""

from __future__ import annotations

import numpy as np

from pushlab.control.gravity import gravity_torques, support_from_com
from pushlab.control.pd import pd_torques
from pushlab.control.virtual_force import com_force, leg_torques
from pushlab.model import names as N
from pushlab.sim.state import SimState

OMEGA_RADPS = 3.0
DAMPING_RATIO = 1.0

HIP_SYNERGY = 3.0
"""s in τ_v-hip = s τ_v-ankle (III-B)."""
HIP_YIELD_KP_FRACTION = 0.2
"""Hip kp during the yielding phase (III-B)."""
HIP_REGAIN_S = 2.0
"""β1: the hip kp regains linearly over this time in the recovery phase (III-B)."""
HIP_FORWARD_CONE_DEG = 45.0
"""The hip strategy is used when the CoM velocity at reaction start is within this angle
of straight ahead (+x); other pushes fall back to the ankle strategy (III-B)."""


class AnkleStrategy:
    """Stance PD + gravity compensation + Eq. 1/2 virtual CoM force after reaction start.

    ``p_desired`` is the CoM of the quiescent stance, remembered at ``reset``.
    """

    name = "ankle"
    in_place = True

    def __init__(self, q_stance: np.ndarray, omega_radps: float = OMEGA_RADPS,
                 damping_ratio: float = DAMPING_RATIO) -> None:
        self.q_desired = np.asarray(q_stance, dtype=float).copy()
        self.omega_radps = omega_radps
        self.damping_ratio = damping_ratio
        self.active = False
        self._phase = "stance"
        self._events: list[tuple[str, dict]] = []
        self.p_desired = np.zeros(3)
        self.kp_npm = self.kd_nspm = 0.0

    @property
    def phase(self) -> str:
        return self._phase

    def reset(self, state: SimState) -> None:
        mass = state.ix.total_mass_kg
        self.kp_npm = mass * self.omega_radps ** 2
        self.kd_nspm = 2.0 * self.damping_ratio * mass * self.omega_radps
        self.p_desired = state.com.copy()

    def activate(self, state: SimState) -> None:
        self.active = True
        self._phase = "ankle"

    def kp_scale(self, state: SimState) -> np.ndarray | None:
        """Per-joint multiplier of the stance kp (None: unchanged)."""
        return None

    def torques(self, state: SimState) -> np.ndarray:
        ix = state.ix
        scale = self.kp_scale(state)
        kp = ix.kp if scale is None else ix.kp * scale
        support = support_from_com(state)
        tau = pd_torques(state.q, state.qdot, self.q_desired, kp, ix.kd)
        tau += gravity_torques(state, support)
        if self.active:
            f = com_force(state.com, state.com_vel, self.p_desired, self.kp_npm, self.kd_nspm)
            tau += self.reaction_torques(state, f, support)
        return tau

    def reaction_torques(self, state: SimState, force_n: np.ndarray, support) -> np.ndarray:
        """Eq. 2 at the ankles, knees and hips of the stance legs."""
        return leg_torques(state, force_n, support)

    def events(self) -> list[tuple[str, dict]]:
        out, self._events = self._events, []
        return out


class HipStrategy(AnkleStrategy):
    """Ankle strategy plus the hip/ankle synergy τ_v-hip = s τ_v-ankle and a yielding hip.

    Yield phase: hip flexion kp at 20 %; when the CoM velocity has turned by more than
    90° (ṗ_t · ṗ_0 <= 0) the recovery phase starts and the kp regains linearly over β1.
    """

    name = "hip"

    def __init__(self, q_stance: np.ndarray, synergy: float = HIP_SYNERGY) -> None:
        super().__init__(q_stance)
        self.synergy = synergy
        self.v0 = np.zeros(3)
        self.recovery_start_s: float | None = None
        self._hip_flex: np.ndarray | None = None
        self._ankle_flex: np.ndarray | None = None

    def reset(self, state: SimState) -> None:
        super().reset(state)
        joints = [state.ix.joint_index(N.side_name(s, "hip_flex")) for s in N.SIDES]
        self._hip_flex = np.array(joints)

    def activate(self, state: SimState) -> None:
        super().activate(state)
        self.v0 = state.com_vel.copy()
        self.v0[2] = 0.0
        heading = np.degrees(np.arctan2(self.v0[1], self.v0[0]))
        forward = self.v0[0] > 0 and abs(heading) <= HIP_FORWARD_CONE_DEG
        self._phase = "yield" if forward else "ankle"
        self._events.append(("hip_mode", {"mode": self._phase, "com_vel_mps": self.v0[:2].tolist()}))

    def kp_scale(self, state: SimState) -> np.ndarray | None:
        if self._phase == "ankle" or self._phase == "stance":
            return None
        if self._phase == "yield" and float(np.dot(state.com_vel[:2], self.v0[:2])) <= 0.0:
            self._phase = "recovery"
            self.recovery_start_s = state.time_s
            self._events.append(("phase_switch", {"from": "yield", "to": "recovery"}))
        if self._phase == "yield":
            frac = HIP_YIELD_KP_FRACTION
        else:
            ramp = (state.time_s - self.recovery_start_s) / HIP_REGAIN_S
            frac = HIP_YIELD_KP_FRACTION + (1 - HIP_YIELD_KP_FRACTION) * min(1.0, ramp)
        scale = np.ones(len(state.ix.kp))
        scale[self._hip_flex] = frac
        return scale

    def reaction_torques(self, state: SimState, force_n: np.ndarray, support) -> np.ndarray:
        tau = leg_torques(state, force_n, support)
        if self._phase in ("yield", "recovery"):
            tau += self._hip_synergy(state, force_n, support)
        return tau

    def _hip_synergy(self, state: SimState, force_n: np.ndarray, support) -> np.ndarray:
        """τ_v-hip = s τ_v-ankle, per stance leg.

        The ankle's Eq. 2 torque turns the foot by -τ_v (τ_v = (c - p_ankle) × f); the hip
        applies s times that torque to the pelvis, so the trunk pitches into the push
        (hip flexion for a forward push) and the reaction decelerates the CoM.
        """
        d, ix = state.data, state.ix
        tau = np.zeros(len(ix.kp))
        for side, name in enumerate(N.SIDES):
            ankle = d.xanchor[ix.joint_slice][ix.joint_index(N.side_name(name, "ankle_flex"))]
            tau_v = np.cross(state.com - ankle, force_n) * support.share[side]
            for dof in ("hip_flex", "hip_abd", "hip_rot"):
                j = ix.joint_index(N.side_name(name, dof))
                tau[j] += self.synergy * float(d.xaxis[ix.joint_slice][j] @ tau_v)
        return tau
