"""PPO training configs: a YAML file validated into dataclasses (``configs/ppo.yaml``).

Schema (every key has a default, the shipped policy's value; sections and keys are the
dataclass fields below)::

    seed: 0                      # seeds the envs (env i: seed + i), PPO and torch
    total_timesteps: 400000      # environment steps (control steps, all envs together)
    n_envs: 2                    # parallel training environments
    vec_env: subproc             # subproc (one process per env) or dummy (in process)
    torch_threads: 1
    checkpoint_freq_timesteps: 32000
    env:        {variant, direction_range_deg, push_start_range_s, duration_s, settle_s,
                 control_dt_s, action_scale_rad}            # PushRecoveryEnv arguments
    curriculum: {impulse_min_kgms, impulse_max_start_kgms, impulse_max_end_kgms,
                 ramp_fraction}  # impulses uniform in [min, max]; max grows linearly
                                 # from start to end over ramp_fraction of the run
    ppo:        {learning_rate, n_steps, batch_size, n_epochs, gamma, gae_lambda,
                 clip_range, ent_coef, vf_coef, max_grad_norm}   # SB3 PPO arguments
    policy:     {net_arch, activation, log_std_init}         # actor and critic MLPs
    normalize:  {norm_obs, norm_reward, clip_obs}            # VecNormalize
    eval:       {freq_timesteps, directions_deg, impulses_kgms, settle_s}
                                 # EvalCallback on every direction x impulse, push at 0.2 s

Errors are :class:`ConfigError` with one line naming the key and the value, e.g.
``ppo.gamma: must be in (0, 1], got 1.5`` or ``ppo.lr: unknown key``.
"""

from __future__ import annotations

import math
import typing
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from pushlab.engine.executor import MAX_LOCAL_WORKERS
from pushlab.model.params import VARIANTS
from pushlab.search import bounds
from pushlab.validate import InputError, load_yaml, normalised_deg


class ConfigError(InputError):
    """Bad training config; the message is one line naming the key and the value."""


def _positive(x: float) -> str | None:
    return None if x > 0 else f"must be > 0, got {x}"


def _non_negative(x: float) -> str | None:
    return None if x >= 0 else f"must be >= 0, got {x}"


def _unit(x: float) -> str | None:
    return None if 0 < x <= 1 else f"must be in (0, 1], got {x}"


def _range(pair: list[float]) -> str | None:
    ok = len(pair) == 2 and pair[0] <= pair[1]
    return None if ok else f"must be [low, high] with low <= high, got {pair}"


def _non_negative_range(pair: list[float]) -> str | None:
    return _range(pair) or (None if pair[0] >= 0 else f"must be >= 0, got {pair}")


def _non_empty(xs: list) -> str | None:
    return None if xs else "must not be empty"


def _sizes(xs: list[int]) -> str | None:
    return None if xs and all(x > 0 for x in xs) else f"must be positive layer sizes, got {xs}"


def _one_of(*allowed: str):
    def check(x: str) -> str | None:
        return None if x in allowed else f"must be one of {', '.join(allowed)}, got {x!r}"
    return check


@dataclass(frozen=True)
class EnvConfig:
    variant: str = "nominal"
    direction_range_deg: list[float] = field(default_factory=lambda: [-180.0, 0.0])
    push_start_range_s: list[float] = field(default_factory=lambda: [0.2, 0.4])
    duration_s: float = 0.2
    settle_s: float = 3.0
    control_dt_s: float = 0.02
    action_scale_rad: float = 0.3


@dataclass(frozen=True)
class CurriculumConfig:
    impulse_min_kgms: float = 10.0
    impulse_max_start_kgms: float = 25.0
    impulse_max_end_kgms: float = 45.0
    ramp_fraction: float = 0.6


@dataclass(frozen=True)
class PPOHyper:
    learning_rate: float = 3e-4
    n_steps: int = 1024
    batch_size: int = 512
    n_epochs: int = 10
    gamma: float = 0.99
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.0
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5


@dataclass(frozen=True)
class PolicyConfig:
    net_arch: list[int] = field(default_factory=lambda: [128, 128])
    activation: str = "tanh"
    log_std_init: float = -1.5


