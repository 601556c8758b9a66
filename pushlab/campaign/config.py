"""Campaign configs: a YAML file validated into dataclasses.

Schema (every key but ``name``, ``strategies`` and ``pushes`` has a default)::

    name: demo                      # campaign name (text)
    variants: [nominal]             # model variants (pushlab/model/params.py VARIANTS)
    strategies: [stance, ankle]     # balance strategies (pushlab/trials/registry.py); an
                                    # entry {name: ppo, policy: PATH} gives a learned one
                                    # its policy (directory, .onnx or module:callable)
    pushes:                         # one or more entries, each one of:
      - directions_deg: [0, -90]    #   a cross product of directions [deg] (any finite
                                    #   angle, normalised to (-180, 180]) ...
        impulses_kgms: [5, 10, 15]  #   ... and impulses ΔP >= 0 [kg m/s] (bounds below)
      - force_grid:                 #   a grid of force components [N] (paper Fig. 4): the
          fx_n: {start: -500, stop: 500, step: 50}   # push points at atan2(fy, fx) with
          fy_n: {start: -500, stop: 500, step: 50}   # force hypot(fx, fy); stop inclusive
      - maxpush:                    #   the max-push search (pushlab/search/maxpush.py)
          directions_deg: [0, 180]
          tol_kgms: 1.0             #   bisection tolerance (default 1.0)
          grid_kgms: 5.0            #   grid step of the robust check (default 5.0)
          start_kgms: 10.0          #   first impulse tried (default 10.0)
          max_kgms: 400.0           #   largest impulse tried (default 400.0)
    also_push:                      # later pushes in every trial (default none), e.g.
      - start_s: 1.0                #   during the gait (paper IV-C): start [s] (from the
        direction_deg: 90           #   first push's 0.2 s to 60 s after it), direction
        impulse_kgms: 30            #   [deg], impulse [kg m/s]; duration and kind as below
    duration_s: 0.2                 # push duration [s]; force = impulse / duration;
                                    # from one physics step to settle_s
    push_kind: force                # force (chest pulse) or kick (ΔV = ΔP / M)
    settle_s: 5.0                   # judging time after the push [s], in (0, 60]
    seeds: [0]                      # seeds of the initial-state perturbation (>= 0)
    init_noise_rad: 0.0             # its std [rad], 0 to π (0: seeds only change the id)
    logging: none                   # which trials get MCAP + rrd files in DIR/logs:
                                    # none, failures, boundary, all

Every impulse (a cross entry's, a force grid's largest |force| x duration, a max-push
search's) is at most the impulse ceiling of every variant, 3x the model's capturability
limit (:mod:`pushlab.search.bounds`).

``boundary`` logs a trial whose neighbouring impulse (same variant, strategy, seed and
direction) has the opposite outcome. Errors are :class:`CampaignError` naming the key and
the value, e.g. ``pushes[0].impulses_kgms[1]: must be >= 0, got -5``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

from pushlab.model.params import VARIANTS
from pushlab.search import bounds
from pushlab.sim.push import PushSpec
from pushlab.trials.registry import STRATEGIES
from pushlab.validate import (
    Axis,
    InputError,
    angle,
    angles,
    choice,
    fail,
    integer,
    load_yaml,
    mapping,
    names,
    nonempty_list,
    number,
    parse_axis,
)

LOGGING_POLICIES = ("none", "failures", "boundary", "all")
PUSH_KINDS = ("force", "kick")
_GRID_MAX_POINTS = 100_000
FIRST_PUSH_START_S = PushSpec(0.0, 0.0).start_s
"""A campaign's first push starts here [s]; a later one may not start before."""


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
class LaterPush:
    """A push every trial of the campaign also gets, after its first."""

    start_s: float
    direction_deg: float
    impulse_kgms: float


