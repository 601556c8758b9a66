"""Optimal-control bound on the impulse recoverable in place, forward or backward.

The LIPM bound (:mod:`pushlab.search.limits`) keeps the CoP on the soles and ignores the
angular momentum a hip strategy (paper III-B) buys by pitching the trunk. This one lets the
body move: the largest push after which *some* torque history of the chosen joints, within
the model's torque limits and ranges, brings the body to rest over its feet, found by
direct collocation (CasADi, IPOPT). It is what any in-place controller of those joints can
at best achieve, the yardstick for the ankle and hip strategies' max pushes.

The body is the settled stance in the sagittal plane with both sides merged: a chain
rooted at the ankles of shanks, thighs, pelvis and trunk (abdomen, thorax, head and arms,
rigid), each link's mass, CoM and pitch inertia summed from the 3-D model; the joints are
the ankles, knees, hips and waist, with the sides' torque limits summed and the 3-D model's
ranges. The feet stay flat while the CoP is on the soles (heel to toe tip).

The push protocol (docs/design.md): a constant horizontal force at the chest site for
``duration_s``, the reaction starting when it ends. Until then every joint follows the 3-D
stance controller (:func:`stance_torques`: the pose PD plus the leg torques that carry the
weight with the CoP under the CoM), which resists the push through the ankles and moves
the CoP toward the toes as the 3-D stance does. From the push's end the joints of
``joints`` are free, the others stay with the stance controller. The CoP must stay on the
soles, the ground force in its friction cone, the pelvis above 70 % of its standing
height, and at ``horizon_s`` the body must be at rest with the trunk within 20° of upright
(docs/design.md "The verdict"). Trapezoidal collocation on ``nodes`` intervals, the push piecewise
constant over them so that its impulse is exact. IPOPT finds a local optimum; the ankle
strategy's measured max push (README) is the check that it is not far below the global one.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from dataclasses import dataclass

import casadi as ca
import numpy as np

from pushlab.model import names as N
from pushlab.sim.index import ModelIndex
from pushlab.trials.run import settled_data

LINKS = ("shank", "thigh", "pelvis", "trunk")
"""The chain from the ankles up; joint i connects link i to the one below it (ground for 0)."""
JOINTS = ("ankle", "knee", "hip", "waist")
_MJ_JOINT = {"ankle": "ankle_flex", "knee": "knee", "hip": "hip_flex", "waist": "waist_flex"}
_LEG_JOINTS = ("ankle", "knee", "hip")
"""Joints whose 3-D child body is the chain's parent (the leg tree grows from the pelvis)."""
JOINT_SETS = {"ankle": ("ankle",), "ankle+hip": ("ankle", "hip"),
              "ankle+hip+waist": ("ankle", "hip", "waist"), "all": JOINTS}
"""Named joint sets: the ankle strategy's rigid body, the paper's hip strategy's joints,
with the waist, and every joint of the chain."""
FRICTION = 0.9
PELVIS_LOW_FRACTION = 0.7
UPRIGHT_DEG = 20.0
REACTIONS = ("latency", "instant")


@dataclass(frozen=True)
class SagittalBody:
    """The merged planar chain (positions [m] in the sagittal x-z plane, settled stance)."""

    mass_kg: np.ndarray           # (4,) per link
    inertia_kgm2: np.ndarray      # (4,) pitch inertia about the link's CoM
    com_m: np.ndarray             # (4, 2) link CoMs
    joint_m: np.ndarray           # (4, 2) ankle, knee, hip, waist anchors
    chest_m: np.ndarray           # (2,) push point
    feet_mass_kg: float
    feet_com_x_m: float
    heel_x_m: float
    toe_x_m: float
    torque_limit_nm: np.ndarray   # (4,) summed over the sides
    flex_range_rad: np.ndarray    # (4, 2) of the 3-D joints
    flex_settled_rad: np.ndarray  # (4,) the 3-D joints' settled angles
    flex_sign: np.ndarray         # (4,) flexion = sign (θ_link - θ_below)
    kp_nm_per_rad: np.ndarray     # (4,) the stance PD's gains, summed over the sides
    kd_nms_per_rad: np.ndarray
    gravity_mps2: float

    @property
    def total_mass_kg(self) -> float:
        return float(self.mass_kg.sum() + self.feet_mass_kg)


