"""Output paths checked before any work starts: a command refuses, with one line, a path
whose parent is a file, a folder where a file goes (or a file where a folder goes), and an
existing file that is not of the kind it writes (an MCAP over a YAML config) unless
``--overwrite`` (not ``--force``: that is ``pushlab trial``'s push force). The files
themselves are written atomically (:mod:`pushlab.atomic`)."""

from __future__ import annotations

import json
from pathlib import Path

from pushlab.cli.app import BadInput

MAGIC = {"mcap": b"\x89MCAP0\r\n", "rrd": b"RRF2", "png": b"\x89PNG\r\n\x1a\n"}
"""The first bytes of each binary kind of file pushlab writes."""
KINDS = (*MAGIC, "json", "dir")
KIND_NAMES = {"mcap": "an MCAP file", "rrd": "a rerun .rrd file", "png": "a PNG image",
              "json": "a JSON file", "dir": "a folder"}
OVERWRITE_HELP = "Replace an existing output file even if it is not of the kind written."


def starts_with_magic(path: Path, kind: str) -> bool:
    """Whether a file begins with ``kind``'s magic bytes (MAGIC)."""
    with path.open("rb") as f:
        return f.read(len(MAGIC[kind])) == MAGIC[kind]


def is_kind(path: Path, kind: str) -> bool:
    """Whether an existing file is of ``kind`` (an empty file is of every kind)."""
    data = path.read_bytes()
    if not data:
        return True
    if kind == "json":
        try:
            return isinstance(json.loads(data), dict | list)
        except ValueError:
            return False
    return data.startswith(MAGIC[kind])


def check_output(option: str, path: Path, kind: str, overwrite: bool = False) -> Path:
    """``path`` if a ``kind`` output may be written there (module docstring); BadInput else."""
    if kind not in KINDS:
        raise ValueError(f"unknown output kind {kind!r}")
    for parent in path.parents:
        if parent.exists() and not parent.is_dir():
            raise BadInput(f"{option}: {str(parent)!r} is a file, not a folder (got {str(path)!r})")
    if kind == "dir":
        if path.exists() and not path.is_dir():
            raise BadInput(f"{option}: {str(path)!r} is a file, not a folder")
        return path
    if path.is_dir():
        raise BadInput(f"{option}: {str(path)!r} is a folder, not {KIND_NAMES[kind]}")
    if path.exists() and not overwrite and not is_kind(path, kind):
        raise BadInput(f"{option}: {str(path)!r} exists and is not {KIND_NAMES[kind]} "
                       f"(--overwrite replaces it)")
    return path
