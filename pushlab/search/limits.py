"""LIPM capturability bound on the impulse recoverable without a step, per push direction.

The yardstick the measured max pushes (paper V, Fig. 3a; VI, Table I) are compared with
(a model's fraction of its own capturability bound, the fair comparison across models). The body
is a linear inverted pendulum, ``c̈ = ω² (c − p) + F / M`` with ``ω = sqrt(g / z_com)``,
and the divergent component (capture point) ``ξ = c + ċ / ω`` obeys
``ξ̇ = ω (ξ − p) + F / (M ω)``. Everything is along the push direction ``d``: the CoM
starts at rest over ``c0``, the push is a constant force for ``T = duration_s``
(docs/design.md "Push protocol"), and

- until the reaction starts (``latency_s`` after the push starts, paper VI: default the
  push duration) the CoP stays at the initial CoM projection ``c0``: the pre-reaction
  stance does not shift it (an assumption: a stiff stance servo shifts it some);
- from then on the CoP sits where a 0-step strategy does best, on the support polygon's
  boundary along ``d``, at distance ``e`` from ``c0`` (the soles' hull, real geometry);
- the push is survivable iff ``ξ ≤ e`` once the push is over and the reaction is on
  (with no force and the CoP at the edge, ξ moves away from the edge once beyond it).

ξ is affine in the push force, so the largest impulse comes in closed form. The simplest
bound, an instantaneous impulse with the CoP already at the edge, is ``ΔP = M ω e``.

With steps (N-step capturability, Koolen et al., IJRR 31(9), 2012): a step starts at the
reaction, lasts ``step_time_s`` with the CoP at the edge ``e`` meanwhile, and puts the new
foot up to ``step_length_m`` further along ``d``; the capture point must then be within
the (N-1)-step region of the new foot. The region's extent grows as
``d_N = e + (d_{N-1} + L − e) exp(−ω T_s)`` from ``d_0 = e`` to the limit
``d_∞ = e + L exp(−ω T_s) / (1 − exp(−ω T_s))``, and the impulse bound follows from ξ at
the reaction ≤ d_N. The step length is the model's reach: both legs straight with the hips
at ``STEP_HIP_HEIGHT_FRACTION`` of their standing height, the same in every direction (an
optimistic yardstick sideways, where a crossover step cannot reach as far).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import ConvexHull

from pushlab.model.builder import load, segment_geometry
from pushlab.model.params import variant_params
from pushlab.sim import queries as Q
from pushlab.sim.index import ModelIndex
from pushlab.trials.run import settled_data

STEP_TIME_S = 0.3
"""Swing duration of a recovery step [s] (the single-step trials touch down 0.2-0.3 s
after the reaction starts)."""
STEP_HIP_HEIGHT_FRACTION = 0.9
"""Hip height at the longest step, as a fraction of the standing hip height."""

ASSUMPTIONS = (
    "LIPM at the settled CoM height, support polygon = hull of both soles (settled stance); "
    "CoP at the initial CoM projection from push start until the reaction starts, then on "
    "the polygon boundary along the push; capturable iff the capture point is inside the "
    "polygon once the push is over and the reaction has started; CoP only (no angular "
    "momentum, hip strategies can exceed it), unlimited friction; with steps: each step "
    "lasts step_time_s with the CoP at the edge and lands up to step_length_m further "
    "(N-step capturability, Koolen et al. 2012)")


def stance_support(variant: str = "nominal") -> tuple[np.ndarray, np.ndarray]:
    """CoM [m] (3,) and support polygon [m] (V, 2), counter-clockwise, of the settled stance.

    The polygon is the convex hull of both feet's sole corners (rear foot and toe boxes).
    """
    model, data = settled_data(variant)
    ix = ModelIndex.of(model)
    corners = Q.sole_corners_m(model, data, np.concatenate(ix.foot_geoms))
    return Q.com_position(data, ix), corners[ConvexHull(corners).vertices]


def edge_distance_m(polygon_m: np.ndarray, origin_m: np.ndarray, direction_deg: float) -> float:
    """Distance [m] from ``origin_m`` (xy, inside) along ``direction_deg`` to the hull of
    ``polygon_m`` (V, 2)."""
    a = math.radians(direction_deg)
    d = np.array([math.cos(a), math.sin(a)])
    eq = ConvexHull(polygon_m).equations  # rows (n, b): n·x + b <= 0 inside
    slack = -(eq[:, :2] @ origin_m[:2] + eq[:, 2])
    if (slack < 0).any():
        raise ValueError(f"origin {origin_m[:2]} is outside the polygon")
    rate = eq[:, :2] @ d
    return float(np.min(slack[rate > 0] / rate[rate > 0]))


def instant_impulse_kgms(mass_kg: float, omega_radps: float, edge_m: float) -> float:
    """Instantaneous impulse [kg m/s] that puts ξ on the edge: ``ΔP = M ω e``."""
    return mass_kg * omega_radps * edge_m


def _dcm_m(xi_m: float, cop_m: float, accel_mps2: float, omega_radps: float,
           t_s: float) -> float:
    """ξ after ``t_s`` of constant CoP and push acceleration (exact LIPM solution)."""
    fixed = cop_m - accel_mps2 / omega_radps**2
    return fixed + (xi_m - fixed) * math.exp(omega_radps * t_s)


def _dcm_at_reaction_m(accel_mps2: float, omega_radps: float, edge_m: float,
                       duration_s: float, latency_s: float) -> float:
    """ξ at max(push end, reaction start), from rest at c0 = 0 (module docstring)."""
    xi = _dcm_m(0.0, 0.0, accel_mps2, omega_radps, min(duration_s, latency_s))
    if latency_s >= duration_s:
        return _dcm_m(xi, 0.0, 0.0, omega_radps, latency_s - duration_s)
    return _dcm_m(xi, edge_m, accel_mps2, omega_radps, duration_s - latency_s)


def zero_step_impulse_kgms(mass_kg: float, omega_radps: float, edge_m: float,
                           duration_s: float, latency_s: float,
                           capture_m: float | None = None) -> float:
    """Largest impulse [kg m/s] of a ``duration_s`` force pulse that a strategy reacting
    after ``latency_s`` can capture (module docstring; paper VI latency): ξ at the
    reaction within ``capture_m`` (default ``edge_m``: no step) of c0."""
    if duration_s <= 0 or latency_s < 0:
        raise ValueError(f"need duration_s > 0 and latency_s >= 0, got {duration_s}, "
                         f"{latency_s}")
    capture = edge_m if capture_m is None else capture_m
    xi0 = _dcm_at_reaction_m(0.0, omega_radps, edge_m, duration_s, latency_s)
    xi_per_accel = _dcm_at_reaction_m(1.0, omega_radps, edge_m, duration_s, latency_s) - xi0
    return mass_kg * duration_s * (capture - xi0) / xi_per_accel


def capture_extent_m(edge_m: float, step_length_m: float, omega_radps: float,
                     step_time_s: float, steps: int | None) -> float:
    """d_N, how far ξ may be from c0 for capture in ``steps`` steps (None: infinitely
    many), module docstring (Koolen et al. 2012)."""
    decay = math.exp(-omega_radps * step_time_s)
    if steps is None:
        return edge_m + step_length_m * decay / (1.0 - decay)
    extent = edge_m
    for _ in range(steps):
        extent = edge_m + (extent + step_length_m - edge_m) * decay
    return extent


def step_length_m(variant: str = "nominal") -> float:
    """The model's longest step [m]: both legs straight, hips at STEP_HIP_HEIGHT_FRACTION
    of the standing hip height (module docstring)."""
    lengths = segment_geometry(variant_params(variant)).length_m
    leg = lengths["thigh"] + lengths["shank"]
    hip = STEP_HIP_HEIGHT_FRACTION * leg
    return 2.0 * math.sqrt(leg**2 - hip**2)


def lipm_bound(direction_deg: float, *, variant: str = "nominal", duration_s: float = 0.2,
               latency_s: float | None = None, steps: int | None = 0,
               step_time_s: float = STEP_TIME_S) -> dict:
    """The LIPM capturability bound for pushes in ``direction_deg`` with ``steps`` steps
    (None: any number).

    ``latency_s`` is from push start to the reaction (None: the push duration, paper VI).
    """
    if steps is not None and steps < 0:
        raise ValueError(f"steps must be >= 0, got {steps}")
    latency = duration_s if latency_s is None else latency_s
    ix = ModelIndex.of(load(variant)[0])
    com, polygon = stance_support(variant)
    omega = math.sqrt(ix.gravity_mps2 / com[2])
    edge = edge_distance_m(polygon, com, direction_deg)
    mass = ix.total_mass_kg
    length = step_length_m(variant) if steps != 0 else 0.0
    capture = capture_extent_m(edge, length, omega, step_time_s, steps)
    impulse = zero_step_impulse_kgms(mass, omega, edge, duration_s, latency, capture)
    instant = instant_impulse_kgms(mass, omega, capture)
    return {
        "direction_deg": direction_deg,
        "steps": steps,
        "variant": variant,
        "duration_s": duration_s,
        "latency_s": latency,
        "com_height_m": float(com[2]),
        "omega_radps": omega,
        "edge_distance_m": edge,
        "step_length_m": length,
        "step_time_s": step_time_s if steps != 0 else 0.0,
        "capture_extent_m": capture,
        "max_impulse_kgms": impulse,
        "max_impulse_per_mass_mps": impulse / mass,
        "instant_impulse_kgms": instant,
        "instant_impulse_per_mass_mps": instant / mass,
        "assumptions": ASSUMPTIONS,
    }


def limits(directions_deg: list[float], *, variant: str = "nominal", duration_s: float = 0.2,
           latency_s: float | None = None, steps: int | None = 0) -> list[dict]:
    """:func:`lipm_bound` for each direction, in order."""
    return [lipm_bound(d, variant=variant, duration_s=duration_s, latency_s=latency_s,
                       steps=steps) for d in directions_deg]
