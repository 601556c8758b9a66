"""Run ``pushlab ARGS...`` in this process and capture what a user would see: the exit code,
stderr and stdout, and any exception that escaped the CLI (a traceback a user would get).
Usable inside hypothesis tests, where function-scoped fixtures are not reset per example."""

from __future__ import annotations

import contextlib
import io
import sys
from dataclasses import dataclass


@dataclass(frozen=True)
class CliRun:
    code: int
    stderr: str
    stdout: str
    escaped: BaseException | None = None
    """An exception that is not SystemExit: the user would have seen a traceback."""

    @property
    def lines(self) -> list[str]:
        return [line for line in self.stderr.splitlines() if line.strip()]


def run_cli(*args: str) -> CliRun:
    from pushlab.cli import main

    out, err = io.StringIO(), io.StringIO()
    argv = sys.argv
    sys.argv = ["pushlab", *args]
    code, escaped = 0, None
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            main()
    except SystemExit as e:
        code = int(e.code or 0) if not isinstance(e.code, str) else 1
    except Exception as e:  # any escape is the finding
        code, escaped = 1, e
    finally:
        sys.argv = argv
    return CliRun(code, err.getvalue(), out.getvalue(), escaped)


def assert_one_line_exit_2(run: CliRun, *named: str) -> None:
    """Exit 2 with one ``error:`` line that names each of ``named``."""
    assert run.escaped is None, f"traceback: {run.escaped!r}"
    assert run.code == 2, (run.code, run.stderr)
    assert len(run.lines) == 1 and run.lines[0].startswith("error: "), run.stderr
    for text in named:
        assert text in run.lines[0], (text, run.lines[0])
