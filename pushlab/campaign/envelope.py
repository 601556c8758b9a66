"""The omnidirectional envelope: a strategy's max and robust max push in every direction of
the right half-plane at a fixed spacing, mirrored for the left (lateral symmetry, paper V).

It generalises the paper's five sampled directions (Fig. 3a) to a sweep, so that a
strategy whose maxima hold only along the sampled directions shows its holes between them.
Robust means every impulse on a ``grid_kgms`` grid below it recovers (a single max can
sit on a non-monotone island). It runs as an ordinary campaign (journal, Parquet,
report), so a killed sweep resumes.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from pushlab.atomic import save_figure, write_text
from pushlab.campaign.config import CampaignConfig, MaxPush
from pushlab.campaign.run import CampaignResult, run_campaign
from pushlab.search.table1 import PAPER_VELOCITY_MPS

PAPER_DIRECTIONS_DEG = (0.0, -45.0, -90.0, -135.0, 180.0)
"""The paper's five representative directions (Fig. 3a), marked on the plot."""
PAPER_TABLE1_DEG = {"forward": 0.0, "sideways": -90.0, "backward": 180.0}
NEIGHBOUR_FLOOR = 0.85
"""A direction collapses when its robust max is below this share of the linear
interpolation between its two neighbours' robust maxima."""


@dataclass(frozen=True)
class EnvelopeResult:
    strategy: str
    rows: list[dict]
    campaign: CampaignResult
    json_path: Path
    plot_path: Path


def sweep_directions(step_deg: float) -> list[float]:
    """0, −step, …, −180 [deg]: the right half-plane, both ends included."""
    if not (0 < step_deg <= 180) or not math.isclose(180 / step_deg, round(180 / step_deg)):
        raise ValueError(f"--step-deg must divide 180, got {step_deg:g}")
    n = round(180 / step_deg)
    return [0.0] + [-(k * step_deg) for k in range(1, n)] + [180.0]


def envelope_config(strategy: str, step_deg: float, variant: str = "nominal",
                    grid_kgms: float = 1.0, tol_kgms: float = 1.0,
                    max_kgms: float = 300.0) -> CampaignConfig:
    """The campaign of one sweep: a robust max-push search per direction."""
    search = MaxPush(sweep_directions(step_deg), tol_kgms=tol_kgms, grid_kgms=grid_kgms,
                     start_kgms=10.0, max_kgms=max_kgms)
    return CampaignConfig(name=f"envelope-{strategy}", strategies=[strategy], pushes=[search],
                          variants=[variant])


def envelope_rows(searches: list[dict]) -> list[dict]:
    """Per direction (sorted from 0 to −180), the search's maxima [kg m/s and m/s] and how
    the robust max compares with the linear interpolation of its neighbours
    (``neighbour_ratio``, None at the ends)."""
    rows = [{"direction_deg": float(s["direction_deg"]),
             "max_impulse_kgms": s["max_impulse_kgms"],
             "robust_max_impulse_kgms": s["robust_max_impulse_kgms"],
             "max_impulse_per_mass_mps": _per_mass(s, "max_impulse_kgms"),
             "robust_max_impulse_per_mass_mps": _per_mass(s, "robust_max_impulse_kgms"),
             "capped": s["capped"]} for s in searches]
    rows.sort(key=lambda r: -_right_half_deg(r["direction_deg"]))
    for k, row in enumerate(rows):
        row["neighbour_ratio"] = None
        if 0 < k < len(rows) - 1:
            expected = 0.5 * (rows[k - 1]["robust_max_impulse_kgms"]
                              + rows[k + 1]["robust_max_impulse_kgms"])
            if expected > 0:
                row["neighbour_ratio"] = round(row["robust_max_impulse_kgms"] / expected, 4)
    return rows


def _per_mass(search: dict, key: str) -> float:
    """``search[key]`` [kg m/s] divided by the model's mass (from the search's own ΔP/M)."""
    if not search["max_impulse_kgms"]:
        return 0.0
    mass_kg = search["max_impulse_kgms"] / search["max_impulse_per_mass_mps"]
    return round(search[key] / mass_kg, 6)


def _right_half_deg(direction_deg: float) -> float:
    """180 as −180, so the sweep sorts from 0 down to −180."""
    return -180.0 if math.isclose(abs(direction_deg), 180.0) else direction_deg


def plot_envelope(rows: list[dict], strategy: str, path: Path) -> Path:
    """A polar plot of max and robust max ΔP/M [m/s] per direction, mirrored to the left
    half-plane, the paper's five directions marked and its Table I values shown."""
    angles = np.radians([_right_half_deg(r["direction_deg"]) for r in rows])
    full = np.concatenate([angles, -angles[::-1]])
    fig = Figure(figsize=(6.4, 6.4), layout="constrained")
    ax = fig.add_subplot(projection="polar")
    for key, style, label in (("max_impulse_per_mass_mps", "--", "max"),
                              ("robust_max_impulse_per_mass_mps", "-", "robust max")):
        values = np.array([r[key] or 0.0 for r in rows])
        ax.plot(full, np.concatenate([values, values[::-1]]), style, label=f"{strategy}: {label}")
    for d in PAPER_DIRECTIONS_DEG:
        ax.axvline(math.radians(d), color="grey", lw=0.6, alpha=0.6)
    paper = [(math.radians(d), PAPER_VELOCITY_MPS[name]) for name, d in PAPER_TABLE1_DEG.items()]
    ax.scatter([a for a, _ in paper], [v for _, v in paper], marker="*", s=120, c="tab:red",
               zorder=5, label="Yin & van de Panne, Table I")
    ax.set_theta_zero_location("N")
    ticks = range(0, 360, 45)
    ax.set_thetagrids(ticks, labels=[f"{t if t <= 180 else t - 360}°" for t in ticks])
    ax.set_title(f"push envelope ΔP/M [m/s] of {strategy}\n(push direction, forward up, "
                 f"the character's left to the left; grey: the paper's five directions)",
                 fontsize=9)
    ax.legend(loc="lower left", bbox_to_anchor=(-0.1, -0.12), fontsize=8)
    return save_figure(fig, path, dpi=110)


def run_envelope(strategy: str, step_deg: float, out_dir: str | Path, figures_dir: str | Path,
                 workers: int | None = None, resume: bool = False, variant: str = "nominal",
                 grid_kgms: float = 1.0, show_progress: bool = True) -> EnvelopeResult:
    """Sweep the envelope as a campaign in ``out_dir``; write ``envelope_<strategy>.json``
    and ``.png`` into ``figures_dir`` (each atomically)."""
    config = envelope_config(strategy, step_deg, variant, grid_kgms)
    campaign = run_campaign(config, out_dir, workers=workers, resume=resume, show_progress=show_progress)
    rows = envelope_rows(campaign.searches)
    figures = Path(figures_dir)
    json_path = write_text(figures / f"envelope_{strategy}.json", json.dumps(
        {"strategy": strategy, "variant": variant, "step_deg": step_deg, "grid_kgms": grid_kgms,
         "campaign": str(out_dir), "command": f"pushlab envelope --strategy {strategy} "
                                              f"--step-deg {step_deg:g}",
         "rows": rows}, indent=2) + "\n")
    plot_path = plot_envelope(rows, strategy, figures / f"envelope_{strategy}.png")
    return EnvelopeResult(strategy, rows, campaign, json_path, plot_path)
