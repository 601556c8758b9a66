"""Campaigns: config validation, plan, journal and resume after kill -9, engines giving the
same rows, the report's plots drawn from the campaign's rows."""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml
from PIL import Image

from pushlab.atomic import TEMPORARY_GLOB
from pushlab.campaign.config import CampaignError, ForceGrid, parse_config
from pushlab.campaign.plan import make_plan
from pushlab.campaign.run import run_campaign
from pushlab.campaign.store import JOURNAL
from pushlab.engine.logs import boundary_ids
from pushlab.search.success_map import rows_digest
from pushlab.trials.run import TrialResult
from pushlab.trials.spec import TrialSpec

SMALL = {
    "name": "small",
    "strategies": ["stance"],
    "settle_s": 2.0,
    "logging": "failures",
    "pushes": [
        {"directions_deg": [0, 180], "impulses_kgms": [5, 25]},
        {"maxpush": {"directions_deg": [180], "tol_kgms": 5.0, "grid_kgms": 10.0}},
        {"force_grid": {"fx_n": {"start": 0, "stop": 100, "step": 100},
                        "fy_n": {"start": 0, "stop": 0, "step": 50}}},
    ],
}
RECORD_COLUMNS = ["trial_id", "strategy", "direction_deg", "force_n", "impulse_kgms",
                  "recovered", "failure_reason", "steps_taken", "time_to_settle_s",
                  "com_vel_at_push_end_x_mps", "com_vel_at_push_end_y_mps",
                  "max_foot_displacement_m", "touchdowns", "entry"]


def _write(path: Path, config: dict) -> Path:
    path.write_text(yaml.safe_dump(config, sort_keys=False))
    return path


def _cli(*args: str, **kwargs: object) -> subprocess.CompletedProcess:
    env = {**os.environ, "MUJOCO_GL": "egl"}
    return subprocess.run([sys.executable, "-m", "pushlab", *args], capture_output=True,
                          text=True, env=env, timeout=120, **kwargs)


