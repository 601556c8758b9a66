"""Bring your own policy: train a tiny PPO policy, export it as ONNX and run both through
``pushlab compare`` beside the shipped controller, without editing pushlab.

    python examples/byo_policy.py out/byo          # about a minute on 2 cores

A Python policy works too: any ``module:callable`` returning an object with ``act(obs)``
(or a plain function of the observation); ``zero_policy`` below is one:

    pushlab trial --strategy ppo --policy examples.byo_policy:zero_policy --impulse 10
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from pushlab.control.offset_pd import N_JOINTS
from pushlab.rl.compare import compare
from pushlab.rl.config import parse_config
from pushlab.rl.onnx_export import export_onnx
from pushlab.rl.train import train

TINY = {"seed": 0, "total_timesteps": 256, "n_envs": 1, "vec_env": "dummy",
        "checkpoint_freq_timesteps": 10**6, "eval": {"freq_timesteps": 10**6},
        "env": {"settle_s": 1.0}, "ppo": {"n_steps": 128, "batch_size": 64, "n_epochs": 1},
        "policy": {"net_arch": [16]}}
"""A tiny training run: enough to show the path, not to learn anything."""


def zero_policy():
    """A policy that never moves the stance PD targets (the environment's zero action)."""
    return lambda obs: np.zeros(N_JOINTS)


def main(out: Path, directions_deg: tuple[float, ...] = (0.0,)) -> list[dict]:
    """Train, export, and compare the safetensors and ONNX forms of the same policy."""
    policy_dir = Path(train(parse_config(TINY), out / "train")["policy"])
    onnx_path = export_onnx(policy_dir, out / "tiny.onnx")
    rows = []
    for label, ref in (("safetensors", policy_dir), ("onnx", onnx_path)):
        for row in compare(["ppo"], list(directions_deg), impulses_kgms=[5.0], tol_kgms=5.0,
                           grid_kgms=10.0, workers=1, options={"ppo": {"policy": str(ref)}}):
            rows.append({"policy": label, **row})
    return rows


if __name__ == "__main__":
    for r in main(Path(sys.argv[1] if len(sys.argv) > 1 else "out/byo")):
        print(f"{r['policy']:12s} dir {r['direction_deg']:g}: max {r['max_impulse_kgms']:.1f} kg m/s, "
              f"success {r['success_rate']:.0%}")
