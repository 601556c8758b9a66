"""Where campaign trials run: any ``concurrent.futures.Executor`` running :func:`run_one`.

``local`` is a process pool (``forkserver`` workers, all cores by default) or, with one
worker, this process; ``ray`` submits the same function as a Ray task (``ray`` is an
optional extra, imported only here). A trial is a pure function of its spec, so every
engine gives the same records bit for bit.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import threading
import time
import traceback
from collections.abc import Callable
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from pathlib import Path
from typing import Any

from pushlab.engine.forkserver_preload import POOL_PARENT_ENV, die_with_parent_linux
from pushlab.engine.logs import log_now, write_logs
from pushlab.engine.ordered import map_in_order
from pushlab.trials.run import TrialResult, adopt_settled_states, error_record, run_trial, settled_state
from pushlab.trials.spec import TrialSpec
from pushlab.validate import InputError

ENGINES = ("local", "ray")
MP_START_METHOD = "forkserver"
"""Worker start method. ``fork`` gives the same bits and starts ~1 s faster per worker, but
forking a parent that runs threads (a rich progress bar's refresh thread, rerun) or holds an
EGL context can deadlock the child; ``forkserver`` workers start clean (and also match a
serial run bit for bit, tests/test_search_maxpush)."""
BLAS_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
"""One BLAS thread per worker process: a trial's linear algebra is on 3x3 to 36x36 matrices,
and multi-threaded BLAS in every worker oversubscribes the cores (a campaign, 2 workers vs 1
on this 2-core machine: 1.15x with the default threads, 1.28-1.44x with one)."""


def pin_blas_threads() -> None:
    """Set BLAS_THREAD_VARS to 1 unless the user set them; call before starting workers
    (the forkserver and its children inherit the environment)."""
    for var in BLAS_THREAD_VARS:
        os.environ.setdefault(var, "1")


MAX_LOCAL_WORKERS = 4 * (os.cpu_count() or 1)
"""The most local worker processes: four per core (more only oversubscribe the cores)."""
PARENT_POLL_S = 0.5
"""How often a worker checks that the process that started the pool is alive [s]."""
FORKSERVER_PRELOAD = ("__main__", "pushlab.engine.forkserver_preload", "pushlab.engine.executor")
"""Modules the forkserver imports before it forks workers: its own death with the parent
(:mod:`pushlab.engine.forkserver_preload`), and this module, so that workers start with the
trial code imported and reach :func:`die_with_parent` at once."""


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs (a zombie, killed but not yet reaped, does not)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            return f.read().rsplit(b")", 1)[1].split()[0] != b"Z"
    except OSError:
        return True  # no /proc: kill(pid, 0) is all there is


def die_with_parent(main_pid: int) -> None:
    """Worker initializer: end this worker when the process that started the pool dies, so
    a killed campaign leaves no process behind. A forkserver worker's parent is the
    forkserver, which itself stays up while any worker lives; so a thread watches
    ``main_pid`` (PARENT_POLL_S), and on Linux PR_SET_PDEATHSIG also ends the worker at
    once if the forkserver dies (which itself dies with ``main_pid``,
    :mod:`pushlab.engine.forkserver_preload`). With the workers gone the resource tracker
    sees its pipe close and exits."""
    die_with_parent_linux()

    def watch() -> None:
        while _alive(main_pid):
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="pushlab-parent-watch", daemon=True).start()


def run_one(spec: TrialSpec, log_dir: str | None = None, policy: str = "none",
            sink: Callable[[TrialResult], None] | None = None) -> dict:
    """Run a trial and return its record; pass the result to ``sink`` (a picklable callable,
    e.g. a dataset's episode writer) and write its logs when ``policy`` asks for them now.

    A trial that raises gives :func:`~pushlab.trials.run.error_record`; a failure of the
    sink or of writing the logs keeps the record and notes the message under ``error``.
    """
    try:
        result = run_trial(spec)
    except Exception as e:
        return error_record(spec, "".join(traceback.format_exception_only(e)).strip())
    record = result.record
    if sink is not None:
        try:
            sink(result)
        except Exception as e:
            record = {**record, "error": f"sink: {type(e).__name__}: {e}"}
    if log_dir is not None and log_now(policy, record):
        try:
            write_logs(Path(log_dir), result)
        except Exception as e:
            record = {**record, "error": f"logging: {type(e).__name__}: {e}"}
    return record


def run_in_order(executor: Executor, specs: list[TrialSpec],
                 on_trial: Callable[[dict], None] | None = None) -> list[dict]:
    """:func:`run_one` for every spec on ``executor``; the records in spec order,
    ``on_trial`` called with each as it finishes."""
    return map_in_order(executor, run_one, specs, on_trial)


class InlineExecutor(Executor):
    """Runs each submission at once in this process, one at a time (``workers=1``)."""

    capacity = 1

    def __init__(self) -> None:
        self._lock = threading.Lock()

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        future: Future = Future()
        with self._lock:
            try:
                future.set_result(fn(*args, **kwargs))
            except BaseException as e:
                future.set_exception(e)
        return future


def _start_worker(main_pid: int, states: dict) -> None:
    """A worker's initializer: die with the campaign (:func:`die_with_parent`), then take
    the parent's settled stances (:func:`pushlab.trials.run.adopt_settled_states`)."""
    die_with_parent(main_pid)
    adopt_settled_states(states)


class LocalPool(ProcessPoolExecutor):
    """A pool of ``workers`` processes started clean (MP_START_METHOD), warm before their
    first trial: the forkserver imports the trial stack once (every pool of this process
    forks from it) and each worker adopts the settled stance of ``variants`` from this
    process (:func:`pushlab.trials.run.adopt_settled_states`) instead of settling again."""

    def __init__(self, workers: int, variants: tuple[str, ...] = ("nominal",)) -> None:
        pin_blas_threads()
        os.environ[POOL_PARENT_ENV] = str(os.getpid())
        context = mp.get_context(MP_START_METHOD)
        if MP_START_METHOD == "forkserver":
            context.set_forkserver_preload(list(FORKSERVER_PRELOAD))
        states = {v: settled_state(v) for v in variants}
        super().__init__(workers, mp_context=context, initializer=_start_worker,
                         initargs=(os.getpid(), states))
        self.capacity = workers


class RayExecutor(Executor):
    """Ray tasks as futures (``ObjectRef.future()``); starts Ray unless it already runs.

    With ``address`` None a local Ray instance with ``workers`` CPUs is started; otherwise
    it connects to that cluster and runs as many trials at once as it has CPUs.
    """

    def __init__(self, workers: int | None, address: str | None) -> None:
        import ray

        self._ray = ray
        self._owner = not ray.is_initialized()
        if self._owner:
            ray.init(address=address, num_cpus=workers if address is None else None,
                     include_dashboard=False, log_to_driver=False)
        self.capacity = workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        self._remote: dict[Callable, Any] = {}

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future:
        task = self._remote.setdefault(fn, self._ray.remote(num_cpus=1)(fn))
        return task.remote(*args, **kwargs).future()

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        if self._owner and self._ray.is_initialized():
            self._ray.shutdown()


def check_engine(engine: str, workers: int | None) -> None:
    """Raise :class:`InputError` for an unknown engine, bad worker count or missing Ray."""
    if engine not in ENGINES:
        raise InputError(f"--engine: unknown engine {engine!r} (known: {', '.join(ENGINES)})")
    if workers is not None and workers < 1:
        raise InputError(f"--workers: must be >= 1, got {workers}")
    if engine == "local" and workers is not None and workers > MAX_LOCAL_WORKERS:
        raise InputError(f"--workers: must be <= {MAX_LOCAL_WORKERS} (four per core), got {workers}")
    if engine == "ray":
        try:
            import ray  # noqa: F401
        except ImportError:
            raise InputError("--engine: 'ray' needs Ray: pip install 'pushlab[ray]'") from None


def make_executor(engine: str = "local", workers: int | None = None,
                  ray_address: str | None = None,
                  variants: tuple[str, ...] = ("nominal",)) -> Executor:
    """An executor with a ``capacity`` (trials it runs at once) for :func:`run_one`; a
    local pool's workers start with the settled stance of ``variants``."""
    check_engine(engine, workers)
    if engine == "ray":
        return RayExecutor(workers, ray_address)
    n = workers or os.cpu_count() or 1
    return InlineExecutor() if n == 1 else LocalPool(n, variants)
