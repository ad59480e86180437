"""Speed controller on the truth plant: allocation, start/stop profile with hold, reverse."""
import math

import numpy as np
import pytest

from awoisv_ros.sim import PlantConfig, PlantState, SpeedController, TruthPlant
from awoisv_ros.vehicle import GRAVITY, VehicleParams

VEHICLE = VehicleParams.default()
N = VEHICLE.n_wheels
DT = 0.02


def _state(vx=0.0, vy=0.0, delta=None, omega=None):
    delta = np.zeros(N) if delta is None else np.asarray(delta, dtype=float)
    omega = np.zeros(N) if omega is None else np.asarray(omega, dtype=float)
    return PlantState(0.0, 0.0, 0.0, 0.0, vx, vy, 0.0, omega, delta, np.zeros(N))


def _profile(t, peak, ramp, cruise):
    """Trapezoid 0 -> peak -> 0 (m/s) with ramps of `ramp` s and `cruise` s at peak; (v, a)."""
    accel = peak / ramp
    if t < ramp:
        return accel * t, accel
    if t < ramp + cruise:
        return peak, 0.0
    if t < 2 * ramp + cruise:
        return peak - accel * (t - ramp - cruise), -accel
    return 0.0, 0.0


def _run_profile(peak, ramp, cruise, tail):
    plant = TruthPlant(VEHICLE, PlantConfig.default())  # noise on: the loop uses measurements
    plant.reset()
    controller = SpeedController(VEHICLE)
    log = []
    for k in range(int(round((2 * ramp + cruise + tail) / DT))):
        v_ref, a_ref = _profile(k * DT, peak, ramp, cruise)
        torque = controller.torques(v_ref, a_ref, plant.measure(), DT)
        assert np.all(np.abs(torque) <= VEHICLE.max_wheel_torque)
        s = plant.step(np.zeros(N), torque, DT)
        log.append((s.t, v_ref, s.v, s.x, controller.holding))
    return np.array(log)


def test_allocation_follows_static_load_and_wheel_direction():
    controller = SpeedController(VEHICLE, kp=0.0, ki=0.0)
    torque = controller.torques(1.0, 0.5, _state(vx=1.0), DT)
    share = VEHICLE.static_wheel_loads / (VEHICLE.mass * GRAVITY)
    np.testing.assert_allclose(torque, VEHICLE.wheel_radius * VEHICLE.mass * 0.5 * share)
    delta = np.zeros(N)
    delta[0], delta[1] = 0.5, -math.pi / 2  # one wheel turned, one across the drive direction
    torque = controller.torques(1.0, 0.5, _state(vx=1.0, delta=delta), DT)
    base = VEHICLE.wheel_radius * VEHICLE.mass * 0.5 * share
    assert torque[0] == pytest.approx(base[0] * math.cos(0.5))
    assert abs(torque[1]) < 1e-9
    # crab at 60 deg: the direction comes from the velocity, wheels aligned with it get full share
    beta = math.radians(60.0)
    torque = controller.torques(2.0, 0.5, _state(2 * math.cos(beta), 2 * math.sin(beta),
                                                 delta=np.full(N, beta)), DT)
    np.testing.assert_allclose(torque, base)
    big = controller.torques(1.0, 50.0, _state(vx=1.0), DT)
    np.testing.assert_allclose(big, VEHICLE.max_wheel_torque)


def test_direction_at_standstill_comes_from_wheel_angles():
    controller = SpeedController(VEHICLE)
    beta = math.radians(40.0)
    assert controller.drive_direction(_state(delta=np.full(N, beta))) == pytest.approx(beta)
    assert controller.drive_direction(_state(vx=1.0), beta_ref=0.3) == 0.3
    lateral = _state(vx=-1e-3, vy=2.0)  # beta jumps to about -90 deg, beta_ref keeps the sign
    assert controller.signed_speed(lateral, math.pi / 2) == pytest.approx(2.0, rel=1e-6)


def test_start_cruise_stop_and_hold():
    log = _run_profile(peak=8.0, ramp=4.0, cruise=1.0, tail=3.0)
    t, v_ref, v, x, holding = log.T
    moving = t < 9.0
    assert np.max(np.abs(v[moving] - v_ref[moving])) < 0.15
    cruise = (t > 4.5) & (t < 5.0)
    assert np.max(np.abs(v[cruise] - 8.0)) < 0.1
    # stopping with noisy speed feedback (sigma 0.02 m/s): at most a brief, millimetre roll-back
    assert v.min() > -0.02 and x.max() - x[-1] < 5e-3
    after = t > 10.0
    assert np.all(holding[after] == 1.0)
    assert np.max(np.abs(v[after])) < 1e-3
    assert np.ptp(x[after]) < 2e-4  # no creep while holding
    assert x[-1] == pytest.approx(8.0 * (4.0 + 1.0), rel=0.03)  # area under the profile


def test_reverse_and_stop():
    log = _run_profile(peak=-2.0, ramp=2.0, cruise=2.0, tail=2.0)
    t, v_ref, v, x, holding = log.T
    cruise = (t > 3.0) & (t < 4.0)
    assert np.max(np.abs(v[cruise] + 2.0)) < 0.05
    assert x[-1] == pytest.approx(-2.0 * (2.0 + 2.0), rel=0.05)
    assert holding[-1] == 1.0 and abs(v[-1]) < 1e-3


def test_bad_inputs_raise():
    controller = SpeedController(VEHICLE)
    for bad in (math.nan, math.inf):
        with pytest.raises(ValueError, match="v_ref"):
            controller.torques(bad, 0.0, _state(), DT)
        with pytest.raises(ValueError, match="a_ref"):
            controller.torques(0.0, bad, _state(), DT)
    with pytest.raises(ValueError, match="dt"):
        controller.torques(1.0, 0.0, _state(), 0.0)
    with pytest.raises(ValueError, match="beta_ref"):
        controller.torques(1.0, 0.0, _state(), DT, beta_ref=math.nan)
    with pytest.raises(ValueError, match="kp"):
        SpeedController(VEHICLE, kp=-1.0)


def test_ecu_speed_ramp_limits_the_set_point_change_and_gives_its_slope_as_feed_forward():
    from awoisv_ros.sim.speed_control import SpeedRamp
    ramp = SpeedRamp(1.0)
    assert ramp.step(5.0, 2.0, 0.02) == (pytest.approx(1.04), pytest.approx(2.0))    # limited: slope
    v, a = ramp.step(1.05, 2.0, 0.02)                                                 # within reach
    assert v == pytest.approx(1.05) and a == 0.0
    v, a = ramp.step(0.0, 2.0, 0.02)                                                  # safe stop: down
    assert v == pytest.approx(1.01) and a == pytest.approx(-2.0)
