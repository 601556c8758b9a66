"""Named physics queries on a MuJoCo state: CoM, CoP, support polygon, capture point.

All positions are world frame [m], Z up. Every function reads ``data`` after
``mj_step1``/``mj_forward`` (kinematics, ``subtree_com``) and, for contact forces, after
the constraint solve of that state.
"""

from __future__ import annotations

import mujoco
import numpy as np
from scipy.spatial import ConvexHull, QhullError

from pushlab.sim.index import ModelIndex

CONTACT_FORCE_THRESHOLD_N = 1.0
"""Normal force above which a contact point counts toward the support polygon."""


def com_position(data: mujoco.MjData, ix: ModelIndex) -> np.ndarray:
    """Whole-body centre of mass [m]: ``subtree_com`` of the root body."""
    return data.subtree_com[ix.pelvis_body].copy()


def com_velocity(model: mujoco.MjModel, data: mujoco.MjData, ix: ModelIndex) -> np.ndarray:
    """Whole-body CoM velocity [m/s] (``mj_subtreeVel``, equal to J_com · qvel)."""
    mujoco.mj_subtreeVel(model, data)
    return data.subtree_linvel[ix.pelvis_body].copy()


def com_jacobian(model: mujoco.MjModel, data: mujoco.MjData, ix: ModelIndex) -> np.ndarray:
    """3 x nv Jacobian of the whole-body CoM (``mj_jacSubtreeCom``)."""
    jac = np.zeros((3, model.nv))
    mujoco.mj_jacSubtreeCom(model, data, jac, ix.pelvis_body)
    return jac


def contact_normal_forces(data: mujoco.MjData, ncon: int, elliptic: bool = False) -> np.ndarray:
    """Normal force [N] of the first ``ncon`` contacts (pyramidal cones: sum of the facets;
    ``elliptic`` cones: the first row of the contact's block); 0 for a contact that is not
    in the constraint solve (``efc_address`` -1)."""
    con = data.contact
    return _normal_forces(data.efc_force, con.efc_address[:ncon], con.dim[:ncon], elliptic)


def _normal_forces(efc_force: np.ndarray, adr: np.ndarray, dims: np.ndarray,
                   elliptic: bool) -> np.ndarray:
    """:func:`contact_normal_forces` of the contacts with constraint addresses ``adr`` and
    dimensions ``dims``."""
    ncon = len(adr)
    if elliptic:
        out = np.zeros(ncon)
        out[adr >= 0] = efc_force[adr[adr >= 0]]
        return out
    if ncon == 0 or (adr < 0).any():
        out = np.zeros(ncon)
        solved = np.flatnonzero(adr >= 0)
        if len(solved):
            out[solved] = [efc_force[adr[k]:adr[k] + max(1, 2 * (dims[k] - 1))].sum() for k in solved]
        return out
    if np.all(dims == dims[0]):
        if dims[0] == 1:
            return efc_force[adr]
        return efc_force[adr[:, None] + np.arange(2 * (dims[0] - 1))].sum(axis=1)
    return np.array([efc_force[a:a + max(1, 2 * (n - 1))].sum() for a, n in zip(adr, dims, strict=True)])


def _floor_mask(geoms: np.ndarray, ix: ModelIndex) -> np.ndarray:
    """Floor contacts. MuJoCo orders a pair by geom type and the plane is type 0, so the
    floor is always ``geom[0]`` of its contacts."""
    return geoms[:, 0] == ix.floor_geom


def ground_contacts(data: mujoco.MjData, ix: ModelIndex) -> tuple[np.ndarray, np.ndarray,
                                                                   np.ndarray]:
    """Solved floor contacts: (other geom id (K,), position (K,3), normal force (K,)).

    Call after the constraint solve (``mj_step2``/``mj_forward``). The normal forces are
    :func:`contact_normal_forces`' of the floor contacts alone (each contact's sum is its
    own, so it is the same number).
    """
    if data.ncon == 0:
        return np.zeros(0, int), np.zeros((0, 3)), np.zeros(0)
    con = data.contact
    geoms = con.geom
    on_floor = _floor_mask(geoms, ix)
    adr, dims = con.efc_address[on_floor], con.dim[on_floor]
    if not ix.elliptic_cones and len(adr) and min(adr.tolist()) >= 0 and set(dims.tolist()) == {3}:
        rows = adr[:, None] + _PYRAMID_FACETS_3
        force = data.efc_force[rows].sum(axis=1)
    else:
        force = _normal_forces(data.efc_force, adr, dims, ix.elliptic_cones)
    return geoms[on_floor, 1], con.pos[on_floor], force


