"""A trial by name: spec → strategy → physics loop → verdict → record (docs/design.md).

The composition layer above :mod:`pushlab.sim` and :mod:`pushlab.control`: it resolves a
:class:`~pushlab.trials.spec.TrialSpec`'s strategy name (:mod:`pushlab.trials.registry`),
starts it from the variant's settled stance (held by the ankle strategy) and runs the
physics loop (:func:`pushlab.sim.loop.simulate`). A trial is a pure function of its spec:
the same spec gives the same bits, serially or in parallel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

import pushlab
from pushlab.control.ankle import AnkleStrategy
from pushlab.model.builder import load
from pushlab.sim.clock import LoopClock
from pushlab.sim.episode import Episode
from pushlab.sim.index import ModelIndex
from pushlab.sim.loop import STATE_SPEC, simulate
from pushlab.sim.outcome import Outcome, Trace, classify
from pushlab.sim.push import PushSpec
from pushlab.sim.settle import settle
from pushlab.sim.strategy import Strategy
from pushlab.trials.registry import make_strategy
from pushlab.trials.spec import TrialSpec


@dataclass(frozen=True)
class TrialResult:
    spec: TrialSpec
    episode: Episode
    outcome: Outcome
    record: dict
    in_place: bool
    """The verdict rules the trial was judged by: both feet must stay put."""
    required_steps: int | None
    """Steps a success had to take (None: any number)."""


def stance_pose(variant: str) -> np.ndarray:
    """The quiescent stance joint angles [rad] of a variant (JOINT_NAMES order)."""
    model, qpos = load(variant)
    return qpos[ModelIndex.of(model).qpos_adr].copy()


_SETTLED: dict[str, tuple[np.ndarray, float]] = {}
"""The settled states this process has computed or adopted, by variant."""


def settled_state(variant: str) -> tuple[np.ndarray, float]:
    """The variant's quiescent state (:func:`pushlab.sim.settle.settle`, held by the ankle
    strategy, whose CoM damping, Eq. 1 aimed at the keyframe's CoM, removes the residual
    sway) and its pelvis z [m]; computed once per process (or adopted)."""
    if variant not in _SETTLED:
        model, qpos = load(variant)
        _SETTLED[variant] = settle(model, qpos, AnkleStrategy(stance_pose(variant)))
    return _SETTLED[variant]


def adopt_settled_states(states: dict[str, tuple[np.ndarray, float]]) -> None:
    """Take the settled states another process on this machine computed (a worker pool's
    parent, :class:`pushlab.engine.executor.LocalPool`): the same code on the same machine
    gives the same bits, so a worker need not settle each variant again."""
    _SETTLED.update(states)


def settled_data(variant: str) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The variant's model and a fresh MjData in its settled stance (:func:`settled_state`),
    forward-computed."""
    model, _ = load(variant)
    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, settled_state(variant)[0], STATE_SPEC)
    mujoco.mj_forward(model, data)
    return model, data


