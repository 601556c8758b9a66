"""A finished trial as an MCAP file: JSON messages, Foxglove-viewable, re-classifiable.

Written first, at log time 0, in a chunk of their own: ``/pushlab/outcome`` (the verdict),
``/pushlab/meta``, ``/pushlab/push`` and ``/scene`` (``foxglove.SceneUpdate``, the body);
the verdict is also the file's ``pushlab.outcome`` metadata record. Then, in chunks of
CHUNK_S of simulated time: ``/pushlab/state`` (every physics step), ``/tf``
(``foxglove.FrameTransforms``), ``/markers/...`` (``foxglove.SceneUpdate``: CoM, CoP,
capture point, support polygon, contact forces, push, footsteps) and ``/plots`` (plot-ready
numbers, one unit per field name) at TF_RATE_HZ, ``/events`` (``foxglove.Log``, with the
verdict) and ``/pushlab/events`` (the raw event payloads). Log and publish times are
simulation time [ns]. :func:`trace_from_mcap` rebuilds the outcome inputs from the file
alone; :func:`recover_mcap` salvages a file whose writer died before the footer.
docs/recordings.md is the reference of every topic.
"""

from __future__ import annotations

import heapq
import json
import math
import struct
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import orjson
import zstandard
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

import pushlab
from pushlab.atomic import atomic_path
from pushlab.log import foxglove as F
from pushlab.log.balance import balance, drawn_steps, foot_load
from pushlab.log.foxglove import BOOL, INT, NUM, STR, arr, nullable, obj
from pushlab.log.markers import MARKER_TOPICS, marker_messages
from pushlab.log.story import event_lines, verdict
from pushlab.log.style import torque_groups
from pushlab.sim.episode import Episode
from pushlab.sim.outcome import Trace
from pushlab.trials.run import TrialResult

CHUNK_S = 0.5
"""Simulated time per chunk: a file cut anywhere loses at most the chunk being written."""
TF_RATE_HZ = 100.0
"""Rate of /tf, /markers/... and /plots."""
_DP = 6
"""Decimals kept for the 100 Hz lengths [m], angles and quaternions."""
_DP_COM = 7
"""Decimals kept for the CoM position (finite differences over 1 ms stay accurate)."""
_DP_QPOS, _DP_QVEL, _DP_CONTACT = 4, 3, 4
"""Decimals kept at the physics rate: joint angles and positions to 0.1 mrad / 0.1 mm,
velocities to 1 mrad/s / 1 mm/s, contact points to 0.1 mm (more digits are noise, and
their entropy is most of a file's bytes while the body moves)."""
_DP_FORCE = 3
_TRUNCATED = (McapError, struct.error, ValueError, zstandard.ZstdError)
"""What a stream reader raises on a cut-off or corrupt tail."""
Stamped = tuple[int, str, dict]
"""(log time [ns], topic, JSON payload)."""

# -- pushlab schemas ---------------------------------------------------------------------

_VEC = arr(NUM)
_FOOT = obj(pos_m=_VEC, quat_wxyz=_VEC, sole_m=_VEC)
STATE_SCHEMA = obj(
    "pushlab.State",
    time_s=NUM, qpos=arr(nullable(NUM)), qvel=arr(nullable(NUM)), com_m=_VEC,
    com_vel_mps=_VEC, cop_m=nullable(_VEC),
    contacts=arr(obj(geom=STR, pos_m=_VEC, normal_force_n=NUM)),
    feet=obj(left=_FOOT, right=_FOOT), pelvis_z_m=NUM, torso_up_z=NUM, phase=STR,
    push_force_n=_VEC)
PUSH_SCHEMA = obj("pushlab.Push", kind=STR, direction_deg=NUM, force_n=NUM,
                   duration_s=NUM, start_s=NUM, end_s=NUM, impulse_kgms=NUM,
                   unit=_VEC)
