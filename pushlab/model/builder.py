"""Builds the 30-DoF humanoid with ``mujoco.MjSpec`` from :class:`HumanoidParams`.

Segments and inertias follow de Leva (1996) (see :mod:`pushlab.model.anthropometry`);
joints, torque limits and gains follow :mod:`pushlab.model.names`. Each joint has a
torque (``motor``) actuator of the same name with gear 1 and a symmetric control range
equal to its torque limit, so ``ctrl`` is joint torque in N*m.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import mujoco
import numpy as np

from pushlab.model import names as N
from pushlab.model.anthropometry import DE_LEVA_MALE, FOOT_REAR_MASS_SHARE, Segment
from pushlab.model.params import HumanoidParams, variant_params

_REAR_FOOT_SHARE_OF_LENGTH = 0.74
_HEEL_BEHIND_ANKLE_FRAC = 0.19
_SOLE_THICKNESS_M = 0.04
_LEG_COLLISION_BITS = {"left": 4, "right": 8}
_FLOOR_BIT = 1
_OTHER_BIT = 2


@dataclass(frozen=True)
class SegmentGeometry:
    """Lengths [m] and masses [kg] of every segment of a built model."""

    length_m: dict[str, float]
    mass_kg: dict[str, float]


def segment_geometry(p: HumanoidParams) -> SegmentGeometry:
    """Segment lengths and masses for ``p``: de Leva scaled to the stature and mass."""
    trunk_and_legs = ("head", "upper_trunk", "mid_trunk", "lower_trunk", "thigh", "shank")
    ref_height = sum(DE_LEVA_MALE[s].length_m for s in trunk_and_legs)
    k = (p.stature_m - p.ankle_height_m) / ref_height
    length = {s: seg.length_m * k * p.length_scale.get(s, 1.0) for s, seg in DE_LEVA_MALE.items()}
    mass = {s: seg.mass_frac * p.mass_kg for s, seg in DE_LEVA_MALE.items()}
    mass["toes"] = mass["foot"] * (1.0 - FOOT_REAR_MASS_SHARE)
    mass["foot"] *= FOOT_REAR_MASS_SHARE
    length["toes"] = length["foot"] * (1.0 - _REAR_FOOT_SHARE_OF_LENGTH)
    for s in N.LIMB_SEGMENTS:
        mass[s] *= p.limb_mass_scale
    return SegmentGeometry(length, mass)


def _inertia(seg: Segment, mass_kg: float, length_m: float, long_axis: str) -> list[float]:
    """Principal moments [kg m^2] about body x, y, z from de Leva's radii of gyration."""
    sag, trans, lon = (mass_kg * (r * length_m) ** 2 for r in
                       (seg.gyr_sagittal, seg.gyr_transverse, seg.gyr_longitudinal))
    return [lon, sag, trans] if long_axis == "x" else [trans, sag, lon]


def _collision_bits(body_name: str) -> tuple[int, int]:
    """(contype, conaffinity): everything touches the floor; legs also touch each other."""
    for side, bit in _LEG_COLLISION_BITS.items():
        if body_name.startswith(side) and body_name.split("_", 1)[1] in N.LEG_SEGMENTS:
            other = _LEG_COLLISION_BITS[N.other_side(side)]
            return bit, _FLOOR_BIT | other
    return _OTHER_BIT, _FLOOR_BIT


