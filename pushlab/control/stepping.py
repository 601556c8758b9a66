"""Single- and double-step recovery (paper IV-A, IV-B) on a pose control graph.

Phase 1, change of support: at reaction start the unloaded leg is chosen
(:func:`stepping_leg`) and the PCG (``configs/pcg``) drives it
through its poses, with the controls c = (θs, θl) added to the swing hip's flexion and
abduction. The stance leg carries the body (ground-reaction mapping, CoP under the CoM,
clipped to the stance sole). Phase 2, on touchdown: the swing hip and knee kp drop to
zero and regain linearly over β2 = 0.5 s, and the CoM velocity is damped (Eq. 1 with the
damping term only). Phase 3, once the CoM is slower than γ = 0.15 m/s: the kinematic
planner computes the upright pose over the current feet (straight knees); the joint
targets blend into it over β3 = 0.5 s while the CoM is carried to its pelvis position
(UPRIGHT_OMEGA_RADPS).
Double step: once Phase 2 has slowed the CoM below γ, the CoM is shifted over the front
foot and the trailing foot is brought next to it by the trailing graph
(``configs/pcg/trailing_step.yaml``, :mod:`pushlab.control.trailing_step`); its touchdown
starts a second Phase 2, then Phase 3. The paper's IV intro ("brings the trailing foot
next to the stepping foot when returning to the upright posture") read as after the
momentum is gone. When at the first touchdown the capture point already lies outside
both feet, so that Phase 2 cannot stop the CoM, the second step is a catch instead: the
trailing foot is unloaded and swung at once to the capture point predicted for its
landing (:mod:`pushlab.control.catch_step`, ``configs/pcg/catch_step.yaml``). (A second
swing straight after every first touchdown, an earlier reading, left the body on one
foot at 0.8 m/s and failed in every cell.)

Controls are looked up from the CoM velocity at reaction start in a
:class:`~pushlab.control.tables.ControlTable` (``table``) or given explicitly
(``controls``); pushes toward the left are served by mirroring the velocity (V).

Departures (each documented at its constant or method): the PCG has a "reach" state
that keeps the knee bent while the thigh swings forward; in the first step the arms
swing against the legs (ARM_SWING_GAIN; the paper does not say what its arms do); during
swing the stance hip's yaw torque is capped near what a foot on its toes can hold and the
rest goes to the waist (:func:`pushlab.control.torso.support_hip_torques`); with both
feet down, Phases 2 and 3 are solved as inverse dynamics with the feet as contacts
(:mod:`pushlab.control.contact_qp`): the CoM acceleration of Eq. 1 (and a height hold),
the pelvis held in the world (IV-B's joint-space PD let the trunk pitch over the front
foot and carry the CoM past it) and the joint targets as the lowest task, both soles
servoed level; Phase 3 moves the CoM to the planner's pelvis position with a CoM spring
as well as blending the joint angles. With one foot down (a foot still in the air at
touchdown, or lifted after it) the CoP goes under that foot by the static mapping, except
in the double step: from its first touchdown on the QP holds both feet whatever the
contact sensor says (a lightly loaded foot flickers out of contact, and the static
mapping then left it unloaded to be dragged or lifted: backward at 28-34 kg m/s the
trailing foot left the floor in Phase 2, a third step).

Measured: README "Stepping". Tried and removed: an anticipatory load shift before the
lift (0.05-0.1 s halved the sideways CoM speed at touchdown but cost step time and
recovered fewer cells on forward grids).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pushlab.control import catch_step as catch
from pushlab.control import trailing_step as trailing
from pushlab.control.ankle import StanceController, com_force
from pushlab.control.contact_qp import WholeBodyGoal, double_support_torques
from pushlab.control.pcg import PcgRunner, PoseControlGraph, bind_pose
from pushlab.control.planner import upright_pose
from pushlab.control.ramp import ramp
from pushlab.control.support import (
    clip_to_sole,
    cop_for_force,
    force_for_cop,
    split_for_cop,
    support_torques,
)
from pushlab.control.tables import ControlTable
from pushlab.control.torso import (
    body_yaw,
    heading_tilt,
    pelvis_yaw,
    stance_hip_torques,
    support_hip_torques,
)
from pushlab.model import names as N
from pushlab.model.params import HumanoidParams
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
DAMP_MIN_SHARE = 0.0
"""Phases 2-3 by the static mapping (one foot down, or no QP solution) may unload either
foot (the in-place strategies keep 0.15 on each): the damping CoP must reach the front
foot's far edge, and a forced share on the trailing foot pulls it back toward that foot."""
HOLD_MIN_SHARE = 0.05
"""Each hip takes at least this share of the Phase 2 pelvis hold, so an unloaded hip is
not left to its stance-pose PD (which drags the trailing foot forward)."""
DOUBLE_SUPPORT_KP = np.array([1200.0, 1200.0, 300.0])
"""Phase 2-3 pelvis hold stiffness (roll, pitch, yaw) of the static mapping: after
touchdown a stiff roll hold no longer pushes a lone stance foot outward, and the soft
single-support roll let the pelvis sag ~25° over the front leg (trunk past the 20°
limit). The waist takes no yaw then, so it untwists."""
LEVEL_FEET_PHASES = ("damp", "shift", "upright")
"""Phases in which both ankles servo their soles level in the world. In Phase 3 the servo
takes the place of the planner's ankle angles (:mod:`pushlab.control.planner`), which
level the soles for the feet as they were at the switch; blending to those instead, the
38-push probe set's double step recovered 24 pushes instead of 27 (single step: 34 both,
with the single-step table then shipped)."""
HEIGHT_OMEGA_RADPS = 3.0
"""Phases 2-3 with both feet down hold the CoM at its touchdown height with a critically
damped spring of this natural frequency (the static mapping left the height to the
joint PD, and the splayed legs sagged)."""
UPRIGHT_OMEGA_RADPS = 2.0
"""Phase 3: besides the joint targets' β3 blend into the planned pose (IV-B), the pelvis
hold, level feet and a critically damped CoM spring (Eq. 1 with kp = M ω², kd = 2 M ω)
carry the CoM from where Phase 2 stopped it to the planner's pelvis position (moving
goal, over β3). Blending the angles alone, by the static mapping, straightened the front
knee and drove the CoM back at 0.4 m/s with nothing to stop it; under the contact QP the
blend is a posture task below the CoM and pelvis tasks (README "Stepping")."""
ARM_SWING_GAIN = 1.0
"""First step: each shoulder's flexion target moves opposite to its own side's hip, by
this many radians per radian the swing hip has flexed from the stance pose (stance-side
arm forward, swing-side arm back), as in human gait. The swinging leg's angular momentum
about the vertical otherwise goes into the stance foot, which is on its toes: forward at
58 kg m/s it spun 60° and slid 0.26 m outward, a second (stepped) landing. Measured on
forward (θs, θl) grids at 0.05 rad (81 cells each): 60 kg m/s, 0 cells recovered without
the arms, 4 at gain 0.5, 8 at 1.0, 6 at 1.5; at 1.0, 3 of 42 at 66 and 2 of 63 at 72."""
TRAILING_PCG = "trailing_step"
"""The double step's second pass: ``configs/pcg/<name>.yaml``."""
CATCH_PCG = "catch_step"
"""The same pass taken at once when Phase 2 cannot stop the CoM (:mod:`catch_step`)."""
PCG_DIR = Path(__file__).resolve().parents[2] / "configs" / "pcg"
TABLE_STRATEGIES = ("single-step", "double-step")
"""The stepping strategies whose first step's controls come from a control table, by
number of steps (one, two): the ones ``pushlab search-steps`` and ``pushlab refine`` make
tables for."""
STEPPING_CONTROL_PERIOD_S = 0.002
"""The control period while a step is being taken, from the reaction to BETA3_S into
Phase 3 (500 Hz; the model's 100 Hz after, :mod:`pushlab.sim.servo`). The swing's world-frame hip
servo, its torque cap and the β2-ramped gains are not the joint PD the servo holds with:
``mixed``'s Table I maxima were 69.4 / 70.0 / 50.6 kg m/s at 2 ms, 65.6 / 64.4 / 43.8 at
5 ms and 39.4 / 66.9 / 41.9 at 10 ms against 71.9 / 70.0 / 50.6 at 1 ms
(docs/performance.md)."""


