"""Frames of a finished trial at a dataset's rate: what a learner sees, does and is paid.

A trial records one sample per control period (:class:`pushlab.sim.episode.Episode`: every
10 ms, every 2 ms while a step is taken); a dataset at ``fps`` keeps the sample at each tick
of its clock (``fps`` divides the 100 Hz control rate, so a sample lies on every tick; the
default 50 Hz is the learning environment's control rate). Frame ``i`` is the transition from
the state at tick ``i`` to the state at tick ``i + 1``: its observation and action are read
at the first, its reward and done flags after the second, as
:meth:`pushlab.rl.env.PushRecoveryEnv.step` reads them. A trial gives one frame per whole
tick interval, or fewer when it falls: the last frame is the transition in which the fall
happens (``next.terminated``), as the environment ends an episode there; otherwise the last
frame is ``next.truncated`` (the time limit).

The observation is :func:`pushlab.control.offset_pd.observation` (the environment's and the
``ppo`` strategy's), rebuilt from the recorded ``qpos``/``qvel`` by forward kinematics and
collision on the same model, which is what the strategy read after ``mj_step1``.
``action`` is the joint torque applied at the frame's sample (the controller's, within the
actuator limits, which the servo then follows through the joint PD until the next control
instant, :mod:`pushlab.sim.servo`). Where the strategy acts through the environment
(``ppo``) ``action.env`` is its action in [-1, 1] (the offsets of the stance PD targets);
the environment's action of a dataset is that, or else the torques
(``PushRecoveryEnv(action_mode="torque")``). The reward is
:func:`pushlab.rl.reward.reward_terms` of the frame's transition with that action.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import mujoco
import numpy as np

from pushlab.control.offset_pd import observation
from pushlab.control.policy import load_policy
from pushlab.control.ppo import DEFAULT_POLICY_DIR
from pushlab.model.builder import load
from pushlab.model.names import JOINT_NAMES
from pushlab.rl.reward import REWARD_TERMS, reward_terms
from pushlab.sim import queries as Q
from pushlab.sim.episode import Episode
from pushlab.sim.index import ModelIndex
from pushlab.sim.outcome import PELVIS_LOW_FRACTION
from pushlab.sim.state import SimState
from pushlab.trials.registry import POLICY_STRATEGIES
from pushlab.trials.run import stance_pose
from pushlab.trials.spec import TrialSpec

ENV_ACTING = frozenset(POLICY_STRATEGIES)
"""Strategies whose action is the learning environment's (offsets of the PD targets)."""


@dataclass(frozen=True)
class Feature:
    """One per-frame field: LeRobot's dtype/shape/names plus its unit and meaning."""

    name: str
    dtype: str
    shape: tuple[int, ...]
    unit: str
    description: str
    names: tuple[str, ...] | None = None
    group: str = "core"


def _obs_names() -> tuple[str, ...]:
    return (*(f"q_rel.{j}" for j in JOINT_NAMES), *(f"qdot.{j}" for j in JOINT_NAMES),
            "pelvis_up.x", "pelvis_up.y", "pelvis_up.z", "pelvis_angvel.x", "pelvis_angvel.y",
            "pelvis_angvel.z", "com_vel.x", "com_vel.y", "com_vel.z", "com_z",
            "com_rel_feet.x", "com_rel_feet.y", "contact.left", "contact.right")


