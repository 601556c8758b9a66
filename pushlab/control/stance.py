"""The ``stance`` and ``none`` strategies: hold the quiescent pose, or do nothing."""

from __future__ import annotations

import numpy as np

from pushlab.control.gravity import gravity_torques, support_from_com
from pushlab.control.pd import pd_torques
from pushlab.sim.state import SimState


class StanceController:
    """PD pose control (Eq. 3) on the quiescent stance pose plus gravity compensation.

    Gains are the per-joint ``kp``/``kd`` of the joint table; the gravity term is
    :func:`pushlab.control.gravity.gravity_torques` with the weight split under the CoM.
    """

    name = "stance"
    in_place = True

    def __init__(self, q_stance: np.ndarray, gravity_compensation: bool = True) -> None:
        self.q_desired = np.asarray(q_stance, dtype=float).copy()
        self.gravity_compensation = gravity_compensation

    @property
    def phase(self) -> str:
        return "stance"

    def reset(self, state: SimState) -> None:
        """Nothing to remember: the target pose is fixed."""

    def activate(self, state: SimState) -> None:
        """The stance controller does not react: it keeps holding the pose."""

    def torques(self, state: SimState) -> np.ndarray:
        tau = pd_torques(state.q, state.qdot, self.q_desired, state.ix.kp, state.ix.kd)
        if self.gravity_compensation:
            tau += gravity_torques(state, support_from_com(state))
        return tau

    def events(self) -> list[tuple[str, dict]]:
        return []


class PassiveController:
    """``none``: zero torque at every joint, before and after the push."""

    name = "none"
    in_place = True

    @property
    def phase(self) -> str:
        return "passive"

    def reset(self, state: SimState) -> None:
        """Nothing to set up."""

    def activate(self, state: SimState) -> None:
        """Nothing to react with."""

    def torques(self, state: SimState) -> np.ndarray:
        return np.zeros(len(state.ix.joint_ids))

    def events(self) -> list[tuple[str, dict]]:
        return []
