"""Dataset recipes: a YAML file naming the strategies, pushes, seeds, variants, frame rate and
field groups of a dataset, validated and expanded into a campaign (:mod:`pushlab.campaign`).

Schema (every key but ``name``, ``strategies`` and ``pushes`` has a default)::

    name: mixed-demos               # dataset name: lower case, digits, '-' (the dataset id)
    description: ...                # one paragraph for the dataset card
    task: Recover balance ...       # the LeRobot task text of every episode
    license: MIT                    # licence written in the dataset card
    strategies: [mixed]             # balance strategies (pushlab strategies)
    variants: [nominal]             # model variants
    pushes:                         # one or more entries, each one of:
      - random:                     #   `count` pushes drawn uniformly (seeded) in
          count: 200                #   [lo, hi] of direction [deg] and impulse [kg m/s]
          directions_deg: [-180, 180]
          impulses_kgms: [10, 80]
          seed: 0
      - directions_deg: [0, -90]    #   a cross product, as in a campaign config
        impulses_kgms: [20, 40]
    duration_s: 0.2                 # push duration [s]
    push_kind: force                # force or kick
    settle_s: 5.0                   # judging time after the push [s]
    seeds: [0]                      # initial-state perturbation seeds
    init_noise_rad: 0.0             # its std [rad]
    fps: 50                         # frame rate [Hz]; must divide the physics rate
    fields: [state, reward, privileged]   # optional groups beyond observation/action/done

A random push is rounded to 0.01 deg and 0.01 kg m/s, so its trial id is stable. Errors are
:class:`RecipeError` naming the key and the value, e.g. ``unknown key 'fsp' (known: ...)``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from pushlab.campaign.config import CampaignConfig, CampaignError, parse_config, read_yaml

FIELD_GROUPS = ("state", "reward", "privileged")
"""Optional frame groups: ``state`` (qpos, qvel), ``reward`` (reward and its terms),
``privileged`` (CoM, CoP, capture point, contacts, push, phase)."""
DEFAULT_FPS = 50
"""The learning environment's control rate (``control_dt_s`` 0.02 s)."""
DEFAULT_TASK = "Recover balance after a push to the chest"
_NAME = re.compile(r"^[a-z0-9][a-z0-9-]*$")
_CAMPAIGN_KEYS = ("strategies", "variants", "duration_s", "push_kind", "settle_s", "seeds",
                  "init_noise_rad")
_KEYS = ("name", "description", "task", "license", "pushes", "fps", "fields", *_CAMPAIGN_KEYS)
_RANDOM_KEYS = ("count", "directions_deg", "impulses_kgms", "seed")


class RecipeError(CampaignError):
    """Bad recipe input; the message is one line naming the key and the value."""


@dataclass(frozen=True)
class RandomPushes:
    """``count`` pushes uniform in a direction range [deg] and an impulse range [kg m/s]."""

    count: int
    directions_deg: tuple[float, float]
    impulses_kgms: tuple[float, float]
    seed: int = 0

    def draw(self) -> list[tuple[float, float]]:
        """(direction [deg], impulse [kg m/s]) of every push, rounded (module doc)."""
        rng = np.random.default_rng(self.seed)
        d = rng.uniform(*self.directions_deg, self.count)
        x = rng.uniform(*self.impulses_kgms, self.count)
        return [(round(float(a), 2), round(float(b), 2)) for a, b in zip(d, x, strict=True)]


@dataclass(frozen=True)
class Recipe:
    """A validated recipe: the dataset's fields and the campaign that produces its episodes."""

    name: str
    campaign: CampaignConfig
    description: str = ""
    task: str = DEFAULT_TASK
    license: str = "MIT"
    fps: int = DEFAULT_FPS
    fields: tuple[str, ...] = FIELD_GROUPS
    raw: dict = field(default_factory=dict)
    """The recipe as written (defaults filled in), for the dataset card and ``--resume``."""

    def to_dict(self) -> dict:
        return {**self.raw, "fps": self.fps, "fields": list(self.fields)}


def _fail(key: str, message: str) -> RecipeError:
    return RecipeError(f"{key}: {message}")


def _check_keys(where: str, value: Any, known: tuple[str, ...], required: tuple[str, ...]) -> dict:
    if not isinstance(value, dict):
        raise _fail(where, f"must be a mapping, got {value!r}")
    for k in value:
        if k not in known:
            name = repr(k) if where == "recipe" else f"{where}.{k}"
            raise RecipeError(f"unknown key {name} (known: {', '.join(known)})")
    for k in required:
        if k not in value:
            raise _fail(where, f"missing key {k!r}")
    return value


