"""Run a campaign end to end: validate, plan, execute with a journal, export, report.

Output directory::

    campaign.yaml     the resolved config (defaults filled in); --resume checks it
    journal.sqlite    the journal (SQLite, WAL): one row per finished trial
    trials.parquet    every trial once, in plan order (pushlab/campaign/plan.py)
    report.md         summary table, max-push searches, plots
    plots/*.png       success maps per variant and strategy
    logs/             MCAP + rrd files chosen by the logging policy

Every file is written atomically (:mod:`pushlab.atomic`); the journal row by row. A campaign
interrupted by a fault (a worker killed, a write error such as a full disk) journals every
trial that had finished and the incident, then raises :class:`CampaignInterruptedError`;
``--resume`` completes it with the rows an uninterrupted run gives.

Fixed trials are submitted a few at a time per worker; each max-push search runs in a
thread of this process whose predicate runs its trials on the same executor (or reads
them from the journal on resume), so searches and fixed trials share the workers.
"""

from __future__ import annotations

import contextlib
import sqlite3
import threading
import time
from collections import deque
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Executor, Future, ThreadPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import asdict, dataclass
from pathlib import Path

import yaml
from rich.console import Console
from rich.progress import (
    BarColumn,
    MofNCompleteColumn,
    Progress,
    ProgressColumn,
    Task,
    TextColumn,
    TimeElapsedColumn,
    TimeRemainingColumn,
)
from rich.text import Text

from pushlab.atomic import remove_leftovers, write_text
from pushlab.campaign.config import CampaignConfig, CampaignError, load_config
from pushlab.campaign.plan import Plan, PlannedTrial, Search, make_plan, plan_order
from pushlab.campaign.plots import write_plots
from pushlab.campaign.report import summarise, write_report
from pushlab.campaign.store import JOURNAL, Store, export_parquet, frame
from pushlab.engine.executor import check_engine, make_executor, run_one
from pushlab.engine.logs import boundary_ids, log_now, log_paths
from pushlab.search.maxpush import SearchResult, max_impulse
from pushlab.trials.run import TrialResult
from pushlab.trials.spec import TrialSpec
from pushlab.validate import InputError, load_yaml

SEARCH_TRIALS_GUESS = 12
"""Trials a max-push search is assumed to take until it has finished (progress total)."""
IN_FLIGHT_PER_WORKER = 2
FAULTS = (BrokenProcessPool, OSError, sqlite3.OperationalError)
"""What interrupts a campaign rather than failing a trial: a worker process that died, a
write that failed (a full disk, a removed folder)."""


class CampaignInterruptedError(RuntimeError):
    """A fault stopped the campaign; the finished trials are journalled (one-line message)."""


@dataclass(frozen=True)
class CampaignResult:
    """What a campaign produced; ``to_dict`` is the CLI's ``--json`` output."""

    out_dir: Path
    name: str
    trials: int
    recovered: int
    errors: int
    reused: int
    """Trials read from the journal of an earlier run (``--resume``)."""
    summary: list[dict]
    searches: list[dict]
    parquet: Path
    report: Path
    plots: list[Path]
    logs: list[Path]
    elapsed_s: float

    def to_dict(self) -> dict:
        return {k: [str(p) for p in v] if k in ("plots", "logs") else
                str(v) if isinstance(v, Path) else v for k, v in asdict(self).items()}


class _RateColumn(ProgressColumn):
    def render(self, task: Task) -> Text:
        return Text("" if task.speed is None else f"{task.speed:.2f} trials/s")