def _members(link: str) -> list[str]:
    if link in ("shank", "thigh"):
        return [N.side_name(s, link) for s in N.SIDES]
    if link == "pelvis":
        return ["pelvis"]
    arms = [N.side_name(s, p) for s in N.SIDES for p in ("upper_arm", "forearm", "hand")]
    return ["abdomen", "thorax", "head", *arms]


def sagittal_body(variant: str = "nominal") -> SagittalBody:
    """The chain's mass properties and geometry from the settled 3-D stance."""
    model, data = settled_data(variant)
    ix = ModelIndex.of(model)
    xz = [0, 2]
    mass, inertia, com = [], [], []
    for link in LINKS:
        ids = [model.body(b).id for b in _members(link)]
        m = model.body_mass[ids]
        c = (m[:, None] * data.xipos[ids]).sum(0) / m.sum()
        pitch = 0.0
        for i in ids:
            rot = data.ximat[i].reshape(3, 3)
            r = data.xipos[i] - c
            own = (rot @ np.diag(model.body_inertia[i]) @ rot.T)[1, 1]
            pitch += own + model.body_mass[i] * (r[0] ** 2 + r[2] ** 2)
        mass.append(m.sum())
        inertia.append(pitch)
        com.append(c[xz])
    joint_m, limit, span, settled, sign, kp, kd = [], [], [], [], [], [], []
    for joint in JOINTS:
        names = [_MJ_JOINT[joint]]
        if joint in _LEG_JOINTS:
            names = [N.side_name(s, _MJ_JOINT[joint]) for s in N.SIDES]
        jid = [model.joint(n).id for n in names]
        joint_m.append(data.xanchor[jid].mean(0)[xz])
        limit.append(sum(ix.torque_limit[ix.joint_index(n)] for n in names))
        kp.append(sum(ix.kp[ix.joint_index(n)] for n in names))
        kd.append(sum(ix.kd[ix.joint_index(n)] for n in names))
        span.append(model.jnt_range[jid[0]])
        settled.append(data.qpos[model.jnt_qposadr[jid[0]]])
        axis_y = float(np.round(data.xaxis[jid[0], 1]))
        sign.append(-axis_y if joint in _LEG_JOINTS else axis_y)
    feet = [model.body(N.side_name(s, p)).id for s in N.SIDES for p in ("foot", "toes")]
    feet_mass = model.body_mass[feet]
    ankle_x = float(joint_m[0][0])
    return SagittalBody(
        mass_kg=np.array(mass), inertia_kgm2=np.array(inertia), com_m=np.array(com),
        joint_m=np.array(joint_m), chest_m=data.site_xpos[ix.chest_site][xz].copy(),
        feet_mass_kg=float(feet_mass.sum()),
        feet_com_x_m=float((feet_mass * data.xipos[feet, 0]).sum() / feet_mass.sum()),
        heel_x_m=ankle_x + ix.sole_heel_x_m, toe_x_m=ankle_x + ix.sole_toe_x_m,
        torque_limit_nm=np.array(limit), flex_range_rad=np.array(span),
        flex_settled_rad=np.array(settled), flex_sign=np.array(sign),
        kp_nm_per_rad=np.array(kp), kd_nms_per_rad=np.array(kd),
        gravity_mps2=ix.gravity_mps2)


def _point(base: ca.SX, pitch: ca.SX, offset: np.ndarray) -> ca.SX:
    """base + offset rotated by ``pitch`` about +y (x-z components; pitch > 0 leans forward)."""
    c, s = ca.cos(pitch), ca.sin(pitch)
    return base + ca.vertcat(c * offset[0] + s * offset[1], -s * offset[0] + c * offset[1])


def _joint_points(body: SagittalBody, th: ca.SX) -> list[ca.SX]:
    """The ankle, knee, hip and waist anchors [m] (x-z) for link pitches ``th``."""
    joints = [ca.DM(body.joint_m[0])]
    for i in range(1, 4):
        joints.append(_point(joints[i - 1], th[i - 1], body.joint_m[i] - body.joint_m[i - 1]))
    return joints


