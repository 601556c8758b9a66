"""The campaign journal: SQLite in WAL mode, one row per finished trial, committed at once,
so a killed campaign loses at most the trials that were running; and its Parquet export.
"""

from __future__ import annotations

import json
import sqlite3
import threading
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from pushlab.sim.push import PushSpec
from pushlab.trials.spec import TrialSpec

JOURNAL = "journal.sqlite"


class Store:
    """Finished trials keyed by ``trial_id``: the spec and the record as JSON. Thread-safe."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._lock = threading.Lock()
        self._db = sqlite3.connect(self.path, check_same_thread=False, isolation_level=None)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=NORMAL")
        self._db.execute("CREATE TABLE IF NOT EXISTS trials (trial_id TEXT PRIMARY KEY, "
                         "spec_json TEXT NOT NULL, record_json TEXT NOT NULL)")

    def put(self, spec: TrialSpec, record: dict) -> None:
        """Journal a finished trial (a trial already journalled keeps its first record)."""
        with self._lock:
            self._db.execute("INSERT OR IGNORE INTO trials VALUES (?, ?, ?)",
                             (spec.trial_id, json.dumps(spec.to_dict(), sort_keys=True),
                              json.dumps(record)))

    def get(self, trial_id: str) -> dict | None:
        """The record of a journalled trial, or None."""
        with self._lock:
            row = self._db.execute("SELECT record_json FROM trials WHERE trial_id = ?",
                                   (trial_id,)).fetchone()
        return None if row is None else json.loads(row[0])

    def done_ids(self) -> set[str]:
        with self._lock:
            return {r[0] for r in self._db.execute("SELECT trial_id FROM trials")}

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
    into ``_x_mps``/``_y_mps``, ``touchdowns`` as JSON text, plus the push ``entry`` index."""
    rows = []
    for rec, entry in zip(records, entries, strict=True):
        row = dict(rec)
        vx, vy = row.pop("com_vel_at_push_end_mps")
        row["com_vel_at_push_end_x_mps"], row["com_vel_at_push_end_y_mps"] = vx, vy
        row["touchdowns"] = json.dumps(row["touchdowns"])
        row.setdefault("error", None)
        row["entry"] = entry
        rows.append(row)
    return pd.DataFrame(rows)


def export_parquet(path: str | Path, records: Sequence[dict], entries: Sequence[int]) -> Path:
    """Write :func:`frame` of the records to ``path``."""
    path = Path(path)
    frame(records, entries).to_parquet(path, index=False)
    return path
