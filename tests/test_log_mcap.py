"""MCAP logging: the outcome re-derived from the file alone, physics sanity, Foxglove, recovery."""

from __future__ import annotations

from dataclasses import fields
from pathlib import Path

import mujoco
import numpy as np
import pytest
from mcap.reader import make_reader

from pushlab.log.mcap_log import (
    TF_RATE_HZ,
    TOPICS,
    McapLog,
    read_mcap,
    recover_mcap,
    trace_from_mcap,
    write_mcap,
)
from pushlab.model.builder import load
from pushlab.sim.outcome import Outcome, classify
from pushlab.sim.push import PushSpec
from pushlab.trials.run import TrialResult, run_trial
from pushlab.trials.spec import TrialSpec

MAX_BYTES = 10 * 1024 * 1024


@pytest.fixture(scope="module")
def recovered(tmp_path_factory: pytest.TempPathFactory) -> tuple[TrialResult, Path, McapLog]:
    """A 6 s trial (5 kg m/s push) that recovers in place."""
    res = run_trial(TrialSpec("stance", PushSpec(direction_deg=0, force_n=25.0), settle_s=5.6))
    path = write_mcap(tmp_path_factory.mktemp("mcap") / "recovered.mcap", res)
    return res, path, read_mcap(path)


@pytest.fixture(scope="module")
def fallen(tmp_path_factory: pytest.TempPathFactory) -> tuple[TrialResult, Path, McapLog]:
    """A 150 kg m/s push that knocks the model over."""
    res = run_trial(TrialSpec("stance", PushSpec(direction_deg=0, force_n=750.0)))
    path = write_mcap(tmp_path_factory.mktemp("mcap") / "fallen.mcap", res)
    return res, path, read_mcap(path)


def _conforms(value: object, schema: dict) -> bool:
    """Enough JSON-schema to check our messages: types, required keys, anyOf, enum."""
    if "anyOf" in schema:
        return any(_conforms(value, s) for s in schema["anyOf"])
    if "enum" in schema and value not in schema["enum"]:
        return False
    kind = schema.get("type")
    if kind == "object":
        props = schema.get("properties", {})
        return (isinstance(value, dict) and all(k in value for k in schema.get("required", []))
                and all(_conforms(value[k], s) for k, s in props.items() if k in value))
    if kind == "array":
        return isinstance(value, list) and all(_conforms(v, schema["items"]) for v in value)
    if kind is None or isinstance(value, bool):
        return kind in (None, "boolean")
    checks = {"number": (int, float), "integer": int, "string": str, "null": type(None)}
    return isinstance(value, checks.get(kind, ()))


@pytest.mark.parametrize("which", ["recovered", "fallen"])
def test_outcome_recomputed_from_log_alone(which: str, request: pytest.FixtureRequest) -> None:
    res, path, _ = request.getfixturevalue(which)
    assert res.outcome.recovered == (which == "recovered")
    again = classify(trace_from_mcap(path))
    assert again.recovered == res.outcome.recovered
    assert again.failure_reason == res.outcome.failure_reason
    assert again.steps_taken == res.outcome.steps_taken


def test_one_off_messages_conform(recovered: tuple) -> None:
    res, _, log = recovered
    (msg,) = log.messages["/pushlab/outcome"]
    assert {f.name for f in fields(Outcome)} <= set(msg)
    assert msg["trial_id"] == res.spec.trial_id and msg["in_place"] is True
    assert _conforms(msg, TOPICS["/pushlab/outcome"])
    (meta,) = log.messages["/pushlab/meta"]
    assert _conforms(meta, TOPICS["/pushlab/meta"]) and meta["in_place"] is True
    assert all(_conforms(e, TOPICS["/pushlab/events"]) for e in log.messages["/pushlab/events"])
    assert _conforms(log.messages["/pushlab/push"][0], TOPICS["/pushlab/push"])


def test_logged_impulse_is_force_times_duration(recovered: tuple) -> None:
    res, _, log = recovered
    (push,) = log.messages["/pushlab/push"]
    assert push["impulse_kgms"] == pytest.approx(push["force_n"] * push["duration_s"])
    assert push["impulse_kgms"] == pytest.approx(res.spec.push.force_n * res.spec.push.duration_s)
    dt = log.messages["/pushlab/meta"][0]["timestep_s"]
    force = np.array([s["push_force_n"] for s in log.messages["/pushlab/state"]])
    assert np.linalg.norm(force, axis=1).sum() * dt == pytest.approx(push["impulse_kgms"])


