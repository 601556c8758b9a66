"""A finished trial as a Rerun recording (``.rrd``), logged in bulk with ``send_columns``.

Entities (docs/recordings.md has the full reference): ``world/bodies/<body>`` (pose over
time, its geoms as solid static children), ``world/com`` (the CoM's ground projection) with
``world/com_trail`` and ``world/com_plumb``, ``world/cop``, ``world/capture_point``,
``world/support_polygon``, ``world/soles``, ``world/grf`` (ground reaction arrows),
``world/footsteps/...`` (aims, capture point at touchdown, actual steps), ``world/push``
(arrow ending at the body surface), ``world/follow`` (the frame the cameras follow),
``metrics/...`` (one unit per plot), ``phase`` (a state track) and ``events`` (with the
verdict). 3D data is decimated to SPATIAL_RATE_HZ, plots
are at the physics rate, on the ``sim_time`` timeline. The verdict is in the recording's
name and its ``outcome`` property, sent before any data.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr
from rerun.chunk import RrdReader

from pushlab.atomic import atomic_path
from pushlab.log import blueprint as B
from pushlab.log.balance import Balance, balance, drawn_steps, foot_load
from pushlab.log.geometry import (
    FLOOR_HALF_SIZE_M,
    Shape,
    box_bottom_outline_m,
    shapes,
    wxyz_to_xyzw,
)
from pushlab.log.push_arrow import push_arrows
from pushlab.log.story import event_lines, footsteps, verdict
from pushlab.log.style import (
    COLORS,
    GRF_M_PER_WEIGHT,
    LIFT_M,
    MARKER_DIAMETER_M,
    MARKER_Z_M,
    SIDE_COLORS,
    STEP_COLOR,
    TRAIL_EVERY,
    TRAIL_S,
    on_ground,
    torque_groups,
)
from pushlab.trials.run import TrialResult

SPATIAL_RATE_HZ = 100.0
TIMELINE = "sim_time"


def _rgba8(rgba: np.ndarray) -> np.ndarray:
    return np.round(np.clip(rgba, 0.0, 1.0) * 255).astype(np.uint8)


def _shape_archetype(s: Shape) -> rr.Boxes3D | rr.Ellipsoids3D | rr.Capsules3D:
    """A geom, solid, in its body's frame (rerun capsules run from their origin along +z)."""
    color, quat = [_rgba8(s.rgba)], [wxyz_to_xyzw(s.quat_wxyz)]
    if s.kind == "box":
        return rr.Boxes3D(half_sizes=[s.size], centers=[s.pos_m], quaternions=quat,
                          colors=color, fill_mode="solid")
    if s.kind == "sphere":
        return rr.Ellipsoids3D(half_sizes=[np.full(3, s.size[0])], centers=[s.pos_m],
                               colors=color, fill_mode="solid")
    return rr.Capsules3D(lengths=[2 * s.size[1]], radii=[s.size[0]],
                         translations=[s.capsule_ends_m()[0]], quaternions=quat, colors=color,
                         fill_mode="solid")