@dataclass(frozen=True)
class CampaignConfig:
    """A validated campaign; :meth:`to_dict` is the resolved YAML written to the out dir."""

    name: str
    strategies: list[str]
    pushes: list[PushEntry]
    variants: list[str] = field(default_factory=lambda: ["nominal"])
    also_push: list[LaterPush] = field(default_factory=list)
    duration_s: float = 0.2
    push_kind: str = "force"
    settle_s: float = 5.0
    seeds: list[int] = field(default_factory=lambda: [0])
    init_noise_rad: float = 0.0
    logging: str = "none"
    strategy_options: dict[str, dict] = field(default_factory=dict)
    """Per strategy name, its options (from an entry ``{name: ppo, policy: PATH}``)."""

    def to_dict(self) -> dict:
        """The resolved config; ``also_push`` only when there is one, so a campaign from
        before it existed resumes (its saved config is compared key by key)."""
        out = asdict(self)
        out.pop("strategy_options")
        out["strategies"] = [{"name": n, **self.strategy_options[n]} if n in self.strategy_options
                             else n for n in self.strategies]
        if not self.also_push:
            del out["also_push"]
        out["pushes"] = [{_ENTRY_KEY[type(e)]: asdict(e)} if not isinstance(e, CrossPushes)
                         else asdict(e) for e in self.pushes]
        return out


_ENTRY_KEY = {ForceGrid: "force_grid", MaxPush: "maxpush"}


def _impulses(key: str, value: Any, ceiling: float) -> list[float]:
    return [number(f"{key}[{i}]", v, 0.0, maximum=ceiling)
            for i, v in enumerate(nonempty_list(key, value))]


def _entry(key: str, value: Any, ceiling: float, duration_s: float) -> PushEntry:
    """One push entry; impulses at most ``ceiling`` [kg m/s] (force grid: |f| x duration)."""
    if isinstance(value, dict) and "force_grid" in value:
        mapping(key, value, ["force_grid"], [])
        raw = mapping(f"{key}.force_grid", value["force_grid"], ["fx_n", "fy_n"], ["fx_n", "fy_n"])
        grid = ForceGrid(parse_axis(f"{key}.force_grid.fx_n", raw["fx_n"]),
                         parse_axis(f"{key}.force_grid.fy_n", raw["fy_n"]))
        n = len(grid.fx_n.values()) * len(grid.fy_n.values())
        if n > _GRID_MAX_POINTS:
            raise fail(f"{key}.force_grid", f"{n} points is more than {_GRID_MAX_POINTS}")
        largest_n = math.hypot(max(abs(grid.fx_n.start), abs(grid.fx_n.stop)),
                               max(abs(grid.fy_n.start), abs(grid.fy_n.stop)))
        if largest_n * duration_s > ceiling:
            raise fail(f"{key}.force_grid", f"its largest force {largest_n:g} N over {duration_s:g} s "
                                            f"is more than {ceiling:.0f} kg m/s (3 x the model's "
                                            f"capturability limit)")
        return grid
    if isinstance(value, dict) and "maxpush" in value:
        mapping(key, value, ["maxpush"], [])
        known = [f.name for f in fields(MaxPush)]
        raw = mapping(f"{key}.maxpush", value["maxpush"], known, ["directions_deg"])
        k = f"{key}.maxpush"
        search = MaxPush(
            angles(f"{k}.directions_deg", raw["directions_deg"]),
            **{name: number(f"{k}.{name}", raw[name], 0.0, strictly=True, maximum=ceiling)
               for name in known[1:] if name in raw})
        if search.max_kgms > ceiling:
            raise fail(f"{k}.max_kgms", f"must be <= {ceiling:.0f} kg m/s (3 x the model's "
                                         f"capturability limit), got its default {search.max_kgms:g}")
        if search.start_kgms > search.max_kgms:
            raise fail(f"{k}.start_kgms", f"must be <= max_kgms ({search.max_kgms:g}), "
                                           f"got {search.start_kgms:g}")
        return search
    raw = mapping(key, value, ["directions_deg", "impulses_kgms"],
                   ["directions_deg", "impulses_kgms"])
    return CrossPushes(angles(f"{key}.directions_deg", raw["directions_deg"]),
                       _impulses(f"{key}.impulses_kgms", raw["impulses_kgms"], ceiling))


