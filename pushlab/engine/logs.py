"""The logging policy: which trials of a campaign get MCAP and rerun files in ``DIR/logs``.

``all`` and ``failures`` are decided by the trial's own record, so the worker writes the files
before it returns. ``boundary`` needs the neighbours' outcomes: those trials are run again
(a trial is a pure function of its spec) once every trial has finished.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable
from pathlib import Path

from pushlab.trials.run import TrialResult


def log_now(policy: str, record: dict) -> bool:
    """Whether a trial's files are written as soon as it finishes."""
    return policy == "all" or (policy == "failures" and not record["recovered"])


def log_stem(record: dict) -> str:
    """File name (no suffix) of a trial's logs, readable and unique."""
    return (f"{record['model_variant']}_{record['strategy']}_dir{record['direction_deg']:g}"
            f"_imp{record['impulse_kgms']:g}_{record['trial_id']}")


def log_paths(log_dir: Path, record: dict) -> tuple[Path, Path]:
    stem = log_stem(record)
    return log_dir / f"{stem}.mcap", log_dir / f"{stem}.rrd"


def write_logs(log_dir: Path, result: TrialResult) -> tuple[Path, Path]:
    """Write a trial's MCAP and rrd files (each writer writes atomically)."""
    from pushlab.log.mcap_log import write_mcap  # rerun's import costs 0.6 s per worker
    from pushlab.log.rerun_log import write_rrd

    mcap, rrd = log_paths(log_dir, result.record)
    return write_mcap(mcap, result), write_rrd(rrd, result)


def boundary_ids(records: Iterable[dict]) -> list[str]:
    """Trials whose neighbouring impulse in the same variant, strategy, seed, push kind,
    duration and direction has the opposite outcome (errored trials have no outcome)."""
    lines: dict[tuple, list[dict]] = {}
    for r in records:
        if r["failure_reason"] != "error":
            key = (r["model_variant"], r["strategy"], r["seed"], r["push_kind"], r["duration_s"],
                   round(r["direction_deg"] % 360.0, 6))
            lines.setdefault(key, []).append(r)
    out: set[str] = set()
    for line in lines.values():
        line.sort(key=lambda r: r["impulse_kgms"])
        for a, b in itertools.pairwise(line):
            if a["recovered"] != b["recovered"]:
                out.update((a["trial_id"], b["trial_id"]))
    return sorted(out)
