"""Rerun logging: a stepping trial's .rrd verifies, loads back with RrdReader and draws the
balance where the physics puts it (CoM on the ground, push arrow outside the body, solid
shapes, phases as states, the verdict in the name and the log)."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow.compute as pc
import pytest
from rerun.chunk import RrdReader
from rerun.components import FillMode

from pushlab.log.balance import drawn_steps
from pushlab.log.geometry import inside_body, shapes
from pushlab.log.push_arrow import PUSH_GAP_M
from pushlab.log.rerun_log import SPATIAL_RATE_HZ, recording_name, rrd_entity_paths, write_rrd
from pushlab.log.style import MARKER_Z_M
from pushlab.sim.push import PushSpec
from pushlab.trials.run import TrialResult, run_trial
from pushlab.trials.spec import TrialSpec

RERUN_CLI = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))


@pytest.fixture(scope="module")
def rrd(tmp_path_factory: pytest.TempPathFactory) -> tuple[TrialResult, Path]:
    """A forward push the single step recovers from (one touchdown)."""
    res = run_trial(TrialSpec("single-step", PushSpec(direction_deg=0, force_n=300.0)))
    assert res.record["recovered"] and res.record["steps_taken"] == 1
    return res, write_rrd(tmp_path_factory.mktemp("rrd") / "trial.rrd", res)


def _chunks(path: Path, entity: str, static: bool = False) -> list:
    return [c.to_record_batch() for c in RrdReader(path).stream().filter(content=entity)
            .to_chunks() if c.is_static == static]


def _rows(path: Path, entity: str, column: str) -> list:
    """Per logged row of a temporal entity: the column's value (a list per row)."""
    return [row for batch in _chunks(path, entity) for row in batch.column(column).to_pylist()]


def test_rrd_holds_the_design_entities(rrd: tuple) -> None:
    _, path = rrd
    paths = rrd_entity_paths(path)
    assert {"world/com", "world/cop", "world/support_polygon", "world/capture_point",
            "world/push", "world/floor", "world/bodies/pelvis", "world/grf", "world/com_trail",
            "world/follow", "world/footsteps/actual", "phase", "events"} <= paths
    assert any(p.startswith("world/bodies/left_foot/") for p in paths)
    assert {"metrics/torque/hip", "metrics/com_speed", "metrics/stability_margin/margin"} <= paths


def test_recording_verifies_with_the_rerun_cli(rrd: tuple) -> None:
    _, path = rrd
    if not Path(RERUN_CLI).exists():
        pytest.skip("no rerun CLI")
    run = subprocess.run([RERUN_CLI, "rrd", "verify", str(path)], capture_output=True,
                         text=True, timeout=60)
    assert run.returncode == 0, run.stderr


def test_recording_identity_name_and_blueprint(rrd: tuple) -> None:
    res, path = rrd
    reader = RrdReader(path)
    (store,) = reader.recordings()
    assert (store.application_id, store.recording_id) == ("pushlab", res.spec.trial_id)
    assert reader.blueprints()
    assert recording_name(res) == (f"single-step 300 N toward 0 deg: recovered "
                                   f"({res.spec.trial_id})")
    (outcome,) = _chunks(path, "/__properties/outcome", static=True)
    assert outcome.column("recovered").to_pylist() == [[True]]


def test_poses_decimated_and_push_arrow_only_during_push(rrd: tuple) -> None:
    res, path = rrd
    duration = res.episode.time_s[-1]
    (poses,) = _chunks(path, "/world/bodies/pelvis")
    assert poses.num_rows == pytest.approx(duration * SPATIAL_RATE_HZ, abs=2)
    (push,) = _chunks(path, "/world/push")
    shown = sum(pc.list_value_length(push.column("Arrows3D:vectors")).to_pylist())
    assert shown == round(res.spec.push.duration_s * SPATIAL_RATE_HZ)