def dynamics(body: SagittalBody) -> ca.Function:
    """(θ, θ̇, τ, F) -> (θ̈, ground force x, z [N], ground moment about the origin [N m],
    CoM x, pelvis z [m], mechanical energy [J]).

    θ are the links' pitches from their settled orientation (> 0 forward), τ the joint
    torques on the link above (> 0 pitching it forward), F the horizontal push [N].
    Lagrange's equations of the chain; the ground moment is what the floor must supply
    (its CoP is -moment / Fz).
    """
    th, om, al = ca.SX.sym("th", 4), ca.SX.sym("om", 4), ca.SX.sym("al", 4)
    tau, force = ca.SX.sym("tau", 4), ca.SX.sym("F")
    joints = _joint_points(body, th)
    coms = [_point(joints[i], th[i], body.com_m[i] - body.joint_m[i]) for i in range(4)]
    chest = _point(joints[3], th[3], body.chest_m - body.joint_m[3])
    g = body.gravity_mps2
    vel = [ca.jacobian(c, th) @ om for c in coms]
    kinetic = sum(0.5 * m * ca.dot(v, v) for m, v in zip(body.mass_kg, vel, strict=True))
    kinetic += sum(0.5 * body.inertia_kgm2[i] * om[i] ** 2 for i in range(4))
    potential = sum(m * g * c[1] for m, c in zip(body.mass_kg, coms, strict=True))
    lagrangian = kinetic - potential
    momentum = ca.gradient(lagrangian, om)
    eom = ca.jacobian(momentum, th) @ om + ca.jacobian(momentum, om) @ al - ca.gradient(lagrangian, th)
    generalized = ca.vertcat(*[tau[i] - (tau[i + 1] if i < 3 else 0) for i in range(4)])
    generalized += ca.jacobian(chest, th).T @ ca.vertcat(force, 0)
    accel = ca.solve(ca.jacobian(eom, al), generalized - ca.substitute(eom, al, ca.DM.zeros(4)))
    acc = [ca.substitute(ca.jacobian(v, th) @ om + ca.jacobian(v, om) @ al, al, accel) for v in vel]
    fx = sum(m * a[0] for m, a in zip(body.mass_kg, acc, strict=True)) - force
    fz = sum(m * (a[1] + g) for m, a in zip(body.mass_kg, acc, strict=True)) + body.feet_mass_kg * g
    spin = sum(m * (c[1] * a[0] - c[0] * a[1]) for m, c, a in zip(body.mass_kg, coms, acc, strict=True))
    spin += sum(body.inertia_kgm2[i] * accel[i] for i in range(4))
    first_moment = sum(m * c[0] for m, c in zip(body.mass_kg, coms, strict=True))
    first_moment += body.feet_mass_kg * body.feet_com_x_m
    moment = spin - g * first_moment - chest[1] * force
    com_x = first_moment / body.total_mass_kg
    return ca.Function("sagittal", [th, om, tau, force], [accel, fx, fz, moment, com_x, joints[2][1],
                                                             kinetic + potential])


def holding_torques_nm(model: ca.Function, pitch_rad: np.ndarray | None = None) -> np.ndarray:
    """The joint torques that hold a pose still (every acceleration zero): the settled one,
    or the link pitches ``pitch_rad`` from it."""
    tau = ca.SX.sym("tau", 4)
    pose = ca.DM.zeros(4) if pitch_rad is None else ca.DM(pitch_rad)
    accel = model(pose, ca.DM.zeros(4), tau, 0.0)[0]
    jac = np.array(ca.Function("j", [tau], [ca.jacobian(accel, tau)])(np.zeros(4)))
    bias = np.array(ca.Function("a", [tau], [accel])(np.zeros(4))).ravel()
    return -np.linalg.solve(jac, bias)


