"""The CLI contract (docs/design.md Interfaces): JSON on stdout, exit codes, one-line errors."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import pytest

REQUIRED = {"trial_id", "strategy", "direction_deg", "force_n", "duration_s", "impulse_kgms",
            "impulse_per_mass_mps", "com_vel_at_push_end_mps", "recovered", "failure_reason",
            "steps_taken", "stepping_foot", "time_to_settle_s", "model_variant", "total_mass_kg",
            "seed", "pushlab_version", "max_foot_displacement_m"}


def _run(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "MUJOCO_GL": "egl"}
    return subprocess.run([sys.executable, "-m", "pushlab", *args], capture_output=True,
                          text=True, env=env, timeout=120)


def test_trial_json_is_one_object_on_stdout() -> None:
    out = _run("trial", "--strategy", "stance", "--direction", "0", "--impulse", "5", "--json")
    assert out.returncode == 0, out.stderr
    record = json.loads(out.stdout)
    assert set(record) >= REQUIRED
    assert record["recovered"] is True


def test_unrecovered_trial_still_exits_zero() -> None:
    out = _run("trial", "--strategy", "stance", "--direction", "180", "--impulse", "150", "--json")
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout)["recovered"] is False


@pytest.mark.parametrize(("args", "named"), [
    (["trial", "--impulse", "-5"], "-5"),
    (["trial", "--direction", "abc", "--impulse", "5"], "abc"),
    (["trial", "--strategy", "flail", "--impulse", "5"], "flail"),
    (["trial", "--variant", "giant", "--impulse", "5"], "giant"),
    (["trial", "--impulse", "5", "--duration", "0"], "0"),
    (["trial", "--impulse", "5", "--mcap", "--rrd"], "--rrd"),
    (["bench", "--strategy", "nope"], "nope"),
    (["bench", "--impulse", "-1"], "-1"),
    (["bench", "--repeats", "0"], "0"),
    (["bench", "--direction", "inf"], "inf"),
    (["trial", "--impulse", "5", "--also-push", "1,2"], "1,2"),
    (["trial", "--impulse", "5", "--also-push", "-1,90,30"], "-1"),
    (["trial", "--impulse", "5", "--also-push", "1,90,-30"], "-30"),
])
def test_bad_input_exits_2_with_one_line_naming_the_value(args: list[str], named: str) -> None:
    out = _run(*args)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and named in lines[0] and "Traceback" not in out.stderr
    assert out.stdout == ""


REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.mark.parametrize("args", [
    ["campaign", f"{REPO}/configs/demo.yaml", "--out", "--resume"],
    ["search-steps", f"{REPO}/configs/search_steps.yaml", "--out", "--json"],
    ["domains", "--plot", "--json"],
    ["sagittal-bound", "--plot", "--json"],
    ["rl", "train", "--config", f"{REPO}/configs/ppo.yaml", "--out", "--json"],
])
def test_an_output_path_that_is_another_option_is_refused(args: list[str], tmp_path) -> None:
    """``--out --resume`` would make a directory named --resume: every path a command
    writes refuses an option as its value, exits 2 naming both, and writes nothing."""
    out = subprocess.run([sys.executable, "-m", "pushlab", *args], capture_output=True, text=True,
                         env={**os.environ, "MUJOCO_GL": "egl"}, timeout=120, cwd=tmp_path)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    option = args[args.index("--out") if "--out" in args else args.index("--plot")]
    assert len(lines) == 1 and option in lines[0] and args[args.index(option) + 1] in lines[0]
    assert list(tmp_path.iterdir()) == []


def test_model_table_json() -> None:
    out = _run("model", "--json")
    assert out.returncode == 0, out.stderr
    table = json.loads(out.stdout)
    assert table["internal_dof"] == 30 and len(table["joints"]) == 30
    assert 70 <= table["total_mass_kg"] <= 85 and 1.75 <= table["height_m"] <= 1.80


def test_bench_reports_a_ratio_from_one_run() -> None:
    out = _run("bench", "--repeats", "1", "--json")
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert set(result) >= {"raw_steps_per_s", "controlled_steps_per_s", "ratio", "breakdown"}
    assert 0 < result["ratio"] < 1.5
    assert result["replay_max_qpos_error"] < 1e-9
    parts = result["breakdown"]
    assert set(parts) == {"physics", "strategy", "contact_qp", "recording", "verdict", "other"}
    assert sum(parts.values()) == pytest.approx(1.0, abs=0.01)
    assert parts["contact_qp"] == 0.0 and min(parts.values()) >= 0.0  # stance solves no QP
    assert parts["physics"] > 0.0 and parts["strategy"] > 0.0


def test_a_missing_control_table_exits_2_naming_it(tmp_path, monkeypatch, capsys) -> None:
    """A stepping strategy whose shipped table is gone (here: an empty policies directory)
    is refused in one line, not a traceback."""
    from pushlab import cli
    from pushlab.control import single_step

    monkeypatch.setattr(single_step, "POLICY_DIR", tmp_path)
    monkeypatch.setattr(sys, "argv", ["pushlab", "trial", "--strategy", "double-step", "--impulse", "30"])
    with pytest.raises(SystemExit) as exit_info:
        cli.main()
    assert exit_info.value.code == 2
    out = capsys.readouterr()
    lines = out.err.strip().splitlines()
    assert len(lines) == 1 and "double-step.json" in lines[0] and "search-steps" in lines[0]
    assert out.out == ""


def test_help_shows_the_units_in_brackets() -> None:
    """Option help names units as [deg], [kg m/s], [s]; rich markup must not eat them."""
    out = _run("trial", "--help")
    assert out.returncode == 0, out.stderr
    text = " ".join(re.sub("[│╭╮╰╯─]", " ", out.stdout).split())
    for unit in ("[deg]", "[kg m/s]", "[s]", "[rad]", "[N]"):
        assert unit in text, unit


def test_strategies_lists_each_with_a_description_and_its_paper_section() -> None:
    from pushlab.trials.registry import DESCRIPTIONS, STRATEGIES

    assert set(DESCRIPTIONS) == set(STRATEGIES)
    out = _run("strategies")
    assert out.returncode == 0, out.stderr
    for name, (summary, section) in DESCRIPTIONS.items():
        row = next(line for line in out.stdout.splitlines() if f" {name} " in line)
        assert summary.split()[0] in row and section.split()[0] in row


def test_tables_fit_100_columns_without_cutting_names() -> None:
    """Piped output (rich's default there is 80 columns) keeps every joint name whole."""
    from pushlab.model.names import JOINT_NAMES

    out = _run("model")
    assert out.returncode == 0, out.stderr
    assert "…" not in out.stdout
    assert max(len(line) for line in out.stdout.splitlines()) <= 100
    assert all(name in out.stdout for name in JOINT_NAMES)
    assert "range [deg]" in out.stdout and "mass [kg]" in out.stdout  # units not read as markup


def test_a_command_that_exits_nonzero_keeps_its_code(monkeypatch) -> None:
    """typer.Exit's code survives the entry point (click returns it in non-standalone mode)."""
    import typer

    import pushlab.cli  # noqa: F401  (the package exports the Typer object under the module's name)

    cli_app = sys.modules["pushlab.cli.app"]
    tiny = typer.Typer()

    @tiny.command()
    def fail() -> None:
        raise typer.Exit(3)

    @tiny.command()
    def ok() -> None:
        pass

    monkeypatch.setattr(cli_app, "app", tiny)
    for argv, code in ((["pushlab", "fail"], 3), (["pushlab", "ok"], None)):
        monkeypatch.setattr(sys, "argv", argv)
        if code is None:
            cli_app.main()
            continue
        with pytest.raises(SystemExit) as exit_info:
            cli_app.main()
        assert exit_info.value.code == code


def test_the_demo_table_fits_100_columns_and_keeps_every_label() -> None:
    """The demo's comparison (mixed, ppo, hip beside the paper) at its widest values."""
    import io

    from rich.console import Console

    from pushlab.campaign.demo import comparison_rows
    from pushlab.cli.demo import comparison_table

    searches = [{"strategy": s, "direction_deg": d, "max_impulse_kgms": 123.4,
                 "robust_max_impulse_kgms": 120.0, "max_impulse_per_mass_mps": 1.645}
                for s in ("mixed", "ppo", "hip") for d in (0, -45, -90, -135, 180)]
    buffer = io.StringIO()
    Console(file=buffer, width=100, markup=False).print(comparison_table(comparison_rows(searches)))
    text = buffer.getvalue()
    assert "…" not in text and max(len(line) for line in text.splitlines()) <= 100
    for word in ("mixed", "ppo", "hip", "paper", "0 fwd", "-90 side", "180 back", "[kg m/s]", "[m/s]"):
        assert word in text, word
