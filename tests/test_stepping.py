"""Stepping strategies (paper IV): the offline search finds controls that recover their
pushes with exactly one step, and the double step takes exactly two, as the record and
the logged contacts both say."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pushlab.control import catch_step as catch
from pushlab.control import trailing_step as trailing
from pushlab.control.planner import upright_pose
from pushlab.control.stepping import SteppingStrategy
from pushlab.control.tables import ControlTable
from pushlab.engine.executor import InlineExecutor
from pushlab.log.mcap_log import trace_from_mcap, write_mcap
from pushlab.model import names as N
from pushlab.model.params import HumanoidParams
from pushlab.search.steps import SearchConfigError, load_config, search_push
from pushlab.sim import queries as Q
from pushlab.sim.outcome import classify
from pushlab.sim.push import PushSpec
from pushlab.sim.state import SimState
from pushlab.trials.run import run_trial
from pushlab.trials.spec import TrialSpec

FORWARD_KGMS = 35.0
"""Beyond every in-place strategy's forward max (hip: 31.6 kg m/s)."""


@pytest.fixture(scope="module")
def searched():
    """search-steps on one forward push with a small grid (no refinement)."""
    theta_s = (0.2, 0.3, 0.4)
    theta_l = (0.15, 0.25, 0.35)
    return search_push(InlineExecutor(), "single-step", "nominal", 0.0, FORWARD_KGMS,
                       theta_s, theta_l, refine_rounds=0)


@pytest.fixture(scope="module")
def searched_double():
    """search-steps for the double step on the same push (its own controls: from its first
    touchdown on the QP holds both feet, which changes which first steps work)."""
    return search_push(InlineExecutor(), "double-step", "nominal", 0.0, FORWARD_KGMS,
                       (0.2, 0.25, 0.3), (0.1, 0.15, 0.2), refine_rounds=0)


def _trial(controls: tuple[float, float], direction_deg: float = 0.0, impulse_kgms: float = FORWARD_KGMS):
    push = PushSpec(direction_deg, impulse_kgms / 0.2, 0.2)
    return run_trial(TrialSpec("single-step", push, options={"controls": controls}))


def test_found_controls_recover_with_one_step_in_record_and_log(searched, tmp_path: Path) -> None:
    sample, grid = searched
    assert sample is not None, f"no cell of the grid recovered: {grid.success}"
    result = _trial(sample.controls_rad)
    assert result.record["recovered"] and result.record["steps_taken"] == 1
    assert result.record["touchdowns"][0]["side"] == result.record["stepping_foot"]
    logged = classify(trace_from_mcap(write_mcap(tmp_path / "step.mcap", result)))
    assert logged.recovered and logged.steps_taken == 1
    assert logged.stepping_foot == result.record["stepping_foot"]
    assert sample.com_vel_mps == pytest.approx(tuple(result.record["com_vel_at_push_end_mps"]))


def test_phase_3_reaches_the_planners_straight_knee_pose(searched) -> None:
    """IV-B: once the CoM is slower than γ the joint targets blend over β3 into the
    planner's pose for the feet where they stand (straight knees), and the body gets
    there: each knee ends within 0.15 rad of the planner's knee for the final feet (with
    the targets held where Phase 2 left them the knees stayed at 0.41 and 0.58 rad)."""
    sample, _ = searched
    episode = _trial(sample.controls_rad).episode
    feet = list(episode.info.foot_bodies)
    yaw = _yaw_rad(episode.xquat[-1, feet])
    pose = upright_pose(HumanoidParams(), episode.xpos[-1, feet], yaw, {})
    angles_rad = dict(zip(N.JOINT_NAMES, episode.qpos[-1, 7:], strict=True))
    for knee in (N.side_name(side, "knee") for side in N.SIDES):
        assert abs(angles_rad[knee] - pose.joints[knee]) < 0.15, (knee, angles_rad[knee], pose.joints[knee])


