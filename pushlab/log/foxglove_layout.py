"""The Foxglove layout shipped as docs/foxglove-layout.json: the rerun blueprint's views.

Left: a 3D panel following the pelvis (the body from ``/scene`` + ``/tf``, the
``/markers/...`` topics), the phase as a state-transitions track, the event log. Right: a
top view of the ground markers and one plot per meaning and unit from ``/plots``. The test
suite checks the committed file equals :func:`layout` and that every path it plots exists
in a written MCAP file.
"""

from __future__ import annotations

import json
from pathlib import Path

from pushlab.log.markers import MARKER_TOPICS

PLOTS: dict[str, tuple[str, list[tuple[str, str]]]] = {
    "Plot!margin": ("stability margin: capture point inside support > 0 [m]",
                    [("/plots.stability_margin_m", "capture point to support edge")]),
    "Plot!height": ("height [m]", [("/plots.com_height_m", "CoM"),
                                   ("/plots.pelvis_height_m", "pelvis")]),
    "Plot!speed": ("CoM horizontal speed [m/s]", [("/plots.com_speed_mps", "CoM speed")]),
    "Plot!push": ("push force [N]", [("/plots.push_force_n", "push")]),
    "Plot!feet": ("foot contact force [N]", [("/plots.foot_force_n.left", "left foot"),
                                             ("/plots.foot_force_n.right", "right foot")]),
    "Plot!hip": ("hip torque [N m]", [(f"/plots.torque_nm.hip.{side}_hip_{axis}",
                                       f"{side} hip {axis}")
                                      for side in ("left", "right")
                                      for axis in ("flex", "abd", "rot")]),
}
"""Panel id -> (title, [(message path, label)])."""

FOLLOW_FRAME = "pelvis"


def _plot(title: str, paths: list[tuple[str, str]]) -> dict:
    return {"foxglovePanelTitle": title, "paths": [
        {"value": value, "label": label, "enabled": True, "timestampMethod": "receiveTime"}
        for value, label in paths],
        "showLegend": True, "legendDisplay": "floating", "showXAxisLabels": True,
        "showYAxisLabels": True, "isSynced": True, "xAxisVal": "timestamp"}


def _three_d(title: str, distance_m: float, phi_deg: float, topics: list[str]) -> dict:
    return {"foxglovePanelTitle": title, "followTf": FOLLOW_FRAME,
            "followMode": "follow-position",
            "cameraState": {"perspective": True, "distance": distance_m, "phi": phi_deg,
                            "thetaOffset": -60, "targetOffset": [0, 0, 0],
                            "target": [0, 0, 0], "targetOrientation": [0, 0, 0, 1],
                            "fovy": 45, "near": 0.05, "far": 100},
            "scene": {"transforms": {"showLabel": False, "axisScale": 0.1}},
            "transforms": {}, "layers": {},
            "topics": {t: {"visible": True} for t in topics}}


def layout() -> dict:
    """The layout as Foxglove's "Import from file" reads it."""
    config = {
        "3D!body": _three_d("body: push magenta, ground reactions orange", 3.0, 70,
                            ["/scene", *MARKER_TOPICS]),
        "3D!top": _three_d("from above: CoM yellow, CoP red, capture point blue, "
                           "support green", 1.6, 0, ["/markers/balance", "/markers/footsteps"]),
        "StateTransitions!phase": {"foxglovePanelTitle": "phase", "isSynced": True, "paths": [
            {"value": "/plots.phase", "label": "phase", "enabled": True,
             "timestampMethod": "receiveTime"}]},
        "RosOut!events": {"foxglovePanelTitle": "events and verdict", "searchTerms": [],
                          "minLogLevel": 1, "topicToRender": "/events"},
        **{pid: _plot(title, paths) for pid, (title, paths) in PLOTS.items()},
    }
    plots = list(PLOTS)

    def column(ids: list[str]) -> str | dict:
        if len(ids) == 1:
            return ids[0]
        half = len(ids) // 2
        return {"direction": "column", "first": column(ids[:half]),
                "second": column(ids[half:]), "splitPercentage": 100 * half / len(ids)}

    left = {"direction": "column", "first": "3D!body", "splitPercentage": 70,
            "second": {"direction": "column", "first": "StateTransitions!phase",
                       "second": "RosOut!events", "splitPercentage": 30}}
    right = {"direction": "column", "first": "3D!top", "splitPercentage": 30,
             "second": {"direction": "row", "first": column(plots[::2]),
                        "second": column(plots[1::2])}}
    return {"configById": config, "globalVariables": {}, "userNodes": {},
            "playbackConfig": {"speed": 1},
            "layout": {"direction": "row", "first": left, "second": right,
                       "splitPercentage": 50}}


def write_layout(path: str | Path) -> Path:
    """Write :func:`layout` as indented JSON; returns the path."""
    path = Path(path)
    path.write_text(json.dumps(layout(), indent=2) + "\n")
    return path
