"""Campaign configs: a YAML file validated into dataclasses.

Schema (every key but ``name``, ``strategies`` and ``pushes`` has a default)::

    name: demo                      # campaign name (text)
    variants: [nominal]             # model variants (pushlab/model/params.py VARIANTS)
    strategies: [stance, ankle]     # balance strategies (pushlab/trials/registry.py); an
                                    # entry {name: ppo, policy: PATH} gives a learned one
                                    # its policy (directory, .onnx or module:callable)
    pushes:                         # one or more entries, each one of:
      - directions_deg: [0, -90]    #   a cross product of directions [deg] ...
        impulses_kgms: [5, 10, 15]  #   ... and impulses ΔP >= 0 [kg m/s]
      - force_grid:                 #   a grid of force components [N] (paper Fig. 4): the
          fx_n: {start: -500, stop: 500, step: 50}   # push points at atan2(fy, fx) with
          fy_n: {start: -500, stop: 500, step: 50}   # force hypot(fx, fy); stop inclusive
      - maxpush:                    #   the max-push search (pushlab/search/maxpush.py)
          directions_deg: [0, 180]
          tol_kgms: 1.0             #   bisection tolerance (default 1.0)
          grid_kgms: 5.0            #   grid step of the robust check (default 5.0)
          start_kgms: 10.0          #   first impulse tried (default 10.0)
          max_kgms: 400.0           #   largest impulse tried (default 400.0)
    duration_s: 0.2                 # push duration [s]; force = impulse / duration
    push_kind: force                # force (chest pulse) or kick (ΔV = ΔP / M)
    settle_s: 5.0                   # judging time after the push [s]
    seeds: [0]                      # seeds of the initial-state perturbation
    init_noise_rad: 0.0             # its std [rad] (0: seeds only change the trial id)
    logging: none                   # which trials get MCAP + rrd files in DIR/logs:
                                    # none, failures, boundary, all

``boundary`` logs a trial whose neighbouring impulse (same variant, strategy, seed and
direction) has the opposite outcome. Errors are :class:`CampaignError` naming the key and
the value, e.g. ``pushes[0].impulses_kgms[1]: must be >= 0, got -5``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import yaml

from pushlab.model.params import VARIANTS
from pushlab.trials.registry import STRATEGIES
from pushlab.validate import (
    Axis,
    InputError,
    choice,
    fail,
    mapping,
    names,
    nonempty_list,
    number,
    numbers,
    parse_axis,
)

LOGGING_POLICIES = ("none", "failures", "boundary", "all")
PUSH_KINDS = ("force", "kick")
_GRID_MAX_POINTS = 100_000


class CampaignError(InputError):
    """Bad campaign input (config, output directory, engine); the message is one line."""


@dataclass(frozen=True)
class CrossPushes:
    """Every direction with every impulse."""

    directions_deg: list[float]
    impulses_kgms: list[float]


@dataclass(frozen=True)
class ForceGrid:
    """Every (fx, fy) force-component pair of two axes [N]."""

    fx_n: Axis
    fy_n: Axis


@dataclass(frozen=True)
class MaxPush:
    """A max-push search per direction (arguments of ``search.maxpush.max_impulse``)."""

    directions_deg: list[float]
    tol_kgms: float = 1.0
    grid_kgms: float = 5.0
    start_kgms: float = 10.0
    max_kgms: float = 400.0


PushEntry = CrossPushes | ForceGrid | MaxPush


@dataclass(frozen=True)
class CampaignConfig:
    """A validated campaign; :meth:`to_dict` is the resolved YAML written to the out dir."""

    name: str
    strategies: list[str]
    pushes: list[PushEntry]
    variants: list[str] = field(default_factory=lambda: ["nominal"])
    duration_s: float = 0.2
    push_kind: str = "force"
    settle_s: float = 5.0
    seeds: list[int] = field(default_factory=lambda: [0])
    init_noise_rad: float = 0.0
    logging: str = "none"
    strategy_options: dict[str, dict] = field(default_factory=dict)
    """Per strategy name, its options (from an entry ``{name: ppo, policy: PATH}``)."""

    def to_dict(self) -> dict:
        out = asdict(self)
        out.pop("strategy_options")
        out["strategies"] = [{"name": n, **self.strategy_options[n]} if n in self.strategy_options
                             else n for n in self.strategies]
        out["pushes"] = [{_ENTRY_KEY[type(e)]: asdict(e)} if not isinstance(e, CrossPushes)
                         else asdict(e) for e in self.pushes]
        return out


_ENTRY_KEY = {ForceGrid: "force_grid", MaxPush: "maxpush"}


def _entry(key: str, value: Any) -> PushEntry:
    if isinstance(value, dict) and "force_grid" in value:
        mapping(key, value, ["force_grid"], [])
        raw = mapping(f"{key}.force_grid", value["force_grid"], ["fx_n", "fy_n"], ["fx_n", "fy_n"])
        grid = ForceGrid(parse_axis(f"{key}.force_grid.fx_n", raw["fx_n"]),
                         parse_axis(f"{key}.force_grid.fy_n", raw["fy_n"]))
        n = len(grid.fx_n.values()) * len(grid.fy_n.values())
        if n > _GRID_MAX_POINTS:
            raise fail(f"{key}.force_grid", f"{n} points is more than {_GRID_MAX_POINTS}")
        return grid
    if isinstance(value, dict) and "maxpush" in value:
        mapping(key, value, ["maxpush"], [])
        known = [f.name for f in fields(MaxPush)]
        raw = mapping(f"{key}.maxpush", value["maxpush"], known, ["directions_deg"])
        k = f"{key}.maxpush"
        search = MaxPush(
            numbers(f"{k}.directions_deg", raw["directions_deg"]),
            **{name: number(f"{k}.{name}", raw[name], 0.0, strictly=True)
               for name in known[1:] if name in raw})
        if search.start_kgms > search.max_kgms:
            raise fail(f"{k}.start_kgms", f"must be <= max_kgms ({search.max_kgms:g}), "
                                           f"got {search.start_kgms:g}")
        return search
    raw = mapping(key, value, ["directions_deg", "impulses_kgms"],
                   ["directions_deg", "impulses_kgms"])
    return CrossPushes(numbers(f"{key}.directions_deg", raw["directions_deg"]),
                       numbers(f"{key}.impulses_kgms", raw["impulses_kgms"], 0.0))


def parse_config(raw: Any) -> CampaignConfig:
    """Validate a parsed YAML document; raises :class:`CampaignError` naming key and value."""
    try:
        return _parse_config(raw)
    except CampaignError:
        raise
    except InputError as e:
        raise CampaignError(str(e)) from None


def _parse_config(raw: Any) -> CampaignConfig:
    allowed = [f.name for f in fields(CampaignConfig)]
    raw = mapping("config", raw, allowed, ["name", "strategies", "pushes"])
    if not isinstance(raw["name"], str) or not raw["name"].strip():
        raise fail("name", f"must be a non-empty string, got {raw['name']!r}")
    seeds = nonempty_list("seeds", raw.get("seeds", [0]))
    for i, s in enumerate(seeds):
        if isinstance(s, bool) or not isinstance(s, int) or s < 0:
            raise fail(f"seeds[{i}]", f"must be an integer >= 0, got {s!r}")
    strategies, options = _strategies(raw["strategies"])
    return CampaignConfig(
        name=raw["name"],
        strategies=strategies,
        strategy_options=options,
        pushes=[_entry(f"pushes[{i}]", e) for i, e in enumerate(nonempty_list("pushes", raw["pushes"]))],
        variants=names("variants", raw.get("variants", ["nominal"]), VARIANTS),
        duration_s=number("duration_s", raw.get("duration_s", 0.2), 0.0, strictly=True),
        push_kind=choice("push_kind", raw.get("push_kind", "force"), PUSH_KINDS),
        settle_s=number("settle_s", raw.get("settle_s", 5.0), 0.0, strictly=True),
        seeds=list(seeds),
        init_noise_rad=number("init_noise_rad", raw.get("init_noise_rad", 0.0), 0.0),
        logging=choice("logging", raw.get("logging", "none"), LOGGING_POLICIES),
    )


def _strategies(value: Any) -> tuple[list[str], dict[str, dict]]:
    """Strategy names, and the options of entries ``{name: S, policy: PATH}``; each name
    once (a campaign compares strategies; one per policy: run one campaign per policy)."""
    from pushlab.control.policy import is_entry_point, load_policy
    from pushlab.trials.registry import POLICY_STRATEGIES

    entries = nonempty_list("strategies", value)
    out: list[str] = []
    options: dict[str, dict] = {}
    for i, entry in enumerate(entries):
        key = f"strategies[{i}]"
        if isinstance(entry, dict):
            raw = mapping(key, entry, ["name", "policy"], ["name"])
            name = names(key, [raw["name"]], STRATEGIES)[0]
            if "policy" in raw:
                if name not in POLICY_STRATEGIES:
                    raise fail(f"{key}.policy", f"{name!r} runs no policy (those that do: "
                                                f"{', '.join(POLICY_STRATEGIES)})")
                ref = str(raw["policy"])
                try:
                    load_policy(ref)
                except ValueError as e:
                    raise fail(f"{key}.policy", str(e)) from None
                options[name] = {"policy": ref if is_entry_point(ref) and not Path(ref).exists()
                                 else str(Path(ref).resolve())}
        else:
            name = names(key, [entry], STRATEGIES)[0]
        if name in out:
            raise fail(key, f"{name!r} appears twice")
        out.append(name)
    return out, options


def read_yaml(path: str | Path, what: str = "config") -> Any:
    """A parsed YAML file; :class:`CampaignError` naming ``what`` and the path if it cannot
    be read or parsed."""
    path = Path(path)
    try:
        return yaml.safe_load(path.read_text())
    except OSError as e:
        raise CampaignError(f"cannot read {what} {str(path)!r}: {e.strerror}") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise CampaignError(f"{what} {str(path)!r} is not valid YAML{where}") from None


def load_config(path: str | Path) -> CampaignConfig:
    """Read and validate a campaign YAML file."""
    return parse_config(read_yaml(path))