def test_the_double_step_brings_the_trailing_foot_beside_the_front_one(searched_double,
                                                                        tmp_path: Path) -> None:
    """The searched first-step controls, then the second step (IV intro): the trailing foot
    lifts only with the CoM over the front foot and lands beside it; two steps in the record
    and in the logged contacts; the stance hip holds the pelvis's heading through the
    swing, and the body rises at least a third of the way from its crouch at the second
    touchdown back to its quiescent height (with the crouch held it rose 14 %, measured
    at the single step's searched cell)."""
    sample, grid = searched_double
    assert sample is not None, f"no cell of the grid recovered: {grid.success}"
    push = PushSpec(0.0, FORWARD_KGMS / 0.2, 0.2)
    result = run_trial(TrialSpec("double-step", push, options={"controls": sample.controls_rad}))
    record = result.record
    assert record["recovered"] and record["steps_taken"] == 2
    first, second = record["touchdowns"]
    assert first["side"] == record["stepping_foot"] and second["side"] != first["side"]
    front, beside = np.array(first["position_m"]), np.array(second["position_m"])
    behind_m = front[0] - beside[0]
    assert -trailing.AIM_AHEAD_M - 0.05 < behind_m < trailing.AIM_BACK_M + 0.05
    assert 0.2 < abs(beside[1] - front[1]) < 0.45
    logged = classify(trace_from_mcap(write_mcap(tmp_path / "double.mcap", result)))
    assert logged.recovered and logged.steps_taken == 2
    episode = result.episode
    assert not any(name == "catch" for _, name, _ in episode.events)  # Phase 2 stops this one
    shift_s = next(t for t, name, _ in episode.events if name == "shift")
    lift = episode.phases.index(f"swing-{second['side']}")
    lift_step = int(np.argmax(episode.phase_id == lift))
    assert episode.time_s[lift_step] > shift_s
    front_side = 0 if first["side"] == "left" else 1
    sole = episode.sole_pos_m[lift_step, front_side, :2]
    assert np.linalg.norm(episode.com_m[lift_step, :2] - sole) < 0.08
    swing = episode.phase_id == lift
    pelvis_yaw = _yaw_rad(episode.xquat[swing, episode.info.pelvis_body])
    assert np.abs(np.angle(np.exp(1j * (pelvis_yaw - pelvis_yaw[0])))).max() < np.radians(10)
    landed = int(np.searchsorted(episode.time_s, second["time_s"]))
    standing_m, crouched_m = episode.com_m[0, 2], episode.com_m[landed, 2]
    assert episode.com_m[-1, 2] - crouched_m > (standing_m - crouched_m) / 3


SIDEWAYS_KGMS = 43.0
"""Beyond the hip strategy's sideways max (41.3 kg m/s at -90°) and the quiet double step's
(none above it); the middle of 42-44, where these controls catch (36-38 recover with a slow
trailing step, 40 takes a third, 46 falls; measured with the servo loop, docs/lab-notes.md)."""


@pytest.mark.parametrize("direction_deg", [-90.0, 90.0])
def test_the_double_step_catches_a_sideways_fall_beyond_the_capture_point(direction_deg: float) -> None:
    """Sideways the first step is the unloaded foot's, toward the other; at its touchdown the
    capture point is already outside both feet, so the trailing foot is swung at once
    (catch_step): it lands more than the quiet step's width beyond the first foot, outward
    of the capture point at its landing, and the body stops there with two steps. Pushed
    the other way, the feet land mirrored (within 2 cm)."""
    sign = -1.0 if direction_deg < 0 else 1.0
    push = PushSpec(direction_deg, SIDEWAYS_KGMS / 0.2, 0.2)
    controls = (0.0, 0.25)
    result = run_trial(TrialSpec("double-step", push, options={"controls": controls}))
    record, episode = result.record, result.episode
    assert record["recovered"] and record["steps_taken"] == 2, record["failure_reason"]
    first, second = record["touchdowns"]
    catch_s = next(t for t, name, _ in episode.events if name == "catch")
    assert catch_s == pytest.approx(first["time_s"], abs=0.02)
    beyond_m = sign * (second["position_m"][1] - first["position_m"][1])
    assert beyond_m > trailing.WIDTH_M
    landed = int(np.searchsorted(episode.time_s, second["time_s"]))
    capture_y = episode.capture_point_m()[landed, 1]
    assert sign * (second["position_m"][1] - capture_y) > 0.0
    if sign > 0:
        mirror = run_trial(TrialSpec("double-step", PushSpec(-direction_deg, push.force_n, 0.2),
                                     options={"controls": controls})).record
        assert mirror["recovered"]
        for ours, theirs in zip(record["touchdowns"], mirror["touchdowns"], strict=True):
            assert ours["side"] != theirs["side"]
            assert ours["position_m"][0] == pytest.approx(theirs["position_m"][0], abs=0.02)
            assert ours["position_m"][1] == pytest.approx(-theirs["position_m"][1], abs=0.02)


