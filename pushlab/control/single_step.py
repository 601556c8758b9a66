"""The single- and double-step strategies (paper IV-B): the stepping machinery of
:mod:`pushlab.control.stepping` with the first step's controls c = (θs, θl) from a shipped
control table (paper V, ``policies/<strategy>.json``, made by ``pushlab search-steps``)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from pushlab.control.stepping import TABLE_STRATEGIES, SteppingStrategy

POLICY_DIR = Path(__file__).resolve().parents[2] / "policies"
"""Shipped control tables: ``policies/<strategy>.json`` (made by ``pushlab search-steps``)."""


def default_table(strategy: str) -> Path:
    """The shipped control table of a stepping strategy; raises naming the missing file."""
    path = POLICY_DIR / f"{strategy}.json"
    if not path.exists():
        raise FileNotFoundError(f"no control table at {path}: run `pushlab search-steps` "
                                f"or pass controls=(θs, θl)")
    return path


def _stepping(steps: int) -> Callable[..., SteppingStrategy]:
    name = TABLE_STRATEGIES[steps - 1]

    def make(q_stance: np.ndarray, controls: tuple[float, float] | None = None,
             table: str | None = None, **options: object) -> SteppingStrategy:
        if controls is None and table is None:
            table = str(default_table(name))
        return SteppingStrategy(q_stance, controls=controls, table=table, steps=steps, **options)

    make.__doc__ = f"The {name} strategy; controls from the shipped table unless given."
    return make


single_step = _stepping(1)
double_step = _stepping(2)
