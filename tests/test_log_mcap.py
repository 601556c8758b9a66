"""MCAP logging: the outcome re-derived from the file alone, physics sanity, Foxglove
(messages validated against Foxglove's published JSON schemas), markers, recovery."""

from __future__ import annotations

import json
from dataclasses import fields
from pathlib import Path

import jsonschema
import mujoco
import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader

import pushlab.log.mcap_log as mcap_log
from pushlab.log.foxglove_layout import layout
from pushlab.log.mcap_log import (
    CHUNK_S,
    TF_RATE_HZ,
    TOPICS,
    McapLog,
    read_mcap,
    recover_mcap,
    trace_from_mcap,
    write_mcap,
)
from pushlab.log.style import MARKER_Z_M
from pushlab.model.builder import load
from pushlab.sim.outcome import Outcome, classify
from pushlab.sim.push import PushSpec
from pushlab.trials.run import TrialResult, run_trial
from pushlab.trials.spec import TrialSpec

MAX_BYTES = 10 * 1024 * 1024
FOXGLOVE_SCHEMAS = Path(__file__).parent / "data" / "foxglove_schemas"
"""Foxglove's published JSON schemas (npm @foxglove/schemas 2.1.0, dist/jsonschema)."""
LAYOUT = Path(__file__).parents[1] / "docs" / "foxglove-layout.json"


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
    return jsonschema.Draft7Validator(schema).is_valid(value)


def _published(name: str) -> jsonschema.Draft7Validator:
    """Foxglove's own schema of ``foxglove.<name>``."""
    return jsonschema.Draft7Validator(json.loads((FOXGLOVE_SCHEMAS / f"{name}.json").read_text()))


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
    states = log.messages["/pushlab/state"]
    force = np.array([s["push_force_n"] for s in states])
    held_s = np.diff([s["time_s"] for s in states])  # each sample's force acts until the next
    assert np.linalg.norm(force[:-1], axis=1) @ held_s == pytest.approx(push["impulse_kgms"])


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


def test_one_state_per_sample_at_sim_time(recovered: tuple) -> None:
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
    assert res.episode.time_s[-1] >= 6.0 - 2 * res.episode.info.control_period_s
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


def _cut_and_recover(path: Path, tmp_path: Path, fraction: float) -> tuple[Path, int]:
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(fraction * len(data))])
    fixed = tmp_path / "fixed.mcap"
    return fixed, recover_mcap(cut, fixed)


def test_file_cut_at_60_percent_keeps_its_outcome_and_most_messages(recovered: tuple,
                                                                     tmp_path: Path) -> None:
    _, path, log = recovered
    fixed, n = _cut_and_recover(path, tmp_path, 0.6)
    with fixed.open("rb") as f:
        reader = make_reader(f)
        assert reader.get_summary() is not None
        topics = [channel.topic for _, channel, _ in reader.iter_messages()]
        (meta,) = list(reader.iter_metadata())
    assert len(topics) == n
    assert n >= 0.55 * sum(len(m) for m in log.messages.values())
    assert {"/pushlab/outcome", "/pushlab/meta", "/pushlab/push", "/scene"} <= set(topics)
    assert read_mcap(fixed).messages["/pushlab/outcome"][0]["recovered"] is True
    assert meta.name == "pushlab.outcome" and meta.metadata["recovered"] == "true"
    assert len(trace_from_mcap(fixed).time_s) == topics.count("/pushlab/state")