class _Builder:
    def __init__(self, p: HumanoidParams) -> None:
        self.p = p
        self.geo = segment_geometry(p)
        self.spec = mujoco.MjSpec()
        self.spec.modelname = "pushlab_humanoid"
        self.spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
        self.spec.compiler.degree = False
        opt = self.spec.option
        opt.timestep = p.timestep_s
        opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
        opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC if p.elliptic_cones else mujoco.mjtCone.mjCONE_PYRAMIDAL
        opt.impratio = p.contact_impratio
        self._joint_defs = {j.name: j for j in N.JOINTS}

    # -- helpers -------------------------------------------------------------------------
    def body(self, parent, name: str, pos, seg_key: str, com, long_axis: str = "z"):
        b = parent.add_body(name=name, pos=list(map(float, pos)))
        mass = self.geo.mass_kg[seg_key if seg_key != "toes" else "toes"]
        seg = DE_LEVA_MALE["foot" if seg_key == "toes" else seg_key]
        b.mass = mass
        b.ipos = list(map(float, com))
        b.inertia = _inertia(seg, mass, self.geo.length_m[seg_key], long_axis)
        b.explicitinertial = True
        return b

    def geom(self, body, name: str, gtype, size, pos=(0, 0, 0), fromto=None, rgba=None):
        g = body.add_geom(name=name, type=gtype, size=list(map(float, size)) + [0.0] * (3 - len(size)))
        if fromto is not None:
            g.fromto = list(map(float, fromto))
        else:
            g.pos = list(map(float, pos))
        g.contype, g.conaffinity = _collision_bits(body.name)
        g.condim = 3
        g.friction = [self.p.friction, 0.005, 0.0001]
        g.rgba = rgba or [0.75, 0.6, 0.5, 1.0]
        return g

    def hinges(self, body) -> None:
        for j in N.JOINTS:
            if j.body != body.name:
                continue
            jt = body.add_joint(name=j.name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=list(j.axis))
            jt.range = [np.deg2rad(j.range_deg[0]), np.deg2rad(j.range_deg[1])]
            jt.limited = mujoco.mjtLimited.mjLIMITED_TRUE
            jt.armature = self.p.armature_kgm2
            jt.damping = [self.p.joint_damping_nms, 0.0, 0.0]

    # -- the tree ------------------------------------------------------------------------
    def build(self) -> mujoco.MjSpec:
        L, p = self.geo.length_m, self.p
        floor = self.spec.worldbody.add_geom(name=N.FLOOR, type=mujoco.mjtGeom.mjGEOM_PLANE,
                                             size=[0, 0, 0.05])
        floor.contype, floor.conaffinity = _FLOOR_BIT, _FLOOR_BIT | _OTHER_BIT | 4 | 8
        floor.friction = [p.friction, 0.005, 0.0001]
        floor.rgba = [0.35, 0.4, 0.45, 1.0]
        self.spec.worldbody.add_light(pos=[0, 0, 4], dir=[0, 0, -1])

        hip_z = p.ankle_height_m + L["shank"] + L["thigh"]
        pelvis = self.body(self.spec.worldbody, N.PELVIS, (0, 0, hip_z), "lower_trunk",
                           (0, 0, (1 - DE_LEVA_MALE["lower_trunk"].com_frac) * L["lower_trunk"]))
        pelvis.add_freejoint(name="root")
        self.geom(pelvis, "pelvis_geom", mujoco.mjtGeom.mjGEOM_BOX,
                  (0.09, 0.15, L["lower_trunk"] / 2), (0, 0, L["lower_trunk"] / 2))
        abdomen = self.body(pelvis, N.ABDOMEN, (0, 0, L["lower_trunk"]), "mid_trunk",
                            (0, 0, (1 - DE_LEVA_MALE["mid_trunk"].com_frac) * L["mid_trunk"]))
        self.hinges(abdomen)
        self.geom(abdomen, "abdomen_geom", mujoco.mjtGeom.mjGEOM_BOX,
                  (0.09, 0.14, L["mid_trunk"] / 2), (0, 0, L["mid_trunk"] / 2))
        thorax = self.body(abdomen, N.THORAX, (0, 0, L["mid_trunk"]), "upper_trunk",
                           (0, 0, (1 - DE_LEVA_MALE["upper_trunk"].com_frac) * L["upper_trunk"]))
        self.geom(thorax, "thorax_geom", mujoco.mjtGeom.mjGEOM_BOX,
                  (0.10, 0.16, L["upper_trunk"] / 2), (0, 0, L["upper_trunk"] / 2))
        thorax.add_site(name=N.CHEST_SITE, pos=[0, 0, 0.45 * L["upper_trunk"]], size=[0.02, 0, 0])
        head = self.body(thorax, N.HEAD, (0, 0, L["upper_trunk"]), "head",
                         (0, 0, (1 - DE_LEVA_MALE["head"].com_frac) * L["head"]))
        self.hinges(head)
        head_r = 0.1
        self.geom(head, "head_geom", mujoco.mjtGeom.mjGEOM_SPHERE, (head_r,),
                  (0, 0, L["head"] - head_r))
        self.geom(head, "neck_geom", mujoco.mjtGeom.mjGEOM_CAPSULE, (0.045,),
                  fromto=(0, 0, 0.0, 0, 0, L["head"] - 2 * head_r))
        for side in N.SIDES:
            s = 1.0 if side == "left" else -1.0
            self.arm(thorax, side, s)
            self.leg(pelvis, side, s)
        return self.spec

    def limb(self, parent, name: str, pos, seg_key: str, radius_m: float, top_inset_m: float,
             bottom_m: float):
        """A hanging limb segment: body, its hinges, and a capsule from the joint down to
        ``bottom_m`` below it (CoM at de Leva's fraction of the segment length)."""
        seg_len = self.geo.length_m[seg_key]
        b = self.body(parent, name, pos, seg_key, (0, 0, -DE_LEVA_MALE[seg_key].com_frac * seg_len))
        self.hinges(b)
        self.geom(b, f"{name}_geom", mujoco.mjtGeom.mjGEOM_CAPSULE, (radius_m,),
                  fromto=(0, 0, -top_inset_m, 0, 0, -bottom_m))
        return b

    def arm(self, thorax, side: str, s: float) -> None:
        L = self.geo.length_m
        nm = lambda seg: N.side_name(side, seg)  # noqa: E731
        shoulder = (0, s * self.p.shoulder_half_width_m, 0.85 * L["upper_trunk"])
        ua = self.limb(thorax, nm("upper_arm"), shoulder, "upper_arm", 0.045, 0.03,
                       L["upper_arm"] - 0.02)
        fa = self.limb(ua, nm("forearm"), (0, 0, -L["upper_arm"]), "forearm", 0.035, 0.02,
                       L["forearm"] - 0.02)
        self.limb(fa, nm("hand"), (0, 0, -L["forearm"]), "hand", 0.03, 0.03, 0.16)

    def leg(self, pelvis, side: str, s: float) -> None:
        L, p = self.geo.length_m, self.p
        nm = lambda seg: N.side_name(side, seg)  # noqa: E731
        thigh = self.limb(pelvis, nm("thigh"), (0, s * p.hip_half_width_m, 0), "thigh", 0.065,
                          0.08, L["thigh"] - 0.05)
        shank = self.limb(thigh, nm("shank"), (0, 0, -L["thigh"]), "shank", 0.05, 0.04,
                          L["shank"] - 0.09)
        foot_len = L["foot"]
        heel_x = -_HEEL_BEHIND_ANKLE_FRAC * foot_len
        mtp_x = heel_x + _REAR_FOOT_SHARE_OF_LENGTH * foot_len
        sole_z = -p.ankle_height_m
        foot = self.body(shank, nm("foot"), (0, 0, -L["shank"]), "foot",
                         ((heel_x + mtp_x) / 2, 0, sole_z + 0.03), long_axis="x")
        self.hinges(foot)
        self.geom(foot, nm("foot_geom"), mujoco.mjtGeom.mjGEOM_BOX,
                  ((mtp_x - heel_x) / 2, p.foot_width_m / 2, _SOLE_THICKNESS_M / 2),
                  ((mtp_x + heel_x) / 2, 0, sole_z + _SOLE_THICKNESS_M / 2))
        toe_len = L["toes"]
        toes = self.body(foot, nm("toes"), (mtp_x, 0, sole_z + _SOLE_THICKNESS_M / 2), "toes",
                         (toe_len / 2, 0, 0), long_axis="x")
        self.hinges(toes)
        self.geom(toes, nm("toes_geom"), mujoco.mjtGeom.mjGEOM_BOX,
                  (toe_len / 2, p.foot_width_m / 2, _SOLE_THICKNESS_M / 4),
                  (toe_len / 2, 0, -_SOLE_THICKNESS_M / 4))