def test_com_velocity_matches_finite_difference_at_push_end(recovered: tuple) -> None:
    _, _, log = recovered
    end_s = log.messages["/pushlab/push"][0]["end_s"]
    states = log.messages["/pushlab/state"]
    t = np.array([s["time_s"] for s in states])
    com = np.array([s["com_m"] for s in states])
    k = int(np.searchsorted(t, end_s))
    v_fd = (com[k + 1] - com[k - 1]) / (t[k + 1] - t[k - 1])
    v_log = np.array(states[k]["com_vel_mps"])
    assert v_log[0] > 0.03
    assert np.linalg.norm(v_fd[:2] - v_log[:2]) < 0.03 * np.linalg.norm(v_log[:2])


def test_one_state_per_step_at_sim_time(recovered: tuple) -> None:
    res, _, log = recovered
    states = log.messages["/pushlab/state"]
    assert len(states) == res.episode.n_steps
    np.testing.assert_array_equal(log.log_time_ns["/pushlab/state"],
                                  np.round(res.episode.time_s * 1e9).astype(int))
    assert all(_conforms(s, TOPICS["/pushlab/state"]) for s in states[::97])
    unloaded = [s for s in log.messages["/pushlab/state"] if not s["contacts"]]
    assert all(s["cop_m"] is None for s in unloaded)


def test_six_second_trial_is_under_10_mb(recovered: tuple) -> None:
    res, path, _ = recovered
    assert res.episode.time_s[-1] >= 6.0 - 2 * res.episode.info.timestep_s
    assert path.stat().st_size < MAX_BYTES


def test_foxglove_channels(recovered: tuple) -> None:
    res, _, log = recovered
    assert log.schema_names["/tf"] == "foxglove.FrameTransforms"
    assert log.schema_names["/scene"] == "foxglove.SceneUpdate"
    bodies = set(res.episode.info.body_names[1:])
    tf = log.messages["/tf"]
    assert len(tf) == pytest.approx(res.episode.time_s[-1] * TF_RATE_HZ, abs=2)
    assert all(_conforms(m, TOPICS["/tf"]) for m in tf[::50])
    assert {x["child_frame_id"] for x in tf[0]["transforms"]} == bodies
    assert {x["parent_frame_id"] for x in tf[0]["transforms"]} == {"world"}
    (scene,) = log.messages["/scene"]
    assert _conforms(scene, TOPICS["/scene"])
    frames = {e["frame_id"] for e in scene["entities"]}
    assert frames == bodies | {"world"}
    head = next(e for e in scene["entities"] if e["id"] == "head")
    assert len(head["cylinders"]) == 1 and len(head["spheres"]) == 3  # neck capsule + skull


def test_truncated_file_is_recovered(recovered: tuple, tmp_path: Path) -> None:
    _, path, log = recovered
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(0.6 * len(data))])
    fixed = tmp_path / "fixed.mcap"
    n = recover_mcap(cut, fixed)
    with fixed.open("rb") as f:
        reader = make_reader(f)
        assert reader.get_summary() is not None
        topics = [channel.topic for _, channel, _ in reader.iter_messages()]
    assert len(topics) == n
    n_states = topics.count("/pushlab/state")
    assert 0.3 * len(log.messages["/pushlab/state"]) < n_states
    assert {"/pushlab/meta", "/pushlab/push", "/scene"} <= set(topics)
    assert "/pushlab/outcome" not in topics
    assert len(trace_from_mcap(fixed).time_s) == n_states


def test_scene_placed_by_tf_matches_mujoco_geoms(recovered: tuple) -> None:
    res, _, log = recovered
    model, _ = load(res.spec.variant)
    data = mujoco.MjData(model)
    data.qpos[:] = log.messages["/pushlab/state"][0]["qpos"]
    mujoco.mj_kinematics(model, data)
    frames = {x["child_frame_id"]: x for x in log.messages["/tf"][0]["transforms"]}
    centers = []
    for ent in log.messages["/scene"][0]["entities"]:
        if ent["frame_id"] == "world":
            continue
        tf = frames[ent["frame_id"]]
        q = tf["rotation"]
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, np.array([q["w"], q["x"], q["y"], q["z"]]))
        for prim in ent["cubes"] + ent["cylinders"]:
            local = np.array([prim["pose"]["position"][a] for a in "xyz"])
            offset = np.array([tf["translation"][a] for a in "xyz"])
            centers.append(offset + rot.reshape(3, 3) @ local)
    boxes_capsules = np.isin(model.geom_type, [mujoco.mjtGeom.mjGEOM_BOX,
                                               mujoco.mjtGeom.mjGEOM_CAPSULE])
    want = data.geom_xpos[boxes_capsules]
    assert len(centers) == len(want)
    dist = np.linalg.norm(np.array(centers)[:, None] - want[None], axis=2).min(axis=1)
    assert dist.max() < 1e-4
