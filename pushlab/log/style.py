"""How the balance markers look, the same in rerun and in Foxglove."""

from __future__ import annotations

COLORS: dict[str, tuple[int, int, int]] = {
    "com": (255, 190, 0), "cop": (230, 30, 30), "capture_point": (30, 110, 255),
    "support": (40, 190, 80), "grf": (255, 120, 0), "push": (230, 40, 200),
    "aim": (150, 150, 150), "actual": (20, 20, 20), "soles": (210, 210, 210)}
SIDE_COLORS = ((60, 140, 255), (255, 90, 60))
"""Left and right foot in the plots."""
GRF_M_PER_WEIGHT = 0.6
"""Drawn length of a ground reaction arrow carrying the whole body weight."""
TRAIL_S = 2.0
"""How much of the CoM's ground track the trail shows."""
TRAIL_EVERY = 5
"""The trail keeps every fifth drawn step (20 points a second at 100 Hz)."""
LIFT_M = 0.003
"""Ground markers sit this far above the floor so they do not z-fight it."""
MARKER_DIAMETER_M = {"com": 0.07, "cop": 0.06, "capture_point": 0.06, "aim": 0.06,
                     "actual": 0.06}
