"""Strategy names to constructors; the CLI and the campaign engine resolve names here."""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from pathlib import Path

import numpy as np

from pushlab.control.ankle import AnkleStrategy, StanceController
from pushlab.control.crossover_step import CrossoverStrategy
from pushlab.control.domains import DEFAULT_DOMAINS
from pushlab.control.hip import HipStrategy
from pushlab.control.mixed import MixedStrategy
from pushlab.control.multi_step import FIRST_STEP_TABLE, MultiStepStrategy
from pushlab.control.passive import PassiveController
from pushlab.control.policy import policy_files
from pushlab.control.ppo import DEFAULT_POLICY_DIR, PPOStrategy
from pushlab.control.single_step import POLICY_DIR, double_step, single_step
from pushlab.control.stepping import TABLE_STRATEGIES
from pushlab.sim.strategy import Strategy

StrategyFactory = Callable[..., Strategy]
"""Builds a strategy from the stance pose (joint angles, JOINT_NAMES order) and options."""

STRATEGIES: dict[str, StrategyFactory] = {
    "none": lambda q_stance, **_: PassiveController(),
    "stance": StanceController,
    "ankle": AnkleStrategy,
    "hip": HipStrategy,
    "single-step": single_step,
    "double-step": double_step,
    "crossover": CrossoverStrategy,
    "multi-step": MultiStepStrategy,
    "multi-step-regulated": lambda q_stance, **options: MultiStepStrategy(q_stance, regulate=True, **options),
    "mixed": lambda q_stance, **options: MixedStrategy(q_stance, make_strategy, **options),
    "mixed-oracle": lambda q_stance, **options: MixedStrategy(q_stance, make_strategy, mode="oracle",
                                                              **options),
    "ppo": PPOStrategy,
}

DESCRIPTIONS: dict[str, tuple[str, str]] = {
    "none": ("no torques: the body falls (a baseline for the verdict)", "-"),
    "stance": ("PD hold of the quiescent stance pose, no balance feedback", "IV-A Eq. 3"),
    "ankle": ("ankle strategy: a CoM virtual force mapped to joint torques", "III-A Eq. 1-2"),
    "hip": ("hip strategy: ankle strategy with a hip/waist synergy s = 3, two phases", "III-B"),
    "single-step": ("one step on a pose control graph, controls from a TPS table", "IV-A, IV-B, V"),
    "double-step": ("single step, then the trailing foot brought beside it (or a catch)",
                    "IV-B, V"),
    "crossover": ("sideways step of the unloaded leg around the stance foot (beyond the paper)",
                  "VII (future work)"),
    "multi-step": ("walks along the push, each step aimed past the capture point, until "
                   "slow, then stands", "IV-C, IV-B"),
    "multi-step-regulated": ("multi-step with the torso up-vector regulated per step by a "
                             "preview-fit model (RV_n = 0.9 RV_n-1)", "IV-C"),
    "mixed": ("picks a strategy from the CoM velocity at reaction start (domains)", "V, Fig. 3"),
    "mixed-oracle": ("mixed, picking by the known push force (labelled oracle)", "V, Fig. 4"),
    "ppo": ("learned policy (PPO, stable-baselines3) on joint-target offsets", "- (a baseline)"),
}
"""Per strategy: a one-line description and the paper section it implements."""
POLICY_STRATEGIES = ("ppo",)
"""Strategies that run a learned policy and take ``policy=`` (a policy directory, an ONNX
file or ``module:callable``, :func:`pushlab.control.policy.load_policy`)."""


def strategy_factory(name: str) -> StrategyFactory:
    """The constructor of a named strategy; raises ``KeyError`` naming the unknown one."""
    try:
        return STRATEGIES[name]
    except KeyError:
        raise KeyError(f"unknown strategy {name!r} (known: {', '.join(STRATEGIES)})") from None


def make_strategy(name: str, q_stance: np.ndarray, **options: object) -> Strategy:
    """A fresh strategy by name; raises ``KeyError`` naming the unknown strategy."""
    return strategy_factory(name)(q_stance, **options)


def _table(name: str) -> Callable[[dict], list[Path]]:
    def files(options: dict) -> list[Path]:
        if "table" in options:
            return [Path(str(options["table"]))]
        return [] if "controls" in options else [POLICY_DIR / f"{name}.json"]
    return files


def _mixed(options: dict) -> list[Path]:
    return [Path(str(options.get("domains", DEFAULT_DOMAINS)))] + [
        POLICY_DIR / f"{name}.json" for name in TABLE_STRATEGIES]


def _ppo(options: dict) -> list[Path]:
    return policy_files(options.get("policy", DEFAULT_POLICY_DIR))


ARTIFACTS: dict[str, Callable[[dict], list[Path]]] = {
    **{name: _table(name) for name in TABLE_STRATEGIES},
    "multi-step": _table(FIRST_STEP_TABLE), "multi-step-regulated": _table(FIRST_STEP_TABLE),
    "mixed": _mixed, "mixed-oracle": _mixed, "ppo": _ppo}
"""The files a strategy reads (control tables, domains, policy weights) given its options."""


def artifact_digest(name: str, options: dict) -> str:
    """SHA-256 over the contents of the files strategy ``name`` reads with ``options`` (a
    missing file counts as such), so a trial id changes when a table or policy does."""
    digest = hashlib.sha256()
    for path in ARTIFACTS.get(name, lambda _: [])(options):
        digest.update(hashlib.sha256(path.read_bytes()).digest() if path.is_file() else b"missing")
    return digest.hexdigest()
