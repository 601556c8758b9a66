"""Single- and double-step recovery (paper IV-A, IV-B) on a pose control graph.

Phase 1, change of support: at reaction start the unloaded leg is chosen
(:func:`pushlab.control.stepping.stepping_leg`) and the PCG (``configs/pcg``) drives it
through its poses, with the controls c = (θs, θl) added to the swing hip's flexion and
abduction. The stance leg carries the body (ground-reaction mapping, CoP under the CoM,
clipped to the stance sole). Phase 2, on touchdown: the swing hip and knee kp drop to
zero and regain linearly over β2 = 0.5 s, and the CoM velocity is damped (Eq. 1 with the
damping term only). Phase 3, once the CoM is slower than γ = 0.15 m/s: the kinematic
planner's upright pose over the current feet (straight knees) is reached over β3 = 0.5 s.
Double step: after the first touchdown the trailing foot is brought next to the stepping
foot by a second pass of the graph before Phase 2.

Controls are looked up from the CoM velocity at reaction start in a
:class:`~pushlab.search.controls.ControlTable` (``table``) or given explicitly
(``controls``); pushes toward the left are served by mirroring the velocity (V).

Status: a prototype (issue 4 open). The single-support phase now keeps the stance foot
flat (CoP and ankle torques inside the rear foot) and the swing leg is servoed in the
world, but the stance foot still slides outward and yaws during swing, and Phase 2 does
not stop the body (the trunk pitches over the front foot); no push direction has a
single-step success region yet.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pushlab.control.ankle import StanceController, com_force
from pushlab.control.pcg import PcgRunner, PoseControlGraph, bind_pose
from pushlab.control.planner import upright_pose
from pushlab.control.stepping import stepping_leg
from pushlab.control.support import clip_to_sole, force_for_cop, split_for_cop, support_torques
from pushlab.control.torso import heading_tilt, pelvis_yaw, stance_hip_torques
from pushlab.model import names as N
from pushlab.model.params import HumanoidParams
from pushlab.search.controls import ControlTable
from pushlab.sim.state import SimState

BETA2_S = 0.5
"""Swing hip and knee kp regain over this time after touchdown (IV-B)."""
GAMMA_MPS = 0.15
"""CoM speed below which the return to upright starts (IV-B)."""
BETA3_S = 0.5
"""Duration of the return to the planned upright pose (IV-B)."""
DAMPING_NSPM_PER_KG = 6.0
"""Phase 2 CoM damping, kd / M [1/s] (Eq. 1, damping term only)."""
STANCE_COP_MARGIN_M = 0.02
"""During swing the stance CoP is kept this far inside the rear foot (heel to toe joint):
asking for the CoP at the toe tip rolls the loaded foot onto its toes, where its few
contacts cannot hold the stance hip's yaw torque and the foot spins."""
SWING_TORQUE_NM = 120.0
"""Cap on the swing hip and knee torques during swing. The stance hip must return every
swing torque to the pelvis (:func:`pushlab.control.torso.stance_hip_torques`); a full
strength kick (250 N*m on a PCG pose change) saturates it and the reaction shoves the
stance foot along the floor."""
PCG_DIR = Path(__file__).resolve().parents[2] / "configs" / "pcg"