def stance_torques(body: SagittalBody, model: ca.Function) -> ca.Function:
    """(θ, θ̇) -> τ [N m]: the 3-D stance controller's torques on the chain.

    :class:`pushlab.control.ankle.StanceController` is the pose PD (Eq. 3) plus the leg
    torques that carry the weight with the CoP under the CoM (``support_torques``, f = 0):
    for a leg joint at x_j that is the weight's moment W (x_com - x_j), taken as its change
    from the settled pose, whose torques (:func:`holding_torques_nm`) the PD and the
    support torques sum to. The waist is not in a leg's chain and has the PD only.
    """
    th, om = ca.SX.sym("th", 4), ca.SX.sym("om", 4)
    weight = body.total_mass_kg * body.gravity_mps2
    com_x = model(th, om, ca.DM.zeros(4), 0.0)[4]
    joints = _joint_points(body, th)
    support = ca.vertcat(*[-weight * (com_x - joints[i][0]) for i in range(3)], 0.0)
    support = support - ca.substitute(support, th, ca.DM.zeros(4))
    bend = ca.vertcat(th[0], th[1:] - th[:3])
    rate = ca.vertcat(om[0], om[1:] - om[:3])
    hold = holding_torques_nm(model)
    tau = hold + support - body.kp_nm_per_rad * bend - body.kd_nms_per_rad * rate
    return ca.Function("stance", [th, om], [tau])


def com_velocity(model: ca.Function) -> ca.Function:
    """(θ, θ̇) -> the CoM's horizontal velocity [m/s], d(CoM x)/dθ · θ̇."""
    th, om = ca.SX.sym("th", 4), ca.SX.sym("om", 4)
    com_x = model(th, om, ca.DM.zeros(4), 0.0)[4]
    return ca.Function("com_velocity", [th, om], [ca.jtimes(com_x, th, om)])


def with_hip_limit(body: SagittalBody, hip_flex_max_deg: float) -> SagittalBody:
    """``body`` with the hip's flexion range ended at ``hip_flex_max_deg``."""
    settled, high = np.degrees([body.flex_settled_rad[2], body.flex_range_rad[2, 1]]).round(6)
    if not settled < hip_flex_max_deg <= high:
        raise ValueError(f"hip_flex_max_deg must lie in ({settled:.1f}, {high:g}], got {hip_flex_max_deg}")
    span = body.flex_range_rad.copy()
    span[2, 1] = math.radians(hip_flex_max_deg)
    return dataclasses.replace(body, flex_range_rad=span)


