"""Table I (paper VI): max pushes forward, sideways and backward, beside the paper's rows.

The paper's numbers are quoted from its Table I and text ("for forward pushes with our
controller the maximum CoM velocity is 1.06 m/s; for pushes sideways, 1.01 m/s; for
backward pushes, 0.75 m/s"). This model's rows are measured: the max-push search of the
configured strategy, the CoM velocity at push end of that push, and its fraction of the
LIPM capturability bound with 0, 1, 2 and any number of steps (:mod:`pushlab.search.limits`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from pushlab.model.params import VARIANTS
from pushlab.search import bounds
from pushlab.search.limits import lipm_bound
from pushlab.search.maxpush import maxpush
from pushlab.search.steps import read_mapping
from pushlab.validate import angle, choice, fail, number

PAPER_ROWS: tuple[tuple[str, str, dict[str, float]], ...] = (
    ("[11]", "omnidirectional in-place only", {"forward": 20, "sideways": 30, "backward": 16.25}),
    ("[16]", "omnidirectional in-place only", {"forward": 50, "sideways": 20, "backward": 30}),
    ("[15]", "single direction in-place only", {"forward": 30}),
    ("Yin & van de Panne", "omnidirectional multiple strategies",
     {"forward": 90, "sideways": 90, "backward": 60}),
)
"""ΔP [kg m/s] of Table I (ref. [7], 0.2, is flagged by the paper itself as doubtful)."""
PAPER_VELOCITY_MPS = {"forward": 1.06, "sideways": 1.01, "backward": 0.75}
"""The paper's max CoM velocities ΔP/M (VI)."""
BOUND_STEPS: tuple[int | None, ...] = (0, 1, 2, None)
_KEYS = {"strategy", "variant", "directions_deg", "tol_kgms", "grid_kgms"}


@dataclass(frozen=True)
class Table1Config:
    strategy: str
    variant: str
    directions_deg: dict[str, float]
    tol_kgms: float
    grid_kgms: float


def load_table1_config(path: str | Path) -> Table1Config:
    """Read ``configs/table1.yaml``; errors name the bad key or value."""
    raw = read_mapping(path, _KEYS)
    variant = choice("variant", raw.get("variant", "nominal"), tuple(VARIANTS))
    strategy = raw.get("strategy", "mixed")
    if not isinstance(strategy, str):
        raise fail("strategy", f"must be a strategy name, got {strategy!r}")
    named = raw.get("directions_deg")
    if not isinstance(named, dict) or not named:
        raise fail("directions_deg", f"must map names to directions [deg], got {named!r}")
    dirs = {str(k): angle(f"directions_deg.{k}", v) for k, v in named.items()}
    ceiling = bounds.impulse_ceiling_kgms(variant)
    tol, grid = (number(key, raw.get(key, default), 0.0, strictly=True, maximum=ceiling)
                 for key, default in (("tol_kgms", 1.0), ("grid_kgms", 5.0)))
    return Table1Config(strategy, variant, dirs, tol, grid)


def step_label(steps: int | None) -> str:
    return "N" if steps is None else str(steps)


def run_table1(config: Table1Config, workers: int | None = None, progress=None,
               options: dict | None = None) -> list[dict]:
    """One row per named direction: the measured max push and its bound fractions;
    ``options`` are the strategy's (e.g. a policy)."""
    names = list(config.directions_deg)
    found = maxpush(config.strategy, [config.directions_deg[n] for n in names], variant=config.variant,
                    workers=workers, tol_kgms=config.tol_kgms, grid_kgms=config.grid_kgms, progress=progress,
                    options=options)
    rows = []
    for name, r in zip(names, found, strict=True):
        bounds = {step_label(s): lipm_bound(r["direction_deg"], variant=config.variant,
                                            steps=s)["max_impulse_kgms"] for s in BOUND_STEPS}
        rows.append({
            "direction": name, "direction_deg": r["direction_deg"], "strategy": config.strategy,
            "max_impulse_kgms": r["max_impulse_kgms"],
            "max_impulse_per_mass_mps": r["max_impulse_per_mass_mps"],
            "robust_max_impulse_kgms": r["robust_max_impulse_kgms"],
            "com_vel_at_push_end_mps": r["com_vel_at_push_end_mps"],
            "lipm_bound_kgms": bounds,
            "fraction_of_bound": {k: r["max_impulse_kgms"] / b for k, b in bounds.items()},
            "paper_max_impulse_kgms": PAPER_ROWS[-1][2].get(name),
            "paper_max_impulse_per_mass_mps": PAPER_VELOCITY_MPS.get(name),
        })
    return rows
