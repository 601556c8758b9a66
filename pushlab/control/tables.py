"""Where to step, served online (paper IV-A, V): the control table of the samples found
offline (:mod:`pushlab.search.steps`). Each sample records the CoM velocity v_i measured
when the push ends, before the controller acts, and the controls c = (θs, θl). Online: a
thin-plate-spline surface c(v) through the samples (scipy ``RBFInterpolator``, kernel
``thin_plate_spline``); pushes toward the left are mirrored
into the right half-plane by lateral symmetry (joint angles are anatomical on both sides,
so the controls carry over to the mirrored leg unchanged).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.interpolate import RBFInterpolator

import pushlab
from pushlab.artifact import load_json, save_json

TABLE_FORMAT = 2


@dataclass(frozen=True)
class ControlSample:
    """One searched push: its CoM velocity at push end and the controls that recover it."""

    direction_deg: float
    impulse_kgms: float
    com_vel_mps: tuple[float, float]
    controls_rad: tuple[float, float]
    success_fraction: float
    """Share of the grid that recovered (a robustness indicator)."""
    region_cells: int
    """Size of the connected successful region the controls were taken from."""


@dataclass
class ControlTable:
    """A versioned set of samples and the thin-plate-spline surface through them."""

    strategy: str
    variant: str
    samples: list[ControlSample]
    search: dict = field(default_factory=dict)
    """How the samples were found (the search config), for reproduction."""
    pushlab_version: str = pushlab.__version__
    format: int = TABLE_FORMAT

    def save(self, path: str | Path) -> Path:
        return save_json(self, path)

    @staticmethod
    def load(path: str | Path) -> ControlTable:
        raw = load_json(path, "control table", TABLE_FORMAT)
        samples = [ControlSample(s["direction_deg"], s["impulse_kgms"], tuple(s["com_vel_mps"]),
                                 tuple(s["controls_rad"]), s["success_fraction"],
                                 s["region_cells"]) for s in raw["samples"]]
        return ControlTable(raw["strategy"], raw["variant"], samples, raw["search"],
                            raw["pushlab_version"], raw["format"])

    def surface(self) -> Callable[[np.ndarray], np.ndarray]:
        """c(v) for (N, 2) velocities in the right half-plane (v_y <= 0)."""
        v = np.array([s.com_vel_mps for s in self.samples], dtype=float)
        c = np.array([s.controls_rad for s in self.samples], dtype=float)
        if len(v) < 3 or np.linalg.matrix_rank(v - v.mean(axis=0)) < 2:
            return RBFInterpolator(v, c, kernel="linear", degree=0)
        return RBFInterpolator(v, c, kernel="thin_plate_spline")

    def lookup(self, com_vel_xy: np.ndarray) -> tuple[float, float]:
        """The controls for a CoM velocity; left pushes are mirrored (v_y -> -v_y)."""
        vx, vy = float(com_vel_xy[0]), float(com_vel_xy[1])
        theta_s, theta_l = self.surface()(np.array([[vx, -abs(vy)]]))[0]
        return float(theta_s), float(theta_l)