def test_push_arrow_head_ends_just_outside_the_body(rrd: tuple) -> None:
    res, path = rrd
    ep = res.episode
    solids = [s for s in shapes(res.spec.variant) if s.kind != "plane"]
    (push,) = _chunks(path, "/world/push")
    times = push.column("sim_time").to_numpy().astype("int64") / 1e9
    for t, origins, vectors in zip(times, push.column("Arrows3D:origins").to_pylist(),
                                   push.column("Arrows3D:vectors").to_pylist(), strict=True):
        if not vectors:
            continue
        k = int(np.searchsorted(ep.time_s, t - 1e-9))
        head = np.add(origins[0], vectors[0])
        unit = np.asarray(vectors[0]) / np.linalg.norm(vectors[0])
        assert unit == pytest.approx(ep.push_force_n[k] / np.linalg.norm(ep.push_force_n[k]),
                                     abs=1e-6)
        along = np.array([head + s * unit for s in np.linspace(-0.3, 3 * PUSH_GAP_M, 40)])
        inside = inside_body(along, ep.xpos[k], ep.xquat[k], ep.info.body_names, solids)
        assert not inside[along @ unit <= head @ unit].any()  # the whole arrow is outside
        assert inside.any()  # and the body starts within 3 gaps of its head


def test_limbs_are_solid(rrd: tuple) -> None:
    _, path = rrd
    (thigh,) = _chunks(path, "/world/bodies/left_thigh/left_thigh_geom", static=True)
    assert thigh.column("Capsules3D:fill_mode").to_pylist() == [[FillMode.Solid.value]]
    (pelvis,) = _chunks(path, "/world/bodies/pelvis/pelvis_geom", static=True)
    assert pelvis.column("Boxes3D:fill_mode").to_pylist() == [[FillMode.Solid.value]]


def test_com_marker_is_the_ground_projection(rrd: tuple) -> None:
    res, path = rrd
    ep = res.episode
    marks = np.array([row[0] for row in _rows(path, "/world/com", "Points3D:positions")])
    steps = drawn_steps(ep, SPATIAL_RATE_HZ)
    assert marks[:, :2] == pytest.approx(ep.com_m[steps, :2], abs=1e-5)
    assert marks[:, 2] == pytest.approx(MARKER_Z_M["com"])
    follow = np.array([row[0] for row in _rows(path, "/world/follow",
                                               "Transform3D:translation")])
    assert follow[:, :2] == pytest.approx(ep.xpos[steps, ep.info.pelvis_body, :2], abs=1e-5)


def test_phase_is_a_state_track_of_every_change(rrd: tuple) -> None:
    res, path = rrd
    ep = res.episode
    states = [row[0] for row in _rows(path, "/phase", "StateChange:state")]
    change = np.flatnonzero(np.diff(ep.phase_id, prepend=-1) != 0)
    assert states == [ep.phases[i] for i in ep.phase_id[change]]
    assert states[0] == "stance" and len(set(states)) >= 3


def test_event_log_reads_plainly_and_ends_with_the_verdict(rrd: tuple) -> None:
    res, path = rrd
    texts = [row[0] for row in _rows(path, "/events", "TextLog:text")]
    assert texts[-1].startswith("RECOVERED: 1 step")
    assert not any(re.search(r"\d\.\d{4,}", t) for t in texts)  # at most 3 decimals
    (touchdown,) = [t for t in texts if t.startswith("touchdown")]
    (td,) = res.record["touchdowns"]
    logged = [float(x) for x in re.search(r"sole at \((.*)\) m", touchdown).group(1).split(",")]
    assert logged == pytest.approx(td["position_m"], abs=1e-3)


def test_actual_footstep_is_the_recorded_touchdown(rrd: tuple) -> None:
    res, path = rrd
    (last,) = _rows(path, "/world/footsteps/actual", "Points3D:positions")[-1:]
    (td,) = res.record["touchdowns"]
    assert last[0][:2] == pytest.approx(td["position_m"][:2], abs=1e-6)
