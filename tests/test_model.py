"""The humanoid: counts, masses, size, feet, limits, variants, symmetry."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from pushlab.model import names as N
from pushlab.model.builder import load, segment_geometry, stance_joint_angles
from pushlab.model.params import VARIANTS, HumanoidParams, variant_params
from pushlab.model.summary import model_summary, standing_height_m


def test_thirty_internal_hinges_one_free_root(model: mujoco.MjModel) -> None:
    types = list(model.jnt_type)
    assert types.count(mujoco.mjtJoint.mjJNT_FREE) == 1
    assert types.count(mujoco.mjtJoint.mjJNT_HINGE) == 30
    assert model.njnt == 31 and model.nv == 36 and model.nq == 37
    assert len(N.JOINTS) == 30 and len(set(N.JOINT_NAMES)) == 30


def test_one_servo_per_joint_within_human_limits(model: mujoco.MjModel) -> None:
    """A torque motor with the joint's PD as its bias, the total clamped to the limit."""
    assert model.nu == 30
    for j in N.JOINTS:
        act = model.actuator(j.name)
        assert model.jnt_type[act.trnid[0]] == mujoco.mjtJoint.mjJNT_HINGE
        assert model.joint(act.trnid[0]).name == j.name
        assert act.gear[0] == 1.0 and act.biastype == mujoco.mjtBias.mjBIAS_AFFINE
        assert list(act.biasprm[:3]) == [0.0, -j.kp_nm_per_rad, -j.kd_nms_per_rad]
        assert act.forcerange[0] == -j.torque_limit_nm and act.forcerange[1] == j.torque_limit_nm
        assert not act.ctrllimited
        assert 0 < j.torque_limit_nm <= 300


def test_joint_ranges_are_radians_of_the_table(model: mujoco.MjModel) -> None:
    for j in N.JOINTS:
        lo, hi = model.jnt_range[model.joint(j.name).id]
        assert np.rad2deg([lo, hi]) == pytest.approx(j.range_deg)


def test_masses_sum_to_total_and_size_is_adult(model: mujoco.MjModel) -> None:
    params = HumanoidParams()
    total = float(np.sum(model.body_mass))
    assert total == pytest.approx(params.mass_kg, rel=1e-9)
    assert total == pytest.approx(model.body_subtreemass[model.body(N.PELVIS).id])
    geo = segment_geometry(params)
    assert sum(geo.mass_kg[s] for s in ("head", "upper_trunk", "mid_trunk", "lower_trunk")) + 2 * sum(
        geo.mass_kg[s] for s in N.SEGMENTS_PER_SIDE) == pytest.approx(total)
    assert 70 <= total <= 85
    assert 1.75 <= standing_height_m(model) <= 1.80
    summary = model_summary()
    assert summary["internal_dof"] == 30
    assert summary["segment_mass_sum_kg"] == pytest.approx(summary["total_mass_kg"])
    assert (summary["friction_cone"], summary["impratio"]) == ("pyramidal", 1.0)
    assert (model_summary("no-creep")["friction_cone"], model_summary("no-creep")["impratio"]) == (
        "elliptic", 10.0)


def test_feet_are_flat_soles_of_human_size(model: mujoco.MjModel) -> None:
    for side in N.SIDES:
        foot = model.geom(N.side_name(side, "foot_geom"))
        toes = model.geom(N.side_name(side, "toes_geom"))
        length = 2 * foot.size[0] + 2 * toes.size[0]
        assert length == pytest.approx(0.26, abs=0.01)
        assert 2 * foot.size[1] == pytest.approx(0.10, abs=1e-9)
        assert foot.type == mujoco.mjtGeom.mjGEOM_BOX and toes.type == mujoco.mjtGeom.mjGEOM_BOX
        assert foot.friction[0] == pytest.approx(0.9)
    assert model.geom(N.FLOOR).friction[0] == pytest.approx(0.9)
    assert model.site(N.CHEST_SITE).bodyid[0] == model.body(N.THORAX).id


def _keyframe() -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The nominal model posed in its stance keyframe (kinematics only)."""
    model, qpos = load("nominal")
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    return model, data


def test_stance_keyframe_rests_soles_flat_on_the_floor() -> None:
    model, data = _keyframe()
    for side in N.SIDES:
        fid = model.geom(N.side_name(side, "foot_geom")).id
        up = data.geom_xmat[fid].reshape(3, 3)[:, 2]
        assert up[2] == pytest.approx(1.0, abs=1e-6)
        bottom = data.geom_xpos[fid, 2] - model.geom_size[fid, 2]
        assert bottom == pytest.approx(0.0, abs=1e-4)
    feet_y = [data.xpos[model.body(N.side_name(s, "foot")).id, 1] for s in N.SIDES]
    assert feet_y[0] - feet_y[1] == pytest.approx(2 * HumanoidParams().stance_half_width_m, abs=1e-3)


def test_model_is_left_right_mirror_symmetric() -> None:
    model, data = _keyframe()
    for seg in N.SEGMENTS_PER_SIDE:
        left, right = (model.body(N.side_name(s, seg)).id for s in N.SIDES)
        assert data.xpos[right] == pytest.approx(data.xpos[left] * [1, -1, 1], abs=1e-12)
        assert model.body_mass[left] == model.body_mass[right]
    pose = stance_joint_angles(HumanoidParams())
    for name, angle in pose.items():
        assert pose[N.mirror_joint_name(name)] == pytest.approx(N.mirror_sign(name) * angle)


def test_variants_change_what_they_name_only() -> None:
    nominal = segment_geometry(variant_params("nominal"))
    light = segment_geometry(variant_params("limb-mass-90"))
    for seg, mass in nominal.mass_kg.items():
        expected = 0.9 * mass if seg in N.LIMB_SEGMENTS else mass
        assert light.mass_kg[seg] == pytest.approx(expected)
    long_shank = segment_geometry(variant_params("shank-106"))
    for seg, length in nominal.length_m.items():
        assert long_shank.length_m[seg] == pytest.approx(length * (1.06 if seg == "shank" else 1.0))
    m_long, _ = load("shank-106")
    knee = m_long.body(N.side_name("left", "foot")).pos[2]
    assert -knee == pytest.approx(long_shank.length_m["shank"])
    assert set(VARIANTS) >= {"nominal", "limb-mass-95", "limb-mass-90", "shank-106"}
    with pytest.raises(KeyError, match="unknown variant 'nope'"):
        variant_params("nope")
