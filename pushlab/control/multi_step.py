"""Multi-step recovery by walking (paper IV-C, after Laszlo, van de Panne & Fiume 1996).

"Takes more than two steps to recover, with the number of steps being determined on the
fly. The final quiescent stance pose is similar to the starting pose" (IV). The walk:

- A cyclic pose control graph of one swing (``configs/pcg/walk.yaml``, the single step's
  swing poses with the stance knee held straight): its "place" state ends on the swing
  foot's contact and is a ``mirror`` state, so the same swing follows with the legs
  swapped (IV-A). The first swing leg is the one the push unloads
  (:func:`pushlab.control.stepping.stepping_leg`), its θs the double step's table's
  (FIRST_STEP_TABLE, paper V). Between two swings the trailing foot is unloaded as the
  double step's catch does it (:func:`pushlab.control.catch_step.ready_to_lift`).
- Foot placement (a departure: the paper's walker places its feet by its PCG and the
  regulation): every physics step of a swing the controls c = (θs, θl), but the first
  step's θs, point the swing thigh, in the heading frame, from its hip at an ankle aim
  (:meth:`MultiStepStrategy._walk_aim`): the LIPM capture point predicted for the landing
  (the CoP at the stance sole's point nearest it, :mod:`catch_step`), catch_step.OFFSET_M
  outward and BEYOND_M further along the walk, within STEP_REACH_M of the stance sole and
  never across it (MIN_WIDTH_M). A capture point beyond reach leaves the body moving, and
  another step follows: the number of steps is decided online.
- The walking direction is the CoM velocity's at reaction start (measured, never the
  push). Once the CoM's speed along it is below γ = 0.15 m/s at a touchdown (IV-C), the
  next steps are closing steps (:meth:`MultiStepStrategy._closing_aim`: beside the stance
  foot, the soles straddling the capture point), until one leaves the capture point
  STOP_MARGIN_M inside the rear soles; then the single step's Phases 2 and 3 (IV-B, the
  contact QP of :mod:`pushlab.control.contact_qp`) bring the body to rest upright, the
  feet side by side (SIDE_BY_SIDE_M); so does a push that leaves the capture point that
  far inside at reaction start, with no step (at 10 kg m/s the walk fell in four of the
  paper's five directions, all but forward). The first step's θl is the aim's too: the table's
  beyond its samples (-0.54 rad at 85 kg m/s forward) swung the foot under the midline and
  the walk fell sideways, and θl = 0 let a 10 kg m/s push's first step land 0.23 m
  inward (forward 10/30/60/85 kg m/s: 4 of 4 recovered with the aim's θl, 3 with 0).
- Regulation (IV-C): the regulation variables are the torso (thorax) up-vector's
  components along the walking direction and to its left, less the quiescent stance's,
  read at each touchdown. The controls are the stance hip's pitch and roll targets, i.e.
  the pelvis orientation the stance hip holds in the world during the swing (the SIMBICON
  practice: the stance hip takes what the torso and swing hip leave). Once per step, at the swing's
  start, a step-to-step linear model RV(u) ≈ RV(u_0) + B (u - u_0) is fit by preview
  simulations (:func:`fit_step_model`: the swing simulated to its touchdown on copies of
  the MjData state with a copy of this controller, at u_0 and at u_0 + δ along each
  control), and the controls are set to reach RV_n = α RV_{n-1}, α = 0.9, from RV_0 the
  up-vector at reaction start (:func:`solve_controls`), within PITCH_LIMIT_RAD and
  ROLL_LIMIT_RAD. Measured effect: README "Multi-step".
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.spatial import ConvexHull

from pushlab.control import catch_step as catch
from pushlab.control import trailing_step as trailing
from pushlab.control.pcg import PcgRunner
from pushlab.control.single_step import default_table
from pushlab.control.stepping import GAMMA_MPS, SteppingStrategy
from pushlab.control.torso import pelvis_yaw
from pushlab.model import names as N
from pushlab.model.params import HumanoidParams
from pushlab.sim import queries as Q
from pushlab.sim import servo
from pushlab.sim.loop import held_steps, next_control_step
from pushlab.sim.state import SimState

WALK_PCG = "walk"
"""The walk's cyclic pose control graph: ``configs/pcg/<name>.yaml``."""
FIRST_STEP_TABLE = "double-step"
"""The first step's controls: the double step's shipped table (paper V), on the walk graph."""
ALPHA = 0.9
"""Up-vector target decay per step, RV_n = α RV_{n-1} (IV-C, "we set α = 0.9")."""
SWING_S = 0.3
"""The swing's nominal duration: the capture point the foot is aimed at is predicted for
this long after the swing's start (walk.yaml's timed states take 0.2 s)."""
STEP_REACH_M = 0.6
"""A walking step's rear sole centre lands at most this far ahead of (or behind) the
stance sole's along the heading, and as far to the side."""
MIN_WIDTH_M = 0.3
"""The swing sole's centre is aimed at least this far to its own side of the stance
sole's (across the heading): the legs never cross (the crossover is another strategy),
and the feet land apart even though the thigh lags its aim (forward 40 kg m/s: with 0.2
the steps landed 0.18 m apart, the CoM crossed over the stance foot and fell sideways;
with 0.3 it recovers, and 85 still does)."""
STOP_MARGIN_M = 0.03
"""The walk ends (Phases 2 and 3) after a closing step whose touchdown leaves the capture
point at least this far inside the rear soles' polygon (:func:`rear_soles_inside_m`, the
region the contact QP puts the CoP in); otherwise another closing step follows. With
the whole soles' polygon instead, forward at 85 kg m/s the capture point lay 0.03 m
inside it, over the toes, and Phase 2 folded the trunk forward (the waist to 1.2 rad)
for the momentum the CoP could not give."""
SIDE_BY_SIDE_M = (0.2, 0.2, 0.6)
"""The walk ends only with the feet side by side (:meth:`MultiStepStrategy._side_by_side`):
at most 0.2 m apart along the heading, 0.2-0.6 m across it (the quiescent stance is
0.38 m wide). Forward at 85 kg m/s a closing step that landed 0.44 m ahead and 0.64 m
beside the other foot handed Phase 3 a stance it could not stand in (a foot lifted)."""
BEYOND_M = 0.1
"""The aim lies this far past the capture point along the walk."""
PREVIEW_DELTA_RAD = 0.05
"""The control perturbation δ of the preview fit [rad] (about 3°: the response stays
linear, and it moves the up-vector well above the contact noise)."""
PREVIEW_MAX_S = 0.8
"""A preview ends at the swing foot's touchdown or after this long (the walk's swings
land 0.2-0.5 s after they lift)."""
PITCH_LIMIT_RAD = 0.05
ROLL_LIMIT_RAD = 0.05
"""The controls' bound: the pelvis is held at most this far from its quiescent pitch and
from level roll."""


