"""Every body, joint, site and geom name of the humanoid, and the joint table.

All hinge axes are given in the body frame of the zero pose (standing straight, arms
hanging, facing +x, left = +y). Right-side roll and yaw axes are mirrored, so a pose and
its mirror image have the same joint angles and every positive angle is anatomical:
flexion, abduction, external rotation, plantarflexion, inversion.

Torque limits are symmetric and rounded from peak isometric torques of young adult men:
lower limb after Anderson, Madigan & Nussbaum, "Maximum voluntary joint torque as a
function of joint angle and angular velocity", J. Biomech. 40:3105-3113 (2007); trunk,
neck and upper limb after the ranges collected in D. A. Winter, "Biomechanics and Motor
Control of Human Movement" (4th ed., 2009) and Kulig, Andrews & Hay (1984). None exceeds
300 N*m. Ranges of motion are rounded from the same sources.
"""

from __future__ import annotations

from dataclasses import dataclass

SIDES = ("left", "right")

PELVIS = "pelvis"
ABDOMEN = "abdomen"
THORAX = "thorax"
HEAD = "head"
FLOOR = "floor"
CHEST_SITE = "chest"

SEGMENTS_PER_SIDE = ("upper_arm", "forearm", "hand", "thigh", "shank", "foot", "toes")
LEG_SEGMENTS = ("thigh", "shank", "foot", "toes")
LIMB_SEGMENTS = SEGMENTS_PER_SIDE
FOOT_SEGMENTS = ("foot", "toes")


def side_name(side: str, segment: str) -> str:
    """Name of a sided body or joint, e.g. ``side_name("left", "knee") == "left_knee"``."""
    return f"{side}_{segment}"


def other_side(side: str) -> str:
    """``"right"`` for ``"left"`` and the reverse."""
    return "right" if side == "left" else "left"


@dataclass(frozen=True)
class JointDef:
    """One hinge DoF: where it is, how it turns, how far, and how hard it can push."""

    name: str
    body: str
    axis: tuple[float, float, float]
    range_deg: tuple[float, float]
    torque_limit_nm: float
    kp_nm_per_rad: float
    kd_nms_per_rad: float
    group: str


def _mirror_axis(axis: tuple[float, float, float], flip: bool) -> tuple[float, float, float]:
    x, y, z = axis
    return (-x, y, -z) if flip else (x, y, z)


# (suffix, body segment, axis for the left side, range_deg, torque N*m, kp, kd)
_CENTRAL: tuple[tuple[str, str, tuple[float, float, float], tuple[float, float], float,
                      float, float], ...] = (
    ("waist_flex", ABDOMEN, (0, 1, 0), (-30, 90), 250, 600, 60),
    ("waist_lat", ABDOMEN, (-1, 0, 0), (-35, 35), 200, 600, 60),
    ("waist_rot", ABDOMEN, (0, 0, 1), (-45, 45), 100, 300, 30),
    ("neck_flex", HEAD, (0, 1, 0), (-50, 60), 40, 60, 6),
    ("neck_lat", HEAD, (-1, 0, 0), (-40, 40), 40, 60, 6),
    ("neck_rot", HEAD, (0, 0, 1), (-70, 70), 40, 40, 4),
)
_ARM: tuple[tuple[str, str, tuple[float, float, float], tuple[float, float], float,
                  float, float], ...] = (
    ("shoulder_flex", "upper_arm", (0, -1, 0), (-60, 170), 90, 80, 8),
    ("shoulder_abd", "upper_arm", (1, 0, 0), (-20, 170), 90, 80, 8),
    ("shoulder_rot", "upper_arm", (0, 0, 1), (-90, 90), 60, 40, 4),
    ("elbow", "forearm", (0, -1, 0), (0, 150), 70, 40, 4),
    ("wrist", "hand", (0, -1, 0), (-70, 80), 15, 8, 0.8),
)
_LEG: tuple[tuple[str, str, tuple[float, float, float], tuple[float, float], float,
                  float, float], ...] = (
    ("hip_flex", "thigh", (0, -1, 0), (-30, 120), 250, 500, 50),
    ("hip_abd", "thigh", (1, 0, 0), (-30, 45), 180, 500, 50),
    ("hip_rot", "thigh", (0, 0, 1), (-40, 45), 80, 200, 20),
    ("knee", "shank", (0, 1, 0), (0, 150), 250, 500, 50),
    ("ankle_flex", "foot", (0, 1, 0), (-30, 50), 200, 400, 40),
    ("ankle_inv", "foot", (-1, 0, 0), (-25, 35), 70, 200, 20),
    ("toe", "toes", (0, 1, 0), (-60, 30), 30, 150, 5),
)


def _build_joint_table() -> tuple[JointDef, ...]:
    """Central, then both arms, then both legs: the order MuJoCo compiles the tree in."""
    joints = [JointDef(n, b, tuple(map(float, a)), r, t, kp, kd, n.split("_")[0])
              for n, b, a, r, t, kp, kd in _CENTRAL]
    for table, side in ((t, s) for t in (_ARM, _LEG) for s in SIDES):
        for suffix, seg, axis, rng, tau, kp, kd in table:
            joints.append(JointDef(side_name(side, suffix), side_name(side, seg),
                                   _mirror_axis(tuple(map(float, axis)), side == "right"),
                                   rng, tau, kp, kd, suffix.split("_")[0]))
    return tuple(joints)


JOINTS: tuple[JointDef, ...] = _build_joint_table()
JOINT_NAMES: tuple[str, ...] = tuple(j.name for j in JOINTS)


def leg_joint_names(side: str) -> tuple[str, ...]:
    """Hip, knee, ankle and toe joints of one leg, proximal to distal."""
    return tuple(side_name(side, s) for s in ("hip_flex", "hip_abd", "hip_rot", "knee",
                                               "ankle_flex", "ankle_inv", "toe"))


def support_chain_joint_names(side: str) -> tuple[str, ...]:
    """The leg joints between the pelvis and the rear foot (the toe joint is distal)."""
    return leg_joint_names(side)[:-1]


def mirror_joint_name(name: str) -> str:
    """The joint's counterpart on the other side (central joints map to themselves)."""
    for a, b in (("left_", "right_"), ("right_", "left_")):
        if name.startswith(a):
            return b + name[len(a):]
    return name


def mirror_sign(name: str) -> float:
    """Sign that maps a joint angle to its mirror image's (central roll and yaw flip)."""
    if name.startswith(("left_", "right_")):
        return 1.0
    return -1.0 if name.endswith(("_lat", "_rot")) else 1.0