def _log_static(rec: rr.RecordingStream, variant: str) -> None:
    rec.log(B.WORLD, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    for s in shapes(variant):
        if s.kind == "plane":
            rec.log(f"{B.WORLD}/floor", rr.Boxes3D(
                half_sizes=[[FLOOR_HALF_SIZE_M, FLOOR_HALF_SIZE_M, 0.001]],
                centers=[s.pos_m - [0, 0, 0.001]], colors=[(205, 205, 200)], fill_mode="solid"),
                static=True)
        else:
            rec.log(f"{B.BODIES}/{s.body}/{s.name}", _shape_archetype(s), static=True)
    for name in ("com", "cop", "capture_point"):
        rec.log(f"{B.BALANCE}/{name}", rr.Points3D.from_fields(
            radii=MARKER_DIAMETER_M[name] / 2, colors=COLORS[name],
                                                               show_labels=False), static=True)
    lines = {"com_trail": ("com", 0.006), "com_plumb": ("com", 0.004),
             "support_polygon": ("support", 0.007), "soles": ("soles", 0.003)}
    for name, (color, radius) in lines.items():
        rec.log(f"{B.BALANCE}/{name}", rr.LineStrips3D.from_fields(radii=radius,
                                                                  colors=COLORS[color]),
                static=True)
    rec.log(f"{B.BALANCE}/grf", rr.Arrows3D.from_fields(radii=0.012, colors=COLORS["grf"]),
            static=True)
    rec.log(B.PUSH, rr.Arrows3D.from_fields(radii=0.02, colors=COLORS["push"]), static=True)
    for kind in ("aim", "capture_point", "actual"):
        rec.log(f"{B.FOOTSTEPS}/{kind}", rr.Points3D.from_fields(
            radii=MARKER_DIAMETER_M["aim"] / 2.5, colors=COLORS[STEP_COLOR[kind]]), static=True)


def _optional_points(rec: rr.RecordingStream, path: str, time: list, pts: np.ndarray) -> None:
    """Points that exist only where finite (an empty batch clears the previous one)."""
    ok = np.isfinite(pts).all(axis=1)
    rec.send_columns(path, time, rr.Points3D.columns(positions=pts[ok]).partition(ok.astype(int)),
                     strict=True)


def _strips(rec: rr.RecordingStream, path: str, time: list, strips: list[np.ndarray]) -> None:
    """One line strip per frame, or none where it has fewer than two points."""
    keep = [len(s) > 1 for s in strips]
    rec.send_columns(path, time, rr.LineStrips3D.columns(
        strips=[s for s, k in zip(strips, keep, strict=True) if k]).partition(
        np.array(keep, dtype=int)), strict=True)


def _log_world(rec: rr.RecordingStream, result: TrialResult, bal: Balance) -> None:
    ep, steps = result.episode, bal.steps
    time = [rr.TimeColumn(TIMELINE, duration=bal.time_s)]
    for b, name in list(enumerate(ep.info.body_names))[1:]:
        rec.send_columns(f"{B.BODIES}/{name}", time, rr.Transform3D.columns(
            translation=ep.xpos[steps, b], quaternion=wxyz_to_xyzw(ep.xquat[steps, b])),
            strict=True)
    follow = np.zeros((len(steps), 3))
    follow[:, :2] = ep.xpos[steps, ep.info.pelvis_body, :2]
    rec.send_columns(B.FOLLOW, time, rr.Transform3D.columns(translation=follow), strict=True)
    ground = on_ground(bal.com_m, MARKER_Z_M["com"])
    rec.send_columns(f"{B.BALANCE}/com", time, rr.Points3D.columns(positions=ground), strict=True)
    n_trail = max(2, round(TRAIL_S * SPATIAL_RATE_HZ))
    _strips(rec, f"{B.BALANCE}/com_trail", time,
            [np.vstack([ground[max(0, i - n_trail):i:TRAIL_EVERY], ground[i:i + 1]])
             for i in range(len(steps))])
    _strips(rec, f"{B.BALANCE}/com_plumb", time, list(np.stack([bal.com_m, ground], axis=1)))
    _optional_points(rec, f"{B.BALANCE}/cop", time, on_ground(bal.cop_m, MARKER_Z_M["cop"]))
    rec.send_columns(f"{B.BALANCE}/capture_point", time,
                     rr.Points3D.columns(positions=on_ground(bal.capture_point_m,
                                                             MARKER_Z_M["capture_point"])),
                     strict=True)
    _strips(rec, f"{B.BALANCE}/support_polygon", time,
            [np.column_stack([np.vstack([p, p[:1]]), np.full(len(p) + 1, LIFT_M)])
             if len(p) > 2 else np.column_stack([p, np.full(len(p), LIFT_M)])
             for p in bal.support])
    foot_bodies = {ep.info.body_names[b]: b for b in ep.info.foot_bodies}
    boxes = [s for s in shapes(result.spec.variant) if s.body in foot_bodies and s.kind == "box"]
    outlines = np.concatenate([box_bottom_outline_m(s, ep.xpos[steps, foot_bodies[s.body]],
                                                    ep.xquat[steps, foot_bodies[s.body]])
                               for s in boxes], axis=1)  # (N, 5 * boxes, 3)
    outlines[..., 2] = np.maximum(outlines[..., 2], LIFT_M)
    rec.send_columns(f"{B.BALANCE}/soles", time, rr.LineStrips3D.columns(
        strips=list(outlines.reshape(-1, 5, 3))).partition(np.full(len(steps), len(boxes))),
        strict=True)
    weight_n = ep.info.total_mass_kg * ep.info.gravity_mps2
    loaded = np.isfinite(bal.foot_cop_m).all(axis=2) & (bal.foot_force_n > 0)
    up = np.zeros((int(loaded.sum()), 3))
    up[:, 2] = bal.foot_force_n[loaded] / weight_n * GRF_M_PER_WEIGHT
    rec.send_columns(f"{B.BALANCE}/grf", time, rr.Arrows3D.columns(
        origins=on_ground(bal.foot_cop_m[loaded]), vectors=up).partition(loaded.sum(axis=1)),
        strict=True)
    origins, vectors, on = push_arrows(result, steps)
    labels = [f"{f:.0f} N" for f in np.linalg.norm(ep.push_force_n[steps[on]], axis=1)]
    rec.send_columns(B.PUSH, time, rr.Arrows3D.columns(
        origins=origins, vectors=vectors, labels=labels).partition(on.astype(int)), strict=True)


def _log_footsteps(rec: rr.RecordingStream, result: TrialResult) -> None:
    """Each kind's footsteps so far, logged when one is added."""
    seen: dict[str, list] = {}
    for f in footsteps(result):
        seen.setdefault(f.kind, []).append(f)
        rec.set_time(TIMELINE, duration=f.time_s)
        rec.log(f"{B.FOOTSTEPS}/{f.kind}", rr.Points3D(
            positions=[on_ground(s.position_m) for s in seen[f.kind]],
            labels=[s.label for s in seen[f.kind]], show_labels=f.kind == "actual"))
    rec.reset_time()


def _series(rec: rr.RecordingStream, path: str, name: str, time_s: np.ndarray,
            values: np.ndarray, color: tuple[int, int, int] | None = None) -> None:
    ok = np.isfinite(values)
    rec.log(path, rr.SeriesLines(names=[name], widths=[1.5],
                                 colors=None if color is None else [color]), static=True)
    rec.send_columns(path, [rr.TimeColumn(TIMELINE, duration=time_s[ok])],
                     rr.Scalars.columns(scalars=values[ok]), strict=True)


def _log_plots(rec: rr.RecordingStream, result: TrialResult, bal: Balance) -> None:
    ep = result.episode
    t = ep.time_s
    _series(rec, f"{B.PLOT_MARGIN}/margin", "capture point to support edge", bal.time_s,
            bal.margin_m, COLORS["capture_point"])
    _series(rec, f"{B.PLOT_MARGIN}/edge", "support edge", bal.time_s[[0, -1]], np.zeros(2),
            COLORS["support"])
    _series(rec, f"{B.PLOT_HEIGHT}/com", "CoM", t, ep.com_m[:, 2], COLORS["com"])
    _series(rec, f"{B.PLOT_HEIGHT}/pelvis", "pelvis", t, ep.pelvis_z_m, (160, 160, 160))
    _series(rec, B.PLOT_SPEED, "CoM speed", t, np.linalg.norm(ep.com_vel_mps[:, :2], axis=1),
            COLORS["com"])
    _series(rec, B.PLOT_PUSH, "push", t, np.linalg.norm(ep.push_force_n, axis=1), COLORS["push"])
    forces, _ = foot_load(ep)
    for s, side in enumerate(("left", "right")):
        _series(rec, f"{B.PLOT_FEET}/{side}", f"{side} foot", t, forces[:, s], SIDE_COLORS[s])
    for group, joints in torque_groups(result.spec.variant).items():
        path = f"{B.PLOT_TORQUE}/{group}"
        rec.log(path, rr.SeriesLines(names=[n for n, _ in joints]), static=True)
        tau = ep.torque_nm[:, [a for _, a in joints]]
        rec.send_columns(path, [rr.TimeColumn(TIMELINE, duration=t)], rr.Scalars.columns(
            scalars=tau.ravel()).partition(np.full(ep.n_steps, len(joints))), strict=True)


def _log_story(rec: rr.RecordingStream, result: TrialResult) -> None:
    ep = result.episode
    change = np.flatnonzero(np.diff(ep.phase_id, prepend=-1) != 0)
    rec.send_columns(B.PHASE, [rr.TimeColumn(TIMELINE, duration=ep.time_s[change])],
                     rr.StateChange.columns(state=[ep.phases[i] for i in ep.phase_id[change]]),
                     strict=True)
    lines = event_lines(result)
    rec.send_columns(B.EVENTS, [rr.TimeColumn(TIMELINE, duration=[x.time_s for x in lines])],
                     rr.TextLog.columns(text=[x.text for x in lines],
                                        level=[x.level for x in lines]), strict=True)


def recording_name(result: TrialResult) -> str:
    """``<strategy> <force> N toward <dir> deg: <verdict> (<trial id>)``."""
    spec = result.spec
    return (f"{spec.strategy} {spec.push.force_n:g} N toward {spec.push.direction_deg:g} deg: "
            f"{verdict(result).short} ({spec.trial_id})")


def write_rrd(path: str | Path, result: TrialResult) -> Path:
    """Write a finished trial to an ``.rrd`` with its default blueprint, whole or not at all;
    returns the path."""
    path = Path(path)
    spec, ep = result.spec, result.episode
    groups = torque_groups(spec.variant)
    layout = B.blueprint(float(ep.xpos[0, ep.info.pelvis_body, 2]), spec.push.direction_deg,
                         list(groups))
    v = verdict(result)
    with atomic_path(path) as tmp:
        rec = rr.RecordingStream("pushlab", recording_id=spec.trial_id)
        rec.save(tmp, default_blueprint=layout)
        rec.send_recording_name(recording_name(result))
        rec.send_property("outcome", rr.AnyValues(
            recovered=v.recovered, verdict=v.text, verdict_time_s=v.time_s,
            failure_reason=result.outcome.failure_reason or "",
            steps_taken=result.outcome.steps_taken))
        _log_static(rec, spec.variant)
        bal = balance(ep, drawn_steps(ep, SPATIAL_RATE_HZ))
        _log_story(rec, result)
        _log_world(rec, result, bal)
        _log_footsteps(rec, result)
        _log_plots(rec, result, bal)
        rec.flush()
        rec.disconnect()
    return path


def rrd_entity_paths(path: str | Path) -> set[str]:
    """Entity paths of the recording store in an ``.rrd`` (leading ``/`` stripped)."""
    chunks = RrdReader(path).stream().to_chunks()
    return {c.entity_path.lstrip("/") for c in chunks}