@pytest.mark.parametrize("which", ["recovered", "fallen"])
def test_cut_file_loses_only_the_chunk_being_written(which: str, tmp_path: Path,
                                                     request: pytest.FixtureRequest) -> None:
    """Wherever the file is cut, every message logged before the cut chunk survives, and the
    outcome and metadata (written first) always do."""
    _, path, log = request.getfixturevalue(which)
    with path.open("rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    all_times = sorted(t for times in log.log_time_ns.values() for t in times)
    for fraction in (0.3, 0.6, 0.9):
        cut_at = int(fraction * path.stat().st_size)
        torn = next((c for c in chunks if c.chunk_start_offset + c.chunk_length > cut_at), None)
        kept_before = torn.message_start_time if torn else all_times[-1] + 1  # cut in summary
        if torn:
            assert torn.message_end_time - torn.message_start_time < CHUNK_S * 1e9
        fixed, n = _cut_and_recover(path, tmp_path, fraction)
        assert n >= sum(t < kept_before for t in all_times)
        with fixed.open("rb") as f:
            assert len(list(make_reader(f).iter_messages(topics=["/pushlab/outcome"]))) == 1


def test_outcome_and_meta_come_first_in_the_file(fallen: tuple) -> None:
    res, path, _ = fallen
    with path.open("rb") as f:
        topics = []
        for rec in StreamReader(f).records:
            if type(rec).__name__ == "Channel":
                topics.append(rec.topic)
            if type(rec).__name__ == "Metadata":
                assert not topics  # before any channel, hence before any message
                assert rec.metadata["failure_reason"] == res.outcome.failure_reason
    assert topics[0] == "/pushlab/outcome"
    (outcome,) = read_mcap(path).messages["/pushlab/outcome"]
    assert outcome["recovered"] is False and outcome["verdict"].startswith("FELL")


def test_killed_writer_leaves_no_file(recovered: tuple, tmp_path: Path,
                                      monkeypatch: pytest.MonkeyPatch) -> None:
    res, _, _ = recovered
    calls = {"n": 0}
    real = mcap_log._encode

    def dies(msg: dict) -> bytes:
        calls["n"] += 1
        if calls["n"] > 500:
            raise KeyboardInterrupt
        return real(msg)

    monkeypatch.setattr(mcap_log, "_encode", dies)
    with pytest.raises(KeyboardInterrupt):
        write_mcap(tmp_path / "x.mcap", res)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(("which", "every"), [("fallen", 1), ("recovered", 20)])
def test_every_foxglove_message_validates_against_foxglove_schemas(
        which: str, every: int, request: pytest.FixtureRequest) -> None:
    """All of the fall's messages (push, steps, deletions, a body on the floor); every 20th
    of the 6 s trial's (validating is slow: 30 s for all of them)."""
    _, _, log = request.getfixturevalue(which)
    checked = set()
    for topic, msgs in log.messages.items():
        own = jsonschema.Draft7Validator(TOPICS[topic])
        name = log.schema_names[topic]
        published = _published(name.removeprefix("foxglove.")) if name.startswith("foxglove.") else None
        for m in msgs[::every] if published else msgs[::50]:
            own.validate(m)
            if published:
                published.validate(m)
                checked.add(name)
    assert checked == {"foxglove.SceneUpdate", "foxglove.FrameTransforms", "foxglove.Log"}


def _entities(msgs: list[dict], entity_id: str) -> list[dict | None]:
    """Per SceneUpdate, the entity with this id (None when the message deletes it)."""
    out = []
    for m in msgs:
        ent = [e for e in m["entities"] if e["id"] == entity_id]
        out.append(ent[0] if ent else None)
        assert ent or any(d["id"] == entity_id for d in m["deletions"]) or entity_id == "push"
    return out


def _state_at(log: McapLog, t_ns: int) -> dict:
    k = int(np.searchsorted(log.log_time_ns["/pushlab/state"], t_ns))
    return log.messages["/pushlab/state"][k]


def test_balance_markers_sit_on_the_ground_under_the_physics(recovered: tuple) -> None:
    """The CoM marker is the CoM's ground projection, the CoP marker the logged CoP; the
    support polygon exists exactly when a contact is loaded."""
    _, _, log = recovered
    msgs, times = log.messages["/markers/balance"], log.log_time_ns["/markers/balance"]
    assert len(msgs) == pytest.approx(len(log.messages["/tf"]), abs=1)
    for m, t_ns, com, cop in zip(msgs[::37], times[::37], _entities(msgs, "com")[::37],
                                 _entities(msgs, "cop")[::37], strict=True):
        state = _state_at(log, t_ns)
        marker = com["spheres"][0]["pose"]["position"]
        assert [marker["x"], marker["y"], marker["z"]] == pytest.approx(
            [*state["com_m"][:2], MARKER_Z_M["com"]], abs=1e-6)
        if state["cop_m"] is None:
            assert cop is None
        else:
            p = cop["spheres"][0]["pose"]["position"]
            assert [p["x"], p["y"]] == pytest.approx(state["cop_m"][:2], abs=1e-5)
        assert ("support_polygon" in {e["id"] for e in m["entities"]}) == any(
            c["normal_force_n"] > 1.0 for c in state["contacts"])


def test_push_arrow_only_during_the_push_along_the_force(recovered: tuple) -> None:
    res, _, log = recovered
    push = res.spec.push
    shown = []
    for m, t_ns in zip(log.messages["/markers/forces"], log.log_time_ns["/markers/forces"],
                       strict=True):
        (arrow,) = [e for e in m["entities"] if e["id"] == "push"] or [None]
        if arrow is None:
            continue
        shown.append(t_ns)
        q = arrow["arrows"][0]["pose"]["orientation"]
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, np.array([q["w"], q["x"], q["y"], q["z"]]))
        assert rot.reshape(3, 3)[:, 0] == pytest.approx(push.unit, abs=1e-5)  # +x along force
    assert len(shown) == round(push.duration_s * TF_RATE_HZ)
    assert min(shown) >= push.start_s * 1e9 - 1 and max(shown) < push.end_s * 1e9


