"""``pushlab demo``: the project's headline in a few minutes (:mod:`pushlab.campaign.demo`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich import box
from rich.table import Table

from pushlab.cli.app import BadInput, app, dash, emit_json, err, output_path, print_table

DEMO_STRATEGIES = ("mixed", "ppo", "hip")


def comparison_table(rows: list[dict], strategies: tuple[str, ...] = DEMO_STRATEGIES) -> Table:
    """Max push per direction, strategies side by side, beside the paper's ΔP/M (VI)."""
    short = {"forward": "fwd", "sideways": "side", "backward": "back"}
    table = Table(box=box.SIMPLE_HEAD, title="max push per direction (coarse search), beside "
                                              "Yin & van de Panne",
                  caption="ΔP: largest recovered impulse, robust (every 10 kg m/s below it "
                          "recovers) in brackets; paper: Table I and Section VI")
    table.add_column("dir [deg]", no_wrap=True)
    for s in strategies:
        table.add_column(f"{s}\nΔP [kg m/s]", justify="right", no_wrap=True)
    table.add_column(f"{strategies[0]}\nΔP/M [m/s]", justify="right", no_wrap=True)
    table.add_column("paper\nΔP/M [m/s]", justify="right", no_wrap=True)
    for r in rows:
        label = f"{r['direction_deg']:g}" + (f" {short[r['label']]}" if r["label"] else "")
        cells = [f"{r[s]['max_impulse_kgms']:.1f} ({r[s]['robust_max_impulse_kgms']:g})" if s in r
                 else "-" for s in strategies]
        first = r.get(strategies[0])
        speed = dash(first["max_impulse_per_mass_mps"], "{:.2f}") if first else "-"
        table.add_row(label, *cells, speed, dash(r["paper_per_mass_mps"], "{:.2f}"))
    return table


@app.command()
def demo(
    out: Annotated[Path, typer.Option(callback=output_path, help="Output directory (new or empty).")]
        = Path("out/demo"),
    workers: Annotated[int | None, typer.Option(help="Trials at once (default: all cores).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the result as JSON.")] = False,
) -> None:
    """The headline: mixed, ppo and hip in the paper's five directions beside Table I,
    success maps, the domains figure and one recorded stepping recovery."""
    from pushlab.campaign.demo import run_demo
    from pushlab.cli.outputs import check_output
    from pushlab.validate import InputError

    check_output("--out", out, "dir")
    try:
        result = run_demo(out, workers=workers, show_progress=not as_json)
    except InputError as e:
        raise BadInput(str(e)) from None
    if as_json:
        emit_json({"rows": result.rows, "campaign": result.campaign.to_dict(),
                   "domains_png": str(result.domains_png), "recording": str(result.recording_rrd),
                   "recording_record": result.recording_record})
        return
    print_table(comparison_table(result.rows))
    rec = result.recording_record
    verdict = "recovered" if rec["recovered"] else f"fell ({rec['failure_reason']})"
    err.print(f"success maps: {', '.join(str(p) for p in result.campaign.plots)}")
    err.print(f"domains (paper Fig. 3): {result.domains_png}")
    err.print(f"recorded: mixed, {rec['impulse_kgms']:g} kg m/s at {rec['direction_deg']:g} deg, "
              f"picked {rec['picked_strategy']}, {rec['steps_taken']} steps, {verdict}")
    err.print(f"open it:  rerun {result.recording_rrd}   (Foxglove: {result.recording_mcap})")
    err.print(f"campaign report: {result.campaign.report}")
