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