@dataclass(frozen=True)
class StepModel:
    """RV ≈ rv0 + B (u - u0): the step-to-step linear model of one swing (module docstring)."""

    u0: np.ndarray
    rv0: np.ndarray
    gain: np.ndarray
    """B, (2, 2): d RV / d u."""


def fit_step_model(outcome: Callable[[np.ndarray], np.ndarray], u0: np.ndarray,
                   delta: float = PREVIEW_DELTA_RAD) -> StepModel:
    """Fit RV(u) ≈ RV(u0) + B (u - u0) from len(u0) + 1 evaluations of ``outcome`` (the
    RV a preview with controls u ends the step with): at u0 and at u0 + δ e_i (forward
    differences, Laszlo et al.'s local linear model)."""
    u0 = np.asarray(u0, dtype=float)
    rv0 = np.asarray(outcome(u0), dtype=float)
    cols = [(np.asarray(outcome(u0 + delta * e), dtype=float) - rv0) / delta for e in np.eye(len(u0))]
    return StepModel(u0, rv0, np.column_stack(cols))


def solve_controls(model: StepModel, rv_target: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """The controls the model says reach ``rv_target`` (least squares, so a singular B
    moves only what it can), clipped to ±``limit``."""
    du = np.linalg.lstsq(model.gain, np.asarray(rv_target) - model.rv0, rcond=None)[0]
    return np.clip(model.u0 + du, -limit, limit)


def up_vector_rv(state: SimState, walk_xy: np.ndarray, quiescent_xy: np.ndarray) -> np.ndarray:
    """The regulation variables: the thorax up-vector's horizontal part less the quiescent
    stance's (``quiescent_xy``), its components along the walking direction ``walk_xy``
    (unit) and to its left."""
    up = state.data.xmat[state.ix.thorax_body].reshape(3, 3)[:2, 2] - quiescent_xy
    left = np.array([-walk_xy[1], walk_xy[0]])
    return np.array([up @ walk_xy, up @ left])


class MultiStepStrategy(SteppingStrategy):
    """The walk of the module docstring: steps until the CoM is slow along the walking
    direction, a closing step beside the stance foot, then Phases 2 and 3 (IV-B)."""

    name = "multi-step"

    def __init__(self, q_stance: np.ndarray, params: HumanoidParams | None = None,
                 regulate: bool = False, table: str | None = None) -> None:
        super().__init__(q_stance, table=table or str(default_table(FIRST_STEP_TABLE)),
                         pcg=WALK_PCG, steps=2, params=params)
        self.name = "multi-step-regulated" if regulate else "multi-step"
        self.required_steps = None
        self.regulate = regulate
        """Fit the step model and set the controls each step (IV-C's regulation, the
        ``multi-step-regulated`` strategy); False (``multi-step``): the controls stay 0,
        the pelvis held at its quiescent pitch, level (README "Multi-step": the
        regulation recovered fewer pushes)."""
        self.walk_xy = np.array([1.0, 0.0])
        self.rv_target = np.zeros(2)
        self.quiescent_up_xy = np.zeros(2)
        self.closing = False
        self.previewing = False
        self.heading_rad = 0.0
        """The feet's and the pelvis hold's heading: the pelvis's at reaction start (the
        walk keeps the body's facing; sideways it is a side-step)."""
        self.first_theta_s = 0.0
        """The first step's θs: the double step's table's (paper V)."""
        self.place_flex_rad = self.graph.states["place"].pose["swing_hip_flex"]

    def reset(self, state: SimState) -> None:
        """Also remember the quiescent thorax up-vector, the regulation variables' zero."""
        super().reset(state)
        self.quiescent_up_xy = state.data.xmat[state.ix.thorax_body].reshape(3, 3)[:2, 2].copy()

    def activate(self, state: SimState) -> None:
        """Walk along the CoM velocity (RV_0 is the up-vector now), or take no step if
        the capture point already lies STOP_MARGIN_M inside the rear soles: Phases 2 and
        3 at once, as after a walk."""
        v = state.com_vel[:2]
        speed = float(np.linalg.norm(v))
        if speed > 1e-6:
            self.walk_xy = v / speed
        self.rv_target = up_vector_rv(state, self.walk_xy, self.quiescent_up_xy)
        self.heading_rad = self.yaw = pelvis_yaw(state)
        inside_m = rear_soles_inside_m(state, catch.capture_point_xy(state))
        if inside_m >= STOP_MARGIN_M:
            self.active, self._phase = True, "damp"
            self.touchdown_s, self.touchdown_com_z_m = state.time_s, float(state.com[2])
            self._events.append(("walk_end", {"com_speed_along_mps": speed,
                                              "capture_point_inside_m": inside_m}))
            return
        super().activate(state)
        self.first_theta_s = self.controls[0]


    def _start_swing(self, state: SimState) -> None:
        """The walk graph from its start for the swing leg, regulated (module docstring)."""
        self.runner = PcgRunner(self.graph)
        self.runner.start(state.time_s)
        self.swing_base = self.q_desired.copy()
        self.foot_path = None
        self.airborne = False
        self.swing_start_s = state.time_s
        self._phase = f"swing-{self.swing}"
        idx = state.ix.joint_index
        self._gain_joints = np.array([idx(N.side_name(self.swing, j)) for j in
                                      ("hip_flex", "hip_abd", "hip_rot", "knee")])
        if self.steps_done > 0:
            self.controls = self._aim_controls(state)
        if self.regulate and not self.previewing:
            self._regulate(state)

    def torques(self, state: SimState) -> np.ndarray:
        """The stepping torques, the swing hip's controls first aimed at the landing."""
        if self.active and self._phase.startswith("swing"):
            theta_s, theta_l = self._aim_controls(state)
            self.controls = (self.first_theta_s if self.steps_done == 0 else theta_s, theta_l)
        return super().torques(state)

    def _aim_controls(self, state: SimState) -> tuple[float, float]:
        """c = (θs, θl) that point the swing thigh from its hip at the walk's ankle aim
        (:meth:`_walk_aim`), or the closing step's (trailing_step.trailing_aim)."""
        stance = 1 - N.SIDES.index(self.swing)
        if self.closing:
            return self._thigh_controls(state, stance, self._closing_aim(state, stance))
        return self._thigh_controls(state, stance, self._walk_aim(state, stance))

    def _walk_aim(self, state: SimState, stance: int) -> np.ndarray:
        """The ankle aim [m] (xyz): the rear sole's centre catch_step.OFFSET_M outward of
        the capture point predicted for the landing (the CoP held at the stance sole's
        point nearest it), BEYOND_M further along the walk, within STEP_REACH_M of the
        stance sole along the heading and at least MIN_WIDTH_M to its own side."""
        left_s = max(0.0, self.swing_start_s + SWING_S - state.time_s)
        ahead, outward = trailing.heading_axes(stance, self.heading_rad)
        xi = catch.predicted_capture_point_xy(state, catch.stance_cop_xy(state, stance), left_s)
        stance_sole = trailing.shift_goal_xy(state, stance)
        rel = xi + catch.OFFSET_M * outward + BEYOND_M * self.walk_xy - stance_sole
        along = float(np.clip(rel @ ahead, -STEP_REACH_M, STEP_REACH_M))
        side = float(np.clip(rel @ outward, MIN_WIDTH_M, STEP_REACH_M))
        return catch.ankle_for_sole_centre(state, stance_sole + along * ahead + side * outward, ahead, stance)

    def _side_by_side(self, state: SimState) -> bool:
        """The feet stand as in the quiescent stance: at most SIDE_BY_SIDE_M[0] apart
        along the heading, and SIDE_BY_SIDE_M[1] to SIDE_BY_SIDE_M[2] across it."""
        ahead, outward = trailing.heading_axes(0, self.heading_rad)
        apart = state.foot_position(1)[:2] - state.foot_position(0)[:2]
        along_m, across_m = abs(float(apart @ ahead)), float(apart @ outward)
        return along_m <= SIDE_BY_SIDE_M[0] and SIDE_BY_SIDE_M[1] <= across_m <= SIDE_BY_SIDE_M[2]

    def _closing_aim(self, state: SimState, stance: int) -> np.ndarray:
        """The closing step's ankle aim [m] (xyz): beside the stance ankle on the swing
        side, trailing_step.WIDTH_M or catch_step.OFFSET_M outward of the capture point if
        that is further, and along the heading where the two rear soles' middles straddle
        the point BEYOND_M past the capture point along the walk (at most STEP_REACH_M
        from level)."""
        ahead, outward = trailing.heading_axes(stance, self.heading_rad)
        stance_sole = trailing.shift_goal_xy(state, stance)
        xi = catch.capture_point_xy(state) + BEYOND_M * self.walk_xy - stance_sole
        along = float(np.clip(2.0 * float(xi @ ahead), -STEP_REACH_M, STEP_REACH_M))
        side = float(np.clip(float(xi @ outward) + catch.OFFSET_M, trailing.WIDTH_M, STEP_REACH_M))
        ankle = state.foot_position(stance)
        return np.append(ankle[:2] + side * outward + along * ahead, ankle[2])

    def _thigh_controls(self, state: SimState, stance: int, ankle: np.ndarray) -> tuple[float, float]:
        """The controls that point the swing thigh (in the heading frame, as
        SteppingStrategy._swing_targets servoes it) from its hip at ``ankle``."""
        ahead, outward = trailing.heading_axes(stance, self.heading_rad)
        hip_joint = state.ix.joint_ids[state.ix.joint_index(N.side_name(self.swing, "hip_flex"))]
        leg = ankle - state.data.xanchor[hip_joint]
        drop = max(-leg[2], 0.3)
        base_abd = self.q_desired[state.ix.joint_index(N.side_name(self.swing, "hip_abd"))]
        return (float(np.arctan2(leg[:2] @ ahead, drop)) - self.place_flex_rad,
                float(np.arctan2(leg[:2] @ outward, drop)) - base_abd)

    def _regulate(self, state: SimState) -> None:
        """RV_n = α RV_{n-1}; the controls from this swing's preview-fit step model."""
        self.rv_target = ALPHA * self.rv_target
        model = fit_step_model(lambda u: self._preview(state, u), self.swing_tilt.copy())
        self.swing_tilt = solve_controls(model, self.rv_target, np.array([PITCH_LIMIT_RAD, ROLL_LIMIT_RAD]))
        self._events.append(("rv", {"target": self.rv_target.tolist(), "predicted_at_u0": model.rv0.tolist(),
                                    "gain": model.gain.tolist(), "controls_rad": self.swing_tilt.tolist()}))

    def _preview(self, state: SimState, controls: np.ndarray) -> np.ndarray:
        """The RV this swing ends with under ``controls``: a copy of this controller run on
        a copy of the MjData state (no external force: the controller knows no push) until
        the swing foot's touchdown or PREVIEW_MAX_S."""
        twin = copy.copy(self)
        twin.__dict__ = {k: copy.deepcopy(v) for k, v in self.__dict__.items() if k != "_events"}
        twin._events = []
        twin.previewing, twin.swing_tilt = True, np.asarray(controls, dtype=float)
        return _run_preview(state, twin, self.steps_done + 1)

    def _advance(self, state: SimState) -> None:
        speed = float(np.linalg.norm(state.com_vel[:2]))
        if self._phase.startswith("swing") and self.runner is not None:
            before = self.runner.mirrors
            if self.runner.update(state.time_s, self._swing_down(state), speed):
                self._events.append(("pcg", {"state": self.runner.current or "end"}))
            if self.runner.mirrors > before:  # the swing foot is down: the mirror follows
                self._touchdown(state)
                self._next(state)
            return
        self._leave_double_support(state, speed)

    def _next_heading_rad(self, state: SimState) -> float:
        """The walk's heading: every swing holds it."""
        return self.heading_rad

    def _next(self, state: SimState) -> None:
        """At a touchdown: another step, the closing step, or Phases 2 and 3 (module
        docstring)."""
        self.catching = True
        along = float(state.com_vel[:2] @ self.walk_xy)
        inside_m = rear_soles_inside_m(state, catch.capture_point_xy(state))
        if self.closing and inside_m >= STOP_MARGIN_M and self._side_by_side(state):
            self._phase = "damp"
            self._events.append(("walk_end", {"com_speed_along_mps": along,
                                              "capture_point_inside_m": inside_m}))
            return
        self.closing = along < GAMMA_MPS
        self.steps = self.steps_done + 1
        self._start_shift(state)

    def _centre_between_soles(self) -> bool:
        """Phase 3 after the closing step: the feet side by side, the CoM between them."""
        return True


def rear_soles_inside_m(state: SimState, point_xy: np.ndarray) -> float:
    """How far ``point_xy`` lies inside the convex hull of both rear soles [m] (negative
    outside): the region the contact QP keeps the CoP in (toes excluded)."""
    rear = np.array([geoms[0] for geoms in state.ix.foot_geoms])
    eq = ConvexHull(Q.sole_corners_m(state.model, state.data, rear)).equations
    return float(-(eq[:, :2] @ point_xy + eq[:, 2]).max())


def _run_preview(state: SimState, strategy: MultiStepStrategy, touchdowns: int) -> np.ndarray:
    """Step a copy of ``state``'s MjData with ``strategy`` (the trial loop's order per
    control period: torques, ``mj_step2``, contacts, the servo's hold, ``mj_step1``) until it
    has landed its ``touchdowns``-th step or PREVIEW_MAX_S passed; the up-vector RV then."""
    model, ix = state.model, state.ix
    data = copy.copy(state.data)
    data.xfrc_applied[:] = 0.0
    twin = SimState(model, data, ix, None if state.foot_load_n is None else state.foot_load_n.copy())
    end_s = state.time_s + PREVIEW_MAX_S
    dt, period = model.opt.timestep, ix.control_period_steps
    sensed_k = round(data.time / dt)
    while True:
        servo.command(data, ix, strategy.torques(twin))
        mujoco.mj_step2(model, data)
        k = round(data.time / dt)
        contacts = Q.ground_contacts(data, ix)
        twin.sense_contacts(contacts[0], contacts[2], (k - sensed_k) * dt)
        sensed_k = k
        if strategy.steps_done >= touchdowns or data.time >= end_s:
            break
        next_k = next_control_step(k - 1, held_steps(strategy, dt, period), -1, k + period)
        servo.hold(model, data, ix, next_k - k)
        mujoco.mj_step1(model, data)
        twin.refresh()
    return up_vector_rv(twin, strategy.walk_xy, strategy.quiescent_up_xy)

