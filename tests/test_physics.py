"""Physics queries and control primitives against MuJoCo and finite differences."""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest

from pushlab.control.ankle import StanceController
from pushlab.control.pd import pd_torques
from pushlab.control.support import (
    LOAD_FEEDBACK_GAIN,
    MIN_MEASURED_LOAD_SHARE,
    SupportSplit,
    cop_for_force,
    force_for_cop,
    regulate_load,
    split_for_cop,
    support_torques,
)
from pushlab.model import names as N
from pushlab.model.builder import build_spec, load
from pushlab.model.params import HumanoidParams
from pushlab.sim import queries as Q
from pushlab.sim.index import ModelIndex
from pushlab.sim.state import LOAD_SENSOR_TAU_S, SimState
from pushlab.trials.run import settled_state


def _randomise(model: mujoco.MjModel, data: mujoco.MjData, seed: int) -> None:
    rng = np.random.default_rng(seed)
    data.qpos[7:] += rng.normal(0, 0.2, model.nv - 6)
    data.qvel[:] = rng.normal(0, 0.5, model.nv)
    mujoco.mj_forward(model, data)


def _fd_jacobian(model, qpos: np.ndarray, point_of) -> np.ndarray:
    """3 x nv Jacobian of ``point_of(data)`` (after kinematics) by finite differences of qpos."""
    eps = 1e-7
    probe = mujoco.MjData(model)

    def at(dq: np.ndarray) -> np.ndarray:
        probe.qpos[:] = qpos
        mujoco.mj_integratePos(model, probe.qpos, dq, 1.0)
        mujoco.mj_kinematics(model, probe)
        mujoco.mj_comPos(model, probe)
        return np.array(point_of(probe))

    base = at(np.zeros(model.nv))
    return np.column_stack([(at(eps * np.eye(model.nv)[i]) - base) / eps for i in range(model.nv)])


def test_com_jacobian_matches_finite_differences(model, ix, settled) -> None:
    _randomise(model, settled, 1)
    jac = Q.com_jacobian(model, settled, ix)
    numeric = _fd_jacobian(model, settled.qpos, lambda d: d.subtree_com[ix.pelvis_body])
    assert jac == pytest.approx(numeric, abs=1e-5)


def test_com_velocity_is_jacobian_times_qvel(model, ix, settled) -> None:
    _randomise(model, settled, 2)
    jac = Q.com_jacobian(model, settled, ix)
    assert Q.com_velocity(model, settled, ix) == pytest.approx(jac @ settled.qvel, abs=1e-10)


def test_pd_equals_mujoco_position_actuator() -> None:
    """Eq. 3 computed by pushlab equals MuJoCo's own position servo on the same joint."""
    spec = build_spec(HumanoidParams())
    kp, kv = 400.0, 40.0
    servo = spec.add_actuator(name="servo", target="left_knee", trntype=mujoco.mjtTrn.mjTRN_JOINT)
    servo.set_to_position(kp=kp, kv=kv)
    model = spec.compile()
    data = mujoco.MjData(model)
    rng = np.random.default_rng(3)
    jid = model.joint("left_knee")
    for _ in range(5):
        data.qpos[jid.qposadr[0]] = rng.uniform(0.1, 1.5)
        data.qvel[jid.dofadr[0]] = rng.normal(0, 2)
        target = rng.uniform(0.1, 1.5)
        data.ctrl[model.actuator("servo").id] = target
        mujoco.mj_forward(model, data)
        ours = pd_torques(data.qpos[jid.qposadr], data.qvel[jid.dofadr], np.array([target]),
                          np.array([kp]), np.array([kv]))
        assert data.actuator_force[model.actuator("servo").id] == pytest.approx(ours[0], rel=1e-12)


def _foot_point_jacobian_fd(model, data, body: int, point: np.ndarray) -> np.ndarray:
    """3 x nv Jacobian of a point fixed to ``body``, by finite differences of qpos."""
    local = data.xmat[body].reshape(3, 3).T @ (point - data.xpos[body])
    return _fd_jacobian(model, data.qpos,
                        lambda d: d.xpos[body] + d.xmat[body].reshape(3, 3) @ local)


