"""Stance PD with learned target offsets: the observation a policy sees and the torques its
action gives. The gymnasium environment (:mod:`pushlab.rl.env`) and the ``ppo`` strategy
(:mod:`pushlab.control.ppo`) both call these two functions, so a policy acts in a trial
exactly as it did in training.

Observation (:data:`OBS_DIM` values, proprioception and contacts only, never the push):
joint angles relative to the stance pose and joint velocities (JOINT_NAMES order), the
pelvis up axis (world), the pelvis angular velocity (free joint, local frame), the CoM
velocity, the CoM height, the CoM relative to the midpoint of the feet (x, y) and the two
foot contacts. It must be read after ``mj_step1`` and :meth:`SimState.refresh`.

Torques: the stance controller's PD (Eq. 3) on ``q_stance + action_scale_rad * action``
plus its gravity compensation (combined CoP under the CoM) on the feet it senses, so a
zero action is the ``stance`` strategy without its held feet and load feedback
(:meth:`pushlab.control.ankle.StanceController.held_split`): the policy may step.
"""

from __future__ import annotations

import numpy as np

from pushlab.control.pd import pd_torques
from pushlab.control.support import split_for_cop, support_torques
from pushlab.model.names import JOINT_NAMES
from pushlab.sim.state import SimState

N_JOINTS = len(JOINT_NAMES)
OBS_DIM = N_JOINTS + N_JOINTS + 3 + 3 + 3 + 1 + 2 + 2


def observation(state: SimState, q_stance: np.ndarray) -> np.ndarray:
    """The policy's observation of ``state`` (module doc), float32."""
    s, d, ix = state, state.data, state.ix
    up = d.xmat[ix.pelvis_body].reshape(3, 3)[:, 2]
    feet = (s.foot_position(0)[:2] + s.foot_position(1)[:2]) / 2
    return np.concatenate([s.q - q_stance, s.qdot, up, d.qvel[3:6], s.com_vel, [s.com[2]],
                           s.com[:2] - feet,
                           np.array(s.feet_in_contact, dtype=float)]).astype(np.float32)


def offset_torques(state: SimState, q_stance: np.ndarray, action: np.ndarray,
                   action_scale_rad: float) -> np.ndarray:
    """Joint torques [N*m] of the stance PD on the offset targets plus gravity compensation;
    ``action`` is clipped to [-1, 1]."""
    return target_torques(state, offset_targets(q_stance, action, action_scale_rad))


def offset_targets(q_stance: np.ndarray, action: np.ndarray, action_scale_rad: float) -> np.ndarray:
    """The PD targets [rad] of an action (clipped to [-1, 1]); an action is held for many
    physics steps, so its targets are made once (:func:`target_torques`)."""
    return q_stance + action_scale_rad * np.clip(np.asarray(action, dtype=float), -1.0, 1.0)


def target_torques(state: SimState, targets: np.ndarray) -> np.ndarray:
    """:func:`offset_torques` for targets already made by :func:`offset_targets`."""
    tau = pd_torques(state.q, state.qdot, targets, state.ix.kp, state.ix.kd)
    return tau + support_torques(state, split_for_cop(state, state.com[:2]), _NO_FORCE)


_NO_FORCE = np.zeros(2)
