"""Static drawing geometry of a model variant: each geom's shape in its body's frame."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import mujoco
import numpy as np

from pushlab.model.builder import load

FLOOR_HALF_SIZE_M = 5.0
"""Drawn half-extent of the (infinite) floor plane."""
ShapeKind = Literal["plane", "sphere", "capsule", "box"]
_KINDS: dict[int, ShapeKind] = {
    int(mujoco.mjtGeom.mjGEOM_PLANE): "plane",
    int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
    int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule",
    int(mujoco.mjtGeom.mjGEOM_BOX): "box",
}


@dataclass(frozen=True)
class Shape:
    """One geom: MuJoCo ``size`` semantics (radius / half-length / half-sizes) [m]."""

    name: str
    body: str
    kind: ShapeKind
    size: np.ndarray
    pos_m: np.ndarray
    """Centre in the body frame."""
    quat_wxyz: np.ndarray
    """Orientation in the body frame."""
    rgba: np.ndarray

    def capsule_ends_m(self) -> tuple[np.ndarray, np.ndarray]:
        """Body-frame centres of a capsule's two end spheres (local -z end first)."""
        axis = np.zeros(3)
        mujoco.mju_rotVecQuat(axis, np.array([0.0, 0.0, self.size[1]]), self.quat_wxyz)
        return self.pos_m - axis, self.pos_m + axis


def shapes(variant: str) -> list[Shape]:
    """Every geom of a variant's model; raises ``ValueError`` on an undrawable geom type."""
    model, _ = load(variant)
    out = []
    for g in range(model.ngeom):
        kind = _KINDS.get(int(model.geom_type[g]))
        if kind is None:
            raise ValueError(f"cannot draw geom {model.geom(g).name!r} "
                             f"of type {int(model.geom_type[g])}")
        out.append(Shape(model.geom(g).name, model.body(model.geom_bodyid[g]).name, kind,
                         model.geom_size[g].copy(), model.geom_pos[g].copy(),
                         model.geom_quat[g].copy(), model.geom_rgba[g].copy()))
    return out


def wxyz_to_xyzw(q: np.ndarray) -> np.ndarray:
    """Reorder quaternion(s) from MuJoCo's (w, x, y, z) to (x, y, z, w)."""
    return np.asarray(q)[..., [1, 2, 3, 0]]


def quat_to_mat(q_wxyz: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices of (..., 4) unit quaternions (w, x, y, z)."""
    w, x, y, z = np.moveaxis(np.asarray(q_wxyz, dtype=float), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def inside_body(points_m: np.ndarray, body_pos_m: np.ndarray, body_quat_wxyz: np.ndarray,
                body_names: tuple[str, ...], solids: list[Shape]) -> np.ndarray:
    """(N,) whether each world point (N, 3) lies inside any of ``solids`` (no planes), the
    bodies posed by the (nbody, 3) positions and (nbody, 4) quaternions of one instant."""
    inside = np.zeros(len(points_m), dtype=bool)
    body_rot = quat_to_mat(body_quat_wxyz)
    for s in solids:
        b = body_names.index(s.body)
        rot = body_rot[b] @ quat_to_mat(s.quat_wxyz)
        local = (points_m - (body_pos_m[b] + body_rot[b] @ s.pos_m)) @ rot
        if s.kind == "box":
            inside |= (np.abs(local) <= s.size).all(axis=1)
        elif s.kind == "sphere":
            inside |= np.einsum("ij,ij->i", local, local) <= s.size[0] ** 2
        else:  # capsule along its local z, half-length size[1]
            local[:, 2] -= np.clip(local[:, 2], -s.size[1], s.size[1])
            inside |= np.einsum("ij,ij->i", local, local) <= s.size[0] ** 2
    return inside


def surface_along_m(origin_m: np.ndarray, direction: np.ndarray, body_pos_m: np.ndarray,
                    body_quat_wxyz: np.ndarray, body_names: tuple[str, ...],
                    solids: list[Shape], reach_m: float = 0.6, step_m: float = 0.004) -> np.ndarray:
    """Where the ray from ``origin_m`` along the unit ``direction`` last leaves the body
    (sampled every ``step_m`` up to ``reach_m``); the origin itself when it starts outside."""
    s = np.arange(0.0, reach_m, step_m)
    pts = origin_m + s[:, None] * direction
    hit = np.flatnonzero(inside_body(pts, body_pos_m, body_quat_wxyz, body_names, solids))
    return pts[min(hit[-1] + 1, len(s) - 1)] if len(hit) else origin_m


def box_bottom_outline_m(box: Shape, body_pos_m: np.ndarray, body_quat_wxyz: np.ndarray) -> np.ndarray:
    """(N, 5, 3) closed outline of a box geom's bottom face in the world, its body posed by
    (N, 3) positions and (N, 4) quaternions."""
    hx, hy, hz = box.size
    corners = np.array([[-hx, -hy, -hz], [hx, -hy, -hz], [hx, hy, -hz], [-hx, hy, -hz],
                        [-hx, -hy, -hz]])
    local = box.pos_m + corners @ quat_to_mat(box.quat_wxyz).T
    return body_pos_m[:, None, :] + np.einsum("nij,kj->nki", quat_to_mat(body_quat_wxyz), local)
