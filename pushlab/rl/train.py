"""PPO training and evaluation of the push-recovery policy (stable-baselines3).

:func:`train` runs SB3 PPO on :class:`pushlab.rl.env.PushRecoveryEnv` (SubprocVecEnv or
DummyVecEnv, VecNormalize, an impulse curriculum), with an EvalCallback on a fixed push set
whose every new best is exported (:mod:`pushlab.rl.export`) to ``OUT/policy``, checkpoints
in ``OUT/checkpoints``, SB3's CSV log in ``OUT/logs/progress.csv``, per-episode Monitor
CSVs in ``OUT/monitor`` and the learning curve ``OUT/learning_curve.png``.
:func:`evaluate` runs an exported policy in the environment on a fixed push set.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import replace
from functools import partial
from pathlib import Path

import numpy as np
import yaml

from pushlab.rl.config import EnvConfig, TrainConfig
from pushlab.rl.env import PushRecoveryEnv
from pushlab.sim.push import PushSpec


def make_env(cfg: EnvConfig, *, impulse_range_kgms: tuple[float, float],
             push_set: list[tuple[float, float]] | None = None,
             settle_s: float | None = None) -> PushRecoveryEnv:
    """The environment a config describes."""
    return PushRecoveryEnv(variant=cfg.variant, impulse_range_kgms=impulse_range_kgms,
                           direction_range_deg=tuple(cfg.direction_range_deg),
                           push_start_range_s=tuple(cfg.push_start_range_s),
                           duration_s=cfg.duration_s,
                           settle_s=cfg.settle_s if settle_s is None else settle_s,
                           control_dt_s=cfg.control_dt_s, action_scale_rad=cfg.action_scale_rad,
                           push_set=push_set)


def _monitored(cfg: TrainConfig, index: int, monitor_dir: Path):
    from stable_baselines3.common.monitor import Monitor

    c = cfg.curriculum
    env = make_env(cfg.env, impulse_range_kgms=(c.impulse_min_kgms, c.impulse_max_start_kgms))
    return Monitor(env, str(monitor_dir / str(index)), info_keywords=("recovered",))


def curriculum_max_kgms(cfg: TrainConfig, timesteps: int) -> float:
    """The curriculum's largest impulse after ``timesteps`` (linear ramp, then flat)."""
    c = cfg.curriculum
    frac = min(1.0, timesteps / (c.ramp_fraction * cfg.total_timesteps))
    return c.impulse_max_start_kgms + frac * (c.impulse_max_end_kgms - c.impulse_max_start_kgms)


def train(cfg: TrainConfig, out: Path, progress: Callable[[int], None] | None = None) -> dict:
    """Train PPO as ``cfg`` says into ``out`` (module doc); returns a summary."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import (
        BaseCallback,
        CallbackList,
        CheckpointCallback,
        EvalCallback,
    )
    from stable_baselines3.common.logger import configure
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    from pushlab.rl.export import export_policy

    torch.set_num_threads(cfg.torch_threads)
    out = Path(out)
    for sub in ("monitor", "logs", "checkpoints", "eval"):
        (out / sub).mkdir(parents=True, exist_ok=True)
    (out / "config.yaml").write_text(yaml.safe_dump(cfg.to_dict(), sort_keys=False))
    fns = [partial(_monitored, cfg, i, out / "monitor") for i in range(cfg.n_envs)]
    venv = (SubprocVecEnv(fns, start_method="forkserver") if cfg.vec_env == "subproc"
            else DummyVecEnv(fns))
    n = cfg.normalize
    venv = VecNormalize(venv, norm_obs=n.norm_obs, norm_reward=n.norm_reward, clip_obs=n.clip_obs,
                        gamma=cfg.ppo.gamma)
    push_set = cfg.eval.push_set
    eval_env = VecNormalize(
        DummyVecEnv([lambda: Monitor(make_env(cfg.env, impulse_range_kgms=(0.0, 0.0),
                                              push_set=push_set, settle_s=cfg.eval.settle_s))]),
        norm_obs=n.norm_obs, norm_reward=False, clip_obs=n.clip_obs, training=False)
    activation = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}[cfg.policy.activation]
    arch = list(cfg.policy.net_arch)
    model = PPO("MlpPolicy", venv, seed=cfg.seed, device="cpu", verbose=0,
                policy_kwargs={"net_arch": {"pi": arch, "vf": arch}, "activation_fn": activation,
                               "log_std_init": cfg.policy.log_std_init},
                **cfg.ppo.__dict__)
    model.set_logger(configure(str(out / "logs"), ["csv"]))
    env_dict = cfg.env.__dict__
    meta = {"seed": cfg.seed, "config_total_timesteps": cfg.total_timesteps}

    class Curriculum(BaseCallback):
        def _on_rollout_start(self) -> None:
            hi = curriculum_max_kgms(cfg, self.num_timesteps)
            self.training_env.env_method("set_impulse_range", cfg.curriculum.impulse_min_kgms, hi)
            self.logger.record("curriculum/impulse_max_kgms", hi)

        def _on_step(self) -> bool:
            if progress is not None:
                progress(self.num_timesteps)
            return True

    class ExportBest(BaseCallback):
        def _on_step(self) -> bool:
            export_policy(self.model, self.model.get_vec_normalize_env(), out / "policy", env_dict,
                          {**meta, "best_mean_reward": float(self.parent.best_mean_reward)})
            return True

    per_env = lambda steps: max(1, steps // cfg.n_envs)  # noqa: E731
    callbacks = CallbackList([
        Curriculum(),
        CheckpointCallback(per_env(cfg.checkpoint_freq_timesteps), str(out / "checkpoints"),
                           name_prefix="ppo", save_vecnormalize=True),
        EvalCallback(eval_env, n_eval_episodes=len(push_set), eval_freq=per_env(cfg.eval.freq_timesteps),
                     log_path=str(out / "eval"), best_model_save_path=str(out / "best"),
                     deterministic=True, callback_on_new_best=ExportBest(), verbose=0),
    ])
    t0 = time.perf_counter()
    model.learn(cfg.total_timesteps, callback=callbacks)
    wall_s = time.perf_counter() - t0
    model.save(out / "final_model")
    venv.save(str(out / "final_vecnormalize.pkl"))
    export_policy(model, venv, out / "final_policy", env_dict, meta)
    if not (out / "policy").is_dir():
        export_policy(model, venv, out / "policy", env_dict, meta)
    venv.close()
    summary = {"out": str(out), "timesteps": int(model.num_timesteps), "wall_time_s": round(wall_s, 1),
               "steps_per_s": round(model.num_timesteps / wall_s, 1),
               "policy": str(out / "policy"), "learning_curve": str(learning_curve(out))}
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    return summary


def _monitor_rows(out: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(approximate global timestep, return, recovered) of every training episode."""
    import pandas as pd

    files = sorted((out / "monitor").glob("*.monitor.csv"))
    frames = [pd.read_csv(f, skiprows=1) for f in files]
    frames = [f.assign(step=f["l"].cumsum() * len(files)) for f in frames if len(f)]
    if not frames:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    df = pd.concat(frames).sort_values("step")
    return df["step"].to_numpy(), df["r"].to_numpy(), df["recovered"].astype(float).to_numpy()


