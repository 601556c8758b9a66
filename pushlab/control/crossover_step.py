"""The crossover step: a lateral push's first step, across the front of the stance leg.

Sideways the push unloads the far leg (:func:`pushlab.control.stepping.stepping_leg`), so
the first step must cross the stance leg and land beyond it, the paper's open issue
("Lateral pushes can currently cause the swing leg to collide with the stance leg. This
behavior can be predicted and corrected for", VII). The single step's searched crossover
controls recover up to 44 kg m/s here; above that the joint-space step lands on the
stance foot or short of the capture point (README "Stepping"). This strategy predicts and
corrects instead of searching: a departure from IV-A, without a control table.

- The swing ankle follows a world-space path (:class:`trailing_step.FootPath`, the double
  step's catch path) whose horizontal part bends in front of the stance foot's toes
  (:func:`via_xy`) to where the capture point will be when it lands
  (:func:`crossover_aim`), predicted again every step of the swing as the catch does
  (:mod:`pushlab.control.catch_step`). Its PCG (CROSSOVER_PCG) is the catch's, but the
  knee, bent for the clearance over the stance foot, unfolds before the path ends: a leg
  still folded when the path ends holds the foot above the floor, and it lands late, when
  the capture point has run further out.
- During the swing the stance CoP is at the rear of the stance sole (:func:`stance_cop_xy`),
  so the CoM also gains forward speed: the capture point, and with it the crossing foot,
  moves ahead of the stance leg, and the thigh passes in front of the stance thigh instead
  of running into it (with the CoP at the sole's point nearest the capture point, as in
  the catch, the thighs touch at 52 kg m/s and the body falls). The cost: loaded on its
  heel, the stance foot pivots there, by 0.55 rad at 52 kg m/s (0.7-0.8 without the
  raised arm).
- During the swing the arm on the crossing leg's side (the pusher's side) is raised
  sideways to the top of its range (ARM_ABDUCTION_RAD): an arm rotation in the sense of the
  fall, whose reaction through the stance leg pushes the CoM back toward the pusher (the
  paper's "arm rotation strategy", VII, one of the strategies it leaves for later). The
  waist bends the trunk a little toward the stance side too (WAIST_LEAN_RAD), the
  frontal-plane form of the hip strategy (III-B).
- After touchdown the single step's Phases 2 and 3 follow, with Phase 3's CoM goal between
  the two rear soles' middles (as after the double step's second step): the feet stand
  crossed and diagonal, and the planner's pelvis over the ankles lies at the rear edge of
  their polygon.
- The uncrossing catch: when in Phase 2 or 3 the capture point comes within
  EDGE_MARGIN_M of the support polygon's edge (:func:`needs_uncrossing`), the trailing
  foot, all but unloaded by the crossed stance, is swung at once by the double step's
  catch (:mod:`pushlab.control.catch_step`) to the capture point predicted for its landing,
  catch_step.OFFSET_M beyond it away from the crossing sole (:func:`uncrossing_aim`): it
  passes behind the crossing foot and lands outward of it, and the feet straddle the CoM.
  Its arms swing against the catching leg as the first step's do (ARM_SWING_GAIN): the
  leg swinging back and out turns the body on the crossing foot's everted edge, at 68 kg
  m/s by 1.25 s the pelvis 56° and the thorax 102° without the arms, 30° and 59° with
  them. Of the 104 pushes beyond the double step's hull on which the trunk's lean was
  measured (WAIST_LEAN_RAD), 86 recovered without the arms, 91 with gain 1 and 89 with 2;
  of the 17 at -90° from 66 to 70 kg m/s (0.25 apart) 12, 16 and 16, and 14 with gain 3.

It is judged by the recovery rule alone (``required_steps`` None, as the mixed controller):
sideways from 44.5 kg m/s the push itself lifts the far foot and the swing's first motion
sets it down again in place, a touchdown before the crossover's own.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from pushlab.control import catch_step as catch
from pushlab.control import trailing_step as trailing
from pushlab.control.stepping import CATCH_PCG, SteppingStrategy, path_duration_s, path_graph, swing_arms
from pushlab.control.support import clip_to_sole
from pushlab.model import names as N
from pushlab.model.params import HumanoidParams
from pushlab.sim.state import SimState

CROSSOVER_PCG = "crossover_step"
"""The crossover's pose control graph: the catch's, with the knee unfolded before the
path ends (``configs/pcg/crossover_step.yaml``)."""
TOE_CLEARANCE_M = 0.06
"""The path's midpoint passes at least this far ahead of the stance foot's toe tip."""
ARM_ABDUCTION_RAD = 2.9
"""The crossing side's shoulder abduction target during the swing, near the top of its
170° range (the joint's 90 N*m saturate on the way). Measured at -90°: without the
uncrossing catch, targets of 0.8-2.9 rad all moved the band's end from 57 to 60 kg m/s;
with it, 1.5 rad recovered up to 64 and 2.9 up to 65 (pushes 2 kg m/s apart)."""
WAIST_LEAN_RAD = 0.1
"""During the swing the waist's lateral flexion target bends the trunk this far toward the
stance side, the sense of the fall: the frontal-plane form of the hip strategy (III-B),
turning the trunk as the raised arm turns; the target is held through Phase 2 until
Phase 3 blends the posture to the upright pose. Of 104 single-trial pushes beyond the
double step's hull (-60° to -110° and +90°, 34-70 kg m/s, and -90° 66-70 0.25 apart;
before the uncrossing catch's arms swung) 77 recovered without the lean, 80 with 0.075,
86 with 0.1 and 85 with 0.125; the gain is at the -90° edge (5, 8, 12 and 11 of those
17). At -90° 66-70 0.5 apart 0.15 and 0.2 recovered 4 and 2 of 9 (0.1: 6, none: 2);
over 56-70 0.3 lost 62, 66 and 67 and 0.5 lost 67; bending away from the fall (-0.3)
fell from 60 kg m/s on."""
EDGE_MARGIN_M = 0.04
"""The uncrossing catch is taken once the capture point is less than this far inside the
support polygon's edge (or outside it). Measured at -90° with the arm at 1.5 rad: with
0.02, 60 and 61 kg m/s fall (Phase 3 carries the CoM over the rear edge before the
catch); with 0.06, 36 falls (a catch that was not needed)."""


def stance_cop_xy(state: SimState, stance: int, heading_rad: float) -> np.ndarray:
    """The stance CoP during the crossover: the rear sole's heel edge (catch_step's margin
    inside it) at the capture point's side (the capture point moved back along the heading
    by the foot's length, clipped to the sole)."""
    ix = state.ix
    ahead, _ = trailing.heading_axes(stance, heading_rad)
    behind = catch.capture_point_xy(state) - (ix.sole_toe_x_m - ix.sole_heel_x_m) * ahead
    return clip_to_sole(state, stance, behind, catch.COP_MARGIN_M, ix.sole_mtp_x_m)


