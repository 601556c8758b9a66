"""Paper Fig. 3: the max-push points per strategy and the nested hulls H(S_i) and domains
Ω(S_i) = H(S_i) − H(S_i−1) in the force plane."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from pushlab.atomic import save_figure
from pushlab.control.domains import ORDER, Domains, mirrored

COLOURS = {"hip": "tab:green", "single-step": "tab:blue", "double-step": "tab:purple",
           "crossover": "tab:orange"}


def plot_domains(domains: Domains, path: str | Path) -> Path:
    """(a) each strategy's max push per direction (right half searched, left mirrored);
    (b) the hulls, each domain shaded from its hull out to the next lower one."""
    fig = Figure(figsize=(11, 5), layout="constrained")
    ax_points, ax_hulls = fig.subplots(1, 2)
    names = [n for n in reversed(ORDER) if n in domains.points]
    for name in names:
        colour = COLOURS.get(name, "grey")
        pts = np.array([p.force_n for p in mirrored(domains.points[name])])
        searched = np.array([p.force_n for p in domains.points[name]])
        ax_points.scatter(pts[:, 0], pts[:, 1], facecolors="none", edgecolors=colour)
        ax_points.scatter(searched[:, 0], searched[:, 1], color=colour, label=name)
        hull = domains.hull(name, "force")
        ax_hulls.add_patch(Polygon(hull, closed=True, facecolor=colour, alpha=0.35, edgecolor=colour,
                                   label=f"Ω({name})"))
    for ax, title in ((ax_points, "(a) max push per direction (filled: searched, open: mirrored)"),
                      (ax_hulls, "(b) nested hulls H(S_i); each colour is the domain Ω(S_i)")):
        ax.axhline(0, color="k", lw=0.5)
        ax.axvline(0, color="k", lw=0.5)
        ax.set_xlabel("push force f_x [N] (forward +)")
        ax.set_ylabel("f_y [N] (left +)")
        ax.set_aspect("equal")
        ax.autoscale_view()
        ax.legend(loc="upper right", fontsize=8)
        ax.set_title(title, fontsize=9)
    fig.suptitle(f"Strategy domains, {domains.variant}, {domains.duration_s:g} s pushes (paper Fig. 3)")
    path = save_figure(fig, path, dpi=120)
    return path
