"""Robustness to model changes (paper VI): a control table's sample pushes, run unaltered
on changed models (limb mass −5 %, −10 %, shank length +6 %)."""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Executor
from pathlib import Path

from pushlab.control.tables import ControlTable
from pushlab.engine.executor import run_in_order
from pushlab.search.steps import PUSH_DURATION_S
from pushlab.sim.push import PushSpec
from pushlab.trials.spec import TrialSpec


def robustness(table_path: str | Path, variants: list[str], executor: Executor,
               on_trial: Callable[[dict], None] | None = None) -> list[dict]:
    """One trial record per (sample push, variant), in that order: the table's strategy
    with the table's controls looked up online from the measured CoM velocity, as in
    normal use. ``on_trial`` is called with each record as it finishes."""
    table = ControlTable.load(table_path)
    specs = [TrialSpec(table.strategy, PushSpec(s.direction_deg, s.impulse_kgms / PUSH_DURATION_S,
                                                PUSH_DURATION_S),
                       variant=variant, options={"table": str(table_path)})
             for s in table.samples for variant in variants]
    return run_in_order(executor, specs, on_trial)
