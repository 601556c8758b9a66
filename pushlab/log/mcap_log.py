"""A finished trial as an MCAP file: JSON messages, Foxglove-viewable, re-classifiable.

Topics: ``/pushlab/state`` (every physics step), ``/pushlab/push``, ``/pushlab/events``,
``/pushlab/outcome``, ``/pushlab/meta``, plus ``/tf`` (``foxglove.FrameTransforms``, 100 Hz)
and ``/scene`` (``foxglove.SceneUpdate``, the body geometry once). Log and publish times
are simulation time [ns]. :func:`trace_from_mcap` rebuilds the outcome inputs from the file
alone; :func:`recover_mcap` salvages a file whose writer died before the footer.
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
import zstandard
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

import pushlab
from pushlab.log.geometry import FLOOR_HALF_SIZE_M, shapes
from pushlab.sim.episode import Episode
from pushlab.sim.outcome import Trace
from pushlab.trials.run import TrialResult

CHUNK_BYTES = 256 * 1024
"""Uncompressed chunk size: a chunk (about 0.2 s of sim time) reaches the disk when full."""
TF_RATE_HZ = 100.0
_DP = 6
"""Decimals kept for lengths [m], angles, quaternions and velocities."""
_DP_COM = 7
"""Decimals kept for the CoM position (finite differences over 1 ms stay accurate)."""
_DP_FORCE = 3
_TRUNCATED = (McapError, struct.error, ValueError, zstandard.ZstdError)
"""What a stream reader raises on a cut-off or corrupt tail."""

Stamped = tuple[int, str, dict]
"""(log time [ns], topic, JSON payload)."""

# -- JSON schemas ------------------------------------------------------------------------

_NUM, _INT, _STR, _BOOL = ({"type": t} for t in ("number", "integer", "string", "boolean"))


def _obj(title: str | None = None, **props: dict) -> dict:
    """A JSON-schema object with every property required."""
    out: dict = {"type": "object", "properties": props, "required": list(props)}
    return out | {"title": title} if title else out


def _arr(items: dict) -> dict:
    return {"type": "array", "items": items}


def _nullable(schema: dict) -> dict:
    return {"anyOf": [schema, {"type": "null"}]}


_VEC = _arr(_NUM)
_VEC3 = _obj("foxglove.Vector3", x=_NUM, y=_NUM, z=_NUM)
_POINT3 = _obj("foxglove.Point3", x=_NUM, y=_NUM, z=_NUM)
_QUAT = _obj("foxglove.Quaternion", x=_NUM, y=_NUM, z=_NUM, w=_NUM)
_TIME = _obj("time", sec={"type": "integer", "minimum": 0},
             nsec={"type": "integer", "minimum": 0, "maximum": 999_999_999})
_DURATION = _obj("duration", sec=_INT, nsec={"type": "integer", "minimum": 0,
                                              "maximum": 999_999_999})
_COLOR = _obj("foxglove.Color", r=_NUM, g=_NUM, b=_NUM, a=_NUM)
_POSE = _obj("foxglove.Pose", position=_VEC3, orientation=_QUAT)
_INDICES = _arr({"type": "integer", "minimum": 0})

FRAME_TRANSFORMS_SCHEMA = _obj(
    "foxglove.FrameTransforms",
    transforms=_arr(_obj("foxglove.FrameTransform", timestamp=_TIME, parent_frame_id=_STR,
                         child_frame_id=_STR, translation=_VEC3, rotation=_QUAT)))
_ENTITY = _obj(
    "foxglove.SceneEntity",
    timestamp=_TIME, frame_id=_STR, id=_STR, lifetime=_DURATION, frame_locked=_BOOL,
    metadata=_arr(_obj("foxglove.KeyValuePair", key=_STR, value=_STR)),
    arrows=_arr(_obj("foxglove.ArrowPrimitive", pose=_POSE, shaft_length=_NUM,
                     shaft_diameter=_NUM, head_length=_NUM, head_diameter=_NUM,
                     color=_COLOR)),
    cubes=_arr(_obj("foxglove.CubePrimitive", pose=_POSE, size=_VEC3, color=_COLOR)),
    spheres=_arr(_obj("foxglove.SpherePrimitive", pose=_POSE, size=_VEC3, color=_COLOR)),
    cylinders=_arr(_obj("foxglove.CylinderPrimitive", pose=_POSE, size=_VEC3,
                        bottom_scale=_NUM, top_scale=_NUM, color=_COLOR)),
    lines=_arr(_obj("foxglove.LinePrimitive", type={"type": "integer", "enum": [0, 1, 2]},
                    pose=_POSE, thickness=_NUM, scale_invariant=_BOOL,
                    points=_arr(_POINT3), color=_COLOR, colors=_arr(_COLOR),
                    indices=_INDICES)),
    triangles=_arr(_obj("foxglove.TriangleListPrimitive", pose=_POSE, points=_arr(_POINT3),
                        color=_COLOR, colors=_arr(_COLOR), indices=_INDICES)),
    texts=_arr(_obj("foxglove.TextPrimitive", pose=_POSE, billboard=_BOOL, font_size=_NUM,
                    scale_invariant=_BOOL, color=_COLOR, text=_STR)),
    models=_arr(_obj("foxglove.ModelPrimitive", pose=_POSE, scale=_VEC3, color=_COLOR,
                     override_color=_BOOL, url=_STR, media_type=_STR,
                     data={"type": "string", "contentEncoding": "base64"})))
SCENE_UPDATE_SCHEMA = _obj(
    "foxglove.SceneUpdate",
    deletions=_arr(_obj("foxglove.SceneEntityDeletion", timestamp=_TIME,
                        type={"type": "integer", "enum": [0, 1]}, id=_STR)),
    entities=_arr(_ENTITY))

_FOOT = _obj(pos_m=_VEC, quat_wxyz=_VEC, sole_m=_VEC)
STATE_SCHEMA = _obj(
    "pushlab.State",
    time_s=_NUM, qpos=_arr(_nullable(_NUM)), qvel=_arr(_nullable(_NUM)), com_m=_VEC,
    com_vel_mps=_VEC, cop_m=_nullable(_VEC),
    contacts=_arr(_obj(geom=_STR, pos_m=_VEC, normal_force_n=_NUM)),
    feet=_obj(left=_FOOT, right=_FOOT), pelvis_z_m=_NUM, torso_up_z=_NUM, phase=_STR,
    push_force_n=_VEC)
PUSH_SCHEMA = _obj("pushlab.Push", kind=_STR, direction_deg=_NUM, force_n=_NUM,
                   duration_s=_NUM, start_s=_NUM, end_s=_NUM, impulse_kgms=_NUM,
                   unit=_VEC)
EVENT_SCHEMA = _obj("pushlab.Event", time_s=_NUM, name=_STR, data={"type": "object"})
_SIDES = _obj(left=_arr(_STR), right=_arr(_STR))
META_SCHEMA = _obj(
    "pushlab.Meta",
    trial_id=_STR, pushlab_version=_STR, spec={"type": "object"}, in_place=_BOOL,
    required_steps=_nullable(_INT), unstable=_BOOL, n_steps=_INT, timestep_s=_NUM, tf_rate_hz=_NUM,
    body_names=_arr(_STR),
    geom_names=_arr(_STR), joint_names=_arr(_STR), phases=_arr(_STR), foot_geoms=_SIDES,
    foot_bodies=_obj(left=_STR, right=_STR), pelvis_body=_STR, thorax_body=_STR,
    standing_pelvis_z_m=_NUM, total_mass_kg=_NUM, gravity_mps2=_NUM)
OUTCOME_SCHEMA = _obj("pushlab.Outcome", trial_id=_STR, recovered=_BOOL,
                      failure_reason=_nullable(_STR), steps_taken=_INT, in_place=_BOOL,
                      unstable=_BOOL) | {
    "description": "The trial record (pushlab.trials.run.trial_record) plus in_place and "
                   "unstable; only the listed keys are required."}

TOPICS: dict[str, dict] = {
    "/pushlab/meta": META_SCHEMA,
    "/pushlab/push": PUSH_SCHEMA,
    "/scene": SCENE_UPDATE_SCHEMA,
    "/pushlab/state": STATE_SCHEMA,
    "/tf": FRAME_TRANSFORMS_SCHEMA,
    "/pushlab/events": EVENT_SCHEMA,
    "/pushlab/outcome": OUTCOME_SCHEMA,
}
"""Topic -> JSON schema (its ``title`` is the MCAP schema name)."""

# -- message payloads --------------------------------------------------------------------


def _ns(t_s: float) -> int:
    return round(t_s * 1e9)


def _stamp(t_ns: int) -> dict:
    return {"sec": t_ns // 1_000_000_000, "nsec": t_ns % 1_000_000_000}


def _floats(a: np.ndarray, decimals: int) -> list:
    """Rounded nested lists; non-finite values become None (JSON null)."""
    r = np.round(np.asarray(a, dtype=float), decimals) + 0.0  # no "-0.0"
    return r.tolist() if np.isfinite(r).all() else np.where(np.isfinite(r), r, None).tolist()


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
    return json.dumps(msg, separators=(",", ":"), allow_nan=False).encode()


def _xyz(v: list) -> dict:
    return {"x": v[0], "y": v[1], "z": v[2]}


def _xyzw(q_wxyz: list) -> dict:
    return {"x": q_wxyz[1], "y": q_wxyz[2], "z": q_wxyz[3], "w": q_wxyz[0]}


def _state_messages(ep: Episode) -> Iterator[Stamped]:
    """One ``pushlab.State`` per physics step."""
    info = ep.info
    qpos, qvel = _floats(ep.qpos, _DP), _floats(ep.qvel, _DP)
    com, com_vel = _floats(ep.com_m, _DP_COM), _floats(ep.com_vel_mps, _DP)
    cop_raw = ep.cop_m()
    cop = _floats(np.nan_to_num(cop_raw), _DP)
    loaded = np.isfinite(cop_raw).all(axis=1)
    feet_pos = _floats(ep.foot_pos_m, _DP)
    feet_quat = _floats(ep.xquat[:, list(info.foot_bodies)], _DP)
    soles = _floats(ep.sole_pos_m, _DP)
    pelvis_z, up_z = _floats(ep.pelvis_z_m, _DP), _floats(ep.torso_up_z, _DP)
    push = _floats(ep.push_force_n, _DP_FORCE)
    c_geom = [info.geom_names[g] for g in ep.contact_geom]
    c_pos, c_force = _floats(ep.contact_pos_m, _DP), _floats(ep.contact_force_n, _DP_FORCE)
    bounds = np.searchsorted(ep.contact_step, np.arange(ep.n_steps + 1)).tolist()
    phase = [ep.phases[i] for i in ep.phase_id.tolist()]
    for k, t in enumerate(ep.time_s.tolist()):
        contacts = [{"geom": c_geom[i], "pos_m": c_pos[i], "normal_force_n": c_force[i]}
                    for i in range(bounds[k], bounds[k + 1])]
        feet = {side: {"pos_m": feet_pos[k][s], "quat_wxyz": feet_quat[k][s],
                       "sole_m": soles[k][s]}
                for s, side in enumerate(("left", "right"))}
        yield _ns(t), "/pushlab/state", {
            "time_s": round(t, 9), "qpos": qpos[k], "qvel": qvel[k], "com_m": com[k],
            "com_vel_mps": com_vel[k], "cop_m": cop[k] if loaded[k] else None,
            "contacts": contacts, "feet": feet, "pelvis_z_m": pelvis_z[k],
            "torso_up_z": up_z[k], "phase": phase[k],
            "push_force_n": push[k]}


def _tf_messages(ep: Episode) -> Iterator[Stamped]:
    """``foxglove.FrameTransforms`` world -> every body, decimated to TF_RATE_HZ."""
    every = max(1, round(1.0 / (TF_RATE_HZ * ep.info.timestep_s)))
    steps = np.arange(0, ep.n_steps, every)
    bodies = list(enumerate(ep.info.body_names))[1:]
    pos, quat = _floats(ep.xpos[steps], _DP), _floats(ep.xquat[steps], _DP)
    for i, k in enumerate(steps.tolist()):
        t_ns = _ns(float(ep.time_s[k]))
        stamp = _stamp(t_ns)
        yield t_ns, "/tf", {"transforms": [
            {"timestamp": stamp, "parent_frame_id": "world", "child_frame_id": name,
             "translation": _xyz(pos[i][b]), "rotation": _xyzw(quat[i][b])}
            for b, name in bodies]}


def _pose(pos: np.ndarray, quat_wxyz: np.ndarray) -> dict:
    return {"position": _xyz(_floats(pos, _DP)), "orientation": _xyzw(_floats(quat_wxyz, _DP))}


def _size(v: np.ndarray) -> dict:
    return _xyz(_floats(v, _DP))


def _color(rgba: np.ndarray) -> dict:
    return dict(zip("rgba", _floats(rgba, 3), strict=True))


def scene_update(variant: str) -> dict:
    """A ``foxglove.SceneUpdate``: one frame-locked entity per body, plus the floor."""
    entities: dict[str, dict] = {}
    for s in shapes(variant):
        frame = "world" if s.kind == "plane" else s.body
        ent = entities.setdefault(frame, {
            "timestamp": _stamp(0), "frame_id": frame, "id": "floor" if frame == "world"
            else frame, "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": True,
            "metadata": [], "arrows": [], "cubes": [], "spheres": [], "cylinders": [],
            "lines": [], "triangles": [], "texts": [], "models": []})
        ent["metadata"].append({"key": s.name, "value": s.kind})
        color = _color(s.rgba)
        if s.kind == "plane":
            half = np.array([FLOOR_HALF_SIZE_M, FLOOR_HALF_SIZE_M, 0.001])
            ent["cubes"].append({"pose": _pose(s.pos_m - [0, 0, half[2]], s.quat_wxyz),
                                 "size": _size(2 * half), "color": color})
        elif s.kind == "box":
            ent["cubes"].append({"pose": _pose(s.pos_m, s.quat_wxyz), "size": _size(2 * s.size),
                                 "color": color})
        elif s.kind == "sphere":
            ent["spheres"].append({"pose": _pose(s.pos_m, s.quat_wxyz),
                                   "size": _size(np.full(3, 2 * s.size[0])), "color": color})
        else:
            r, h = s.size[0], s.size[1]
            ent["cylinders"].append({"pose": _pose(s.pos_m, s.quat_wxyz),
                                     "size": _size(np.array([2 * r, 2 * r, 2 * h])),
                                     "bottom_scale": 1.0, "top_scale": 1.0, "color": color})
            ent["spheres"] += [{"pose": _pose(end, s.quat_wxyz),
                                "size": _size(np.full(3, 2 * r)), "color": color}
                               for end in s.capsule_ends_m()]
    return {"deletions": [], "entities": list(entities.values())}


def _one_off_messages(result: TrialResult) -> list[Stamped]:
    """Meta, push and scene at t = 0, the events, and the outcome at the end."""
    spec, ep, info = result.spec, result.episode, result.episode.info
    in_place, required_steps = result.in_place, result.required_steps
    push = spec.push
    meta = {
        "trial_id": spec.trial_id, "pushlab_version": pushlab.__version__,
        "spec": spec.to_dict(), "in_place": in_place, "required_steps": required_steps,
        "unstable": ep.unstable,
        "n_steps": ep.n_steps, "timestep_s": info.timestep_s, "tf_rate_hz": TF_RATE_HZ,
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
    t_end = float(ep.time_s[-1]) + info.timestep_s if ep.n_steps else 0.0
    msgs: list[Stamped] = [(0, "/pushlab/meta", meta), (0, "/pushlab/push", push_msg),
                           (0, "/scene", scene_update(spec.variant))]
    msgs += [(_ns(t), "/pushlab/events", {"time_s": t, "name": name, "data": data})
             for t, name, data in ep.events]
    msgs.append((_ns(t_end), "/pushlab/outcome",
                 result.record | {"in_place": in_place, "unstable": ep.unstable}))
    return sorted(((t, topic, _clean(m)) for t, topic, m in msgs), key=lambda m: m[0])


def _writer(stream: object) -> Writer:
    w = Writer(stream, chunk_size=CHUNK_BYTES, compression=CompressionType.ZSTD)
    w.start(profile="", library=f"pushlab {pushlab.__version__}")
    return w


def write_mcap(path: str | Path, result: TrialResult) -> Path:
    """Write a finished trial to ``path`` (zstd chunks, JSON messages); returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    ep = result.episode
    with path.open("wb") as f:
        w = _writer(f)
        channel = {topic: w.register_channel(topic, "json", w.register_schema(
            schema["title"], "jsonschema", json.dumps(schema, separators=(",", ":")).encode()))
            for topic, schema in TOPICS.items()}
        seq: Counter[str] = Counter()
        stream = heapq.merge(_one_off_messages(result),
                             _state_messages(ep), _tf_messages(ep), key=lambda m: m[0])
        for t_ns, topic, msg in stream:
            w.add_message(channel[topic], log_time=t_ns, data=_encode(msg), publish_time=t_ns,
                          sequence=seq[topic])
            seq[topic] += 1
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
                elif isinstance(rec, Message):
                    w.add_message(channel_ids[rec.channel_id], log_time=rec.log_time,
                                  data=rec.data, publish_time=rec.publish_time,
                                  sequence=rec.sequence)
                    n += 1
        except _TRUNCATED:
            pass
        w.finish()
    return n
