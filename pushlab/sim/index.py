"""Named indices into a compiled humanoid, so nothing else indexes ``qpos`` by hand."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from pushlab.model import names as N
from pushlab.model.builder import CONTROL_PERIOD_NUMERIC


@dataclass(frozen=True)
class ModelIndex:
    """Index arrays in :data:`pushlab.model.names.JOINT_NAMES` order, and named ids."""

    joint_ids: np.ndarray
    qpos_adr: np.ndarray
    dof_adr: np.ndarray
    actuator_ids: np.ndarray
    joint_body_ids: np.ndarray
    joint_slice: slice
    """The hinge joints' ids as a slice (joint 0 is the free root)."""
    subtree_mass_kg: np.ndarray
    """Per joint: mass of the subtree the joint moves."""
    kp: np.ndarray
    kd: np.ndarray
    torque_limit: np.ndarray
    leg_side: np.ndarray
    """Per joint: 0 or 1 if it lies on the chain from the pelvis to the left or right rear
    foot (hip, knee, ankle: the joints a foot's ground reaction passes through), else -1."""
    toe_joint: np.ndarray
    """(left, right) positions of the toe joints in the controller's joint vectors; a toe
    joint joins its foot's chain when the foot pushes on its toes
    (:func:`pushlab.control.support.support_torques`)."""
    geom_foot_side: np.ndarray
    """Per geom id: 0 left foot, 1 right foot, -1 any other geom."""
    qpos_slice: slice
    dof_slice: slice
    sole_heel_x_m: float
    sole_toe_x_m: float
    """Heel and toe tip of the sole along the foot's x axis, from the ankle [m]."""
    sole_mtp_x_m: float
    """The toe joint (front edge of the rear foot) along the foot's x axis [m]."""
    sole_half_width_m: float
    sole_centre_m: tuple[float, float, float]
    """Centre of the rear sole's bottom face in the foot frame [m]: the point whose
    horizontal travel is a foot's slide (a foot rolling about an edge barely moves it)."""
    floor_geom: int
    elliptic_cones: bool
    """The model's friction cones are elliptic (``HumanoidParams.elliptic_cones``): a
    contact's normal force is the first row of its constraint block, not a facet sum."""
    foot_geoms: tuple[np.ndarray, np.ndarray]
    foot_body: tuple[int, int]
    pelvis_body: int
    thorax_body: int
    chest_site: int
    total_mass_kg: float
    gravity_mps2: float
    control_period_steps: int
    """Physics steps per control period (:mod:`pushlab.sim.servo`)."""

    @staticmethod
    def of(model: mujoco.MjModel) -> ModelIndex:
        """Look every name up once."""
        joints = [model.joint(n) for n in N.JOINT_NAMES]
        side_of = {n: i for i, s in enumerate(N.SIDES) for n in N.support_chain_joint_names(s)}
        feet = tuple(np.array([model.geom(N.side_name(s, f"{seg}_geom")).id
                               for seg in N.FOOT_SEGMENTS]) for s in N.SIDES)
        foot_side = np.full(model.ngeom, -1, dtype=np.int8)
        foot_side[feet[0]], foot_side[feet[1]] = 0, 1
        qpos_adr = np.array([j.qposadr[0] for j in joints])
        dof_adr = np.array([j.dofadr[0] for j in joints])
        actuator_ids = np.array([model.actuator(n).id for n in N.JOINT_NAMES])
        n = len(joints)
        heel, toe, half_width = _sole_extent(model)
        contiguous = (np.array_equal([j.id for j in joints], np.arange(1, 1 + n))
                      and np.array_equal(qpos_adr, np.arange(7, 7 + n))
                      and np.array_equal(dof_adr, np.arange(6, 6 + n))
                      and np.array_equal(actuator_ids, np.arange(n)))
        if not contiguous:
            raise ValueError("joint table order differs from the compiled model's")
        return ModelIndex(
            joint_ids=np.array([j.id for j in joints]),
            qpos_adr=qpos_adr,
            dof_adr=dof_adr,
            actuator_ids=actuator_ids,
            joint_body_ids=np.array([j.bodyid[0] for j in joints]),
            joint_slice=slice(1, 1 + n),
            subtree_mass_kg=model.body_subtreemass[[j.bodyid[0] for j in joints]].copy(),
            kp=np.array([j.kp_nm_per_rad for j in N.JOINTS], dtype=float),
            kd=np.array([j.kd_nms_per_rad for j in N.JOINTS], dtype=float),
            torque_limit=np.array([j.torque_limit_nm for j in N.JOINTS], dtype=float),
            leg_side=np.array([side_of.get(n, -1) for n in N.JOINT_NAMES]),
            toe_joint=np.array([N.JOINT_NAMES.index(N.side_name(s, "toe")) for s in N.SIDES]),
            geom_foot_side=foot_side,
            qpos_slice=slice(7, 7 + n),
            dof_slice=slice(6, 6 + n),
            sole_heel_x_m=heel,
            sole_toe_x_m=toe,
            sole_mtp_x_m=float(model.body(N.side_name("left", "toes")).pos[0]),
            sole_half_width_m=half_width,
            sole_centre_m=_sole_centre(model),
            floor_geom=model.geom(N.FLOOR).id,
            elliptic_cones=bool(model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC),
            foot_geoms=(feet[0], feet[1]),
            foot_body=(model.body(N.side_name("left", "foot")).id,
                       model.body(N.side_name("right", "foot")).id),
            pelvis_body=model.body(N.PELVIS).id,
            thorax_body=model.body(N.THORAX).id,
            chest_site=model.site(N.CHEST_SITE).id,
            total_mass_kg=float(model.body_subtreemass[model.body(N.PELVIS).id]),
            gravity_mps2=float(-model.opt.gravity[2]),
            control_period_steps=max(1, round(float(model.numeric(CONTROL_PERIOD_NUMERIC).data[0])
                                              / model.opt.timestep)),
        )

    def joint_index(self, name: str) -> int:
        """Position of a joint in the controller's joint vectors."""
        return N.JOINT_NAMES.index(name)


def _sole_centre(model: mujoco.MjModel) -> tuple[float, float, float]:
    """Bottom-face centre of the left rear sole box, in its foot frame."""
    foot = model.geom(N.side_name("left", "foot_geom"))
    return float(foot.pos[0]), float(foot.pos[1]), float(foot.pos[2] - foot.size[2])


def _sole_extent(model: mujoco.MjModel) -> tuple[float, float, float]:
    """Heel x, toe-tip x (in the foot frame, toes straight) and half width of the left sole."""
    foot = model.geom(N.side_name("left", "foot_geom"))
    toes = model.geom(N.side_name("left", "toes_geom"))
    toe_origin = model.body(N.side_name("left", "toes")).pos[0]
    heel = float(foot.pos[0] - foot.size[0])
    toe = float(toe_origin + toes.pos[0] + toes.size[0])
    return heel, toe, float(foot.size[1])
