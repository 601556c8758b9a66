"""Export an SB3 PPO policy and its VecNormalize statistics to the no-pickle format that
:class:`pushlab.control.ppo.MLPPolicy` loads (safetensors + JSON)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import torch
from safetensors.numpy import save_file
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecNormalize

from pushlab.atomic import atomic_dir
from pushlab.control.mlp_policy import META_FILE, POLICY_FORMAT, WEIGHTS_FILE


def export_policy(model: PPO, vec_normalize: VecNormalize | None, out_dir: Path,
                  env_config: dict, extra: dict | None = None) -> Path:
    """Write the actor MLP, the action head and the observation statistics of ``model``
    to ``out_dir`` (``policy.safetensors``, ``policy.json``); returns ``out_dir``."""
    policy = model.policy
    linears = [m for m in policy.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)]
    acts = {type(m).__name__.lower() for m in policy.mlp_extractor.policy_net
            if not isinstance(m, torch.nn.Linear)}
    if len(acts) != 1:
        raise ValueError(f"expected one activation in the actor, got {acts}")
    tensors = {}
    for i, layer in enumerate(linears):
        tensors[f"pi.{i}.weight"] = layer.weight.detach().cpu().numpy()
        tensors[f"pi.{i}.bias"] = layer.bias.detach().cpu().numpy()
    tensors["action.weight"] = policy.action_net.weight.detach().cpu().numpy()
    tensors["action.bias"] = policy.action_net.bias.detach().cpu().numpy()
    tensors["log_std"] = policy.log_std.detach().cpu().numpy()
    obs_dim = int(model.observation_space.shape[0])
    if vec_normalize is not None and vec_normalize.norm_obs:
        mean, var = vec_normalize.obs_rms.mean, vec_normalize.obs_rms.var
        clip_obs, eps = float(vec_normalize.clip_obs), float(vec_normalize.epsilon)
    else:
        mean, var, clip_obs, eps = np.zeros(obs_dim), np.ones(obs_dim), float(np.inf), 0.0
    tensors["obs_mean"] = np.asarray(mean, dtype=np.float64)
    tensors["obs_var"] = np.asarray(var, dtype=np.float64)
    out_dir = Path(out_dir)
    meta = {
        "format": POLICY_FORMAT,
        "architecture": {"hidden": [int(layer.out_features) for layer in linears],
                         "activation": acts.pop(), "head": "linear, Gaussian mean",
                         "action_clip": [-1.0, 1.0]},
        "obs_dim": obs_dim,
        "action_dim": int(model.action_space.shape[0]),
        "observation": "pushlab.control.offset_pd.observation",
        "torques": "pushlab.control.offset_pd.offset_torques",
        "action_scale_rad": float(env_config["action_scale_rad"]),
        "control_dt_s": float(env_config["control_dt_s"]),
        "variant": env_config["variant"],
        "clip_obs": clip_obs,
        "obs_epsilon": eps,
        "num_timesteps": int(model.num_timesteps),
        **(extra or {}),
    }
    with atomic_dir(out_dir) as tmp:  # a policy is replaced whole: weights and meta agree
        save_file({k: np.ascontiguousarray(v) for k, v in tensors.items()}, str(tmp / WEIGHTS_FILE))
        (tmp / META_FILE).write_text(json.dumps(meta, indent=2) + "\n")
    return out_dir
