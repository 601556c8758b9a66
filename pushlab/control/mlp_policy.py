"""The shipped policies' format: an MLP actor in safetensors + JSON (no pickle, no torch,
no SB3), as :func:`pushlab.rl.export.export_policy` writes it.

A policy directory holds ``policy.safetensors`` (the actor MLP's layers ``pi.<i>.weight``
/ ``pi.<i>.bias``, the action head ``action.weight`` / ``action.bias``, and the
VecNormalize observation statistics ``obs_mean`` / ``obs_var``) and ``policy.json`` (the
architecture, dimensions, action scale, control period and clip values). The action is
deterministic: the Gaussian mean, clipped to [-1, 1].
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from safetensors.numpy import load_file

from pushlab.control.offset_pd import OBS_DIM

POLICY_FORMAT = "pushlab-ppo-mlp/1"
WEIGHTS_FILE = "policy.safetensors"
META_FILE = "policy.json"
_ACTIVATIONS = {"tanh": np.tanh, "relu": lambda x: np.maximum(x, 0.0)}


@dataclass(frozen=True)
class MLPPolicy:
    """The deterministic actor: normalise, hidden layers, linear head, clip."""

    hidden: list[tuple[np.ndarray, np.ndarray]]
    head: tuple[np.ndarray, np.ndarray]
    activation: str
    obs_mean: np.ndarray
    obs_var: np.ndarray
    obs_epsilon: float
    clip_obs: float
    action_scale_rad: float
    control_dt_s: float
    meta: dict

    @classmethod
    def load(cls, directory: str | Path, obs_dim: int = OBS_DIM) -> MLPPolicy:
        """Read a policy directory (module doc) of observations of ``obs_dim`` values;
        ``ValueError`` if it is not one."""
        directory = Path(directory)
        meta_path, weights_path = directory / META_FILE, directory / WEIGHTS_FILE
        if not (meta_path.is_file() and weights_path.is_file()):
            raise ValueError(f"not a policy directory (needs {META_FILE} and {WEIGHTS_FILE}): {directory}")
        meta = json.loads(meta_path.read_text())
        if meta.get("format") != POLICY_FORMAT:
            raise ValueError(f"{meta_path}: format {meta.get('format')!r}, expected {POLICY_FORMAT!r}")
        t = load_file(str(weights_path))
        arch = meta["architecture"]
        hidden = [(t[f"pi.{i}.weight"], t[f"pi.{i}.bias"]) for i in range(len(arch["hidden"]))]
        if meta["obs_dim"] != obs_dim or hidden[0][0].shape[1] != obs_dim:
            raise ValueError(f"{directory}: observation size {meta['obs_dim']}, expected {obs_dim}")
        return cls(hidden, (t["action.weight"], t["action.bias"]), arch["activation"],
                   t["obs_mean"], t["obs_var"], float(meta["obs_epsilon"]), float(meta["clip_obs"]),
                   float(meta["action_scale_rad"]), float(meta["control_dt_s"]), meta)

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """VecNormalize's observation transform (float32, as the network saw it)."""
        z = (obs - self.obs_mean) / np.sqrt(self.obs_var + self.obs_epsilon)
        return np.clip(z, -self.clip_obs, self.clip_obs).astype(np.float32)

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The deterministic action in [-1, 1] for a raw observation."""
        x = self.normalize(obs)
        f = _ACTIVATIONS[self.activation]
        for w, b in self.hidden:
            x = f(w @ x + b)
        w, b = self.head
        return np.clip(w @ x + b, -1.0, 1.0).astype(float)