class _Runner:
    """Runs trials on an executor and journals each once as it finishes; a trial that a
    search and a fixed entry share runs once (one future per trial id)."""

    def __init__(self, store: Store, executor: Executor, log_dir: Path, policy: str,
                 bar: Progress, sink: Callable[[TrialResult], None] | None = None) -> None:
        self.store, self.executor, self.log_dir, self.policy = store, executor, log_dir, policy
        self.sink = sink
        self.bar = bar
        self.task = bar.add_task("trials", total=None, recovered=0)
        self.stop = threading.Event()
        self._lock = threading.Lock()
        self._submit_lock = threading.Lock()
        self.recovered = self.reused = 0
        self._search_total = 0
        self._futures: dict[str, tuple[TrialSpec, Future]] = {}
        self._finished: set[str] = set()

    def submit(self, spec: TrialSpec) -> Future:
        """The future of a trial's record, submitted unless it already was."""
        with self._submit_lock:
            if spec.trial_id not in self._futures:
                self._futures[spec.trial_id] = (spec, self.executor.submit(
                    run_one, spec, str(self.log_dir), self.policy, self.sink))
            return self._futures[spec.trial_id][1]

    def salvage(self) -> None:
        """Journal every trial that finished but was not journalled yet (after a fault)."""
        with self._submit_lock:
            finished = [(spec, f) for spec, f in self._futures.values()
                        if f.done() and not f.cancelled() and f.exception() is None]
        for spec, future in finished:
            self.finish(future.result(), spec)

    def finish(self, record: dict, spec: TrialSpec | None = None, reused: bool = False) -> None:
        """Journal a record (``spec`` given) and count it, once per trial."""
        with self._lock:
            if record["trial_id"] in self._finished:
                return
            self._finished.add(record["trial_id"])
        if spec is not None:
            self.store.put(spec, record)
        with self._lock:
            self.recovered += bool(record["recovered"])
            self.reused += reused
            self.bar.update(self.task, advance=1, recovered=self.recovered)

    def set_total(self, fixed: int, searches_left: int) -> None:
        with self._lock:
            total = fixed + self._search_total + SEARCH_TRIALS_GUESS * searches_left
            self.bar.update(self.task, total=total)

    def trial(self, spec: TrialSpec) -> dict:
        """A trial's record: from the journal, else run now (blocking; search threads)."""
        if self.stop.is_set():
            raise RuntimeError("campaign stopped")
        record = self.store.get(spec.trial_id)
        if record is not None:
            self.finish(record, reused=True)
            return record
        record = self.submit(spec).result()
        self.finish(record, spec)
        return record

    def search(self, search: Search) -> SearchResult:
        """Run one max-push search."""
        p = search.params
        res = max_impulse(lambda x: bool(self.trial(search.spec(x))["recovered"]),
                          start_kgms=p.start_kgms, tol_kgms=p.tol_kgms, max_kgms=p.max_kgms,
                          grid_kgms=p.grid_kgms)
        with self._lock:
            self._search_total += res.trials
        return res

    def fixed(self, specs: list[TrialSpec]) -> None:
        """Run the fixed trials, a few in flight per worker."""
        pending = deque(specs)
        in_flight: dict[Future, TrialSpec] = {}
        limit = IN_FLIGHT_PER_WORKER * getattr(self.executor, "capacity", 1)
        while pending or in_flight:
            while pending and len(in_flight) < limit:
                spec = pending.popleft()
                in_flight[self.submit(spec)] = spec
            done, _ = wait(in_flight, return_when=FIRST_COMPLETED)
            for future in done:
                self.finish(future.result(), in_flight.pop(future))


