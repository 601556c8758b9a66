"""A gymnasium push-recovery environment on the same model and push protocol (docs/design.md).

Each episode starts from the settled quiescent stance; a chest push of random direction
(uniform in ``direction_range_deg``), impulse (uniform in ``impulse_range_kgms``, which a
curriculum may widen with :meth:`PushRecoveryEnv.set_impulse_range`) and start time acts
for ``duration_s``. As in a trial the stance controller holds until the push ends (the
reaction latency is the push duration): ``reset`` simulates up to that instant and returns
the first observation there. The episode ends ``settle_s`` after the push (truncated) or
when the body has fallen (terminated: pelvis below 70 % of standing height or a non-foot
geom on the floor, docs/design.md "The verdict"). ``reset(options={"push": PushSpec})`` or a
``push_set`` (cycled through, one push per reset) fixes the pushes, for evaluation.

Observations and torques are :mod:`pushlab.control.offset_pd`'s, shared with the ``ppo``
strategy: actions in [-1, 1] are offsets (times ``action_scale_rad``) to the stance PD
targets, held for ``control_dt_s`` (50 Hz); under them the stance PD and gravity
compensation are computed every control period (:mod:`pushlab.sim.servo`, 100 Hz) and the
servo runs the PD at the physics rate, so a zero action is the stance PD carrying the weight
on the feet it senses (the ``stance`` strategy without its held feet and load feedback).
A control period runs as in the trial loop (push, ``mj_step1``, torques, ``mj_step2``, the
servo's hold) and an observation is read after ``mj_step1``, where the strategy reads it.

``action_mode="torque"`` makes the action the joint torques [N*m] themselves (within the
actuators' limits), applied at each control instant with the servo between them, as the
trial loop applies a strategy's torques: the action space of the datasets whose
controllers do not act through the PD targets (:mod:`pushlab.dataset`).

Reward per control step, its terms in ``info["reward_terms"]`` (their sum is the reward):
:func:`pushlab.rl.reward.reward_terms` (``alive``, ``upright``, ``com_speed``, ``effort``,
``fall``, ``settled``); in torque mode ``effort`` is of the torques over their limits.
"""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np

from pushlab.control.offset_pd import OBS_DIM, observation, offset_targets, target_torques
from pushlab.model.builder import load
from pushlab.rl.reward import is_settled, reward_terms
from pushlab.sim import queries as Q
from pushlab.sim import servo
from pushlab.sim.index import ModelIndex
from pushlab.sim.loop import fallen, next_control_step
from pushlab.sim.outcome import PELVIS_LOW_FRACTION
from pushlab.sim.push import PushSpec, apply_push
from pushlab.sim.state import SimState
from pushlab.trials.run import settled_state, stance_pose

_STATE = mujoco.mjtState.mjSTATE_INTEGRATION
ACTION_MODES = ("offset", "torque")


