"""The commands that reproduce the paper's tables and figures: ``search-steps``,
``refine`` (V, Fig. 4), ``plot-controls`` (IV-A, V, Fig. 2), ``domains`` (Fig. 3), ``table1`` (VI) and
``robustness`` (VI)."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Annotated, TypeVar

import typer
from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn
from rich.table import Table

from pushlab.cli.app import (
    PAPER_DIRS,
    POLICY_HELP,
    BadInput,
    app,
    check_names,
    dash,
    emit_json,
    err,
    output_path,
    parse_directions,
    policy_options,
    print_table,
)
from pushlab.cli.outputs import OVERWRITE_HELP, check_output

T = TypeVar("T")


def _read_config(path: Path, loader: Callable[[Path], T]) -> T:
    """A validated config whose ``strategy`` and ``variant`` exist; bad input otherwise."""
    if not path.exists():
        raise BadInput(f"config {str(path)!r} does not exist")
    try:
        cfg = loader(path)
    except (KeyError, TypeError, ValueError) as e:
        raise BadInput(f"{path}: {e}") from None
    check_names(cfg.strategy, cfg.variant)  # type: ignore[attr-defined]
    return cfg


@app.command("search-steps")
def search_steps(
    config: Annotated[Path, typer.Argument(help="Search YAML (e.g. configs/search_steps.yaml).")],
    out: Annotated[Path, typer.Option(callback=output_path, help="Control table to write (JSON).")],
    workers: Annotated[int | None, typer.Option(min=1, help="Processes (default: all cores).")] = None,
    extend: Annotated[Path | None, typer.Option(
        help="Control table to extend: its samples are kept, the config's pushes it lacks "
             "are searched and added.")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the samples as JSON.")] = False,
    overwrite: Annotated[bool, typer.Option("--overwrite", help=OVERWRITE_HELP)] = False,
) -> None:
    """Find the most robust step controls (θs, θl) per sample push and save the table."""
    from pushlab.control.tables import ControlTable
    from pushlab.engine.executor import make_executor
    from pushlab.search.steps import (
        SearchConfigError,
        load_config,
        pushes_to_search,
        table_of,
        trials_per_push,
    )
    from pushlab.search.steps import search_steps as run_search

    check_output("--out", out, "json", overwrite)
    cfg = _read_config(config, load_config)
    base = None
    if extend is not None:
        try:
            base = ControlTable.load(extend)
            table_of(cfg, [], base)  # refuses a table of another strategy or variant
        except (OSError, ValueError, KeyError) as e:
            message = str(e) if isinstance(e, SearchConfigError) else f"cannot read it: {e}"
            raise BadInput(f"--extend {extend}: {message}") from None
    todo = pushes_to_search(cfg, base)
    if base is not None and not todo:
        base.save(out)
        err.print(f"every push of {config} is in {extend} already: nothing to search; wrote it to {out}")
        return
    total = sum(trials_per_push(g, cfg.refine_rounds) for g, _ in todo)
    rows: list[tuple] = []
    columns = (TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
               TextColumn("{task.fields[found]} pushes with controls"), TimeRemainingColumn())
    with make_executor("local", workers) as pool, Progress(*columns, console=err) as bar:
        task = bar.add_task(f"search-steps {cfg.strategy}", total=total, found=0)

        def on_push(cell, sample) -> None:
            """Keep every finished push: the table so far is saved after each one."""
            rows.append((cell, sample))
            found = [s for _, s in rows if s is not None]
            table_of(cfg, found, base).save(out)
            bar.update(task, found=len(found))

        table, _ = run_search(cfg, pool, on_trial=lambda _: bar.advance(task), on_push=on_push,
                              base=base)
    path = table.save(out)
    if as_json:
        emit_json([s.__dict__ for s in table.samples])
        return
    view = Table("direction [deg]", "ΔP [kg m/s]", "v at push end [m/s]", "θs [rad]", "θl [rad]",
                 "grid success", "region [cells]", title=f"{cfg.strategy} step controls → {path}")
    for cell, sample in rows:
        v = f"({cell.com_vel_mps[0]:+.2f}, {cell.com_vel_mps[1]:+.2f})"
        if sample is None:
            view.add_row(f"{cell.direction_deg:g}", f"{cell.impulse_kgms:g}", v, "-", "-", "0 %", "none")
        else:
            view.add_row(f"{cell.direction_deg:g}", f"{cell.impulse_kgms:g}", v,
                         f"{sample.controls_rad[0]:+.3f}", f"{sample.controls_rad[1]:+.3f}",
                         f"{100 * sample.success_fraction:.0f} %", str(sample.region_cells))
    print_table(view)


@app.command()
def refine(
    config: Annotated[Path, typer.Argument(help="Refinement YAML (e.g. configs/refine_single.yaml).")],
    out: Annotated[Path, typer.Option(callback=output_path,
                                      help="Folder for the rounds' tables, maps and report.")],
    workers: Annotated[int | None, typer.Option(min=1, help="Processes (default: all cores).")] = None,
) -> None:
    """Verify a step-control table over its domain and add samples at the failure
    regions' centroids until the domain recovers or the round limit (paper V, Fig. 4)."""
    from pushlab.engine.executor import make_executor
    from pushlab.search.refine import kept_round, load_refine_config, max_push_cell
    from pushlab.search.refine import refine as run_refine

    check_output("--out", out, "dir")
    cfg = _read_config(config, load_refine_config)
    for key in ("table", "domains"):
        if not Path(getattr(cfg, key)).exists():
            raise BadInput(f"{config}: {key} {getattr(cfg, key)!r} does not exist")
    columns = (TextColumn("{task.description}"), MofNCompleteColumn(), TextColumn("trials"),
               TextColumn("{task.fields[status]}"))
    with make_executor("local", workers) as pool, Progress(*columns, console=err) as bar:
        task = bar.add_task(f"refine {cfg.strategy}", total=None, status="round 0")

        def on_round(r) -> None:
            bar.update(task, status=f"round {r.round}: {len(r.points_n) - r.failures}/"
                                    f"{len(r.points_n)} recovered, {len(r.centroids_n)} regions")

        def on_check(result: dict) -> None:
            bar.update(task, status=f"max-push check: {result['direction_deg']:g}° done")

        rounds = run_refine(cfg, out, pool, on_trial=lambda _: bar.advance(task), on_round=on_round,
                            on_check=on_check)
    view = Table("round", "domain points", "recovered", "failure regions", "samples found",
                 title=f"refinement of {cfg.table}")
    for r in rounds:
        view.add_row(str(r.round), str(len(r.points_n)), str(len(r.points_n) - r.failures),
                     str(len(r.centroids_n)), str(sum(a["found"] for a in r.added)))
    print_table(view)
    check_path = out / "maxpush.json"
    if cfg.maxpush_directions_deg:
        check = Table("direction [deg]", "floor [kg m/s]", "before: max (robust)", "after: max (robust)",
                      title="max push before and after the refinement [kg m/s]")
        for c in json.loads(check_path.read_text()):
            check.add_row(f"{c['direction_deg']:g}", f"{c['floor_kgms']:.2f}",
                          max_push_cell(c["before"]), max_push_cell(c["after"]))
        print_table(check)
    err.print(f"table.json is table_round_{kept_round(rounds).round}.json (the fewest failures)")
    err.print(f"wrote {out / 'report.md'}, {out / 'table.json'}, the round maps"
              + (f" and {check_path}" if cfg.maxpush_directions_deg else ""))