def crossover_aim(state: SimState, stance: int, duration_s: float, heading_rad: float) -> np.ndarray:
    """Where the crossing ankle goes [m] (xyz): its rear sole's centre catch_step.OFFSET_M
    beyond the capture point predicted for the end of a swing of ``duration_s`` with the
    CoP at :func:`stance_cop_xy` (:func:`catch_step.predicted_capture_point_xy`), beyond
    meaning away from that CoP, at the stance ankle's height."""
    cop = stance_cop_xy(state, stance, heading_rad)
    return catch.aim_past_capture_point(state, cop, duration_s, stance, heading_rad, away_from_xy=cop)


def uncrossing_aim(state: SimState, front: int, duration_s: float, heading_rad: float) -> np.ndarray:
    """Where the uncrossing catch's ankle goes [m] (xyz): its rear sole's centre
    catch_step.OFFSET_M beyond the capture point predicted for its landing (the CoP on the
    crossing sole's point nearest the capture point, as in the double step's catch), beyond
    meaning away from the crossing rear sole's middle."""
    return catch.aim_past_capture_point(state, catch.stance_cop_xy(state, front), duration_s, front,
                                        heading_rad, away_from_xy=trailing.shift_goal_xy(state, front))


def needs_uncrossing(state: SimState) -> bool:
    """The capture point is less than EDGE_MARGIN_M inside the support polygon's edge."""
    return catch.outside_support_m(state, catch.capture_point_xy(state)) > -EDGE_MARGIN_M


def via_xy(state: SimState, stance: int, start_m: np.ndarray, aim_m: np.ndarray,
           heading_rad: float) -> np.ndarray:
    """The path's Bézier control point [m]: the straight line's midpoint, moved ahead along
    the heading until it lies TOE_CLEARANCE_M past the stance toe tip, and doubled out from
    the chord (a quadratic Bézier passes through (start + 2 via + aim) / 4 halfway)."""
    ahead, _ = trailing.heading_axes(stance, heading_rad)
    chord = 0.5 * (start_m[:2] + aim_m[:2])
    toe = float(state.foot_position(stance)[:2] @ ahead) + state.ix.sole_toe_x_m + TOE_CLEARANCE_M
    middle = chord + max(0.0, toe - float(chord @ ahead)) * ahead
    return 2.0 * middle - chord


