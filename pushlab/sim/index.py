"""Named indices into a compiled humanoid, so nothing else indexes ``qpos`` by hand."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from pushlab.model import names as N


@dataclass(frozen=True)
class ModelIndex:
    """Index arrays in :data:`pushlab.model.names.JOINT_NAMES` order, and named ids."""

    joint_ids: np.ndarray
    qpos_adr: np.ndarray
    dof_adr: np.ndarray
    actuator_ids: np.ndarray
    joint_body_ids: np.ndarray
    kp: np.ndarray
    kd: np.ndarray
    torque_limit: np.ndarray
    leg_side: np.ndarray
    """Per joint: 0 for a left-leg joint, 1 for a right-leg joint, -1 otherwise."""
    floor_geom: int
    foot_geoms: tuple[np.ndarray, np.ndarray]
    foot_body: tuple[int, int]
    pelvis_body: int
    thorax_body: int
    chest_site: int
    total_mass_kg: float
    gravity_mps2: float

    @staticmethod
    def of(model: mujoco.MjModel) -> ModelIndex:
        """Look every name up once."""
        joints = [model.joint(n) for n in N.JOINT_NAMES]
        side_of = {n: i for i, s in enumerate(N.SIDES) for n in N.leg_joint_names(s)}
        feet = tuple(np.array([model.geom(N.side_name(s, f"{seg}_geom")).id
                               for seg in N.FOOT_SEGMENTS]) for s in N.SIDES)
        return ModelIndex(
            joint_ids=np.array([j.id for j in joints]),
            qpos_adr=np.array([j.qposadr[0] for j in joints]),
            dof_adr=np.array([j.dofadr[0] for j in joints]),
            actuator_ids=np.array([model.actuator(n).id for n in N.JOINT_NAMES]),
            joint_body_ids=np.array([j.bodyid[0] for j in joints]),
            kp=np.array([j.kp_nm_per_rad for j in N.JOINTS]),
            kd=np.array([j.kd_nms_per_rad for j in N.JOINTS]),
            torque_limit=np.array([j.torque_limit_nm for j in N.JOINTS]),
            leg_side=np.array([side_of.get(n, -1) for n in N.JOINT_NAMES]),
            floor_geom=model.geom(N.FLOOR).id,
            foot_geoms=(feet[0], feet[1]),
            foot_body=(model.body(N.side_name("left", "foot")).id,
                       model.body(N.side_name("right", "foot")).id),
            pelvis_body=model.body(N.PELVIS).id,
            thorax_body=model.body(N.THORAX).id,
            chest_site=model.site(N.CHEST_SITE).id,
            total_mass_kg=float(model.body_subtreemass[model.body(N.PELVIS).id]),
            gravity_mps2=float(-model.opt.gravity[2]),
        )

    def joint_index(self, name: str) -> int:
        """Position of a joint in the controller's joint vectors."""
        return N.JOINT_NAMES.index(name)
