"""Nothing lost, nothing silently wrong (issue 35): each defect a careful user found, now a
one-line refusal (exit 2, every existing file untouched) or the right physics."""

from __future__ import annotations

import math
import os
import re
import sqlite3
from pathlib import Path

import numpy as np
import pytest
import yaml
from cli_in_process import assert_one_line_exit_2, run_cli
from hypothesis import given
from hypothesis import strategies as st
from mcap.writer import Writer

from pushlab.atomic import TEMPORARY_GLOB, atomic_path, remove_leftovers, write_text
from pushlab.campaign.config import parse_config
from pushlab.model.params import variant_params
from pushlab.search import bounds
from pushlab.search.limits import lipm_bound
from pushlab.sim.outcome import Trace, classify
from pushlab.sim.push import PushSpec, step_share
from pushlab.trials.run import run_trial
from pushlab.trials.spec import TrialSpec
from pushlab.validate import InputError, normalised_deg, parse_yaml

DT_S = variant_params("nominal").timestep_s


def _mcap(path: Path, messages: int = 5) -> Path:
    with path.open("wb") as f:
        w = Writer(f)
        w.start()
        channel = w.register_channel("/t", "json", w.register_schema("s", "jsonschema", b"{}"))
        for i in range(messages):
            w.add_message(channel, log_time=i, data=b"{}", publish_time=i)
        w.finish()
    return path


# -- recover-mcap -------------------------------------------------------------------------


def test_recover_mcap_refuses_the_same_file_as_source_and_destination(tmp_path) -> None:
    log = _mcap(tmp_path / "log.mcap")
    before = log.read_bytes()
    os.symlink(log, tmp_path / "link.mcap")
    for dst in (log, tmp_path / "." / "log.mcap", tmp_path / "link.mcap"):
        assert_one_line_exit_2(run_cli("recover-mcap", str(log), str(dst)), "is SRC")
    assert log.read_bytes() == before


@pytest.mark.parametrize("content", [b"name: x\nstrategies: [ankle]\n", b"", os.urandom(4096),
                                     b"plain text\n" * 50])
def test_recover_mcap_refuses_a_source_that_is_not_mcap(tmp_path, content: bytes) -> None:
    src = tmp_path / "src.bin"
    src.write_bytes(content)
    old = _mcap(tmp_path / "old.mcap", 3)
    before = old.read_bytes()
    assert_one_line_exit_2(run_cli("recover-mcap", str(src), str(old)), "not an MCAP file")
    assert_one_line_exit_2(run_cli("recover-mcap", str(src), str(tmp_path / "new.mcap")),
                           "not an MCAP file")
    assert old.read_bytes() == before and not (tmp_path / "new.mcap").exists()


