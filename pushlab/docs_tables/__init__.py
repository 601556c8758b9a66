"""Docs whose numbers cannot go stale: the tables and numbers in README.md and docs/*.md
are generated from the shipped artefacts and the committed measurements
(``docs/results/*.json``), and a check lists every block that differs from its sources and
every measurement made before an artefact it depends on changed.

``pushlab report docs`` writes the pages (:mod:`pushlab.cli.report`); ``--check`` exits 1
listing what is stale; ``pushlab report measure NAME`` re-runs a measurement and writes its
output under ``docs/results/``.
"""

from __future__ import annotations

from pathlib import Path

from pushlab.docs_tables.markdown import Stale, fill
from pushlab.docs_tables.sources import Sources, stale_results
from pushlab.docs_tables.tables import CONSTANT_PREFIX, TABLES, VALUES, constant_value


def pages(root: Path) -> list[Path]:
    """The pages that may hold generated blocks: README.md and docs/*.md."""
    return [p for p in [root / "README.md", *sorted((root / "docs").glob("*.md"))] if p.is_file()]


def _renderer(registry: dict, kind: str, src: Sources):
    def render(name: str) -> str:
        if kind == "value" and name.startswith(CONSTANT_PREFIX):
            return constant_value(name.removeprefix(CONSTANT_PREFIX))
        if name not in registry:
            raise KeyError(f"unknown {kind} {name!r} (known: {', '.join(registry)})")
        return registry[name](src)
    return render


def render_pages(root: Path, write: bool = False) -> list[Stale]:
    """Regenerate every page's blocks from ``root``'s sources; write them if ``write``.
    Returns the blocks that differed."""
    src = Sources(root)
    stale: list[Stale] = []
    for page in pages(root):
        text = page.read_text()
        new, changed = fill(text, str(page.relative_to(root)), _renderer(TABLES, "table", src),
                            _renderer(VALUES, "value", src))
        stale += changed
        if write and new != text:
            page.write_text(new)
    return stale


def check(root: Path) -> list[str]:
    """Everything stale under ``root``: generated blocks and measurements (empty if none)."""
    return [str(s) for s in render_pages(root)] + stale_results(root)
