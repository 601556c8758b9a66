"""The parameter dataclass the humanoid is built from, and its named variants."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class HumanoidParams:
    """Everything the builder needs; variants are copies with a few fields changed.

    ``limb_mass_scale`` multiplies the mass (and so the inertia) of every arm and leg
    segment; ``length_scale`` multiplies the length of named segments (e.g. ``shank``).
    """

    stature_m: float = 1.77
    mass_kg: float = 75.0
    ankle_height_m: float = 0.075
    hip_half_width_m: float = 0.09
    shoulder_half_width_m: float = 0.19
    stance_half_width_m: float = 0.19
    """Half the distance between the foot centres in the quiescent stance: the feet stand
    under the shoulder joints (the paper's "feet placed at shoulder width")."""
    foot_width_m: float = 0.10
    stance_crouch_rad: float = 0.06
    """Hip flexion of the quiescent stance; the knee bends twice as much, the ankle dorsiflexes."""
    stance_lean_rad: float = 0.035
    """Forward lean of the whole body about the ankles, so the CoM stands ~3.5 cm ahead of
    the ankle joints as in human quiet stance (Winter 2009)."""
    friction: float = 0.9
    elliptic_cones: bool = False
    contact_impratio: float = 1.0
    """MuJoCo's friction cones and its ratio of frictional to normal contact impedance
    (with elliptic cones). The defaults are MuJoCo's, whose friction is soft: a sole loaded
    with half the body creeps 4.4 mm in 2 s under a sideways force of half its friction
    limit, and after a long forward step the lunge split the feet 18 cm in 3 s at 0.45-0.5
    tangential/normal (mu = 0.9). The ``no-creep`` variant (elliptic, 10) holds that sole to
    0.23 mm."""
    timestep_s: float = 0.001
    control_period_s: float = 0.01
    """How often a strategy is asked for torques (100 Hz); between updates the joint servo
    runs the PD in MuJoCo at the physics rate (:mod:`pushlab.sim.servo`). A whole number of
    timesteps; the verdicts' convergence in it is in docs/performance.md."""
    armature_kgm2: float = 0.02
    joint_damping_nms: float = 1.0
    limb_mass_scale: float = 1.0
    length_scale: dict[str, float] = field(default_factory=dict)


VARIANTS: dict[str, HumanoidParams] = {
    "nominal": HumanoidParams(),
    "limb-mass-95": HumanoidParams(limb_mass_scale=0.95),
    "limb-mass-90": HumanoidParams(limb_mass_scale=0.90),
    "shank-106": HumanoidParams(length_scale={"shank": 1.06}),
    "no-creep": HumanoidParams(elliptic_cones=True, contact_impratio=10.0),
    "control-1khz": HumanoidParams(control_period_s=0.001),
}
"""Named model variants: the paper's Section VI robustness tests (limb mass, shank length)
the ``no-creep`` contact model and ``control-1khz``, the control-rate reference."""

VARIANT_DOCS: dict[str, str] = {
    "nominal": "de Leva male, 1.77 m, 75 kg",
    "limb-mass-95": "every limb segment 5 % lighter",
    "limb-mass-90": "every limb segment 10 % lighter",
    "shank-106": "shanks 6 % longer",
    "no-creep": "elliptic friction cones, impratio 10: a loaded sole does not creep inside its cone",
    "control-1khz": "strategies asked for torques every physics step (the servo's reference)",
}


def variant_params(name: str) -> HumanoidParams:
    """The parameters of a named variant; raises ``KeyError`` naming the unknown variant."""
    try:
        return VARIANTS[name]
    except KeyError:
        known = ", ".join(VARIANTS)
        raise KeyError(f"unknown variant {name!r} (known: {known})") from None


