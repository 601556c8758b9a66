"""``pushlab envelope``: the max and robust max push in every direction (:mod:`pushlab.campaign.envelope`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from pushlab.cli.app import (
    BadInput,
    app,
    check_names,
    dash,
    emit_json,
    err,
    output_path,
    print_table,
)

FIGURES = Path("docs/figures")
"""Where the sweep's JSON and polar plot go by default (shown in the README)."""


@app.command()
def envelope(
    strategy: Annotated[str, typer.Option(help="Balance strategy (see `pushlab strategies`).")] = "mixed",
    step_deg: Annotated[float, typer.Option(help="Direction spacing [deg]; must divide 180.")] = 10.0,
    variant: Annotated[str, typer.Option(help="Model variant.")] = "nominal",
    grid: Annotated[float, typer.Option(help="Robust-check grid [kg m/s]: every impulse on it "
                                             "below the robust max recovers.")] = 1.0,
    out: Annotated[Path | None, typer.Option(callback=output_path,
                                             help="Campaign folder (default out/envelope-STRATEGY).")] = None,
    figures: Annotated[Path, typer.Option(callback=output_path,
                                          help="Where the JSON and the polar plot go.")] = FIGURES,
    workers: Annotated[int | None, typer.Option(help="Trials at once (default: all cores).")] = None,
    resume: Annotated[bool, typer.Option(help="Continue the sweep journalled in --out.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print the rows as JSON.")] = False,
) -> None:
    """Max and robust max push per direction over the right half-plane (mirrored for the
    left), as a campaign that resumes; a polar plot with the paper's five directions."""
    from pushlab.campaign.envelope import run_envelope, sweep_directions
    from pushlab.cli.outputs import check_output
    from pushlab.search import bounds
    from pushlab.validate import InputError, number

    check_names(strategy, variant)
    number("--grid", grid, 0.0, strictly=True, maximum=bounds.impulse_ceiling_kgms(variant))
    check_output("--out", out or Path(f"out/envelope-{strategy}"), "dir")
    check_output("--figures", figures, "dir")
    try:
        sweep_directions(step_deg)
    except ValueError as e:
        raise BadInput(str(e)) from None
    try:
        result = run_envelope(strategy, step_deg, out or Path(f"out/envelope-{strategy}"), figures,
                              workers=workers, resume=resume, variant=variant, grid_kgms=grid,
                              show_progress=not as_json)
    except InputError as e:
        raise BadInput(str(e)) from None
    if as_json:
        emit_json({"strategy": strategy, "json": str(result.json_path), "plot": str(result.plot_path),
                   "rows": result.rows})
        return
    table = Table("direction [deg]", "max ΔP [kg m/s]", "robust ΔP [kg m/s]", "robust ΔP/M [m/s]",
                  "robust / neighbours", title=f"push envelope of {strategy} on {variant}")
    for r in result.rows:
        table.add_row(f"{r['direction_deg']:g}", f"{r['max_impulse_kgms']:.1f}",
                      f"{r['robust_max_impulse_kgms']:.1f}", f"{r['robust_max_impulse_per_mass_mps']:.3f}",
                      dash(r["neighbour_ratio"], "{:.2f}"))
    print_table(table)
    err.print(f"wrote {result.json_path} and {result.plot_path}")
