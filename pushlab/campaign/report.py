"""The campaign report: per strategy and direction, the largest recovered impulse, ΔP / M
and the success rate over the campaign's pushes, from the rows of ``trials.parquet``."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from pushlab.atomic import write_text
from pushlab.campaign.config import CampaignConfig, ForceGrid


def force_grid_mask(df: pd.DataFrame, config: CampaignConfig) -> pd.Series:
    """Which rows come from a ``force_grid`` entry."""
    grids = [i for i, e in enumerate(config.pushes) if isinstance(e, ForceGrid)]
    return df["entry"].isin(grids)


def _none_if_nan(x: float) -> float | None:
    return None if x is None or (isinstance(x, float) and math.isnan(x)) else float(x)


def summarise(df: pd.DataFrame, config: CampaignConfig) -> list[dict]:
    """One row per variant, strategy and direction (force-grid trials: one row per variant
    and strategy, ``direction_deg`` None): trials, recovered, success rate, the largest
    recovered impulse and its ΔP / M, the smallest failed impulse, errors."""
    df = df.assign(_grid=force_grid_mask(df, config))
    rows = []
    for (variant, strategy, grid), part in df.groupby(["model_variant", "strategy", "_grid"],
                                                      sort=False):
        groups = [(None, part)] if grid else list(part.groupby("direction_deg", sort=False))
        for direction, g in groups:
            ok = g[g["recovered"]]
            failed = g[~g["recovered"] & (g["failure_reason"] != "error")]
            best = _none_if_nan(ok["impulse_kgms"].max()) if len(ok) else None
            mass = _none_if_nan(g["total_mass_kg"].max())
            rows.append({
                "variant": variant, "strategy": strategy,
                "direction_deg": None if direction is None else float(direction),
                "trials": len(g), "recovered": len(ok),
                "success_rate": round(len(ok) / len(g), 4),
                "max_recovered_kgms": best,
                "max_recovered_per_mass_mps": (None if best is None or mass is None
                                               else round(best / mass, 4)),
                "min_failed_kgms": _none_if_nan(failed["impulse_kgms"].min()) if len(failed)
                else None,
                "errors": int((g["failure_reason"] == "error").sum()),
            })
    return rows


def _cell(x: object, fmt: str = "{:g}") -> str:
    return "-" if x is None else fmt.format(x)


def direction_label(row: dict) -> str:
    return "force grid" if row["direction_deg"] is None else f"{row['direction_deg']:g}"


def write_report(path: Path, config: CampaignConfig, summary: list[dict], searches: list[dict],
                 plots: list[Path], counts: dict) -> Path:
    """Write ``report.md``: counts, the summary table, the max-push searches, the plots."""
    lines = [f"# Campaign `{config.name}`", "",
             f"{counts['trials']} trials, {counts['recovered']} recovered, {counts['errors']} "
             f"errors; push {config.duration_s:g} s ({config.push_kind}), judged over "
             f"{config.settle_s:g} s; rows in `trials.parquet`.", "",
             "| variant | strategy | direction [deg] | trials | success rate | max recovered ΔP "
             "[kg m/s] | ΔP/M [m/s] | smallest failed ΔP [kg m/s] | errors |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in summary:
        lines.append(f"| {r['variant']} | {r['strategy']} | {direction_label(r)} | {r['trials']} "
                     f"| {r['success_rate']:.0%} | {_cell(r['max_recovered_kgms'])} "
                     f"| {_cell(r['max_recovered_per_mass_mps'], '{:.3f}')} "
                     f"| {_cell(r['min_failed_kgms'])} | {r['errors']} |")
    if searches:
        lines += ["", "## Max-push searches (bisection, then a robust grid check)", "",
                  "| variant | strategy | direction [deg] | seed | max ΔP [kg m/s] | ΔP/M [m/s] "
                  "| robust ΔP [kg m/s] | islands | capped | trials |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for s in searches:
            lines.append(f"| {s['variant']} | {s['strategy']} | {s['direction_deg']:g} | "
                         f"{s['seed']} | {s['max_impulse_kgms']:.2f} | "
                         f"{_cell(s['max_impulse_per_mass_mps'], '{:.3f}')} | "
                         f"{s['robust_max_impulse_kgms']:.2f} | {s['islands_kgms'] or '-'} | "
                         f"{s['capped']} | {s['trials']} |")
    lines += ["", "## Plots", "", *[f"- [`{p.name}`](plots/{p.name})" for p in plots], ""]
    return write_text(path, "\n".join(lines))
