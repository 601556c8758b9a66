"""A per-step view of the simulation that controllers read (state only, never the push)."""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from pushlab.sim import queries as Q
from pushlab.sim.index import ModelIndex

LOAD_SENSOR_TAU_S = 0.01
"""Time constant of the foot load sensor. Solved contact forces jump from step to step as
contacts make and break; load feedback (:func:`pushlab.control.support.regulate_load`) on
the raw reading rings between the feet at the solver's rate."""


@dataclass
class SimState:
    """Model, data and indices, with per-step cached queries.

    ``refresh`` must be called once per physics step after ``mj_step1`` so the cached
    CoM velocity and contacts belong to the current state; ``sense_contacts`` after each
    constraint solve sets the measured foot loads.
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    ix: ModelIndex
    foot_load_n: np.ndarray | None = None
    """(left, right) floor normal force [N] from the constraint solves up to the last one
    (the previous step, as a load sensor reads it), low-passed over LOAD_SENSOR_TAU_S;
    None until ``sense_contacts`` is called."""
    _cache: dict = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        # views into MjData's buffers, which live as long as ``data``: made once, not per read
        self._q = self.data.qpos[self.ix.qpos_slice]
        self._qdot = self.data.qvel[self.ix.dof_slice]
        self._com = self.data.subtree_com[self.ix.pelvis_body]

    def refresh(self) -> None:
        """Forget the cached queries (the state has changed)."""
        self._cache.clear()

    def sense_contacts(self, geoms: np.ndarray, force_n: np.ndarray,
                       step_s: float | None = None) -> None:
        """Record the foot loads of solved floor contacts (:func:`Q.ground_contacts`),
        filtered by a first-order low pass over ``step_s`` since the last reading (a
        timestep unless given; the first reading is taken as it is)."""
        side = self.ix.geom_foot_side[geoms]
        load = np.array([force_n[side == 0].sum(), force_n[side == 1].sum()])
        if self.foot_load_n is not None:
            step_s = self.model.opt.timestep if step_s is None else step_s
            load = self.foot_load_n + step_s / (LOAD_SENSOR_TAU_S + step_s) * (load - self.foot_load_n)
        self.foot_load_n = load

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    @property
    def control_period_s(self) -> float:
        """How often a strategy is asked for torques [s] (:mod:`pushlab.sim.servo`)."""
        return self.model.opt.timestep * self.ix.control_period_steps

    @property
    def q(self) -> np.ndarray:
        """Joint angles [rad], JOINT_NAMES order."""
        return self._q

    @property
    def qdot(self) -> np.ndarray:
        """Joint velocities [rad/s], JOINT_NAMES order."""
        return self._qdot

    @property
    def com(self) -> np.ndarray:
        """Whole-body CoM [m]."""
        return self._com

    @property
    def com_vel(self) -> np.ndarray:
        """Whole-body CoM velocity [m/s]."""
        if "com_vel" not in self._cache:
            self._cache["com_vel"] = Q.com_velocity(self.model, self.data, self.ix)
        return self._cache["com_vel"]

    @property
    def feet_in_contact(self) -> tuple[bool, bool]:
        """(left, right) foot touches the floor (from this step's collision detection)."""
        if "feet" not in self._cache:
            geoms = Q.floor_contact_geoms(self.data, self.ix)
            self._cache["feet"] = Q.foot_in_contact(geoms, self.ix)
        return self._cache["feet"]

    def foot_position(self, side: int) -> np.ndarray:
        """World position of a foot body's origin (the ankle joint) [m]; 0 left, 1 right."""
        return self.data.xpos[self.ix.foot_body[side]]
