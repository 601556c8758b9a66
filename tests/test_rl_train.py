"""PPO training and the shipped policy: seeded training is deterministic, the policy loads
without pickle and recovers a small push, and the ``ppo`` strategy in the trial loop acts
exactly as the environment it was trained in."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pushlab.control.mlp_policy import MLPPolicy
from pushlab.control.ppo import DEFAULT_POLICY_DIR
from pushlab.rl.config import ConfigError, parse_config
from pushlab.rl.env import PushRecoveryEnv
from pushlab.sim.push import PushSpec
from pushlab.trials.run import run_trial
from pushlab.trials.spec import TrialSpec

TINY = {"seed": 3, "total_timesteps": 128, "n_envs": 1, "vec_env": "dummy",
        "checkpoint_freq_timesteps": 10**6, "eval": {"freq_timesteps": 10**6},
        "env": {"settle_s": 1.0}, "ppo": {"n_steps": 64, "batch_size": 32, "n_epochs": 1}}


def _run(*args: str, code: str | None = None) -> subprocess.CompletedProcess:
    env = {**os.environ, "MUJOCO_GL": "egl"}
    cmd = [sys.executable, "-c", code] if code else [sys.executable, "-m", "pushlab", *args]
    return subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=120)


def test_seeded_short_training_is_deterministic(tmp_path: Path) -> None:
    from safetensors.numpy import load_file

    from pushlab.rl.train import train

    cfg = parse_config(TINY)
    weights = []
    for run in ("a", "b"):
        summary = train(cfg, tmp_path / run)
        assert summary["timesteps"] == cfg.total_timesteps
        weights.append(load_file(str(Path(summary["policy"]) / "policy.safetensors")))
    assert set(weights[0]) == set(weights[1])
    for name in weights[0]:
        assert np.array_equal(weights[0][name], weights[1][name]), name
    start = parse_config({**TINY, "seed": 4})
    other = load_file(str(Path(train(start, tmp_path / "c")["policy"]) / "policy.safetensors"))
    assert not np.array_equal(other["pi.0.weight"], weights[0]["pi.0.weight"])


@pytest.mark.parametrize(("raw", "named"), [
    ({"ppo": {"lr": 0.1}}, "ppo.lr"),
    ({"ppo": {"gamma": 1.5}}, "1.5"),
    ({"n_envs": "two"}, "two"),
    ({"env": {"variant": "giant"}}, "giant"),
])
def test_bad_config_names_the_key_and_value(raw: dict, named: str) -> None:
    with pytest.raises(ConfigError, match=named):
        parse_config(raw)


def test_cli_train_rejects_a_bad_config_with_exit_2(tmp_path: Path) -> None:
    config = tmp_path / "bad.yaml"
    config.write_text("ppo:\n  n_step: 64\n")
    out = _run("rl", "train", "--config", str(config), "--out", str(tmp_path / "out"))
    assert out.returncode == 2
    assert out.stderr.strip().count("\n") == 0 and "ppo.n_step" in out.stderr
    assert not (tmp_path / "out").exists()


def test_shipped_policy_is_safetensors_and_json_and_loads_without_pickle_or_torch() -> None:
    shipped = {p.suffix for p in DEFAULT_POLICY_DIR.iterdir()}
    assert shipped <= {".safetensors", ".json", ".md", ".png"}
    code = ("import pickle, sys\n"
            "def no(*a, **k): raise AssertionError('pickle used')\n"
            "pickle.load = pickle.loads = pickle.Unpickler = no\n"
            "from pushlab.control.mlp_policy import MLPPolicy\n"
            "from pushlab.control.ppo import DEFAULT_POLICY_DIR\n"
            "p = MLPPolicy.load(DEFAULT_POLICY_DIR)\n"
            "assert 'torch' not in sys.modules and 'stable_baselines3' not in sys.modules\n"
            "print(len(p.hidden), p.meta['obs_dim'], p.meta['action_dim'])\n")
    out = _run(code=code)
    assert out.returncode == 0, out.stderr
    n_hidden, obs_dim, action_dim = map(int, out.stdout.split())
    assert n_hidden >= 1 and obs_dim == 74 and action_dim == 30


def test_cli_trial_with_the_shipped_policy_recovers_a_small_push() -> None:
    out = _run("trial", "--strategy", "ppo", "--direction", "0", "--impulse", "10", "--json")
    assert out.returncode == 0, out.stderr
    record = json.loads(out.stdout)
    assert record["strategy"] == "ppo" and record["recovered"] is True, record["failure_reason"]


@pytest.mark.parametrize(("direction_deg", "impulse_kgms"), [(-45.0, 25.0), (180.0, 40.0)])
def test_strategy_in_the_trial_loop_follows_the_environment_bit_for_bit(
        direction_deg: float, impulse_kgms: float) -> None:
    """The same push and policy: the env's state after every control step equals the
    trial's recorded sample at that physics step, and the verdicts agree."""
    push = PushSpec(direction_deg, impulse_kgms / 0.2, 0.2)
    policy = MLPPolicy.load(DEFAULT_POLICY_DIR)
    env = PushRecoveryEnv(settle_s=2.0, action_scale_rad=policy.action_scale_rad,
                          control_dt_s=policy.control_dt_s)
    obs, _ = env.reset(options={"push": push})
    states = {env.k: env.data.qpos.copy()}
    moved = False
    while True:
        action = policy.act(obs)
        moved = moved or bool(np.abs(action).max() > 1e-3)
        obs, _, terminated, truncated, info = env.step(action)
        states[env.k] = env.data.qpos.copy()
        if terminated or truncated:
            break
    result = run_trial(TrialSpec("ppo", push, settle_s=2.0))
    episode = result.episode
    first_step, _ = episode.held_steps()
    sample_at = {int(k): i for i, k in enumerate(first_step)}
    compared = [k for k in states if k in sample_at]
    assert moved and len(compared) > 20
    for k in compared:
        assert np.array_equal(states[k], episode.qpos[sample_at[k]]), f"diverged at step {k}"
    assert result.record["recovered"] == (truncated and info["recovered"])


