"""Versioned JSON artefacts (control tables, strategy domains): one writer, one checked reader."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path
from typing import Any

from pushlab.atomic import write_text


def save_json(artifact: Any, path: str | Path) -> Path:
    """Write a dataclass as indented JSON, atomically, creating the folder; returns the path."""
    return write_text(path, json.dumps(asdict(artifact), indent=2) + "\n")


def load_json(path: str | Path, kind: str, expected_format: int) -> dict:
    """The JSON of a ``kind`` artefact; raises ``ValueError`` when its format differs."""
    raw = json.loads(Path(path).read_text())
    if raw.get("format") != expected_format:
        raise ValueError(f"{path}: {kind} format {raw.get('format')} is not {expected_format}")
    return raw