def in_place_bound(direction_deg: float = 0.0, joints: str = "ankle+hip", *, variant: str = "nominal",
                   duration_s: float = 0.2, horizon_s: float = 3.0, nodes: int = 300,
                   reaction: str = "latency", hip_flex_max_deg: float | None = None,
                   warm_start: dict | None = None) -> dict:
    """The largest impulse [kg m/s] along ``direction_deg`` (0 forward or 180 backward)
    recoverable in place with the joints of ``JOINT_SETS[joints]`` (module docstring).

    ``reaction`` "latency": the joints are free from the push's end (docs/design.md's latency, the
    stance controller holding until then); "instant": from its start (a relaxation that
    bounds any controller, latency or not). ``hip_flex_max_deg`` narrows the hip's range
    (the 3-D model allows 120°): how far the trunk must bow for a given push. ``warm_start``
    is an earlier result on the same mesh whose motion IPOPT starts from (a feasible one
    when this problem only widens its joints or ranges; see :func:`solve_nested`).
    """
    if reaction not in REACTIONS:
        raise ValueError(f"reaction must be one of {REACTIONS}, got {reaction!r}")
    if direction_deg not in (0.0, 180.0):
        raise ValueError(f"the sagittal bound takes direction 0 or 180, got {direction_deg}")
    if joints not in JOINT_SETS:
        raise ValueError(f"joints must be one of {sorted(JOINT_SETS)}, got {joints!r}")
    dt = horizon_s / nodes
    pushed = round(duration_s / dt)
    if pushed < 1 or not math.isclose(pushed * dt, duration_s, rel_tol=1e-9):
        raise ValueError(f"the push ({duration_s} s) must span whole intervals of {dt} s")
    body = sagittal_body(variant)
    if hip_flex_max_deg is not None:
        body = with_hip_limit(body, hip_flex_max_deg)
    f = dynamics(body)
    sense = 1.0 if direction_deg == 0.0 else -1.0
    stance = stance_torques(body, f)
    held_from = pushed + 1 if reaction == "latency" else 0
    free = [j in JOINT_SETS[joints] for j in JOINTS]
    opti = ca.Opti()
    th, om, tau = opti.variable(4, nodes + 1), opti.variable(4, nodes + 1), opti.variable(4, nodes + 1)
    push = opti.variable()
    standing_pelvis_z = float(body.joint_m[2][1])

    def ground(k: int, force: ca.MX) -> ca.MX:
        """Contact constraints at node k under ``force``; its accelerations."""
        accel, fx, fz, moment, _, _, _ = f(th[:, k], om[:, k], tau[:, k], force)
        opti.subject_to(fz >= 0)
        opti.subject_to(opti.bounded(-FRICTION * fz, fx, FRICTION * fz))
        opti.subject_to(opti.bounded(body.heel_x_m * fz, -moment, body.toe_x_m * fz))
        return accel

    start, end = [None] * (nodes + 1), [None] * (nodes + 1)
    for k in range(nodes + 1):
        opti.subject_to(opti.bounded(-body.torque_limit_nm, tau[:, k], body.torque_limit_nm))
        opti.subject_to(f(th[:, k], om[:, k], tau[:, k], 0.0)[5] >= PELVIS_LOW_FRACTION * standing_pelvis_z)
        held = stance(th[:, k], om[:, k])
        for i in range(4):
            flex = body.flex_sign[i] * (th[i, k] - (th[i - 1, k] if i else 0.0))
            low, high = body.flex_range_rad[i] - body.flex_settled_rad[i]
            opti.subject_to(opti.bounded(low, flex, high))
            if not free[i] or k < held_from:
                opti.subject_to(tau[i, k] == held[i])
        if k < nodes:
            start[k] = ground(k, sense * push if k < pushed else 0.0)
        if k == pushed:
            end[k] = ground(k, sense * push)
        elif k == nodes:
            end[k] = ground(k, 0.0)
    for k in range(1, nodes):
        end[k] = start[k] if end[k] is None else end[k]
    opti.subject_to(th[:, 0] == 0)
    opti.subject_to(om[:, 0] == 0)
    for k in range(nodes):
        opti.subject_to(th[:, k + 1] == th[:, k] + 0.5 * dt * (om[:, k] + om[:, k + 1]))
        opti.subject_to(om[:, k + 1] == om[:, k] + 0.5 * dt * (start[k] + end[k + 1]))
    opti.subject_to(om[:, nodes] == 0)
    opti.subject_to(end[nodes] == 0)
    opti.subject_to(opti.bounded(-math.radians(UPRIGHT_DEG), th[3, nodes], math.radians(UPRIGHT_DEG)))
    opti.subject_to(push >= 0)
    opti.minimize(-push + 1e-7 * ca.sumsqr(tau))
    if warm_start is None:
        opti.set_initial(push, 100.0)
    else:
        start_motion = warm_start["trajectory"]
        if len(start_motion["time_s"]) != nodes + 1:
            raise ValueError(f"warm_start has {len(start_motion['time_s']) - 1} intervals, not {nodes}")
        opti.set_initial(push, warm_start["max_impulse_kgms"] / duration_s)
        opti.set_initial(th, np.array(start_motion["pitch_rad"]))
        opti.set_initial(om, np.array(start_motion["pitch_rate_radps"]))
        opti.set_initial(tau, np.array([start_motion["torque_nm"][j] for j in JOINTS]))
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "max_iter": 5000})
    solution = opti.solve()
    pitch = np.atleast_2d(solution.value(th))
    flex = body.flex_settled_rad[:, None] + body.flex_sign[:, None] * np.diff(
        np.vstack([np.zeros(pitch.shape[1]), pitch]), axis=0)
    impulse = float(solution.value(push)) * duration_s
    rate, torque = np.atleast_2d(solution.value(om)), np.atleast_2d(solution.value(tau))
    force = [sense * float(solution.value(push)) if k < pushed else 0.0 for k in range(nodes + 1)]
    out = [np.array(f(pitch[:, k], rate[:, k], torque[:, k], force[k])[1:5]).ravel()
           for k in range(nodes + 1)]
    _, fz, moment, com_traj = np.array(out).T
    return {
        "direction_deg": direction_deg,
        "joints": joints,
        "variant": variant,
        "duration_s": duration_s,
        "horizon_s": horizon_s,
        "nodes": nodes,
        "reaction": reaction,
        "hip_flex_max_deg": round(math.degrees(body.flex_range_rad[2, 1]), 6),
        "max_impulse_kgms": impulse,
        "max_impulse_per_mass_mps": impulse / body.total_mass_kg,
        "com_vel_at_push_end_mps": float(com_velocity(f)(pitch[:, pushed], rate[:, pushed])),
        "peak_flexion_deg": dict(zip(JOINTS, np.degrees(flex.max(axis=1)).round(1).tolist(), strict=True)),
        "least_flexion_deg": dict(zip(JOINTS, np.degrees(flex.min(axis=1)).round(1).tolist(), strict=True)),
        "trajectory": {
            "time_s": (dt * np.arange(nodes + 1)).tolist(),
            "pitch_rad": pitch.tolist(),
            "pitch_rate_radps": rate.tolist(),
            "flexion_deg": dict(zip(JOINTS, np.degrees(flex).tolist(), strict=True)),
            "torque_nm": dict(zip(JOINTS, torque.tolist(), strict=True)),
            "cop_from_ankle_m": (-moment / fz - body.joint_m[0][0]).tolist(),
            "com_from_ankle_m": (com_traj - body.joint_m[0][0]).tolist(),
        },
    }