def _rows(out: Path) -> pd.DataFrame:
    return pd.read_parquet(out / "trials.parquet")


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The small campaign, uninterrupted, in this process (one worker)."""
    root = tmp_path_factory.mktemp("ref")
    run_campaign(_write(root / "small.yaml", SMALL), root / "out", workers=1, show_progress=False)
    return root / "out"


@pytest.mark.parametrize(("change", "named"), [
    ({"colour": "red"}, ["colour"]),
    ({"pushes": [{"directions_deg": [0], "impulses_kgms": [5, -5]}]},
     ["pushes[0].impulses_kgms[1]", "-5"]),
    ({"strategies": ["stance", "flail"]}, ["strategies[1]", "flail"]),
])
def test_malformed_config_exits_2_naming_key_and_value_and_writes_nothing(
        tmp_path: Path, change: dict, named: list[str]) -> None:
    config = _write(tmp_path / "bad.yaml", {**SMALL, **change})
    out = tmp_path / "out"
    res = _cli("campaign", str(config), "--out", str(out))
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and all(n in lines[0] for n in named), res.stderr
    assert "Traceback" not in res.stderr and res.stdout == ""
    assert not out.exists()


@pytest.mark.parametrize(("change", "named"), [
    ({"variants": ["giant"]}, "variants[0]"),
    ({"logging": "some"}, "logging"),
    ({"duration_s": "long"}, "duration_s"),
    ({"seeds": [1.5]}, "seeds[0]"),
    ({"pushes": [{"maxpush": {"directions_deg": [0], "tol_kgms": 0}}]}, "pushes[0].maxpush.tol_kgms"),
    ({"pushes": [{"force_grid": {"fx_n": {"start": 0, "stop": 1, "step": -1},
                                 "fy_n": {"start": 0, "stop": 1, "step": 1}}}]},
     "pushes[0].force_grid.fx_n.step"),
    ({"pushes": [{"directions_deg": [0]}]}, "impulses_kgms"),
    ({"also_push": [{"start_s": -1, "direction_deg": 90, "impulse_kgms": 30}]}, "also_push[0].start_s"),
    ({"also_push": [{"start_s": 1, "direction_deg": 90}]}, "also_push[0]"),
    ({"also_push": {"start_s": 1}}, "also_push"),
])
def test_config_errors_name_the_key(change: dict, named: str) -> None:
    with pytest.raises(CampaignError, match=named.replace("[", r"\[").replace("]", r"\]")):
        parse_config({**SMALL, **change})


def test_plan_expands_entries_in_order_once() -> None:
    config = parse_config({**SMALL, "strategies": ["stance", "ankle"], "seeds": [0, 1]})
    plan = make_plan(config)
    assert len(plan.trials) == 2 * 2 * (4 + 2) and len(plan.searches) == 2 * 2
    assert len({t.spec.trial_id for t in plan.trials}) == len(plan.trials)
    first = plan.trials[0].spec
    assert (first.strategy, first.push.direction_deg, first.push.impulse_kgms, first.seed) == \
        ("stance", 0, 5, 0) and first.settle_s == 2.0
    grid = [t.spec.push for t in plan.trials if t.entry == 2]
    assert isinstance(config.pushes[2], ForceGrid)
    assert {(p.direction_deg, p.force_n) for p in grid} == {(0.0, 0.0), (0.0, 100.0)}
    assert make_plan(config) == plan


def test_boundary_is_a_neighbour_with_the_opposite_outcome() -> None:
    def rec(i: str, d: float, imp: float, ok: bool) -> dict:
        return {"trial_id": i, "model_variant": "nominal", "strategy": "ankle", "seed": 0,
                "push_kind": "force", "duration_s": 0.2, "direction_deg": d,
                "impulse_kgms": imp, "recovered": ok, "failure_reason": None if ok else "x"}
    records = [rec("a", 0, 5, True), rec("b", 0, 10, True), rec("c", 0, 15, False),
               rec("d", 0, 20, False), rec("e", 360, 12, True), rec("f", 90, 5, False)]
    assert boundary_ids(records) == ["c", "e"]


def test_two_workers_give_the_rows_of_one(reference: Path, tmp_path: Path) -> None:
    result = run_campaign(_write(tmp_path / "small.yaml", SMALL), tmp_path / "out", workers=2,
                          show_progress=False)
    pd.testing.assert_frame_equal(_rows(tmp_path / "out"), _rows(reference))
    assert result.trials == len(_rows(reference)) and result.reused == 0


def test_killed_campaign_resumes_with_every_trial_once(reference: Path, tmp_path: Path) -> None:
    config, out = _write(tmp_path / "small.yaml", SMALL), tmp_path / "out"
    total = len(_rows(reference))
    env = {**os.environ, "MUJOCO_GL": "egl"}
    proc = subprocess.Popen([sys.executable, "-m", "pushlab", "campaign", str(config), "--out",
                             str(out), "--workers", "2"], env=env, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def journalled() -> int:
        try:
            with sqlite3.connect(f"file:{out / JOURNAL}?mode=ro", uri=True) as db:
                return db.execute("SELECT count(*) FROM trials").fetchone()[0]
        except sqlite3.Error:
            return 0

    deadline = time.monotonic() + 90
    while journalled() < 3 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    at_kill = journalled()
    assert 3 <= at_kill < total, f"killed with {at_kill} of {total} trials journalled"
    assert not (out / "trials.parquet").exists()
    res = _cli("campaign", str(config), "--out", str(out), "--workers", "2", "--resume", "--json")
    assert res.returncode == 0, res.stderr
    rows = _rows(out)
    assert rows["trial_id"].is_unique and len(rows) == total
    pd.testing.assert_frame_equal(rows[RECORD_COLUMNS], _rows(reference)[RECORD_COLUMNS])
    assert json.loads(res.stdout)["reused"] >= at_kill
    failed = rows[~rows["recovered"]]
    for trial_id in failed["trial_id"]:
        assert len(list((out / "logs").glob(f"*_{trial_id}.mcap"))) == 1
        assert len(list((out / "logs").glob(f"*_{trial_id}.rrd"))) == 1
    assert not list((out / "logs").glob(TEMPORARY_GLOB))  # a killed worker's are removed
    assert len(list((out / "logs").glob("*.mcap"))) == len(failed)


def test_out_dir_must_be_empty_without_resume(reference: Path, tmp_path: Path) -> None:
    config = _write(tmp_path / "small.yaml", SMALL)
    with pytest.raises(CampaignError, match="not empty"):
        run_campaign(config, reference, show_progress=False)
    changed = _write(tmp_path / "changed.yaml", {**SMALL, "settle_s": 3.0})
    with pytest.raises(CampaignError, match="settle_s"):
        run_campaign(changed, reference, resume=True, show_progress=False)


def test_resume_of_a_finished_campaign_runs_nothing(reference: Path, tmp_path: Path) -> None:
    before = _rows(reference)
    result = run_campaign(_write(tmp_path / "small.yaml", SMALL), reference, workers=1,
                          resume=True, show_progress=False)
    assert result.reused == result.trials == len(before)
    pd.testing.assert_frame_equal(_rows(reference), before)


def test_report_plots_come_from_the_campaign_rows(reference: Path) -> None:
    rows = _rows(reference)
    report = (reference / "report.md").read_text()
    plots = sorted((reference / "plots").glob("*.png"))
    assert [p.name for p in plots] == ["nominal_stance_force_grid.png", "nominal_stance_impulse.png"]
    for plot in plots:
        assert f"plots/{plot.name}" in report
        part = rows[rows["entry"] == 2] if "force_grid" in plot.name else rows[rows["entry"] != 2]
        meta = Image.open(plot).text
        assert meta["pushlab_points"] == str(len(part))
        assert meta["pushlab_recovered"] == str(int(part["recovered"].sum()))
        assert meta["pushlab_trial_ids_sha256"] == rows_digest(list(part["trial_id"]))
    assert "| nominal | stance | 180 |" in report and "Max-push searches" in report


def test_a_trial_that_raises_is_recorded_and_the_campaign_goes_on(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import pushlab.engine.executor as ex

    real = ex.run_trial

    def flaky(spec: TrialSpec) -> TrialResult:
        if spec.push.impulse_kgms > 10:
            raise RuntimeError("solver exploded")
        return real(spec)

    monkeypatch.setattr(ex, "run_trial", flaky)
    config = {"name": "flaky", "strategies": ["stance"], "settle_s": 2.0,
              "pushes": [{"directions_deg": [0], "impulses_kgms": [5, 20]}]}
    result = run_campaign(_write(tmp_path / "c.yaml", config), tmp_path / "out", workers=1,
                          show_progress=False)
    rows = _rows(tmp_path / "out")
    assert rows["failure_reason"].iloc[1] == "error" and rows["failure_reason"].iloc[0] != "error"
    assert pd.isna(rows["error"].iloc[0])
    assert "RuntimeError: solver exploded" in rows["error"].iloc[1]
    assert result.errors == 1 and result.trials == 2


def test_ray_engine_gives_the_rows_of_local(reference: Path, tmp_path: Path) -> None:
    pytest.importorskip("ray")
    run_campaign(_write(tmp_path / "small.yaml", SMALL), tmp_path / "out", workers=2,
                 engine="ray", show_progress=False)
    pd.testing.assert_frame_equal(_rows(tmp_path / "out"), _rows(reference))


def _spin(n: int) -> int:
    return sum(range(n))


def _step_model(n: int) -> float:
    """Raw MuJoCo stepping of the nominal humanoid (no controller), the trials' own load."""
    import mujoco

    from pushlab.model.builder import load

    model = load("nominal")[0]
    data = mujoco.MjData(model)
    for _ in range(n):
        mujoco.mj_step(model, data)
    return float(data.time)


