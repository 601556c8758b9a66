"""The joint servo: strategies at the control rate, PD at the physics rate inside MuJoCo.

Every actuator is a torque motor with an affine bias (``model.builder.build_spec``):
``force = ctrl - kp q - kd q̇``, clamped to the joint's torque limit (``forcerange``), with
the joint's nominal gains (paper Eq. 3). A strategy is asked for its torques τ₀ once per
control period (``HumanoidParams.control_period_s``, :attr:`ModelIndex.control_period_steps`
physics steps); :func:`command` sets ``ctrl = τ₀ + kp q₀ + kd q̇₀``, so the torque is exactly
τ₀ at the control instant and between updates follows the joints through the PD,

    τ(t) = τ₀ - kp (q(t) - q₀) - kd (q̇(t) - q̇₀),

in C (``mj_step`` with ``nstep``). The held part is what a strategy adds to its joint PD:
targets, feed-forward, gravity compensation, the contact QP. This is how robots and most
learning environments run (a PD servo at a high rate under a slower controller); the
convergence of the verdicts in the control period is in docs/performance.md.

Pushes act step by step (the chest's lever arm changes as the body turns), so the physics
steps of a push window run one at a time in Python, without a strategy call.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import mujoco
import numpy as np

from pushlab.sim.index import ModelIndex
from pushlab.sim.push import PushSpec, apply_pushes

PUSH_CONTROL_PERIOD_S = 0.002
"""The control period from a trial's start until the reaction (500 Hz), whatever the
strategy: the stance hold under the push is every strategy's, so the mixed controller
is its pick bit for bit and a stepping strategy reacts from the state it was measured
from. (A 10 ms hold there changed which forward pushes ``multi-step`` recovers: 85 kg m/s
fell, docs/lab-notes.md.)"""


def command(data: mujoco.MjData, ix: ModelIndex, torque_nm: np.ndarray) -> None:
    """Set ``ctrl`` so the servo applies ``torque_nm`` now (module doc); ``data`` must hold
    the state the torques were computed for."""
    q, qdot = data.qpos[ix.qpos_slice], data.qvel[ix.dof_slice]
    data.ctrl[:] = torque_nm + ix.kp * q + ix.kd * qdot


def hold(model: mujoco.MjModel, data: mujoco.MjData, ix: ModelIndex, n_steps: int,
         pushes: Sequence[PushSpec] = (), step_k: int = 0, push_until_s: float = -math.inf) -> float:
    """Advance ``n_steps`` physics steps with ``ctrl`` held, the first being trial step
    ``step_k``; ``pushes`` act on the steps that start at or before ``push_until_s``. Returns
    the impulse they delivered [kg m/s] (the step forces' norms times the timestep)."""
    dt = model.opt.timestep
    if n_steps <= 0:
        return 0.0
    if not pushes or step_k * dt > push_until_s:
        mujoco.mj_step(model, data, nstep=n_steps)
        return 0.0
    impulse = 0.0
    for k in range(step_k, step_k + n_steps):
        t = k * dt
        if t <= push_until_s:
            impulse += float(np.linalg.norm(apply_pushes(pushes, model, data, ix, t, dt))) * dt
        mujoco.mj_step(model, data)
    return impulse
