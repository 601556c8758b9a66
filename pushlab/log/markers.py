"""The balance markers of a trial as ``foxglove.SceneUpdate`` messages on three topics.

The same marks as the rerun recording (:mod:`pushlab.log.rerun_log`), in the ``world``
frame, at the drawn steps of a :class:`~pushlab.log.balance.Balance`. ``/markers/balance``
holds the entities ``com`` (ground marker, trail, plumb line), ``cop``, ``capture_point``
and ``support_polygon``; ``/markers/forces`` holds ``contact_forces`` (one arrow per loaded
foot, at its CoP) and ``push``; ``/markers/footsteps`` the ``footsteps`` entity, sent when a
footstep is added. An entity is replaced by the next message with its id, and deleted while
it does not exist (CoP and support polygon with nothing loaded, the push outside the push).
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from pushlab.log import foxglove as F
from pushlab.log.balance import Balance
from pushlab.log.push_arrow import push_arrows
from pushlab.log.story import footsteps
from pushlab.log.style import (
    COLORS,
    GRF_M_PER_WEIGHT,
    LIFT_M,
    MARKER_DIAMETER_M,
    MARKER_Z_M,
    STEP_COLOR,
    TRAIL_EVERY,
    TRAIL_S,
    on_ground,
)
from pushlab.trials.run import TrialResult

MARKER_TOPICS = ("/markers/balance", "/markers/forces", "/markers/footsteps")

Stamped = tuple[int, str, dict]


def _update(entities: list[dict] | None = None, deletions: list[dict] | None = None) -> dict:
    return {"deletions": deletions or [], "entities": entities or []}


def _balance(i: int, t_ns: int, bal: Balance, track: list[dict], trail_n: int) -> dict:
    """``track``: the CoM's ground projection at every drawn step, as foxglove points."""
    com = on_ground(bal.com_m[i], MARKER_Z_M["com"])
    trail = [*track[max(0, i - trail_n):i:TRAIL_EVERY], track[i]]
    entities = [F.entity(
        "com", t_ns, spheres=[F.sphere(com, MARKER_DIAMETER_M["com"], COLORS["com"])],
        lines=[F.line(trail, COLORS["com"], 0.01),
               F.line(F.xyz_list(np.array([bal.com_m[i], com])), COLORS["com"], 0.006)]),
        F.entity("capture_point", t_ns, spheres=[F.sphere(
            on_ground(bal.capture_point_m[i], MARKER_Z_M["capture_point"]),
            MARKER_DIAMETER_M["capture_point"],
            COLORS["capture_point"])])]
    deletions = []
    cop = bal.cop_m[i]
    if np.isfinite(cop).all():
        entities.append(F.entity("cop", t_ns, spheres=[F.sphere(
            on_ground(cop, MARKER_Z_M["cop"]), MARKER_DIAMETER_M["cop"], COLORS["cop"])]))
    else:
        deletions.append(F.deletion("cop", t_ns))
    poly = bal.support[i]
    if len(poly):
        pts = F.xyz_list(np.column_stack([poly, np.full(len(poly), LIFT_M)]))
        fill = [F.fan(pts, COLORS["support"], 0.25)] if len(poly) > 2 else []
        entities.append(F.entity("support_polygon", t_ns, triangles=fill, lines=[
            F.line(pts, COLORS["support"], 0.012, loop=len(poly) > 2)]))
    else:
        deletions.append(F.deletion("support_polygon", t_ns))
    return _update(entities, deletions)


def _contact_arrows(i: int, bal: Balance, weight_n: float) -> list[dict]:
    return [F.arrow(on_ground(bal.foot_cop_m[i, s]),
                    (0.0, 0.0, float(bal.foot_force_n[i, s]) / weight_n * GRF_M_PER_WEIGHT),
                    COLORS["grf"], 0.02)
            for s in (0, 1)
            if bal.foot_force_n[i, s] > 0 and np.isfinite(bal.foot_cop_m[i, s]).all()]


def marker_messages(result: TrialResult, bal: Balance) -> Iterator[Stamped]:
    """Every marker topic's SceneUpdates in time order (footsteps only when they change)."""
    ep = result.episode
    weight_n = ep.info.total_mass_kg * ep.info.gravity_mps2
    dt_s = float(bal.time_s[1] - bal.time_s[0]) if len(bal.steps) > 1 else 1.0
    trail_n = max(2, round(TRAIL_S / dt_s))
    track = F.xyz_list(on_ground(bal.com_m))
    origins, vectors, on = push_arrows(result, bal.steps)
    force_n = np.linalg.norm(ep.push_force_n[bal.steps], axis=1)
    pushed = np.cumsum(on) - 1
    steps_by_time = footsteps(result)
    shown = 0
    was_on = False
    for i, t_s in enumerate(bal.time_s.tolist()):
        t_ns = F.ns(t_s)
        yield t_ns, "/markers/balance", _balance(i, t_ns, bal, track, trail_n)
        forces = [F.entity("contact_forces", t_ns, arrows=_contact_arrows(i, bal, weight_n))]
        if on[i]:
            k = pushed[i]
            forces.append(F.entity(
                "push", t_ns, arrows=[F.arrow(origins[k], vectors[k], COLORS["push"], 0.04)],
                texts=[F.text(origins[k], f"{force_n[i]:.0f} N", COLORS["push"])]))
        gone = [F.deletion("push", t_ns)] if was_on and not on[i] else []
        yield t_ns, "/markers/forces", _update(forces, gone)
        was_on = bool(on[i])
        due = sum(1 for f in steps_by_time if f.time_s <= t_s)
        if due > shown:
            shown = due
            marks = steps_by_time[:due]
            yield t_ns, "/markers/footsteps", _update([F.entity(
                "footsteps", t_ns,
                spheres=[F.sphere(on_ground(f.position_m), MARKER_DIAMETER_M["aim"] * 0.8,
                                  COLORS[STEP_COLOR[f.kind]]) for f in marks],
                texts=[F.text(on_ground(f.position_m) + np.array([0, 0, 0.05]), f.label,
                              COLORS[STEP_COLOR[f.kind]]) for f in marks])])
