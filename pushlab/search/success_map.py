"""Success maps (paper Fig. 4): recovered + / not recovered x over a push grid.

Impulse pushes: direction [deg] vs impulse [kg m/s]; force grids: fx vs fy [N], with the
nested domain outlines. Green + recovered, red x not recovered, grey o errored. Each PNG
carries in its text chunks the number of points and a SHA-256 of the plotted trial ids
in row order (:func:`rows_digest`), so a map can be traced back to the rows it shows.
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from pushlab.atomic import save_figure


def rows_digest(trial_ids: list[str]) -> str:
    """SHA-256 of trial ids joined by newlines."""
    return hashlib.sha256("\n".join(trial_ids).encode()).hexdigest()


def success_map(path: Path, rows: pd.DataFrame, grid: bool, title: str,
                domains: Path | None = None) -> Path:
    """Recovered + / not recovered x over the push grid (force plane when ``grid``, with
    the nested domain outlines of ``domains``, default the shipped ones) or over
    direction and impulse; the PNG's metadata carries the trial ids' digest."""
    if grid:
        rad = rows["direction_deg"].map(math.radians)
        x, y = rows["force_n"] * rad.map(math.cos), rows["force_n"] * rad.map(math.sin)
        xlabel, ylabel = "fx [N] (forward +)", "fy [N] (left +)"
    else:
        x, y = rows["direction_deg"], rows["impulse_kgms"]
        xlabel, ylabel = "push direction [deg] (CCW from forward)", "impulse ΔP [kg m/s]"
    error = rows["failure_reason"] == "error"
    ok = rows["recovered"]
    fig = Figure(figsize=(6.4, 4.8), layout="constrained")
    ax = fig.subplots()
    ax.scatter(x[ok], y[ok], marker="+", c="tab:green", s=60, label="recovered")
    ax.scatter(x[~ok & ~error], y[~ok & ~error], marker="x", c="tab:red", s=40,
               label="not recovered")
    if error.any():
        ax.scatter(x[error], y[error], marker="o", c="grey", s=30, label="error")
    if grid:
        _domain_outlines(ax, str(rows["model_variant"].iloc[0]), domains)
        ax.set_aspect("equal")
    ax.set(xlabel=xlabel, ylabel=ylabel, title=title)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize="small")
    save_figure(fig, path, dpi=100, bbox_inches="tight", metadata={  # the legend beside the axes
        "Title": title, "pushlab_points": str(len(rows)),
        "pushlab_recovered": str(int(ok.sum())),
        "pushlab_trial_ids_sha256": rows_digest(list(rows["trial_id"]))})
    return path


def _domain_outlines(ax, variant: str, path: Path | None = None) -> None:
    """Paper Fig. 4: the nested domain hulls H(S_i) of ``path`` (default the shipped
    ``policies/domains.json``, made by ``pushlab domains``), when of this model variant."""
    from pushlab.control.domains import DEFAULT_DOMAINS, Domains
    from pushlab.search.domains_plot import COLOURS

    path = DEFAULT_DOMAINS if path is None else Path(path)
    if not path.exists():
        return
    domains = Domains.load(path)
    if domains.variant != variant:
        return
    for name in domains.points:
        hull = domains.hull(name, "force")
        closed = np.vstack([hull, hull[:1]])
        ax.plot(closed[:, 0], closed[:, 1], color=COLOURS.get(name, "grey"), lw=1.2,
                label=f"H({name}), {path.name}")
