"""A gymnasium push-recovery environment on the same model and push protocol (DESIGN.md).

Each episode starts from the settled quiescent stance; a chest push of random direction,
impulse (uniform in ``impulse_range_kgms``, a curriculum can widen it) and start time acts
for ``duration_s``; the episode ends ``settle_s`` after the push (truncated) or when the
body has fallen (terminated: pelvis below 70 % of standing height or a non-foot geom on
the floor, DESIGN "Recovered").

Observations are proprioception and contacts only, never the push: joint angles and
velocities, the pelvis up axis and angular velocity, the CoM velocity and height, the CoM
relative to the midpoint of the feet, and the two foot contacts. Actions in [-1, 1] are
offsets (times ``action_scale_rad``) to the stance PD targets, held for ``control_dt_s``
(50 Hz); under them the stance controller's PD and gravity compensation run at the physics
rate, so a zero action is exactly the ``stance`` strategy. The reward's terms are returned
separately in ``info["reward_terms"]``.
"""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np

from pushlab.control.pd import pd_torques
from pushlab.control.support import split_for_cop, support_torques
from pushlab.model.builder import load
from pushlab.sim import queries as Q
from pushlab.sim.index import ModelIndex
from pushlab.sim.outcome import PELVIS_LOW_FRACTION, SETTLED_COM_SPEED_MPS, UPRIGHT_TILT_DEG
from pushlab.sim.push import PushSpec, apply_push
from pushlab.sim.state import SimState
from pushlab.sim.trial import settled_state, stance_pose

_STATE = mujoco.mjtState.mjSTATE_INTEGRATION
OBS_DIM = 30 + 30 + 3 + 3 + 3 + 1 + 2 + 2


class PushRecoveryEnv(gym.Env):
    """Stance, a random push, and a policy that adjusts the PD targets (see module doc)."""

    metadata: dict = {"render_modes": []}  # noqa: RUF012  (gymnasium reads it)

    def __init__(self, variant: str = "nominal",
                 impulse_range_kgms: tuple[float, float] = (0.0, 40.0),
                 push_start_range_s: tuple[float, float] = (0.2, 1.0), duration_s: float = 0.2,
                 settle_s: float = 5.0, control_dt_s: float = 0.02,
                 action_scale_rad: float = 0.3) -> None:
        self.model, _ = load(variant)
        self.ix = ModelIndex.of(self.model)
        self.variant = variant
        self.q_stance = stance_pose(variant)
        self.impulse_range_kgms = impulse_range_kgms
        self.push_start_range_s = push_start_range_s
        self.duration_s = duration_s
        self.settle_s = settle_s
        self.substeps = max(1, round(control_dt_s / self.model.opt.timestep))
        self.action_scale_rad = action_scale_rad
        self.action_space = gym.spaces.Box(-1.0, 1.0, (len(self.q_stance),), np.float32)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float32)
        self.data = mujoco.MjData(self.model)
        self.state = SimState(self.model, self.data, self.ix)
        self.push = PushSpec(0.0, 0.0, duration_s)
        self.low_z = PELVIS_LOW_FRACTION * settled_state(variant)[1]

    def _observation(self) -> np.ndarray:
        s, d, ix = self.state, self.data, self.ix
        up = d.xmat[ix.pelvis_body].reshape(3, 3)[:, 2]
        feet = (s.foot_position(0)[:2] + s.foot_position(1)[:2]) / 2
        return np.concatenate([s.q - self.q_stance, s.qdot, up, d.qvel[3:6], s.com_vel,
                               [s.com[2]], s.com[:2] - feet,
                               np.array(s.feet_in_contact, dtype=float)]).astype(np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        mujoco.mj_setState(self.model, self.data, settled_state(self.variant)[0], _STATE)
        mujoco.mj_forward(self.model, self.data)
        self.state.refresh()
        self.state.foot_load_n = None
        rng = self.np_random
        impulse = float(rng.uniform(*self.impulse_range_kgms))
        self.push = PushSpec(float(rng.uniform(-180.0, 180.0)), impulse / self.duration_s,
                             self.duration_s, float(rng.uniform(*self.push_start_range_s)))
        return self._observation(), {"push_start_s": self.push.start_s}

    def _physics_step(self, targets: np.ndarray) -> bool:
        """One physics step of the push, the PD on ``targets`` and gravity compensation;
        True when the body has fallen."""
        m, d, s, ix = self.model, self.data, self.state, self.ix
        apply_push(self.push, m, d, ix, d.time, m.opt.timestep)
        mujoco.mj_step1(m, d)
        s.refresh()
        tau = pd_torques(s.q, s.qdot, targets, ix.kp, ix.kd)
        d.ctrl[:] = tau + support_torques(s, split_for_cop(s, s.com[:2]), np.zeros(2))
        mujoco.mj_step2(m, d)
        geoms, _, force = Q.ground_contacts(d, ix)
        s.sense_contacts(geoms, force)
        return bool(d.xpos[ix.pelvis_body, 2] < self.low_z or (ix.geom_foot_side[geoms] < 0).any())

    def step(self, action: np.ndarray):
        action = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        targets = self.q_stance + self.action_scale_rad * action
        fallen = False
        for _ in range(self.substeps):
            fallen = self._physics_step(targets)
            if fallen:
                break
        self.state.refresh()
        speed = float(np.linalg.norm(self.state.com_vel[:2]))
        up_z = float(self.data.xmat[self.ix.thorax_body][8])
        terms = {"alive": 0.0 if fallen else 1.0, "upright": up_z - 1.0, "com_speed": -speed,
                 "effort": -0.01 * float(action @ action), "fall": -10.0 if fallen else 0.0}
        truncated = not fallen and self.data.time >= self.push.end_s + self.settle_s
        recovered = (truncated and speed < SETTLED_COM_SPEED_MPS
                     and up_z >= np.cos(np.radians(UPRIGHT_TILT_DEG)))
        info = {"reward_terms": terms, "recovered": recovered, "time_s": float(self.data.time)}
        return self._observation(), float(sum(terms.values())), fallen, truncated, info