@app.command("plot-controls")
def plot_controls(
    table: Annotated[Path, typer.Argument(help="A control table (policies/single-step.json).")],
    out: Annotated[Path, typer.Option(callback=output_path, help="PNG to write.")] = Path("controls.png"),
    overwrite: Annotated[bool, typer.Option("--overwrite", help=OVERWRITE_HELP)] = False,
) -> None:
    """Draw θs(v) and θl(v) with the sample points (paper Fig. 2)."""
    from pushlab.control.tables import ControlTable
    from pushlab.search.controls_plot import plot_controls as draw

    check_output("--out", out, "png", overwrite)
    try:
        loaded = ControlTable.load(table)
    except (OSError, ValueError, KeyError) as e:
        raise BadInput(f"{table}: not a control table ({e})") from None
    if not loaded.samples:
        raise BadInput(f"{table}: the table has no samples")
    err.print(f"wrote {draw(loaded, out)}")


@app.command()
def domains(
    out: Annotated[Path, typer.Option(callback=output_path,
                                      help="Domains JSON to write.")] = Path("policies/domains.json"),
    plot: Annotated[Path | None, typer.Option(callback=output_path,
                                              help="Fig. 3 PNG (default: next to --out).")] = None,
    strategies: Annotated[str, typer.Option(help="Strategies, lowest capability first.")] = (
        "hip,single-step,double-step,crossover"),
    directions: Annotated[str, typer.Option(help="Push directions [deg] (right half-plane).")] = PAPER_DIRS,
    variant: Annotated[str, typer.Option(help="Model variant.")] = "nominal",
    workers: Annotated[int | None, typer.Option(min=1, help="Processes (default: all cores).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the max-push results as JSON.")] = False,
    overwrite: Annotated[bool, typer.Option("--overwrite", help=OVERWRITE_HELP)] = False,
) -> None:
    """Each strategy's max push per direction, the nested hulls and domains (paper V, Fig. 3)."""
    from pushlab.control.domains import ORDER
    from pushlab.search.domains import build_domains
    from pushlab.search.domains_plot import plot_domains

    names = tuple(s.strip() for s in strategies.split(",") if s.strip())
    for name in names:
        check_names(name)
        if name not in ORDER:
            raise BadInput(f"--strategies: {name!r} is not one of the mixed controller's "
                           f"({', '.join(ORDER)})")
    check_names(variant=variant)
    dirs = tuple(parse_directions(directions))
    check_output("--out", out, "json", overwrite)
    check_output("--plot", plot or out.with_suffix(".png"), "png", overwrite)
    with Progress(console=err, transient=True) as bar:
        task = bar.add_task("domains", total=len(names) * len(dirs))
        found, results = build_domains(names, dirs, variant, workers=workers,
                                       progress=lambda _: bar.advance(task))
    path = found.save(out)
    picture = plot_domains(found, plot or path.with_suffix(".png"))
    err.print(f"wrote {path} and {picture}")
    if as_json:
        emit_json(results)
        return
    view = Table("strategy", "direction [deg]", "robust ΔP [kg m/s]", "ΔP/M [m/s]",
                 "max ΔP (bisection) [kg m/s]", "v at push end [m/s]", title=f"strategy domains, {variant}")
    for r, name in zip(results, [n for n in names for _ in dirs], strict=True):
        point = next(p for p in found.points[name] if p.direction_deg == r["direction_deg"])
        view.add_row(name, f"{r['direction_deg']:g}", f"{r['robust_max_impulse_kgms']:.1f}",
                     f"{r['robust_max_impulse_per_mass_mps']:.3f}", f"{r['max_impulse_kgms']:.1f}",
                     f"({point.com_vel_mps[0]:+.2f}, {point.com_vel_mps[1]:+.2f})")
    print_table(view)


