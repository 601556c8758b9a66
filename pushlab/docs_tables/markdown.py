"""Markdown pieces the docs generator writes: aligned tables that fit a line width, and
the markers that delimit generated blocks and values in a page.

A generated table sits between ``<!-- table: NAME -->`` and ``<!-- /table -->``, each on a
line of its own; a generated number in prose between ``<!-- value: NAME -->`` and
``<!-- /value -->`` on one line. Everything between
a pair is the generator's; everything outside is the author's.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass

MAX_WIDTH = 100
"""Widest line a generated table may have (characters)."""

BLOCK = re.compile(r"^(<!-- table: (?P<name>[\w.-]+) -->\n)(?P<body>.*?)(^<!-- /table -->)",
                   re.DOTALL | re.MULTILINE)
"""A generated table: the markers on lines of their own."""
VALUE = re.compile(r"(?<!`)(<!-- value: (?P<name>[\w.:-]+) -->)(?P<body>.*?)(<!-- /value -->)")
"""A generated number in prose (a marker quoted in backticks is text, not a marker)."""


def table(headers: Sequence[str], rows: Sequence[Sequence[object]], right: Sequence[bool] | None = None,
          max_width: int = MAX_WIDTH) -> str:
    """A pipe table with padded columns (numbers right-aligned where ``right`` says so);
    raises ``ValueError`` if a line would be wider than ``max_width``."""
    cells = [[str(c) for c in row] for row in rows]
    for row in cells:
        if len(row) != len(headers):
            raise ValueError(f"row {row} has {len(row)} cells for {len(headers)} columns")
    right = list(right) if right is not None else [False] * len(headers)
    widths = [max([len(h), 3, *(len(r[k]) for r in cells)]) for k, h in enumerate(headers)]

    def line(values: Sequence[str]) -> str:
        return "| " + " | ".join(v.rjust(w) if r else v.ljust(w)
                                 for v, w, r in zip(values, widths, right, strict=True)) + " |"

    rule = "| " + " | ".join(("-" * (w - 1) + ":") if r else "-" * w
                             for w, r in zip(widths, right, strict=True)) + " |"
    lines = [line(headers), rule, *(line(r) for r in cells)]
    wide = max(len(x) for x in lines)
    if wide > max_width:
        raise ValueError(f"table with columns {list(headers)} is {wide} characters wide (max {max_width})")
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class Stale:
    """A generated block or value whose text differs from what its sources give."""

    page: str
    kind: str
    name: str
    line: int
    reason: str = "differs from its sources"

    @property
    def failed(self) -> bool:
        """The block could not be rendered (its text was kept)."""
        return self.reason.startswith("cannot")

    def __str__(self) -> str:
        return f"{self.page}:{self.line}: {self.kind} {self.name!r} {self.reason}"


def fill(text: str, page: str, render_table: Callable[[str], str],
         render_value: Callable[[str], str]) -> tuple[str, list[Stale]]:
    """The page with every marked block and value regenerated, and the ones that changed or
    could not be rendered (those keep their text)."""
    stale: list[Stale] = []

    def replace(pattern: re.Pattern, kind: str, render: Callable[[str], str], src: str) -> str:
        def one(m: re.Match) -> str:
            line = src.count("\n", 0, m.start()) + 1
            try:
                new = render(m["name"])
            except Exception as e:  # a missing source, a moved constant: name it, keep the text
                reason = f"cannot be rendered: {type(e).__name__}: {e}"
                stale.append(Stale(page, kind, m["name"], line, reason))
                return m.group(0)
            if new != m["body"]:
                stale.append(Stale(page, kind, m["name"], line))
            return m.group(1) + new + m.group(4)
        return pattern.sub(one, src)

    text = replace(BLOCK, "table", render_table, text)
    text = replace(VALUE, "value", render_value, text)
    return text, stale
