"""The verdict on synthetic traces: each failure reason, and a clean recovery."""

from __future__ import annotations

import numpy as np
import pytest

from pushlab.sim.outcome import Trace, classify

DT = 0.001
T = np.arange(0, 5.4, DT)
N = len(T)


def _trace(**overrides) -> Trace:
    feet = np.zeros((N, 2, 3))
    feet[:, 0, 1], feet[:, 1, 1] = 0.14, -0.14
    steps = np.repeat(np.arange(N), 4)
    sides = np.tile([0, 0, 1, 1], N)
    base = dict(time_s=T, pelvis_z_m=np.full(N, 0.92), com_vel_mps=np.zeros((N, 3)),
                torso_up_z=np.ones(N), sole_pos_m=feet, contact_step=steps,
                contact_foot_side=sides, push_start_s=0.2, push_end_s=0.4,
                standing_pelvis_z_m=0.92, in_place=True, unstable=False)
    base.update(overrides)
    return Trace(**base)


def test_quiet_trace_is_recovered_at_once() -> None:
    out = classify(_trace())
    assert out.recovered and out.failure_reason is None
    assert out.time_to_settle_s == 0.0 and out.steps_taken == 0 and out.max_foot_displacement_m == 0


def test_settle_time_is_when_the_com_stops_for_good() -> None:
    vel = np.zeros((N, 3))
    vel[(T > 0.2) & (T < 1.5), 0] = 0.3
    out = classify(_trace(com_vel_mps=vel))
    assert out.recovered and out.time_to_settle_s == pytest.approx(1.1, abs=2 * DT)


def test_pelvis_low_and_non_foot_contact_report_the_first_to_happen() -> None:
    z = np.full(N, 0.92)
    z[T > 2.0] = 0.5
    assert classify(_trace(pelvis_z_m=z)).failure_reason == "pelvis_low"
    steps = np.append(np.repeat(np.arange(N), 4), [int(1.0 / DT)])
    sides = np.append(np.tile([0, 0, 1, 1], N), [-1])
    order = np.argsort(steps, kind="stable")
    out = classify(_trace(pelvis_z_m=z, contact_step=steps[order], contact_foot_side=sides[order]))
    assert out.failure_reason == "non_foot_contact" and not out.recovered


def test_moving_or_tilted_at_the_end_is_not_settled() -> None:
    vel = np.zeros((N, 3))
    vel[-1, 1] = 0.06
    assert classify(_trace(com_vel_mps=vel)).failure_reason == "not_settled"
    up = np.ones(N)
    up[-1] = np.cos(np.radians(25))
    assert classify(_trace(torso_up_z=up)).failure_reason == "not_settled"


def test_a_lifted_foot_is_a_step_not_an_in_place_success() -> None:
    keep = ~((np.repeat(np.arange(N), 4) >= 600) & (np.repeat(np.arange(N), 4) < 800)
             & (np.tile([0, 0, 1, 1], N) == 1))
    steps = np.repeat(np.arange(N), 4)[keep]
    sides = np.tile([0, 0, 1, 1], N)[keep]
    in_place = classify(_trace(contact_step=steps, contact_foot_side=sides))
    assert in_place.failure_reason == "stepped"
    assert in_place.steps_taken == 1 and in_place.stepping_foot == "right"
    stepping = classify(_trace(contact_step=steps, contact_foot_side=sides, in_place=False))
    assert stepping.recovered and stepping.touchdowns[0].time_s == pytest.approx(0.8)


def test_a_foot_sliding_three_cm_is_stepped() -> None:
    feet = _trace().sole_pos_m.copy()
    feet[T > 1.0, 0, 0] = 0.031
    assert classify(_trace(sole_pos_m=feet)).failure_reason == "stepped"
    feet[T > 1.0, 0, 0] = 0.029
    assert classify(_trace(sole_pos_m=feet)).recovered


def test_unstable_wins() -> None:
    assert classify(_trace(unstable=True)).failure_reason == "sim_unstable"


def test_a_stepping_strategy_must_take_its_number_of_steps() -> None:
    keep = ~((np.repeat(np.arange(N), 4) >= 600) & (np.repeat(np.arange(N), 4) < 800)
             & (np.tile([0, 0, 1, 1], N) == 1))
    steps, sides = np.repeat(np.arange(N), 4)[keep], np.tile([0, 0, 1, 1], N)[keep]
    one = dict(contact_step=steps, contact_foot_side=sides, in_place=False)
    assert classify(_trace(**one, required_steps=1)).recovered
    two = classify(_trace(**one, required_steps=2))
    assert two.failure_reason == "wrong_step_count" and two.steps_taken == 1