BACKWARD_KGMS = 49.0
"""Beyond the single step's backward max (30.0 kg m/s) and every in-place strategy's (13.1);
the middle of 48-50, where these controls catch with two steps (40-44 shuffle a third or fall;
measured with the servo loop, docs/lab-notes.md)."""


def test_a_backward_catch_lands_beyond_the_capture_point() -> None:
    """Backward the first step cannot stop the CoM: the catch fires at its touchdown and
    puts the trailing rear sole's centre on the predicted capture point (the heel is 5 cm
    behind the ankle). At the catch's touchdown the capture point lies between the feet,
    in front of the catching ankle, and the body stops there with two steps."""
    push = PushSpec(180.0, BACKWARD_KGMS / 0.2, 0.2)
    result = run_trial(TrialSpec("double-step", push, options={"controls": (-0.163, -0.04)}))
    record, episode = result.record, result.episode
    assert record["recovered"] and record["steps_taken"] == 2, record["failure_reason"]
    first, second = record["touchdowns"]
    catch_s = next(t for t, name, _ in episode.events if name == "catch")
    assert catch_s == pytest.approx(first["time_s"], abs=0.02)
    landed = int(np.searchsorted(episode.time_s, second["time_s"]))
    capture_x = episode.capture_point_m()[landed, 0]
    catching = N.SIDES.index(second["side"])
    assert episode.foot_pos_m[landed, catching, 0] < capture_x < first["position_m"][0]


def test_the_support_polygon_holds_the_standing_com_and_not_a_point_a_metre_ahead(
        model, ix, settled) -> None:
    """catch_step.outside_support_m on the settled stance: negative under the CoM, and a
    metre ahead of it the distance to the toes' front edge."""
    state = SimState(model, settled, ix)
    com = state.com[:2]
    assert catch.outside_support_m(state, com) < 0.0
    toes_m = Q.sole_corners_m(model, settled, np.concatenate(ix.foot_geoms))[:, 0].max()
    ahead = com + np.array([1.0, 0.0])
    assert catch.outside_support_m(state, ahead) == pytest.approx(ahead[0] - toes_m, abs=0.01)


def test_sole_corners_span_each_level_sole_box_and_a_non_box_is_refused(model, ix, settled) -> None:
    """queries.sole_corners_m: the four corners of each box of a standing (level) foot are
    its bottom face, a 2 sx by 2 sy rectangle in the floor plane; a plane is refused by name."""
    geoms = np.concatenate(ix.foot_geoms)
    corners = Q.sole_corners_m(model, settled, geoms).reshape(len(geoms), 4, 2)
    for g, face in zip(geoms, corners, strict=True):
        sx, sy, _ = model.geom_size[g]
        sides = sorted(float(np.linalg.norm(face[i] - face[j])) for i in range(4) for j in range(i + 1, 4))
        rectangle = sorted([2 * sx] * 2 + [2 * sy] * 2 + [2 * np.hypot(sx, sy)] * 2)
        assert sides == pytest.approx(rectangle, abs=1e-3)
        assert face.mean(axis=0) == pytest.approx(settled.geom_xpos[g][:2], abs=1e-3)
    with pytest.raises(ValueError, match=model.geom(ix.floor_geom).name):
        Q.sole_corners_m(model, settled, np.array([ix.floor_geom]))


def _yaw_rad(quat_wxyz: np.ndarray) -> np.ndarray:
    """Heading of the bodies' x axes [rad] from (T, 4) wxyz quaternions."""
    x_axis = Q.rotate_by_quats(quat_wxyz, np.array([1.0, 0.0, 0.0]))
    return np.arctan2(x_axis[:, 1], x_axis[:, 0])


@pytest.mark.parametrize("steps", [0, 3])
def test_a_stepping_strategy_refuses_a_step_count_it_has_no_graph_for(steps: int) -> None:
    """One step (IV-A) or two (IV-B); the step count also names the strategy and its table."""
    with pytest.raises(ValueError, match=f"1 or 2 steps, got {steps}"):
        SteppingStrategy(np.zeros(len(N.JOINT_NAMES)), controls=(0.0, 0.0), steps=steps)