class SteppingStrategy(StanceController):
    """The single-step controller; ``steps=2`` makes it the double-step controller."""

    name = "single-step"
    in_place = False

    def __init__(self, q_stance: np.ndarray, controls: tuple[float, float] | None = None,
                 table: str | None = None, pcg: str = "single_step", steps: int = 1,
                 params: HumanoidParams | None = None) -> None:
        super().__init__(q_stance)
        self.graph = PoseControlGraph.load(PCG_DIR / f"{pcg}.yaml")
        if (controls is None) == (table is None):
            raise ValueError("a stepping strategy needs exactly one of controls=(θs, θl) or table=PATH")
        self.fixed_controls = controls
        self.table = None if table is None else ControlTable.load(table)
        self.steps = steps
        self.params = params or HumanoidParams()
        self.swing: str | None = None
        self.runner: PcgRunner | None = None
        self.controls = (0.0, 0.0)
        self.targets = self.q_desired.copy()
        self.touchdown_s = 0.0
        self.upright_start_s = 0.0
        self.upright_from = self.q_desired.copy()
        self.upright_to = self.q_desired.copy()
        self.steps_done = 0
        self.airborne = False
        self.yaw = 0.0
        self.pelvis_pitch = 0.0
        self._gain_joints = np.zeros(0, dtype=int)

    # -- phase bookkeeping ----------------------------------------------------------------
    def reset(self, state: SimState) -> None:
        """Remember the quiescent pelvis pitch: the swing phase holds the pelvis there
        (holding it at zero pitch would start every step with a hip extension burst that
        shoves the body forward and slides the stance foot)."""
        self.pelvis_pitch = heading_tilt(state, state.ix.pelvis_body)[0]

    def activate(self, state: SimState) -> None:
        self.active = True
        v = state.com_vel[:2].copy()
        self.swing = stepping_leg(v, state.foot_position(0)[:2], state.foot_position(1)[:2])
        self.controls = self._lookup(v)
        self.yaw = pelvis_yaw(state)
        self._start_swing(state)
        self._events.append(("step_plan", {"swing": self.swing, "com_vel_mps": v.tolist(),
                                           "controls_rad": list(self.controls)}))

    def _lookup(self, com_vel_xy: np.ndarray) -> tuple[float, float]:
        if self.table is not None:
            return self.table.lookup(com_vel_xy)
        theta_s, theta_l = self.fixed_controls  # type: ignore[misc]
        return float(theta_s), float(theta_l)

    def _start_swing(self, state: SimState) -> None:
        self.runner = PcgRunner(self.graph)
        self.runner.start(state.time_s)
        self.airborne = False
        self._phase = f"swing-{self.swing}"
        idx = state.ix.joint_index
        self._gain_joints = np.array([idx(N.side_name(self.swing, j)) for j in
                                      ("hip_flex", "hip_abd", "hip_rot", "knee")])

    def _swing_down(self, state: SimState) -> bool:
        """The swing foot touches the ground after having been in the air this swing."""
        down = state.feet_in_contact[0 if self.swing == "left" else 1]
        self.airborne = self.airborne or not down
        return self.airborne and down

    def _advance(self, state: SimState) -> None:
        speed = float(np.linalg.norm(state.com_vel[:2]))
        if self.runner is not None and not self.runner.finished:
            if self.runner.update(state.time_s, self._swing_down(state), speed):
                self._events.append(("pcg", {"state": self.runner.current or "end"}))
            if self.runner.finished:
                self._touchdown(state)
            return
        if self._phase == "damp" and speed < GAMMA_MPS:
            self._start_upright(state)

    def _touchdown(self, state: SimState) -> None:
        side = 0 if self.swing == "left" else 1
        self.steps_done += 1
        self._events.append(("touchdown", {"side": self.swing, "step": self.steps_done,
                                           "position_m": state.foot_position(side).tolist()}))
        self.touchdown_s = state.time_s
        if self.steps_done < self.steps:
            self.swing = "left" if self.swing == "right" else "right"
            self.controls = self._trailing_controls(state)
            self._start_swing(state)
            return
        self._phase = "damp"
        self.runner = None

    def _trailing_controls(self, state: SimState) -> tuple[float, float]:
        """Double step: aim the trailing foot next to the stepping foot (no extra search)."""
        return (0.0, 0.0)

    def _start_upright(self, state: SimState) -> None:
        ankles = np.array([state.foot_position(0), state.foot_position(1)])
        yaw = np.array([np.arctan2(state.data.xmat[b][3], state.data.xmat[b][0])
                        for b in state.ix.foot_body])
        base = dict(zip(N.JOINT_NAMES, self.q_desired, strict=True))
        pose = upright_pose(self.params, ankles, yaw, base)
        self.upright_from = self.targets.copy()
        self.upright_to = np.array([pose.joints[n] for n in N.JOINT_NAMES])
        self.upright_start_s = state.time_s
        self._phase = "upright"
        self._events.append(("upright", {}))

    # -- torques --------------------------------------------------------------------------
    def torques(self, state: SimState) -> np.ndarray:
        if not self.active:
            return super().torques(state)
        self._advance(state)
        ix = state.ix
        kp = ix.kp.copy()
        if self.runner is not None and not self.runner.finished:
            st = self.runner.state()
            self.targets = self._swing_targets(st.pose if st else {}, state)
        elif self._phase == "upright":
            frac = min(1.0, (state.time_s - self.upright_start_s) / BETA3_S)
            self.targets = (1 - frac) * self.upright_from + frac * self.upright_to
        if self._phase in ("damp", "upright"):
            ramp = min(1.0, (state.time_s - self.touchdown_s) / BETA2_S)
            kp[self._gain_joints] *= ramp
        tau = (kp * (self.targets - state.q) - ix.kd * state.qdot)
        if self._phase.startswith("swing"):
            stance_only = (self.swing == "right", self.swing == "left")
            stance = "left" if self.swing == "right" else "right"
            cop = clip_to_sole(state, N.SIDES.index(stance), state.com[:2],
                               STANCE_COP_MARGIN_M, state.ix.sole_mtp_x_m)
            split = split_for_cop(state, cop, feet_down=stance_only)
            tau = tau + support_torques(state, split, np.zeros(2))
            tau[self._gain_joints] = np.clip(tau[self._gain_joints], -SWING_TORQUE_NM, SWING_TORQUE_NM)
            tau = _hold_foot_flat(state, tau, stance)
            return stance_hip_torques(state, tau, stance, self.yaw, self.pelvis_pitch)
        mass = ix.total_mass_kg
        f = com_force(state.com, state.com_vel, state.com, 0.0, DAMPING_NSPM_PER_KG * mass)
        split = split_for_cop(state, state.com[:2] - f * state.com[2] / (mass * 9.81))
        return tau + support_torques(state, split, force_for_cop(state, split.cop_xy))

    def _swing_targets(self, pose: dict[str, float], state: SimState) -> np.ndarray:
        """PCG pose plus controls, the swing leg servoed in the world (FIELD-NOTES).

        Departure from IV-A (joint-space poses): the swing hip's flexion and abduction
        (PCG value plus c) are the thigh's angles from vertical in the heading frame, so
        the pelvis's pitch and roll are added back; the swing ankle's flexion is the
        sole's pitch from level (0 keeps it level) and its inversion keeps it level.
        The foot then lands where c points whatever the pelvis does, and flat.
        """
        targets = self.q_desired.copy()
        bound = bind_pose(pose, self.swing)
        theta_s, theta_l = self.controls
        for name, value in bound.items():
            targets[N.JOINT_NAMES.index(name)] = value
        side = self.swing
        sign = 1.0 if side == "left" else -1.0
        idx = state.ix.joint_index
        hip_flex, hip_abd = idx(N.side_name(side, "hip_flex")), idx(N.side_name(side, "hip_abd"))
        ankle_flex, ankle_inv = idx(N.side_name(side, "ankle_flex")), idx(N.side_name(side, "ankle_inv"))
        pitch, roll = heading_tilt(state, state.ix.pelvis_body)
        targets[hip_flex] += theta_s + pitch
        targets[hip_abd] += theta_l - sign * roll
        foot_pitch, foot_roll = heading_tilt(state, state.ix.foot_body[N.SIDES.index(side)])
        foot_pose = pose.get("swing_ankle_flex", 0.0)
        targets[ankle_flex] = state.q[ankle_flex] - foot_pitch + foot_pose
        targets[ankle_inv] = state.q[ankle_inv] + sign * foot_roll
        return targets

def _hold_foot_flat(state: SimState, tau: np.ndarray, side: str) -> np.ndarray:
    """Clip the stance ankle's torques to those the floor reacts with the CoP inside the
    rear foot (STANCE_COP_MARGIN_M inside heel, toe joint and edges) when the foot carries
    the body's weight: the ZMP condition of a flat foot in single support. Beyond it the
    posture PD on the ankle (the body pitching over the foot) would roll the foot onto
    its toes or edge. (The measured load is no basis: it dips while the swing leg lifts,
    and a limit that follows it lets the stance leg go slack.)"""
    ix = state.ix
    load = ix.total_mass_kg * ix.gravity_mps2
    m = STANCE_COP_MARGIN_M
    out = tau.copy()
    flex = ix.joint_index(N.side_name(side, "ankle_flex"))
    inv = ix.joint_index(N.side_name(side, "ankle_inv"))
    out[flex] = np.clip(tau[flex], load * (ix.sole_heel_x_m + m), load * (ix.sole_mtp_x_m - m))
    half = load * (ix.sole_half_width_m - m)
    out[inv] = np.clip(tau[inv], -half, half)
    return out
