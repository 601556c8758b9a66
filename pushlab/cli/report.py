"""``pushlab report``: the docs' generated tables (:mod:`pushlab.docs_tables`)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

import pushlab
from pushlab.cli.app import BadInput, app, err

report_app = typer.Typer(no_args_is_help=True, rich_markup_mode="markdown",
                         help="Reports made from the shipped artefacts and the committed measurements.")
app.add_typer(report_app, name="report")
REPO_ROOT = Path(pushlab.__file__).resolve().parent.parent
"""The checkout the package runs from: README.md, docs/, policies/ and configs/ live here."""


@report_app.command("docs")
def docs(
    check: Annotated[bool, typer.Option("--check", help="List stale blocks and measurements; exit 1 "
                                                         "if any, write nothing.")] = False,
    root: Annotated[Path, typer.Option(help="Repository root.")] = REPO_ROOT,
) -> None:
    """Write the generated tables and numbers of README.md and docs/*.md from their sources."""
    from pushlab.docs_tables import check as find_stale
    from pushlab.docs_tables import render_pages

    if not (root / "README.md").is_file():
        raise BadInput(f"--root: no README.md in {str(root)!r}")
    if check:
        stale = find_stale(root)
        for line in stale:
            err.print(line, markup=False, highlight=False, soft_wrap=True)
        if stale:
            raise SystemExit(1)  # typer.Exit(1) returns 0 under main()'s standalone_mode=False
        err.print("docs: every generated block and measurement is current")
        return
    changed = render_pages(root, write=True)
    for s in changed:
        err.print(str(s) if s.failed else f"updated {s.page}:{s.line} {s.kind} {s.name}",
                  markup=False, highlight=False, soft_wrap=True)
    if any(s.failed for s in changed):
        raise SystemExit(1)


@report_app.command("measure")
def measure(
    names: Annotated[list[str], typer.Argument(help="Measurements to run (docs/results/NAME.json).")],
    root: Annotated[Path, typer.Option(help="Repository root.")] = REPO_ROOT,
) -> None:
    """Re-run measurements and write their output under docs/results/, with the command,
    the date, the commit and the digests of the artefacts they depend on."""
    from pushlab.docs_tables.sources import MEASUREMENTS, run_measurement, write_result

    for name in names:
        if name not in MEASUREMENTS:
            raise BadInput(f"unknown measurement {name!r} (known: {', '.join(MEASUREMENTS)})")
    for name in names:
        err.print(f"{name}: {MEASUREMENTS[name].command()}")
        err.print(f"wrote {write_result(root, name, run_measurement(name, root))}")
