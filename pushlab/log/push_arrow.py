"""The push drawn as an arrow along its force whose head stops just outside the body."""

from __future__ import annotations

import numpy as np

from pushlab.log.geometry import shapes, surface_along_m
from pushlab.model.builder import load
from pushlab.model.names import CHEST_SITE
from pushlab.sim.queries import rotate_by_quats
from pushlab.trials.run import TrialResult

PUSH_ARROW_M = 0.45
"""Drawn length of the push arrow (its label gives the force)."""
PUSH_GAP_M = 0.02
"""Gap between the arrow's head and the body surface."""


_last: list[tuple[object, bytes, tuple[np.ndarray, np.ndarray, np.ndarray]]] = []
"""The last result of :func:`push_arrows`: the MCAP and rerun writers draw the same steps."""


def push_arrows(result: TrialResult, steps: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                                 np.ndarray]:
    """(origins (K, 3), vectors (K, 3), (N,) mask of the ``steps`` with a push): each arrow
    runs along the force and its head ends PUSH_GAP_M before the point where the line through
    the chest site (where the force acts) leaves the body on the pusher's side (the last
    call's are reused)."""
    steps = np.asarray(steps, dtype=int)
    if _last and _last[0][0] is result.episode and _last[0][1] == steps.tobytes():
        return _last[0][2]
    out = _push_arrows(result, steps)
    _last[:] = [(result.episode, steps.tobytes(), out)]
    return out


def _push_arrows(result: TrialResult, steps: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                                  np.ndarray]:
    ep = result.episode
    model, _ = load(result.spec.variant)
    chest = model.site(CHEST_SITE)
    thorax = int(chest.bodyid[0])
    force = ep.push_force_n[steps]
    mag = np.linalg.norm(force, axis=1)
    on = mag > 0
    solids = [s for s in shapes(result.spec.variant) if s.kind != "plane"]
    origins, vectors = [], []
    for k, f, m in zip(steps[on].tolist(), force[on], mag[on], strict=True):
        unit = f / m
        site = ep.xpos[k, thorax] + rotate_by_quats(ep.xquat[k, thorax][None], chest.pos)[0]
        surface = surface_along_m(site, -unit, ep.xpos[k], ep.xquat[k], ep.info.body_names,
                                  solids)
        tip = surface - PUSH_GAP_M * unit
        origins.append(tip - PUSH_ARROW_M * unit)
        vectors.append(PUSH_ARROW_M * unit)
    return np.reshape(origins, (-1, 3)), np.reshape(vectors, (-1, 3)), on