@pytest.mark.parametrize("left_x_from_toe_joint_m", [-0.05, 0.03])
def test_support_torques_are_jacobian_transpose_of_the_ground_reaction(model, ix, settled,
                                                                       left_x_from_toe_joint_m) -> None:
    """τ = h - Σ J_f^T F_f for F_f = w_f (f_x, f_y, M g) at each foot's point, with J_f by
    finite differences (this is the ankle strategy's Eq. 2 mapping, support.py). A point
    ahead of the toe joint is fixed to the toe segment, so its Jacobian has the toe joint."""
    _randomise(model, settled, 4)
    state = SimState(model, settled, ix)
    toes = [model.body(N.side_name(s, "toes")).id for s in N.SIDES]
    along = [ix.sole_mtp_x_m + left_x_from_toe_joint_m, ix.sole_mtp_x_m - 0.08]
    sideways = [0.02, -0.03]
    points, bodies = [], []
    for side in (0, 1):
        frame = settled.xmat[ix.foot_body[side]].reshape(3, 3)
        points.append((settled.xpos[ix.foot_body[side]] + frame @ [along[side], sideways[side], 0.0])[:2])
        bodies.append(toes[side] if along[side] > ix.sole_mtp_x_m else ix.foot_body[side])
    split = SupportSplit(np.array([0.3, 0.7]), np.array(points))
    force = np.array([40.0, -25.0])
    ours = support_torques(state, split, force)
    still = mujoco.MjData(model)
    still.qpos[:] = settled.qpos
    mujoco.mj_forward(model, still)
    expected = still.qfrc_bias[6:].copy()
    for side in (0, 1):
        point = np.array([*split.point_xy[side], 0.0])
        jac = _foot_point_jacobian_fd(model, still, bodies[side], point)
        reaction = split.share[side] * np.array([*force, ix.total_mass_kg * ix.gravity_mps2])
        expected -= (jac.T @ reaction)[6:]
    assert ours == pytest.approx(expected, abs=2e-4)


def test_cop_split_realises_the_cop_and_the_force_inverts(model, ix, settled) -> None:
    state = SimState(model, settled, ix)
    assert state.feet_in_contact == (True, True)
    split = split_for_cop(state, state.com[:2])
    assert split.share.sum() == pytest.approx(1.0)
    assert split.cop_xy == pytest.approx(state.com[:2], abs=1e-12)
    force = np.array([30.0, -60.0])
    cop = cop_for_force(state, force)
    assert force_for_cop(state, cop) == pytest.approx(force)
    reachable = split_for_cop(state, cop)
    assert reachable.cop_xy == pytest.approx(cop, abs=1e-12)


def test_load_regulation_raises_only_an_unloaded_foot(model, ix, settled) -> None:
    state = SimState(model, settled, ix)
    split = SupportSplit(np.array([0.3, 0.7]), np.array([[0.0, 0.19], [0.0, -0.19]]))
    assert regulate_load(state, split) is split
    weight = ix.total_mass_kg * ix.gravity_mps2
    state.foot_load_n = np.array([0.5, 0.5]) * weight
    assert regulate_load(state, split).share == pytest.approx(split.share)
    state.foot_load_n = np.array([0.05, 0.95]) * weight
    raised = 0.3 + LOAD_FEEDBACK_GAIN * (MIN_MEASURED_LOAD_SHARE - 0.05)
    regulated = regulate_load(state, split)
    assert regulated.share == pytest.approx(np.array([raised, 0.7]) / (raised + 0.7))
    assert np.array_equal(regulated.point_xy, split.point_xy)


def test_contact_sensing_sums_each_foot(model, ix, settled) -> None:
    state = SimState(model, settled, ix)
    mujoco.mj_forward(model, settled)
    geoms, _, force = Q.ground_contacts(settled, ix)
    state.sense_contacts(geoms, force)
    assert state.foot_load_n.sum() == pytest.approx(force.sum())
    assert (state.foot_load_n > 0).all()


def test_load_sensor_low_passes_after_its_first_reading(model, ix, settled) -> None:
    state = SimState(model, settled, ix)
    geoms, _, force = Q.ground_contacts(settled, ix)
    state.sense_contacts(geoms, force)
    first = state.foot_load_n.copy()
    state.sense_contacts(geoms, np.zeros_like(force))
    step = model.opt.timestep
    assert state.foot_load_n == pytest.approx(first * LOAD_SENSOR_TAU_S / (LOAD_SENSOR_TAU_S + step))


def test_the_stance_holds_a_foot_whose_contact_flickers(model, ix, settled) -> None:
    state = SimState(model, settled, ix)
    state.feet_in_contact  # noqa: B018 - fills the per-step cache, overridden below
    state._cache["feet"] = (False, True)
    assert split_for_cop(state, state.com[:2]).share.tolist() == [0.0, 1.0]
    state.foot_load_n = np.array([0.0, 1.0]) * ix.total_mass_kg * ix.gravity_mps2
    held = StanceController(settled.qpos[ix.qpos_adr]).held_split(state, state.com[:2])
    assert held.share[0] > 0.5
    assert held.share.sum() == pytest.approx(1.0)


def test_cop_beyond_the_toes_is_clipped_to_the_sole(model, ix, settled) -> None:
    state = SimState(model, settled, ix)
    far = state.com[:2] + np.array([1.0, 0.0])
    split = split_for_cop(state, far)
    toe_x = state.foot_position(0)[0] + ix.sole_toe_x_m
    assert split.cop_xy[0] < toe_x
    assert split.cop_xy[0] > toe_x - 0.03


