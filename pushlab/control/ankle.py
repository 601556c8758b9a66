"""The ankle strategy (paper III-A), layered on the stance PD; the hip strategy (III-B) is
in :mod:`pushlab.control.hip`.

Ankle: a virtual CoM force f = kp (p_desired - p) - kd ṗ (Eq. 1), realised through the
stance legs as the ground reaction that pushes the CoM with f (Eq. 2 as a Jacobian
transpose, :mod:`pushlab.control.support`). Gains are a critically damped mass-spring on
the whole-body CoM: kp = M ω², kd = 2 ζ M ω, ω = 3 rad/s, ζ = 1. Departure from III-A:
the load split that places the CoP for f is regulated on the measured foot loads
(:func:`pushlab.control.support.regulate_load`; in every strategy from the start,
:meth:`StanceController.held_split`), and the force realised is the one that
regulated CoP gives with no moment about the CoM. A sideways push rolls the body and
unloads the foot on the push side; the open-loop split would shift the CoP further
away from it and lift it (a step), whereas the regulated one presses it down and trades
part of f for keeping both feet on the floor.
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
from pushlab.sim.state import SimState

OMEGA_RADPS = 3.0
DAMPING_RATIO = 1.0


def com_force(p: np.ndarray, pdot: np.ndarray, p_desired: np.ndarray, kp_npm: float,
              kd_nspm: float) -> np.ndarray:
    """Eq. 1, horizontal components [N] (height is left to the pose PD)."""
    return kp_npm * (p_desired[:2] - p[:2]) - kd_nspm * pdot[:2]


class StanceController:
    """PD pose control (Eq. 3) on the stance pose plus gravity compensation; never reacts.

    Gains are the joint table's ``kp``/``kd``; the weight is carried with the combined
    CoP under the CoM (:func:`pushlab.control.support.support_torques` with f = 0).
    Both feet are held as stance feet, their loads regulated (:meth:`held_split`), until
    a subclass's reaction takes over: in-place strategies add a CoM force after
    ``activate``, stepping strategies lift a foot.
    """

    name = "stance"
    in_place = True
    required_steps: int | None = None
    control_period_s: float | None = None
    """The model's control period (:mod:`pushlab.sim.servo`)."""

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
        split = self.held_split(state, state.com[:2] if force is None else cop_for_force(state, force))
        return tau + support_torques(state, split, force_for_cop(state, split.cop_xy))

    def held_split(self, state: SimState, cop_xy: np.ndarray) -> SupportSplit:
        """Both feet carry the body toward ``cop_xy`` whatever contacts they sense, their
        loads regulated (:func:`pushlab.control.support.regulate_load`).

        A foot rolling on an edge flickers out of contact for a millisecond or two; with
        the sensed contacts the split would hand all the weight to the other foot, and the
        leg that stopped pressing lets the rolling pelvis lift the foot for real.
        """
        return regulate_load(state, split_for_cop(state, cop_xy, feet_down=(True, True)))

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
