"""The push-recovery reward per control step (:mod:`pushlab.rl.env`), as one function so the
environment and the dataset exporter (:mod:`pushlab.dataset.frames`) give the same numbers.

Terms (their sum is the reward): ``alive`` +1 while standing, ``upright`` thorax up-z minus 1,
``com_speed`` minus the horizontal CoM speed [m/s], ``effort`` -0.01 |a|² of the
environment's action (in [-1, 1]), ``fall`` -10 on the fall, and ``settled`` +10 at the end
of an episode that stands still (CoM slower than 0.05 m/s, trunk within 20° of upright).
"""

from __future__ import annotations

import numpy as np

from pushlab.sim.outcome import SETTLED_COM_SPEED_MPS, UPRIGHT_TILT_DEG

FALL_PENALTY = -10.0
SETTLED_BONUS = 10.0
EFFORT_WEIGHT = 0.01
REWARD_TERMS = ("alive", "upright", "com_speed", "effort", "fall", "settled")
"""The names of the terms, in the order :func:`reward_terms` returns them."""


def is_settled(com_speed_mps: float, thorax_up_z: float) -> bool:
    """The CoM has (nearly) stopped and the trunk is upright: the ``settled`` criterion."""
    return com_speed_mps < SETTLED_COM_SPEED_MPS and thorax_up_z >= np.cos(np.radians(UPRIGHT_TILT_DEG))


def reward_terms(fallen: bool, truncated: bool, com_speed_mps: float, thorax_up_z: float,
                 action: np.ndarray) -> dict[str, float]:
    """The named terms of one control step's reward, read after the step (module doc);
    ``action`` is the environment's action of the step."""
    a = np.asarray(action, dtype=float)
    settled = truncated and not fallen and is_settled(com_speed_mps, thorax_up_z)
    return {"alive": 0.0 if fallen else 1.0, "upright": thorax_up_z - 1.0,
            "com_speed": -com_speed_mps, "effort": -EFFORT_WEIGHT * float(a @ a),
            "fall": FALL_PENALTY if fallen else 0.0, "settled": SETTLED_BONUS if settled else 0.0}
