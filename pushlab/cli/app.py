"""The ``pushlab`` command line: the Typer app, its error handling and the parsing helpers the
command modules share.

Exit codes (docs/design.md): 0 for a completed command whatever a trial's outcome, 2 for bad
input (one line naming the bad value, no traceback), 1 for an internal error. Machine
output (``--json``) goes to stdout, everything for people to stderr.
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import typer
from rich.console import Console
from rich.table import Table

from pushlab.validate import InputError, number

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  rich_markup_mode="markdown",
                  help="pushlab: humanoid push-recovery laboratory (Yin & van de Panne 2007).")
err = Console(stderr=True)
TABLE_WIDTH = 100
"""Tables print at least this many columns wide: rich's default for a pipe (80) cut the
names that tell rows apart."""


class BadInput(typer.BadParameter):
    """Bad user input: reported on one line, exit code 2."""

    def format_message(self) -> str:
        return self.message


def _raw_value(argv: list[str], opts: list[str]) -> str | None:
    """The text the user gave for an option, e.g. ``abc`` in ``--direction abc``."""
    for i, token in enumerate(argv):
        for opt in opts:
            if token == opt and i + 1 < len(argv):
                return argv[i + 1]
            if token.startswith(opt + "="):
                return token[len(opt) + 1:]
    return None


def _usage_message(e: typer.TyperException) -> str:
    """One line for a usage error, naming the offending value where one was given."""
    message = e.format_message()
    param = getattr(e, "param", None)
    if param is not None and not isinstance(e, BadInput):
        raw = _raw_value(sys.argv[1:], list(getattr(param, "opts", [])))
        if raw is not None:
            message = f"{message} (got {raw!r})"
    return message


def output_path(param: typer.CallbackParam, path: Path | None) -> Path | None:
    """Option callback for a path to write: refuse one that is another option (``--mcap
    --rrd``, ``--out --resume``: the option took the next one as its value), before the
    command runs, so nothing is written under that name."""
    if path is not None and path.name.startswith("-"):
        raise BadInput(f"{param.opts[0]} needs a path, got {str(path)!r}")
    return path


def policy_options(strategies: list[str], policy: str | None) -> dict[str, dict]:
    """Per strategy, the options ``--policy`` gives it: the policy is loaded now, so a file
    that does not fit the environment exits 2 before any trial runs."""
    if policy is None:
        return {}
    from pushlab.control.policy import policy_reference
    from pushlab.trials.registry import POLICY_STRATEGIES

    takers = [s for s in strategies if s in POLICY_STRATEGIES]
    if not takers:
        raise BadInput(f"--policy: none of {', '.join(strategies)} runs a policy "
                       f"(those that do: {', '.join(POLICY_STRATEGIES)})")
    try:
        ref = policy_reference(policy)
    except ValueError as e:
        raise BadInput(f"--policy: {e}") from None
    return {s: {"policy": ref} for s in takers}


def table_console(markup: bool = False) -> Console:
    """A stdout console at least TABLE_WIDTH columns wide; without markup by default (a unit
    such as ``[deg]`` in a header would read as a style tag and vanish)."""
    width = max(TABLE_WIDTH, shutil.get_terminal_size((TABLE_WIDTH, 24)).columns)
    return Console(width=width, markup=markup)


def print_table(table: Table) -> None:
    """Print a table on stdout (:func:`table_console`), its text as given."""
    table_console().print(table)


def emit_json(obj: object) -> None:
    sys.stdout.write(json.dumps(obj, indent=2) + "\n")
    sys.stdout.flush()


def parse_floats(name: str, text: str, minimum: float | None = None) -> list[float]:
    """Comma-separated finite numbers (each >= ``minimum``); bad input naming ``name``."""
    try:
        values = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise BadInput(f"{name} must be comma-separated numbers, got {text!r}") from None
    if not values:
        raise BadInput(f"{name} must be comma-separated numbers, got {text!r}")
    return [number(name, v, minimum) for v in values]


def parse_directions(text: str) -> list[float]:
    """Comma-separated directions [deg]: any finite angles, normalised to (-180, 180]."""
    from pushlab.validate import normalised_deg

    return [normalised_deg(d) for d in parse_floats("--directions", text)]


def check_names(strategy: str | None = None, variant: str | None = None) -> None:
    """Bad input for an unknown strategy or variant, with the registries' own message."""
    from pushlab.model.params import variant_params
    from pushlab.trials.registry import strategy_factory

    try:
        if strategy is not None:
            strategy_factory(strategy)
        if variant is not None:
            variant_params(variant)
    except KeyError as e:
        raise BadInput(e.args[0]) from None


PAPER_DIRS = "0,-45,-90,-135,180"
POLICY_HELP = ("Policy for ppo: a policy directory (policy.json + policy.safetensors), an .onnx file "
               "or module:callable.")


def dash(x: float | None, fmt: str) -> str:
    return "-" if x is None else fmt.format(x)


def main() -> None:
    """Console entry point: one-line errors, exit code 2 for bad input."""
    try:
        code = app(standalone_mode=False)  # click returns typer.Exit's code here, not raises
        if isinstance(code, int) and code:
            sys.exit(code)
    except typer.Exit as e:
        sys.exit(e.exit_code)
    except typer.Abort:
        sys.exit(1)
    except typer.TyperException as e:
        message = _usage_message(e)
        if message:
            sys.stderr.write(f"error: {message}\n")
        sys.exit(e.exit_code)
    except FileNotFoundError as e:  # an input the command needs is missing, e.g. a control table
        sys.stderr.write(f"error: {e}\n")
        sys.exit(2)
    except InputError as e:  # bad input found by a library reader (pushlab.validate)
        sys.stderr.write(f"error: {e}\n")
        sys.exit(2)