CONTROL_PERIOD_NUMERIC = "control_period_s"
"""The model's numeric holding ``HumanoidParams.control_period_s``."""


def build_spec(params: HumanoidParams) -> mujoco.MjSpec:
    """The humanoid as an (uncompiled) ``MjSpec``, with one servo actuator per joint: a
    torque motor with the joint's PD as its bias, ``force = ctrl - kp q - kd q̇`` clamped to
    the torque limit (:mod:`pushlab.sim.servo`), and the control period as the numeric
    :data:`CONTROL_PERIOD_NUMERIC`."""
    steps = params.control_period_s / params.timestep_s
    if params.control_period_s <= 0 or abs(steps - round(steps)) > 1e-9:
        raise ValueError(f"control_period_s must be a whole number of timesteps "
                         f"({params.timestep_s:g} s), got {params.control_period_s:g}")
    spec = _Builder(params).build()
    for j in N.JOINTS:
        act = spec.add_actuator(name=j.name, target=j.name,
                                trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_motor()
        act.gear = [1.0, 0, 0, 0, 0, 0]
        act.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        act.biasprm = [0.0, -j.kp_nm_per_rad, -j.kd_nms_per_rad] + [0.0] * 7
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE
        act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        act.forcerange = [-j.torque_limit_nm, j.torque_limit_nm]
    spec.add_numeric(name=CONTROL_PERIOD_NUMERIC, data=[params.control_period_s])
    return spec


def stance_joint_angles(params: HumanoidParams) -> dict[str, float]:
    """The quiescent stance pose [rad]: feet at shoulder width, soles flat, knees soft."""
    leg_len = sum(segment_geometry(params).length_m[s] for s in ("thigh", "shank"))
    abd = float(np.arcsin((params.stance_half_width_m - params.hip_half_width_m) / leg_len))
    c = params.stance_crouch_rad
    pose = {name: 0.0 for name in N.JOINT_NAMES}
    for side in N.SIDES:
        pose |= {N.side_name(side, "hip_abd"): abd, N.side_name(side, "ankle_inv"): abd,
                 N.side_name(side, "hip_flex"): c, N.side_name(side, "knee"): 2 * c,
                 N.side_name(side, "ankle_flex"): -c - params.stance_lean_rad,
                 N.side_name(side, "shoulder_abd"): 0.12, N.side_name(side, "elbow"): 0.25}
    return pose


@lru_cache(maxsize=16)
def _compiled(params_key: str) -> tuple[mujoco.MjModel, np.ndarray]:
    params = variant_params(params_key)
    return _compile_with_stance(params)


def _compile_with_stance(params: HumanoidParams) -> tuple[mujoco.MjModel, np.ndarray]:
    """Compile, then find the stance ``qpos``: the pelvis pitched forward by the lean (the
    extra ankle dorsiflexion keeps the soles flat) and the soles resting on the floor."""
    model = build_spec(params).compile()
    data = mujoco.MjData(model)
    qpos = model.qpos0.copy()
    half = 0.5 * params.stance_lean_rad
    qpos[3:7] = [np.cos(half), 0.0, np.sin(half), 0.0]
    for name, angle in stance_joint_angles(params).items():
        qpos[model.joint(name).qposadr[0]] = angle
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    lowest = min(_lowest_point(model, data, model.geom(N.side_name(s, g)).id)
                 for s in N.SIDES for g in ("foot_geom", "toes_geom"))
    qpos[2] -= lowest
    return model, qpos


def _lowest_point(model: mujoco.MjModel, data: mujoco.MjData, geom_id: int) -> float:
    """Lowest world z of a box geom's corners."""
    half = model.geom_size[geom_id]
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    world = data.geom_xpos[geom_id] + corners @ data.geom_xmat[geom_id].reshape(3, 3).T
    return float(world[:, 2].min())


def load(variant: str = "nominal") -> tuple[mujoco.MjModel, np.ndarray]:
    """The compiled model of a named variant and its stance ``qpos`` (cached per process).

    The returned model is shared: callers must not modify it.
    """
    return _compiled(variant)
