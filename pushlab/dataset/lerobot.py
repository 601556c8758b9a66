"""LeRobotDataset v3.0 written with pyarrow alone (no ``lerobot`` dependency).

Layout (``lerobot`` 0.4-0.7, ``CODEBASE_VERSION = "v3.0"``)::

    meta/info.json                          fps, features (dtype, shape, names), totals, paths
    meta/stats.json                         per feature: min, max, mean, std, count
    meta/tasks.parquet                      the task text (index) -> task_index
    meta/episodes/chunk-000/file-000.parquet  one row per episode: length, tasks, its rows in
                                            the data files (dataset_from/to_index, data/chunk
                                            and file index), plus pushlab's trial metadata
    data/chunk-000/file-000.parquet         one row per frame; a file holds whole episodes and
                                            the next one starts past 100 MB (1000 per chunk)

Episodes are appended as they come (one row group each) and statistics are accumulated as
sums, so memory does not grow with the episode count. The frame columns are those of
:func:`pushlab.dataset.frames.features` plus LeRobot's ``timestamp``, ``frame_index``,
``episode_index``, ``index`` and ``task_index``; ``privileged.phase_index`` indexes the
``phases`` list of ``meta/pushlab.json``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from pushlab.dataset.frames import Feature
from pushlab.dataset.shard import Shard, arrow_column

CODEBASE_VERSION = "v3.0"
CHUNK_SIZE = 1000
DATA_FILE_MB = 100
VIDEO_FILE_MB = 200
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
EPISODES_PATH = "meta/episodes/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
INDEX_FEATURES = (Feature("timestamp", "float32", (1,), "s", "time since the trial's start"),
                  Feature("frame_index", "int64", (1,), "-", "frame within its episode"),
                  Feature("episode_index", "int64", (1,), "-", "episode"),
                  Feature("index", "int64", (1,), "-", "frame within the dataset"),
                  Feature("task_index", "int64", (1,), "-", "row of meta/tasks.parquet"))
EPISODE_META = pa.schema([
    ("episode_index", pa.int64()), ("tasks", pa.list_(pa.string())), ("length", pa.int64()),
    ("data/chunk_index", pa.int64()), ("data/file_index", pa.int64()),
    ("dataset_from_index", pa.int64()), ("dataset_to_index", pa.int64()),
    ("meta/episodes/chunk_index", pa.int64()), ("meta/episodes/file_index", pa.int64()),
    ("trial_id", pa.string()), ("strategy", pa.string()), ("model_variant", pa.string()),
    ("direction_deg", pa.float64()), ("impulse_kgms", pa.float64()), ("seed", pa.int64()),
    ("recovered", pa.bool_()), ("failure_reason", pa.string()), ("steps_taken", pa.int64()),
    ("physics_steps", pa.int64()), ("spec_json", pa.string())])
"""``meta/episodes`` columns: LeRobot's, then the trial's (spec, outcome)."""


def _feature_json(f: Feature) -> dict:
    return {"dtype": f.dtype, "shape": list(f.shape), "names": list(f.names) if f.names else None}


class _Stats:
    """Running min, max, sum and sum of squares per feature and dimension (NaN ignored)."""

    def __init__(self) -> None:
        self.acc: dict[str, list[np.ndarray]] = {}

    def add(self, name: str, values: np.ndarray) -> None:
        v = np.asarray(values, dtype=float).reshape(len(values), -1)
        ok = np.isfinite(v)
        z = np.where(ok, v, 0.0)
        part = [np.where(ok, v, np.inf).min(0), np.where(ok, v, -np.inf).max(0), z.sum(0),
                (z * z).sum(0), ok.sum(0).astype(float)]
        if name not in self.acc:
            self.acc[name] = part
            return
        a = self.acc[name]
        self.acc[name] = [np.minimum(a[0], part[0]), np.maximum(a[1], part[1]), a[2] + part[2],
                          a[3] + part[3], a[4] + part[4]]

    def to_json(self) -> dict:
        out = {}
        for name, (lo, hi, s, ss, n) in self.acc.items():
            n_safe = np.maximum(n, 1.0)
            mean = s / n_safe
            std = np.sqrt(np.maximum(ss / n_safe - mean * mean, 0.0))
            out[name] = {"min": lo.tolist(), "max": hi.tolist(), "mean": mean.tolist(),
                         "std": std.tolist(), "count": [int(n.max(initial=0))]}
        return out


class LeRobotWriter:
    """Streams episodes (shards) into a LeRobot v3.0 dataset at ``root`` (module doc)."""

    def __init__(self, root: Path, fps: int, feats: list[Feature], task: str,
                 data_file_mb: float = DATA_FILE_MB) -> None:
        self.root, self.fps, self.feats, self.task = root, fps, feats, task
        self.limit_bytes = data_file_mb * 1024 * 1024
        self.phases: list[str] = []
        self.stats = _Stats()
        self.episodes = self.frames = 0
        self.chunk = self.file = 0
        self._file_bytes = 0
        self._data: pq.ParquetWriter | None = None
        self._meta: pq.ParquetWriter | None = None

    def _phase_index(self, names: list[str]) -> np.ndarray:
        for name in names:
            if name not in self.phases:
                self.phases.append(name)
        return np.array([self.phases.index(n) for n in names], dtype=np.int64)

    def _data_writer(self, table: pa.Table) -> pq.ParquetWriter:
        if self._data is not None and self._file_bytes + table.nbytes > self.limit_bytes:
            self._data.close()
            self._data, self._file_bytes = None, 0
            self.chunk, self.file = (self.chunk + 1, 0) if self.file + 1 == CHUNK_SIZE else (
                self.chunk, self.file + 1)
        if self._data is None:
            path = self.root / DATA_PATH.format(chunk_index=self.chunk, file_index=self.file)
            path.parent.mkdir(parents=True, exist_ok=True)
            self._data = pq.ParquetWriter(path, table.schema, compression="snappy")
        self._file_bytes += table.nbytes
        return self._data

    def add(self, shard: Shard) -> None:
        """Append one episode."""
        n = shard.n_frames
        frame_index = np.arange(n, dtype=np.int64)
        cols: dict[str, np.ndarray] = {}
        for f in self.feats:
            cols[f.name] = (self._phase_index(shard.column("phase").tolist())
                            if f.name == "privileged.phase_index" else shard.column(f.name))
        cols |= {"timestamp": (frame_index / self.fps).astype(np.float32), "frame_index": frame_index,
                 "episode_index": np.full(n, self.episodes, np.int64),
                 "index": self.frames + frame_index, "task_index": np.zeros(n, np.int64)}
        for name, values in cols.items():
            self.stats.add(name, values)
        table = pa.table({name: arrow_column(v) for name, v in cols.items()})
        self._data_writer(table).write_table(table)
        self._episode_row(shard, n)
        self.episodes += 1
        self.frames += n

    def _episode_row(self, shard: Shard, n: int) -> None:
        rec, spec = shard.meta["record"], shard.meta["spec"]
        row = {"episode_index": self.episodes, "tasks": [self.task], "length": n,
               "data/chunk_index": self.chunk, "data/file_index": self.file,
               "dataset_from_index": self.frames, "dataset_to_index": self.frames + n,
               "meta/episodes/chunk_index": 0, "meta/episodes/file_index": 0,
               "trial_id": rec["trial_id"], "strategy": rec["strategy"],
               "model_variant": rec["model_variant"], "direction_deg": rec["direction_deg"],
               "impulse_kgms": rec["impulse_kgms"], "seed": rec["seed"],
               "recovered": bool(rec["recovered"]), "failure_reason": rec["failure_reason"],
               "steps_taken": rec["steps_taken"], "physics_steps": shard.meta["physics_steps"],
               "spec_json": json.dumps(spec, sort_keys=True)}
        table = pa.Table.from_pylist([row], schema=EPISODE_META)
        if self._meta is None:
            path = self.root / EPISODES_PATH.format(chunk_index=0, file_index=0)
            path.parent.mkdir(parents=True, exist_ok=True)
            self._meta = pq.ParquetWriter(path, EPISODE_META, compression="snappy")
        self._meta.write_table(table)

    def close(self, extra: dict) -> None:
        """Finish the files and write ``meta/info.json``, ``stats.json``, ``tasks.parquet``
        and ``meta/pushlab.json`` (``extra`` plus the phase names)."""
        for w in (self._data, self._meta):
            if w is not None:
                w.close()
        meta = self.root / "meta"
        meta.mkdir(parents=True, exist_ok=True)
        info = {"codebase_version": CODEBASE_VERSION, "robot_type": "pushlab-humanoid",
                "total_episodes": self.episodes, "total_frames": self.frames, "total_tasks": 1,
                "chunks_size": CHUNK_SIZE, "data_files_size_in_mb": DATA_FILE_MB,
                "video_files_size_in_mb": VIDEO_FILE_MB, "fps": self.fps,
                "splits": {"train": f"0:{self.episodes}"}, "data_path": DATA_PATH,
                "video_path": None,
                "features": {f.name: _feature_json(f) for f in (*self.feats, *INDEX_FEATURES)}}
        (meta / "info.json").write_text(json.dumps(info, indent=2))
        (meta / "stats.json").write_text(json.dumps(self.stats.to_json(), indent=2))
        tasks = pd.DataFrame({"task_index": [0]}, index=pd.Index([self.task], name="task"))
        pq.write_table(pa.Table.from_pandas(tasks), meta / "tasks.parquet")
        (meta / "pushlab.json").write_text(json.dumps({**extra, "phases": self.phases}, indent=2))