EVENT_SCHEMA = obj("pushlab.Event", time_s=NUM, name=STR, data={"type": "object"})
_SIDES = obj(left=arr(STR), right=arr(STR))
META_SCHEMA = obj(
    "pushlab.Meta",
    trial_id=STR, pushlab_version=STR, spec={"type": "object"}, in_place=BOOL,
    required_steps=nullable(INT), unstable=BOOL, n_steps=INT, timestep_s=NUM,
    control_period_s=NUM, tf_rate_hz=NUM, body_names=arr(STR),
    geom_names=arr(STR), joint_names=arr(STR), phases=arr(STR), foot_geoms=_SIDES,
    foot_bodies=obj(left=STR, right=STR), pelvis_body=STR, thorax_body=STR,
    standing_pelvis_z_m=NUM, total_mass_kg=NUM, gravity_mps2=NUM)
PLOTS_SCHEMA = obj(
    "pushlab.Plots", time_s=NUM, stability_margin_m=nullable(NUM), com_height_m=NUM,
    pelvis_height_m=NUM, com_speed_mps=NUM, push_force_n=NUM,
    foot_force_n=obj(left=NUM, right=NUM), torque_nm={"type": "object"}, phase=STR) | {
    "description": "Plot-ready numbers at TF_RATE_HZ; torque_nm maps joint group to joint "
                   "to torque [N m]; stability_margin_m is the capture point's signed "
                   "distance to the support polygon's edge (null with nothing loaded)."}
OUTCOME_SCHEMA = obj("pushlab.Outcome", trial_id=STR, recovered=BOOL,
                      failure_reason=nullable(STR), steps_taken=INT, in_place=BOOL,
                      unstable=BOOL) | {
    "description": "The trial record (pushlab.trials.run.trial_record) plus in_place and "
                   "unstable; only the listed keys are required."}

TOPICS: dict[str, dict] = {
    "/pushlab/outcome": OUTCOME_SCHEMA,
    "/pushlab/meta": META_SCHEMA,
    "/pushlab/push": PUSH_SCHEMA,
    "/scene": F.SCENE_UPDATE_SCHEMA,
    "/pushlab/state": STATE_SCHEMA,
    "/tf": F.FRAME_TRANSFORMS_SCHEMA,
    "/plots": PLOTS_SCHEMA,
    **dict.fromkeys(MARKER_TOPICS, F.SCENE_UPDATE_SCHEMA),
    "/events": F.LOG_SCHEMA,
    "/pushlab/events": EVENT_SCHEMA,
}
"""Topic -> JSON schema (its ``title`` is the MCAP schema name)."""

# -- message payloads --------------------------------------------------------------------


def _floats(a: np.ndarray, decimals: int) -> np.ndarray:
    """Rounded float64 array (orjson writes NaN and infinities as null)."""
    return np.round(np.asarray(a, dtype=float), decimals) + 0.0  # no "-0.0"


def _clean(x: object) -> object:
    """A JSON-safe copy of a small payload: numpy to Python, non-finite floats to None."""
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_clean(v) for v in x]
    if isinstance(x, np.ndarray | np.generic):
        return _clean(x.tolist())
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, Path):
        return str(x)
    return x


def _encode(msg: dict) -> bytes:
    return orjson.dumps(msg, option=orjson.OPT_SERIALIZE_NUMPY)


def _state_messages(ep: Episode) -> Iterator[Stamped]:
    """One ``pushlab.State`` per physics step."""
    info = ep.info
    qpos, qvel = _floats(ep.qpos, _DP_QPOS), _floats(ep.qvel, _DP_QVEL)
    com, com_vel = _floats(ep.com_m, _DP_COM), _floats(ep.com_vel_mps, _DP)
    feet_pos = _floats(ep.foot_pos_m, _DP)
    feet_quat = _floats(ep.xquat[:, list(info.foot_bodies)], _DP)
    soles = _floats(ep.sole_pos_m, _DP)
    pelvis_z, up_z = _floats(ep.pelvis_z_m, _DP).tolist(), _floats(ep.torso_up_z, _DP).tolist()
    push = _floats(ep.push_force_n, _DP_FORCE)
    c_geom = [info.geom_names[g] for g in ep.contact_geom]
    c_pos = _floats(ep.contact_pos_m, _DP_CONTACT)
    c_force = _floats(ep.contact_force_n, 1).tolist()
    bounds = np.searchsorted(ep.contact_step, np.arange(ep.n_steps + 1)).tolist()
    phase = [ep.phases[i] for i in ep.phase_id.tolist()]
    _, cop_all = _cop(ep)
    for k, t in enumerate(ep.time_s.tolist()):
        contacts = [{"geom": c_geom[i], "pos_m": c_pos[i], "normal_force_n": c_force[i]}
                    for i in range(bounds[k], bounds[k + 1])]
        feet = {side: {"pos_m": feet_pos[k, s], "quat_wxyz": feet_quat[k, s],
                       "sole_m": soles[k, s]}
                for s, side in enumerate(("left", "right"))}
        yield F.ns(t), "/pushlab/state", {
            "time_s": round(t, 9), "qpos": qpos[k], "qvel": qvel[k], "com_m": com[k],
            "com_vel_mps": com_vel[k], "cop_m": cop_all[k], "contacts": contacts,
            "feet": feet, "pelvis_z_m": pelvis_z[k], "torso_up_z": up_z[k], "phase": phase[k],
            "push_force_n": push[k]}


