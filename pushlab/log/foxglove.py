"""Foxglove message builders (JSON encoding) and the schemas the MCAP file declares for them.

The schemas are the parts of Foxglove's published ones (``@foxglove/schemas``) that the
messages use, with every field required as Foxglove's are; the test suite validates the
messages against the published files themselves (tests/data/foxglove_schemas).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from pushlab.log.geometry import FLOOR_HALF_SIZE_M, shapes

# -- JSON-schema helpers -----------------------------------------------------------------

NUM, INT, STR, BOOL = ({"type": t} for t in ("number", "integer", "string", "boolean"))


def obj(title: str | None = None, **props: dict) -> dict:
    """A JSON-schema object with every property required."""
    out: dict = {"type": "object", "properties": props, "required": list(props)}
    return out | {"title": title} if title else out


def arr(items: dict) -> dict:
    return {"type": "array", "items": items}


def nullable(schema: dict) -> dict:
    return {"anyOf": [schema, {"type": "null"}]}


_VEC3 = obj("foxglove.Vector3", x=NUM, y=NUM, z=NUM)
_POINT3 = obj("foxglove.Point3", x=NUM, y=NUM, z=NUM)
_QUAT = obj("foxglove.Quaternion", x=NUM, y=NUM, z=NUM, w=NUM)
_TIME = obj("time", sec={"type": "integer", "minimum": 0},
            nsec={"type": "integer", "minimum": 0, "maximum": 999_999_999})
_DURATION = obj("duration", sec=INT, nsec={"type": "integer", "minimum": 0,
                                           "maximum": 999_999_999})
_COLOR = obj("foxglove.Color", r=NUM, g=NUM, b=NUM, a=NUM)
_POSE = obj("foxglove.Pose", position=_VEC3, orientation=_QUAT)
_INDICES = arr({"type": "integer", "minimum": 0})

FRAME_TRANSFORMS_SCHEMA = obj(
    "foxglove.FrameTransforms",
    transforms=arr(obj("foxglove.FrameTransform", timestamp=_TIME, parent_frame_id=STR,
                       child_frame_id=STR, translation=_VEC3, rotation=_QUAT)))
_ENTITY = obj(
    "foxglove.SceneEntity",
    timestamp=_TIME, frame_id=STR, id=STR, lifetime=_DURATION, frame_locked=BOOL,
    metadata=arr(obj("foxglove.KeyValuePair", key=STR, value=STR)),
    arrows=arr(obj("foxglove.ArrowPrimitive", pose=_POSE, shaft_length=NUM,
                   shaft_diameter=NUM, head_length=NUM, head_diameter=NUM, color=_COLOR)),
    cubes=arr(obj("foxglove.CubePrimitive", pose=_POSE, size=_VEC3, color=_COLOR)),
    spheres=arr(obj("foxglove.SpherePrimitive", pose=_POSE, size=_VEC3, color=_COLOR)),
    cylinders=arr(obj("foxglove.CylinderPrimitive", pose=_POSE, size=_VEC3,
                      bottom_scale=NUM, top_scale=NUM, color=_COLOR)),
    lines=arr(obj("foxglove.LinePrimitive", type={"type": "integer", "enum": [0, 1, 2]},
                  pose=_POSE, thickness=NUM, scale_invariant=BOOL, points=arr(_POINT3),
                  color=_COLOR, colors=arr(_COLOR), indices=_INDICES)),
    triangles=arr(obj("foxglove.TriangleListPrimitive", pose=_POSE, points=arr(_POINT3),
                      color=_COLOR, colors=arr(_COLOR), indices=_INDICES)),
    texts=arr(obj("foxglove.TextPrimitive", pose=_POSE, billboard=BOOL, font_size=NUM,
                  scale_invariant=BOOL, color=_COLOR, text=STR)),
    models=arr(obj("foxglove.ModelPrimitive", pose=_POSE, scale=_VEC3, color=_COLOR,
                   override_color=BOOL, url=STR, media_type=STR,
                   data={"type": "string", "contentEncoding": "base64"})))
SCENE_UPDATE_SCHEMA = obj(
    "foxglove.SceneUpdate",
    deletions=arr(obj("foxglove.SceneEntityDeletion", timestamp=_TIME,
                      type={"type": "integer", "enum": [0, 1]}, id=STR)),
    entities=arr(_ENTITY))
LOG_SCHEMA = obj("foxglove.Log", timestamp=_TIME,
                 level={"type": "integer", "enum": [0, 1, 2, 3, 4, 5]}, message=STR,
                 name=STR, file=STR, line={"type": "integer", "minimum": 0})

LOG_LEVELS = {"DEBUG": 1, "INFO": 2, "WARN": 3, "ERROR": 4, "FATAL": 5}
"""foxglove.LogLevel by TextLog level name."""

# -- payloads ----------------------------------------------------------------------------

_DP = 6


def ns(t_s: float) -> int:
    return round(t_s * 1e9)


def stamp(t_ns: int) -> dict:
    return {"sec": t_ns // 1_000_000_000, "nsec": t_ns % 1_000_000_000}


def _floats3(v: object) -> list:
    return v.tolist() if isinstance(v, np.ndarray) else list(v)  # type: ignore[call-overload]


def xyz(v: object) -> dict:
    x, y, z = (round(float(c), _DP) + 0.0 for c in _floats3(v))
    return {"x": x, "y": y, "z": z}


def xyz_list(points: np.ndarray) -> list[dict]:
    """(N, 3) points as foxglove.Point3 dicts, rounded once for the whole array."""
    return [{"x": x, "y": y, "z": z}
            for x, y, z in (np.round(np.asarray(points, dtype=float), _DP) + 0.0).tolist()]


def xyzw(q_wxyz: object) -> dict:
    w, x, y, z = (round(float(c), _DP) + 0.0 for c in _floats3(q_wxyz))
    return {"x": x, "y": y, "z": z, "w": w}


_IDENTITY = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
_ORIGIN = {"position": {"x": 0.0, "y": 0.0, "z": 0.0}, "orientation": _IDENTITY}


def pose(pos: object, quat_wxyz: object | None = None) -> dict:
    """A foxglove.Pose (unrotated without ``quat_wxyz``)."""
    return {"position": xyz(pos),
            "orientation": _IDENTITY if quat_wxyz is None else xyzw(quat_wxyz)}


def color(rgb: tuple[int, ...] | np.ndarray, alpha: float | None = None) -> dict:
    """A foxglove.Color from 0-255 RGB(A) integers or a 0-1 RGBA array."""
    if isinstance(rgb, tuple):
        return _color(rgb, alpha)
    return _color(tuple(np.asarray(rgb, dtype=float).tolist()), alpha)


@lru_cache(maxsize=64)
def _color(rgb: tuple[float, ...], alpha: float | None) -> dict:
    c = np.asarray(rgb, dtype=float)
    c = c / 255.0 if c.max() > 1.0 else c
    r, g, b = (round(float(v), 3) for v in c[:3])
    a = alpha if alpha is not None else (round(float(c[3]), 3) if len(c) > 3 else 1.0)
    return {"r": r, "g": g, "b": b, "a": a}


def entity(entity_id: str, t_ns: int, frame_id: str = "world", frame_locked: bool = False,
           **primitives: list) -> dict:
    """A foxglove.SceneEntity with every primitive list present (empty unless given)."""
    out = {"timestamp": stamp(t_ns), "frame_id": frame_id, "id": entity_id,
           "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": frame_locked, "metadata": [],
           "arrows": [], "cubes": [], "spheres": [], "cylinders": [], "lines": [],
           "triangles": [], "texts": [], "models": []}
    return out | primitives


def deletion(entity_id: str, t_ns: int) -> dict:
    """Delete the entity with this id (type 0, MATCHING_ID)."""
    return {"timestamp": stamp(t_ns), "type": 0, "id": entity_id}


def sphere(centre_m: object, diameter_m: float, rgb: tuple[int, ...]) -> dict:
    return {"pose": pose(centre_m), "size": xyz(np.full(3, diameter_m)), "color": color(rgb)}


def line(points: list[dict], rgb: tuple[int, ...], thickness_m: float, loop: bool = False) -> dict:
    """A line strip (or closed loop) through foxglove.Point3 dicts (:func:`xyz_list`)."""
    return {"type": 1 if loop else 0, "pose": _ORIGIN, "thickness": thickness_m,
            "scale_invariant": False, "points": points, "color": color(rgb),
            "colors": [], "indices": []}


def fan(points: list[dict], rgb: tuple[int, ...], alpha: float) -> dict:
    """A convex polygon (foxglove.Point3 dicts) filled as a triangle fan."""
    idx = [i for k in range(1, len(points) - 1) for i in (0, k, k + 1)]
    return {"pose": _ORIGIN, "points": points,
            "color": color(rgb, alpha), "colors": [], "indices": idx}


def text(at_m: object, label: str, rgb: tuple[int, ...], size_px: float = 14.0) -> dict:
    return {"pose": pose(at_m), "billboard": True, "font_size": size_px, "scale_invariant": True,
            "color": color(rgb), "text": label}


def arrow(origin_m: object, vector_m: object, rgb: tuple[int, ...],
          shaft_diameter_m: float) -> dict:
    """An arrow from ``origin_m`` along ``vector_m`` (foxglove arrows point along pose +x,
    turned onto the vector by the half-way quaternion (1 + u_x, 0, -u_z, u_y))."""
    vx, vy, vz = (float(c) for c in _floats3(vector_m))
    length = math.sqrt(vx * vx + vy * vy + vz * vz)
    head = min(0.3 * length, 4 * shaft_diameter_m)
    ux, uy, uz = (vx / length, vy / length, vz / length) if length > 0 else (1.0, 0.0, 0.0)
    w = 1.0 + ux
    q = (0.0, 0.0, 0.0, 1.0) if w < 1e-9 else (w, 0.0, -uz, uy)
    norm = math.sqrt(sum(c * c for c in q))
    return {"pose": pose(origin_m, [c / norm for c in q]),
            "shaft_length": round(length - head, _DP), "shaft_diameter": shaft_diameter_m,
            "head_length": round(head, _DP), "head_diameter": 2 * shaft_diameter_m,
            "color": color(rgb)}


def log(t_ns: int, level: str, message: str, name: str) -> dict:
    """A foxglove.Log line (``level`` a TextLog level name: INFO, WARN, ERROR)."""
    return {"timestamp": stamp(t_ns), "level": LOG_LEVELS[level], "message": message,
            "name": name, "file": "", "line": 0}


def scene_update(variant: str) -> dict:
    """The body as a ``foxglove.SceneUpdate``: one frame-locked entity per body (capsules as a
    cylinder and two spheres), plus the floor."""
    entities: dict[str, dict] = {}
    for s in shapes(variant):
        frame = "world" if s.kind == "plane" else s.body
        ent = entities.setdefault(frame, entity("floor" if frame == "world" else frame, 0,
                                                frame_id=frame, frame_locked=True))
        ent["metadata"].append({"key": s.name, "value": s.kind})
        c = color(s.rgba)
        if s.kind == "plane":
            half = np.array([FLOOR_HALF_SIZE_M, FLOOR_HALF_SIZE_M, 0.001])
            ent["cubes"].append({"pose": pose(s.pos_m - [0, 0, half[2]], s.quat_wxyz),
                                 "size": xyz(2 * half), "color": c})
        elif s.kind == "box":
            ent["cubes"].append({"pose": pose(s.pos_m, s.quat_wxyz), "size": xyz(2 * s.size),
                                 "color": c})
        elif s.kind == "sphere":
            ent["spheres"].append({"pose": pose(s.pos_m, s.quat_wxyz),
                                   "size": xyz(np.full(3, 2 * s.size[0])), "color": c})
        else:
            r, h = s.size[0], s.size[1]
            ent["cylinders"].append({"pose": pose(s.pos_m, s.quat_wxyz),
                                     "size": xyz(np.array([2 * r, 2 * r, 2 * h])),
                                     "bottom_scale": 1.0, "top_scale": 1.0, "color": c})
            ent["spheres"] += [{"pose": pose(end, s.quat_wxyz),
                                "size": xyz(np.full(3, 2 * r)), "color": c}
                               for end in s.capsule_ends_m()]
    return {"deletions": [], "entities": list(entities.values())}