def solve_nested(cases: list[tuple[float, str, float | None]], **options: object) -> Iterator[dict]:
    """:func:`in_place_bound` for each (direction, joint set, hip limit) case, in the given
    order, never below a narrower case's bound.

    A case solved from rest can end in a worse local optimum than a case it contains (a
    smaller joint set, or a hip that stayed within this one's limit): that case's motion
    is feasible here too. Then the case is solved again from that motion and the better
    of the two kept (``warm_start`` names the case it started from); should IPOPT still end
    lower, the narrower motion itself is this case's best (``motion_of`` names it). A case
    with no solution at all yields ``{"error": message}`` with the case's keys.
    """
    done: list[dict] = []
    for direction, joints, cap in cases:
        inside = [r for r in done if r["direction_deg"] == direction
                  and set(JOINT_SETS[r["joints"]]) <= set(JOINT_SETS[joints])
                  and (cap is None or r["peak_flexion_deg"]["hip"] <= cap + 0.1)]
        best_inside = max(inside, key=_impulse, default=None)
        found = [_solve_or_error(direction, joints, cap, None, options)]
        if best_inside is not None and _impulse(found[0]) < _impulse(best_inside):
            found.append(_solve_or_error(direction, joints, cap, best_inside, options))
        result = max(found, key=_impulse)
        if best_inside is not None and _impulse(result) < _impulse(best_inside):
            limit = next((f["hip_flex_max_deg"] for f in found if "error" not in f), cap)
            result = {**best_inside, "joints": joints, "hip_flex_max_deg": limit, "warm_start": None,
                      "motion_of": _case_of(best_inside)}
        if "error" not in result:
            done.append(result)
        yield result


def _impulse(result: dict) -> float:
    return result.get("max_impulse_kgms", -math.inf)


def _case_of(result: dict) -> dict:
    return {"joints": result["joints"], "hip_flex_max_deg": result["hip_flex_max_deg"]}


def _solve_or_error(direction: float, joints: str, cap: float | None, start: dict | None,
                    options: dict) -> dict:
    try:
        result = in_place_bound(direction, joints, hip_flex_max_deg=cap, warm_start=start, **options)
    except RuntimeError as exc:   # IPOPT found no solution
        return {"direction_deg": direction, "joints": joints, "hip_flex_max_deg": cap, "error": str(exc)}
    result["warm_start"] = None if start is None else _case_of(start)
    result["motion_of"] = None
    return result
