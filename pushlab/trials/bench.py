"""Controller overhead, measured as a ratio in one run (docs/design.md "How we test").

The same controlled pushed trial (the stance strategy by default) is stepped twice: once
through the full trial loop (push, controller, recording), and once as raw ``mj_step``
replaying that trial's recorded torques and push wrench from the same initial state, so
the trajectory and the contacts are the same and only the controller's cost differs.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from pushlab.model.builder import load
from pushlab.sim.index import ModelIndex
from pushlab.sim.push import PushSpec
from pushlab.trials.run import run_episode, settled_state
from pushlab.trials.spec import TrialSpec

_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


def _replay(spec: TrialSpec, ctrl: np.ndarray, wrench: np.ndarray) -> tuple[float, np.ndarray]:
    """Raw ``mj_step`` over recorded controls; returns (seconds, qpos after the last step)."""
    model, _ = load(spec.variant)
    ix = ModelIndex.of(model)
    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, settled_state(spec.variant)[0], _STATE)
    mujoco.mj_forward(model, data)
    body = ix.thorax_body
    t0 = time.perf_counter()
    for k in range(len(ctrl)):
        data.ctrl[:] = ctrl[k]
        data.xfrc_applied[body] = wrench[k]
        mujoco.mj_step(model, data)
    return time.perf_counter() - t0, data.qpos.copy()


def bench(repeats: int = 3, impulse_kgms: float = 5.0, strategy: str = "stance") -> dict:
    """Steps per second of controlled vs raw stepping, best of ``repeats`` each, for a
    forward push of ``impulse_kgms`` under ``strategy``.

    ``replay_max_qpos_error`` checks that the replay followed the controlled trajectory:
    the raw run over all but the last recorded step must land on the last recorded qpos.
    """
    spec = TrialSpec(strategy, PushSpec(0.0, impulse_kgms / 0.2))
    settled_state(spec.variant)
    controlled, raw = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        ep, _ = run_episode(spec)
        controlled.append(time.perf_counter() - t0)
        dt_raw, qpos_end = _replay(spec, ep.ctrl[:-1], ep.push_wrench[:-1])
        raw.append(dt_raw * ep.n_steps / (ep.n_steps - 1))
    ctrl_sps, raw_sps = ep.n_steps / min(controlled), ep.n_steps / min(raw)
    return {
        "strategy": strategy,
        "impulse_kgms": impulse_kgms,
        "steps": ep.n_steps,
        "raw_steps_per_s": round(raw_sps, 1),
        "controlled_steps_per_s": round(ctrl_sps, 1),
        "ratio": round(ctrl_sps / raw_sps, 3),
        "replay_max_qpos_error": float(np.abs(qpos_end - ep.qpos[-1]).max()),
    }
