"""Expand a campaign config into trials: a fixed list, plus max-push searches whose trials
are known only as the search runs.

Plan order (the row order of ``trials.parquet``): push entries in config order; within a
fixed entry variant, strategy, direction (or fx, fy), impulse, seed; within a max-push entry
one search per variant, strategy, direction and seed, its evaluated impulses ascending. A
trial that two entries share appears once, at its first place.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

from pushlab.campaign.config import CampaignConfig, CrossPushes, ForceGrid, MaxPush
from pushlab.sim.push import PushSpec, polar_force
from pushlab.trials.spec import TrialSpec


@dataclass(frozen=True)
class PlannedTrial:
    """A trial and the index of the push entry it comes from."""

    entry: int
    spec: TrialSpec


@dataclass(frozen=True)
class Search:
    """One max-push search: a direction of a strategy on a variant, with one seed."""

    entry: int
    params: MaxPush
    config: CampaignConfig
    variant: str
    strategy: str
    direction_deg: float
    seed: int

    def spec(self, impulse_kgms: float) -> TrialSpec:
        """The trial that evaluates ``impulse_kgms``."""
        force_n = impulse_kgms / self.config.duration_s
        return trial_spec(self.config, self.variant, self.strategy, self.seed,
                          self.direction_deg, force_n)


@dataclass(frozen=True)
class Plan:
    trials: list[PlannedTrial]
    """The fixed trials in plan order, without duplicates."""
    searches: list[Search]


def trial_spec(config: CampaignConfig, variant: str, strategy: str, seed: int,
               direction_deg: float, force_n: float) -> TrialSpec:
    """The campaign's trial of one push."""
    push = PushSpec(direction_deg, force_n, config.duration_s, kind=config.push_kind)
    later = tuple(PushSpec(p.direction_deg, p.impulse_kgms / config.duration_s, config.duration_s,
                           p.start_s, config.push_kind) for p in config.also_push)
    return TrialSpec(strategy, push, variant=variant, seed=seed, settle_s=config.settle_s,
                     init_noise_rad=config.init_noise_rad,
                     options=config.strategy_options.get(strategy, {}), also_push=later)


def _pushes(entry: CrossPushes | ForceGrid, duration_s: float) -> Iterator[tuple[float, float]]:
    """(direction [deg], force [N]) of a fixed entry."""
    if isinstance(entry, CrossPushes):
        for d in entry.directions_deg:
            for impulse in entry.impulses_kgms:
                yield d, impulse / duration_s
        return
    for fx in entry.fx_n.values():
        for fy in entry.fy_n.values():
            yield polar_force(fx, fy)


def make_plan(config: CampaignConfig) -> Plan:
    """The fixed trials and the searches of a config."""
    trials: list[PlannedTrial] = []
    searches: list[Search] = []
    for i, entry in enumerate(config.pushes):
        for variant in config.variants:
            for strategy in config.strategies:
                if isinstance(entry, MaxPush):
                    searches += [Search(i, entry, config, variant, strategy, d, seed)
                                 for d in entry.directions_deg for seed in config.seeds]
                    continue
                trials += [PlannedTrial(i, trial_spec(config, variant, strategy, seed, d, f))
                           for d, f in _pushes(entry, config.duration_s)
                           for seed in config.seeds]
    return Plan(_unique(trials), searches)


def _unique(trials: list[PlannedTrial]) -> list[PlannedTrial]:
    seen: set[str] = set()
    out = []
    for t in trials:
        if t.spec.trial_id not in seen:
            seen.add(t.spec.trial_id)
            out.append(t)
    return out


def plan_order(plan: Plan, evaluated: list[list[float]]) -> list[PlannedTrial]:
    """Every trial of a finished campaign in plan order; ``evaluated[k]`` holds the impulses
    search ``k`` evaluated."""
    by_entry: dict[int, list[PlannedTrial]] = {}
    for t in plan.trials:
        by_entry.setdefault(t.entry, []).append(t)
    for search, impulses in zip(plan.searches, evaluated, strict=True):
        by_entry.setdefault(search.entry, []).extend(
            PlannedTrial(search.entry, search.spec(x)) for x in sorted(impulses))
    return _unique([t for i in sorted(by_entry) for t in by_entry[i]])
