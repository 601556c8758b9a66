"""The ``pushlab`` command line: trials, the model, searches, campaigns, recordings, bench and
learning: thin wrappers that parse, build a spec and call the library.

Exit codes (docs/design.md): 0 for a completed command whatever a trial's outcome, 2 for bad
input (one line naming the bad value, no traceback), 1 for an internal error. Machine
output (``--json``) goes to stdout, everything for people to stderr.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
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
    parse_floats,
    policy_options,
    print_table,
    table_console,
)
from pushlab.cli.outputs import OVERWRITE_HELP, check_output
from pushlab.validate import number

if TYPE_CHECKING:
    from pushlab.sim.push import PushSpec


def _record_table(record: dict) -> Table:
    table = Table(title=f"trial {record['trial_id']}", show_header=False)
    for key, value in record.items():
        if key not in ("touchdowns", "pushes"):
            table.add_row(key, str(value))
    return table


def _later_push(text: str, first: PushSpec, variant: str) -> PushSpec:
    """``--also-push T,DIR,IMPULSE`` as a push of the first's duration and kind, starting
    at T [s] (from the first push's start to MAX_SETTLE_S after it), its direction and
    impulse bounded as --direction's and --impulse's."""
    from pushlab.search import bounds
    from pushlab.sim.push import PushSpec
    from pushlab.validate import angle

    parts = text.split(",")
    try:
        start_s, direction_deg, impulse_kgms = (float(p) for p in parts)
    except ValueError:
        raise BadInput(f"--also-push: expected T,DIR,IMPULSE (three numbers), got {text!r}") from None
    start_s = number("--also-push start", start_s, first.start_s, maximum=first.start_s + bounds.MAX_SETTLE_S)
    direction_deg = angle("--also-push direction", direction_deg)
    impulse_kgms = bounds.impulse("--also-push impulse", impulse_kgms, variant)
    return PushSpec(direction_deg, impulse_kgms / first.duration_s, first.duration_s, start_s, first.kind)


@app.command()
def trial(
    strategy: Annotated[str, typer.Option(help="Balance strategy (see `pushlab strategies`).")] = "stance",
    direction: Annotated[float, typer.Option(
        help="Push direction [deg], CCW from +x (0 = forward); any finite angle, recorded "
             "normalised to (-180, 180].")] = 0.0,
    impulse: Annotated[float | None, typer.Option(
        help="Push impulse ΔP [kg m/s], from 0 to 3x the model's capturability limit "
             "(the largest impulse any number of steps can capture, `pushlab limits --steps N`).")] = None,
    force: Annotated[float | None, typer.Option(
        help="Push force [N] (instead of --impulse); force x duration within --impulse's bound.")] = None,
    duration: Annotated[float, typer.Option(
        help="Push duration [s], from one physics step (the model's timestep) to the judging time "
             "(--settle); a duration that is not whole steps gets its last step's share, so "
             "the trial receives exactly the impulse (record: delivered_impulse_kgms).")] = 0.2,
    settle: Annotated[float, typer.Option(help="Judging time after the push [s], > 0 and <= 60.")] = 5.0,
    kind: Annotated[str, typer.Option(help="Push model: force (chest pulse) or kick (ΔV = ΔP/M).")] = "force",
    variant: Annotated[str, typer.Option(help="Model variant (see `pushlab model --help`).")] = "nominal",
    seed: Annotated[int, typer.Option(min=0, help="Seed of the initial-state perturbation (>= 0).")] = 0,
    noise: Annotated[float, typer.Option(
        help="Std of the initial joint perturbation [rad], from 0 to π.")] = 0.0,
    also_push: Annotated[list[str] | None, typer.Option(
        "--also-push", metavar="T,DIR,IMPULSE",
        help="A later push (repeatable): start [s], direction [deg], impulse [kg m/s]; "
             "same duration and kind as the first.")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the trial record as JSON.")] = False,
    mcap: Annotated[Path | None, typer.Option(callback=output_path,
                                              help="Write the trial to this MCAP file.")] = None,
    rrd: Annotated[Path | None, typer.Option(callback=output_path,
                                             help="Write the trial to this rerun .rrd file.")] = None,
    policy: Annotated[str | None, typer.Option(help=POLICY_HELP)] = None,
    overwrite: Annotated[bool, typer.Option("--overwrite", help=OVERWRITE_HELP)] = False,
) -> None:
    """Run one push trial and print its record."""
    import math

    from pushlab.search import bounds
    from pushlab.sim.push import PushSpec
    from pushlab.trials.run import run_trial
    from pushlab.trials.spec import TrialSpec
    from pushlab.validate import angle, number

    if (impulse is None) == (force is None):
        raise BadInput("give exactly one of --impulse KGMS or --force N")
    check_names(strategy, variant)
    if kind not in ("force", "kick"):
        raise BadInput(f"unknown push kind {kind!r} (known: force, kick)")
    direction = angle("--direction", direction)
    settle_s = bounds.settle("--settle", settle)
    duration_s = bounds.duration("--duration", duration, variant, settle_s)
    noise_rad = number("--noise", noise, 0.0, maximum=math.pi)
    if force is not None:
        force_n = bounds.force("--force", force, variant, duration_s)
    else:
        force_n = bounds.impulse("--impulse", impulse, variant) / duration_s
    if mcap is not None and rrd is not None and mcap.absolute() == rrd.absolute():
        raise BadInput(f"--mcap and --rrd name the same file {str(mcap)!r}")
    for option, path, file_kind in (("--mcap", mcap, "mcap"), ("--rrd", rrd, "rrd")):
        if path is not None:
            check_output(option, path, file_kind, overwrite)
    options = policy_options([strategy], policy).get(strategy, {})
    first = PushSpec(direction, force_n, duration_s, kind=kind)
    later = tuple(_later_push(text, first, variant) for text in also_push or [])
    spec = TrialSpec(strategy, first, variant=variant, seed=seed, settle_s=settle_s,
                     init_noise_rad=noise_rad, options=options, also_push=later)
    with err.status(f"simulating {strategy} push {spec.push.impulse_kgms:g} kg m/s at {direction:g}°"):
        result = run_trial(spec)
    if mcap is not None:
        from pushlab.log.mcap_log import write_mcap
        err.print(f"MCAP written to {write_mcap(mcap, result)}")
    if rrd is not None:
        from pushlab.log.rerun_log import write_rrd
        err.print(f"rerun recording written to {write_rrd(rrd, result)}")
    err.print(_record_table(result.record))
    rec = result.record
    verdict = "recovered" if rec["recovered"] else f"not recovered ({rec['failure_reason']})"
    err.print(f"[bold]{verdict}[/bold]")
    if as_json:
        emit_json(result.record)


@app.command()
def model(
    variant: Annotated[str, typer.Option(help="nominal, limb-mass-95, limb-mass-90, shank-106.")] = "nominal",
    as_json: Annotated[bool, typer.Option("--json", help="Print the model table as JSON.")] = False,
) -> None:
    """Print the model table: mass, height, DoF, joints with ranges and torque limits."""
    from pushlab.model.params import VARIANT_DOCS
    from pushlab.model.summary import model_summary

    check_names(variant=variant)
    s = model_summary(variant)
    if as_json:
        emit_json(s)
        return
    out = table_console(markup=True)
    out.print(f"[bold]{variant}[/bold]: {VARIANT_DOCS[variant]}")
    out.print(f"total mass {s['total_mass_kg']:.2f} kg, height {s['height_m']:.3f} m, "
              f"{s['internal_dof']} internal DoF (nq={s['nq']}, nv={s['nv']}, nu={s['nu']}), "
              f"timestep {s['timestep_s'] * 1e3:g} ms")
    table = Table("joint", "body", "axis", "range [deg]", "τ max [N m]", "kp", "kd",
                  caption="PD gains: kp [N m/rad], kd [N m s/rad]")
    for j in s["joints"]:
        table.add_row(j["name"], j["body"], str(tuple(int(a) for a in j["axis"])),
                      f"{j['range_deg'][0]:g} .. {j['range_deg'][1]:g}", f"{j['torque_limit_nm']:g}",
                      f"{j['kp_nm_per_rad']:g}", f"{j['kd_nms_per_rad']:g}")
    print_table(table)
    masses = Table("body", "mass [kg]")
    for name, mass in s["bodies"].items():
        masses.add_row(name, f"{mass:.3f}")
    print_table(masses)


def _parse_steps(text: str) -> int | None:
    """``--steps``: a count >= 0, or N for any number (None)."""
    if text.strip().upper() == "N":
        return None
    try:
        value = int(text)
    except ValueError:
        raise BadInput(f"--steps must be an integer >= 0 or N, got {text!r}") from None
    if value < 0:
        raise BadInput(f"--steps must be an integer >= 0 or N, got {text!r}")
    return value


@app.command()
def maxpush(
    strategy: Annotated[str, typer.Option(help="Balance strategy.")] = "ankle",
    directions: Annotated[str, typer.Option(help="Push directions [deg], comma-separated.")] = PAPER_DIRS,
    variant: Annotated[str, typer.Option(help="Model variant.")] = "nominal",
    workers: Annotated[int | None, typer.Option(min=1, help="Processes (default: all cores).")] = None,
    tol: Annotated[float, typer.Option(help="Bisection tolerance [kg m/s].")] = 1.0,
    grid: Annotated[float, typer.Option(help="Grid step of the robust check [kg m/s].")] = 5.0,
    above: Annotated[str | None, typer.Option(
        help="Measure above this strategy's robust max per direction (as `domains` does).")] = None,
    policy: Annotated[str | None, typer.Option(help=POLICY_HELP)] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the results as JSON.")] = False,
) -> None:
    """Largest recovered impulse per direction (bisection) and its robust form (grid)."""
    from rich.progress import Progress

    from pushlab.search.maxpush import maxpush as run_maxpush

    dirs = parse_directions(directions)
    check_names(strategy, variant)
    if above is not None:
        check_names(above)
    from pushlab.search import bounds

    ceiling = bounds.impulse_ceiling_kgms(variant)
    number("--tol", tol, 0.0, strictly=True, maximum=ceiling)
    number("--grid", grid, 0.0, strictly=True, maximum=ceiling)
    options = policy_options([strategy], policy).get(strategy)
    with Progress(console=err, transient=True) as bar:
        floors = None
        if above is not None:
            task = bar.add_task(f"maxpush {above}", total=len(dirs))
            floors = [r["robust_max_impulse_kgms"] for r in run_maxpush(
                above, dirs, variant=variant, workers=workers, tol_kgms=tol, grid_kgms=grid,
                progress=lambda _: bar.advance(task))]
        task = bar.add_task(f"maxpush {strategy}", total=len(dirs))
        results = run_maxpush(strategy, dirs, variant=variant, workers=workers, tol_kgms=tol,
                              grid_kgms=grid, progress=lambda _: bar.advance(task),
                              floors_kgms=floors, options=options)
    if as_json:
        emit_json(results)
        return
    table = Table("direction [deg]", "max ΔP [kg m/s]", "ΔP/M [m/s]", "robust ΔP [kg m/s]",
                  "islands [kg m/s]", "trials", "fails above by", title=f"{strategy} on {variant}")
    for r in results:
        table.add_row(f"{r['direction_deg']:g}", f"{r['max_impulse_kgms']:.1f}",
                      f"{r['max_impulse_per_mass_mps']:.3f}", f"{r['robust_max_impulse_kgms']:.1f}",
                      str(r["islands_kgms"] or "-"), str(r["trials"]), str(r["failure_reason_above"]))
    print_table(table)


@app.command()
def limits(
    directions: Annotated[str, typer.Option(help="Push directions [deg], comma-separated.")] = PAPER_DIRS,
    variant: Annotated[str, typer.Option(help="Model variant.")] = "nominal",
    duration: Annotated[float, typer.Option(help="Push duration [s], one physics step to 60 s.")] = 0.2,
    latency: Annotated[float | None, typer.Option(
        help="Reaction latency [s], 0 to 60 (default: duration).")] = None,
    steps: Annotated[str, typer.Option(help="Steps allowed: 0, 1, 2, ... or N (any number).")] = "0",
    as_json: Annotated[bool, typer.Option("--json", help="Print the bounds as JSON.")] = False,
) -> None:
    """LIPM capturability bound on the recoverable impulse with 0, 1, 2 or N steps, per direction."""
    from pushlab.search.limits import limits as run_limits

    dirs = parse_directions(directions)
    check_names(variant=variant)
    from pushlab.search import bounds

    bounds.duration("--duration", duration, variant, bounds.MAX_SETTLE_S)
    if latency is not None:
        number("--latency", latency, 0.0, maximum=bounds.MAX_SETTLE_S)
    n_steps = _parse_steps(steps)
    results = run_limits(dirs, variant=variant, duration_s=duration, latency_s=latency, steps=n_steps)
    if as_json:
        emit_json(results)
        return
    table = Table("direction [deg]", "edge [m]", "ΔP bound [kg m/s]", "ΔP/M [m/s]",
                  "instant ΔP [kg m/s]", title=f"LIPM {steps}-step bound, {variant}")
    for r in results:
        table.add_row(f"{r['direction_deg']:g}", f"{r['edge_distance_m']:.3f}",
                      f"{r['max_impulse_kgms']:.1f}", f"{r['max_impulse_per_mass_mps']:.3f}",
                      f"{r['instant_impulse_kgms']:.1f}")
    print_table(table)
    err.print(results[0]["assumptions"])


@app.command("sagittal-bound")
def sagittal_bound(
    joints: Annotated[str, typer.Option(help="Joint sets, comma-separated: ankle, ankle+hip, "
                                             "ankle+hip+waist, all.")] = "ankle,ankle+hip,all",
    directions: Annotated[str, typer.Option(help="0 (forward) and/or 180 (backward).")] = "0,180",
    reaction: Annotated[str, typer.Option(help="latency (free from the push's end, docs/design.md) or "
                                               "instant (from its start).")] = "latency",
    hip_max_deg: Annotated[str, typer.Option(help="Hip flexion limits to solve for, comma-separated "
                                                  "[deg] (default: the model's range).")] = "",
    variant: Annotated[str, typer.Option(help="Model variant.")] = "nominal",
    nodes: Annotated[int, typer.Option(help="Collocation intervals over the 3 s horizon.")] = 150,
    plot: Annotated[Path | None, typer.Option(callback=output_path,
                                              help="Draw each solve's motion to this PNG.")] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the bounds as JSON.")] = False,
    overwrite: Annotated[bool, typer.Option("--overwrite", help=OVERWRITE_HELP)] = False,
) -> None:
    """Optimal-control bound on the impulse recoverable in place (sagittal plane): what any
    controller of the chosen joints can at best recover."""
    from rich.progress import track

    from pushlab.search.sagittal_bound import (
        JOINT_SETS,
        REACTIONS,
        sagittal_body,
        solve_nested,
        with_hip_limit,
    )

    dirs = parse_directions(directions)
    sets = [j.strip() for j in joints.split(",") if j.strip()]
    check_names(variant=variant)
    if not sets:
        raise BadInput(f"--joints: at least one joint set (known: {', '.join(JOINT_SETS)}), got {joints!r}")
    for name in sets:
        if name not in JOINT_SETS:
            raise BadInput(f"--joints: unknown joint set {name!r} (known: {', '.join(JOINT_SETS)})")
    for d in dirs:
        if d not in (0.0, 180.0):
            raise BadInput(f"--directions: the sagittal bound takes 0 and 180, got {d:g}")
    if reaction not in REACTIONS:
        raise BadInput(f"--reaction: one of {', '.join(REACTIONS)}, got {reaction!r}")
    if nodes < 30 or nodes % 15:
        raise BadInput(f"--nodes: a multiple of 15 from 30 (the 0.2 s push must span whole "
                       f"intervals), got {nodes}")
    if plot is not None:
        check_output("--plot", plot, "png", overwrite)
    caps = parse_floats("--hip-max-deg", hip_max_deg) if hip_max_deg.strip() else [None]
    body = sagittal_body(variant)
    for cap in caps:
        if cap is not None:
            try:
                with_hip_limit(body, cap)
            except ValueError as exc:
                raise BadInput(f"--hip-max-deg: {exc}") from exc
    cases = sorted(((d, n, c) for d in dirs for n in sets for c in caps),
                   key=lambda case: (case[0], len(JOINT_SETS[case[1]]), case[2] or 0.0))
    results = []
    for r in track(solve_nested(cases, variant=variant, nodes=nodes, reaction=reaction), total=len(cases),
                   description="solving", console=err):
        if "error" in r:   # IPOPT found no solution; the other cases still count
            err.print(f"[red]{r['direction_deg']:g}°, {r['joints']}, hip limit {r['hip_flex_max_deg']}: "
                      f"no solution ({r['error']})[/red]")
        else:
            results.append(r)
    if not results:
        raise typer.Exit(1)
    if plot is not None:
        from pushlab.search.sagittal_bound_plot import plot_bounds

        err.print(f"plot: {plot_bounds(results, plot)}")
    summaries = [{k: v for k, v in r.items() if k != "trajectory"} for r in results]
    if as_json:
        emit_json(summaries)
        return
    table = Table("direction [deg]", "joints", "hip limit [deg]", "ΔP bound [kg m/s]", "ΔP/M [m/s]",
                  "peak hip flexion [deg]", title=f"in-place optimal-control bound, {variant}, {reaction}")
    for r in summaries:
        table.add_row(f"{r['direction_deg']:g}", r["joints"], f"{r['hip_flex_max_deg']:.0f}",
                      f"{r['max_impulse_kgms']:.2f}", f"{r['max_impulse_per_mass_mps']:.3f}",
                      f"{r['peak_flexion_deg']['hip']:.0f}")
    print_table(table)


@app.command()
def campaign(
    config: Annotated[Path, typer.Argument(help="Campaign YAML (schema: README \"Campaigns\").")],
    out: Annotated[Path, typer.Option(callback=output_path,
                                      help="Output directory (must be empty unless --resume).")],
    workers: Annotated[int | None, typer.Option(
        help="Trials at once (default: all cores; local: at most four per core).")] = None,
    engine: Annotated[str, typer.Option(help="local (processes) or ray.")] = "local",
    ray_address: Annotated[str | None, typer.Option(help="Ray cluster (default: local Ray).")] = None,
    resume: Annotated[bool, typer.Option(help="Continue the campaign journalled in --out.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print the result as JSON.")] = False,
) -> None:
    """Run a campaign of trials from a YAML config: journal, Parquet, report, plots, logs.

    A fault (a worker killed, a full disk) stops it with one line (exit 1); every finished
    trial is in the journal and `--resume` completes the campaign."""
    from pushlab.campaign.report import direction_label
    from pushlab.campaign.run import CampaignInterruptedError, run_campaign
    from pushlab.validate import InputError

    check_output("--out", out, "dir")
    try:
        result = run_campaign(config, out, workers=workers, engine=engine,
                              ray_address=ray_address, resume=resume)
    except InputError as e:
        raise BadInput(str(e)) from None
    except CampaignInterruptedError as e:
        err.print(f"error: {e}", markup=False, highlight=False, soft_wrap=True)
        raise typer.Exit(1) from None
    if as_json:
        emit_json(result.to_dict())
        return
    table = Table("variant", "strategy", "dir [deg]", "trials", "success", "max ΔP [kg m/s]",
                  "ΔP/M [m/s]", "min fail ΔP [kg m/s]", "errors", title=f"campaign {result.name}",
                  caption="ΔP: largest recovered / smallest failed impulse")
    for r in result.summary:
        table.add_row(r["variant"], r["strategy"], direction_label(r), str(r["trials"]),
                      f"{r['success_rate']:.0%}", dash(r["max_recovered_kgms"], "{:g}"),
                      dash(r["max_recovered_per_mass_mps"], "{:.3f}"),
                      dash(r["min_failed_kgms"], "{:g}"), str(r["errors"]))
    print_table(table)
    err.print(f"{result.trials} trials ({result.reused} from the journal), {result.recovered} "
              f"recovered, {result.errors} errors in {result.elapsed_s:.1f} s; report "
              f"{result.report}, {len(result.plots)} plots, {len(result.logs)} log files")


@app.command()
def strategies() -> None:
    """List the balance strategies: name, what it does and the paper section."""
    from pushlab.trials.registry import DESCRIPTIONS, STRATEGIES

    table = Table("strategy", "what it does", "paper", title="balance strategies")
    for name in STRATEGIES:
        summary, section = DESCRIPTIONS[name]
        table.add_row(name, summary, section)
    print_table(table)


@app.command()
def view(path: Annotated[Path, typer.Argument(help="A .rrd recording.")]) -> None:
    """Open a recording in the rerun viewer."""
    if not path.is_file():
        raise BadInput(f"no such recording: {path}")
    viewer = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    raise typer.Exit(subprocess.call([viewer, str(path)]))


@app.command("recover-mcap")
def recover_mcap(
    src: Annotated[Path, typer.Argument(help="A truncated MCAP file (writer killed).")],
    dst: Annotated[Path, typer.Argument(help="Where to write the recovered file (not SRC).")],
    overwrite: Annotated[bool, typer.Option("--overwrite", help=OVERWRITE_HELP)] = False,
) -> None:
    """Restore an MCAP file whose writer was killed mid-write."""
    from pushlab.atomic import atomic_path
    from pushlab.cli.outputs import starts_with_magic
    from pushlab.log.mcap_log import recover_mcap as recover

    if not src.is_file():
        raise BadInput(f"no such file: {src}")
    check_output("DST", dst, "mcap", overwrite)
    if dst.exists() and dst.samefile(src):
        raise BadInput(f"DST {str(dst)!r} is SRC: recover into another file")
    if not starts_with_magic(src, "mcap"):
        raise BadInput(f"SRC {str(src)!r} is not an MCAP file (no MCAP magic at its start)")
    with atomic_path(dst) as tmp:
        n = recover(src, tmp)
    err.print(f"recovered {n} messages into {dst}")


@app.command()
def bench(
    repeats: Annotated[int, typer.Option(help="Runs of each; the best counts (>= 1).")] = 3,
    strategy: Annotated[str, typer.Option(help="Balance strategy of the controlled trial.")] = "stance",
    impulse: Annotated[float | None, typer.Option(
        help="Push impulse ΔP [kg m/s] (default: the strategy's bench push).")] = None,
    direction: Annotated[float | None, typer.Option(
        help="Push direction [deg], CCW from +x (default: the strategy's bench push).")] = None,
    all_strategies: Annotated[bool, typer.Option(
        "--all", help="Every registered strategy on a push it recovers.")] = False,
    env: Annotated[bool, typer.Option("--env", help="The gymnasium environment instead of a trial.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print the result as JSON.")] = False,
) -> None:
    """Controlled vs raw stepping of the same pushed trial, as a ratio in one run, and where
    the controlled trial's time goes."""
    from rich.progress import Progress

    from pushlab.rl.bench import bench_env
    from pushlab.search import bounds
    from pushlab.trials import bench as B

    if repeats < 1:
        raise BadInput(f"--repeats must be >= 1, got {repeats}")
    check_names(strategy)
    if impulse is not None:
        bounds.impulse("--impulse", impulse, "nominal")
    if direction is not None:
        number("--direction", direction)
    if env:
        with err.status("benchmarking the environment"):
            result: dict | list[dict] = bench_env(repeats)
    elif all_strategies:
        with Progress(console=err, transient=True) as bar:
            task = bar.add_task("strategies", total=len(B.STRATEGIES))
            result = B.bench_all(repeats, progress=lambda _: bar.advance(task))
    else:
        with err.status("benchmarking"):
            result = B.bench(repeats, impulse, strategy, direction)
    if as_json:
        emit_json(result)
    elif env:
        for key, value in result.items():  # type: ignore[union-attr]
            err.print(f"{key}: {value}")
    else:
        wide = err if err.is_terminal else Console(stderr=True, width=130)  # a log or `make bench`
        wide.print(_bench_table(result if isinstance(result, list) else [result]))


def _bench_table(rows: list[dict]) -> Table:
    """``pushlab bench``'s rows for people: steps/s, ratio, breakdown in percent."""
    from pushlab.trials.bench import BREAKDOWN

    table = Table("strategy", r"push \[deg, kg m/s]", "recovered", "raw steps/s", "controlled steps/s",
                  "ratio", *(f"{name} %" for name in BREAKDOWN),
                  caption="breakdown: share of the controlled trial's time (pushlab/trials/bench.py)")
    for r in rows:
        table.add_row(r["strategy"], f"{r['direction_deg']:g}, {r['impulse_kgms']:g}", str(r["recovered"]),
                      f"{r['raw_steps_per_s']:,.0f}", f"{r['controlled_steps_per_s']:,.0f}",
                      f"{r['ratio']:.3f}", *(f"{100 * r['breakdown'][name]:.0f}" for name in BREAKDOWN))
    return table


rl_app = typer.Typer(no_args_is_help=True, rich_markup_mode="markdown",
                     help="The learned baseline: PPO training and evaluation.")
app.add_typer(rl_app, name="rl")


TRAIN_OUT = Path("out/ppo")


@rl_app.command("train")
def rl_train(
    config: Annotated[Path | None, typer.Option(
        help="Training config YAML (schema: pushlab/rl/config.py); with --resume, the run's own.")] = None,
    out: Annotated[Path, typer.Option(callback=output_path,
                                      help="Output directory (new or empty unless --resume).")] = TRAIN_OUT,
    resume: Annotated[bool, typer.Option(help="Continue the run checkpointed in --out.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print the summary as JSON.")] = False,
) -> None:
    """Train the PPO push-recovery policy: logs, checkpoints, best policy, learning curve;
    `--resume` continues an interrupted run from its newest checkpoint."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    from pushlab.rl.config import ConfigError, load_config
    from pushlab.rl.train import NoRunError, latest_checkpoint, train

    check_output("--out", out, "dir")
    if resume:
        try:
            latest_checkpoint(out)
        except NoRunError as e:
            raise BadInput(str(e)) from None
        if config is not None:
            raise BadInput("--config: a resumed run keeps its own config (OUT/config.yaml)")
        config = out / "config.yaml"
    elif config is None:
        raise BadInput("--config is required (or --resume OUT)")
    try:
        cfg = load_config(config)
    except ConfigError as e:
        raise BadInput(str(e)) from None
    if not resume and out.exists() and any(out.iterdir()):
        raise BadInput(f"--out must be a new or empty directory, got {str(out)!r} (or --resume)")

    columns = (TextColumn("{task.description}"), BarColumn(), TextColumn("{task.completed:,}/{task.total:,}"),
               TimeElapsedColumn(), TimeRemainingColumn())
    with Progress(*columns, console=err, transient=True) as bar:
        task = bar.add_task("PPO steps", total=cfg.total_timesteps)
        summary = train(cfg, out, progress=lambda n: bar.update(task, completed=n), resume=resume)
    if as_json:
        emit_json(summary)
        return
    for key, value in summary.items():
        err.print(f"{key}: {value}")


EVAL_IMPULSES = "10,15,20,25,30,35,40"


@rl_app.command("export-onnx")
def rl_export_onnx(
    policy: Annotated[Path, typer.Argument(help="A policy directory (policy.json + policy.safetensors).")],
    out: Annotated[Path, typer.Argument(callback=output_path, help="The .onnx file to write.")],
) -> None:
    """Write a safetensors MLP policy as ONNX (raw observation in, action in [-1, 1] out)."""
    from pushlab.control.mlp_policy import MLPPolicy

    if out.suffix != ".onnx":
        raise BadInput(f"OUT must end in .onnx, got {str(out)!r}")
    for parent in out.parents:
        if parent.exists() and not parent.is_dir():
            raise BadInput(f"OUT: {str(parent)!r} is a file, not a folder (got {str(out)!r})")
    try:
        MLPPolicy.load(policy)
    except ValueError as e:
        raise BadInput(str(e)) from None
    try:
        from pushlab.rl.onnx_export import export_onnx
    except ImportError:
        raise BadInput("export-onnx needs onnx: pip install 'pushlab[onnx]'") from None
    err.print(f"wrote {export_onnx(policy, out)}")


@rl_app.command("eval")
def rl_eval(
    policy: Annotated[Path, typer.Option(help="An exported policy directory (e.g. policies/ppo).")],
    directions: Annotated[str, typer.Option(help="Push directions [deg], comma-separated.")] = PAPER_DIRS,
    impulses: Annotated[str, typer.Option(help="Impulses [kg m/s], comma-separated.")] = EVAL_IMPULSES,
    settle: Annotated[float, typer.Option(help="Judging time after the push [s], > 0 and <= 60.")] = 5.0,
    as_json: Annotated[bool, typer.Option("--json", help="Print the results as JSON.")] = False,
) -> None:
    """Run an exported policy in the environment on every direction x impulse."""
    from rich.progress import Progress

    from pushlab.control.mlp_policy import MLPPolicy
    from pushlab.rl.train import evaluate
    from pushlab.search import bounds

    dirs = parse_directions(directions)
    imps = [bounds.impulse("--impulses", x, "nominal") for x in parse_floats("--impulses", impulses, 0.0)]
    bounds.settle("--settle", settle)
    try:
        MLPPolicy.load(policy)
    except (ValueError, KeyError) as e:
        raise BadInput(str(e)) from None
    with Progress(console=err, transient=True) as bar:
        task = bar.add_task("episodes", total=len(dirs) * len(imps))
        result = evaluate(policy, dirs, imps, settle_s=settle, progress=lambda: bar.advance(task))
    if as_json:
        emit_json(result)
        return
    table = Table("direction [deg]", "episodes", "success", "recovered [kg m/s]", "failed [kg m/s]",
                  "mean return [-]", title=f"policy {policy}")
    for r in result["directions"]:
        table.add_row(f"{r['direction_deg']:g}", str(r["episodes"]), f"{r['success_rate']:.0%}",
                      " ".join(f"{i:g}" for i in r["recovered_kgms"]) or "-",
                      " ".join(f"{i:g}" for i in r["failed_kgms"]) or "-", f"{r['mean_return']:.1f}")
    print_table(table)


@app.command()
def compare(
    strategies: Annotated[str, typer.Option(help="Strategies, comma-separated.")] = (
        "ppo,mixed,ankle,hip,stance"),
    directions: Annotated[str, typer.Option(help="Push directions [deg], comma-separated.")] = PAPER_DIRS,
    pushes: Annotated[int, typer.Option(min=1, help="Size of the fixed push set per direction.")] = 10,
    seed: Annotated[int, typer.Option(help="Seed of the push set.")] = 0,
    low: Annotated[float, typer.Option(help="Smallest push-set impulse [kg m/s].")] = 5.0,
    high: Annotated[float, typer.Option(help="Largest push-set impulse [kg m/s].")] = 45.0,
    variant: Annotated[str, typer.Option(help="Model variant.")] = "nominal",
    workers: Annotated[int | None, typer.Option(min=1, help="Processes (default: all cores).")] = None,
    policy: Annotated[str | None, typer.Option(help=POLICY_HELP)] = None,
    as_json: Annotated[bool, typer.Option("--json", help="Print the rows as JSON.")] = False,
) -> None:
    """Side by side per strategy and direction: max push (search) and success rate on a
    fixed seeded push set."""
    from rich.progress import Progress

    from pushlab.rl.compare import compare as run_compare
    from pushlab.rl.compare import push_set
    from pushlab.trials.registry import make_strategy
    from pushlab.trials.run import stance_pose

    names = [s.strip() for s in strategies.split(",") if s.strip()]
    if not names:
        raise BadInput(f"--strategies must name at least one strategy, got {strategies!r}")
    dirs = parse_directions(directions)
    check_names(variant=variant)
    from pushlab.search import bounds

    bounds.impulse("--low", low, variant)
    bounds.impulse("--high", high, variant)
    number("--high", high, low)
    for name in names:
        check_names(name)
    options = policy_options(names, policy)
    for name in names:
        try:
            make_strategy(name, stance_pose(variant), **options.get(name, {}))
        except ValueError as e:
            raise BadInput(f"strategy {name!r}: {e}") from None
    imps = push_set(pushes, seed, low, high)
    with Progress(console=err, transient=True) as bar:
        task = bar.add_task("compare", total=len(names) * len(dirs) * (1 + len(imps)))
        rows = run_compare(names, dirs, impulses_kgms=imps, variant=variant, workers=workers,
                           progress=lambda: bar.advance(task), options=options)
    if as_json:
        emit_json({"push_set_kgms": imps, "seed": seed, "rows": rows})
        return
    table = Table("strategy", "dir [deg]", "max ΔP [kg m/s]", "ΔP/M [m/s]", "robust ΔP [kg m/s]",
                  "success", "fails above by", title=f"compare on {variant}",
                  caption=f"success: recovered share of {len(imps)} pushes "
                          f"({', '.join(f'{i:g}' for i in imps)} kg m/s, seed {seed})")
    for r in rows:
        table.add_row(r["strategy"], f"{r['direction_deg']:g}", f"{r['max_impulse_kgms']:.2f}",
                      f"{r['max_impulse_per_mass_mps']:.3f}", f"{r['robust_max_impulse_kgms']:.1f}",
                      f"{r['success_rate']:.0%}", str(r["failure_reason_above"]))
    print_table(table)




