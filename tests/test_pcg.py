"""Pose control graphs, the stepping leg and the Phase 3 planner (paper IV-A, IV-B)."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
from scipy.spatial import ConvexHull, Delaunay

from pushlab.control.pcg import PcgRunner, PoseControlGraph, bind_pose
from pushlab.control.planner import upright_pose
from pushlab.control.stepping import path_duration_s, stepping_leg
from pushlab.model import names as N
from pushlab.model.builder import load, stance_joint_angles
from pushlab.model.params import HumanoidParams

CONFIGS = Path(__file__).resolve().parents[1] / "configs" / "pcg"

GRAPH = {"name": "t", "states": [
    {"name": "lift", "pose": {"swing_knee": 1.0}, "until": {"time_s": 0.2}, "next": "place"},
    {"name": "place", "pose": {"swing_knee": 0.1}, "until": {"swing_contact": True},
     "next": "settle"},
    {"name": "settle", "pose": {}, "until": {"com_speed_below_mps": 0.15}, "next": None}]}


def test_transitions_fire_on_their_events() -> None:
    run = PcgRunner(PoseControlGraph.from_dict(GRAPH))
    run.start(1.0)
    assert not run.update(1.19, swing_contact=True, com_speed_mps=0.0)
    assert run.current == "lift"
    assert run.update(1.2, swing_contact=True, com_speed_mps=0.0) and run.current == "place"
    assert not run.update(1.5, swing_contact=False, com_speed_mps=0.0)
    assert run.update(1.6, swing_contact=True, com_speed_mps=0.5) and run.current == "settle"
    assert not run.update(1.7, swing_contact=True, com_speed_mps=0.15)
    assert run.update(1.8, swing_contact=True, com_speed_mps=0.149) and run.finished
    assert [name for _, name in run.history] == ["lift", "place", "settle", "end"]


@pytest.mark.parametrize(("change", "message"), [
    ({"until": {"time_s": 0.2, "swing_contact": True}}, "exactly one"),
    ({"until": {"sometime": 1}}, "exactly one"),
    ({"next": "nowhere"}, "does not exist"),
    ({"pose": {"swing_elbow_typo": 1.0}}, "unknown leg joint"),
    ({"colour": "red"}, "unknown keys"),
])
def test_malformed_graphs_are_rejected_naming_the_problem(change: dict, message: str) -> None:
    bad = {"name": "bad", "states": [{**GRAPH["states"][0], **change}]}
    with pytest.raises(ValueError, match=message):
        PoseControlGraph.from_dict(bad)


def test_roles_bind_to_the_stepping_leg() -> None:
    pose = {"swing_hip_flex": 0.4, "stance_knee": 0.1, "waist_flex": 0.05}
    assert bind_pose(pose, "right") == {"right_hip_flex": 0.4, "left_knee": 0.1, "waist_flex": 0.05}
    assert bind_pose(pose, "left") == {"left_hip_flex": 0.4, "right_knee": 0.1, "waist_flex": 0.05}


def test_shipped_graphs_load() -> None:
    for path in CONFIGS.glob("*.yaml"):
        graph = PoseControlGraph.load(path)
        assert graph.start in graph.states


def test_a_path_lasts_as_long_as_the_timed_states_from_the_start() -> None:
    """The swing foot's path time is the timed states' total up to the first that waits on
    an event (the crossover's knee unfolds in a timed "reach" before "place")."""
    reach = {"name": "reach", "pose": {"swing_knee": 0.3}, "until": {"time_s": 0.07}, "next": "place"}
    states = [{**GRAPH["states"][0], "next": "reach"}, reach, *GRAPH["states"][1:]]
    assert path_duration_s(PoseControlGraph.from_dict({**GRAPH, "states": states})) == pytest.approx(0.27)
    assert path_duration_s(PoseControlGraph.from_dict(GRAPH)) == pytest.approx(0.2)
    waits = {**GRAPH, "states": [{**GRAPH["states"][1], "next": None}], "start": "place"}
    with pytest.raises(ValueError, match="must end on time_s"):
        path_duration_s(PoseControlGraph.from_dict(waits))


def test_the_unloaded_leg_steps() -> None:
    left, right = np.array([0.0, 0.19]), np.array([0.0, -0.19])
    assert stepping_leg(np.array([0.0, 0.5]), left, right) == "right"
    assert stepping_leg(np.array([0.0, -0.5]), left, right) == "left"
    assert stepping_leg(np.array([0.8, 0.0]), left, right) == "right"


def test_planner_pose_puts_the_com_over_the_feet_with_straight_knees() -> None:
    params = HumanoidParams()
    model, _ = load()
    ankles = np.array([[0.30, 0.20, 0.0744], [-0.02, -0.19, 0.0744]])
    yaw = np.array([0.08, -0.02])
    pose = upright_pose(params, ankles, yaw, stance_joint_angles(params))
    data = mujoco.MjData(model)
    data.qpos[:3] = pose.pelvis_pos_m
    data.qpos[3:7] = [np.cos(pose.pelvis_yaw_rad / 2), 0, 0, np.sin(pose.pelvis_yaw_rad / 2)]
    for name, value in pose.joints.items():
        data.qpos[model.joint(name).qposadr[0]] = value
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    corners = []
    for i, side in enumerate(N.SIDES):
        foot = model.body(N.side_name(side, "foot")).id
        assert data.xpos[foot] == pytest.approx(ankles[i], abs=1e-9)
        assert data.xmat[foot].reshape(3, 3)[:, 2] == pytest.approx([0, 0, 1], abs=1e-9)
        for g in (N.side_name(side, "foot_geom"), N.side_name(side, "toes_geom")):
            gid = model.geom(g).id
            half = model.geom_size[gid]
            for sx in (-1, 1):
                for sy in (-1, 1):
                    corners.append((data.geom_xpos[gid] + data.geom_xmat[gid].reshape(3, 3)
                                    @ (half * [sx, sy, -1]))[:2])
    knees = [pose.joints[N.side_name(s, "knee")] for s in N.SIDES]
    assert min(knees) == 0.0 and max(knees) < 0.15
    hull = ConvexHull(np.array(corners))
    assert Delaunay(np.array(corners)[hull.vertices]).find_simplex(data.subtree_com[1][:2]) >= 0


def test_a_graph_file_is_parsed_once_per_version(tmp_path: Path) -> None:
    """Every stepping strategy loads its graphs: the same file gives the same (read-only)
    graph, an edited one its new content."""
    path = tmp_path / "g.yaml"
    path.write_text("name: g\nstates:\n  - {name: a, until: {time_s: 0.1}}\n")
    first = PoseControlGraph.load(path)
    assert PoseControlGraph.load(path) is first
    path.write_text("name: g\nstates:\n  - {name: b, until: {time_s: 0.25}}\n")
    edited = PoseControlGraph.load(path)
    assert list(edited.states) == ["b"] and edited.states["b"].until["time_s"] == 0.25