def _momentum_drift(timestep_s: float) -> float:
    """|Δp| / |p| after 0.5 s of smooth internal torques in free flight, no gravity."""
    model = copy.copy(load()[0])
    model.opt.gravity[:] = 0.0
    model.opt.timestep = timestep_s
    model.geom_conaffinity[:] = 0
    model.geom_contype[:] = 0
    data = mujoco.MjData(model)
    data.qpos[2] = 2.0
    data.qvel[:3] = [0.3, -0.2, 0.1]
    mujoco.mj_forward(model, data)
    ix = ModelIndex.of(model)
    p0 = ix.total_mass_kg * Q.com_velocity(model, data, ix)
    phase = np.linspace(0, 2 * np.pi, model.nu, endpoint=False)
    for k in range(round(0.5 / timestep_s)):
        data.ctrl[:] = 0.02 * ix.torque_limit * np.sin(2 * np.pi * 2.0 * k * timestep_s + phase)
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    p1 = ix.total_mass_kg * Q.com_velocity(model, data, ix)
    return float(np.linalg.norm(p1 - p0) / np.linalg.norm(p0))


def test_linear_momentum_is_conserved_under_internal_torques() -> None:
    """Joint torques cannot change total momentum; what drifts is integration error only."""
    coarse, fine = _momentum_drift(1e-3), _momentum_drift(5e-4)
    assert coarse < 1e-2
    assert fine < 0.7 * coarse


def test_capture_point_and_cop_formulas() -> None:
    com = np.array([0.1, -0.2, 0.9])
    vel = np.array([0.6, 0.3, 0.0])
    omega = np.sqrt(9.81 / 0.9)
    assert Q.capture_point(com, vel, 9.81) == pytest.approx([0.1 + 0.6 / omega, -0.2 + 0.3 / omega, 0])
    pos = np.array([[0.0, 0.0, 0.0], [0.2, 0.0, 0.0], [0.2, 0.1, 0.0], [0.0, 0.1, 0.0]])
    force = np.array([1.0, 3.0, 3.0, 1.0]) * 10
    assert Q.center_of_pressure(pos, force) == pytest.approx([0.15, 0.05, 0.0])
    assert np.isnan(Q.center_of_pressure(pos, force * 0)).all()
    hull = Q.support_polygon(np.vstack([pos, [[0.1, 0.05, 0.0]]]), np.append(force, 50.0))
    assert len(hull) == 4


@pytest.mark.parametrize("variant", ["nominal", "no-creep"])
def test_the_soles_carry_the_weight_in_quiet_stance(variant: str) -> None:
    """The contacts' normal forces, read from pyramidal facets or elliptic first rows, sum
    to M g in the settled stance."""
    model = load(variant)[0]
    ix = ModelIndex.of(model)
    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, settled_state(variant)[0], mujoco.mjtState.mjSTATE_INTEGRATION)
    mujoco.mj_forward(model, data)
    _, _, force = Q.ground_contacts(data, ix)
    assert force.sum() == pytest.approx(ix.total_mass_kg * ix.gravity_mps2, rel=0.02)


def _sole_on_the_floor(model: mujoco.MjModel, ix: ModelIndex,
                       mass_kg: float) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """A box the size of the humanoid's rear sole, with its friction and contact options."""
    foot = model.geom(int(ix.foot_geoms[0][0]))
    spec = mujoco.MjSpec()
    spec.option.timestep = model.opt.timestep
    spec.option.cone, spec.option.impratio = model.opt.cone, model.opt.impratio
    spec.worldbody.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05],
                            friction=model.geom_friction[0].tolist())
    body = spec.worldbody.add_body(pos=[0, 0, float(foot.size[2])])
    body.add_freejoint()
    body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=foot.size.tolist(), mass=mass_kg,
                  friction=foot.friction.tolist(), condim=int(foot.condim[0]))
    sole = spec.compile()
    return sole, mujoco.MjData(sole)


@pytest.mark.parametrize("load_fraction_of_mu", [0.5, 1.2])
def test_a_no_creep_sole_holds_inside_its_friction_cone_and_slides_outside(
        load_fraction_of_mu: float) -> None:
    """Half the body on one sole of the ``no-creep`` variant, pushed sideways for 2 s at a
    fraction of mu M g: under 1 mm inside the cone (MuJoCo's default friction, the nominal
    model's, creeps 4.4 mm), a slide outside it."""
    model, _ = load("no-creep")
    mass_kg = 37.5
    sole, data = _sole_on_the_floor(model, ModelIndex.of(model), mass_kg)
    mujoco.mj_step(sole, data, 200)
    x0 = data.qpos[0]
    mu = float(model.geom_friction[0, 0])
    data.xfrc_applied[1, 0] = load_fraction_of_mu * mu * mass_kg * -sole.opt.gravity[2]
    mujoco.mj_step(sole, data, int(2.0 / sole.opt.timestep))
    moved_m = data.qpos[0] - x0
    if load_fraction_of_mu < 1.0:
        assert abs(moved_m) < 1e-3
    else:
        assert moved_m > 0.5
