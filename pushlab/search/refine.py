"""Verification maps and iterative refinement of a step-control table (paper V, Fig. 4).

A round verifies the strategy with its current table on a grid of push force components
inside its domain Ω(S) = H(S) − H(S_prev) (the right half-plane; the left is mirrored),
groups the failures into 8-connected regions of the grid, and searches new step controls
(:func:`pushlab.search.steps.search_push`) for the push at each region's centroid, in a
window of (θs, θl) around what the current surface c(v) gives there. Found samples join
the table (the spline is refitted on load) and the next round verifies again, until no
failure is left in the domain or the round limit is reached. Every round's table, grid
and outcome are written as soon as they exist, so a killed run keeps what it found.

The thin-plate spline is global: a sample added for one push moves c(v) everywhere, also
where the verification grid has no point. So the strategy's max push per direction
(above the lower strategy's, as ``pushlab domains`` measures it) is measured with the
table the refinement started from and with the refined one, and the report says where
it fell (:func:`maxpush_check`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import ndimage
from scipy.spatial import Delaunay

from pushlab.atomic import write_text
from pushlab.control.domains import ORDER, Domains
from pushlab.control.stepping import TABLE_STRATEGIES
from pushlab.control.tables import ControlSample, ControlTable
from pushlab.engine.executor import run_in_order
from pushlab.model.params import VARIANTS
from pushlab.search import bounds
from pushlab.search.domains import push_end_velocity_mps
from pushlab.search.maxpush import maxpush
from pushlab.search.steps import SearchConfigError, has_push, read_mapping, search_push
from pushlab.search.success_map import success_map
from pushlab.sim.push import PushSpec, polar_force
from pushlab.trials.spec import TrialSpec
from pushlab.validate import (
    InputError,
    angles,
    choice,
    fail,
    grid_count,
    integer,
    mapping,
    number,
    parse_axis,
)

_KEYS = {"strategy", "variant", "table", "domains", "duration_s", "fx_n", "fy_n",
         "window_rad", "window_cells", "search_refine_rounds", "rounds", "maxpush_directions_deg"}
PAPER_DIRECTIONS_DEG = (0.0, -45.0, -90.0, -135.0, 180.0)


@dataclass(frozen=True)
class RefineConfig:
    """What to verify and how to refine (``configs/refine_single.yaml`` documents it)."""

    strategy: str
    table: str
    domains: str
    variant: str = "nominal"
    duration_s: float = 0.2
    fx_n: tuple[float, ...] = ()
    fy_n: tuple[float, ...] = ()
    window_rad: tuple[float, float] = (0.3, 0.3)
    """Half-width of the (θs, θl) search window around the current c(v)."""
    window_cells: tuple[int, int] = (5, 5)
    search_refine_rounds: int = 1
    rounds: int = 2
    maxpush_directions_deg: tuple[float, ...] = PAPER_DIRECTIONS_DEG
    """Directions of the max-push check before and after (empty: no check)."""


@dataclass
class RoundResult:
    """One verification round: the grid points of the domain, their outcomes, the failure
    regions' centroids [N] and the samples found there."""

    round: int
    table: str
    points_n: list[tuple[float, float]]
    recovered: list[bool]
    centroids_n: list[tuple[float, float]] = field(default_factory=list)
    added: list[dict] = field(default_factory=list)

    @property
    def failures(self) -> int:
        return self.recovered.count(False)


def _range(raw: object, key: str) -> tuple[float, ...]:
    """``{start, stop, step}`` [N] → the values from start to stop inclusive (the campaign
    config's force-grid axis)."""
    return tuple(parse_axis(key, raw).values())


def _pair(key: str, raw: object) -> list:
    if not (isinstance(raw, list | tuple) and len(raw) == 2):
        raise fail(key, f"expected two values, got {raw!r}")
    return list(raw)


