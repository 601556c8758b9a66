"""The trial loop: settled stance, push, reaction, verdict (DESIGN.md push protocol).

A trial is a pure function of its :class:`TrialSpec`: the same spec gives the same bits,
serially or in parallel. The loop per physics step is: apply the push, ``mj_step1``
(kinematics and collision of the current state), the strategy's torques, record,
``mj_step2`` (constraint solve and integration), record the solved contacts.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
from dataclasses import asdict, dataclass, field
from functools import lru_cache

import mujoco
import numpy as np

import pushlab
from pushlab.control.ankle import AnkleStrategy
from pushlab.control.base import Strategy
from pushlab.control.registry import artifact_digest, make_strategy
from pushlab.model.builder import load
from pushlab.sim import queries as Q
from pushlab.sim.episode import Episode, ModelInfo, Recorder
from pushlab.sim.index import ModelIndex
from pushlab.sim.outcome import Outcome, Trace, classify
from pushlab.sim.push import PushSpec, apply_push
from pushlab.sim.state import SimState

SETTLE_INITIAL_S = 2.0
"""How long the stance controller settles the keyframe before a trial starts."""
GRAVITY_RAMP_S = 0.5
"""Gravity grows from 0 over this time while settling, so the soles load without a bounce."""
FALL_TAIL_S = 0.3
"""How long a trial goes on after a fall is certain (for the recording), then stops."""
_STATE_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION


@dataclass(frozen=True)
class TrialSpec:
    """Everything that determines a trial."""

    strategy: str
    push: PushSpec
    variant: str = "nominal"
    seed: int = 0
    latency_s: float | None = None
    """Delay from push start to the reaction; None means the push duration (paper VI)."""
    settle_s: float = 5.0
    init_noise_rad: float = 0.0
    """Std of a seeded perturbation of the stance joint angles (0: exactly quiescent)."""
    options: dict = field(default_factory=dict)
    """Strategy options (e.g. a control table path); part of the trial id, as are the
    contents of the files they name."""

    @property
    def reaction_s(self) -> float:
        latency = self.push.duration_s if self.latency_s is None else self.latency_s
        return self.push.start_s + latency

    @property
    def end_s(self) -> float:
        return self.push.end_s + self.settle_s

    def to_dict(self) -> dict:
        return asdict(self)

    @property
    def trial_id(self) -> str:
        """A hash of the spec, the pushlab version and the contents of the files the
        strategy reads (:func:`pushlab.control.registry.artifact_digest`)."""
        blob = json.dumps([self.to_dict(), pushlab.__version__,
                           artifact_digest(self.strategy, self.options)], sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class TrialResult:
    spec: TrialSpec
    episode: Episode
    outcome: Outcome
    record: dict


def stance_pose(variant: str) -> np.ndarray:
    """The quiescent stance joint angles [rad] of a variant (JOINT_NAMES order)."""
    model, qpos = load(variant)
    return qpos[ModelIndex.of(model).qpos_adr].copy()


@lru_cache(maxsize=16)
def settled_state(variant: str) -> tuple[np.ndarray, float]:
    """The quiescent state (``mjSTATE_INTEGRATION`` vector, time reset to 0) and its pelvis z.

    The keyframe is held by the stance controller on a copy of the model whose gravity
    ramps up over GRAVITY_RAMP_S (dropping the body onto its soles at full gravity makes it
    bounce and the splayed feet slide); then the ankle strategy's CoM damping (Eq. 1, aimed
    at the keyframe's CoM) removes the residual sway until SETTLE_INITIAL_S.
    """
    shared, qpos = load(variant)
    model = copy.copy(shared)
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    state = SimState(model, data, ModelIndex.of(model))
    ctrl = AnkleStrategy(stance_pose(variant))
    ctrl.reset(state)
    g = shared.opt.gravity.copy()
    ramp_steps = round(GRAVITY_RAMP_S / model.opt.timestep)
    for k in range(round(SETTLE_INITIAL_S / model.opt.timestep)):
        model.opt.gravity[:] = g * min(1.0, k / ramp_steps)
        if k == ramp_steps:
            ctrl.activate(state)
        mujoco.mj_step1(model, data)
        state.refresh()
        data.ctrl[:] = ctrl.torques(state)
        mujoco.mj_step2(model, data)
        geoms, _, force = Q.ground_contacts(data, state.ix)
        state.sense_contacts(geoms, force)
    data.time = 0.0
    vec = np.zeros(mujoco.mj_stateSize(model, _STATE_SPEC))
    mujoco.mj_getState(model, data, vec, _STATE_SPEC)
    return vec, float(data.xpos[state.ix.pelvis_body, 2])


def settled_data(variant: str) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The variant's model and a fresh MjData in its settled stance (:func:`settled_state`),
    forward-computed."""
    model, _ = load(variant)
    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, settled_state(variant)[0], _STATE_SPEC)
    mujoco.mj_forward(model, data)
    return model, data