@dataclass(frozen=True)
class NormalizeConfig:
    norm_obs: bool = True
    norm_reward: bool = True
    clip_obs: float = 10.0


@dataclass(frozen=True)
class EvalConfig:
    freq_timesteps: int = 40_000
    directions_deg: list[float] = field(default_factory=lambda: [0.0, -45.0, -90.0, -135.0, 180.0])
    impulses_kgms: list[float] = field(default_factory=lambda: [20.0, 30.0])
    settle_s: float = 5.0

    @property
    def push_set(self) -> list[tuple[float, float]]:
        """Every (direction, impulse), directions outer."""
        return [(d, i) for d in self.directions_deg for i in self.impulses_kgms]


@dataclass(frozen=True)
class TrainConfig:
    seed: int = 0
    total_timesteps: int = 400_000
    n_envs: int = 2
    vec_env: str = "subproc"
    torch_threads: int = 1
    checkpoint_freq_timesteps: int = 32_000
    env: EnvConfig = field(default_factory=EnvConfig)
    curriculum: CurriculumConfig = field(default_factory=CurriculumConfig)
    ppo: PPOHyper = field(default_factory=PPOHyper)
    policy: PolicyConfig = field(default_factory=PolicyConfig)
    normalize: NormalizeConfig = field(default_factory=NormalizeConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)

    def to_dict(self) -> dict:
        return asdict(self)


_CHECKS: dict[tuple[str, str], Callable[[Any], str | None]] = {
    ("EnvConfig", "variant"): _one_of(*VARIANTS),
    ("EnvConfig", "direction_range_deg"): _range,
    ("EnvConfig", "push_start_range_s"): _non_negative_range,
    ("EnvConfig", "duration_s"): _positive,
    ("EnvConfig", "settle_s"): _positive,
    ("EnvConfig", "control_dt_s"): _positive,
    ("EnvConfig", "action_scale_rad"): _positive,
    ("CurriculumConfig", "impulse_min_kgms"): _non_negative,
    ("CurriculumConfig", "impulse_max_start_kgms"): _non_negative,
    ("CurriculumConfig", "impulse_max_end_kgms"): _non_negative,
    ("CurriculumConfig", "ramp_fraction"): _unit,
    ("PPOHyper", "learning_rate"): _positive,
    ("PPOHyper", "n_steps"): _positive,
    ("PPOHyper", "batch_size"): _positive,
    ("PPOHyper", "n_epochs"): _positive,
    ("PPOHyper", "gamma"): _unit,
    ("PPOHyper", "gae_lambda"): _unit,
    ("PPOHyper", "clip_range"): _positive,
    ("PPOHyper", "ent_coef"): _non_negative,
    ("PPOHyper", "vf_coef"): _positive,
    ("PPOHyper", "max_grad_norm"): _positive,
    ("PolicyConfig", "net_arch"): _sizes,
    ("PolicyConfig", "activation"): _one_of("tanh", "relu"),
    ("NormalizeConfig", "clip_obs"): _positive,
    ("EvalConfig", "freq_timesteps"): _positive,
    ("EvalConfig", "directions_deg"): _non_empty,
    ("EvalConfig", "impulses_kgms"): _non_empty,
    ("EvalConfig", "settle_s"): _positive,
    ("TrainConfig", "seed"): _non_negative,
    ("TrainConfig", "total_timesteps"): _positive,
    ("TrainConfig", "n_envs"): _positive,
    ("TrainConfig", "vec_env"): _one_of("subproc", "dummy"),
    ("TrainConfig", "torch_threads"): _positive,
    ("TrainConfig", "checkpoint_freq_timesteps"): _positive,
}
"""Value checks per (section class, field); each returns a problem or None."""


_SCALARS = {int: (int,), float: (int, float), bool: (bool,), str: (str,)}


