"""A finished trial as a Rerun recording (``.rrd``), logged in bulk with ``send_columns``.

Entities: ``world/bodies/<body>`` (pose over time; its geoms as static children),
``world/com``, ``world/cop``, ``world/capture_point``, ``world/support_polygon``,
``world/push``, ``world/floor``; ``metrics/...`` scalars at the physics rate; ``events``.
3D data is decimated to SPATIAL_RATE_HZ on the ``sim_time`` timeline.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import RrdReader

from pushlab.log.geometry import FLOOR_HALF_SIZE_M, Shape, shapes, wxyz_to_xyzw
from pushlab.model.builder import load
from pushlab.model.names import CHEST_SITE, JOINTS
from pushlab.sim.episode import Episode
from pushlab.sim.queries import rotate_by_quats, support_polygon
from pushlab.trials.run import TrialResult

SPATIAL_RATE_HZ = 100.0
PUSH_ARROW_M = 0.4
"""Drawn length of the push arrow (its label gives the force)."""
TIMELINE = "sim_time"
_POLYGON_LIFT_M = 0.002
"""The support polygon is drawn just above the floor so it is not z-fighting it."""


def blueprint() -> rrb.Blueprint:
    """The default layout: the 3D world, the metrics plots and the event log."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(name="world", origin="/world", contents="/world/**"),
            rrb.Vertical(rrb.TimeSeriesView(name="metrics", origin="/metrics",
                                            contents="/metrics/**"),
                         rrb.TextLogView(name="events", origin="/events"),
                         row_shares=[4, 1]),
            column_shares=[3, 2]),
        collapse_panels=True)


def _rgba8(rgba: np.ndarray) -> np.ndarray:
    return np.round(np.clip(rgba, 0.0, 1.0) * 255).astype(np.uint8)


def _shape_archetype(s: Shape) -> rr.Boxes3D | rr.Ellipsoids3D | rr.Capsules3D:
    """A geom in its body's frame (rerun capsules run from their origin along +z)."""
    color, quat = [_rgba8(s.rgba)], [wxyz_to_xyzw(s.quat_wxyz)]
    if s.kind == "box":
        return rr.Boxes3D(half_sizes=[s.size], centers=[s.pos_m], quaternions=quat,
                          colors=color, fill_mode="solid")
    if s.kind == "sphere":
        return rr.Ellipsoids3D(half_sizes=[np.full(3, s.size[0])], centers=[s.pos_m],
                               colors=color, fill_mode="solid")
    return rr.Capsules3D(lengths=[2 * s.size[1]], radii=[s.size[0]],
                         translations=[s.capsule_ends_m()[0]], quaternions=quat, colors=color)


def _log_static(rec: rr.RecordingStream, variant: str) -> None:
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    for s in shapes(variant):
        if s.kind == "plane":
            rec.log("world/floor", rr.Boxes3D(
                half_sizes=[[FLOOR_HALF_SIZE_M, FLOOR_HALF_SIZE_M, 0.001]],
                centers=[s.pos_m - [0, 0, 0.001]], colors=[_rgba8(s.rgba)], fill_mode="solid"),
                static=True)
        else:
            rec.log(f"world/bodies/{s.body}/{s.name}", _shape_archetype(s), static=True)
    markers = {"world/com": (0.03, (255, 200, 0)), "world/cop": (0.02, (220, 30, 30)),
               "world/capture_point": (0.025, (30, 120, 255))}
    for path, (radius, color) in markers.items():
        rec.log(path, rr.Points3D.from_fields(radii=radius, colors=color), static=True)
    rec.log("world/support_polygon", rr.LineStrips3D.from_fields(radii=0.004,
                                                                colors=(40, 200, 80)),
            static=True)
    rec.log("world/push", rr.Arrows3D.from_fields(radii=0.015, colors=(255, 60, 200)),
            static=True)


def _support_strips(ep: Episode, steps: np.ndarray) -> list[np.ndarray]:
    """Closed support-polygon outline per step (empty when nothing is loaded)."""
    strips = []
    for k in steps:
        _, pos, force = ep.contacts_at(int(k))
        hull = support_polygon(pos, force)
        if len(hull) > 2:
            hull = np.vstack([hull, hull[:1]])
        strips.append(np.column_stack([hull, np.full(len(hull), _POLYGON_LIFT_M)]))
    return strips


def _log_spatial(rec: rr.RecordingStream, result: TrialResult) -> None:
    ep = result.episode
    steps = np.arange(0, ep.n_steps, max(1, round(1.0 / (SPATIAL_RATE_HZ * ep.info.timestep_s))))
    time = [rr.TimeColumn(TIMELINE, duration=ep.time_s[steps])]
    for b, name in list(enumerate(ep.info.body_names))[1:]:
        rec.send_columns(f"world/bodies/{name}", time, rr.Transform3D.columns(
            translation=ep.xpos[steps, b], quaternion=wxyz_to_xyzw(ep.xquat[steps, b])),
            strict=True)
    rec.send_columns("world/com", time, rr.Points3D.columns(positions=ep.com_m[steps]),
                     strict=True)
    rec.send_columns("world/capture_point", time,
                     rr.Points3D.columns(positions=ep.capture_point_m()[steps]), strict=True)
    cop = ep.cop_m()[steps]
    loaded = np.isfinite(cop).all(axis=1)
    rec.send_columns("world/cop", time, rr.Points3D.columns(positions=cop[loaded])
                     .partition(loaded.astype(int)), strict=True)
    strips = _support_strips(ep, steps)
    rec.send_columns("world/support_polygon", time, rr.LineStrips3D.columns(
        strips=[s for s in strips if len(s)]).partition([int(len(s) > 0) for s in strips]),
        strict=True)
    model, _ = load(result.spec.variant)
    chest = model.site(CHEST_SITE)
    thorax = int(chest.bodyid[0])
    chest_m = ep.xpos[steps, thorax] + rotate_by_quats(ep.xquat[steps, thorax], chest.pos)
    force = ep.push_force_n[steps]
    mag = np.linalg.norm(force, axis=1)
    on = mag > 0
    vec = force[on] / mag[on, None] * PUSH_ARROW_M
    rec.send_columns("world/push", time, rr.Arrows3D.columns(
        vectors=vec, origins=chest_m[on] - vec, labels=[f"{f:.0f} N" for f in mag[on]])
        .partition(on.astype(int)), strict=True)


def _torque_groups(variant: str) -> dict[str, list[tuple[str, int]]]:
    """Joint group (hip, knee, ...) -> its joints' (name, actuator index)."""
    model, _ = load(variant)
    groups: dict[str, list[tuple[str, int]]] = {}
    for j in JOINTS:
        groups.setdefault(j.group, []).append((j.name, int(model.actuator(j.name).id)))
    return groups


def _log_metrics(rec: rr.RecordingStream, result: TrialResult) -> None:
    ep = result.episode
    time = [rr.TimeColumn(TIMELINE, duration=ep.time_s)]
    cop = ep.cop_m()
    loaded = np.isfinite(cop).all(axis=1)
    series = {
        "metrics/com/speed_mps": np.linalg.norm(ep.com_vel_mps[:, :2], axis=1),
        "metrics/com/height_m": ep.com_m[:, 2],
        "metrics/pelvis_z_m": ep.pelvis_z_m,
        "metrics/torso_up_z": ep.torso_up_z,
        "metrics/push/force_n": np.linalg.norm(ep.push_force_n, axis=1),
        "metrics/phase_id": ep.phase_id.astype(float),
    }
    for path, values in series.items():
        rec.send_columns(path, time, rr.Scalars.columns(scalars=values), strict=True)
    for axis, c in (("x", 0), ("y", 1)):
        rec.send_columns(f"metrics/cop/{axis}_m", time, rr.Scalars.columns(
            scalars=cop[loaded, c]).partition(loaded.astype(int)), strict=True)
    phase_legend = ", ".join(f"{i}={p}" for i, p in enumerate(ep.phases))
    rec.log("metrics/phase_id", rr.SeriesLines(names=[f"phase ({phase_legend})"]), static=True)
    for group, joints in _torque_groups(result.spec.variant).items():
        path = f"metrics/torque/{group}_nm"
        rec.log(path, rr.SeriesLines(names=[n for n, _ in joints]), static=True)
        tau = ep.ctrl[:, [a for _, a in joints]]
        rec.send_columns(path, time, rr.Scalars.columns(scalars=tau.ravel())
                         .partition(np.full(ep.n_steps, len(joints))), strict=True)


def _log_events(rec: rr.RecordingStream, ep: Episode) -> None:
    if not ep.events:
        return
    times, texts = zip(*((t, f"{name} {json.dumps(data, default=str)}" if data else name)
                         for t, name, data in ep.events), strict=True)
    rec.send_columns("events", [rr.TimeColumn(TIMELINE, duration=times)],
                     rr.TextLog.columns(text=texts, level=["INFO"] * len(texts)), strict=True)


def write_rrd(path: str | Path, result: TrialResult) -> Path:
    """Write a finished trial to an ``.rrd`` with its default blueprint; returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    spec = result.spec
    rec = rr.RecordingStream("pushlab", recording_id=spec.trial_id)
    rec.save(path, default_blueprint=blueprint())
    rec.send_recording_name(f"{spec.strategy} {spec.push.force_n:g} N "
                            f"@ {spec.push.direction_deg:g} deg ({spec.trial_id})")
    _log_static(rec, spec.variant)
    _log_spatial(rec, result)
    _log_metrics(rec, result)
    _log_events(rec, result.episode)
    rec.flush()
    rec.disconnect()
    return path


def rrd_entity_paths(path: str | Path) -> set[str]:
    """Entity paths of the recording store in an ``.rrd`` (leading ``/`` stripped)."""
    chunks = RrdReader(path).stream().to_chunks()
    return {c.entity_path.lstrip("/") for c in chunks}
