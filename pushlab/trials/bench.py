"""Where a trial's time goes, measured as ratios in one run (docs/design.md "How we test").

:func:`bench` runs the same pushed trial of a strategy three ways, interleaved, best of
``repeats`` each: the trial as every campaign runs it (the loop: push, strategy torques,
recording; then its verdict: classification and trial record); raw ``mj_step`` replaying
that trial's recorded torques and push wrench from the same initial state (the same
trajectory and contacts, only the controller's cost gone); and the trial once more with
the loop's sections clocked (:class:`pushlab.sim.clock.LoopClock`), whose shares of that
run's time are the breakdown (the clock's own reads fall in ``other``). The ratio is
controlled over raw steps per second. :func:`pushlab.rl.bench.bench_env` does the same
for the gymnasium environment.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from pushlab.control import contact_qp
from pushlab.model.builder import load
from pushlab.sim import servo
from pushlab.sim.clock import LoopClock
from pushlab.sim.episode import Episode
from pushlab.sim.index import ModelIndex
from pushlab.sim.loop import STATE_SPEC
from pushlab.sim.push import PushSpec
from pushlab.trials.registry import STRATEGIES
from pushlab.trials.run import run_episode, settled_state, verdict
from pushlab.trials.spec import TrialSpec

BENCH_PUSHES: dict[str, tuple[float, float]] = {
    "none": (0.0, 5.0),
    "stance": (0.0, 5.0),
    "ankle": (0.0, 20.0),
    "hip": (0.0, 30.0),
    "single-step": (0.0, 60.0),
    "double-step": (0.0, 60.0),
    "crossover": (-90.0, 64.0),
    "mixed": (0.0, 60.0),
    "mixed-oracle": (0.0, 60.0),
    "ppo": (-90.0, 30.0),
    "multi-step": (0.0, 40.0),
    "multi-step-regulated": (0.0, 40.0),
}
"""(direction [deg], impulse [kg m/s]) of the push ``bench --all`` gives each strategy: one
it recovers (``none``, which recovers nothing, falls under it and its trial stops early)."""
BREAKDOWN = ("physics", "strategy", "contact_qp", "recording", "verdict", "other")
"""The breakdown's parts: the loop's sections (``strategy`` without its contact QP; ``other``
also holds the trial's setup: settled state copied in, strategy built, Episode frozen), the
contact QP (:func:`pushlab.control.contact_qp.double_support_torques`) and the verdict."""


def replay(model: mujoco.MjModel, initial: np.ndarray, ctrl: np.ndarray, first_step: np.ndarray,
           n_steps: np.ndarray, pushes: tuple[PushSpec, ...]) -> tuple[float, np.ndarray]:
    """Raw ``mj_step`` from ``initial``: each recorded ``ctrl`` held over its control
    period (``n_steps`` physics steps from ``first_step``), the pushes applied step by step
    as the trial loop applies them (:func:`pushlab.sim.servo.hold`); (seconds, qpos after
    the last step)."""
    data = mujoco.MjData(model)
    ix = ModelIndex.of(model)
    mujoco.mj_setState(model, data, initial, STATE_SPEC)
    mujoco.mj_forward(model, data)
    push_until_s = max(p.end_s for p in pushes) + model.opt.timestep
    t0 = time.perf_counter()
    for c, k, n in zip(ctrl, first_step.tolist(), n_steps.tolist(), strict=True):
        data.ctrl[:] = c
        servo.hold(model, data, ix, n, pushes, k, push_until_s)
    return time.perf_counter() - t0, data.qpos.copy()


def _timed_trial(spec: TrialSpec, clock: LoopClock | None = None) -> tuple[Episode, bool, float, float]:
    """A trial as a campaign runs it: (its Episode, recovered, seconds in all, seconds of
    the verdict)."""
    t0 = time.perf_counter()
    episode, strategy = run_episode(spec, clock=clock)
    t1 = time.perf_counter()
    outcome, _ = verdict(spec, episode, strategy)
    t2 = time.perf_counter()
    return episode, outcome.recovered, t2 - t0, t2 - t1


def bench(repeats: int = 3, impulse_kgms: float | None = None, strategy: str = "stance",
          direction_deg: float | None = None) -> dict:
    """Steps per second of the controlled trial and of its raw replay, best of ``repeats``
    each, their ratio, and the breakdown of the controlled trial's time (module doc);
    the push defaults to :data:`BENCH_PUSHES`' for ``strategy`` (forward 5 kg m/s for one
    not listed).

    ``replay_max_qpos_error`` checks that the replay followed the controlled trajectory:
    the raw run must end on the trial's final qpos.
    """
    default_dir, default_impulse = BENCH_PUSHES.get(strategy, (0.0, 5.0))
    direction = default_dir if direction_deg is None else direction_deg
    impulse = default_impulse if impulse_kgms is None else impulse_kgms
    spec = TrialSpec(strategy, PushSpec(direction, impulse / 0.2))
    settled_state(spec.variant)
    model, _ = load(spec.variant)
    _timed_trial(spec)  # warm: strategy artefacts, caches
    controlled, raw = [], []
    for _ in range(repeats):
        episode, recovered, seconds, _ = _timed_trial(spec)
        controlled.append(seconds)
        first, held = episode.held_steps()
        dt_raw, qpos_end = replay(model, episode.initial_state, episode.ctrl, first, held,
                                  (spec.push, *spec.also_push))
        raw.append(dt_raw)
    clock = LoopClock()
    qp_before = contact_qp.TALLY.seconds
    _, _, clocked_s, verdict_s = _timed_trial(spec, clock)
    qp_s = contact_qp.TALLY.seconds - qp_before
    parts = {**clock.seconds, "verdict": verdict_s, "contact_qp": qp_s}
    parts["strategy"] -= qp_s
    parts["other"] += clocked_s - verdict_s - sum(clock.seconds.values())
    n = episode.n_physics_steps
    ctrl_sps, raw_sps = n / min(controlled), n / min(raw)
    return {
        "strategy": strategy,
        "direction_deg": direction,
        "impulse_kgms": impulse,
        "recovered": recovered,
        "steps": n,
        "raw_steps_per_s": round(raw_sps, 1),
        "controlled_steps_per_s": round(ctrl_sps, 1),
        "ratio": round(ctrl_sps / raw_sps, 3),
        "breakdown": {name: round(parts[name] / clocked_s, 3) for name in BREAKDOWN},
        "replay_max_qpos_error": float(np.abs(qpos_end - episode.final_qpos).max()),
    }


def bench_all(repeats: int = 3, progress=None) -> list[dict]:
    """:func:`bench` of every registered strategy on its :data:`BENCH_PUSHES` push."""
    rows = []
    for name in STRATEGIES:
        rows.append(bench(repeats, strategy=name))
        if progress is not None:
            progress(name)
    return rows
