"""Strategy names to constructors; the CLI and the campaign engine resolve names here."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from pushlab.control.ankle import AnkleStrategy, StanceController
from pushlab.control.base import Strategy
from pushlab.control.hip import HipStrategy
from pushlab.control.mixed import MixedStrategy
from pushlab.control.passive import PassiveController
from pushlab.control.ppo import PPOStrategy
from pushlab.control.single_step import double_step, single_step

StrategyFactory = Callable[..., Strategy]
"""Builds a strategy from the stance pose (joint angles, JOINT_NAMES order) and options."""

STRATEGIES: dict[str, StrategyFactory] = {
    "none": lambda q_stance, **_: PassiveController(),
    "stance": StanceController,
    "ankle": AnkleStrategy,
    "hip": HipStrategy,
    "single-step": single_step,
    "double-step": double_step,
    "mixed": MixedStrategy,
    "mixed-oracle": lambda q_stance, **options: MixedStrategy(q_stance, mode="oracle", **options),
    "ppo": PPOStrategy,
}


def strategy_factory(name: str) -> StrategyFactory:
    """The constructor of a named strategy; raises ``KeyError`` naming the unknown one."""
    try:
        return STRATEGIES[name]
    except KeyError:
        raise KeyError(f"unknown strategy {name!r} (known: {', '.join(STRATEGIES)})") from None


def make_strategy(name: str, q_stance: np.ndarray, **options: object) -> Strategy:
    """A fresh strategy by name; raises ``KeyError`` naming the unknown strategy."""
    return strategy_factory(name)(q_stance, **options)
