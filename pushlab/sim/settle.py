"""Settling the keyframe into the quiescent stance a trial starts from (docs/design.md)."""

from __future__ import annotations

import copy

import mujoco
import numpy as np

from pushlab.sim import queries as Q
from pushlab.sim import servo
from pushlab.sim.index import ModelIndex
from pushlab.sim.loop import STATE_SPEC
from pushlab.sim.state import SimState
from pushlab.sim.strategy import Strategy

SETTLE_INITIAL_S = 2.0
"""How long the stance controller settles the keyframe before a trial starts."""
GRAVITY_RAMP_S = 0.5
"""Gravity grows from 0 over this time while settling, so the soles load without a bounce."""


def settle(shared: mujoco.MjModel, qpos: np.ndarray, controller: Strategy) -> tuple[np.ndarray, float]:
    """The quiescent state (``mjSTATE_INTEGRATION`` vector, time reset to 0) and its pelvis z
    [m], from keyframe ``qpos`` held by ``controller``.

    The keyframe is held on a copy of the model whose gravity ramps up over GRAVITY_RAMP_S
    (dropping the body onto its soles at full gravity makes it bounce and the splayed feet
    slide); the controller is activated when gravity is full and holds until
    SETTLE_INITIAL_S.
    """
    model = copy.copy(shared)
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    state = SimState(model, data, ModelIndex.of(model))
    ctrl = controller
    ctrl.reset(state)
    g = shared.opt.gravity.copy()
    ramp_steps = round(GRAVITY_RAMP_S / model.opt.timestep)
    for k in range(round(SETTLE_INITIAL_S / model.opt.timestep)):
        model.opt.gravity[:] = g * min(1.0, k / ramp_steps)
        if k == ramp_steps:
            ctrl.activate(state)
        mujoco.mj_step1(model, data)
        state.refresh()
        servo.command(data, state.ix, ctrl.torques(state))
        mujoco.mj_step2(model, data)
        geoms, _, force = Q.ground_contacts(data, state.ix)
        state.sense_contacts(geoms, force)
    data.time = 0.0
    vec = np.zeros(mujoco.mj_stateSize(model, STATE_SPEC))
    mujoco.mj_getState(model, data, vec, STATE_SPEC)
    return vec, float(data.xpos[state.ix.pelvis_body, 2])
