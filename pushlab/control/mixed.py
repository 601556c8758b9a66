"""The mixed controller (paper V): in-place, single or double step, picked per push, and
beyond the paper the crossover step for sideways pushes past the double step.

Until the reaction starts every candidate is the same stance controller, so the mixed
controller runs the in-place one; at reaction start (push end + latency) it picks from
the CoM velocity, the state it can measure, with the strategy domains mapped into the
velocity plane (:class:`pushlab.search.domains.Domains`, ``policies/domains.json``), and
hands control to the pick for the rest of the trial. ``mode="oracle"`` is the paper's
pick by the known push force (V: "based on which domain the user input push falls into");
it is labelled so because the controller is told the push (:meth:`observe_push`), which
no other strategy is.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from pushlab.control.domains import DEFAULT_DOMAINS, ORDER, Domains
from pushlab.sim.push import PushSpec
from pushlab.sim.state import SimState
from pushlab.sim.strategy import Strategy

MODES = ("velocity", "oracle")
PICK_MARGIN = 0.95
"""A push is given to the lowest strategy whose hull, scaled by 0.95, holds it: the hull's
vertices are that strategy's max pushes, right at its edge. A push outside every scaled
hull goes to the lowest strategy whose full hull holds it (:meth:`Domains.pick`)."""


class MixedStrategy:
    """Picks a strategy of :data:`pushlab.search.domains.ORDER` at reaction start."""

    in_place = False
    required_steps: int | None = None

    def __init__(self, q_stance: np.ndarray, make: Callable[[str, np.ndarray], Strategy],
                 domains: str | None = None, mode: str = "velocity",
                 margin: float = PICK_MARGIN) -> None:
        """``make`` builds a candidate strategy from its name and the stance pose
        (:func:`pushlab.trials.registry.make_strategy`)."""
        if mode not in MODES:
            raise ValueError(f"mixed: unknown mode {mode!r} (known: {', '.join(MODES)})")
        path = Path(domains) if domains is not None else DEFAULT_DOMAINS
        if not path.exists():
            raise FileNotFoundError(f"no strategy domains at {path}: run `pushlab domains`")
        self.domains = Domains.load(path)
        self.mode = mode
        self.margin = margin
        self.name = "mixed" if mode == "velocity" else "mixed-oracle"
        self.candidates: dict[str, Strategy] = {n: make(n, q_stance) for n in ORDER
                                                if n in self.domains.points}
        self.current: Strategy = self.candidates[ORDER[0]]
        self.picked: str | None = None
        self._push_force_n = np.zeros(2)
        self._announced = False

    @property
    def phase(self) -> str:
        return self.current.phase if self.picked is None else f"{self.picked}:{self.current.phase}"

    @property
    def control_period_s(self) -> float | None:
        return self.current.control_period_s

    def observe_push(self, push: PushSpec) -> None:
        """Oracle mode only: the push's horizontal force [N] (trial loop, before the push)."""
        angle = np.radians(push.direction_deg)
        self._push_force_n = push.force_n * np.array([np.cos(angle), np.sin(angle)])

    def reset(self, state: SimState) -> None:
        for strategy in self.candidates.values():
            strategy.reset(state)

    def activate(self, state: SimState) -> None:
        if self.mode == "oracle":
            self.picked = self.domains.pick(self._push_force_n, "force", self.margin)
        else:
            self.picked = self.domains.pick(state.com_vel[:2], "velocity", self.margin)
        self.current = self.candidates[self.picked]
        self.current.activate(state)

    def torques(self, state: SimState) -> np.ndarray:
        return self.current.torques(state)

    def events(self) -> list[tuple[str, dict]]:
        out = self.current.events()
        if self.picked is not None and not self._announced:
            self._announced = True
            out.insert(0, ("strategy_pick", {"strategy": self.picked, "mode": self.mode}))
        return out