class PushRecoveryEnv(gym.Env):
    """Stance, a random push, and a policy that adjusts the PD targets (see module doc)."""

    metadata: dict = {"render_modes": []}  # noqa: RUF012  (gymnasium reads it)

    def __init__(self, variant: str = "nominal",
                 impulse_range_kgms: tuple[float, float] = (0.0, 40.0),
                 direction_range_deg: tuple[float, float] = (-180.0, 180.0),
                 push_start_range_s: tuple[float, float] = (0.2, 1.0), duration_s: float = 0.2,
                 settle_s: float = 5.0, control_dt_s: float = 0.02,
                 action_scale_rad: float = 0.3,
                 push_set: list[tuple[float, float]] | None = None,
                 action_mode: str = "offset") -> None:
        if action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {', '.join(ACTION_MODES)}, got {action_mode!r}")
        self.model, _ = load(variant)
        self.ix = ModelIndex.of(self.model)
        self.variant = variant
        self.q_stance = stance_pose(variant)
        self.impulse_range_kgms = tuple(impulse_range_kgms)
        self.direction_range_deg = tuple(direction_range_deg)
        self.push_start_range_s = tuple(push_start_range_s)
        self.duration_s = duration_s
        self.settle_s = settle_s
        self.dt = self.model.opt.timestep
        self.period = self.ix.control_period_steps
        self.push_period = min(self.period, max(1, round(servo.PUSH_CONTROL_PERIOD_S / self.dt)))
        self.substeps = max(1, round(control_dt_s / (self.dt * self.period)))
        self.action_scale_rad = action_scale_rad
        self.push_set = list(push_set or [])
        self._next_push = 0
        self.action_mode = action_mode
        self.torque_limit_nm = self.model.actuator_forcerange[:, 1].copy()
        if action_mode == "torque":
            self.action_space = gym.spaces.Box(-self.torque_limit_nm.astype(np.float32),
                                               self.torque_limit_nm.astype(np.float32), dtype=np.float32)
        else:
            self.action_space = gym.spaces.Box(-1.0, 1.0, (len(self.q_stance),), np.float32)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (OBS_DIM,), np.float32)
        self.data = mujoco.MjData(self.model)
        self.state = SimState(self.model, self.data, self.ix)
        self.push = PushSpec(0.0, 0.0, duration_s)
        self.low_z = PELVIS_LOW_FRACTION * settled_state(variant)[1]
        self.k = self.end_k = self.react_k = 0
        self.fallen = False

    def set_impulse_range(self, low_kgms: float, high_kgms: float) -> None:
        """Change the impulse range of the following episodes (a curriculum)."""
        self.impulse_range_kgms = (float(low_kgms), float(high_kgms))

    def _draw_push(self, options: dict | None) -> PushSpec:
        if options and "push" in options:
            return options["push"]
        if self.push_set:
            direction, impulse = self.push_set[self._next_push % len(self.push_set)]
            self._next_push += 1
            return PushSpec(float(direction), float(impulse) / self.duration_s, self.duration_s)
        rng = self.np_random
        impulse = float(rng.uniform(*self.impulse_range_kgms))
        return PushSpec(float(rng.uniform(*self.direction_range_deg)), impulse / self.duration_s,
                        self.duration_s, float(rng.uniform(*self.push_start_range_s)))

    def _begin_step(self) -> None:
        """The first half of a control period: the push (until the step after it ends, which
        clears it), ``mj_step1``, fresh state queries."""
        t = self.k * self.dt
        if t <= self.push.end_s + self.dt:
            apply_push(self.push, self.model, self.data, self.ix, t, self.dt)
        mujoco.mj_step1(self.model, self.data)
        self.state.refresh()

    def _end_step(self, command: np.ndarray, mode: str) -> bool:
        """The rest: torques for ``command`` read in ``mode`` (:data:`ACTION_MODES`: the
        torques themselves, or an action's PD targets,
        :func:`pushlab.control.offset_pd.offset_targets`) as the servo's command,
        ``mj_step2``, then the servo's hold to the period's end (or the reaction's start,
        where a period begins as in the trial loop); True once the body has fallen. (Foot
        loads are not sensed: neither the torques nor the observation read them, so
        ``state.foot_load_n`` stays None.)"""
        m, d, s, ix = self.model, self.data, self.state, self.ix
        servo.command(d, ix, command if mode == "torque" else target_torques(s, command))
        mujoco.mj_step2(m, d)
        self.fallen = self.fallen or fallen(d, ix, Q.floor_contact_geoms(d, ix), self.low_z)
        held = self.push_period if self.k < self.react_k else self.period
        next_k = next_control_step(self.k, held, self.react_k, self.end_k)
        self.k += 1
        servo.hold(m, d, ix, next_k - self.k, (self.push,), self.k, self.push.end_s + self.dt)
        self.k = max(self.k, next_k)
        return self.fallen

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        mujoco.mj_setState(self.model, self.data, settled_state(self.variant)[0], _STATE)
        mujoco.mj_forward(self.model, self.data)
        self.state.refresh()
        self.push = self._draw_push(options)
        self.k, self.fallen = 0, False
        self.end_k = round((self.push.end_s + self.settle_s) / self.dt)
        self.react_k = int(np.ceil(self.push.end_s / self.dt - 0.5 - 1e-9))
        stance = offset_targets(self.q_stance, np.zeros(len(self.q_stance)), self.action_scale_rad)
        self._begin_step()
        while self.k < self.react_k:
            self._end_step(stance, "offset")  # the stance PD holds until the push ends
            self._begin_step()
        info = {"push_start_s": self.push.start_s, "push_direction_deg": self.push.direction_deg,
                "push_impulse_kgms": self.push.impulse_kgms}
        return observation(self.state, self.q_stance), info

    def step(self, action: np.ndarray):
        action = np.clip(np.asarray(action, dtype=float), self.action_space.low, self.action_space.high)
        command = (action if self.action_mode == "torque"
                   else offset_targets(self.q_stance, action, self.action_scale_rad))
        for i in range(self.substeps):
            if i:
                self._begin_step()
            if self._end_step(command, self.action_mode) or self.k >= self.end_k:
                break
        self._begin_step()
        fallen = self.fallen
        speed = float(np.linalg.norm(self.state.com_vel[:2]))
        up_z = float(self.data.xmat[self.ix.thorax_body][8])
        truncated = not fallen and self.k >= self.end_k
        recovered = truncated and is_settled(speed, up_z)
        effort = action / self.torque_limit_nm if self.action_mode == "torque" else action
        terms = reward_terms(fallen, truncated, speed, up_z, effort)
        info = {"reward_terms": terms, "recovered": recovered, "is_success": recovered,
                "time_s": float(self.k * self.dt)}
        return observation(self.state, self.q_stance), float(sum(terms.values())), fallen, truncated, info
