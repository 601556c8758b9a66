"""Offline search for where to step (paper IV-A, V): the step controls per sample push.

For every sample push (direction, impulse) a grid over the swing-hip controls
c = (θs, θl) is simulated with the stepping strategy; the most robust successful cell
(:func:`robust_cell`) is kept, then a finer grid (half the
spacing, same size) centred on it is searched and the pick is repeated ("coarse to
fine"). Each sample stores the CoM velocity at push end, which is what the controller
measures before it acts, so the table's surface c(v) is looked up on the same quantity.
Samples without any recovering cell are reported and left out of the table.

The search is described by a YAML file (``configs/search_steps.yaml``): the strategy, the
model variant, the sample pushes and, per direction, the coarse grid ranges.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from concurrent.futures import Executor
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
from scipy import ndimage

from pushlab.control.tables import ControlSample, ControlTable
from pushlab.engine.executor import run_in_order
from pushlab.model.params import VARIANTS
from pushlab.search import bounds
from pushlab.sim.push import PushSpec
from pushlab.trials.spec import TrialSpec
from pushlab.validate import (
    InputError,
    angle,
    choice,
    fail,
    grid_count,
    integer,
    load_yaml,
    mapping,
    nonempty_list,
    number,
)

PUSH_DURATION_S = 0.2
"""The protocol's push duration (docs/design.md "Push protocol")."""
_SAMPLE_KEYS = {"direction_deg", "impulses_kgms", "theta_s_rad", "theta_l_rad"}
_TOP_KEYS = {"strategy", "variant", "refine_rounds", "samples"}


class SearchConfigError(InputError):
    """A search-steps config names a bad key or value."""


@dataclass(frozen=True)
class SampleGrid:
    """The sample pushes of one direction and the coarse grid over (θs, θl) [rad]."""

    direction_deg: float
    impulses_kgms: tuple[float, ...]
    theta_s_rad: tuple[float, ...]
    theta_l_rad: tuple[float, ...]


@dataclass(frozen=True)
class StepSearchConfig:
    strategy: str
    variant: str
    refine_rounds: int
    samples: tuple[SampleGrid, ...]


def _axis(raw: object, key: str) -> tuple[float, ...]:
    """``[start, stop, count]`` [rad] → ``count`` (2 to 101) evenly spaced values from start
    to stop."""
    if not (isinstance(raw, list) and len(raw) == 3):
        raise SearchConfigError(f"{key}: expected [start, stop, count >= 2], got {raw!r}")
    start, stop = number(f"{key}[0]", raw[0]), number(f"{key}[1]", raw[1])
    return tuple(float(x) for x in np.linspace(start, stop, grid_count(f"{key}[2]", raw[2])))


def read_mapping(path: str | Path, known: set[str]) -> dict:
    """A YAML config's top-level mapping (:func:`pushlab.validate.load_yaml`); raises
    :class:`~pushlab.validate.InputError` naming the first key not in ``known``."""
    return mapping("config", load_yaml(path), sorted(known), [])


def load_config(path: str | Path) -> StepSearchConfig:
    """Read and validate a search-steps YAML; errors name the key and the value. Impulses
    are > 0 and within the variant's bound (:mod:`pushlab.search.bounds`)."""
    try:
        raw = read_mapping(path, _TOP_KEYS)
        strategy = raw.get("strategy", "single-step")
        if not isinstance(strategy, str):
            raise fail("strategy", f"must be a strategy name, got {strategy!r}")
        variant = choice("variant", raw.get("variant", "nominal"), tuple(VARIANTS))
        ceiling = bounds.impulse_ceiling_kgms(variant)
        samples = []
        for k, item in enumerate(nonempty_list("samples", raw.get("samples"))):
            item = mapping(f"samples[{k}]", item, sorted(_SAMPLE_KEYS), sorted(_SAMPLE_KEYS))
            impulses = tuple(number(f"samples[{k}].impulses_kgms[{i}]", x, 0.0, strictly=True,
                                    maximum=ceiling)
                             for i, x in enumerate(nonempty_list(f"samples[{k}].impulses_kgms",
                                                                 item["impulses_kgms"])))
            samples.append(SampleGrid(angle(f"samples[{k}].direction_deg", item["direction_deg"]),
                                      impulses,
                                      _axis(item["theta_s_rad"], f"samples[{k}].theta_s_rad"),
                                      _axis(item["theta_l_rad"], f"samples[{k}].theta_l_rad")))
        rounds = integer("refine_rounds", raw.get("refine_rounds", 1), 0)
    except SearchConfigError:
        raise
    except InputError as e:
        raise SearchConfigError(str(e)) from None
    return StepSearchConfig(strategy, variant, rounds, tuple(samples))


