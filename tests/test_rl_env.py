"""The gymnasium push-recovery environment: API, reward terms, determinism, physics."""

from __future__ import annotations

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import pushlab.rl  # noqa: F401  (registers the environment)
from pushlab.rl.env import PushRecoveryEnv


def _rollout(env: PushRecoveryEnv, seed: int, policy) -> tuple[list[np.ndarray], list[dict]]:
    obs, _ = env.reset(seed=seed)
    observations, infos = [obs], []
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        observations.append(obs)
        infos.append({**info, "reward": reward, "terminated": terminated, "truncated": truncated})
        if terminated or truncated:
            return observations, infos


def test_passes_gymnasium_check_env() -> None:
    env = gym.make("pushlab/PushRecovery-v0").unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env)


def test_reward_is_the_sum_of_its_terms_and_seeds_repeat() -> None:
    env = PushRecoveryEnv(impulse_range_kgms=(10.0, 30.0), settle_s=1.0)
    rng = np.random.default_rng(3)
    actions = [rng.uniform(-0.2, 0.2, 30) for _ in range(200)]
    policy = iter(actions)
    obs_a, info_a = _rollout(env, 7, lambda _: next(policy))
    for info in info_a:
        assert info["reward"] == pytest.approx(sum(info["reward_terms"].values()))
    policy = iter(actions)
    obs_b, _ = _rollout(env, 7, lambda _: next(policy))
    assert all(np.array_equal(a, b) for a, b in zip(obs_a, obs_b, strict=True))


def test_zero_action_holds_the_stance_small_push_recovered_huge_one_not() -> None:
    small = PushRecoveryEnv(impulse_range_kgms=(5.0, 5.0))
    _, infos = _rollout(small, 0, lambda _: np.zeros(30))
    assert infos[-1]["truncated"] and infos[-1]["recovered"]
    huge = PushRecoveryEnv(impulse_range_kgms=(150.0, 150.0))
    _, infos = _rollout(huge, 0, lambda _: np.zeros(30))
    assert infos[-1]["terminated"] and not infos[-1]["recovered"]
    assert infos[-1]["reward_terms"]["fall"] < 0


def test_torque_mode_applies_the_action_as_joint_torques() -> None:
    """``action_mode="torque"``: the action space is the actuators' limits, the action is
    the servo's torque at the control instant (its command, :func:`servo.command`), and
    the effort term is of the torques over their limits."""
    env = PushRecoveryEnv(action_mode="torque", settle_s=0.5, push_start_range_s=(0.2, 0.2),
                          control_dt_s=0.01)
    limit = env.model.actuator_forcerange[:, 1]
    assert np.array_equal(env.action_space.high, limit.astype(np.float32))
    env.reset(seed=1)
    action = 0.5 * env.action_space.high
    action[0] = 10 * limit[0]  # beyond its limit: clipped
    q, qdot = env.state.q.copy(), env.state.qdot.copy()
    _, reward, _, _, info = env.step(action)
    applied = np.clip(action, -limit, limit)
    assert np.array_equal(env.data.ctrl, applied + env.ix.kp * q + env.ix.kd * qdot)
    assert info["reward_terms"]["effort"] == pytest.approx(-0.01 * float(np.sum((applied / limit) ** 2)))
    assert reward == pytest.approx(sum(info["reward_terms"].values()))
    with pytest.raises(ValueError, match="action_mode"):
        PushRecoveryEnv(action_mode="velocity")
