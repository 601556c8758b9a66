"""The ankle strategy (paper III-A) and the hip strategy (III-B), layered on the stance PD.

Ankle: a virtual CoM force f = kp (p_desired - p) - kd ṗ (Eq. 1), realised through the
stance legs as the ground reaction that pushes the CoM with f (Eq. 2 as a Jacobian
transpose, :mod:`pushlab.control.support`). Gains are a critically damped mass-spring on
the whole-body CoM: kp = M ω², kd = 2 ζ M ω, ω = 3 rad/s, ζ = 1. Departure from III-A:
the load split that places the CoP for f is regulated on the measured foot loads
(:func:`pushlab.control.support.regulate_load`), and the force realised is the one that
regulated CoP gives with no moment about the CoM. A sideways push leaves the far foot
nearly unloaded by the body's roll; the open-loop split would shift the CoP further
toward the near foot and lift the far one (a step), whereas the regulated one presses
it down and trades part of f for keeping both feet on the floor.

Hip: the same plus the hip/ankle synergy τ_v-hip = s τ_v-ankle (s = 3) and a hip that
yields: hip flexion kp at 20 % until the CoM velocity has turned by more than 90°
(ṗ_t · ṗ_0 <= 0), then regaining linearly over β1 = 2 s. Used for pushes that move the
CoM forward; others fall back to the ankle strategy.
"""

from __future__ import annotations

import numpy as np

from pushlab.control.pd import pd_torques
from pushlab.control.support import (
    SupportSplit,
    cop_for_force,
    force_for_cop,
    regulate_load,
    split_for_cop,
    support_torques,
)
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
"""The hip strategy is used when the CoM velocity at reaction start points within this
angle of straight ahead (+x); other pushes fall back to the ankle strategy (III-B)."""


def com_force(p: np.ndarray, pdot: np.ndarray, p_desired: np.ndarray, kp_npm: float,
              kd_nspm: float) -> np.ndarray:
    """Eq. 1, horizontal components [N] (height is left to the pose PD)."""
    return kp_npm * (p_desired[:2] - p[:2]) - kd_nspm * pdot[:2]


class StanceController:
    """PD pose control (Eq. 3) on the stance pose plus gravity compensation; never reacts.

    Gains are the joint table's ``kp``/``kd``; the weight is carried with the combined
    CoP under the CoM (:func:`pushlab.control.support.support_torques` with f = 0).
    Subclasses add a CoM force after ``activate``; its split is regulated on the measured
    foot loads (:func:`pushlab.control.support.regulate_load`), the stance split is not.
    """

    name = "stance"
    in_place = True

    def __init__(self, q_stance: np.ndarray) -> None:
        self.q_desired = np.asarray(q_stance, dtype=float).copy()
        self.active = False
        self._phase = "stance"
        self._events: list[tuple[str, dict]] = []

    @property
    def phase(self) -> str:
        return self._phase

    def reset(self, state: SimState) -> None:
        """Nothing to remember for the stance controller."""

    def activate(self, state: SimState) -> None:
        """The stance controller keeps holding the pose."""

    def kp_scale(self, state: SimState) -> np.ndarray | None:
        """Per-joint multiplier of the stance kp (None: unchanged)."""
        return None

    def com_force(self, state: SimState) -> np.ndarray | None:
        """The horizontal CoM force to realise now (None: just carry the weight)."""
        return None

    def torques(self, state: SimState) -> np.ndarray:
        ix = state.ix
        scale = self.kp_scale(state)
        kp = ix.kp if scale is None else ix.kp * scale
        tau = pd_torques(state.q, state.qdot, self.q_desired, kp, ix.kd)
        force = self.com_force(state)
        if force is None:
            split = split_for_cop(state, state.com[:2])
            return tau + support_torques(state, split, np.zeros(2))
        split = regulate_load(state, split_for_cop(state, cop_for_force(state, force)))
        tau += support_torques(state, split, force_for_cop(state, split.cop_xy))
        return tau + self.extra_torques(state, force, split)

    def extra_torques(self, state: SimState, force: np.ndarray, split: SupportSplit) -> np.ndarray:
        """Torques a strategy adds on top of the CoM force (none here)."""
        return np.zeros(len(state.ix.kp))

    def events(self) -> list[tuple[str, dict]]:
        out, self._events = self._events, []
        return out