def _perturb(spec: TrialSpec, model: mujoco.MjModel, data: mujoco.MjData, ix: ModelIndex) -> None:
    if spec.init_noise_rad > 0:
        rng = np.random.default_rng(spec.seed)
        data.qpos[ix.qpos_adr] += rng.normal(0.0, spec.init_noise_rad, len(ix.qpos_adr))



def simulate(spec: TrialSpec) -> tuple[Episode, Strategy]:
    """Run one trial; its Episode and the strategy that ran it."""
    model, _ = load(spec.variant)
    data = mujoco.MjData(model)
    init_vec, pelvis_z0 = settled_state(spec.variant)
    mujoco.mj_setState(model, data, init_vec, _STATE_SPEC)
    ix = ModelIndex.of(model)
    _perturb(spec, model, data, ix)
    mujoco.mj_forward(model, data)
    state = SimState(model, data, ix)
    strategy = make_strategy(spec.strategy, stance_pose(spec.variant), **spec.options)
    strategy.reset(state)
    if hasattr(strategy, "observe_push"):  # oracle strategies only (pushlab.control.mixed)
        strategy.observe_push(spec.push)
    dt = model.opt.timestep
    n_steps = round(spec.end_s / dt)
    rec = Recorder(model, n_steps)
    active, unstable, stop_at = False, False, n_steps
    low_z = 0.70 * pelvis_z0
    bad_qacc = data.warning[mujoco.mjtWarning.mjWARN_BADQACC]
    for k in range(n_steps):
        if k >= stop_at:
            break
        t = k * dt
        force = apply_push(spec.push, model, data, ix, t, dt)
        mujoco.mj_step1(model, data)
        state.refresh()
        if not active and t + 0.5 * dt >= spec.reaction_s:
            active = True
            strategy.activate(state)
            rec.event(t, "reaction_start", {})
        data.ctrl[:] = strategy.torques(state)
        for name, payload in strategy.events():
            rec.event(t, name, payload)
        rec.state(data, state.com, state.com_vel, force, data.xfrc_applied[ix.thorax_body],
                  strategy.phase)
        mujoco.mj_step2(model, data)
        contacts = Q.ground_contacts(data, ix)
        rec.contacts(*contacts)
        state.sense_contacts(contacts[0], contacts[2])
        if bad_qacc.number > 0:
            unstable = True
            break
        if stop_at == n_steps and _fallen(data, ix, contacts[0], low_z):
            stop_at = k + round(FALL_TAIL_S / dt)
    rec.event(spec.push.start_s, "push_start", {"force_n": spec.push.force_n,
                                                "direction_deg": spec.push.direction_deg})
    rec.event(spec.push.end_s, "push_end", {})
    rec.events.sort(key=lambda e: e[0])
    info = ModelInfo.of(model, ix, pelvis_z0)
    return rec.finish(info, unstable, init_vec, spec.to_dict()), strategy


