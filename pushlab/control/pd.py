"""Joint-space PD pose control, paper Eq. 3: τ = kp (θ_desired - θ) - kd θ̇."""

from __future__ import annotations

import numpy as np


def pd_torques(q: np.ndarray, qdot: np.ndarray, q_desired: np.ndarray, kp: np.ndarray,
               kd: np.ndarray) -> np.ndarray:
    """Eq. 3 per joint [N*m]; gains in N*m/rad and N*m*s/rad."""
    return kp * (q_desired - q) - kd * qdot