def _cop(ep: Episode) -> tuple[np.ndarray, list]:
    """Per step: whether anything is loaded, and the rounded CoP (None when unloaded)."""
    cop = ep.cop_m()
    loaded = np.isfinite(cop).all(axis=1)
    rounded = _floats(np.nan_to_num(cop), _DP)
    return loaded, [rounded[k] if loaded[k] else None for k in range(ep.n_steps)]


def _tf_messages(ep: Episode, steps: np.ndarray) -> Iterator[Stamped]:
    """``foxglove.FrameTransforms`` world -> every body at the drawn ``steps``."""
    bodies = list(enumerate(ep.info.body_names))[1:]
    pos = _floats(ep.xpos[steps], _DP).tolist()
    quat = _floats(ep.xquat[steps], _DP).tolist()
    for i, k in enumerate(steps.tolist()):
        t_ns = F.ns(float(ep.time_s[k]))
        stamp = F.stamp(t_ns)
        yield t_ns, "/tf", {"transforms": [
            {"timestamp": stamp, "parent_frame_id": "world", "child_frame_id": name,
             "translation": dict(zip("xyz", pos[i][b], strict=True)),
             "rotation": {"x": quat[i][b][1], "y": quat[i][b][2], "z": quat[i][b][3],
                          "w": quat[i][b][0]}}
            for b, name in bodies]}


def _plot_messages(result: TrialResult, steps: np.ndarray, margin_m: np.ndarray) -> Iterator[Stamped]:
    """``pushlab.Plots`` at the drawn ``steps``: one number per field, its unit in its name."""
    ep = result.episode
    feet, _ = foot_load(ep)
    cols = {"com_height_m": ep.com_m[steps, 2], "pelvis_height_m": ep.pelvis_z_m[steps],
            "com_speed_mps": np.linalg.norm(ep.com_vel_mps[steps, :2], axis=1),
            "push_force_n": np.linalg.norm(ep.push_force_n[steps], axis=1)}
    cols = {k: _floats(v, _DP).tolist() for k, v in cols.items()}
    margin = [None if not math.isfinite(m) else round(m, _DP) for m in margin_m.tolist()]
    left, right = _floats(feet[steps], _DP_FORCE).T.tolist()
    groups = torque_groups(result.spec.variant)
    tau = _floats(ep.torque_nm[steps], _DP_FORCE).tolist()
    for i, k in enumerate(steps.tolist()):
        t = float(ep.time_s[k])
        yield F.ns(t), "/plots", {
            "time_s": round(t, 9), "stability_margin_m": margin[i],
            **{name: col[i] for name, col in cols.items()},
            "foot_force_n": {"left": left[i], "right": right[i]},
            "torque_nm": {g: {n: tau[i][a] for n, a in joints} for g, joints in groups.items()},
            "phase": ep.phases[ep.phase_id[k]]}