def _fallen(data: mujoco.MjData, ix: ModelIndex, floor_geoms: np.ndarray, low_z: float) -> bool:
    """A fall is certain: the pelvis is low or something other than a foot is down."""
    return bool(data.xpos[ix.pelvis_body, 2] < low_z or (ix.geom_foot_side[floor_geoms] < 0).any())


def trace_of(episode: Episode, spec: TrialSpec, in_place: bool,
             required_steps: int | None = None) -> Trace:
    """The outcome inputs of an Episode."""
    return Trace(
        time_s=episode.time_s, pelvis_z_m=episode.pelvis_z_m, com_vel_mps=episode.com_vel_mps,
        torso_up_z=episode.torso_up_z, sole_pos_m=episode.sole_pos_m,
        contact_step=episode.contact_step,
        contact_foot_side=episode.info.foot_side_of_geom(episode.contact_geom),
        push_start_s=spec.push.start_s, push_end_s=spec.push.end_s,
        standing_pelvis_z_m=episode.info.standing_pelvis_z_m, in_place=in_place,
        unstable=episode.unstable, required_steps=required_steps)


def _round(x: float | None, nd: int = 6) -> float | None:
    return None if x is None or not math.isfinite(x) else round(float(x), nd)


def trial_record(spec: TrialSpec, episode: Episode, outcome: Outcome) -> dict:
    """The trial record (DESIGN.md "Interfaces"): one flat JSON-able dict."""
    k_end = min(int(np.searchsorted(episode.time_s, spec.push.end_s)), episode.n_steps - 1)
    v_end = episode.com_vel_mps[k_end]
    return _record(
        spec, episode.info.total_mass_kg,
        com_vel_at_push_end_mps=[_round(v_end[0]), _round(v_end[1])],
        recovered=outcome.recovered,
        failure_reason=outcome.failure_reason,
        steps_taken=outcome.steps_taken,
        stepping_foot=outcome.stepping_foot,
        touchdowns=[{"time_s": _round(td.time_s), "side": td.side,
                     "position_m": [_round(c) for c in td.position_m]}
                    for td in outcome.touchdowns],
        time_to_settle_s=_round(outcome.time_to_settle_s),
        max_foot_displacement_m=_round(outcome.max_foot_displacement_m))


def error_record(spec: TrialSpec, message: str) -> dict:
    """The record of a trial that raised: the spec's fields, ``failure_reason`` "error",
    nothing measured, and the message under ``error``."""
    record = _record(spec, None, com_vel_at_push_end_mps=[None, None], recovered=False,
                     failure_reason="error", steps_taken=None, stepping_foot=None,
                     touchdowns=[], time_to_settle_s=None, max_foot_displacement_m=None)
    return {**record, "error": message}


def _record(spec: TrialSpec, mass_kg: float | None, **measured: object) -> dict:
    return {
        "trial_id": spec.trial_id,
        "strategy": spec.strategy,
        "direction_deg": spec.push.direction_deg,
        "force_n": spec.push.force_n,
        "duration_s": spec.push.duration_s,
        "push_kind": spec.push.kind,
        "impulse_kgms": _round(spec.push.impulse_kgms),
        "impulse_per_mass_mps": None if mass_kg is None else _round(spec.push.impulse_kgms / mass_kg),
        **measured,
        "latency_s": _round(spec.reaction_s - spec.push.start_s),
        "model_variant": spec.variant,
        "total_mass_kg": None if mass_kg is None else _round(mass_kg),
        "seed": spec.seed,
        "pushlab_version": pushlab.__version__,
    }


def run_trial(spec: TrialSpec) -> TrialResult:
    """Simulate, classify and summarise one trial."""
    episode, strategy = simulate(spec)
    outcome = classify(trace_of(episode, spec, strategy.in_place, strategy.required_steps))
    return TrialResult(spec, episode, outcome, trial_record(spec, episode, outcome))


