"""Where-to-step helpers shared by the stepping controllers (paper IV-A)."""

from __future__ import annotations

import numpy as np


def stepping_leg(com_vel_xy: np.ndarray, left_foot_xy: np.ndarray,
                 right_foot_xy: np.ndarray) -> str:
    """The leg the push unloads: if ṗ · l >= 0, with l the load line from the right foot
    to the left foot (a push to the left), the right leg steps, otherwise the left."""
    load_line = np.asarray(left_foot_xy) - np.asarray(right_foot_xy)
    return "right" if float(np.dot(com_vel_xy, load_line)) >= 0.0 else "left"