def _head_messages(result: TrialResult) -> list[Stamped]:
    """What a file cut anywhere still holds, all at log time 0: the outcome, meta, push, scene."""
    spec, ep, info = result.spec, result.episode, result.episode.info
    in_place, required_steps = result.in_place, result.required_steps
    push = spec.push
    v = verdict(result)
    meta = {
        "trial_id": spec.trial_id, "pushlab_version": pushlab.__version__,
        "spec": spec.to_dict(), "in_place": in_place, "required_steps": required_steps,
        "unstable": ep.unstable,
        "n_steps": ep.n_steps, "timestep_s": info.timestep_s,
        "control_period_s": info.control_period_s, "tf_rate_hz": TF_RATE_HZ,
        "body_names": info.body_names, "geom_names": info.geom_names,
        "joint_names": info.joint_names, "phases": ep.phases,
        "foot_geoms": {side: [info.geom_names[g] for g in info.foot_geoms[s]]
                       for s, side in enumerate(("left", "right"))},
        "foot_bodies": {side: info.body_names[info.foot_bodies[s]]
                        for s, side in enumerate(("left", "right"))},
        "pelvis_body": info.body_names[info.pelvis_body],
        "thorax_body": info.body_names[info.thorax_body],
        "standing_pelvis_z_m": info.standing_pelvis_z_m, "total_mass_kg": info.total_mass_kg,
        "gravity_mps2": info.gravity_mps2,
    }
    push_msg = {"kind": push.kind, "direction_deg": push.direction_deg, "force_n": push.force_n,
                "duration_s": push.duration_s, "start_s": push.start_s, "end_s": push.end_s,
                "impulse_kgms": push.impulse_kgms, "unit": push.unit}
    outcome = result.record | {"in_place": in_place, "unstable": ep.unstable,
                               "verdict": v.text, "verdict_time_s": v.time_s}
    msgs = [(0, "/pushlab/outcome", outcome), (0, "/pushlab/meta", meta),
            (0, "/pushlab/push", push_msg), (0, "/scene", F.scene_update(spec.variant))]
    return [(t, topic, _clean(m)) for t, topic, m in msgs]


def _event_messages(result: TrialResult) -> list[Stamped]:
    """The raw events and, as ``foxglove.Log``, their readable lines with the verdict."""
    raw = [(F.ns(t), "/pushlab/events", _clean({"time_s": t, "name": name, "data": data}))
           for t, name, data in result.episode.events]
    logs = [(F.ns(x.time_s), "/events", F.log(F.ns(x.time_s), x.level, x.text, x.name))
            for x in event_lines(result)]
    return sorted(raw + logs, key=lambda m: m[0])


def outcome_metadata(result: TrialResult) -> dict[str, str]:
    """The verdict as the MCAP ``pushlab.outcome`` metadata record (strings only)."""
    v, out = verdict(result), result.outcome
    return {"trial_id": result.spec.trial_id, "recovered": str(out.recovered).lower(),
            "failure_reason": out.failure_reason or "", "steps_taken": str(out.steps_taken),
            "verdict": v.text, "verdict_time_s": f"{v.time_s:.3f}"}


def _writer(stream: object) -> Writer:
    w = Writer(stream, chunk_size=1 << 30, compression=CompressionType.ZSTD)
    w.start(profile="", library=f"pushlab {pushlab.__version__}")
    return w