def test_events_are_foxglove_logs_ending_with_the_verdict(fallen: tuple) -> None:
    res, _, log = fallen
    logs = log.messages["/events"]
    assert log.schema_names["/events"] == "foxglove.Log"
    verdict = logs[-1]
    assert verdict["name"] == "verdict" and verdict["level"] == 4  # ERROR
    assert res.outcome.failure_reason.replace("_", " ") in verdict["message"]
    assert {e["name"] for e in logs} >= {"push_start", "push_end", "verdict"}


def test_plots_topic_matches_the_state(recovered: tuple) -> None:
    _, _, log = recovered
    plots = log.messages["/plots"]
    for p, t_ns in zip(plots[::53], log.log_time_ns["/plots"][::53], strict=True):
        state = _state_at(log, t_ns)
        assert p["com_height_m"] == pytest.approx(state["com_m"][2], abs=1e-6)
        assert p["foot_force_n"]["left"] + p["foot_force_n"]["right"] == pytest.approx(
            sum(c["normal_force_n"] for c in state["contacts"]), abs=0.5)
    # standing still at the end, the capture point is inside the support polygon
    assert plots[-1]["stability_margin_m"] > 0.0


def _paths(node: object) -> list[str]:
    if isinstance(node, dict):
        return [v for k, x in node.items() for v in ([x] if k == "value" else _paths(x))]
    if isinstance(node, list):
        return [v for x in node for v in _paths(x)]
    return []


def test_shipped_foxglove_layout_plots_fields_the_file_has(recovered: tuple) -> None:
    _, _, log = recovered
    assert json.loads(LAYOUT.read_text()) == layout()
    for path in _paths(layout()["configById"]):
        topic, *fields_ = path.split(".")
        value: object = log.messages[topic][0]
        for f in fields_:
            value = value[f]  # type: ignore[index]
        assert isinstance(value, int | float | str)
    for panel in layout()["configById"].values():
        assert set(panel.get("topics", {})) <= set(TOPICS)  # channels every file declares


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
    # qpos is logged to _DP_QPOS decimals: half a unit of the last one on each of about six
    # joints along a chain, with lever arms under 1.5 m
    assert dist.max() < 6 * 0.5 * 10.0 ** -mcap_log._DP_QPOS * 1.5