class AnkleStrategy(StanceController):
    """Stance plus the Eq. 1 CoM force after reaction start, its load split regulated on
    the measured foot loads (module docstring); ``p_desired`` is the CoM of the quiescent
    stance, remembered at ``reset``."""

    name = "ankle"

    def __init__(self, q_stance: np.ndarray, omega_radps: float = OMEGA_RADPS,
                 damping_ratio: float = DAMPING_RATIO) -> None:
        super().__init__(q_stance)
        self.omega_radps = omega_radps
        self.damping_ratio = damping_ratio
        self.p_desired = np.zeros(3)
        self.kp_npm = self.kd_nspm = 0.0

    def reset(self, state: SimState) -> None:
        mass = state.ix.total_mass_kg
        self.kp_npm = mass * self.omega_radps ** 2
        self.kd_nspm = 2.0 * self.damping_ratio * mass * self.omega_radps
        self.p_desired = state.com.copy()

    def activate(self, state: SimState) -> None:
        self.active = True
        self._phase = "ankle"

    def com_force(self, state: SimState) -> np.ndarray | None:
        if not self.active:
            return None
        return com_force(state.com, state.com_vel, self.p_desired, self.kp_npm, self.kd_nspm)


class HipStrategy(AnkleStrategy):
    """Ankle strategy plus the III-B hip/ankle synergy and the yielding hip."""

    name = "hip"

    def __init__(self, q_stance: np.ndarray, synergy: float = HIP_SYNERGY) -> None:
        super().__init__(q_stance)
        self.synergy = synergy
        self.v0 = np.zeros(2)
        self.recovery_start_s = 0.0
        self._hip_flex = np.zeros(0, dtype=int)

    def reset(self, state: SimState) -> None:
        super().reset(state)
        self._hip_flex = np.array([state.ix.joint_index(N.side_name(s, "hip_flex"))
                                   for s in N.SIDES])

    def activate(self, state: SimState) -> None:
        super().activate(state)
        self.v0 = state.com_vel[:2].copy()
        heading = np.degrees(np.arctan2(self.v0[1], self.v0[0]))
        forward = self.v0[0] > 0 and abs(heading) <= HIP_FORWARD_CONE_DEG
        self._phase = "yield" if forward else "ankle"
        self._events.append(("hip_mode", {"mode": self._phase, "com_vel_mps": self.v0.tolist()}))

    def kp_scale(self, state: SimState) -> np.ndarray | None:
        if self._phase not in ("yield", "recovery"):
            return None
        if self._phase == "yield" and float(state.com_vel[:2] @ self.v0) <= 0.0:
            self._phase = "recovery"
            self.recovery_start_s = state.time_s
            self._events.append(("phase_switch", {"from": "yield", "to": "recovery"}))
        frac = HIP_YIELD_KP_FRACTION
        if self._phase == "recovery":
            ramp = min(1.0, (state.time_s - self.recovery_start_s) / HIP_REGAIN_S)
            frac += (1.0 - HIP_YIELD_KP_FRACTION) * ramp
        scale = np.ones(len(state.ix.kp))
        scale[self._hip_flex] = frac
        return scale

    def extra_torques(self, state: SimState, force: np.ndarray, split: SupportSplit) -> np.ndarray:
        """τ_v-hip = s τ_v-ankle per stance leg (III-B).

        The ankle's Eq. 2 virtual torque is τ_v = (c - p_ankle) × f; the hip applies s times
        it to the pelvis, so the trunk pitches into the push (hip flexion for a forward
        push) and the reaction on the legs decelerates the CoM.
        """
        tau = np.zeros(len(state.ix.kp))
        if self._phase not in ("yield", "recovery"):
            return tau
        d, ix = state.data, state.ix
        f3 = np.array([force[0], force[1], 0.0])
        axes = d.xaxis[ix.joint_slice]
        for side, name in enumerate(N.SIDES):
            ankle = d.xanchor[ix.joint_slice][ix.joint_index(N.side_name(name, "ankle_flex"))]
            tau_v = np.cross(state.com - ankle, f3) * split.share[side]
            for dof in ("hip_flex", "hip_abd", "hip_rot"):
                j = ix.joint_index(N.side_name(name, dof))
                tau[j] += self.synergy * float(axes[j] @ tau_v)
        return tau