def load_refine_config(path: str | Path) -> RefineConfig:
    """Read and validate a refinement YAML; errors name the key and the value. The push
    duration and the force grid's impulses are within :mod:`pushlab.search.bounds`."""
    try:
        raw = mapping("config", read_mapping(path, _KEYS), sorted(_KEYS),
                      ["strategy", "table", "domains", "fx_n", "fy_n"])
        if raw["strategy"] not in TABLE_STRATEGIES:
            raise fail("strategy", f"{raw['strategy']!r} is not a stepping strategy of the mixed "
                                   f"controller with a control table ({', '.join(TABLE_STRATEGIES)})")
        for key in ("table", "domains"):
            if not isinstance(raw[key], str):
                raise fail(key, f"must be a file path, got {raw[key]!r}")
        variant = choice("variant", raw.get("variant", "nominal"), tuple(VARIANTS))
        duration_s = bounds.duration("duration_s", raw.get("duration_s", 0.2), variant,
                                     TrialSpec.settle_s)
        fx, fy = _range(raw["fx_n"], "fx_n"), _range(raw["fy_n"], "fy_n")
        largest_n = math.hypot(max(map(abs, fx)), max(map(abs, fy)))
        bounds.force("fx_n, fy_n", largest_n, variant, duration_s)
        window = tuple(number(f"window_rad[{i}]", x, 0.0, strictly=True, maximum=math.pi)
                       for i, x in enumerate(_pair("window_rad", raw.get("window_rad", [0.3, 0.3]))))
        cells = tuple(grid_count(f"window_cells[{i}]", x)
                      for i, x in enumerate(_pair("window_cells", raw.get("window_cells", [5, 5]))))
        directions = raw.get("maxpush_directions_deg", list(PAPER_DIRECTIONS_DEG))
        if not isinstance(directions, list):
            raise fail("maxpush_directions_deg", f"must be a list of angles [deg], got {directions!r}")
        return RefineConfig(
            raw["strategy"], raw["table"], raw["domains"], variant, duration_s, fx, fy,
            window, cells,  # type: ignore[arg-type]
            integer("search_refine_rounds", raw.get("search_refine_rounds", 1), 0),
            integer("rounds", raw.get("rounds", 2), 1),
            tuple(angles("maxpush_directions_deg", directions)) if directions else ())
    except SearchConfigError:
        raise
    except InputError as e:
        raise SearchConfigError(str(e)) from None


def domain_mask(domains: Domains, strategy: str, points_n: np.ndarray) -> np.ndarray:
    """Which force points (N, 2) lie in Ω(strategy) = H(strategy) − H(previous in ORDER)."""
    inside = Delaunay(domains.hull(strategy, "force")).find_simplex(points_n) >= 0
    lower = [n for n in ORDER[:ORDER.index(strategy)] if n in domains.points]
    if lower:
        inside &= Delaunay(domains.hull(lower[-1], "force")).find_simplex(points_n) < 0
    return inside


def failure_centroids(fx_n: tuple[float, ...], fy_n: tuple[float, ...], in_domain: np.ndarray,
                      recovered: np.ndarray) -> list[tuple[float, float]]:
    """Centroids [N] of the 8-connected regions of failed grid points in the domain,
    largest region first. ``in_domain`` and ``recovered`` are (len(fx), len(fy)) masks."""
    failed = in_domain & ~recovered
    labels, n = ndimage.label(failed, structure=np.ones((3, 3)))
    gx, gy = np.meshgrid(np.asarray(fx_n), np.asarray(fy_n), indexing="ij")
    regions = [(int((labels == k).sum()), float(gx[labels == k].mean()), float(gy[labels == k].mean()))
               for k in range(1, n + 1)]
    return [(x, y) for _, x, y in sorted(regions, key=lambda r: -r[0])]


def force_push(force_xy_n: tuple[float, float], duration_s: float) -> tuple[float, float]:
    """(direction [deg], impulse [kg m/s]) of a push force."""
    direction, force = polar_force(*force_xy_n)
    return direction, force * duration_s


def _window(centre: float, half: float, count: int) -> tuple[float, ...]:
    return tuple(float(round(x, 6)) for x in np.linspace(centre - half, centre + half, count))


