"""Atomic outputs: every file or folder pushlab writes appears whole or not at all.

A writer writes to a hidden temporary sibling (same folder, so the same file system) and
renames it over the destination when it has finished; a killed or failing writer leaves
the destination as it was and removes its temporary (or, if killed, leaves only a hidden
``.*.part*`` sibling). The temporary keeps the destination's suffix, so writers that pick
a format from it (matplotlib, rerun) write the same bytes.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


UMASK = _umask()
"""The process's umask: temporaries (created private by :mod:`tempfile`) get the mode a
plain ``open`` would have given before they are renamed into place."""


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path to write instead of ``path``; renamed to ``path`` on success."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=f".part{path.suffix}")
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~UMASK)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


TEMPORARY_GLOB = ".*.part*"
"""The hidden temporaries :func:`atomic_path` makes (a killed writer leaves one)."""


def remove_leftovers(folder: str | Path) -> int:
    """Delete the temporaries killed writers left in ``folder``; how many there were."""
    leftovers = list(Path(folder).glob(TEMPORARY_GLOB))
    for path in leftovers:
        if path.is_dir():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)
    return len(leftovers)


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically; returns the path."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns the path."""
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return Path(path)


@contextmanager
def atomic_dir(path: str | Path) -> Iterator[Path]:
    """A temporary folder to fill instead of ``path``; on success it replaces ``path`` (an
    existing folder of that name is removed only after the new one is complete)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.part-"))
    try:
        yield tmp
        os.chmod(tmp, 0o777 & ~UMASK)
        old = None
        if path.exists():
            old = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.old-"))
            os.replace(path, old / path.name)
        os.replace(tmp, path)
        if old is not None:
            shutil.rmtree(old)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def save_figure(fig: object, path: str | Path, **savefig: object) -> Path:
    """``fig.savefig`` (matplotlib) to ``path`` atomically; returns the path."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, **savefig)  # type: ignore[attr-defined]
    return Path(path)
