"""Faults a campaign survives (issue 35): a worker killed mid-trial, a trial that raises, a
full disk. The campaign records what happened, loses no finished trial, and ``--resume``
completes it with rows identical to an uninterrupted run. A campaign killed with SIGKILL
leaves no process behind."""

from __future__ import annotations

import errno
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

from pushlab.campaign.run import CampaignInterruptedError, run_campaign
from pushlab.campaign.store import Store
from pushlab.trials.run import run_trial

CONFIG = {"name": "faults", "strategies": ["stance"], "settle_s": 2.0, "duration_s": 0.05,
          "pushes": [{"directions_deg": [0, 90, 180, -90], "impulses_kgms": [5, 10]}]}
"""Eight trials of about 2 s each: long enough that warm workers (which start with the
settled stance and the trial code imported) are still busy when a test kills one."""


def _config(path: Path, config: dict) -> Path:
    path.write_text(yaml.safe_dump(config))
    return path


def _rows(out: Path) -> pd.DataFrame:
    return pd.read_parquet(out / "trials.parquet")


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> pd.DataFrame:
    """The rows of the campaign run once, uninterrupted."""
    tmp = tmp_path_factory.mktemp("reference")
    run_campaign(_config(tmp / "c.yaml", CONFIG), tmp / "o", workers=1, show_progress=False)
    return _rows(tmp / "o")


def _journalled(out: Path) -> int:
    with sqlite3.connect(out / "journal.sqlite") as db:
        return db.execute("SELECT count(*) FROM trials").fetchone()[0]


def test_a_trial_that_raises_is_recorded_and_run_again_on_resume(tmp_path, monkeypatch,
                                                                 reference) -> None:
    failed: list[str] = []

    def flaky(spec):
        if not failed:
            failed.append(spec.trial_id)
            raise RuntimeError("transient")
        return run_trial(spec)

    monkeypatch.setattr("pushlab.engine.executor.run_trial", flaky)
    cfg, out = _config(tmp_path / "c.yaml", CONFIG), tmp_path / "o"
    first = run_campaign(cfg, out, workers=1, show_progress=False)
    assert first.errors == 1 and first.trials == len(reference)
    row = _rows(out).set_index("trial_id").loc[failed[0]]
    assert row["failure_reason"] == "error" and "transient" in row["error"]
    again = run_campaign(cfg, out, workers=1, resume=True, show_progress=False)
    assert again.errors == 0 and again.reused == len(reference) - 1
    pd.testing.assert_frame_equal(_rows(out), reference)


def test_a_full_disk_interrupts_keeping_every_finished_trial(tmp_path, monkeypatch, reference) -> None:
    put = Store.put
    calls = []

    def fill_up(self, spec, record):
        calls.append(spec.trial_id)
        if len(calls) >= 3:  # full from the third trial on
            raise sqlite3.OperationalError("database or disk is full")
        put(self, spec, record)

    monkeypatch.setattr(Store, "put", fill_up)
    cfg, out = _config(tmp_path / "c.yaml", CONFIG), tmp_path / "o"
    with pytest.raises(CampaignInterruptedError) as e:
        run_campaign(cfg, out, workers=1, show_progress=False)
    assert "\n" not in str(e.value) and "disk is full" in str(e.value) and "--resume" in str(e.value)
    assert _journalled(out) == 2 and not (out / "trials.parquet").exists()
    monkeypatch.setattr(Store, "put", put)
    store = Store(out / "journal.sqlite")
    assert any("disk is full" in what for what in store.incidents())
    store.close()
    run_campaign(cfg, out, workers=1, resume=True, show_progress=False)
    pd.testing.assert_frame_equal(_rows(out), reference)


def test_a_failed_output_write_keeps_the_journal_and_resume_writes_it(tmp_path, monkeypatch,
                                                                      reference) -> None:
    def no_space(*_args, **_kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(pd.DataFrame, "to_parquet", no_space)
    cfg, out = _config(tmp_path / "c.yaml", CONFIG), tmp_path / "o"
    with pytest.raises(CampaignInterruptedError, match="No space left"):
        run_campaign(cfg, out, workers=1, show_progress=False)
    assert _journalled(out) == len(reference)
    assert not any(p.name.startswith(".") for p in out.iterdir())  # no temporary left
    monkeypatch.undo()
    again = run_campaign(cfg, out, workers=1, resume=True, show_progress=False)
    assert again.reused == len(reference)
    pd.testing.assert_frame_equal(_rows(out), reference)


def _session(pid: int) -> list[tuple[int, int]]:
    """(pid, parent pid) of the live processes of the process group ``pid`` leads, but it."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) == pid:
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pid and fields[0] != "Z":
            found.append((int(entry.name), int(fields[1])))
    return found


def _start(cfg: Path, out: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "pushlab", "campaign", str(cfg), "--out", str(out),
                             "--workers", "2", *extra], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, env={**os.environ, "MUJOCO_GL": "egl"})


def _wait(condition, timeout_s: float) -> bool:
    t0 = time.monotonic()
    while not condition():
        if time.monotonic() - t0 > timeout_s:
            return False
        time.sleep(0.1)
    return True


def _workers(main_pid: int) -> list[int]:
    """The pool's workers: children of the forkserver, itself a child of the main process."""
    procs = _session(main_pid)
    servers = {pid for pid, parent in procs if parent == main_pid}
    return [pid for pid, parent in procs if parent in servers]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_a_killed_worker_and_a_killed_campaign_lose_nothing_and_leave_nothing(tmp_path, reference) -> None:
    """A worker killed mid-trial stops the campaign (exit 1, one line, the incident in the
    journal); its ``--resume`` killed with SIGKILL leaves no process 5 s later; a last
    ``--resume`` completes it with the rows of an uninterrupted run."""
    cfg, out = _config(tmp_path / "c.yaml", CONFIG), tmp_path / "o"
    proc = _start(cfg, out)
    try:
        assert _wait(lambda: len(_workers(proc.pid)) == 2, 120), _session(proc.pid)
        os.kill(_workers(proc.pid)[0], signal.SIGKILL)  # in its first trial, or starting it
        _, stderr = proc.communicate(timeout=120)
    finally:
        for pid, _ in _session(proc.pid):
            os.kill(pid, signal.SIGKILL)
    assert proc.returncode == 1, stderr
    assert "campaign interrupted: a worker process died" in stderr.strip().splitlines()[-1]
    store = Store(out / "journal.sqlite")
    assert any("worker process died" in what for what in store.incidents())
    store.close()

    proc = _start(cfg, out, "--resume")
    try:
        assert _wait(lambda: len(_workers(proc.pid)) == 2, 120), _session(proc.pid)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        killed = time.monotonic()
        assert _wait(lambda: not _session(proc.pid), 5.0), _session(proc.pid)
        print(f"no process left {time.monotonic() - killed:.2f} s after kill -9")
    finally:
        for pid, _ in _session(proc.pid):
            os.kill(pid, signal.SIGKILL)

    run_campaign(cfg, out, workers=1, resume=True, show_progress=False)
    pd.testing.assert_frame_equal(_rows(out), reference)