def _machine_scaling(job=_spin, n: int = 30_000_000) -> float:
    """How much faster two processes do two CPU-bound jobs than one process (2.0 = two free
    cores): the ceiling of any 2-worker speed-up measured now."""
    import multiprocessing as mp

    t0 = time.perf_counter()
    job(n), job(n)
    one = time.perf_counter() - t0
    with mp.get_context("fork").Pool(2) as pool:
        t0 = time.perf_counter()
        pool.map(job, [n, n])
        two = time.perf_counter() - t0
    return one / two


@pytest.mark.slow
def test_two_workers_are_faster_than_one(tmp_path: Path) -> None:
    """Benchmark (issue target: 2 workers >= 1.7x one; PUSHLAB_MIN_SPEEDUP overrides). Prints
    the machine's own 2-process scaling beside it: another load on the cores lowers both."""
    config = _write(tmp_path / "bench.yaml", {
        "name": "bench", "strategies": ["stance", "ankle"],
        "pushes": [{"directions_deg": [0, -45, -90, -135, 180], "impulses_kgms": [5, 15, 25]}]})
    elapsed = {}
    for workers in (1, 2):
        t0 = time.perf_counter()
        run_campaign(config, tmp_path / f"w{workers}", workers=workers, show_progress=False)
        elapsed[workers] = time.perf_counter() - t0
    pd.testing.assert_frame_equal(_rows(tmp_path / "w1"), _rows(tmp_path / "w2"))
    ratio = elapsed[1] / elapsed[2]
    print(f"\n1 worker {elapsed[1]:.1f} s, 2 workers {elapsed[2]:.1f} s, ratio {ratio:.2f}; "
          f"machine 2-process scaling now: pure Python {_machine_scaling():.2f}, "
          f"raw MuJoCo stepping {_machine_scaling(_step_model, 20_000):.2f}")
    assert ratio >= float(os.environ.get("PUSHLAB_MIN_SPEEDUP", "1.7"))
