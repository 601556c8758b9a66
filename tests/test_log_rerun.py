"""Rerun logging: the .rrd loads back with RrdReader and holds the expected entities."""

from __future__ import annotations

from pathlib import Path

import pyarrow.compute as pc
import pytest
from rerun.chunk import RrdReader

from pushlab.log.rerun_log import SPATIAL_RATE_HZ, rrd_entity_paths, write_rrd
from pushlab.sim.push import PushSpec
from pushlab.trials.run import TrialResult, run_trial
from pushlab.trials.spec import TrialSpec


@pytest.fixture(scope="module")
def rrd(tmp_path_factory: pytest.TempPathFactory) -> tuple[TrialResult, Path]:
    res = run_trial(TrialSpec("stance", PushSpec(direction_deg=0, force_n=25.0)))
    return res, write_rrd(tmp_path_factory.mktemp("rrd") / "trial.rrd", res)


def test_rrd_holds_the_entities(rrd: tuple) -> None:
    _, path = rrd
    paths = rrd_entity_paths(path)
    assert {"world/com", "world/cop", "world/support_polygon", "world/capture_point",
            "world/push", "world/floor", "world/bodies/pelvis", "events"} <= paths
    assert any(p.startswith("world/bodies/left_foot/") for p in paths)
    assert any(p.startswith("metrics/torque/") for p in paths)
    assert "metrics/com/speed_mps" in paths


def test_recording_identity_and_blueprint(rrd: tuple) -> None:
    res, path = rrd
    reader = RrdReader(path)
    (store,) = reader.recordings()
    assert (store.application_id, store.recording_id) == ("pushlab", res.spec.trial_id)
    assert reader.blueprints()


def _temporal(path: Path, entity: str) -> list:
    return [c.to_record_batch() for c in RrdReader(path).stream().filter(content=entity)
            .to_chunks() if not c.is_static]


def test_poses_are_decimated_and_push_arrow_shows_only_during_push(rrd: tuple) -> None:
    res, path = rrd
    duration = res.episode.time_s[-1]
    (poses,) = _temporal(path, "/world/bodies/pelvis")
    assert poses.num_rows == pytest.approx(duration * SPATIAL_RATE_HZ, abs=2)
    (push,) = _temporal(path, "/world/push")
    shown = sum(pc.list_value_length(push.column("Arrows3D:vectors")).to_pylist())
    assert shown == round(res.spec.push.duration_s * SPATIAL_RATE_HZ)
