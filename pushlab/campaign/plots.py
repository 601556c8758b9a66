"""A campaign's success maps, one per variant and strategy, drawn from its own rows
(:func:`pushlab.search.success_map.success_map`)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from pushlab.campaign.config import CampaignConfig
from pushlab.campaign.report import force_grid_mask
from pushlab.search.success_map import success_map


def write_plots(plot_dir: Path, df: pd.DataFrame, config: CampaignConfig) -> list[Path]:
    """Success maps ``{variant}_{strategy}_impulse.png`` / ``_force_grid.png``; returns paths."""
    plot_dir.mkdir(parents=True, exist_ok=True)
    df = df.assign(_grid=force_grid_mask(df, config))
    paths = []
    for (variant, strategy, grid), rows in df.groupby(["model_variant", "strategy", "_grid"],
                                                      sort=False):
        kind = "force_grid" if grid else "impulse"
        title = f"{config.name}: {strategy} on {variant}"
        paths.append(success_map(plot_dir / f"{variant}_{strategy}_{kind}.png", rows, grid, title))
    return paths