def learning_curve(out: Path, path: Path | None = None) -> Path:
    """Plot training returns and recovery (rolling) and the evaluations to a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = path or out / "learning_curve.png"
    step, ret, rec = _monitor_rows(out)
    fig, (ax_r, ax_s) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    if len(step):
        w = max(1, min(100, len(step) // 10))
        kernel = np.ones(w) / w
        ax_r.plot(step[w - 1:], np.convolve(ret, kernel, "valid"), lw=1, label=f"train (mean of {w})")
        ax_s.plot(step[w - 1:], np.convolve(rec, kernel, "valid"), lw=1, label="train (curriculum pushes)")
    ev = out / "eval" / "evaluations.npz"
    if ev.is_file():
        data = np.load(ev)
        ax_r.plot(data["timesteps"], data["results"].mean(axis=1), "o-", label="eval (fixed push set)")
        if "successes" in data and data["successes"].size:
            ax_s.plot(data["timesteps"], data["successes"].mean(axis=1), "o-", label="eval (fixed push set)")
    log = out / "logs" / "progress.csv"
    if log.is_file() and log.stat().st_size:
        import pandas as pd

        rows = pd.read_csv(log).dropna(subset=["curriculum/impulse_max_kgms"])
        ax_c = ax_s.twinx()
        ax_c.plot(rows["time/total_timesteps"], rows["curriculum/impulse_max_kgms"], "k--", lw=0.8)
        ax_c.set_ylabel("curriculum max impulse [kg m/s] (dashed)")
    ax_r.set_ylabel("episode return")
    ax_s.set_ylabel("recovered fraction")
    ax_s.set_xlabel("environment steps")
    for ax in (ax_r, ax_s):
        ax.grid(alpha=0.3)
        ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def evaluate(policy_dir: Path, directions_deg: list[float], impulses_kgms: list[float],
             settle_s: float = 5.0, progress: Callable[[], None] | None = None) -> dict:
    """Run an exported policy in the environment on every direction x impulse (push at
    0.2 s); per direction: success rate, recovered and failed impulses, mean return."""
    from pushlab.control.mlp_policy import MLPPolicy

    policy = MLPPolicy.load(policy_dir)
    env_cfg = replace(EnvConfig(), variant=policy.meta["variant"],
                      control_dt_s=policy.control_dt_s, action_scale_rad=policy.action_scale_rad)
    env = make_env(env_cfg, impulse_range_kgms=(0.0, 0.0), settle_s=settle_s)
    rows = []
    for direction in directions_deg:
        recovered, returns = [], []
        for impulse in impulses_kgms:
            push = PushSpec(direction, impulse / env.duration_s, env.duration_s)
            obs, _ = env.reset(options={"push": push})
            total, done, info = 0.0, False, {}
            while not done:
                obs, reward, terminated, truncated, info = env.step(policy.act(obs))
                total += reward
                done = terminated or truncated
            recovered.append(bool(info["recovered"]))
            returns.append(total)
            if progress is not None:
                progress()
        rows.append({"direction_deg": direction, "episodes": len(impulses_kgms),
                     "success_rate": float(np.mean(recovered)),
                     "recovered_kgms": [i for i, ok in zip(impulses_kgms, recovered, strict=True) if ok],
                     "failed_kgms": [i for i, ok in zip(impulses_kgms, recovered, strict=True) if not ok],
                     "mean_return": round(float(np.mean(returns)), 3)})
    return {"policy": str(policy_dir), "settle_s": settle_s, "directions": rows,
            "success_rate": float(np.mean([r["success_rate"] for r in rows]))}