def features(fields: tuple[str, ...], env_acting: bool, nq: int, nv: int) -> list[Feature]:
    """The frame fields of a dataset (``fields``: optional groups, see the recipe)."""
    joints, xyz, feet = tuple(JOINT_NAMES), ("x", "y", "z"), ("left", "right")
    out = [Feature("observation.state", "float32", (len(_obs_names()),), "mixed (see names)",
                   "the learning environment's observation (never the push)", _obs_names()),
           Feature("action", "float32", (len(joints),), "N*m", "joint torques applied", joints)]
    if env_acting:
        out.append(Feature("action.env", "float32", (len(joints),), "1",
                           "the environment's action: PD target offsets / action_scale_rad", joints))
    if "state" in fields:
        out += [Feature("observation.qpos", "float64", (nq,), "m, quaternion, rad",
                        "MuJoCo qpos (free joint xyz + wxyz, then joint angles)", None, "state"),
                Feature("observation.qvel", "float64", (nv,), "m/s, rad/s",
                        "MuJoCo qvel (free joint linear + angular, then joint rates)", None, "state")]
    if "reward" in fields:
        out += [Feature("next.reward", "float32", (1,), "1", "the environment's reward", None, "reward"),
                Feature("next.reward_terms", "float32", (len(REWARD_TERMS),), "1",
                        "its named terms (they sum to next.reward)", REWARD_TERMS, "reward")]
    out += [Feature("next.done", "bool", (1,), "-", "the episode ends after this frame"),
            Feature("next.terminated", "bool", (1,), "-", "it ends in a fall"),
            Feature("next.truncated", "bool", (1,), "-", "it ends at the time limit")]
    if "privileged" in fields:
        p = "privileged"
        out += [Feature(f"{p}.com_m", "float32", (3,), "m", "whole-body centre of mass", xyz, p),
                Feature(f"{p}.com_vel_mps", "float32", (3,), "m/s", "its velocity", xyz, p),
                Feature(f"{p}.cop_m", "float32", (3,), "m", "centre of pressure (NaN unloaded)", xyz, p),
                Feature(f"{p}.capture_point_m", "float32", (2,), "m", "instantaneous capture point",
                        xyz[:2], p),
                Feature(f"{p}.foot_contact", "float32", (2,), "1", "1 where a foot touches the floor",
                        feet, p),
                Feature(f"{p}.foot_force_n", "float32", (2,), "N", "floor normal force per foot", feet, p),
                Feature(f"{p}.push_force_n", "float32", (3,), "N", "the push on the chest", xyz, p),
                Feature(f"{p}.phase_index", "int64", (1,), "-",
                        "controller phase (mixed: 'pick:phase'), index into the phases list", None, p)]
    return out


@dataclass(frozen=True)
class EpisodeFrames:
    """One episode's frames: ``columns`` by feature name (first axis the frame), the state
    columns at the step after the last frame (``final``), and each step's controller phase
    name (the frames' and then the final one)."""

    columns: dict[str, np.ndarray]
    final: dict[str, np.ndarray]
    phases: list[str]

    @property
    def n_frames(self) -> int:
        return len(self.phases) - 1


@lru_cache(maxsize=8)
def sample_rate_hz(variant: str) -> int:
    """Episode samples per second of a model variant (its control rate)."""
    model = load(variant)[0]
    return round(1.0 / (model.opt.timestep * ModelIndex.of(model).control_period_steps))


def decimation(fps: int, variant: str) -> int:
    """Physics steps per frame; ``ValueError`` naming ``fps`` unless it divides the
    variant's control rate (every tick then falls on a sample)."""
    rate = sample_rate_hz(variant)
    if fps < 1 or fps > rate or rate % fps:
        raise ValueError(f"--fps: {fps} does not divide the control rate of {rate} Hz")
    return physics_rate_hz(variant) // fps


@lru_cache(maxsize=8)
def physics_rate_hz(variant: str) -> int:
    """Physics steps per second of a model variant."""
    return round(1.0 / load(variant)[0].opt.timestep)


def frame_samples(ep: Episode, fps: int) -> np.ndarray:
    """The sample at (or last before) each tick of a ``fps`` clock from time 0 to the
    Episode's last sample."""
    ticks = np.arange(0.0, ep.time_s[-1] + 0.5 / fps, 1.0 / fps)
    ticks = ticks[ticks <= ep.time_s[-1] + 1e-9]
    return (np.searchsorted(ep.time_s, ticks + 1e-9, side="right") - 1).clip(0)


def fall_step(ep: Episode) -> int | None:
    """The first step whose state has fallen (pelvis below 70 % of standing height, or a
    non-foot geom on the floor: the trial's and the environment's rule), or None."""
    low = ep.pelvis_z_m < PELVIS_LOW_FRACTION * ep.info.standing_pelvis_z_m
    not_foot = ep.info.foot_side_of_geom(ep.contact_geom) < 0
    low[np.unique(ep.contact_step[not_foot])] = True
    hits = np.flatnonzero(low)
    return int(hits[0]) if len(hits) else None


class _Kinematics:
    """The recorded state at any step, put back on a model: what a strategy read there."""

    def __init__(self, ep: Episode, variant: str) -> None:
        self.ep = ep
        self.model, _ = load(variant)
        self.data = mujoco.MjData(self.model)
        self.state = SimState(self.model, self.data, ModelIndex.of(self.model))
        self.q_stance = stance_pose(variant)

    def at(self, step: int) -> SimState:
        self.data.qpos[:] = self.ep.qpos[step]
        self.data.qvel[:] = self.ep.qvel[step]
        mujoco.mj_forward(self.model, self.data)
        self.state.refresh()
        return self.state

    def observation(self, step: int) -> np.ndarray:
        return observation(self.at(step), self.q_stance)


