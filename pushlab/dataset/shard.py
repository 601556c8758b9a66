"""One finished episode on disk while a dataset is built: its frames as a Parquet table and
its metadata (trial spec, record, the state after the last frame) in the file's schema metadata.

Workers write a shard as soon as their trial finishes (atomically: a temp file renamed), so
the parent process never holds an Episode and a killed build keeps every finished episode.
The writers (:mod:`pushlab.dataset.lerobot`, :mod:`pushlab.dataset.minari_export`) read
the shards back one at a time, in plan order.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from pushlab.atomic import atomic_path
from pushlab.dataset.frames import EpisodeFrames

_META_KEY = b"pushlab"


@dataclass(frozen=True)
class Shard:
    """A read-back episode: the frame columns (``phase`` as text) and its metadata
    (``final``: the state columns after the last frame, ``final_phase``)."""

    table: pa.Table
    meta: dict

    @property
    def n_frames(self) -> int:
        return self.table.num_rows

    def column(self, name: str) -> np.ndarray:
        """A column as a (frames, ...) array."""
        col = self.table.column(name).combine_chunks()
        if pa.types.is_fixed_size_list(col.type):
            return col.flatten().to_numpy(zero_copy_only=False).reshape(len(col), col.type.list_size)
        return col.to_numpy(zero_copy_only=False)


def arrow_column(values: np.ndarray) -> pa.Array:
    """A (frames,) array as a plain column, a (frames, k) array as a fixed-size list column."""
    if values.ndim == 1:
        return pa.array(values)
    return pa.FixedSizeListArray.from_arrays(pa.array(values.reshape(-1)), values.shape[1])


def shard_path(directory: Path, trial_id: str) -> Path:
    return directory / f"{trial_id}.parquet"


def write_shard(directory: Path, trial_id: str, frames: EpisodeFrames, meta: dict) -> Path:
    """Write one episode's shard (module doc); returns its path."""
    columns = {name: arrow_column(v) for name, v in frames.columns.items()}
    columns["phase"] = pa.array(frames.phases[:-1], pa.string())
    meta = {**meta, "final": {k: v.tolist() for k, v in frames.final.items()},
            "final_phase": frames.phases[-1]}
    table = pa.table(columns).replace_schema_metadata({_META_KEY: json.dumps(meta).encode()})
    path = shard_path(directory, trial_id)
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp, compression="zstd")
    return path


def read_shard(path: Path) -> Shard:
    """Read a shard back."""
    table = pq.read_table(path)
    meta = json.loads(table.schema.metadata[_META_KEY])
    return Shard(table.replace_schema_metadata(None), meta)