class SteppingStrategy(StanceController):
    """The single-step controller; ``steps=2`` makes it the double-step controller."""

    name = "single-step"
    in_place = False
    searched = True
    """The first step's controls come from a search (table or fixed); False for a
    subclass that aims its first step itself (:mod:`pushlab.control.crossover_step`)."""

    def __init__(self, q_stance: np.ndarray, controls: tuple[float, float] | None = None,
                 table: str | None = None, pcg: str = "single_step", steps: int = 1,
                 params: HumanoidParams | None = None,
                 arm_swing_gain: float = ARM_SWING_GAIN) -> None:
        if steps not in (1, 2):
            raise ValueError(f"a stepping strategy takes 1 or 2 steps, got {steps}")
        super().__init__(q_stance)
        self.arm_swing_gain = float(arm_swing_gain)
        self.graph = PoseControlGraph.load(PCG_DIR / f"{pcg}.yaml")
        self.trailing_graph: PoseControlGraph | None = None
        self.catch_graph: PoseControlGraph | None = None
        self.trailing_lift_s = self.catch_lift_s = 0.0
        if steps > 1:
            self.trailing_graph, self.trailing_lift_s = path_graph(TRAILING_PCG)
            self.catch_graph, self.catch_lift_s = path_graph(CATCH_PCG)
        self.catching = False
        if (controls is None) == (table is None):
            raise ValueError("a stepping strategy needs exactly one of controls=(θs, θl) or table=PATH")
        self.fixed_controls = controls
        self.table = None if table is None else ControlTable.load(table)
        self.steps = steps
        self.name = TABLE_STRATEGIES[steps - 1]
        self.required_steps = steps
        self.params = params or HumanoidParams()
        self.swing: str | None = None
        self.runner: PcgRunner | None = None
        self.controls = (0.0, 0.0)
        self.targets = self.q_desired.copy()
        self.touchdown_s = 0.0
        self.touchdown_com_z_m = 0.0
        self.standing_com_z_m = 0.0
        self.upright_start_s = 0.0
        self._upright_done_s = np.inf
        self._now_s = 0.0
        self.swing_base = self.q_desired.copy()
        self.upright_from = self.q_desired.copy()
        self.upright_to = self.q_desired.copy()
        self.com_from = np.zeros(2)
        self.com_to = np.zeros(2)
        self.steps_done = 0
        self.foot_path: trailing.FootPath | None = None
        self.airborne = False
        self.yaw = 0.0
        self.pelvis_pitch = 0.0
        self.swing_tilt = np.zeros(2)
        """(pitch, roll) [rad] added to the swing phase's pelvis hold (the quiescent pitch,
        level roll), which the stance hip realises: the multi-step controller's per-step
        regulation moves it (:mod:`pushlab.control.multi_step`)."""
        self._gain_joints = np.zeros(0, dtype=int)

    # -- phase bookkeeping ----------------------------------------------------------------
    def reset(self, state: SimState) -> None:
        """Remember the quiescent pelvis pitch: the swing phase holds the pelvis there
        (holding it at zero pitch would start every step with a hip extension burst that
        shoves the body forward and slides the stance foot); and the quiescent CoM height,
        which Phase 3 rises to after a trailing step (:data:`trailing_step.RISE_S`)."""
        self.pelvis_pitch = heading_tilt(state, state.ix.pelvis_body)[0]
        self.standing_com_z_m = float(state.com[2])

    def activate(self, state: SimState) -> None:
        self.active = True
        v = state.com_vel[:2].copy()
        self.swing = stepping_leg(v, state.foot_position(0)[:2], state.foot_position(1)[:2])
        self.controls = self._lookup(v)
        self.yaw = pelvis_yaw(state)
        self._start_swing(state)
        plan = {"swing": self.swing, "com_vel_mps": v.tolist()}
        if self.searched:
            plan["controls_rad"] = list(self.controls)
        self._events.append(("step_plan", plan))

    def _lookup(self, com_vel_xy: np.ndarray) -> tuple[float, float]:
        if self.table is not None:
            return self.table.lookup(com_vel_xy)
        theta_s, theta_l = self.fixed_controls  # type: ignore[misc]
        return float(theta_s), float(theta_l)

    def _start_swing(self, state: SimState) -> None:
        graph = self.graph
        if self.steps_done > 0:
            graph = self.catch_graph if self.catching else self.trailing_graph
        self.runner = PcgRunner(graph)
        self.runner.start(state.time_s)
        self.swing_base = self.q_desired.copy()
        if self.steps_done > 0:
            side = N.SIDES.index(self.swing)
            held = state.ix.leg_side != side
            self.swing_base[held] = state.q[held]
            if self.catching:
                duration_s = self.catch_lift_s
                aim = self._catch_aim(state, 1 - side, duration_s)
            else:
                duration_s = self.trailing_lift_s
                aim = trailing.trailing_aim(state, 1 - side, self.yaw)
            self.foot_path = trailing.FootPath(state.foot_position(side).copy(), aim,
                                               state.time_s, duration_s)
            self._events.append(("trailing_aim", {"position_m": aim.tolist(),
                                                  "catch": self.catching}))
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
        if (self._phase in ("damp", "upright") and self.steps_done == self.steps == 1
                and self._late_catch(state)):
            self.steps, self.catching = 2, True
            self._events.append(("catch", {"capture_point_m": catch.capture_point_xy(state).tolist()}))
            self._start_shift(state)
            return
        if self._phase == "damp" and self.steps_done < self.steps and (speed < GAMMA_MPS or self.catching):
            self._start_shift(state)
            return
        self._leave_double_support(state, speed)

    def _leave_double_support(self, state: SimState, speed_mps: float) -> None:
        """Phase 2's ends: Phase 3 once the CoM is slower than γ; after a shift, the next
        swing, on the other leg, holding :meth:`_next_heading_rad`."""
        if self._phase == "damp" and speed_mps < GAMMA_MPS:
            self._start_upright(state)
        if self._phase == "shift" and self._ready_to_lift(state):
            self.swing = N.other_side(self.swing)
            self.yaw = self._next_heading_rad(state)
            self._start_swing(state)

    def _next_heading_rad(self, state: SimState) -> float:
        """The heading the next swing holds: the pelvis's now."""
        return pelvis_yaw(state)

    def _late_catch(self, state: SimState) -> bool:
        """After a single step's touchdown, in Phase 2 or 3, until it fires: take a catch
        now (the trailing foot swung to the capture point), which makes the step a double
        one. Never for the paper's single step."""
        return False

    def _catch_aim(self, state: SimState, front: int, duration_s: float) -> np.ndarray:
        """Where the catch's trailing ankle goes [m] (xyz), ``duration_s`` before it lands."""
        return catch.catch_aim(state, front, duration_s, self.yaw)

    def _ready_to_lift(self, state: SimState) -> bool:
        front = self._front()
        if self.catching:  # _start_shift set upright_start_s to the catch's start
            return catch.ready_to_lift(state, front, self.upright_start_s)
        return trailing.ready_to_lift(state, front)

    def _start_shift(self, state: SimState) -> None:
        """Double step: carry the CoM over the front foot (:mod:`trailing_step`), or for a
        catch only unload the trailing foot (:mod:`catch_step`)."""
        self.com_from = state.com[:2].copy()
        self.com_to = trailing.shift_goal_xy(state, self._front())
        self.upright_start_s = state.time_s
        self._phase = "shift"
        self._events.append(("shift", {}))

    def _front(self) -> int:
        """The foot that stepped last (0 left, 1 right)."""
        return N.SIDES.index(self.swing)

    def _touchdown(self, state: SimState) -> None:
        side = 0 if self.swing == "left" else 1
        self.steps_done += 1
        self._events.append(("touchdown", {"side": self.swing, "step": self.steps_done,
                                           "position_m": state.foot_position(side).tolist()}))
        self.touchdown_s = state.time_s
        self.touchdown_com_z_m = float(state.com[2])
        self._phase = "damp"
        self.runner = None
        self.yaw = pelvis_yaw(state)
        if self.steps_done == 1 and self.steps > 1:
            self.catching = catch.needs_catch(state, side, self.catch_lift_s, self.yaw)
            if self.catching:
                self._events.append(("catch", {"capture_point_m": catch.capture_point_xy(state).tolist()}))
        held = ("knee", "ankle_flex", "ankle_inv")
        if self._path_driven_hips():
            held += ("hip_flex", "hip_abd", "hip_rot")
        legs = [state.ix.joint_index(N.side_name(side, j)) for side in N.SIDES for j in held]
        self.targets[legs] = state.q[legs]

    def _start_upright(self, state: SimState) -> None:
        ankles = np.array([state.foot_position(0), state.foot_position(1)])
        yaw = np.array([body_yaw(state, b) for b in state.ix.foot_body])
        base = dict(zip(N.JOINT_NAMES, self.q_desired, strict=True))
        pose = upright_pose(self.params, ankles, yaw, base)
        self.upright_from = self.targets.copy()
        self.upright_to = np.array([pose.joints[n] for n in N.JOINT_NAMES])
        self.com_from = state.com[:2].copy()
        self.com_to = pose.pelvis_pos_m[:2].copy()
        if self._centre_between_soles():
            self.com_to = 0.5 * (trailing.shift_goal_xy(state, 0) + trailing.shift_goal_xy(state, 1))
        self.upright_start_s = state.time_s
        self._upright_done_s = state.time_s + BETA3_S
        self._phase = "upright"
        self._events.append(("upright", {}))

    def _path_driven_hips(self) -> bool:
        """The swing hip that just landed followed a foot path, not its pose targets (the
        double step's second step), so its targets are held where it landed."""
        return self.steps_done > 1

    def _centre_between_soles(self) -> bool:
        """Phase 3 carries the CoM between the two rear soles' middles instead of to the
        planner's pelvis: after the double step's second step the feet stand side by side,
        and the planner's pelvis over the ankles is only 3 cm inside the QP's rear CoP
        limit."""
        return self.steps_done > 1

    @property
    def control_period_s(self) -> float | None:
        """STEPPING_CONTROL_PERIOD_S from the reaction until BETA3_S into Phase 3, then the
        model's period (before the reaction the loop's, :data:`pushlab.sim.servo.PUSH_CONTROL_PERIOD_S`)."""
        settled = self._phase == "upright" and self._upright_done_s <= self._now_s
        return STEPPING_CONTROL_PERIOD_S if self.active and not settled else None

    # -- torques --------------------------------------------------------------------------
    def torques(self, state: SimState) -> np.ndarray:
        self._now_s = state.time_s
        if not self.active:
            return super().torques(state)
        self._advance(state)
        ix = state.ix
        kp = ix.kp.copy()
        if self.runner is not None and not self.runner.finished:
            st = self.runner.state()
            self.targets = self._swing_targets(st.pose if st else {}, state)
        elif self._phase == "upright":
            frac = ramp(state.time_s, self.upright_start_s, BETA3_S)
            self.targets = (1 - frac) * self.upright_from + frac * self.upright_to
        elif self._phase == "shift":  # the legs' posture follows them: Phase 2's targets
            legs = ix.leg_side >= 0   # held the CoM back from the front foot
            self.targets[legs] = state.q[legs]
        if self._phase in ("damp", "shift", "upright"):
            kp[self._gain_joints] *= ramp(state.time_s, self.touchdown_s, BETA2_S)
        if self._phase in LEVEL_FEET_PHASES:
            self._level_feet(state)
        if self._phase.startswith("swing"):
            tau = kp * (self.targets - state.q) - ix.kd * state.qdot
            stance_only = (self.swing == "right", self.swing == "left")
            stance = N.other_side(self.swing)
            cop = clip_to_sole(state, N.SIDES.index(stance), self._stance_cop(state),
                               STANCE_COP_MARGIN_M, state.ix.sole_mtp_x_m)
            split = split_for_cop(state, cop, feet_down=stance_only)
            push = force_for_cop(state, split.cop_xy) if self.catching else np.zeros(2)
            tau = tau + support_torques(state, split, push)
            if self.catching and self.foot_path is not None:
                front = N.SIDES.index(stance)
                self.foot_path = catch.reaim(state, self.foot_path,
                                             lambda left_s: self._catch_aim(state, front, left_s))
            if self.foot_path is not None:
                hip = self._gain_joints[:3]
                tau[hip] = (trailing.foot_path_torques(state, N.SIDES.index(self.swing), self.foot_path, hip)
                            - ix.kd[hip] * state.qdot[hip])
            tau[self._gain_joints] = np.clip(tau[self._gain_joints], -SWING_TORQUE_NM, SWING_TORQUE_NM)
            tau = _hold_foot_flat(state, tau, stance)
            pitch, roll = self.pelvis_pitch + self.swing_tilt[0], float(self.swing_tilt[1])
            if self.steps_done == 0:
                return stance_hip_torques(state, tau, stance, self.yaw, pitch, roll)
            shares = (1.0, 0.0) if stance == "left" else (0.0, 1.0)
            return support_hip_torques(state, tau, shares, self.yaw, pitch, DOUBLE_SUPPORT_KP,
                                       yaw_cap_nm=trailing.STANCE_YAW_NM, roll_rad=roll)
        mass = ix.total_mass_kg
        damping = DAMPING_NSPM_PER_KG
        if self.catching and self.steps_done > 1:
            # kd = M ω puts the CoP at the capture point, so the CoM comes to rest there,
            # between the feet the catch straddled it with; 6 M /s stopped it by the rear
            # foot, outside their polygon (catch_step.OFFSET_M)
            damping = catch.omega_radps(state)
        f = com_force(state.com, state.com_vel, state.com, 0.0, damping * mass)
        if self._phase == "upright" or (self._phase == "shift" and not self.catching):
            duration = BETA3_S if self._phase == "upright" else trailing.SHIFT_S
            frac = ramp(state.time_s, self.upright_start_s, duration)
            goal = np.array([*((1 - frac) * self.com_from + frac * self.com_to), 0.0])
            w = UPRIGHT_OMEGA_RADPS if self._phase == "upright" else trailing.SHIFT_OMEGA_RADPS
            f = com_force(state.com, state.com_vel, goal, mass * w ** 2, 2.0 * mass * w)
        if all(state.feet_in_contact) or self.steps > 1:
            solution = double_support_torques(state, self._whole_body_goal(state, f / mass, kp))
            if solution is not None:
                return solution.torque_nm
        tau = kp * (self.targets - state.q) - ix.kd * state.qdot
        cop = cop_for_force(state, f)
        split = split_for_cop(state, cop, toe_x_m=ix.sole_mtp_x_m - STANCE_COP_MARGIN_M,
                              min_share=DAMP_MIN_SHARE)
        tau = tau + support_torques(state, split, force_for_cop(state, split.cop_xy))
        for side, share in zip(N.SIDES, split.share, strict=True):
            tau = _hold_foot_flat(state, tau, side, float(share))
        hold = np.maximum(split.share, HOLD_MIN_SHARE)
        return support_hip_torques(state, tau, (float(hold[0]), float(hold[1])),
                                   self.yaw, self.pelvis_pitch, DOUBLE_SUPPORT_KP, 0.0)

    def _stance_cop(self, state: SimState) -> np.ndarray:
        """The CoP of the swing phase: under the CoM for the first step (the body is to
        fall onto the swing foot); for the catch the front sole's point nearest the capture
        point, pushing the CoM (:mod:`catch_step`); for the quiet trailing step the ankle
        strategy's Eq. 1 on the stance foot, holding the CoM where the shift put it."""
        if self.steps_done == 0:
            return state.com[:2]
        if self.catching:
            return catch.stance_cop_xy(state, N.SIDES.index(N.other_side(self.swing)))
        mass = state.ix.total_mass_kg
        w = trailing.STANCE_OMEGA_RADPS
        return cop_for_force(state, com_force(state.com, state.com_vel, np.append(self.com_to, 0.0),
                                              mass * w * w, 2.0 * mass * w))

    def _whole_body_goal(self, state: SimState, com_acc_xy_mps2: np.ndarray,
                         kp: np.ndarray) -> WholeBodyGoal:
        """Phases 2-3 with both feet down (:mod:`pushlab.control.contact_qp`): the CoM
        acceleration of Eq. 1 with the height held at touchdown's (a critically damped
        spring at HEIGHT_OMEGA_RADPS; after a trailing step Phase 3 raises it to the
        quiescent height over trailing_step.RISE_S), the pelvis at the step's heading and
        quiescent pitch, and the posture PD on the joint targets at the kp regained so far
        (β2)."""
        w = HEIGHT_OMEGA_RADPS
        height_m = self.touchdown_com_z_m
        if self._phase == "upright" and self.steps_done > 1:
            frac = ramp(state.time_s, self.upright_start_s, trailing.RISE_S)
            height_m += frac * (self.standing_com_z_m - self.touchdown_com_z_m)
        acc_z = w * w * (height_m - state.com[2]) - 2.0 * w * state.com_vel[2]
        unload = None
        if self._phase == "shift":
            unload = 1 - self._front()
            acc_z = -2.0 * w * state.com_vel[2]
        return WholeBodyGoal(np.array([*com_acc_xy_mps2, acc_z]), self.yaw, self.pelvis_pitch,
                             self.targets, kp / state.ix.kp, unload)

    def _swing_targets(self, pose: dict[str, float], state: SimState) -> np.ndarray:
        """PCG pose plus controls, the swing leg servoed in the world (as in SIMBICON).

        Departure from IV-A (joint-space poses): the swing hip's flexion and abduction
        (PCG value plus c) are the thigh's angles from vertical in the heading frame, so
        the pelvis's pitch and roll are added back; the swing ankle's flexion is the
        sole's pitch from level (0 keeps it level) and its inversion keeps it level.
        The foot then lands where c points whatever the pelvis does, and flat. In the
        first step the arms swing against the legs (ARM_SWING_GAIN). The other joints keep
        the stance pose, or for the trailing step the angles they had at its lift (the
        stance pose's straight knee would hop the lunging body).
        """
        targets = self.swing_base.copy()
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
        if self.steps_done == 0:
            swing_arms(targets, state, side, state.q[hip_flex] - self.q_desired[hip_flex],
                       self.arm_swing_gain)
        return targets

    def _level_feet(self, state: SimState) -> None:
        """Phase 2: both ankles servo their soles level in the world (the stance pose's
        ankle angles would roll the inclined trailing leg's foot onto its toes)."""
        for k, (flex, inv) in enumerate(_ANKLE_JOINTS):
            sign = 1.0 if k == 0 else -1.0
            pitch, roll = heading_tilt(state, state.ix.foot_body[k])
            self.targets[flex] = state.q[flex] - pitch
            self.targets[inv] = state.q[inv] + sign * roll