def test_cli_rl_eval_reports_the_shipped_policy_per_direction() -> None:
    out = _run("rl", "eval", "--policy", str(DEFAULT_POLICY_DIR), "--directions", "0",
               "--impulses", "10", "--json")
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    [row] = result["directions"]
    assert row["episodes"] == 1 and row["success_rate"] == 1.0 and row["recovered_kgms"] == [10.0]


def test_cli_compare_refuses_an_unregistered_strategy_in_one_line() -> None:
    out = _run("compare", "--strategies", "ppo,walking", "--directions", "0")
    assert out.returncode == 2 and out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "walking" in lines[0] and "Traceback" not in out.stderr


def test_an_interrupted_run_resumes_from_its_checkpoint(tmp_path: Path) -> None:
    """Stopped after its first checkpoint, a run resumes there and ends at its budget, with
    both segments on record; a folder without a run is refused."""
    from pushlab.rl.train import RUNS_FILE, NoRunError, latest_checkpoint, train

    cfg = parse_config({**TINY, "total_timesteps": 256, "checkpoint_freq_timesteps": 64})
    out = tmp_path / "run"

    def stop_after_first_checkpoint(steps: int) -> None:
        if steps > 128:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        train(cfg, out, progress=stop_after_first_checkpoint)
    _, _, saved = latest_checkpoint(out)
    assert 64 <= saved <= 128
    summary = train(cfg, out, resume=True)
    assert summary["timesteps"] == 256 and summary["segments"] == 2
    segments = json.loads((out / RUNS_FILE).read_text())
    assert segments[1]["start_timesteps"] == saved and segments[1]["end_timesteps"] == 256
    assert Path(summary["learning_curve"]).is_file()
    with pytest.raises(NoRunError, match="holds no"):
        latest_checkpoint(tmp_path / "empty")


def test_cli_resume_of_a_folder_without_a_run_exits_2(tmp_path: Path) -> None:
    (tmp_path / "nothing").mkdir()
    out = _run("rl", "train", "--resume", "--out", str(tmp_path / "nothing"))
    assert out.returncode == 2 and out.stderr.strip().count("\n") == 0 and "holds no" in out.stderr