def _prepare(out: Path, config: CampaignConfig, resume: bool) -> Path:
    """Create or check the output directory; writes ``campaign.yaml``."""
    resolved = config.to_dict()
    saved = out / "campaign.yaml"
    for parent in out.parents:
        if parent.exists() and not parent.is_dir():
            raise CampaignError(f"--out: {str(parent)!r} is a file, not a folder (got {str(out)!r})")
    if out.exists() and not out.is_dir():
        raise CampaignError(f"--out: {str(out)!r} is not a directory")
    if out.exists() and any(out.iterdir()):
        if not resume:
            raise CampaignError(f"--out: {str(out)!r} is not empty (use --resume to continue it)")
        if not saved.is_file():
            raise CampaignError(f"--resume: {str(out)!r} has no campaign.yaml")
        try:
            before = load_yaml(saved, "campaign.yaml")
        except InputError as e:
            raise CampaignError(f"--resume: {e}") from None
        if not isinstance(before, dict):
            raise CampaignError(f"--resume: {str(saved)!r} is not a campaign's resolved config")
        changed = [k for k in resolved if before.get(k) != resolved[k]]
        if changed:
            raise CampaignError(f"--resume: {changed[0]} differs from {str(saved)!r} "
                                f"(was {before.get(changed[0])!r}, now {resolved[changed[0]]!r})")
    out.mkdir(parents=True, exist_ok=True)
    write_text(saved, yaml.safe_dump(resolved, sort_keys=False))
    return out


def _execute(runner: _Runner, plan: Plan) -> list[SearchResult]:
    """Every trial of the plan, fixed ones and searches at once; the search results."""
    done = runner.store.done_ids()
    fixed = [t.spec for t in plan.trials if t.spec.trial_id not in done]
    runner.set_total(len(plan.trials), len(plan.searches))
    for record in runner.store.records([t.spec.trial_id for t in plan.trials
                                        if t.spec.trial_id in done]):
        runner.finish(record, reused=True)
    capacity = getattr(runner.executor, "capacity", 1)
    threads = ThreadPoolExecutor(max(1, min(len(plan.searches), IN_FLIGHT_PER_WORKER * capacity)))
    try:
        searches = [threads.submit(runner.search, s) for s in plan.searches]
        for f in searches:
            f.add_done_callback(lambda _: runner.set_total(
                len(plan.trials), sum(not g.done() for g in searches)))
        runner.fixed(fixed)
        return [f.result() for f in searches]
    except BaseException:
        runner.executor.shutdown(wait=False, cancel_futures=True)
        raise
    finally:
        runner.stop.set()
        threads.shutdown(wait=True, cancel_futures=True)


def _boundary_logs(runner: _Runner, ordered: list[PlannedTrial], records: list[dict]) -> None:
    """Run the boundary trials again with logging, unless their files exist."""
    wanted = set(boundary_ids(records))
    todo = [(t.spec, r) for t, r in zip(ordered, records, strict=True) if r["trial_id"] in wanted
            and not all(p.exists() for p in log_paths(runner.log_dir, r))]
    task = runner.bar.add_task("logging boundary trials", total=len(todo), recovered="-")
    futures = [runner.executor.submit(run_one, spec, str(runner.log_dir), "all")
               for spec, _ in todo]
    for future in futures:
        future.result()
        runner.bar.advance(task)


def run_campaign(config_path: str | Path | CampaignConfig, out_dir: str | Path,
                 workers: int | None = None, engine: str = "local", ray_address: str | None = None,
                 resume: bool = False, show_progress: bool = True,
                 sink: Callable[[TrialResult], None] | None = None) -> CampaignResult:
    """Run (or, with ``resume``, continue) the campaign of a YAML config (or a validated
    one) into ``out_dir``; every finished trial's result also goes to ``sink`` in its worker
    (:func:`~pushlab.engine.executor.run_one`).

    Raises :class:`CampaignError` for a bad config, engine or output directory before
    anything is written. A trial that raises is recorded with ``failure_reason`` "error".
    """
    t0 = time.perf_counter()
    config = config_path if isinstance(config_path, CampaignConfig) else load_config(config_path)
    plan = make_plan(config)
    check_engine(engine, workers)
    out = _prepare(Path(out_dir), config, resume)
    log_dir = out / "logs"
    if config.logging != "none":
        log_dir.mkdir(exist_ok=True)
    if resume and log_dir.is_dir():
        remove_leftovers(log_dir)  # a killed worker's half-written recording
    try:
        store = Store(out / JOURNAL)
    except InputError as e:
        raise CampaignError(str(e)) from None
    columns = [TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
               TextColumn("{task.fields[recovered]} recovered"), _RateColumn(),
               TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn()]
    executor = make_executor(engine, workers, ray_address, tuple(config.variants))
    try:
        with Progress(*columns, console=Console(stderr=True), disable=not show_progress) as bar:
            runner = _Runner(store, executor, log_dir, config.logging, bar, sink)
            try:
                results = _execute(runner, plan)
                ordered = plan_order(plan, [[x for x, _ in r.evaluations] for r in results])
                records = store.records([t.spec.trial_id for t in ordered])
                if config.logging == "boundary":
                    _boundary_logs(runner, ordered, records)
            except FAULTS as e:
                raise _interrupted(runner, e) from e
    finally:
        executor.shutdown(wait=True, cancel_futures=True)
        store.close()
    try:
        return _export(out, config, plan, results, ordered, records, runner.reused, t0)
    except OSError as e:
        raise CampaignInterruptedError(f"campaign interrupted while writing its outputs ({e}); every "
                                  f"trial is in {out / JOURNAL}: run it again with --resume") from e