_PYRAMID_FACETS_3 = np.arange(4)
"""A condim-3 contact's pyramidal facets, offsets from its first constraint row."""


def floor_contact_geoms(data: mujoco.MjData, ix: ModelIndex) -> np.ndarray:
    """Ids of the geoms touching the floor (valid right after collision, before the solve)."""
    geoms = data.contact.geom[:data.ncon]
    return geoms[_floor_mask(geoms, ix), 1]


def weighted_mean_by_step(step: np.ndarray, pos: np.ndarray, force: np.ndarray,
                          n_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """Over flat contacts (their physics ``step``, position, normal force): per step the (T,)
    total force [N] and (T, 3) force-weighted mean position [m], NaN where the total is
    under CONTACT_FORCE_THRESHOLD_N (the centre of pressure, vectorised)."""
    total = np.bincount(step, weights=force, minlength=n_steps)
    mean = np.stack([np.bincount(step, weights=force * pos[:, a], minlength=n_steps)
                     for a in range(3)], axis=1)
    loaded = total > CONTACT_FORCE_THRESHOLD_N
    mean[loaded] /= total[loaded, None]
    mean[~loaded] = np.nan
    return total, mean


def center_of_pressure(pos: np.ndarray, force: np.ndarray) -> np.ndarray:
    """Normal-force-weighted mean of ground contact points [m]; NaN with no load."""
    total = force.sum()
    if total <= CONTACT_FORCE_THRESHOLD_N:
        return np.full(3, np.nan)
    return (pos * force[:, None]).sum(axis=0) / total


def support_polygon(pos: np.ndarray, force: np.ndarray) -> np.ndarray:
    """Convex hull (counter-clockwise, (V,2)) of loaded ground contact points [m]."""
    pts = pos[force > CONTACT_FORCE_THRESHOLD_N, :2]
    if len(pts) < 3:
        return pts
    try:
        hull = ConvexHull(pts)
    except QhullError:
        return pts[[np.argmin(pts[:, 0]), np.argmax(pts[:, 0])]]
    return pts[hull.vertices]


_BOTTOM_CORNER_SIGNS = np.array([[x, y, -1.0] for x in (-1.0, 1.0) for y in (-1.0, 1.0)])
"""A box's bottom-face corners in units of its half-sizes, in :func:`sole_corners_m`'s order."""


def sole_corners_m(model: mujoco.MjModel, data: mujoco.MjData, geom_ids: np.ndarray) -> np.ndarray:
    """World xy [m] of the bottom-face corners of box geoms, (4 * len(geom_ids), 2)."""
    geom_ids = np.asarray(geom_ids)
    boxes = model.geom_type[geom_ids] == mujoco.mjtGeom.mjGEOM_BOX
    if not boxes.all():
        raise ValueError(f"foot geom {model.geom(int(geom_ids[~boxes][0])).name!r} is not a box")
    size = model.geom_size[geom_ids]                                   # (G, 3) half-sizes
    local = size[:, None, :] * _BOTTOM_CORNER_SIGNS                    # (G, 4, 3)
    rot = data.geom_xmat[geom_ids].reshape(-1, 3, 3)
    world = data.geom_xpos[geom_ids][:, None, :] + local @ rot.transpose(0, 2, 1)
    return world[..., :2].reshape(-1, 2)


def capture_point(com: np.ndarray, com_vel: np.ndarray, gravity_mps2: float) -> np.ndarray:
    """Instantaneous capture point on the ground, x + ẋ/ω with ω = sqrt(g / z) [m].

    ``com`` and ``com_vel`` are (3,) or (T, 3); the result has the same shape, z = 0.
    """
    com, com_vel = np.asarray(com, dtype=float), np.asarray(com_vel, dtype=float)
    omega = np.sqrt(gravity_mps2 / np.maximum(com[..., 2:3], 1e-6))
    cp = com + com_vel / omega
    cp[..., 2] = 0.0
    return cp


def foot_in_contact(geom_ids: np.ndarray, ix: ModelIndex) -> tuple[bool, bool]:
    """Whether each foot (left, right) touches the floor, from the floor contacts' geoms."""
    sides = set(ix.geom_foot_side[geom_ids].tolist())  # a few ids: cheaper than two reductions
    return 0 in sides, 1 in sides


def rotate_by_quats(quat_wxyz: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The vector ``v`` (3,) rotated by each of the (N, 4) quaternions (w, x, y, z)."""
    w, q = quat_wxyz[:, :1], quat_wxyz[:, 1:]
    t = 2.0 * np.cross(q, np.broadcast_to(v, q.shape))
    return v + w * t + np.cross(q, t)