def _coerce(key: str, value: Any, kind: Any) -> Any:
    """``value`` as the field type ``kind`` (a type, a dataclass or a list type)."""
    if isinstance(kind, type) and hasattr(kind, "__dataclass_fields__"):
        return _build(kind, value, key)
    if getattr(kind, "__origin__", None) is list:
        if not isinstance(value, list):
            raise ConfigError(f"{key}: must be a list, got {value!r}")
        item = kind.__args__[0]
        return [_coerce(f"{key}[{i}]", v, item) for i, v in enumerate(value)]
    if (isinstance(value, bool) and kind is not bool) or not isinstance(value, _SCALARS[kind]):
        raise ConfigError(f"{key}: must be {kind.__name__}, got {value!r}")
    if kind is float and not math.isfinite(value):
        raise ConfigError(f"{key}: must be finite, got {value!r}")
    return kind(value)


def _build(cls: type, raw: Any, prefix: str = "") -> Any:
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ConfigError(f"{prefix or 'config'}: must be a mapping, got {raw!r}")
    known = [f.name for f in fields(cls)]
    for key in raw:
        if key not in known:
            raise ConfigError(f"{prefix + '.' if prefix else ''}{key}: unknown key "
                              f"(known: {', '.join(known)})")
    values = {}
    resolved = typing.get_type_hints(cls)
    for name in (n for n in known if n in raw):
        key = f"{prefix}.{name}" if prefix else name
        value = _coerce(key, raw[name], resolved[name])
        check = _CHECKS.get((cls.__name__, name))
        problem = check(value) if check else None
        if problem:
            raise ConfigError(f"{key}: {problem}")
        values[name] = value
    return cls(**values)


def _check_bounds(cfg: TrainConfig) -> None:
    """The push and time bounds of :mod:`pushlab.search.bounds` (variant dependent)."""
    env, variant = cfg.env, cfg.env.variant
    bounds.settle("env.settle_s", env.settle_s)
    bounds.settle("eval.settle_s", cfg.eval.settle_s)
    bounds.duration("env.duration_s", env.duration_s, variant, env.settle_s)
    bounds.duration("env.control_dt_s", env.control_dt_s, variant, env.settle_s)
    if env.push_start_range_s[1] > bounds.MAX_SETTLE_S:
        raise ConfigError(f"env.push_start_range_s: must be <= {bounds.MAX_SETTLE_S:g} s, "
                          f"got {env.push_start_range_s}")
    c = cfg.curriculum
    for key in ("impulse_min_kgms", "impulse_max_start_kgms", "impulse_max_end_kgms"):
        bounds.impulse(f"curriculum.{key}", getattr(c, key), variant)
    for i, x in enumerate(cfg.eval.impulses_kgms):
        bounds.impulse(f"eval.impulses_kgms[{i}]", x, variant)
    if cfg.n_envs > MAX_LOCAL_WORKERS:
        raise ConfigError(f"n_envs: must be <= {MAX_LOCAL_WORKERS} (four per core), got {cfg.n_envs}")


def parse_config(raw: Any) -> TrainConfig:
    """A validated :class:`TrainConfig` from a parsed YAML mapping; the evaluation
    directions normalised to (-180, 180]."""
    cfg = _build(TrainConfig, raw)
    try:
        _check_bounds(cfg)
    except ConfigError:
        raise
    except InputError as e:
        raise ConfigError(str(e)) from None
    cfg = replace(cfg, eval=replace(cfg.eval, directions_deg=[
        normalised_deg(d) for d in cfg.eval.directions_deg]))
    c = cfg.curriculum
    if c.impulse_max_start_kgms < c.impulse_min_kgms:
        raise ConfigError(f"curriculum.impulse_max_start_kgms: must be >= impulse_min_kgms, "
                          f"got {c.impulse_max_start_kgms}")
    if cfg.ppo.batch_size > cfg.ppo.n_steps * cfg.n_envs:
        raise ConfigError(f"ppo.batch_size: must be <= n_steps * n_envs, got {cfg.ppo.batch_size}")
    return cfg


def load_config(path: Path) -> TrainConfig:
    """Read and validate a training config YAML file (:func:`pushlab.validate.load_yaml`)."""
    try:
        raw = load_yaml(path)
    except InputError as e:
        raise ConfigError(str(e)) from None
    return parse_config(raw)