def test_the_searched_table_serves_its_own_push(searched, tmp_path: Path) -> None:
    sample, _ = searched
    path = ControlTable("single-step", "nominal", [sample]).save(tmp_path / "t.json")
    push = PushSpec(0.0, FORWARD_KGMS / 0.2, 0.2)
    record = run_trial(TrialSpec("single-step", push, options={"table": str(path)})).record
    assert record["recovered"] and record["steps_taken"] == 1


def test_the_same_push_beyond_the_in_place_max_fails_in_place() -> None:
    push = PushSpec(0.0, FORWARD_KGMS / 0.2, 0.2)
    assert not run_trial(TrialSpec("hip", push)).record["recovered"]


def test_a_backward_push_beyond_the_in_place_max_is_recovered_with_one_step() -> None:
    """25 kg m/s backward (the ankle and hip strategies hold 13 kg m/s): a step back that
    lands behind the capture point stops the CoM, and both feet then hold it
    (control/contact_qp.py)."""
    push = PushSpec(180.0, 25.0 / 0.2, 0.2)
    assert not run_trial(TrialSpec("hip", push)).record["recovered"]
    sample, grid = search_push(InlineExecutor(), "single-step", "nominal", 180.0, 25.0,
                               (-0.45, -0.35, -0.25), (0.05, 0.15), refine_rounds=0)
    assert sample is not None, f"no cell of the grid recovered: {grid.success}"
    record = run_trial(TrialSpec("single-step", push, options={"controls": sample.controls_rad})).record
    assert record["recovered"] and record["steps_taken"] == 1


def test_mirrored_pushes_step_with_mirrored_feet(searched) -> None:
    sample, _ = searched
    right, left = _trial(sample.controls_rad, -10.0).record, _trial(sample.controls_rad, 10.0).record
    assert right["recovered"] == left["recovered"]
    assert {right["stepping_foot"], left["stepping_foot"]} == {"left", "right"}
    a, b = np.array(right["touchdowns"][0]["position_m"]), np.array(left["touchdowns"][0]["position_m"])
    assert a[0] == pytest.approx(b[0], abs=0.01) and a[1] == pytest.approx(-b[1], abs=0.01)