@dataclass(frozen=True)
class CellResult:
    """One searched push: the grid, which cells recovered, and the CoM velocity at push end."""

    direction_deg: float
    impulse_kgms: float
    theta_s_rad: tuple[float, ...]
    theta_l_rad: tuple[float, ...]
    success: np.ndarray
    com_vel_mps: tuple[float, float]


def _specs(strategy: str, variant: str, direction_deg: float, impulse_kgms: float,
           theta_s: Iterable[float], theta_l: Iterable[float]) -> list[TrialSpec]:
    push = PushSpec(direction_deg, impulse_kgms / PUSH_DURATION_S, PUSH_DURATION_S)
    return [TrialSpec(strategy, push, variant=variant,
                      options={"controls": (round(s, 6), round(lat, 6))})
            for s in theta_s for lat in theta_l]


def run_grid(executor: Executor, strategy: str, variant: str, direction_deg: float,
             impulse_kgms: float, theta_s: tuple[float, ...], theta_l: tuple[float, ...],
             on_trial: Callable[[dict], None] | None = None) -> CellResult:
    """Simulate every cell of a (θs, θl) grid for one push."""
    specs = _specs(strategy, variant, direction_deg, impulse_kgms, theta_s, theta_l)
    records = run_in_order(executor, specs, on_trial)
    errors = [r["error"] for r in records if r.get("error")]
    if errors:
        raise RuntimeError(f"a search trial raised: {errors[0]}")
    success = np.array([bool(r["recovered"]) for r in records])
    vel = records[0]["com_vel_at_push_end_mps"]
    return CellResult(direction_deg, impulse_kgms, theta_s, theta_l,
                      success.reshape(len(theta_s), len(theta_l)), (float(vel[0]), float(vel[1])))


def _finer(values: tuple[float, ...], centre: float) -> tuple[float, ...]:
    """As many values at half the spacing, centred on ``centre``."""
    half = (values[1] - values[0]) / 2
    n = len(values)
    return tuple(float(centre + half * (k - (n - 1) / 2)) for k in range(n))


def search_push(executor: Executor, strategy: str, variant: str, direction_deg: float,
                impulse_kgms: float, theta_s: tuple[float, ...], theta_l: tuple[float, ...],
                refine_rounds: int = 1,
                on_trial: Callable[[dict], None] | None = None) -> tuple[ControlSample | None, CellResult]:
    """The most robust controls for one push, coarse to fine; None when no cell recovers.

    Returns the sample and the coarse grid's result (for plots and the report).
    """
    coarse = run_grid(executor, strategy, variant, direction_deg, impulse_kgms, theta_s, theta_l, on_trial)
    result, sample = coarse, None
    for round_ in range(refine_rounds + 1):
        pick = robust_cell(result.success)
        if pick is None:
            break
        (i, j), size = pick
        sample = ControlSample(direction_deg, impulse_kgms, coarse.com_vel_mps,
                               (result.theta_s_rad[i], result.theta_l_rad[j]),
                               float(result.success.mean()), size)
        if round_ == refine_rounds:
            break
        fine_s = _finer(result.theta_s_rad, result.theta_s_rad[i])
        fine_l = _finer(result.theta_l_rad, result.theta_l_rad[j])
        result = run_grid(executor, strategy, variant, direction_deg, impulse_kgms, fine_s, fine_l, on_trial)
    return sample, coarse


