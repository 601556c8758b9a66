"""pushlab bench (trials/bench.py, rl/bench.py): its measurements leave the physics alone, its replays
follow the measured trajectories, and every strategy has a bench push."""

from __future__ import annotations

import numpy as np

from pushlab.rl.bench import bench_env
from pushlab.sim.clock import SECTIONS, LoopClock
from pushlab.sim.push import PushSpec
from pushlab.trials import bench as B
from pushlab.trials.registry import STRATEGIES
from pushlab.trials.run import run_episode
from pushlab.trials.spec import TrialSpec


def test_a_clocked_trial_is_the_same_trial() -> None:
    """The clock only reads the time: the clocked episode equals the plain one bit for bit,
    and every section of the loop took some of it."""
    spec = TrialSpec("ankle", PushSpec(0.0, 100.0))
    clock = LoopClock()
    plain, _ = run_episode(spec)
    clocked, _ = run_episode(spec, clock=clock)
    for name in ("qpos", "qvel", "ctrl", "contact_force_n", "push_wrench"):
        assert np.array_equal(getattr(plain, name), getattr(clocked, name)), name
    assert set(clock.seconds) == set(SECTIONS) and min(clock.seconds.values()) > 0.0


def test_every_strategy_has_a_bench_push() -> None:
    assert set(B.BENCH_PUSHES) == set(STRATEGIES)


def test_the_environment_bench_replays_its_episodes() -> None:
    """One short episode: raw stepping of the environment's own torques and push lands on
    the environment's last state, and the counts are the episode's."""
    result = bench_env(1, ((180.0, 30.0),))
    assert result["replay_max_qpos_error"] == 0.0
    assert result["episodes"] == 1 and 0 < result["env_steps"] < result["physics_steps"]
    assert 0.0 < result["ratio"] < 1.5
