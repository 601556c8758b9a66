"""``residual-ppo``: a learned correction added to the mixed controller's torques.

The mixed controller (paper V, :mod:`pushlab.control.mixed`) runs unchanged; every
``control_dt_s`` a policy reads :func:`residual_observation` (the learning environment's
observation plus the mixed controller's pick as a one-hot over
:data:`pushlab.control.domains.ORDER` and whether the reaction has started; never the push)
and its action a in [-1, 1]^N is held and added as torques ``a · RESIDUAL_SHARE ·
torque limit`` [N m]. A zero action adds exactly 0.0 to every torque, so a zero residual is
the mixed controller bit for bit.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from pushlab.control.domains import ORDER
from pushlab.control.mixed import MixedStrategy
from pushlab.control.offset_pd import OBS_DIM, observation
from pushlab.control.policy import Policy
from pushlab.sim.state import SimState
from pushlab.sim.strategy import Strategy

RESIDUAL_SHARE = 0.2
"""The largest residual torque as a share of each joint's torque limit: enough to shift a
foot placement or a hip torque, not enough to replace the controller."""
RESIDUAL_OBS_DIM = OBS_DIM + len(ORDER) + 1


def residual_observation(state: SimState, q_stance: np.ndarray, mixed: MixedStrategy,
                         active: bool) -> np.ndarray:
    """The residual policy's observation (module doc), float32."""
    pick = np.array([mixed.picked == name for name in ORDER], dtype=np.float32)
    return np.concatenate([observation(state, q_stance), pick, [np.float32(active)]]).astype(np.float32)


class ResidualStrategy:
    """The mixed controller plus a policy's held torque correction (module doc)."""

    name = "residual-ppo"
    in_place = False
    required_steps: int | None = None

    def __init__(self, q_stance: np.ndarray, make: Callable[[str, np.ndarray], Strategy],
                 policy: Policy, **mixed_options: object) -> None:
        self.q_stance = np.asarray(q_stance, dtype=float).copy()
        self.mixed = MixedStrategy(self.q_stance, make, **mixed_options)
        self.policy = policy
        self.residual_nm = np.zeros(len(self.q_stance))
        self.active = False
        self._ticks = 0
        self._substeps = 1
        self._scale_nm = np.zeros(len(self.q_stance))

    @property
    def phase(self) -> str:
        return self.mixed.phase

    @property
    def control_period_s(self) -> float | None:
        return self.mixed.control_period_s

    @property
    def picked(self) -> str | None:
        return self.mixed.picked

    def reset(self, state: SimState) -> None:
        self._substeps = max(1, round(self.policy.control_dt_s / state.control_period_s))
        self._scale_nm = RESIDUAL_SHARE * state.ix.torque_limit
        self.residual_nm = np.zeros(len(self.q_stance))
        self.active = False
        self._ticks = 0
        self.mixed.reset(state)

    def activate(self, state: SimState) -> None:
        self.mixed.activate(state)
        self.active = True

    def torques(self, state: SimState) -> np.ndarray:
        tau = self.mixed.torques(state)
        if self.active:
            if self._ticks % self._substeps == 0:
                obs = residual_observation(state, self.q_stance, self.mixed, self.active)
                self.residual_nm = self._scale_nm * self.policy.act(obs)
            self._ticks += 1
        return tau + self.residual_nm

    def events(self) -> list[tuple[str, dict]]:
        return self.mixed.events()
