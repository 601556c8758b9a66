"""`make demo`: the headline of the project in a few minutes.

A coarse max-push search (paper V, Fig. 3a) of the mixed controller, the learned policy and
the hip strategy in the paper's five directions (``configs/demo.yaml``, run as an ordinary
campaign with its journal, report and success maps), a Table-I-style comparison beside the
paper's numbers (VI), the nested strategy domains (Fig. 3b, from the shipped
``policies/domains.json``) and one recorded stepping recovery (rerun and MCAP).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from pushlab.campaign.run import CampaignResult, run_campaign
from pushlab.control.domains import DEFAULT_DOMAINS, Domains
from pushlab.engine.logs import write_logs
from pushlab.search.domains_plot import plot_domains
from pushlab.search.table1 import PAPER_VELOCITY_MPS
from pushlab.sim.push import PushSpec
from pushlab.trials.run import run_trial
from pushlab.trials.spec import TrialSpec

DEMO_CONFIG = Path(__file__).resolve().parents[2] / "configs" / "demo.yaml"
PAPER_DIRECTIONS_DEG = {0.0: "forward", -90.0: "sideways", 180.0: "backward"}
"""The directions of the paper's Table I; the paper gives no number for ±45° and ±135°."""
RECORDED_PUSH = PushSpec(direction_deg=-90.0, force_n=300.0, duration_s=0.2)
"""The recorded trial: 60 kg m/s to the character's right, which ``mixed`` recovers by
stepping (the double step: the crossing step and its catch)."""


@dataclass(frozen=True)
class DemoResult:
    campaign: CampaignResult
    rows: list[dict]
    """Per direction: the paper's ΔP/M [m/s] where it gives one, and per strategy its max
    and robust max ΔP [kg m/s] and max ΔP/M [m/s]."""
    domains_png: Path
    recording_rrd: Path
    recording_mcap: Path
    recording_record: dict


def comparison_rows(searches: list[dict]) -> list[dict]:
    """The campaign's max-push searches as one row per direction, strategies side by side."""
    rows: dict[float, dict] = {}
    for s in searches:
        d = float(s["direction_deg"])
        row = rows.setdefault(d, {"direction_deg": d, "label": PAPER_DIRECTIONS_DEG.get(d),
                                  "paper_per_mass_mps": PAPER_VELOCITY_MPS.get(
                                      PAPER_DIRECTIONS_DEG.get(d, ""))})
        row[s["strategy"]] = {"max_impulse_kgms": s["max_impulse_kgms"],
                              "robust_max_impulse_kgms": s["robust_max_impulse_kgms"],
                              "max_impulse_per_mass_mps": s["max_impulse_per_mass_mps"]}
    return list(rows.values())


def run_demo(out_dir: str | Path, workers: int | None = None, show_progress: bool = True) -> DemoResult:
    """Run the demo campaign into ``out_dir``, draw the domains and record one trial."""
    out = Path(out_dir)
    campaign = run_campaign(DEMO_CONFIG, out, workers=workers, show_progress=show_progress)
    domains_png = plot_domains(Domains.load(DEFAULT_DOMAINS), out / "plots" / "domains.png")
    result = run_trial(TrialSpec("mixed", RECORDED_PUSH))
    mcap, rrd = write_logs(out / "recording", result)
    return DemoResult(campaign, comparison_rows(campaign.searches), domains_png, rrd, mcap,
                      result.record)
