"""The default rerun layout of a trial recording: the body first, then balance, then plots.

Left: the 3D world with the camera on the pelvis (it follows it), the phase as a state
track and the event log with the verdict. Right: a top view of the ground markers
(support polygon, CoP, capture point, CoM projection, footsteps) and one plot per
meaning and unit: the stability margin [m], CoM and pelvis height [m], CoM speed [m/s],
push force [N], foot contact forces [N], joint torques by group [N·m] (tabs).
"""

from __future__ import annotations

import math

import numpy as np
import rerun.blueprint as rrb

WORLD = "world"
BODIES = "world/bodies"
FOLLOW = "world/follow"
"""A frame at the pelvis's ground projection, unrotated: both 3D views are drawn in it, so
their cameras follow the body's travel but not its sway or turn."""
BALANCE = "world"
"""Parent of the balance marks (docs/design.md "Interfaces"): world/com (the CoM's ground projection),
world/com_trail, world/com_plumb, world/cop, world/capture_point, world/support_polygon,
world/soles, world/grf."""
TOP_VIEW_MARKS = ("com", "com_trail", "cop", "capture_point", "support_polygon", "soles")
FOOTSTEPS = "world/footsteps"
PUSH = "world/push"
PHASE = "phase"
EVENTS = "events"
PLOT_MARGIN = "metrics/stability_margin"
PLOT_HEIGHT = "metrics/height"
PLOT_SPEED = "metrics/com_speed"
PLOT_PUSH = "metrics/push_force"
PLOT_FEET = "metrics/foot_force"
PLOT_TORQUE = "metrics/torque"

EYE_DISTANCE_M = 2.1
"""Horizontal distance of the default camera from the pelvis's ground projection."""
EYE_HEIGHT_M = 0.45
"""Camera height above the point it looks at (90 % of the standing pelvis height, about mid-body)."""
EYE_AZIMUTH_DEG = -70.0
"""Where the camera stands, counter-clockwise from the push direction: beside the push so the
arrow and the step are seen across, a little in front of the body."""
TOP_VIEW_HEIGHT_M = 1.0


def _eye(pelvis_z_m: float, push_direction_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """Camera position and target in the FOLLOW frame."""
    a = math.radians(push_direction_deg + EYE_AZIMUTH_DEG)
    target = np.array([0.0, 0.0, 0.9 * pelvis_z_m])
    eye = target + np.array([EYE_DISTANCE_M * math.cos(a), EYE_DISTANCE_M * math.sin(a),
                             EYE_HEIGHT_M])
    return eye, target


def _plot(origin: str, name: str, unit: str, legend: bool = True) -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(origin=origin, name=f"{name} [{unit}]",
                              plot_legend=rrb.PlotLegend(corner="RightTop", visible=legend))


def blueprint(pelvis_z_m: float, push_direction_deg: float,
              torque_groups: list[str]) -> rrb.Blueprint:
    """The layout for a trial whose pelvis starts ``pelvis_z_m`` high, pushed toward
    ``push_direction_deg``, with one torque plot per joint group."""
    eye, target = _eye(pelvis_z_m, push_direction_deg)
    world = rrb.Spatial3DView(
        name="body: push magenta, ground reactions orange", origin=FOLLOW,
        contents=[f"/{WORLD}/**", f"- /{BALANCE}/soles"],
        eye_controls=rrb.EyeControls3D(position=eye, look_target=target, eye_up=(0, 0, 1)),
        line_grid=rrb.LineGrid3D(visible=False))
    a = math.radians(push_direction_deg)
    up = (-math.sin(a), math.cos(a), 0.0)  # the push points right, along the wide side
    top = rrb.Spatial3DView(
        name="from above, push to the right: CoM yellow, CoP red, capture point blue, "
             "support green", origin=FOLLOW,
        contents=[f"/{BALANCE}/{m}" for m in TOP_VIEW_MARKS] + [f"/{FOOTSTEPS}/**"],
        eye_controls=rrb.EyeControls3D(position=(-0.001 * up[0], -0.001 * up[1],
                                                 TOP_VIEW_HEIGHT_M),
                                       look_target=(0.0, 0.0, 0.0), eye_up=up),
        line_grid=rrb.LineGrid3D(visible=True, spacing=0.1))
    torques = rrb.Tabs(*[_plot(f"{PLOT_TORQUE}/{g}", f"{g} torque", "N·m")
                         for g in torque_groups], name="joint torques")
    plots = rrb.Grid(
        _plot(PLOT_MARGIN, "stability margin (capture point inside support > 0)", "m",
              legend=False),
        _plot(PLOT_HEIGHT, "height", "m"),
        _plot(PLOT_SPEED, "CoM horizontal speed", "m/s", legend=False),
        _plot(PLOT_PUSH, "push force", "N", legend=False),
        _plot(PLOT_FEET, "foot contact force", "N"),
        torques, grid_columns=2)
    events = rrb.TextLogView(origin=EVENTS, name="events and verdict",
                             columns=rrb.TextLogColumns(text_log_columns=["LogLevel", "Body"]))
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(world, rrb.StateTimelineView(origin=PHASE, name="phase"), events,
                         row_shares=[6, 1, 2]),
            rrb.Vertical(top, plots, row_shares=[2, 3]),
            column_shares=[1, 1]),
        rrb.TimePanel(state="collapsed", timeline="sim_time", play_state="paused"),
        collapse_panels=True)
