"""The double step's trailing-foot path (control/trailing_step.py): it leaves the foot where
it is, clears the floor, arrives over the aim at rest, and its velocity is the derivative
of its position."""

from __future__ import annotations

import numpy as np
import pytest

from pushlab.control import trailing_step as T

START = np.array([0.0, -0.2, 0.075])
AIM = np.array([0.35, -0.1, 0.075])
PATH = T.FootPath(START, AIM, start_s=1.0, duration_s=0.5)
VIA = np.array([0.5, -0.3])
CURVED = T.FootPath(START, AIM, start_s=1.0, duration_s=0.5, via_xy_m=VIA)
"""A route around an obstacle: the horizontal part bends toward VIA (a Bézier control point)."""


@pytest.mark.parametrize("path", [PATH, CURVED])
def test_the_path_starts_at_the_foot_and_ends_over_the_aim_at_rest(path: T.FootPath) -> None:
    goal, vel = path.at(1.0)
    np.testing.assert_allclose(goal, START, atol=1e-12)
    np.testing.assert_allclose(vel, 0.0, atol=1e-12)
    goal, vel = path.at(1.5 - 1e-9)
    np.testing.assert_allclose(goal, AIM, atol=1e-6)
    np.testing.assert_allclose(vel, 0.0, atol=1e-6)
    goal, vel = path.at(2.0)
    np.testing.assert_allclose(goal, AIM - [0.0, 0.0, T.PRESS_M], atol=1e-12)
    np.testing.assert_allclose(vel, 0.0, atol=1e-12)


def test_the_foot_rises_before_it_moves_and_clears_the_floor_on_the_way() -> None:
    times = np.linspace(1.0, 1.5, 201)
    goals = np.array([PATH.at(t)[0] for t in times])
    lifting = times < 1.0 + T.LIFT_FRACTION * 0.5 - 1e-9
    assert np.abs(goals[lifting, :2] - START[:2]).max() < 1e-12
    middle = (times > 1.15) & (times < 1.25)
    assert np.all(goals[middle, 2] >= START[2] + T.CLEARANCE_M - 1e-9)


@pytest.mark.parametrize("path", [PATH, CURVED])
@pytest.mark.parametrize("time_s", [1.03, 1.16, 1.22, 1.34, 1.42, 1.47])
def test_the_path_velocity_is_the_derivative_of_its_position(time_s: float, path: T.FootPath) -> None:
    """Away from the joins of its pieces (there the central difference sees the jump in
    the second derivative)."""
    h = 1e-6
    numeric = (path.at(time_s + h)[0] - path.at(time_s - h)[0]) / (2 * h)
    np.testing.assert_allclose(path.at(time_s)[1], numeric, atol=1e-5)


def test_the_curved_path_bends_toward_its_control_point_and_keeps_the_height() -> None:
    """Halfway along (the smoothstep's midpoint) the Bézier curve is at
    (start + 2 via + aim) / 4, and its heights are the straight path's."""
    halfway_s = 1.0 + 0.5 * (T.LIFT_FRACTION + 1.0) * 0.5
    np.testing.assert_allclose(CURVED.at(halfway_s)[0][:2], (START[:2] + 2 * VIA + AIM[:2]) / 4, atol=1e-12)
    for time_s in np.linspace(1.0, 1.6, 13):
        assert CURVED.at(time_s)[0][2] == pytest.approx(PATH.at(time_s)[0][2], abs=1e-12)