@app.command()
def table1(
    config: Annotated[Path, typer.Option(help="Table I config.")] = Path("configs/table1.yaml"),
    workers: Annotated[int | None, typer.Option(min=1, help="Processes (default: all cores).")] = None,
    strategy: Annotated[str | None, typer.Option(help="Strategy (default: the config's).")] = None,
    policy: Annotated[str | None, typer.Option(help=POLICY_HELP)] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the rows as JSON.")] = False,
) -> None:
    """The paper's Table I beside this model's max pushes forward, sideways and backward."""
    from pushlab.search.table1 import BOUND_STEPS, PAPER_ROWS, load_table1_config, run_table1, step_label

    cfg = _read_config(config, load_table1_config)
    if strategy is not None:
        check_names(strategy)
        cfg = replace(cfg, strategy=strategy)
    options = policy_options([cfg.strategy], policy).get(cfg.strategy)
    with Progress(console=err, transient=True) as bar:
        task = bar.add_task(f"table1 {cfg.strategy}", total=len(cfg.directions_deg))
        rows = run_table1(cfg, workers, progress=lambda _: bar.advance(task), options=options)
    if as_json:
        emit_json(rows)
        return
    names = list(cfg.directions_deg)
    paper = Table("paper", "controller", *[f"{n} ΔP [kg m/s]" for n in names], title="Table I (quoted)")
    for ref, controller, values in PAPER_ROWS:
        paper.add_row(ref, controller, *[f"{values[n]:g}" if n in values else "-" for n in names])
    ours = Table("direction", "ΔP [kg m/s]", "robust ΔP [kg m/s]", "ΔP/M [m/s]", "paper ΔP/M [m/s]",
                 "v at push end [m/s]", *[f"/ bound {step_label(s)}" for s in BOUND_STEPS],
                 title=f"this model: {cfg.strategy} on {cfg.variant}")
    for r in rows:
        v = r["com_vel_at_push_end_mps"] or [float("nan")] * 2
        ours.add_row(r["direction"], f"{r['max_impulse_kgms']:.1f}", f"{r['robust_max_impulse_kgms']:.1f}",
                     f"{r['max_impulse_per_mass_mps']:.3f}",
                     dash(r["paper_max_impulse_per_mass_mps"], "{:.2f}"),
                     f"({v[0]:+.2f}, {v[1]:+.2f})",
                     *[f"{r['fraction_of_bound'][step_label(s)]:.2f}" for s in BOUND_STEPS])
    print_table(paper)
    print_table(ours)


