"""PPO training and evaluation of the push-recovery policy (stable-baselines3).

:func:`train` runs SB3 PPO on :class:`pushlab.rl.env.PushRecoveryEnv` (SubprocVecEnv or
DummyVecEnv, VecNormalize, an impulse curriculum), with an EvalCallback on a fixed push set
whose every new best is exported (:mod:`pushlab.rl.export`) to ``OUT/policy``, checkpoints
in ``OUT/checkpoints``, SB3's CSV log in ``OUT/logs/progress.csv``, per-episode Monitor
CSVs in ``OUT/monitor`` and the learning curve ``OUT/learning_curve.png``. A run killed
or interrupted resumes from its newest checkpoint (model and VecNormalize statistics,
``resume=True``): each segment logs beside the earlier ones (``OUT/runs.json`` lists them
with their wall time), the curriculum follows the global step count and the best
evaluation so far is kept. A resumed run is not bit-identical to an uninterrupted one (the
environments restart their episodes and random streams at the checkpoint).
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

from pushlab.atomic import atomic_path, save_figure, write_text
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


RUNS_FILE = "runs.json"


class NoRunError(ValueError):
    """``resume`` of a folder that holds no checkpointed run."""


def _monitored(cfg: TrainConfig, index: int, monitor_dir: Path, segment: int = 0):
    from stable_baselines3.common.monitor import Monitor

    c = cfg.curriculum
    env = make_env(cfg.env, impulse_range_kgms=(c.impulse_min_kgms, c.impulse_max_start_kgms))
    return Monitor(env, str(monitor_dir / f"{segment}-{index}"), info_keywords=("recovered",))


def latest_checkpoint(out: Path) -> tuple[Path, Path, int]:
    """The newest checkpoint of a run in ``out``: model zip, VecNormalize file, timesteps;
    :class:`NoRunError` naming the folder when there is none."""
    found = []
    for zip_path in (out / "checkpoints").glob("ppo_*_steps.zip"):
        steps = int(zip_path.stem.split("_")[-2])
        stats = out / "checkpoints" / f"ppo_vecnormalize_{steps}_steps.pkl"
        if stats.is_file():
            found.append((steps, zip_path, stats))
    if not (out / "config.yaml").is_file() or not found:
        raise NoRunError(f"--resume: {str(out)!r} holds no checkpointed training run")
    steps, zip_path, stats = max(found)
    return zip_path, stats, steps


def _segments(out: Path) -> list[dict]:
    path = out / RUNS_FILE
    return json.loads(path.read_text()) if path.is_file() else []


def _save_segments(out: Path, segments: list[dict]) -> None:
    write_text(out / RUNS_FILE, json.dumps(segments, indent=2) + "\n")


def curriculum_max_kgms(cfg: TrainConfig, timesteps: int) -> float:
    """The curriculum's largest impulse after ``timesteps`` (linear ramp, then flat)."""
    c = cfg.curriculum
    frac = min(1.0, timesteps / (c.ramp_fraction * cfg.total_timesteps))
    return c.impulse_max_start_kgms + frac * (c.impulse_max_end_kgms - c.impulse_max_start_kgms)


