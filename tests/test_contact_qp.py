"""The double-support inverse dynamics (control/contact_qp.py): Newton's law in its answer,
its wrenches inside their cones, and its goals realised by MuJoCo's contact physics."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from pushlab.control import contact_qp as C
from pushlab.control.torso import body_yaw, heading_tilt
from pushlab.sim import queries as Q
from pushlab.sim import servo
from pushlab.sim.state import SimState


def _goal(state: SimState, com_acc_mps2) -> C.WholeBodyGoal:
    """Hold the current pose, pelvis and CoM height; ask for ``com_acc_mps2``."""
    pitch = heading_tilt(state, state.ix.pelvis_body)[0]
    return C.WholeBodyGoal(np.asarray(com_acc_mps2, dtype=float), body_yaw(state, state.ix.pelvis_body),
                           pitch, state.q.copy(), np.ones(len(state.q)))


def _run(model, data, ix, com_acc_mps2, duration_s: float) -> tuple[SimState, list[np.ndarray]]:
    """Step the settled stance under the QP's torques for ``duration_s``; the floor loads."""
    state = SimState(model, data, ix)
    goal = _goal(state, com_acc_mps2)
    loads = []
    for _ in range(round(duration_s / model.opt.timestep)):
        mujoco.mj_step1(model, data)
        state.refresh()
        solution = C.double_support_torques(state, goal)
        assert solution is not None
        servo.command(data, ix, solution.torque_nm)
        mujoco.mj_step2(model, data)
        geoms, _, force = Q.ground_contacts(data, ix)
        side = ix.geom_foot_side[geoms]
        loads.append(np.array([force[side == s].sum() for s in (0, 1)]))
    state.refresh()
    return state, loads


def test_the_answer_obeys_newton_and_its_wrench_cones(model, ix, settled) -> None:
    """A forward CoM acceleration no CoP can give (4 m/s² needs the CoP 0.4 m ahead): the
    feet's forces and gravity give the answer's CoM acceleration (the root rows are
    Newton's law), each foot presses, and its CoP stays inside the rear sole."""
    state = SimState(model, settled, ix)
    solution = C.double_support_torques(state, _goal(state, [4.0, 0.0, 0.0]))
    assert solution is not None
    jac = np.zeros((3, model.nv))
    mujoco.mj_jacSubtreeCom(model, settled, jac, ix.pelvis_body)
    com_acc = jac @ solution.qacc  # J̇ q̇ = 0 at rest
    gravity = np.array([0.0, 0.0, -ix.gravity_mps2])
    newton = solution.wrench[:, :3].sum(axis=0) / ix.total_mass_kg + gravity
    assert com_acc == pytest.approx(newton, abs=1e-3)
    assert 0.0 < com_acc[0] < 4.0
    for side, body in enumerate(ix.foot_body):
        frame = settled.xmat[body].reshape(3, 3)
        force, torque = frame.T @ solution.wrench[side, :3], frame.T @ solution.wrench[side, 3:]
        assert force[2] >= C.MIN_NORMAL_FORCE_N - 1e-6
        cop_x = -torque[1] / force[2]
        assert ix.sole_heel_x_m + C.SOLE_MARGIN_M - 1e-6 <= cop_x <= ix.sole_mtp_x_m - C.SOLE_MARGIN_M + 1e-6
        assert abs(torque[0] / force[2]) <= ix.sole_half_width_m - C.SOLE_MARGIN_M + 1e-6


def test_the_quiet_stance_stays_still_with_the_weight_on_both_feet(model, ix, settled) -> None:
    com0 = SimState(model, settled, ix).com.copy()
    state, loads = _run(model, settled, ix, [0.0, 0.0, 0.0], 1.0)
    assert np.linalg.norm(state.com - com0) < 0.005
    weight = ix.total_mass_kg * ix.gravity_mps2
    assert loads[-1].sum() == pytest.approx(weight, rel=0.02)
    assert loads[-1] == pytest.approx([weight / 2] * 2, rel=0.2)


@pytest.mark.parametrize("axis", [0, 1])
def test_a_commanded_com_acceleration_is_realised(model, ix, settled, axis: int) -> None:
    """0.6 m/s² forward or sideways for 0.15 s (a CoP 6 cm off the CoM) gives the CoM
    0.09 m/s: the contacts carry out what the QP solved for."""
    acc = np.zeros(3)
    acc[axis] = 0.6
    state, _ = _run(model, settled, ix, acc, 0.15)
    assert state.com_vel[axis] == pytest.approx(0.6 * 0.15, rel=0.2)
    assert abs(state.com_vel[1 - axis]) < 0.02
