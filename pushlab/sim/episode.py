"""The finished record of one trial: every control period's state, contacts and events.

Loggers and exporters read only an :class:`Episode` (and its :class:`Outcome`); they
never touch the simulator. Arrays are indexed by sample, one per control period
(:mod:`pushlab.sim.servo`; ``ModelInfo.control_period_s`` apart, the last may be closer);
floor contacts are stored flat with the sample they belong to.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from pushlab.sim import queries as Q
from pushlab.sim.index import ModelIndex


@dataclass(frozen=True)
class ModelInfo:
    """What a reader needs to interpret an Episode without the model."""

    body_names: tuple[str, ...]
    geom_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    foot_geoms: tuple[tuple[int, ...], tuple[int, ...]]
    foot_bodies: tuple[int, int]
    pelvis_body: int
    thorax_body: int
    total_mass_kg: float
    gravity_mps2: float
    standing_pelvis_z_m: float
    timestep_s: float
    control_period_s: float
    """Time between the Episode's samples [s] (the physics runs ``timestep_s``)."""
    sole_centre_m: tuple[float, float, float]
    """Bottom centre of the rear sole in the foot frame (:attr:`ModelIndex.sole_centre_m`)."""

    @staticmethod
    def of(model: mujoco.MjModel, ix: ModelIndex, standing_pelvis_z_m: float) -> ModelInfo:
        return ModelInfo(
            body_names=tuple(model.body(i).name for i in range(model.nbody)),
            geom_names=tuple(model.geom(i).name for i in range(model.ngeom)),
            joint_names=tuple(model.joint(i).name for i in range(model.njnt)),
            foot_geoms=(tuple(map(int, ix.foot_geoms[0])), tuple(map(int, ix.foot_geoms[1]))),
            foot_bodies=(int(ix.foot_body[0]), int(ix.foot_body[1])),
            pelvis_body=int(ix.pelvis_body),
            thorax_body=int(ix.thorax_body),
            total_mass_kg=ix.total_mass_kg,
            gravity_mps2=ix.gravity_mps2,
            standing_pelvis_z_m=standing_pelvis_z_m,
            timestep_s=float(model.opt.timestep),
            control_period_s=float(model.opt.timestep * ix.control_period_steps),
            sole_centre_m=ix.sole_centre_m,
        )

    def foot_side_of_geom(self, geom_ids: np.ndarray) -> np.ndarray:
        """Per geom id: 0 left foot, 1 right foot, -1 not a foot."""
        out = np.full(len(geom_ids), -1)
        out[np.isin(geom_ids, self.foot_geoms[0])] = 0
        out[np.isin(geom_ids, self.foot_geoms[1])] = 1
        return out


