"""The physics loop of one trial: push, strategy torques, record (the push protocol of
docs/design.md).

The loop per control period (:mod:`pushlab.sim.servo`: PUSH_CONTROL_PERIOD_S until the
reaction, then the model's ``control_period_steps`` physics steps or the strategy's
``control_period_s``) is: apply
the push, ``mj_step1`` (kinematics and collision of the current state),
the strategy's torques as the servo's command, record, ``mj_step2`` (constraint solve and
integration), record the solved contacts and sense the foot loads; then the servo holds for
the rest of the period in C. The Episode has one sample per control period. The loop takes
any object with the :class:`~pushlab.sim.strategy.Strategy` interface and knows no
controller by name.
"""

from __future__ import annotations

import mujoco
import numpy as np

from pushlab.sim import queries as Q
from pushlab.sim import servo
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
    at ``reaction_s`` (the first push's end plus latency, paper VI), which starts a control
    period. ``meta`` is stored with the Episode; ``clock`` (``pushlab bench``) is given the
    time of each section of every period.

    The pushes are applied up to the step after the last ends (which clears it); from then
    on the thorax wrench stays zero and the recorded push force is zero without a call."""
    pushes = (push, *also_push)
    ix = ModelIndex.of(model)
    init_vec = np.zeros(mujoco.mj_stateSize(model, STATE_SPEC))
    mujoco.mj_getState(model, data, init_vec, STATE_SPEC)
    state = SimState(model, data, ix)
    strategy.reset(state)
    dt = model.opt.timestep
    period = ix.control_period_steps
    push_period = min(period, max(1, round(servo.PUSH_CONTROL_PERIOD_S / dt)))
    n_steps = round(end_s / dt)
    react_k = int(np.ceil(reaction_s / dt - 0.5 - 1e-9))
    rec = Recorder(model, n_steps + 1)
    active, unstable, stop_at = False, False, n_steps
    low_z = PELVIS_LOW_FRACTION * pelvis_z0_m
    bad_qacc = data.warning[mujoco.mjtWarning.mjWARN_BADQACC]
    wrench = data.xfrc_applied[ix.thorax_body]
    no_force = np.zeros(3)
    push_until_s = max(p.end_s for p in pushes) + dt
    impulse = 0.0
    lap = None if clock is None else clock.lap
    if clock is not None:
        clock.start()
    k = sensed_k = 0
    while k < stop_at:
        t = k * dt
        force = apply_pushes(pushes, model, data, ix, t, dt) if t <= push_until_s else no_force
        impulse += float(np.linalg.norm(force)) * dt
        if lap:
            lap("other")
        mujoco.mj_step1(model, data)
        if lap:
            lap("physics")
        state.refresh()
        if not active and k >= react_k:
            active = True
            strategy.activate(state)
            rec.event(t, "reaction_start", {})
        servo.command(data, ix, strategy.torques(state))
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
        rec.contacts(*contacts, data.actuator_force)
        state.sense_contacts(contacts[0], contacts[2], (k + 1 - sensed_k) * dt)
        sensed_k = k + 1
        if lap:
            lap("recording")
        k += 1
        if stop_at == n_steps and fallen(data, ix, contacts[0], low_z):
            stop_at = min(n_steps, k + round(FALL_TAIL_S / dt))
        held = push_period if k <= react_k else held_steps(strategy, dt, period)
        next_k = next_control_step(k - 1, held, react_k, stop_at)
        impulse += servo.hold(model, data, ix, next_k - k, pushes, k, push_until_s)
        k = max(k, next_k)
        if lap:
            lap("physics")
        if bad_qacc.number > 0:
            unstable = True
            break
    for p in pushes:
        rec.event(p.start_s, "push_start", {"force_n": p.force_n, "direction_deg": p.direction_deg})
        rec.event(p.end_s, "push_end", {})
    rec.events.sort(key=lambda e: e[0])
    info = ModelInfo.of(model, ix, pelvis_z0_m)
    return rec.finish(info, unstable, init_vec, meta, impulse, k, data.qpos.copy())


def next_control_step(k: int, held: int, react_k: int, stop_k: int) -> int:
    """The step of the control instant after step ``k``'s: the next multiple of ``held``
    (so periods of any length keep to one grid and every multiple of the model's period
    is a sample), or the reaction's start or the end if sooner."""
    nxt = (k // held + 1) * held
    if k < react_k:
        nxt = min(nxt, react_k)
    return min(nxt, stop_k)


def held_steps(strategy: Strategy, dt_s: float, default_steps: int) -> int:
    """Physics steps the strategy's last torques are held: its ``control_period_s``, never
    longer than the model's period (``default_steps``)."""
    period_s = strategy.control_period_s
    return default_steps if period_s is None else min(default_steps, max(1, round(period_s / dt_s)))


def fallen(data: mujoco.MjData, ix: ModelIndex, floor_geoms: np.ndarray, low_z: float) -> bool:
    """A fall is certain: the pelvis is below ``low_z`` [m] or something other than a foot
    (of ``floor_geoms``, the geoms on the floor) is down."""
    return bool(data.xpos[ix.pelvis_body, 2] < low_z
                or (len(floor_geoms) > 0 and min(ix.geom_foot_side[floor_geoms].tolist()) < 0))
