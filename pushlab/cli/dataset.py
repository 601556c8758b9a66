"""``pushlab dataset build | export | info``: campaigns as LeRobot v3.0 or Minari datasets
(docs/datasets.md)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from pushlab.cli.app import BadInput, app, emit_json, err, output_path, print_table

dataset_app = typer.Typer(no_args_is_help=True, rich_markup_mode="markdown",
                          help="Datasets for learning: campaigns as LeRobot v3.0 or Minari episodes.")
app.add_typer(dataset_app, name="dataset")

_FORMAT_HELP = "lerobot (LeRobotDataset v3.0) or minari (needs pushlab[minari])."
Out = Annotated[Path, typer.Option(callback=output_path, help="Dataset folder (must be new or empty).")]
Format = Annotated[str, typer.Option("--format", help=_FORMAT_HELP)]
Fps = Annotated[int | None, typer.Option(
    help="Frame rate [Hz]; must divide the physics rate (default: the recipe's, else 50).")]
Workers = Annotated[int | None, typer.Option(help="Trials at once (default: all cores).")]
AsJson = Annotated[bool, typer.Option("--json", help="Print the result as JSON.")]


def _run(export: Callable[..., object], as_json: bool, *args: object, **kwargs: object) -> None:
    """Call a dataset export, bad input as one line (exit 2), and report its result."""
    from pushlab.campaign.config import CampaignError
    from pushlab.dataset.build import DatasetResult

    try:
        result = export(*args, **kwargs)
    except CampaignError as e:
        raise BadInput(str(e)) from None
    assert isinstance(result, DatasetResult)
    if as_json:
        emit_json(result.to_dict())
        return
    err.print(f"{result.format} dataset {result.dataset_id} at {result.path}: {result.episodes} "
              f"episodes, {result.frames} frames at {result.fps} Hz")


@dataset_app.command("build")
def build(
    recipe: Annotated[Path, typer.Argument(help="Dataset recipe YAML (datasets/README.md).")],
    out: Out,
    fmt: Format = "lerobot",
    fps: Fps = None,
    resume: Annotated[bool, typer.Option(help="Continue the unfinished build of --out.")] = False,
    workers: Workers = None,
    as_json: AsJson = False,
) -> None:
    """Run a recipe as a campaign and write its episodes as a dataset."""
    from pushlab.dataset.build import build as build_dataset

    _run(build_dataset, as_json, recipe, out, fmt, fps, resume=resume, workers=workers)


@dataset_app.command("export")
def export(
    campaign_dir: Annotated[Path, typer.Argument(help="A finished campaign's folder.")],
    out: Out,
    fmt: Format = "lerobot",
    fps: Fps = None,
    workers: Workers = None,
    as_json: AsJson = False,
) -> None:
    """Export an existing campaign's trials (re-simulated from the journal) as a dataset."""
    from pushlab.dataset.build import export as export_dataset

    _run(export_dataset, as_json, campaign_dir, out, fmt, fps, workers=workers)


@dataset_app.command("info")
def info(
    path: Annotated[Path, typer.Argument(help="A dataset folder written by pushlab.")],
    as_json: AsJson = False,
) -> None:
    """Episodes, frames, success rate and fields (units, shapes) of a dataset."""
    from pushlab.campaign.config import CampaignError
    from pushlab.dataset.build import info as dataset_info

    try:
        summary = dataset_info(path)
    except CampaignError as e:
        raise BadInput(str(e)) from None
    if as_json:
        emit_json({k: summary[k] for k in ("format", "path", "dataset_id", "episodes", "frames", "fps")}
                   | {"recovered": summary["recovered"], "features": summary["features"]})
        return
    rate = summary["recovered"] / summary["episodes"] if summary["episodes"] else 0.0
    err.print(f"{summary['format']} dataset {summary['dataset_id']} at {summary['path']}: "
              f"{summary['episodes']} episodes, {summary['frames']} frames at {summary['fps']} Hz "
              f"(every {summary['decimation']}th physics step), success rate {rate:.1%}, "
              f"environment action: {summary['action_mode']}")
    table = Table("field", "dtype", "shape", "unit", "meaning", title="fields per frame")
    for f in summary["features"]:
        table.add_row(f["name"], f["dtype"], str(f["shape"]), f["unit"], f["description"])
    print_table(table)


@dataset_app.command("bench")
def bench(
    recipe: Annotated[Path, typer.Argument(help="Dataset recipe YAML.")],
    fmt: Format = "lerobot",
    repeats: Annotated[int, typer.Option(min=1, help="Runs of each; the best counts.")] = 1,
    trials: Annotated[int, typer.Option(min=1, help="Trials timed one by one for the frames' share.")] = 5,
    as_json: AsJson = False,
) -> None:
    """The cost of a dataset: its build against the same campaign alone (CPU time, one
    worker), as a ratio in one run."""
    from pushlab.campaign.config import CampaignError
    from pushlab.dataset.cost import export_cost

    try:
        with err.status("benchmarking"):
            result = export_cost(recipe, fmt, repeats, trials)
    except CampaignError as e:
        raise BadInput(str(e)) from None
    if as_json:
        emit_json(result)
    else:
        for key, value in result.items():
            typer.echo(f"{key}: {value}")