def refine(config: RefineConfig, out_dir: Path, executor: Executor,
           on_trial: Callable[[dict], None] | None = None,
           on_round: Callable[[RoundResult], None] | None = None,
           on_check: Callable[[dict], None] | None = None) -> list[RoundResult]:
    """Verify, refine at the failure centroids and verify again (module docstring).

    Writes ``table_round_K.json`` (the table verified in round K), ``round_K.png`` (its
    verification map, Fig. 4) and ``rounds.json`` after every round, ``table.json``, the
    max-push check's ``maxpush.json`` (``on_check`` gets each direction's result) and
    ``report.md`` at the end; returns the rounds. ``table.json`` is the table of
    :func:`kept_round`, which the max-push check measures against the starting one.
    """
    out_dir.mkdir(parents=True, exist_ok=True)
    domains = Domains.load(config.domains)
    table = ControlTable.load(config.table)
    gx, gy = np.meshgrid(config.fx_n, config.fy_n, indexing="ij")
    grid = np.column_stack([gx.ravel(), gy.ravel()])
    in_domain = domain_mask(domains, config.strategy, grid) & (grid[:, 1] <= 0.0)
    points = grid[in_domain]
    rounds: list[RoundResult] = []
    for k in range(config.rounds + 1):
        path = table.save(out_dir / f"table_round_{k}.json")
        specs = [TrialSpec(config.strategy, PushSpec(*polar_force(*p), config.duration_s),
                           variant=config.variant, options={"table": str(path)}) for p in points]
        records = run_in_order(executor, specs, on_trial)
        if records:
            success_map(out_dir / f"round_{k}.png", pd.DataFrame(records), True,
                        f"{config.strategy} verification, round {k}", Path(config.domains))
        result = RoundResult(k, str(path), [tuple(map(float, p)) for p in points],
                             [bool(r["recovered"]) for r in records])
        rounds.append(result)
        _save_rounds(out_dir, rounds)
        if result.failures:
            ok = np.zeros(len(grid), dtype=bool)
            ok[in_domain] = result.recovered
            shape = (len(config.fx_n), len(config.fy_n))
            result.centroids_n = failure_centroids(config.fx_n, config.fy_n, in_domain.reshape(shape),
                                                   ok.reshape(shape))
            if k < config.rounds:
                table = _add_samples(table, result, config, executor, on_trial)
            _save_rounds(out_dir, rounds)
        if on_round is not None:
            on_round(result)
        if not result.failures or k == config.rounds or not any(a["found"] for a in result.added):
            break
    kept = kept_round(rounds)
    ControlTable.load(kept.table).save(out_dir / "table.json")
    check = []
    if config.maxpush_directions_deg:
        check = maxpush_check(config, domains, Path(rounds[0].table),
                              out_dir / "table.json" if kept.round > 0 else None, executor, on_check)
        write_text(out_dir / "maxpush.json", json.dumps(check, indent=2) + "\n")
    write_text(out_dir / "report.md", report(config, rounds, check))
    return rounds


def kept_round(rounds: list[RoundResult]) -> RoundResult:
    """The round whose table the refinement keeps as ``table.json``: the fewest failures
    on the verification grid, the earliest of equals. A round's samples can fail more
    grid points than they repair (the spline is global), and a table that verifies no
    better than an earlier one has only changed the controls elsewhere."""
    return min(rounds, key=lambda r: (r.failures, r.round))


def maxpush_check(config: RefineConfig, domains: Domains, before_table: Path,
                  after_table: Path | None, executor: Executor,
                  progress: Callable[[dict], None] | None = None) -> list[dict]:
    """Per direction of ``config.maxpush_directions_deg``: the strategy's max push
    (:func:`pushlab.search.maxpush.maxpush`, above the lower strategy's max of
    ``domains`` in that direction, 0 where it has none) with ``before_table`` and with
    ``after_table`` (None: the refinement added nothing, the same numbers)."""
    directions = list(config.maxpush_directions_deg)
    lower = [n for n in ORDER[:ORDER.index(config.strategy)] if n in domains.points]
    points = {p.direction_deg: p.max_impulse_kgms for p in domains.points[lower[-1]]} if lower else {}
    floors = [float(points.get(d, 0.0)) for d in directions]

    def measure(table: Path) -> list[dict]:
        return maxpush(config.strategy, directions, variant=config.variant,
                       duration_s=config.duration_s, options={"table": str(table)},
                       floors_kgms=floors, executor=executor, progress=progress)

    before = measure(before_table)
    after = before if after_table is None else measure(after_table)
    return [{"direction_deg": d, "floor_kgms": f, "before": b, "after": a}
            for d, f, b, a in zip(directions, floors, before, after, strict=True)]