@dataclass
class Episode:
    """All recorded samples of one trial (sample k is the state at ``time_s[k]``)."""

    info: ModelInfo
    time_s: np.ndarray
    qpos: np.ndarray
    qvel: np.ndarray
    ctrl: np.ndarray
    """The servo's command (:func:`pushlab.sim.servo.command`), held until the next sample:
    with ``push_wrench`` it replays the trial exactly."""
    torque_nm: np.ndarray
    """Joint torques applied at the sample [N*m] (the actuator forces, within the limits)."""
    xpos: np.ndarray
    xquat: np.ndarray
    com_m: np.ndarray
    com_vel_mps: np.ndarray
    push_force_n: np.ndarray
    push_wrench: np.ndarray
    """World wrench applied to the thorax (force, torque), for exact replay."""
    phase_id: np.ndarray
    phases: list[str]
    contact_step: np.ndarray
    contact_geom: np.ndarray
    contact_pos_m: np.ndarray
    contact_force_n: np.ndarray
    events: list[tuple[float, str, dict]]
    unstable: bool
    push_impulse_kgms: float
    """The impulse the pushes delivered, every physics step counted [kg m/s]."""
    n_physics_steps: int
    """Physics steps the trial ran (the last sample's period ends there)."""
    final_qpos: np.ndarray
    """``qpos`` after the last physics step."""
    initial_state: np.ndarray
    """``mjSTATE_INTEGRATION`` state at step 0, for replay."""
    spec: dict = field(default_factory=dict)

    @property
    def n_steps(self) -> int:
        """Samples recorded (one per control period)."""
        return len(self.time_s)

    def held_steps(self) -> tuple[np.ndarray, np.ndarray]:
        """(first physics step, physics steps) of each sample's control period: its
        ``ctrl`` held over them replays the trial."""
        first = np.rint(self.time_s / self.info.timestep_s).astype(int)
        return first, np.diff(np.append(first, self.n_physics_steps))

    @property
    def pelvis_z_m(self) -> np.ndarray:
        return self.xpos[:, self.info.pelvis_body, 2]

    @property
    def torso_up_z(self) -> np.ndarray:
        """cos of the thorax tilt from vertical, from its quaternion (w, x, y, z)."""
        return torso_up_z_from_quat(self.xquat[:, self.info.thorax_body])

    @property
    def foot_pos_m(self) -> np.ndarray:
        """(T, 2, 3) world positions of the left and right foot bodies."""
        return self.xpos[:, list(self.info.foot_bodies)]

    @property
    def sole_pos_m(self) -> np.ndarray:
        """(T, 2, 3) world positions of the left and right rear soles' bottom centres.

        This is where a foot's slide is read (docs/design.md "The verdict"): the ankle origin, 7.5 cm
        above the sole, also travels when the foot rolls onto an edge or its toes.
        """
        quat = self.xquat[:, list(self.info.foot_bodies)].reshape(-1, 4)
        offset = Q.rotate_by_quats(quat, np.array(self.info.sole_centre_m))
        return self.foot_pos_m + offset.reshape(-1, 2, 3)

    def contacts_at(self, step: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(geom ids, positions, normal forces) of the floor contacts at ``step``."""
        lo, hi = np.searchsorted(self.contact_step, [step, step + 1])
        return self.contact_geom[lo:hi], self.contact_pos_m[lo:hi], self.contact_force_n[lo:hi]

    def cop_m(self) -> np.ndarray:
        """(T, 3) centre of pressure per step (NaN when unloaded)."""
        return Q.weighted_mean_by_step(self.contact_step, self.contact_pos_m, self.contact_force_n,
                                       self.n_steps)[1]

    def capture_point_m(self) -> np.ndarray:
        """(T, 3) instantaneous capture point per step."""
        return Q.capture_point(self.com_m, self.com_vel_mps, self.info.gravity_mps2)


def torso_up_z_from_quat(quat_wxyz: np.ndarray) -> np.ndarray:
    """z component of a body's up axis from its wxyz quaternion(s): 1 - 2 (x² + y²)."""
    q = np.asarray(quat_wxyz)
    return 1.0 - 2.0 * (q[..., 1] ** 2 + q[..., 2] ** 2)


class Recorder:
    """Fills an Episode step by step with preallocated arrays (cheap in the loop)."""

    def __init__(self, model: mujoco.MjModel, n_steps: int) -> None:
        self.n = n_steps
        self.k = 0
        self.time_s = np.zeros(n_steps)
        self.qpos = np.zeros((n_steps, model.nq))
        self.qvel = np.zeros((n_steps, model.nv))
        self.ctrl = np.zeros((n_steps, model.nu))
        self.torque = np.zeros((n_steps, model.nu))
        self.xpos = np.zeros((n_steps, model.nbody, 3))
        self.xquat = np.zeros((n_steps, model.nbody, 4))
        self.com = np.zeros((n_steps, 3))
        self.com_vel = np.zeros((n_steps, 3))
        self.push_force = np.zeros((n_steps, 3))
        self.push_wrench = np.zeros((n_steps, 6))
        self.phase_id = np.zeros(n_steps, dtype=np.int16)
        self.phases: list[str] = []
        self._phase_ids: dict[str, int] = {}
        self._contacts: list[tuple[int, np.ndarray, np.ndarray, np.ndarray]] = []
        self.events: list[tuple[float, str, dict]] = []

    def state(self, data: mujoco.MjData, com: np.ndarray, com_vel: np.ndarray,
              push_force: np.ndarray, wrench: np.ndarray, phase: str) -> None:
        """Record the pre-integration state of the current step."""
        k = self.k
        self.time_s[k] = data.time
        self.qpos[k] = data.qpos
        self.qvel[k] = data.qvel
        self.ctrl[k] = data.ctrl
        self.xpos[k] = data.xpos
        self.xquat[k] = data.xquat
        self.com[k] = com
        self.com_vel[k] = com_vel
        self.push_force[k] = push_force
        self.push_wrench[k] = wrench
        phase_id = self._phase_ids.get(phase)
        if phase_id is None:
            phase_id = self._phase_ids[phase] = len(self.phases)
            self.phases.append(phase)
        self.phase_id[k] = phase_id

    def contacts(self, geoms: np.ndarray, pos: np.ndarray, force: np.ndarray,
                 torque_nm: np.ndarray) -> None:
        """Record this step's solved floor contacts and applied joint torques, then advance
        to the next sample."""
        if len(geoms):
            self._contacts.append((self.k, geoms, pos, force))
        self.torque[self.k] = torque_nm
        self.k += 1

    def event(self, time_s: float, name: str, data: dict) -> None:
        self.events.append((time_s, name, data))

    def finish(self, info: ModelInfo, unstable: bool, initial_state: np.ndarray,
               spec: dict, push_impulse_kgms: float, n_physics_steps: int,
               final_qpos: np.ndarray) -> Episode:
        """Trim to the steps taken and freeze into an Episode."""
        n = self.k
        if self._contacts:
            steps = np.concatenate([np.full(len(g), k) for k, g, _, _ in self._contacts])
            geoms = np.concatenate([g for _, g, _, _ in self._contacts])
            pos = np.concatenate([p for _, _, p, _ in self._contacts])
            force = np.concatenate([f for _, _, _, f in self._contacts])
        else:
            steps, geoms, pos, force = (np.zeros(0, int), np.zeros(0, int), np.zeros((0, 3)),
                                        np.zeros(0))
        return Episode(info, self.time_s[:n], self.qpos[:n], self.qvel[:n], self.ctrl[:n],
                       self.torque[:n], self.xpos[:n], self.xquat[:n], self.com[:n], self.com_vel[:n],
                       self.push_force[:n], self.push_wrench[:n], self.phase_id[:n],
                       self.phases, steps, geoms, pos, force, self.events, unstable,
                       push_impulse_kgms, n_physics_steps, final_qpos, initial_state, spec)