class CrossoverStrategy(SteppingStrategy):
    """One crossover step (module docstring), then the single step's Phases 2 and 3, and
    the uncrossing catch when the capture point nears the support polygon's edge."""

    name = "crossover"
    searched = False

    def __init__(self, q_stance: np.ndarray, params: HumanoidParams | None = None) -> None:
        super().__init__(q_stance, controls=(0.0, 0.0), pcg=CROSSOVER_PCG, params=params)
        self.name = "crossover"
        self.required_steps = None
        self.path_s = path_duration_s(self.graph)
        self.catch_graph, self.catch_lift_s = path_graph(CATCH_PCG)  # the uncrossing catch's
        self.catch_hip_start_rad = 0.0

    def _start_swing(self, state: SimState) -> None:
        super()._start_swing(state)
        if self.steps_done > 0:
            self.catch_hip_start_rad = state.q[state.ix.joint_index(N.side_name(self.swing, "hip_flex"))]
            return
        start = state.foot_position(N.SIDES.index(self.swing)).copy()
        self.foot_path = self._aimed(state, trailing.FootPath(start, start, state.time_s, self.path_s))
        self._events.append(("crossover_aim", {"position_m": self.foot_path.aim_m.tolist()}))

    def _aimed(self, state: SimState, path: trailing.FootPath) -> trailing.FootPath:
        """``path`` aimed at the capture point predicted for its end, from now."""
        stance = 1 - N.SIDES.index(self.swing)
        left_s = max(0.0, path.start_s + path.duration_s - state.time_s)
        aim = crossover_aim(state, stance, left_s, self.yaw)
        return replace(path, aim_m=aim, via_xy_m=via_xy(state, stance, path.start_m, aim, self.yaw))

    def torques(self, state: SimState) -> np.ndarray:
        """The single step's torques, the path re-aimed first while the foot swings."""
        if self.active and self.steps_done == 0 and self.foot_path is not None:
            self.foot_path = self._aimed(state, self.foot_path)
        return super().torques(state)

    def _swing_targets(self, pose: dict[str, float], state: SimState) -> np.ndarray:
        """The single step's, with the crossing side's arm raised (ARM_ABDUCTION_RAD) and
        the trunk bent toward the stance side (WAIST_LEAN_RAD) in the crossover's swing,
        and in the uncrossing catch the arms swinging against the catching leg as in the
        first step (stepping.ARM_SWING_GAIN), from the hip angle the catch began at."""
        targets = super()._swing_targets(pose, state)
        if self.catching:
            hip = state.ix.joint_index(N.side_name(self.swing, "hip_flex"))
            swing_arms(targets, state, self.swing, state.q[hip] - self.catch_hip_start_rad,
                       self.arm_swing_gain)
        elif self.steps_done == 0:
            targets[state.ix.joint_index(N.side_name(self.swing, "shoulder_abd"))] = ARM_ABDUCTION_RAD
            # waist_lat turns the trunk toward +y: a left swing stands on the right foot
            lean = -WAIST_LEAN_RAD if self.swing == "left" else WAIST_LEAN_RAD
            targets[state.ix.joint_index("waist_lat")] = lean
        return targets

    def _stance_cop(self, state: SimState) -> np.ndarray:
        """The crossover's CoP at the stance heel (:func:`stance_cop_xy`); the catch's
        as the double step's."""
        if self.steps_done > 0:
            return super()._stance_cop(state)
        return stance_cop_xy(state, 1 - N.SIDES.index(self.swing), self.yaw)

    def _late_catch(self, state: SimState) -> bool:
        """When the capture point nears the polygon's edge (:func:`needs_uncrossing`)."""
        return needs_uncrossing(state)

    def _catch_aim(self, state: SimState, front: int, duration_s: float) -> np.ndarray:
        """Beyond the capture point away from the crossing sole (:func:`uncrossing_aim`)."""
        return uncrossing_aim(state, front, duration_s, self.yaw)

    def _path_driven_hips(self) -> bool:
        """The crossing hip followed the path: held where it landed."""
        return True

    def _centre_between_soles(self) -> bool:
        """The crossed, diagonal feet: Phase 3's CoM goal between their soles' middles."""
        return True
