"""How the recordings look, the same in rerun and in Foxglove: marker colours and sizes,
ground heights, the torque plots' grouping."""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from pushlab.model.builder import load
from pushlab.model.names import JOINTS

TORQUE_GROUP_ORDER = ("hip", "knee", "ankle", "toe", "waist", "shoulder", "elbow", "wrist", "neck")
"""Torque plots' order: the legs, which carry the balance, first."""

COLORS: dict[str, tuple[int, int, int]] = {
    "com": (255, 190, 0), "cop": (230, 30, 30), "capture_point": (30, 110, 255),
    "support": (40, 190, 80), "grf": (255, 120, 0), "push": (230, 40, 200),
    "aim": (150, 150, 150), "actual": (20, 20, 20), "soles": (210, 210, 210),
    "cp_at_step": (140, 200, 255)}
"""Footstep kinds use their own: aim, actual, cp_at_step (the capture point at touchdown)."""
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
STEP_COLOR = {"aim": "aim", "actual": "actual", "capture_point": "cp_at_step"}
"""COLORS key of each footstep kind."""
MARKER_DIAMETER_M = {"com": 0.06, "capture_point": 0.05, "cop": 0.04, "aim": 0.05,
                     "actual": 0.05}
"""Ground marker sizes: the smaller sit higher (MARKER_Z_M), so seen from above markers
at the same place show as rings, the CoP innermost."""
MARKER_Z_M = {"com": LIFT_M, "capture_point": 2 * LIFT_M, "cop": 3 * LIFT_M}


def on_ground(p: np.ndarray, z_m: float = LIFT_M) -> np.ndarray:
    """Copies of point(s) ``p`` (..., 3) moved to height ``z_m``."""
    out = np.array(p, dtype=float)
    out[..., 2] = z_m
    return out


@lru_cache(maxsize=8)
def torque_groups(variant: str) -> dict[str, tuple[tuple[str, int], ...]]:
    """Joint group (hip, knee, ...) -> its joints' (name, actuator index), in plot order."""
    model, _ = load(variant)
    groups: dict[str, list[tuple[str, int]]] = {g: [] for g in TORQUE_GROUP_ORDER}
    for j in JOINTS:
        groups.setdefault(j.group, []).append((j.name, int(model.actuator(j.name).id)))
    return {g: tuple(joints) for g, joints in groups.items() if joints}