_ANKLE_JOINTS = tuple((N.JOINT_NAMES.index(N.side_name(side, "ankle_flex")),
                       N.JOINT_NAMES.index(N.side_name(side, "ankle_inv"))) for side in N.SIDES)
"""(flexion, inversion) positions of the left and right ankles in the joint vectors."""


def stepping_leg(com_vel_xy: np.ndarray, left_foot_xy: np.ndarray,
                 right_foot_xy: np.ndarray) -> str:
    """The leg the push unloads: if ṗ · l >= 0, with l the load line from the right foot
    to the left foot (a push to the left), the right leg steps, otherwise the left."""
    load_line = np.asarray(left_foot_xy) - np.asarray(right_foot_xy)
    return "right" if float(np.dot(com_vel_xy, load_line)) >= 0.0 else "left"


def swing_arms(targets: np.ndarray, state: SimState, swing: str, swing_flex_rad: float,
               gain: float) -> None:
    """Move each shoulder's flexion target opposite to its own side's hip, by ``gain``
    radians per radian ``swing_flex_rad`` the swing hip has flexed (ARM_SWING_GAIN): the
    swing side's arm back, the other forward, as in human gait."""
    for arm_side, direction in ((swing, -1.0), (N.other_side(swing), 1.0)):
        shoulder = state.ix.joint_index(N.side_name(arm_side, "shoulder_flex"))
        targets[shoulder] += direction * gain * swing_flex_rad