def test_recover_mcap_keeps_the_messages_before_the_cut(tmp_path) -> None:
    full = _mcap(tmp_path / "full.mcap", 200)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(full.read_bytes()[: full.stat().st_size // 2])
    run = run_cli("recover-mcap", str(cut), str(tmp_path / "fixed.mcap"))
    assert run.code == 0, run.stderr
    assert "recovered" in run.stderr and (tmp_path / "fixed.mcap").read_bytes().startswith(b"\x89MCAP0")


# -- the push: at least one physics step, and exactly the impulse asked for ----------------


def test_a_push_shorter_than_one_physics_step_is_refused() -> None:
    assert_one_line_exit_2(run_cli("trial", "--strategy", "ankle", "--impulse", "100",
                                   "--duration", "0.0004"), "--duration", "one physics step", "0.0004")


@given(start_steps=st.integers(0, 400), offset=st.floats(0.0, 1.0),
       duration_s=st.floats(DT_S, 0.5))
def test_the_steps_shares_add_up_to_the_push_duration(start_steps: int, offset: float,
                                                       duration_s: float) -> None:
    push = PushSpec(0.0, 1.0, duration_s, start_s=(start_steps + offset) * DT_S)
    shares = [step_share(push, k * DT_S, DT_S) for k in range(round((push.end_s + 1.0) / DT_S))]
    assert sum(shares) * DT_S == pytest.approx(duration_s, rel=1e-9, abs=1e-12)
    assert all(0.0 <= s <= 1.0 for s in shares)


@pytest.mark.parametrize("duration_s", [0.0015, 0.0037, 0.0191])
def test_a_push_of_partial_steps_delivers_the_requested_impulse(duration_s: float) -> None:
    """1.5 ms once gave 0.67x the impulse (one whole step); the CoM now gains ΔP / M."""
    impulse = 10.0
    result = run_trial(TrialSpec("stance", PushSpec(0.0, impulse / duration_s, duration_s), settle_s=0.05))
    assert result.record["delivered_impulse_kgms"] == pytest.approx(impulse, rel=1e-9)
    gained = result.record["com_vel_at_push_end_mps"][0] * result.record["total_mass_kg"]
    assert gained == pytest.approx(impulse, rel=0.05)


def test_whole_step_pushes_are_unchanged() -> None:
    """A 0.2 s push on the step grid covers its 200 steps at full force and no other."""
    push = PushSpec(0.0, 100.0, 0.2)
    shares = np.array([step_share(push, k * DT_S, DT_S) for k in range(1000)])
    assert set(np.unique(shares)) == {0.0, 1.0} and int(shares.sum()) == 200
    assert shares[200] == 1.0 and shares[199] == 0.0 and shares[400] == 0.0


# -- bounds on every number, one line each -------------------------------------------------


@pytest.mark.parametrize(("args", "named"), [
    (["--impulse", "1e308"], ["--impulse", "capturability limit"]),
    (["--impulse", "10", "--duration", "1e-320"], ["--duration", "one physics step"]),
    (["--impulse", "5", "--duration", "1e300"], ["--duration", "judging time"]),
    (["--impulse", "5", "--duration", "1e7"], ["--duration", "judging time"]),
    (["--force", "1e9"], ["--force"]),
    (["--impulse", "nan"], ["--impulse"]),
    (["--impulse", "5", "--settle", "1e9"], ["--settle"]),
    (["--impulse", "5", "--noise", "inf"], ["--noise"]),
])
def test_absurd_trial_numbers_exit_2_with_one_line(args: list[str], named: list[str], monkeypatch) -> None:
    monkeypatch.setattr("pushlab.trials.run.run_trial", _must_not_run)
    assert_one_line_exit_2(run_cli("trial", "--strategy", "ankle", *args), *named)


def _must_not_run(*_args, **_kwargs):
    raise AssertionError("the trial ran (its input was accepted)")


def test_the_impulse_ceiling_is_three_times_the_n_step_capturability_limit() -> None:
    limit = max(lipm_bound(d, steps=None)["instant_impulse_kgms"] for d in range(0, 360, 15))
    assert bounds.impulse_ceiling_kgms("nominal") == pytest.approx(3.0 * limit)
    assert limit > lipm_bound(0, steps=0)["instant_impulse_kgms"]  # steps capture more


def test_help_states_the_bounds() -> None:
    text = " ".join(re.sub("[│╭╮╰╯─]", " ", run_cli("trial", "--help").stdout).split())
    for phrase in ("one physics step", "judging time", "capturability limit", "(-180, 180]",
                   f"<= {bounds.MAX_SETTLE_S:g}"):
        assert phrase in text


@pytest.mark.parametrize(("given_deg", "normalised"), [
    (1e9, -80.0), (190.0, -170.0), (-180.0, 180.0), (540.0, 180.0), (370.1, 10.1), (-45.0, -45.0),
    (1e308, -64.0)])
def test_directions_are_normalised_to_the_half_open_circle(given_deg: float, normalised: float) -> None:
    assert normalised_deg(given_deg) == pytest.approx(normalised, abs=1e-9)


@given(st.floats(allow_nan=False, allow_infinity=False))
def test_every_finite_direction_normalises_into_range(angle_deg: float) -> None:
    x = normalised_deg(angle_deg)
    assert -180.0 < x <= 180.0
    assert math.isclose(math.cos(math.radians(x)), math.cos(math.radians(angle_deg % 360.0)), abs_tol=1e-6)


def test_a_trial_records_its_direction_normalised(monkeypatch) -> None:
    seen = []

    def capture(spec):
        seen.append(spec)
        _must_not_run()

    monkeypatch.setattr("pushlab.trials.run.run_trial", capture)
    run_cli("trial", "--impulse", "5", "--direction", "1e9")
    assert seen[0].push.direction_deg == -80.0


# -- configs --------------------------------------------------------------------------------


def test_yaml_floats_without_a_dot_are_numbers() -> None:
    assert parse_yaml("[1e-6, 1E+3, 2.5e-1, 10, .5, 1e]", "x") == [1e-6, 1000.0, 0.25, 10, 0.5, "1e"]
    config = parse_config(yaml.safe_load("{name: t, strategies: [stance], pushes: "
                                         "[{directions_deg: [0], impulses_kgms: [0]}]}")
                          | {"init_noise_rad": parse_yaml("1e-6", "x")})
    assert config.init_noise_rad == 1e-6


def test_a_config_that_is_not_utf8_is_refused(tmp_path) -> None:
    config = _mcap(tmp_path / "t.mcap")
    run = run_cli("campaign", str(config), "--out", str(tmp_path / "o5"))
    assert_one_line_exit_2(run, "not UTF-8", "t.mcap")
    assert not (tmp_path / "o5").exists()


CAMPAIGN = {"name": "h", "strategies": ["stance"], "settle_s": 0.05, "duration_s": 0.02,
            "pushes": [{"directions_deg": [0], "impulses_kgms": [1.0]}]}


def _campaign(tmp_path: Path, **changes) -> Path:
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(CAMPAIGN | changes))
    return path


@pytest.mark.parametrize(("pushes", "named"), [
    ([{"directions_deg": [0], "impulses_kgms": [1.0e308]}], "impulses_kgms[0]"),
    ([{"maxpush": {"directions_deg": [0], "max_kgms": 1e6}}], "max_kgms"),
    ([{"force_grid": {"fx_n": {"start": 0, "stop": 1e9, "step": 1e8},
                      "fy_n": {"start": 0, "stop": 0, "step": 1}}}], "force_grid"),
    ([{"force_grid": {"fx_n": {"start": 0, "stop": 1, "step": 1e-300},
                      "fy_n": {"start": 0, "stop": 0, "step": 1}}}], "fx_n.step"),
])
def test_absurd_campaign_pushes_exit_2_before_any_folder(tmp_path, pushes, named: str) -> None:
    run = run_cli("campaign", str(_campaign(tmp_path, pushes=pushes)), "--out", str(tmp_path / "o"))
    assert_one_line_exit_2(run, named)
    assert not (tmp_path / "o").exists()


def test_a_campaign_with_an_absurd_direction_runs_it_normalised(tmp_path) -> None:
    cfg = _campaign(tmp_path, pushes=[{"directions_deg": [1.0e308], "impulses_kgms": [1.0]}])
    run = run_cli("campaign", str(cfg), "--out", str(tmp_path / "o"), "--workers", "1", "--json")
    assert run.code == 0, run.stderr
    assert sorted(p.name for p in (tmp_path / "o").iterdir()) == [
        "campaign.yaml", "journal.sqlite", "plots", "report.md", "trials.parquet"]
    assert yaml.safe_load((tmp_path / "o" / "campaign.yaml").read_text())["pushes"][0][
        "directions_deg"] == [-64.0]


def test_resume_on_a_truncated_journal_is_refused_with_one_line(tmp_path) -> None:
    out = tmp_path / "o"
    out.mkdir()
    config = parse_config(CAMPAIGN)
    (out / "campaign.yaml").write_text(yaml.safe_dump(config.to_dict(), sort_keys=False))
    db = sqlite3.connect(out / "journal.sqlite")
    db.execute("CREATE TABLE trials (trial_id TEXT PRIMARY KEY, spec_json TEXT, record_json TEXT)")
    db.executemany("INSERT INTO trials VALUES (?, ?, ?)", [(str(i), "{}", "x" * 3000) for i in range(40)])
    db.commit()
    db.close()
    data = (out / "journal.sqlite").read_bytes()
    (out / "journal.sqlite").write_bytes(data[: len(data) // 3])
    before = (out / "journal.sqlite").read_bytes()
    run = run_cli("campaign", str(_campaign(tmp_path)), "--out", str(out), "--resume")
    assert_one_line_exit_2(run, "journal.sqlite", "corrupt")
    assert (out / "journal.sqlite").read_bytes() == before


# -- the verdict: no stepping foot without a step, no touchdowns in a fall ---------------------


def _trace(left_down: np.ndarray, right_down: np.ndarray, pelvis_z: np.ndarray) -> Trace:
    n = len(left_down)
    steps = np.concatenate([np.flatnonzero(left_down), np.flatnonzero(right_down)])
    sides = np.concatenate([np.zeros(int(left_down.sum()), int), np.ones(int(right_down.sum()), int)])
    return Trace(time_s=np.arange(n) * DT_S, pelvis_z_m=pelvis_z, com_vel_mps=np.zeros((n, 3)),
                 torso_up_z=np.ones(n), sole_pos_m=np.zeros((n, 2, 3)), contact_step=steps,
                 contact_foot_side=sides, push_start_s=0.0, push_end_s=0.2,
                 standing_pelvis_z_m=1.0, in_place=True, unstable=False)


def test_feet_thrown_off_the_floor_together_are_not_steps() -> None:
    down = np.ones(1000, bool)
    down[300:400] = False  # both feet in the air for 0.1 s
    outcome = classify(_trace(down, down.copy(), np.ones(1000)))
    assert outcome.steps_taken == 0 and outcome.stepping_foot is None and not outcome.touchdowns
    assert outcome.failure_reason == "stepped"


def test_touchdowns_after_the_fall_do_not_count() -> None:
    left, right, pelvis = np.ones(1000, bool), np.ones(1000, bool), np.ones(1000)
    pelvis[500:] = 0.5  # fallen from 0.5 s
    right[600:700] = False  # a foot lifts and lands on the floor while lying there
    outcome = classify(_trace(left, right, pelvis))
    assert outcome.failure_reason == "pelvis_low"
    assert outcome.steps_taken == 0 and outcome.stepping_foot is None


def test_a_step_before_the_fall_still_counts() -> None:
    left, right, pelvis = np.ones(1000, bool), np.ones(1000, bool), np.ones(1000)
    right[300:400] = False
    pelvis[600:] = 0.5
    outcome = classify(_trace(left, right, pelvis))
    assert outcome.steps_taken == 1 and outcome.stepping_foot == "right"


def test_a_failed_in_place_trial_that_fell_names_no_stepping_foot() -> None:
    record = run_trial(TrialSpec("ankle", PushSpec(0.0, 500.0, 0.2), settle_s=2.0)).record
    assert not record["recovered"] and record["failure_reason"] in ("pelvis_low", "non_foot_contact")
    assert record["steps_taken"] == len(record["touchdowns"]) == 0
    assert record["stepping_foot"] is None


# -- output paths: checked before any work, existing files of another kind kept --------------


def test_an_output_under_a_file_is_refused_before_the_trial_runs(tmp_path, monkeypatch) -> None:
    monkeypatch.setattr("pushlab.trials.run.run_trial", _must_not_run)
    good = tmp_path / "good.yaml"
    good.write_text("name: keep me\n")
    for args in (["trial", "--impulse", "5", "--mcap", f"{good}/t.mcap"],
                 ["trial", "--impulse", "5", "--rrd", f"{good}/t.rrd"],
                 ["campaign", str(_campaign(tmp_path)), "--out", f"{good}/sub"],
                 ["rl", "train", "--config", "configs/ppo.yaml", "--out", f"{good}/sub"],
                 ["refine", "configs/refine_single.yaml", "--out", f"{good}/sub"]):
        assert_one_line_exit_2(run_cli(*args), "is a file, not a folder")
    assert good.read_text() == "name: keep me\n"


def test_an_existing_file_of_another_kind_is_kept_unless_overwrite(tmp_path, monkeypatch) -> None:
    good = tmp_path / "good.yaml"
    good.write_text("name: keep me\n")
    monkeypatch.setattr("pushlab.trials.run.run_trial", _must_not_run)
    assert_one_line_exit_2(run_cli("trial", "--impulse", "5", "--mcap", str(good)), "not an MCAP file",
                           "--overwrite")
    assert_one_line_exit_2(run_cli("plot-controls", "policies/single-step.json", "--out", str(good)),
                           "not a PNG image")
    assert good.read_text() == "name: keep me\n"
    ran = run_cli("trial", "--impulse", "5", "--mcap", str(good), "--overwrite")
    assert isinstance(ran.escaped, AssertionError)  # accepted: it went on to run the trial


# -- atomic writes --------------------------------------------------------------------------


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path) -> None:
    path = write_text(tmp_path / "report.md", "old")
    with pytest.raises(RuntimeError), atomic_path(path) as tmp:
        tmp.write_text("half")
        raise RuntimeError("killed")
    assert path.read_text() == "old" and sorted(os.listdir(tmp_path)) == ["report.md"]


def test_atomic_files_get_the_mode_a_plain_write_gives(tmp_path) -> None:
    plain = tmp_path / "plain"
    plain.write_text("x")
    assert write_text(tmp_path / "atomic", "x").stat().st_mode == plain.stat().st_mode


def test_input_errors_name_the_key() -> None:
    with pytest.raises(InputError, match=r"pushes\[0\].directions_deg\[0\]"):
        parse_config(CAMPAIGN | {"pushes": [{"directions_deg": ["north"], "impulses_kgms": [1]}]})


def test_a_refinement_normalises_its_max_push_directions(tmp_path) -> None:
    from pushlab.search.refine import load_refine_config

    path = tmp_path / "r.yaml"
    path.write_text("strategy: single-step\ntable: t\ndomains: d\nfx_n: {start: 0, stop: 1, step: 1}\n"
                    "fy_n: {start: 0, stop: 1, step: 1}\nmaxpush_directions_deg: [0, 270, -540]\n")
    assert load_refine_config(path).maxpush_directions_deg == (0.0, -90.0, 180.0)


def test_a_killed_writers_temporary_is_found_and_removed(tmp_path: Path) -> None:
    """What a SIGKILLed writer leaves (its hidden temporary) is removed on resume; the
    finished files beside it stay."""
    with pytest.raises(RuntimeError), atomic_path(tmp_path / "trial.mcap") as tmp:
        tmp.write_bytes(b"half")
        left = tmp.with_name(tmp.name.replace(".trial.", ".other."))
        left.write_bytes(b"half")  # as if its writer had been killed
        raise RuntimeError("writer fails")
    (tmp_path / "done.mcap").write_bytes(b"whole")
    assert [p.name for p in tmp_path.glob(TEMPORARY_GLOB)] == [left.name]
    assert remove_leftovers(tmp_path) == 1
    assert [p.name for p in tmp_path.iterdir()] == ["done.mcap"]
