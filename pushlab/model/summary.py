"""The model table: masses, height, DoF and the joint table of a built variant."""

from __future__ import annotations

import mujoco
import numpy as np

from pushlab.model import names as N
from pushlab.model.builder import load, segment_geometry
from pushlab.model.params import variant_params


def standing_height_m(model: mujoco.MjModel) -> float:
    """Top of the head [m] in the zero pose (standing straight, soles on the floor)."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    head = model.geom("head_geom").id
    sole = min(data.geom_xpos[model.geom(N.side_name(s, "foot_geom")).id, 2]
               - model.geom_size[model.geom(N.side_name(s, "foot_geom")).id, 2] for s in N.SIDES)
    return float(data.geom_xpos[head, 2] + model.geom_size[head, 0] - sole)


def model_summary(variant: str = "nominal") -> dict:
    """Everything ``pushlab model`` prints, as a JSON-able dict."""
    model, _ = load(variant)
    geo = segment_geometry(variant_params(variant))
    hinges = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE]
    body_mass = {model.body(b).name: float(model.body_mass[b]) for b in range(1, model.nbody)}
    return {
        "variant": variant,
        "total_mass_kg": float(model.body_subtreemass[model.body(N.PELVIS).id]),
        "segment_mass_sum_kg": float(np.sum(model.body_mass)),
        "height_m": standing_height_m(model),
        "internal_dof": len(hinges),
        "nq": model.nq, "nv": model.nv, "nu": model.nu,
        "timestep_s": float(model.opt.timestep),
        "friction_cone": "elliptic" if model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC else "pyramidal",
        "impratio": float(model.opt.impratio),
        "bodies": body_mass,
        "segment_lengths_m": {k: round(v, 4) for k, v in geo.length_m.items()},
        "joints": [
            {"name": j.name, "body": j.body, "axis": list(j.axis),
             "range_deg": list(j.range_deg), "torque_limit_nm": j.torque_limit_nm,
             "kp_nm_per_rad": j.kp_nm_per_rad, "kd_nms_per_rad": j.kd_nms_per_rad}
            for j in N.JOINTS
        ],
    }