def _perturb(spec: TrialSpec, model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """The spec's seeded perturbation of the stance joint angles, forward-computed."""
    if spec.init_noise_rad > 0:
        ix = ModelIndex.of(model)
        rng = np.random.default_rng(spec.seed)
        data.qpos[ix.qpos_adr] += rng.normal(0.0, spec.init_noise_rad, len(ix.qpos_adr))
        mujoco.mj_forward(model, data)


def run_episode(spec: TrialSpec, strategy: Strategy | None = None,
                clock: LoopClock | None = None) -> tuple[Episode, Strategy]:
    """Simulate one trial; its Episode and the strategy that ran it (by default the one the
    spec names; a given ``strategy`` object runs instead, for strategies not registered).
    ``clock``: the loop's sections timed (:mod:`pushlab.trials.bench`)."""
    model, data = settled_data(spec.variant)
    _perturb(spec, model, data)
    if strategy is None:
        strategy = make_strategy(spec.strategy, stance_pose(spec.variant), **spec.options)
    if hasattr(strategy, "observe_push"):  # oracle strategies only (pushlab.control.mixed)
        strategy.observe_push(spec.push)
    episode = simulate(model, data, strategy, spec.push, spec.reaction_s, spec.end_s,
                       settled_state(spec.variant)[1], spec.to_dict(), spec.also_push, clock)
    return episode, strategy


def trace_of(episode: Episode, spec: TrialSpec, in_place: bool,
             required_steps: int | None = None) -> Trace:
    """The outcome inputs of an Episode."""
    return Trace(
        time_s=episode.time_s, pelvis_z_m=episode.pelvis_z_m, com_vel_mps=episode.com_vel_mps,
        torso_up_z=episode.torso_up_z, sole_pos_m=episode.sole_pos_m,
        contact_step=episode.contact_step,
        contact_foot_side=episode.info.foot_side_of_geom(episode.contact_geom),
        push_start_s=spec.push.start_s, push_end_s=spec.last_push_end_s,
        standing_pelvis_z_m=episode.info.standing_pelvis_z_m, in_place=in_place,
        unstable=episode.unstable, required_steps=required_steps)


def _round(x: float | None, nd: int = 6) -> float | None:
    return None if x is None or not math.isfinite(x) else round(float(x), nd)


def trial_record(spec: TrialSpec, episode: Episode, outcome: Outcome,
                 picked_strategy: str | None = None) -> dict:
    """The trial record (docs/design.md "Interfaces"): one flat JSON-able dict;
    ``picked_strategy`` is the strategy a composite (``mixed``) handed control to."""
    k_end = min(int(np.searchsorted(episode.time_s, spec.push.end_s)), episode.n_steps - 1)
    v_end = episode.com_vel_mps[k_end]
    return _record(
        spec, episode.info.total_mass_kg,
        delivered_impulse_kgms=_round(delivered_impulse_kgms(spec, episode)),
        com_vel_at_push_end_mps=[_round(v_end[0]), _round(v_end[1])],
        recovered=outcome.recovered,
        failure_reason=outcome.failure_reason,
        steps_taken=outcome.steps_taken,
        stepping_foot=outcome.stepping_foot,
        picked_strategy=picked_strategy,
        touchdowns=[{"time_s": _round(td.time_s), "side": td.side,
                     "position_m": [_round(c) for c in td.position_m]}
                    for td in outcome.touchdowns],
        time_to_settle_s=_round(outcome.time_to_settle_s),
        max_foot_displacement_m=_round(outcome.max_foot_displacement_m))


def delivered_impulse_kgms(spec: TrialSpec, episode: Episode) -> float:
    """The impulse the trial received [kg m/s]: the chest force summed over the physics
    steps (a pulse that is not whole steps gets its partial step's share,
    :func:`pushlab.sim.push.step_share`); a kick's ΔP, which it adds at once."""
    if spec.push.kind == "kick":
        return spec.push.impulse_kgms
    return episode.push_impulse_kgms


def error_record(spec: TrialSpec, message: str) -> dict:
    """The record of a trial that raised: the spec's fields, ``failure_reason`` "error",
    nothing measured, and the message under ``error``."""
    record = _record(spec, None, delivered_impulse_kgms=None,
                     com_vel_at_push_end_mps=[None, None], recovered=False,
                     failure_reason="error", steps_taken=None, stepping_foot=None,
                     picked_strategy=None,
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
        "pushes": [push_record(p) for p in spec.pushes],
        "latency_s": _round(spec.reaction_s - spec.push.start_s),
        "model_variant": spec.variant,
        "total_mass_kg": None if mass_kg is None else _round(mass_kg),
        "seed": spec.seed,
        "pushlab_version": pushlab.__version__,
    }


def verdict(spec: TrialSpec, episode: Episode, strategy: Strategy) -> tuple[Outcome, dict]:
    """The outcome of a simulated trial and its record."""
    outcome = classify(trace_of(episode, spec, strategy.in_place, strategy.required_steps))
    return outcome, trial_record(spec, episode, outcome, getattr(strategy, "picked", None))


def push_record(push: PushSpec) -> dict:
    """One push of a trial record's ``pushes`` list."""
    return {"start_s": _round(push.start_s), "direction_deg": push.direction_deg,
            "force_n": push.force_n, "duration_s": push.duration_s, "push_kind": push.kind,
            "impulse_kgms": _round(push.impulse_kgms)}


def run_trial(spec: TrialSpec) -> TrialResult:
    """Simulate, classify and summarise one trial."""
    episode, strategy = run_episode(spec)
    outcome, record = verdict(spec, episode, strategy)
    return TrialResult(spec, episode, outcome, record, strategy.in_place, strategy.required_steps)