@app.command()
def robustness(
    table: Annotated[Path, typer.Option(help="Control table (unaltered).")] = Path(
        "policies/single-step.json"),
    variants: Annotated[str, typer.Option(help="Model variants.")] = (
        "nominal,limb-mass-95,limb-mass-90,shank-106"),
    workers: Annotated[int | None, typer.Option(min=1, help="Processes (default: all cores).")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the results as JSON.")] = False,
) -> None:
    """Which sample pushes of a control table still recover on changed models (paper VI)."""
    from pushlab.control.tables import ControlTable
    from pushlab.engine.executor import make_executor
    from pushlab.search.robustness import robustness as run_robustness

    names = [v.strip() for v in variants.split(",") if v.strip()]
    for name in names:
        check_names(variant=name)
    if not table.exists():
        raise BadInput(f"--table: {str(table)!r} does not exist")
    total = len(ControlTable.load(table).samples) * len(names)
    with make_executor("local", workers) as pool, Progress(console=err, transient=True) as bar:
        task = bar.add_task("robustness", total=total)
        rows = run_robustness(table, names, pool, on_trial=lambda _: bar.advance(task))
    if as_json:
        emit_json(rows)
        return
    view = Table("direction [deg]", "ΔP [kg m/s]", *names, title=f"robustness of {table} (✓ recovered)")
    for key in dict.fromkeys((r["direction_deg"], r["impulse_kgms"]) for r in rows):
        cells = {r["model_variant"]: r for r in rows if (r["direction_deg"], r["impulse_kgms"]) == key}
        view.add_row(f"{key[0]:g}", f"{key[1]:g}",
                     *["✓" if cells[n]["recovered"] else f"✗ {cells[n]['failure_reason']}" for n in names])
    print_table(view)
    for name in names:
        ok = sum(r["recovered"] for r in rows if r["model_variant"] == name)
        err.print(f"{name}: {ok}/{sum(r['model_variant'] == name for r in rows)} sample pushes recover")