def path_graph(name: str) -> tuple[PoseControlGraph, float]:
    """A graph whose swing hip follows a path (``configs/pcg/<name>.yaml``: the double
    step's second passes, the crossover) and its :func:`path_duration_s`."""
    graph = PoseControlGraph.load(PCG_DIR / f"{name}.yaml")
    return graph, path_duration_s(graph)


def path_duration_s(graph: PoseControlGraph) -> float:
    """The total duration of the states that end on time from the start on, which is the
    swing foot's path time in a graph whose swing hip follows a
    :class:`trailing_step.FootPath`; a start state that does not end on time is refused."""
    lift = graph.states[graph.start].until
    if "time_s" not in lift:
        raise ValueError(f"PCG {graph.name!r}: the start state must end on time_s (the "
                         f"swing foot's path duration), got {lift}")
    total, name, seen = 0.0, graph.start, set()
    while name is not None and name not in seen and "time_s" in graph.states[name].until:
        seen.add(name)
        total += float(graph.states[name].until["time_s"])
        name = graph.states[name].next
    return total


def _hold_foot_flat(state: SimState, tau: np.ndarray, side: str, share: float = 1.0) -> np.ndarray:
    """Clip the stance ankle's torques to those the floor reacts with the CoP inside the
    rear foot (STANCE_COP_MARGIN_M inside heel, toe joint and edges) when the foot carries
    the body's weight: the ZMP condition of a flat foot in single support. Beyond it the
    posture PD on the ankle (the body pitching over the foot) would roll the foot onto
    its toes or edge. (The measured load is no basis: it dips while the swing leg lifts,
    and a limit that follows it lets the stance leg go slack.)"""
    ix = state.ix
    load = share * ix.total_mass_kg * ix.gravity_mps2
    m = STANCE_COP_MARGIN_M
    out = tau.copy()
    flex = ix.joint_index(N.side_name(side, "ankle_flex"))
    inv = ix.joint_index(N.side_name(side, "ankle_inv"))
    out[flex] = np.clip(tau[flex], load * (ix.sole_heel_x_m + m), load * (ix.sole_mtp_x_m - m))
    half = load * (ix.sole_half_width_m - m)
    out[inv] = np.clip(tau[inv], -half, half)
    return out
