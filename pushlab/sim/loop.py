"""The physics loop of one trial: push, strategy torques, record (the push protocol of
docs/design.md).

The loop per physics step is: apply the push, ``mj_step1`` (kinematics and collision of
the current state), the strategy's torques, record, ``mj_step2`` (constraint solve and
integration), record the solved contacts. It takes any object with the
:class:`~pushlab.sim.strategy.Strategy` interface and knows no controller by name.
"""

from __future__ import annotations

import mujoco
import numpy as np

from pushlab.sim import queries as Q
from pushlab.sim.clock import LoopClock
from pushlab.sim.episode import Episode, ModelInfo, Recorder
from pushlab.sim.index import ModelIndex
from pushlab.sim.outcome import PELVIS_LOW_FRACTION
from pushlab.sim.push import PushSpec, apply_pushes
from pushlab.sim.state import SimState
from pushlab.sim.strategy import Strategy

FALL_TAIL_S = 1.0
"""How long a trial goes on after a fall is certain, then stops: long enough for a recording
to show the collapse (measured on 6 falls: every body slower than 0.1 m/s 0.6-2.6 s after the
fall is certain, one still moving at 4 s), not so long that failing trials cost much
(docs/lab-notes.md, "Fall tail"). The verdict is known at the fall; the tail only records."""
STATE_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION
"""The state vector a trial starts from (``mj_getState``/``mj_setState``)."""


def simulate(model: mujoco.MjModel, data: mujoco.MjData, strategy: Strategy, push: PushSpec,
             reaction_s: float, end_s: float, pelvis_z0_m: float, meta: dict,
             also_push: tuple[PushSpec, ...] = (), clock: LoopClock | None = None) -> Episode:
    """Run ``strategy`` on ``data`` (a settled, forward-computed state at time 0) under
    ``push`` and any later ones (``also_push``) until ``end_s``; the strategy is activated
    at ``reaction_s`` (the first push's end plus latency, paper VI). ``meta`` is stored
    with the Episode; ``clock`` (``pushlab bench``) is given the time of each section of
    every step.

    The pushes are applied up to the step after the last ends (which clears it); from then
    on the thorax wrench stays zero and the recorded push force is zero without a call."""
    pushes = (push, *also_push)
    ix = ModelIndex.of(model)
    init_vec = np.zeros(mujoco.mj_stateSize(model, STATE_SPEC))
    mujoco.mj_getState(model, data, init_vec, STATE_SPEC)
    state = SimState(model, data, ix)
    strategy.reset(state)
    dt = model.opt.timestep
    n_steps = round(end_s / dt)
    rec = Recorder(model, n_steps)
    active, unstable, stop_at = False, False, n_steps
    low_z = PELVIS_LOW_FRACTION * pelvis_z0_m
    bad_qacc = data.warning[mujoco.mjtWarning.mjWARN_BADQACC]
    wrench = data.xfrc_applied[ix.thorax_body]
    no_force = np.zeros(3)
    push_until_s = max(p.end_s for p in pushes) + dt
    lap = None if clock is None else clock.lap
    if clock is not None:
        clock.start()
    for k in range(n_steps):
        if k >= stop_at:
            break
        t = k * dt
        force = apply_pushes(pushes, model, data, ix, t, dt) if t <= push_until_s else no_force
        if lap:
            lap("other")
        mujoco.mj_step1(model, data)
        if lap:
            lap("physics")
        state.refresh()
        if not active and t + 0.5 * dt >= reaction_s:
            active = True
            strategy.activate(state)
            rec.event(t, "reaction_start", {})
        data.ctrl[:] = strategy.torques(state)
        for name, payload in strategy.events():
            rec.event(t, name, payload)
        phase = strategy.phase
        if lap:
            lap("strategy")
        rec.state(data, state.com, state.com_vel, force, wrench, phase)
        if lap:
            lap("recording")
        mujoco.mj_step2(model, data)
        if lap:
            lap("physics")
        contacts = Q.ground_contacts(data, ix)
        rec.contacts(*contacts)
        state.sense_contacts(contacts[0], contacts[2])
        if lap:
            lap("recording")
        if bad_qacc.number > 0:
            unstable = True
            break
        if stop_at == n_steps and fallen(data, ix, contacts[0], low_z):
            stop_at = k + round(FALL_TAIL_S / dt)
    for p in pushes:
        rec.event(p.start_s, "push_start", {"force_n": p.force_n, "direction_deg": p.direction_deg})
        rec.event(p.end_s, "push_end", {})
    rec.events.sort(key=lambda e: e[0])
    info = ModelInfo.of(model, ix, pelvis_z0_m)
    return rec.finish(info, unstable, init_vec, meta)


def fallen(data: mujoco.MjData, ix: ModelIndex, floor_geoms: np.ndarray, low_z: float) -> bool:
    """A fall is certain: the pelvis is below ``low_z`` [m] or something other than a foot
    (of ``floor_geoms``, the geoms on the floor) is down."""
    return bool(data.xpos[ix.pelvis_body, 2] < low_z
                or (len(floor_geoms) > 0 and min(ix.geom_foot_side[floor_geoms].tolist()) < 0))
