"""``pushlab bench --env``: the gymnasium environment's speed against its own physics,
measured as :mod:`pushlab.trials.bench` measures a trial (ratios in one run)."""

from __future__ import annotations

import time

import numpy as np

from pushlab.control.mlp_policy import MLPPolicy
from pushlab.control.ppo import DEFAULT_POLICY_DIR
from pushlab.rl.env import PushRecoveryEnv
from pushlab.sim.push import PushSpec
from pushlab.trials.bench import replay
from pushlab.trials.run import settled_state

ENV_PUSHES: tuple[tuple[float, float], ...] = ((0.0, 20.0), (-90.0, 30.0), (180.0, 10.0), (-45.0, 25.0))
"""(direction [deg], impulse [kg m/s]) of the environment's episodes in ``bench --env``."""


class _TapedEnv(PushRecoveryEnv):
    """The environment, keeping every control period's servo command and physics steps."""

    def __init__(self, **kwargs: object) -> None:
        super().__init__(**kwargs)
        self.ctrl: list[np.ndarray] = []
        self.first_step: list[int] = []
        self.n_steps: list[int] = []

    def _end_step(self, command: np.ndarray, mode: str) -> bool:
        first = self.k
        fallen = super()._end_step(command, mode)
        self.ctrl.append(self.data.ctrl.copy())
        self.first_step.append(first)
        self.n_steps.append(self.k - first)
        return fallen


def _run_episode(env: PushRecoveryEnv, push: PushSpec, policy: MLPPolicy | None = None,
                 actions: list[np.ndarray] | None = None) -> list[np.ndarray]:
    """One episode of ``env`` under ``push``: the policy's actions, or the given ones
    replayed; returns the actions taken."""
    obs, _ = env.reset(options={"push": push})
    taken: list[np.ndarray] = []
    done = False
    while not done:
        action = actions[len(taken)] if actions is not None else policy.act(obs)
        taken.append(action)
        obs, _, terminated, truncated, _ = env.step(action)
        done = terminated or truncated or (actions is not None and len(taken) == len(actions))
    return taken


def bench_env(repeats: int = 3,
              env_pushes: tuple[tuple[float, float], ...] = ENV_PUSHES) -> dict:
    """Env steps and physics steps per second of ``pushlab/PushRecovery-v0`` over one
    episode per push of ``env_pushes`` under the shipped PPO policy's actions (found in a
    first pass, so the timed passes time the environment, not the network), against raw
    ``mj_step`` replaying the same physics steps from the same settled state; best of
    ``repeats`` each. ``replay_max_qpos_error`` compares each episode's last state."""
    policy = MLPPolicy.load(DEFAULT_POLICY_DIR)
    options = {"control_dt_s": policy.control_dt_s, "action_scale_rad": policy.action_scale_rad}
    pushes = [PushSpec(d, impulse / 0.2) for d, impulse in env_pushes]
    taped = _TapedEnv(**options)
    plans, ends = [], []
    for push in pushes:
        plans.append(_run_episode(taped, push, policy))
        ends.append((len(taped.ctrl), taped.data.qpos.copy()))
    ctrl, first, held = np.array(taped.ctrl), np.array(taped.first_step), np.array(taped.n_steps)
    env = PushRecoveryEnv(**options)
    initial = settled_state(env.variant)[0]
    env_s, raw_s, qpos_error = [], [], 0.0
    for _ in range(repeats):
        t0 = time.perf_counter()
        for push, actions in zip(pushes, plans, strict=True):
            _run_episode(env, push, actions=actions)
        env_s.append(time.perf_counter() - t0)
        seconds, start = 0.0, 0
        for push, (stop, qpos) in zip(pushes, ends, strict=True):
            dt, qpos_end = replay(env.model, initial, ctrl[start:stop], first[start:stop],
                                  held[start:stop], (push,))
            seconds += dt
            qpos_error = max(qpos_error, float(np.abs(qpos_end - qpos).max()))
            start = stop
        raw_s.append(seconds)
    physics_steps, env_steps = int(held.sum()), sum(len(a) for a in plans)
    physics_sps, raw_sps = physics_steps / min(env_s), physics_steps / min(raw_s)
    return {
        "episodes": len(pushes),
        "env_steps": env_steps,
        "physics_steps": physics_steps,
        "env_steps_per_s": round(env_steps / min(env_s), 1),
        "physics_steps_per_s": round(physics_sps, 1),
        "raw_steps_per_s": round(raw_sps, 1),
        "ratio": round(physics_sps / raw_sps, 3),
        "replay_max_qpos_error": qpos_error,
    }