def train(cfg: TrainConfig, out: Path, progress: Callable[[int], None] | None = None,
          resume: bool = False) -> dict:
    """Train PPO as ``cfg`` says into ``out`` (module doc), or with ``resume`` continue the
    run checkpointed there; returns a summary."""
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
    checkpoint = latest_checkpoint(out) if resume else None
    segments = _segments(out) if resume else []
    segment = len(segments)
    for sub in ("monitor", "logs", "checkpoints", "eval"):
        (out / sub).mkdir(parents=True, exist_ok=True)
    if not resume:
        write_text(out / "config.yaml", yaml.safe_dump(cfg.to_dict(), sort_keys=False))
    fns = [partial(_monitored, cfg, i, out / "monitor", segment) for i in range(cfg.n_envs)]
    venv = (SubprocVecEnv(fns, start_method="forkserver") if cfg.vec_env == "subproc"
            else DummyVecEnv(fns))
    n = cfg.normalize
    if checkpoint is not None:
        venv = VecNormalize.load(str(checkpoint[1]), venv)
    else:
        venv = VecNormalize(venv, norm_obs=n.norm_obs, norm_reward=n.norm_reward, clip_obs=n.clip_obs,
                            gamma=cfg.ppo.gamma)
    push_set = cfg.eval.push_set
    eval_env = VecNormalize(
        DummyVecEnv([lambda: Monitor(make_env(cfg.env, impulse_range_kgms=(0.0, 0.0),
                                              push_set=push_set, settle_s=cfg.eval.settle_s))]),
        norm_obs=n.norm_obs, norm_reward=False, clip_obs=n.clip_obs, training=False)
    activation = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}[cfg.policy.activation]
    arch = list(cfg.policy.net_arch)
    if checkpoint is not None:
        model = PPO.load(str(checkpoint[0]), env=venv, device="cpu")
    else:
        model = PPO("MlpPolicy", venv, seed=cfg.seed, device="cpu", verbose=0,
                    policy_kwargs={"net_arch": {"pi": arch, "vf": arch}, "activation_fn": activation,
                                   "log_std_init": cfg.policy.log_std_init},
                    **cfg.ppo.__dict__)
    logs = out / "logs" if segment == 0 else out / "logs" / f"segment{segment}"
    model.set_logger(configure(str(logs), ["csv"]))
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

    start_steps = int(model.num_timesteps)
    segments.append({"segment": segment, "start_timesteps": start_steps,
                     "end_timesteps": start_steps, "wall_time_s": 0.0})
    t0 = time.perf_counter()

    class RunLog(BaseCallback):
        """Keeps ``runs.json``'s last segment current, so a killed run still counts."""

        def _on_rollout_end(self) -> None:
            segments[-1].update(end_timesteps=int(self.num_timesteps),
                                wall_time_s=round(time.perf_counter() - t0, 1))
            _save_segments(out, segments)

        def _on_step(self) -> bool:
            return True

    class ExportBest(BaseCallback):
        def _on_step(self) -> bool:
            export_policy(self.model, self.model.get_vec_normalize_env(), out / "policy", env_dict,
                          {**meta, "best_mean_reward": float(self.parent.best_mean_reward)})
            return True

    per_env = lambda steps: max(1, steps // cfg.n_envs)  # noqa: E731
    evaluation = EvalCallback(
        eval_env, n_eval_episodes=len(push_set), eval_freq=per_env(cfg.eval.freq_timesteps),
        log_path=str(out / "eval" if segment == 0 else out / "eval" / f"segment{segment}"),
        best_model_save_path=str(out / "best"), deterministic=True,
        callback_on_new_best=ExportBest(), verbose=0)
    best = out / "policy" / "policy.json"
    if resume and best.is_file():
        evaluation.best_mean_reward = float(json.loads(best.read_text()).get("best_mean_reward", -np.inf))
    callbacks = CallbackList([
        Curriculum(), RunLog(),
        CheckpointCallback(per_env(cfg.checkpoint_freq_timesteps), str(out / "checkpoints"),
                           name_prefix="ppo", save_vecnormalize=True),
        evaluation,
    ])
    model.learn(max(0, cfg.total_timesteps - start_steps), callback=callbacks,
                reset_num_timesteps=not resume)
    wall_s = time.perf_counter() - t0
    segments[-1].update(end_timesteps=int(model.num_timesteps), wall_time_s=round(wall_s, 1))
    _save_segments(out, segments)
    with atomic_path(out / "final_model.zip") as tmp:
        model.save(tmp)
    with atomic_path(out / "final_vecnormalize.pkl") as tmp:
        venv.save(str(tmp))
    export_policy(model, venv, out / "final_policy", env_dict, meta)
    if not (out / "policy").is_dir():
        export_policy(model, venv, out / "policy", env_dict, meta)
    venv.close()
    total_wall_s = sum(seg["wall_time_s"] for seg in segments)
    summary = {"out": str(out), "timesteps": int(model.num_timesteps),
               "wall_time_s": round(total_wall_s, 1), "segments": len(segments),
               "steps_per_s": round((model.num_timesteps - start_steps) / max(wall_s, 1e-9), 1),
               "policy": str(out / "policy"), "learning_curve": str(learning_curve(out))}
    write_text(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    return summary


def _monitor_rows(out: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(approximate global timestep, return, recovered) of every training episode."""
    import pandas as pd

    starts = {seg["segment"]: seg["start_timesteps"] for seg in _segments(out)}
    by_segment: dict[int, list[Path]] = {}
    for f in sorted((out / "monitor").glob("*.monitor.csv")):
        by_segment.setdefault(int(f.name.split("-")[0]) if "-" in f.name else 0, []).append(f)
    frames = []
    for segment, files in by_segment.items():
        for f in files:
            df = pd.read_csv(f, skiprows=1)
            if len(df):
                frames.append(df.assign(step=starts.get(segment, 0) + df["l"].cumsum() * len(files)))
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
    evals = [np.load(ev) for ev in sorted((out / "eval").rglob("evaluations.npz"))]
    if evals:
        steps = np.concatenate([e["timesteps"] for e in evals])
        order = np.argsort(steps, kind="stable")
        returns = np.concatenate([e["results"].mean(axis=1) for e in evals])
        ax_r.plot(steps[order], returns[order], "o-", label="eval (fixed push set)")
        if all("successes" in e and e["successes"].size for e in evals):
            success = np.concatenate([e["successes"].mean(axis=1) for e in evals])
            ax_s.plot(steps[order], success[order], "o-", label="eval (fixed push set)")
    logs = [log for log in sorted((out / "logs").rglob("progress.csv")) if log.stat().st_size]
    if logs:
        import pandas as pd

        rows = pd.concat([pd.read_csv(log) for log in logs]).dropna(
            subset=["curriculum/impulse_max_kgms"]).sort_values("time/total_timesteps")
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
    save_figure(fig, path, dpi=100)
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
