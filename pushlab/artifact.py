"""Versioned JSON artefacts (control tables, strategy domains): one writer, one checked reader."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path
from typing import Any


def save_json(artifact: Any, path: str | Path) -> Path:
    """Write a dataclass as indented JSON, creating the folder; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(asdict(artifact), indent=2) + "\n")
    return path


def load_json(path: str | Path, kind: str, expected_format: int) -> dict:
    """The JSON of a ``kind`` artefact; raises ``ValueError`` when its format differs."""
    raw = json.loads(Path(path).read_text())
    if raw.get("format") != expected_format:
        raise ValueError(f"{path}: {kind} format {raw.get('format')} is not {expected_format}")
    return raw
