"""The ``ppo`` strategy: a learned policy acting through the stance PD targets.

The policy is the shipped one (``policies/ppo``, trained by :mod:`pushlab.rl.train`) or
any that :func:`pushlab.control.policy.load_policy` loads (``policy=`` a policy directory,
an ONNX file or ``module:callable``). The strategy holds the stance pose until the
reaction starts, then every ``control_dt_s`` computes the action from
:func:`pushlab.control.offset_pd.observation` and holds it; torques are
:func:`pushlab.control.offset_pd.offset_torques`, exactly what the training environment
applies. Stepping is allowed (``in_place = False``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pushlab.control.offset_pd import observation, offset_targets, target_torques
from pushlab.control.policy import load_policy
from pushlab.sim.state import SimState

DEFAULT_POLICY_DIR = Path(__file__).resolve().parents[2] / "policies" / "ppo"


class PPOStrategy:
    """``ppo``: the shipped (or ``policy=PATH``) learned policy, see the module doc."""

    name = "ppo"
    in_place = False
    required_steps: int | None = None
    control_period_s: float | None = None

    def __init__(self, q_stance: np.ndarray, policy: str | Path = DEFAULT_POLICY_DIR) -> None:
        self.q_stance = np.asarray(q_stance, dtype=float).copy()
        self.policy = load_policy(policy)
        self.action = np.zeros(len(self.q_stance))
        self.targets = self.q_stance.copy()
        self.active = False
        self._ticks = 0
        self._substeps = 1

    @property
    def phase(self) -> str:
        return "ppo" if self.active else "stance"

    def reset(self, state: SimState) -> None:
        self._substeps = max(1, round(self.policy.control_dt_s / state.control_period_s))
        self.action = np.zeros(len(self.q_stance))
        self.targets = offset_targets(self.q_stance, self.action, self.policy.action_scale_rad)
        self.active = False
        self._ticks = 0

    def activate(self, state: SimState) -> None:
        self.active = True

    def torques(self, state: SimState) -> np.ndarray:
        if self.active:
            if self._ticks % self._substeps == 0:
                self.action = self.policy.act(observation(state, self.q_stance))
                self.targets = offset_targets(self.q_stance, self.action, self.policy.action_scale_rad)
            self._ticks += 1
        return target_torques(state, self.targets)

    def events(self) -> list[tuple[str, dict]]:
        return []
