"""Segment anthropometry after de Leva (1996), adult male.

P. de Leva, "Adjustments to Zatsiorsky-Seluyanov's segment inertia parameters",
J. Biomechanics 29(9):1223-1230, 1996, Table 4 (males). Lengths are given for the
reference stature of 1.741 m and scaled to the model's stature; masses are fractions of
total body mass; the CoM is a fraction of the segment length from its proximal end;
radii of gyration are fractions of the segment length about the sagittal (medio-lateral,
body y), transverse (antero-posterior, body x) and longitudinal axes.

Two departures, both documented: the foot's mass is split 85/15 between the rear foot
and the toes (by length), and the hand is given its full length (wrist to fingertip,
~0.19 m) for the geometry while keeping de Leva's CoM and inertia.
"""

from __future__ import annotations

from dataclasses import dataclass

DE_LEVA_STATURE_M = 1.741


@dataclass(frozen=True)
class Segment:
    """One de Leva segment: length [m at 1.741 m stature], mass fraction, CoM, gyration."""

    length_m: float
    mass_frac: float
    com_frac: float
    gyr_sagittal: float
    gyr_transverse: float
    gyr_longitudinal: float


# Proximal ends: the top end for head and trunk segments (de Leva measures them downwards),
# the end nearer the trunk for limbs, the heel for the foot.
DE_LEVA_MALE: dict[str, Segment] = {
    "head": Segment(0.2429, 0.0694, 0.5976, 0.362, 0.376, 0.312),  # VERTEX->CERV
    "upper_trunk": Segment(0.2421, 0.1596, 0.5066, 0.505, 0.320, 0.465),  # CERV->XYPH
    "mid_trunk": Segment(0.2155, 0.1633, 0.4502, 0.482, 0.383, 0.468),  # XYPH->OMPH
    "lower_trunk": Segment(0.1457, 0.1117, 0.6115, 0.615, 0.551, 0.587),  # OMPH->MIDH
    "upper_arm": Segment(0.2817, 0.0271, 0.5772, 0.285, 0.269, 0.158),
    "forearm": Segment(0.2689, 0.0162, 0.4574, 0.276, 0.265, 0.121),
    "hand": Segment(0.0862, 0.0061, 0.7900, 0.628, 0.513, 0.401),
    "thigh": Segment(0.4222, 0.1416, 0.4095, 0.329, 0.329, 0.149),
    "shank": Segment(0.4340, 0.0433, 0.4459, 0.255, 0.249, 0.103),
    "foot": Segment(0.2581, 0.0137, 0.4415, 0.257, 0.245, 0.124),
}

FOOT_REAR_MASS_SHARE = 0.85
"""Share of de Leva's foot mass given to the rear foot; the rest goes to the toes."""


def mass_fractions_sum() -> float:
    """Sum of the mass fractions of all segments, both sides counted (should be 1)."""
    single = ("head", "upper_trunk", "mid_trunk", "lower_trunk")
    paired = ("upper_arm", "forearm", "hand", "thigh", "shank", "foot")
    return sum(DE_LEVA_MALE[s].mass_frac for s in single) + 2 * sum(
        DE_LEVA_MALE[s].mass_frac for s in paired
    )
