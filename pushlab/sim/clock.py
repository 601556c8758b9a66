"""Wall-clock seconds per section of the trial loop, for ``pushlab bench`` only (no
result depends on it).

The loop calls :meth:`LoopClock.lap` at each section's end (only when it was given a
clock): the time since the previous lap goes to that section.
"""

from __future__ import annotations

import time

SECTIONS = ("physics", "strategy", "recording", "other")
"""``physics``: ``mj_step1`` and ``mj_step2``; ``strategy``: its torques, activation and
events; ``recording``: the Episode's state and solved contacts, the foot-load sensing;
``other``: the push, the fall check and the loop's own work."""


class LoopClock:
    """Seconds per :data:`SECTIONS` name, summed over the laps."""

    def __init__(self) -> None:
        self.seconds = dict.fromkeys(SECTIONS, 0.0)
        self._last = time.perf_counter()

    def start(self) -> None:
        """Begin timing (the next lap counts from now)."""
        self._last = time.perf_counter()

    def lap(self, section: str) -> None:
        """The time since the previous lap was spent in ``section``."""
        now = time.perf_counter()
        self.seconds[section] += now - self._last
        self._last = now
