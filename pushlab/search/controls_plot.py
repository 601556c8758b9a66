"""Paper Fig. 2: the step controls θs(v) and θl(v) over the CoM-velocity plane."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from pushlab.atomic import save_figure
from pushlab.control.tables import ControlTable

GRID_POINTS = 60
"""Evaluation points per axis of the drawn surfaces."""


def plot_controls(table: ControlTable, path: str | Path) -> Path:
    """Draw the thin-plate-spline surfaces of θs and θl over the right half-plane of CoM
    velocities (v_y <= 0; the left half is their mirror) with the sample points."""
    v = np.array([s.com_vel_mps for s in table.samples], dtype=float)
    c = np.array([s.controls_rad for s in table.samples], dtype=float)
    pad = 0.1
    vx = np.linspace(v[:, 0].min() - pad, v[:, 0].max() + pad, GRID_POINTS)
    vy = np.linspace(min(v[:, 1].min(), 0.0) - pad, 0.0, GRID_POINTS)
    gx, gy = np.meshgrid(vx, vy)
    surface = table.surface()(np.column_stack([gx.ravel(), gy.ravel()]))
    fig = Figure(figsize=(11, 4.5), layout="constrained")
    axes = fig.subplots(1, 2)
    for k, (ax, label) in enumerate(zip(axes, ("θs (swing hip, sagittal)", "θl (swing hip, lateral)"),
                                        strict=True)):
        z = surface[:, k].reshape(gx.shape)
        filled = ax.contourf(gx, gy, z, levels=20, cmap="coolwarm")
        ax.scatter(v[:, 0], v[:, 1], c=c[:, k], cmap="coolwarm", edgecolors="k", s=45,
                   vmin=float(z.min()), vmax=float(z.max()))
        fig.colorbar(filled, ax=ax, label=f"{label} [rad]")
        ax.set_xlabel("CoM velocity at push end, v_x [m/s]")
        ax.set_ylabel("v_y [m/s]")
        ax.set_title(f"{label}: {len(v)} samples")
        ax.set_aspect("equal")
    fig.suptitle(f"{table.strategy} controls c(v), thin-plate spline (paper Fig. 2)")
    path = save_figure(fig, path, dpi=120)
    return path