def report(config: RefineConfig, rounds: list[RoundResult], check: list[dict] | None = None) -> str:
    """Markdown: per round the domain points verified, recovered and the samples added;
    then what remains (the last round's failures) and the max-push check, if any."""
    lines = [f"# Refinement of {config.table} ({config.strategy}, {config.variant})", "",
             f"Verification grid: fx {config.fx_n[0]:g}..{config.fx_n[-1]:g} N, fy {config.fy_n[0]:g}.."
             f"{config.fy_n[-1]:g} N, points inside Ω({config.strategy}) of {config.domains}.", "",
             "| round | points | recovered | failure regions | samples searched | found | map |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rounds:
        found = sum(a["found"] for a in r.added)
        lines.append(f"| {r.round} | {len(r.points_n)} | {len(r.points_n) - r.failures} | "
                     f"{len(r.centroids_n)} | {len(r.added)} | {found} | round_{r.round}.png |")
    last, kept = rounds[-1], kept_round(rounds)
    remaining = [p for p, ok in zip(kept.points_n, kept.recovered, strict=True) if not ok]
    lines += ["", "## What remains", "",
              f"table.json is table_round_{kept.round}.json, the table with the fewest failures on "
              "the grid (the earliest of equals).", ""]
    if not kept.points_n:
        lines.append("No grid point lies inside the domain.")
    elif not remaining:
        lines.append(f"Every grid point of the domain recovers with table_round_{kept.round}.json.")
    else:
        why = ("no new sample recovered its centroid push" if last.added and not any(
            a["found"] for a in last.added) else f"round limit {config.rounds}")
        lines.append(f"{len(remaining)} of {len(kept.points_n)} domain points still fail with "
                     f"table_round_{kept.round}.json ({why}):")
        lines += [f"- ({fx:+.0f}, {fy:+.0f}) N" for fx, fy in remaining]
    if check:
        lines += ["", *_check_lines(check, rounds[0].table)]
    return "\n".join(lines) + "\n"


def max_push_cell(result: dict) -> str:
    """A max-push result as "max (robust)" [kg m/s], or "none" when nothing above its
    floor recovered."""
    if result["max_impulse_kgms"] <= 0.0:
        return "none"
    return f"{result['max_impulse_kgms']:.2f} ({result['robust_max_impulse_kgms']:.2f})"


def _check_lines(check: list[dict], before_table: str) -> list[str]:
    """The max-push check as a Markdown table, and the directions where it fell."""
    cell = max_push_cell
    lines = ["## Max push before and after (kg m/s, robust in brackets; maxpush.json)", "",
             f"Measured above the floor, the lower strategy's max, with {Path(before_table).name} "
             "and with table.json.", "",
             "| direction [deg] | floor | before | after |", "| --- | --- | --- | --- |"]
    lines += [f"| {c['direction_deg']:g} | {c['floor_kgms']:.2f} | {cell(c['before'])} | {cell(c['after'])} |"
              for c in check]
    fell = [c for c in check if c["after"]["max_impulse_kgms"] < c["before"]["max_impulse_kgms"]
            or c["after"]["robust_max_impulse_kgms"] < c["before"]["robust_max_impulse_kgms"]]
    lines.append("")
    if fell:
        lines.append("Lower after the refinement (the spline is global: a sample added for one "
                     "push moves the controls of others): "
                     + ", ".join(f"{c['direction_deg']:g}° {cell(c['before'])} -> {cell(c['after'])}"
                                 for c in fell) + ".")
    else:
        lines.append("No direction's max push is lower after the refinement.")
    return lines


def _add_samples(table: ControlTable, result: RoundResult, config: RefineConfig, executor: Executor,
                 on_trial: Callable[[dict], None] | None) -> ControlTable:
    """Search controls for each failure centroid's push around the current c(v); the table
    with the samples found (recorded in ``result.added``). A push the table already has a
    sample for is skipped: the spline cannot take two samples at one velocity."""
    samples: list[ControlSample] = list(table.samples)
    for centroid in result.centroids_n:
        direction, impulse = force_push(centroid, config.duration_s)
        entry = {"force_n": list(centroid), "direction_deg": direction, "impulse_kgms": impulse}
        if has_push(samples, direction, impulse):
            result.added.append(entry | {"found": False, "controls_rad": None,
                                         "skipped": "the table already has a sample for this push"})
            continue
        velocity = push_end_velocity_mps(direction, impulse, config.variant, config.duration_s)
        theta_s, theta_l = table.lookup(np.array(velocity))
        sample, _ = search_push(executor, config.strategy, config.variant, direction, impulse,
                                _window(theta_s, config.window_rad[0], config.window_cells[0]),
                                _window(theta_l, config.window_rad[1], config.window_cells[1]),
                                config.search_refine_rounds, on_trial)
        result.added.append(entry | {"found": sample is not None,
                                     "controls_rad": None if sample is None else list(sample.controls_rad)})
        if sample is not None:
            samples.append(sample)
    history = [*table.search.get("refinements", []),
               {"round": result.round, "config": asdict(config), "added": result.added}]
    return replace(table, samples=samples, search=table.search | {"refinements": history})


def _save_rounds(out_dir: Path, rounds: list[RoundResult]) -> None:
    body = [asdict(r) | {"failures": r.failures} for r in rounds]
    write_text(out_dir / "rounds.json", json.dumps(body, indent=2) + "\n")