def write_mcap(path: str | Path, result: TrialResult) -> Path:
    """Write a finished trial to ``path`` (zstd chunks of CHUNK_S, JSON messages), whole or
    not at all; returns the path."""
    path = Path(path)
    ep = result.episode
    bal = balance(ep, drawn_steps(ep, TF_RATE_HZ))
    with atomic_path(path) as tmp, tmp.open("wb") as f:
        w = _writer(f)
        w.add_metadata("pushlab.outcome", outcome_metadata(result))
        channel = {topic: w.register_channel(topic, "json", w.register_schema(
            schema["title"], "jsonschema", json.dumps(schema, separators=(",", ":")).encode()))
            for topic, schema in TOPICS.items()}
        seq: Counter[str] = Counter()

        def add(t_ns: int, topic: str, msg: dict) -> None:
            w.add_message(channel[topic], log_time=t_ns, data=_encode(msg), publish_time=t_ns,
                          sequence=seq[topic])
            seq[topic] += 1

        for m in _head_messages(result):
            add(*m)
        w.flush()
        chunk_ns, next_flush = F.ns(CHUNK_S), F.ns(CHUNK_S)
        for t_ns, topic, msg in heapq.merge(
                _event_messages(result), _state_messages(ep), _tf_messages(ep, bal.steps),
                _plot_messages(result, bal.steps, bal.margin_m), marker_messages(result, bal),
                key=lambda m: m[0]):
            if t_ns >= next_flush:
                w.flush()
                next_flush = (t_ns // chunk_ns + 1) * chunk_ns
            add(t_ns, topic, msg)
        w.finish()
    return path


# -- reading -----------------------------------------------------------------------------


@dataclass(frozen=True)
class McapLog:
    """Decoded messages of an MCAP file, per topic, in log-time order."""

    messages: dict[str, list[dict]]
    log_time_ns: dict[str, list[int]]
    schema_names: dict[str, str]
    """Topic -> schema name."""


def read_mcap(path: str | Path) -> McapLog:
    """Decode every JSON message of a (complete) MCAP file."""
    messages: dict[str, list[dict]] = {}
    times: dict[str, list[int]] = {}
    schemas: dict[str, str] = {}
    with Path(path).open("rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            messages.setdefault(channel.topic, []).append(json.loads(message.data))
            times.setdefault(channel.topic, []).append(message.log_time)
            schemas[channel.topic] = schema.name if schema else ""
    return McapLog(messages, times, schemas)


def trace_from_mcap(path: str | Path) -> Trace:
    """The outcome inputs (:class:`Trace`) rebuilt from an MCAP file alone."""
    log = read_mcap(path)
    meta = log.messages["/pushlab/meta"][0]
    push = log.messages["/pushlab/push"][0]
    states = log.messages["/pushlab/state"]
    side_of = {g: s for s, side in enumerate(("left", "right")) for g in meta["foot_geoms"][side]}
    steps = np.array([k for k, s in enumerate(states) for _ in s["contacts"]], dtype=int)
    sides = np.array([side_of.get(c["geom"], -1) for s in states for c in s["contacts"]],
                     dtype=int)

    def col(key: str) -> np.ndarray:
        return np.array([s[key] for s in states], dtype=float)

    return Trace(
        time_s=col("time_s"), pelvis_z_m=col("pelvis_z_m"), com_vel_mps=col("com_vel_mps"),
        torso_up_z=col("torso_up_z"),
        sole_pos_m=np.array([[s["feet"]["left"]["sole_m"], s["feet"]["right"]["sole_m"]]
                             for s in states], dtype=float).reshape(-1, 2, 3),
        contact_step=steps, contact_foot_side=sides,
        push_start_s=float(push["start_s"]), push_end_s=float(push["end_s"]),
        standing_pelvis_z_m=float(meta["standing_pelvis_z_m"]),
        in_place=bool(meta["in_place"]), unstable=bool(meta["unstable"]),
        required_steps=meta.get("required_steps"))


def recover_mcap(src: str | Path, dst: str | Path) -> int:
    """Copy every readable message of a truncated MCAP into a valid file at ``dst``.

    Reads ``src`` as a stream up to the first cut-off or corrupt record (a partly
    written chunk is dropped whole) and returns the number of messages recovered.
    """
    schema_ids: dict[int, int] = {0: 0}
    channel_ids: dict[int, int] = {}
    n = 0
    with Path(src).open("rb") as fin, Path(dst).open("wb") as fout:
        w = _writer(fout)
        try:
            for rec in StreamReader(fin, validate_crcs=True).records:
                if isinstance(rec, Schema) and rec.id not in schema_ids:
                    schema_ids[rec.id] = w.register_schema(rec.name, rec.encoding, rec.data)
                elif isinstance(rec, Channel) and rec.id not in channel_ids:
                    channel_ids[rec.id] = w.register_channel(
                        rec.topic, rec.message_encoding, schema_ids[rec.schema_id],
                        dict(rec.metadata))
                elif isinstance(rec, Metadata):
                    w.add_metadata(rec.name, dict(rec.metadata))
                elif isinstance(rec, Message):
                    w.add_message(channel_ids[rec.channel_id], log_time=rec.log_time,
                                  data=rec.data, publish_time=rec.publish_time,
                                  sequence=rec.sequence)
                    n += 1
        except _TRUNCATED:
            pass
        w.finish()
    return n