def _ppo_actions(spec: TrialSpec, kin: _Kinematics, steps: np.ndarray) -> np.ndarray:
    """The ``ppo`` strategy's action held at each sample: the policy of the observation at
    its last tick (every ``control_dt_s`` from the reaction's start), zero before it; exact
    for a policy without internal state (the shipped MLP)."""
    policy = load_policy(spec.options.get("policy", DEFAULT_POLICY_DIR))
    t = kin.ep.time_s
    start = int(np.searchsorted(t, spec.reaction_s - 0.5 * kin.ep.info.timestep_s))
    out = np.zeros((len(steps), len(kin.q_stance)))
    for i, k in enumerate(steps.tolist()):
        if k >= start:
            tick_s = t[start] + (t[k] - t[start] + 1e-9) // policy.control_dt_s * policy.control_dt_s
            out[i] = policy.act(kin.observation(int(np.searchsorted(t, tick_s - 1e-9))))
    return out


def episode_frames(ep: Episode, spec: TrialSpec, fps: int, feats: list[Feature]) -> EpisodeFrames:
    """The frames of a trial's Episode at ``fps`` (module doc) with the fields ``feats``."""
    decimation(fps, spec.variant)
    ticks = frame_samples(ep, fps)
    n = len(ticks) - 1
    fell = fall_step(ep)
    if fell is not None:
        n = min(n, int(np.searchsorted(ticks, fell, side="right")))
    steps = ticks[:n + 1]  # the frames' first samples, then the sample after the last frame
    kin = _Kinematics(ep, spec.variant)
    limit = kin.model.actuator_forcerange
    torque = np.clip(ep.torque_nm[steps], limit[:, 0], limit[:, 1])
    names = {f.name for f in feats}
    state: dict[str, np.ndarray] = {
        "observation.state": np.array([kin.observation(k) for k in steps.tolist()], dtype=np.float32),
        "action": torque.astype(np.float32)}
    if "action.env" in names:
        state["action.env"] = _ppo_actions(spec, kin, steps).astype(np.float32)
    if "observation.qpos" in names:
        state["observation.qpos"], state["observation.qvel"] = ep.qpos[steps], ep.qvel[steps]
    if "privileged.com_m" in names:
        state.update(_privileged(ep, steps))
    terminated = np.zeros(n, bool)
    if fell is not None and n and fell < steps[-1]:
        terminated[-1] = True
    truncated = np.zeros(n, bool)
    truncated[-1:] = ~terminated[-1:]
    cols = {k: v[:n] for k, v in state.items()}
    if "next.reward" in names:
        effort = state["action.env"] if "action.env" in state else torque / limit[:, 1]
        speed = np.linalg.norm(ep.com_vel_mps[steps[1:], :2], axis=1)
        up = ep.torso_up_z[steps[1:]]
        terms = np.array([list(reward_terms(bool(terminated[i]), bool(truncated[i]), float(speed[i]),
                                            float(up[i]), effort[i]).values()) for i in range(n)])
        terms = terms.reshape(n, len(REWARD_TERMS))
        cols["next.reward"] = terms.sum(axis=1).astype(np.float32)
        cols["next.reward_terms"] = terms.astype(np.float32)
    cols["next.done"] = terminated | truncated
    cols["next.terminated"], cols["next.truncated"] = terminated, truncated
    phases = [ep.phases[i] for i in ep.phase_id[steps].tolist()]
    return EpisodeFrames(cols, {k: v[n] for k, v in state.items()}, phases)


def _privileged(ep: Episode, steps: np.ndarray) -> dict[str, np.ndarray]:
    p = "privileged"
    touching, force = np.zeros((len(steps), 2)), np.zeros((len(steps), 2))
    cop = np.full((len(steps), 3), np.nan)
    for i, k in enumerate(steps.tolist()):
        geoms, pos, f = ep.contacts_at(k)
        side = ep.info.foot_side_of_geom(geoms)
        for s in (0, 1):
            touching[i, s] = float((side == s).any())
            force[i, s] = f[side == s].sum()
        cop[i] = Q.center_of_pressure(pos, f)
    cp = Q.capture_point(ep.com_m[steps], ep.com_vel_mps[steps], ep.info.gravity_mps2)[:, :2]
    return {f"{p}.com_m": ep.com_m[steps].astype(np.float32),
            f"{p}.com_vel_mps": ep.com_vel_mps[steps].astype(np.float32),
            f"{p}.cop_m": cop.astype(np.float32), f"{p}.capture_point_m": cp.astype(np.float32),
            f"{p}.foot_contact": touching.astype(np.float32),
            f"{p}.foot_force_n": force.astype(np.float32),
            f"{p}.push_force_n": ep.push_force_n[steps].astype(np.float32)}
