"""The small interface every balance strategy implements.

A strategy sees the simulation state through :class:`pushlab.sim.state.SimState` and
returns joint torques [N*m] in :data:`pushlab.model.names.JOINT_NAMES` order. It never
sees the push: the trial loop only tells it when the reaction may start (``activate``,
called once at the end of the sensory latency, paper Section VI). The one exception is
labelled: an oracle strategy (``mixed-oracle``) defines ``observe_push`` and is told it.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from pushlab.sim.state import SimState


class Strategy(Protocol):
    """A balance controller: ``reset`` once, ``activate`` at the end of latency, then ``torques``."""

    name: str
    in_place: bool
    """True for strategies whose success requires both feet to stay put."""
    required_steps: int | None
    """Steps a success must take (1 single-step, 2 double-step); None: any number."""

    @property
    def control_period_s(self) -> float | None:
        """How long the torques just returned are held by the servo [s]
        (:mod:`pushlab.sim.servo`), a whole number of timesteps; None: the model's control
        period. Read after each ``torques`` call."""
        ...

    @property
    def phase(self) -> str:
        """The controller's current phase, logged per step (e.g. ``stance``, ``yield``)."""
        ...

    def reset(self, state: SimState) -> None:
        """Called once on the settled quiescent state, before the push."""

    def activate(self, state: SimState) -> None:
        """Called once when the reaction may start (push end + latency)."""

    def torques(self, state: SimState) -> np.ndarray:
        """Joint torques [N*m] for the current state, JOINT_NAMES order."""
        ...

    def events(self) -> list[tuple[str, dict]]:
        """Events since the last call (name, data); the trial loop timestamps them."""
        ...
