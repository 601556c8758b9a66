"""The ``none`` strategy: zero torque at every joint (the stance controller lives with the
strategies it underlies, in :mod:`pushlab.control.ankle`)."""

from __future__ import annotations

import numpy as np

from pushlab.sim.state import SimState


class PassiveController:
    """``none``: zero torque at every joint, before and after the push."""

    name = "none"
    in_place = True
    required_steps: int | None = None
    control_period_s: float | None = None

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
