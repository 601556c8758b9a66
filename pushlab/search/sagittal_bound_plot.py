"""The optimal-control bound's motions: joint flexions, CoP and CoM over time per solve."""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from pushlab.atomic import save_figure
from pushlab.search.sagittal_bound import JOINTS


def plot_bounds(results: list[dict], path: str | Path) -> Path:
    """One column per :func:`pushlab.search.sagittal_bound.in_place_bound` result: its joint
    flexions [deg] above, its CoP and CoM ahead of the ankles [m] below, the push shaded."""
    fig = Figure(figsize=(4.2 * len(results), 6.5), layout="constrained")
    axes = fig.subplots(2, len(results), squeeze=False, sharex=True)
    for col, r in enumerate(results):
        t = r["trajectory"]
        top, bottom = axes[0, col], axes[1, col]
        for joint in JOINTS:
            top.plot(t["time_s"], t["flexion_deg"][joint], label=joint)
        bottom.plot(t["time_s"], t["cop_from_ankle_m"], label="CoP")
        bottom.plot(t["time_s"], t["com_from_ankle_m"], label="CoM")
        for ax in (top, bottom):
            ax.axvspan(0.0, r["duration_s"], color="0.85", zorder=0)
            ax.grid(alpha=0.3)
        top.set_title(f"{r['direction_deg']:g}°, {r['joints']}, {r['reaction']}: "
                      f"{r['max_impulse_kgms']:.2f} kg m/s")
        top.set_ylabel("flexion [deg]")
        bottom.set_ylabel("ahead of the ankles [m]")
        bottom.set_xlabel("time from push start [s]")
    axes[0, 0].legend(loc="best", fontsize="small")
    axes[1, 0].legend(loc="best", fontsize="small")
    fig.suptitle("in-place optimal-control bound: the motion that recovers the largest push")
    path = save_figure(fig, path, dpi=110)
    return path
