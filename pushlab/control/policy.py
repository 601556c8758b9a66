"""Learned policies from anywhere, behind one small interface: the shipped safetensors MLPs,
an ONNX file (what IsaacLab, MuJoCo Playground and most trainers export), or a Python
entry point ``module:callable`` for anything else.

A policy maps the raw observation of :func:`pushlab.control.offset_pd.observation`
(:data:`~pushlab.control.offset_pd.OBS_DIM` values, never the push) to an action in
[-1, 1]^N_JOINTS, held for ``control_dt_s``; the torques are
:func:`~pushlab.control.offset_pd.offset_torques` with ``action_scale_rad``, exactly what
the learning environment applies. An ONNX graph does its own observation normalisation;
its ``metadata_props`` may set ``pushlab.control_dt_s`` and ``pushlab.action_scale_rad``
(default: the environment's 0.02 s and 0.3 rad). An entry point is called once with no
arguments and returns either an object with ``act(obs)`` (and optionally those two
attributes) or a plain function of the observation.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from pushlab.control.mlp_policy import META_FILE, WEIGHTS_FILE, MLPPolicy
from pushlab.control.offset_pd import N_JOINTS, OBS_DIM

DEFAULT_CONTROL_DT_S = 0.02
"""The learning environment's control period (50 Hz)."""
DEFAULT_ACTION_SCALE_RAD = 0.3
"""The learning environment's action scale (offset of the stance PD targets per unit action)."""


class Policy(Protocol):
    """What the ``ppo`` strategy runs: an observation to an action in [-1, 1]."""

    control_dt_s: float
    action_scale_rad: float

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The action for a raw observation (float32, OBS_DIM values)."""
        ...


@dataclass
class OnnxPolicy:
    """An ONNX graph run by onnxruntime (optional extra ``pushlab[onnx]``)."""

    session: object
    input_name: str
    control_dt_s: float
    action_scale_rad: float

    @classmethod
    def load(cls, path: str | Path, obs_dim: int = OBS_DIM) -> OnnxPolicy:
        """Load and check the graph's one input (``obs_dim``) and first output (N_JOINTS);
        ``ValueError`` naming the file and the shape otherwise."""
        try:
            import onnxruntime
        except ImportError:
            raise ValueError("an ONNX policy needs onnxruntime: pip install 'pushlab[onnx]'") from None
        try:
            session = onnxruntime.InferenceSession(str(path), providers=["CPUExecutionProvider"])
        except Exception as e:
            raise ValueError(f"{path}: not a loadable ONNX model ({type(e).__name__})") from None
        inputs, outputs = session.get_inputs(), session.get_outputs()
        if len(inputs) != 1 or _last_dim(inputs[0].shape) != obs_dim:
            raise ValueError(f"{path}: input shape {[i.shape for i in inputs]} does not take this "
                             f"environment's observation of {obs_dim} values")
        if _last_dim(outputs[0].shape) != N_JOINTS:
            raise ValueError(f"{path}: output shape {outputs[0].shape} is not an action of "
                             f"{N_JOINTS} joint offsets")
        meta = session.get_modelmeta().custom_metadata_map
        return cls(session, inputs[0].name,
                   float(meta.get("pushlab.control_dt_s", DEFAULT_CONTROL_DT_S)),
                   float(meta.get("pushlab.action_scale_rad", DEFAULT_ACTION_SCALE_RAD)))

    def act(self, obs: np.ndarray) -> np.ndarray:
        out = self.session.run(None, {self.input_name: np.asarray(obs, np.float32)[None, :]})[0]
        return np.clip(np.asarray(out, dtype=float).reshape(-1), -1.0, 1.0)


@dataclass
class CallablePolicy:
    """A plain function of the observation, with the environment's rate and scale."""

    fn: Callable[[np.ndarray], np.ndarray]
    control_dt_s: float = DEFAULT_CONTROL_DT_S
    action_scale_rad: float = DEFAULT_ACTION_SCALE_RAD

    def act(self, obs: np.ndarray) -> np.ndarray:
        action = np.asarray(self.fn(obs), dtype=float).reshape(-1)
        if action.shape != (N_JOINTS,):
            raise ValueError(f"policy returned an action of shape {action.shape}, expected ({N_JOINTS},)")
        return np.clip(action, -1.0, 1.0)


def _last_dim(shape: list) -> int | None:
    return shape[-1] if shape and isinstance(shape[-1], int) else None


def is_entry_point(ref: str) -> bool:
    """``module:callable`` (a dotted module, a colon, a name) and no path of that name.
    True puts the working directory on ``sys.path`` (as uvicorn and gunicorn do), where a
    user's modules are found."""
    module, sep, name = ref.partition(":")
    if not (sep and name.isidentifier() and all(p.isidentifier() for p in module.split("."))
            and not Path(ref).exists()):
        return False
    if os.getcwd() not in sys.path:
        sys.path.insert(0, os.getcwd())
    return True


def policy_reference(ref: str | Path, obs_dim: int = OBS_DIM) -> str:
    """``ref`` checked by loading it (:func:`load_policy`; ``ValueError`` naming it) and made
    independent of the working directory: an entry point as given, a path absolute."""
    load_policy(ref, obs_dim)
    text = str(ref)
    return text if is_entry_point(text) else str(Path(text).resolve())


def load_policy(ref: str | Path, obs_dim: int = OBS_DIM) -> Policy:
    """The policy ``ref`` names: a policy directory (``policy.json`` + ``policy.safetensors``),
    an ``.onnx`` file, or ``module:callable``, for observations of ``obs_dim`` values;
    ``ValueError`` naming it otherwise."""
    text = str(ref)
    if is_entry_point(text):
        module, _, name = text.partition(":")
        try:
            made = getattr(importlib.import_module(module), name)()
        except (ImportError, AttributeError) as e:
            raise ValueError(f"policy {text!r}: {e}") from None
        if hasattr(made, "act"):
            made.control_dt_s = float(getattr(made, "control_dt_s", DEFAULT_CONTROL_DT_S))
            made.action_scale_rad = float(getattr(made, "action_scale_rad", DEFAULT_ACTION_SCALE_RAD))
            return made
        if callable(made):
            return CallablePolicy(made)
        raise ValueError(f"policy {text!r}: returned {type(made).__name__}, not a policy or function")
    path = Path(text)
    if path.suffix == ".onnx":
        if not path.is_file():
            raise ValueError(f"no ONNX policy at {path}")
        return OnnxPolicy.load(path, obs_dim)
    return MLPPolicy.load(path, obs_dim)


def policy_files(ref: str | Path) -> list[Path]:
    """The files a policy reference reads (for trial ids): the directory's two files, the
    ONNX file, or the entry point's module source."""
    text = str(ref)
    if is_entry_point(text):
        spec = importlib.util.find_spec(text.partition(":")[0])
        return [Path(spec.origin)] if spec is not None and spec.origin else []
    path = Path(text)
    return [path] if path.suffix == ".onnx" else [path / META_FILE, path / WEIGHTS_FILE]