def _later(key: str, value: Any, ceiling: float) -> LaterPush:
    """A later push: its start from the first push's to MAX_SETTLE_S after it, any finite
    direction (normalised), its impulse at most ``ceiling`` as the first's."""
    known = [f.name for f in fields(LaterPush)]
    raw = mapping(key, value, known, known)
    return LaterPush(number(f"{key}.start_s", raw["start_s"], FIRST_PUSH_START_S,
                            maximum=FIRST_PUSH_START_S + bounds.MAX_SETTLE_S),
                     angle(f"{key}.direction_deg", raw["direction_deg"]),
                     number(f"{key}.impulse_kgms", raw["impulse_kgms"], 0.0, maximum=ceiling))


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
    seeds = [integer(f"seeds[{i}]", s, 0)
             for i, s in enumerate(nonempty_list("seeds", raw.get("seeds", [0])))]
    strategies, options = _strategies(raw["strategies"])
    variants = names("variants", raw.get("variants", ["nominal"]), VARIANTS)
    settle_s = bounds.settle("settle_s", raw.get("settle_s", 5.0))
    duration_s = max(bounds.duration("duration_s", raw.get("duration_s", 0.2), v, settle_s)
                     for v in variants)
    ceiling = min(bounds.impulse_ceiling_kgms(v) for v in variants)
    return CampaignConfig(
        name=raw["name"],
        strategies=strategies,
        strategy_options=options,
        pushes=[_entry(f"pushes[{i}]", e, ceiling, duration_s)
                for i, e in enumerate(nonempty_list("pushes", raw["pushes"]))],
        variants=variants,
        also_push=[_later(f"also_push[{i}]", e, ceiling) for i, e in enumerate(_list("also_push", raw))],
        duration_s=duration_s,
        push_kind=choice("push_kind", raw.get("push_kind", "force"), PUSH_KINDS),
        settle_s=settle_s,
        seeds=seeds,
        init_noise_rad=number("init_noise_rad", raw.get("init_noise_rad", 0.0), 0.0, maximum=math.pi),
        logging=choice("logging", raw.get("logging", "none"), LOGGING_POLICIES),
    )


def _strategies(value: Any) -> tuple[list[str], dict[str, dict]]:
    """Strategy names, and the options of entries ``{name: S, policy: PATH}``; each name
    once (a campaign compares strategies; one per policy: run one campaign per policy)."""
    from pushlab.control.policy import policy_reference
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
                try:
                    options[name] = {"policy": policy_reference(str(raw["policy"]))}
                except ValueError as e:
                    raise fail(f"{key}.policy", str(e)) from None
        else:
            name = names(key, [entry], STRATEGIES)[0]
        if name in out:
            raise fail(key, f"{name!r} appears twice")
        out.append(name)
    return out, options
def _list(key: str, raw: dict) -> list:
    """An optional list (absent: empty)."""
    value = raw.get(key, [])
    if not isinstance(value, list):
        raise fail(key, f"must be a list, got {value!r}")
    return value


def read_yaml(path: str | Path, what: str = "config") -> Any:
    """A parsed YAML file (:func:`pushlab.validate.load_yaml`: UTF-8, YAML 1.2 floats);
    :class:`CampaignError` naming ``what`` and the path if it cannot be read or parsed."""
    try:
        return load_yaml(path, what)
    except InputError as e:
        raise CampaignError(str(e)) from None


def load_config(path: str | Path) -> CampaignConfig:
    """Read and validate a campaign YAML file."""
    return parse_config(read_yaml(path))