@pytest.mark.parametrize(("text", "message"), [
    ("strategy: single-step\nsampels: []\n", "unknown key 'sampels'"),
    ("samples:\n  - {direction_deg: 0, impulses_kgms: [-5], theta_s_rad: [0, 1, 3], "
     "theta_l_rad: [0, 1, 3]}\n", "must be > 0"),
    ("samples:\n  - {direction_deg: 0, impulses_kgms: [5], theta_s_rad: [0, 1], theta_l_rad: [0, 1, 3]}\n",
     "theta_s_rad"),
])
def test_bad_search_configs_name_the_problem(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(SearchConfigError, match=message):
        load_config(path)


def test_search_steps_cli_rejects_a_bad_config_and_writes_nothing(tmp_path: Path, run_cli) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("samples:\n  - {direction_deg: 0, impulses_kgms: [-5], theta_s_rad: [0, 1, 3], "
                    "theta_l_rad: [0, 1, 3]}\n")
    out = tmp_path / "table.json"
    code, stderr = run_cli("search-steps", str(path), "--out", str(out))
    assert code == 2 and not out.exists() and "impulses_kgms" in stderr


def test_search_steps_extends_a_table_with_the_pushes_it_lacks(tmp_path: Path) -> None:
    """--extend keeps the table's samples, searches only the config's pushes it lacks and
    records the extension; a push the table has is not simulated again."""
    from pushlab.control.tables import ControlSample
    from pushlab.search.steps import search_steps

    kept = ControlSample(180.0, 20.0, (-0.28, 0.0), (-0.3, 0.2), 0.5, 9)
    base = ControlTable("single-step", "nominal", [kept], {"note": "the starting search"})
    config = tmp_path / "extend.yaml"
    config.write_text("refine_rounds: 0\nsamples:\n"
                      "  - {direction_deg: 180, impulses_kgms: [20], theta_s_rad: [-0.4, -0.2, 2], "
                      "theta_l_rad: [0.1, 0.3, 2]}\n"
                      f"  - {{direction_deg: 0, impulses_kgms: [{FORWARD_KGMS}], "
                      "theta_s_rad: [0.3, 0.35, 2], theta_l_rad: [0.2, 0.25, 2]}\n")
    trials: list[dict] = []
    table, grids = search_steps(load_config(config), InlineExecutor(), on_trial=trials.append, base=base)
    assert len(trials) == 4 and [g.direction_deg for g in grids] == [0.0]
    assert table.samples[0] == kept and len(table.samples) == 2
    new = table.samples[1]
    assert (new.direction_deg, new.impulse_kgms) == (0.0, FORWARD_KGMS)
    assert table.search["note"] == "the starting search"
    (record,) = table.search["extensions"]
    assert [s["direction_deg"] for s in record["added"]] == [0.0]
    assert _trial(new.controls_rad).record["recovered"]


def test_search_steps_refuses_to_extend_another_strategys_table(tmp_path: Path, run_cli) -> None:
    other = ControlTable("double-step", "nominal", []).save(tmp_path / "double.json")
    config = tmp_path / "extend.yaml"
    config.write_text("samples:\n  - {direction_deg: 0, impulses_kgms: [30], theta_s_rad: [0.3, 0.35, 2], "
                      "theta_l_rad: [0.2, 0.25, 2]}\n")
    out = tmp_path / "table.json"
    code, stderr = run_cli("search-steps", str(config), "--out", str(out), "--extend", str(other))
    assert code == 2 and not out.exists()
    assert "double-step" in stderr and "single-step" in stderr and len(stderr.strip().splitlines()) == 1


def test_extending_a_table_that_has_every_push_searches_nothing(tmp_path: Path, run_cli) -> None:
    from pushlab.control.tables import ControlSample

    kept = ControlSample(0.0, 30.0, (0.42, 0.0), (0.3, 0.2), 0.5, 9)
    base = ControlTable("single-step", "nominal", [kept]).save(tmp_path / "base.json")
    config = tmp_path / "extend.yaml"
    config.write_text("samples:\n  - {direction_deg: 0, impulses_kgms: [30], theta_s_rad: [0.3, 0.35, 2], "
                      "theta_l_rad: [0.2, 0.25, 2]}\n")
    out = tmp_path / "table.json"
    code, stderr = run_cli("search-steps", str(config), "--out", str(out), "--extend", str(base))
    assert code == 0 and "nothing to search" in stderr
    assert ControlTable.load(out) == ControlTable.load(base)


def test_the_arms_swing_against_the_step_and_keep_the_stance_foot_from_spinning() -> None:
    """Forward 58 kg m/s, a long step: the swinging leg's angular momentum about the
    vertical goes into the stance foot, on its toes. With the arms swinging against the
    legs (stepping.ARM_SWING_GAIN) the foot turns less than 0.6 of the way by touchdown.
    (Whether these fixed controls then recover is not asserted: with the servo loop the
    arms' step recovers at 60-62 kg m/s and not at 52-58, the held arms' at 55-60;
    docs/lab-notes.md.)"""
    push = PushSpec(0.0, 58.0 / 0.2, 0.2)
    runs = {gain: run_trial(TrialSpec("single-step", push, options={
        "controls": (0.5, -0.15), "arm_swing_gain": gain})) for gain in (1.0, 0.0)}
    yaw_deg = {}
    for gain, result in runs.items():
        episode, touchdown_s = result.episode, result.record["touchdowns"][0]["time_s"]
        stance = N.SIDES.index(N.other_side(result.record["stepping_foot"]))
        swing = episode.time_s <= touchdown_s
        yaw = _yaw_rad(episode.xquat[swing, episode.info.foot_bodies[stance]])
        yaw_deg[gain] = float(np.degrees(np.abs(yaw - yaw[0]).max()))
        if gain:
            angles_rad = episode.qpos[:, 7:]  # after the free joint, in JOINT_NAMES order
            shoulders = [N.JOINT_NAMES.index(N.side_name(s, "shoulder_flex")) for s in N.SIDES]
            swung = np.sign(angles_rad[swing][-1, shoulders] - angles_rad[0, shoulders])
            assert swung[stance] == 1 and swung[1 - stance] == -1, swung
    assert yaw_deg[1.0] < 0.6 * yaw_deg[0.0], yaw_deg
