"""The campaign journal: SQLite in WAL mode, one row per finished trial, committed at once,
so a killed campaign loses at most the trials that were running; and its Parquet export.

A trial that raised is journalled with ``failure_reason`` "error" and run again by
``--resume`` (a trial is a pure function of its spec, so a deterministic error comes back
the same; a transient one, a killed worker or a full disk, is retried). Interruptions are
journalled in ``incidents``. A journal SQLite cannot read (truncated, overwritten) is
refused with one line naming it.
"""

from __future__ import annotations

import json
import sqlite3
import threading
import time
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from pushlab.atomic import atomic_path
from pushlab.sim.push import PushSpec
from pushlab.trials.spec import TrialSpec
from pushlab.validate import InputError

JOURNAL = "journal.sqlite"


class Store:
    """Finished trials keyed by ``trial_id``: the spec and the record as JSON. Thread-safe."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._lock = threading.Lock()
        self._db = sqlite3.connect(self.path, check_same_thread=False, isolation_level=None)
        try:
            self._db.execute("PRAGMA journal_mode=WAL")
            self._db.execute("PRAGMA synchronous=NORMAL")
            self._db.execute("CREATE TABLE IF NOT EXISTS trials (trial_id TEXT PRIMARY KEY, "
                             "spec_json TEXT NOT NULL, record_json TEXT NOT NULL)")
            self._db.execute("CREATE TABLE IF NOT EXISTS incidents (time_unix_s REAL NOT NULL, "
                             "what TEXT NOT NULL)")
            check = self._db.execute("PRAGMA quick_check").fetchone()[0]
            if check != "ok":
                raise sqlite3.DatabaseError(check)
            self._db.execute("SELECT count(*), max(length(record_json)) FROM trials").fetchone()
        except sqlite3.DatabaseError as e:
            self._db.close()
            raise InputError(f"journal {str(self.path)!r} is corrupt ({e}): move it away to "
                             f"start the campaign over") from None

    def put(self, spec: TrialSpec, record: dict) -> None:
        """Journal a finished trial (a trial already journalled keeps its first record,
        unless that record is an error)."""
        with self._lock:
            self._db.execute(
                "INSERT INTO trials VALUES (?, ?, ?) ON CONFLICT (trial_id) DO UPDATE SET "
                "spec_json = excluded.spec_json, record_json = excluded.record_json "
                "WHERE json_extract(trials.record_json, '$.failure_reason') = 'error'",
                (spec.trial_id, json.dumps(spec.to_dict(), sort_keys=True), json.dumps(record)))

    def note(self, what: str) -> None:
        """Journal an incident (an interruption and its cause)."""
        with self._lock:
            self._db.execute("INSERT INTO incidents VALUES (?, ?)", (time.time(), what))

    def incidents(self) -> list[str]:
        with self._lock:
            return [r[0] for r in self._db.execute("SELECT what FROM incidents ORDER BY rowid")]

    def get(self, trial_id: str) -> dict | None:
        """The record of a journalled trial that did not raise, or None."""
        with self._lock:
            row = self._db.execute("SELECT record_json FROM trials WHERE trial_id = ?",
                                   (trial_id,)).fetchone()
        record = None if row is None else json.loads(row[0])
        return None if record is None or record["failure_reason"] == "error" else record

    def done_ids(self) -> set[str]:
        """The trials journalled with a record that did not raise (errors run again)."""
        with self._lock:
            return {r[0] for r in self._db.execute(
                "SELECT trial_id FROM trials WHERE "
                "coalesce(json_extract(record_json, '$.failure_reason'), '') != 'error'")}

    def records(self, trial_ids: Sequence[str]) -> list[dict]:
        """The records of ``trial_ids``, in that order (every one must be journalled)."""
        with self._lock:
            found = dict(self._db.execute("SELECT trial_id, record_json FROM trials"))
        return [json.loads(found[i]) for i in trial_ids]

    def specs(self, trial_ids: Sequence[str]) -> list[TrialSpec]:
        """The journalled specs of ``trial_ids``, in that order (every one must be journalled)."""
        with self._lock:
            found = dict(self._db.execute("SELECT trial_id, spec_json FROM trials"))
        return [spec_from_dict(json.loads(found[i])) for i in trial_ids]

    def close(self) -> None:
        with self._lock:
            self._db.close()


def spec_from_dict(raw: dict) -> TrialSpec:
    """The TrialSpec of its ``to_dict`` (as journalled)."""
    return TrialSpec(**{**raw, "push": PushSpec(**raw["push"])})


def frame(records: Sequence[dict], entries: Sequence[int]) -> pd.DataFrame:
    """One row per trial: the record's fields as columns, ``com_vel_at_push_end_mps`` split
    into ``_x_mps``/``_y_mps``, ``touchdowns`` and ``pushes`` as JSON text, plus the push
    ``entry`` index."""
    rows = []
    for rec, entry in zip(records, entries, strict=True):
        row = dict(rec)
        vx, vy = row.pop("com_vel_at_push_end_mps")
        row["com_vel_at_push_end_x_mps"], row["com_vel_at_push_end_y_mps"] = vx, vy
        row["touchdowns"] = json.dumps(row["touchdowns"])
        row["pushes"] = json.dumps(row.get("pushes", []))
        row.setdefault("error", None)
        row["entry"] = entry
        rows.append(row)
    return pd.DataFrame(rows)


def export_parquet(path: str | Path, records: Sequence[dict], entries: Sequence[int]) -> Path:
    """Write :func:`frame` of the records to ``path`` (atomically)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        frame(records, entries).to_parquet(tmp, index=False)
    return path