def trials_per_push(grid: SampleGrid, refine_rounds: int) -> int:
    """Trials a push takes at most (for progress bars)."""
    return len(grid.theta_s_rad) * len(grid.theta_l_rad) * (refine_rounds + 1)


def search_steps(config: StepSearchConfig, executor: Executor,
                 on_trial: Callable[[dict], None] | None = None,
                 on_push: Callable[[CellResult, ControlSample | None], None] | None = None,
                 base: ControlTable | None = None) -> tuple[ControlTable, list[CellResult]]:
    """Search every sample push of ``config``; the control table of the pushes that have
    a recovering cell, and every push's coarse grid.

    With ``base`` the table is ``base`` extended by the samples found (:func:`table_of`),
    and pushes ``base`` already has are not searched: the spline cannot take two samples
    at one velocity.
    """
    samples: list[ControlSample] = []
    grids: list[CellResult] = []
    for grid, impulse in pushes_to_search(config, base):
        sample, coarse = search_push(executor, config.strategy, config.variant, grid.direction_deg,
                                     impulse, grid.theta_s_rad, grid.theta_l_rad,
                                     config.refine_rounds, on_trial)
        grids.append(coarse)
        if sample is not None:
            samples.append(sample)
        if on_push is not None:
            on_push(coarse, sample)
    return table_of(config, samples, base), grids


def pushes_to_search(config: StepSearchConfig,
                     base: ControlTable | None = None) -> list[tuple[SampleGrid, float]]:
    """The config's sample pushes (grid, impulse [kg m/s]) in order, less those ``base``
    already has."""
    return [(grid, impulse) for grid in config.samples for impulse in grid.impulses_kgms
            if base is None or not has_push(base.samples, grid.direction_deg, impulse)]


def has_push(samples: Iterable[ControlSample], direction_deg: float, impulse_kgms: float) -> bool:
    """One of ``samples`` is for this push."""
    return any(abs(s.direction_deg - direction_deg) < 1e-6 and abs(s.impulse_kgms - impulse_kgms) < 1e-6
               for s in samples)


def table_of(config: StepSearchConfig, samples: list[ControlSample],
             base: ControlTable | None = None) -> ControlTable:
    """The table a search makes: its samples with the config that found them, or ``base``
    with them added and the config appended to ``base.search["extensions"]``."""
    if base is None:
        return ControlTable(config.strategy, config.variant, samples, asdict(config))
    if (base.strategy, base.variant) != (config.strategy, config.variant):
        raise SearchConfigError(f"the table to extend is for {base.strategy} on {base.variant}, "
                                f"the config searches {config.strategy} on {config.variant}")
    history = [*base.search.get("extensions", []),
               {"config": asdict(config), "added": [asdict(s) for s in samples]}]
    return replace(base, samples=[*base.samples, *samples],
                   search=base.search | {"extensions": history})


def robust_cell(success: np.ndarray) -> tuple[tuple[int, int], int] | None:
    """The most robust cell of a success grid, and the size of its region (None if none).

    Largest 4-connected region of successes; within it, the cell farthest from any
    failure or the grid border (Euclidean distance transform), ties going to the cell
    nearest the region's centroid.
    """
    labels, n = ndimage.label(success)
    if n == 0:
        return None
    sizes = ndimage.sum(success, labels, index=range(1, n + 1))
    best = int(np.argmax(sizes)) + 1
    region = labels == best
    depth = np.where(region, ndimage.distance_transform_edt(np.pad(region, 1))[1:-1, 1:-1], -1)
    deepest = np.argwhere(depth == depth.max())
    centroid = np.argwhere(region).mean(axis=0)
    cell = deepest[np.argmin(np.linalg.norm(deepest - centroid, axis=1))]
    return (int(cell[0]), int(cell[1])), int(sizes[best - 1])