def _interrupted(runner: _Runner, fault: BaseException) -> CampaignInterruptedError:
    """Journal what finished and the fault; the exception that says so in one line."""
    what = (f"a worker process died ({type(fault).__name__})" if isinstance(fault, BrokenProcessPool)
            else f"{type(fault).__name__}: {fault}")
    for journal in (lambda: runner.store.note(what), runner.salvage):
        with contextlib.suppress(*FAULTS):  # a full disk: what was journalled stays
            journal()
    n = len(runner.store.done_ids())
    return CampaignInterruptedError(f"campaign interrupted: {what}; {n} finished trials are in "
                               f"{runner.store.path}: run it again with --resume")


def _export(out: Path, config: CampaignConfig, plan: Plan, results: list[SearchResult],
            ordered: list[PlannedTrial], records: list[dict], reused: int,
            t0: float) -> CampaignResult:
    """Parquet, plots and report of a finished campaign, each written atomically."""
    log_dir = out / "logs"
    df = frame(records, [t.entry for t in ordered])
    parquet = export_parquet(out / "trials.parquet", records, [t.entry for t in ordered])
    plots = write_plots(out / "plots", df, config)
    summary = summarise(df, config)
    searches = _search_rows(plan, results, records)
    counts = {"trials": len(records), "recovered": int(df["recovered"].sum()),
              "errors": int((df["failure_reason"] == "error").sum())}
    report = write_report(out / "report.md", config, summary, searches, plots, counts)
    logged = [r for r in records if log_now(config.logging, r)]
    if config.logging == "boundary":
        wanted = set(boundary_ids(records))
        logged = [r for r in records if r["trial_id"] in wanted]
    logs = [p for r in logged for p in log_paths(log_dir, r) if p.exists()]
    return CampaignResult(out, config.name, **counts, reused=reused, summary=summary,
                          searches=searches, parquet=parquet, report=report, plots=plots,
                          logs=logs, elapsed_s=round(time.perf_counter() - t0, 3))


def _search_rows(plan: Plan, results: list[SearchResult], records: list[dict]) -> list[dict]:
    """One row per max-push search."""
    mass = {r["model_variant"]: r["total_mass_kg"] for r in records if r["total_mass_kg"]}
    return [{"variant": s.variant, "strategy": s.strategy, "direction_deg": s.direction_deg,
             "seed": s.seed, "max_impulse_kgms": res.max_impulse_kgms,
             "max_impulse_per_mass_mps": (round(res.max_impulse_kgms / mass[s.variant], 6)
                                          if s.variant in mass else None),
             "robust_max_impulse_kgms": res.robust_max_impulse_kgms,
             "islands_kgms": [list(run) for run in res.islands_kgms],
             "capped": res.capped, "trials": res.trials}
            for s, res in zip(plan.searches, results, strict=True)]