def _range(key: str, value: Any, minimum: float | None = None) -> tuple[float, float]:
    ok = (isinstance(value, list) and len(value) == 2
          and all(isinstance(v, int | float) and not isinstance(v, bool) and np.isfinite(v)
                  for v in value))
    if not ok or value[1] < value[0]:
        raise _fail(key, f"must be [low, high] with low <= high, got {value!r}")
    if minimum is not None and value[0] < minimum:
        raise _fail(key, f"must be >= {minimum:g}, got {value!r}")
    return float(value[0]), float(value[1])


def _int(key: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise _fail(key, f"must be an integer >= {minimum}, got {value!r}")
    return value


def _random(key: str, value: Any) -> RandomPushes:
    raw = _check_keys(key, value, _RANDOM_KEYS, ("count", "directions_deg", "impulses_kgms"))
    return RandomPushes(_int(f"{key}.count", raw["count"], 1),
                        _range(f"{key}.directions_deg", raw["directions_deg"]),
                        _range(f"{key}.impulses_kgms", raw["impulses_kgms"], 0.0),
                        _int(f"{key}.seed", raw.get("seed", 0), 0))


def _pushes(value: Any) -> list[dict]:
    """The push entries as campaign entries: a random one becomes one cross per push."""
    if not isinstance(value, list) or not value:
        raise _fail("pushes", f"must be a non-empty list, got {value!r}")
    out: list[dict] = []
    for i, entry in enumerate(value):
        if isinstance(entry, dict) and "random" in entry:
            _check_keys(f"pushes[{i}]", entry, ("random",), ())
            out += [{"directions_deg": [d], "impulses_kgms": [x]}
                    for d, x in _random(f"pushes[{i}].random", entry["random"]).draw()]
        else:
            out.append(entry)
    return out


def parse_recipe(raw: Any) -> Recipe:
    """Validate a parsed YAML recipe; raises :class:`RecipeError` naming key and value."""
    raw = _check_keys("recipe", raw, _KEYS, ("name", "strategies", "pushes"))
    name = raw["name"]
    if not isinstance(name, str) or not _NAME.match(name):
        raise _fail("name", f"must be lower case letters, digits and '-', got {name!r}")
    for key in ("description", "task", "license"):
        if key in raw and not isinstance(raw[key], str):
            raise _fail(key, f"must be text, got {raw[key]!r}")
    fields = raw.get("fields", list(FIELD_GROUPS))
    if not isinstance(fields, list) or any(f not in FIELD_GROUPS for f in fields):
        raise _fail("fields", f"must be a list of {', '.join(FIELD_GROUPS)}, got {fields!r}")
    fps = _int("fps", raw.get("fps", DEFAULT_FPS), 1)
    campaign = {"name": name, "pushes": _pushes(raw["pushes"]),
                **{k: raw[k] for k in _CAMPAIGN_KEYS if k in raw}}
    config = parse_config(campaign)
    resolved = {"name": name, "description": raw.get("description", ""),
                "task": raw.get("task", DEFAULT_TASK), "license": raw.get("license", "MIT"),
                "pushes": raw["pushes"],
                **{k: v for k, v in config.to_dict().items() if k in _CAMPAIGN_KEYS}}
    return Recipe(name, config, resolved["description"], resolved["task"], resolved["license"],
                  fps, tuple(f for f in FIELD_GROUPS if f in fields), resolved)


def load_recipe(path: str | Path) -> Recipe:
    """Read and validate a recipe YAML file."""
    return parse_recipe(read_yaml(path, "recipe"))


def recipe_of_campaign(config: CampaignConfig, fps: int) -> Recipe:
    """The recipe that describes an existing campaign (``pushlab dataset export``)."""
    raw = config.to_dict()
    resolved = {"name": _slug(config.name), "description": f"Campaign {config.name!r}.",
                "task": DEFAULT_TASK, "license": "MIT", **{k: raw[k] for k in ("pushes", *_CAMPAIGN_KEYS)}}
    return Recipe(resolved["name"], config, resolved["description"], DEFAULT_TASK, "MIT", fps,
                  FIELD_GROUPS, resolved)


def _slug(text: str) -> str:
    slug = re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")
    return slug or "campaign"

