"""Wheel command shaping without ROS: geometry, clip, rate limit against the previous command
or the measured angles, standstill hold."""
import math

import numpy as np
import pytest

from awoisv_ros import kinematics
from awoisv_ros.wheel_command import StandstillRule, WheelCommandShaper

NS = 1_000_000_000


@pytest.fixture
def shaper(vehicle):
    return WheelCommandShaper(vehicle.wheel_positions, vehicle.steer_max, math.radians(30.0), 0.06)


def test_first_command_is_the_icr_geometry_with_zero_rates(shaper, vehicle):
    angles, rates = shaper.command(0.05, 0.1, 0)
    np.testing.assert_array_equal(angles, kinematics.wheel_angles(0.05, 0.1, vehicle.wheel_positions))
    assert np.all(rates == 0.0) and shaper.clipped == shaper.rate_limited == 0


def test_angles_are_clipped_to_the_limit(vehicle):
    shaper = WheelCommandShaper(vehicle.wheel_positions, math.radians(10.0), 100.0, 0.06)
    angles, _ = shaper.command(0.0, math.radians(20.0), 0)       # crab at 20 deg: every wheel 20 deg
    np.testing.assert_allclose(angles, math.radians(10.0))
    assert shaper.clipped == 1


def test_rate_limit_uses_the_time_between_stamps_bounded_by_max_dt(shaper):
    shaper.command(0.0, 0.0, 0)
    rate, step_s = math.radians(30.0), 0.02
    angles, rates = shaper.command(0.0, math.radians(20.0), int(step_s * NS))
    np.testing.assert_allclose(angles, rate * step_s)            # 0.6 deg in 20 ms
    np.testing.assert_allclose(rates, rate)
    assert shaper.rate_limited == 1
    angles2, _ = shaper.command(0.0, math.radians(20.0), int(10 * NS))   # 10 s later: at most max_dt
    np.testing.assert_allclose(angles2 - angles, rate * 0.06)


def test_measured_angles_start_the_rate_limit_of_the_first_command(shaper):
    shaper.prime(np.full(8, math.radians(-5.0)))
    shaper.last_t_ns = 0
    angles, _ = shaper.command(0.0, math.radians(5.0), int(0.02 * NS))
    np.testing.assert_allclose(angles, math.radians(-5.0) + math.radians(30.0) * 0.02)


def test_standstill_holds_the_previous_command(shaper):
    first, _ = shaper.command(0.0, 0.0, 0)
    held, rates = shaper.command(0.1, 0.3, int(0.02 * NS), at_standstill=True)
    np.testing.assert_array_equal(held, first)
    assert np.all(rates == 0.0) and shaper.held == 1


@pytest.mark.parametrize("v, set_point, safe_stop, holds", [
    (0.0, None, False, True),      # no speed command yet
    (0.0, 0.0, False, True),
    (0.0, 0.3, False, False),      # motion demanded
    (0.0, 0.3, True, True),        # a safe stop demands none
    (0.2, 0.0, False, False),      # moving
    (-0.01, 0.01, False, True),
])
def test_standstill_rule(v, set_point, safe_stop, holds):
    assert StandstillRule(True, 0.05).holds(v, set_point, safe_stop) is holds
    assert StandstillRule(False, 0.05).holds(v, set_point, safe_stop) is False
