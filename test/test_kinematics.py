"""Tests of awoisv_ros.kinematics: theta_R-beta_R map, wheel angles, Jacobian, motion modes."""
import dataclasses
import itertools
import math

import numpy as np
import pytest

from awoisv_ros import kinematics as kin
from awoisv_ros.kinematics import MotionMode
from awoisv_ros.vehicle import VehicleParams

HALF_PI = math.pi / 2
VEH = VehicleParams.default()
POS = VEH.wheel_positions
X, Y = POS[:, 0], POS[:, 1]
LEFT = Y > 0


def _random_inputs(n, seed, lim=HALF_PI - 1e-3):
    rng = np.random.default_rng(seed)
    return rng.uniform(-lim, lim, n), rng.uniform(-lim, lim, n)


# ----------------------------------------------------------------------------- wheel angles
def test_straight_driving_gives_all_wheels_at_beta_R():
    beta = np.linspace(-1.55, 1.55, 63)
    delta = kin.wheel_angles(np.zeros_like(beta), beta, POS)
    assert delta.shape == (63, 8)
    np.testing.assert_allclose(delta, np.repeat(beta[:, None], 8, axis=1), atol=1e-15)
    np.testing.assert_allclose(kin.wheel_angles(0.0, HALF_PI, POS), HALF_PI)
    # beta_R = -pi/2 is the same rolling line: +pi/2 by default, -pi/2 for an actuator coming from below
    np.testing.assert_allclose(kin.wheel_angles(0.0, -HALF_PI, POS), HALF_PI)
    np.testing.assert_allclose(kin.wheel_angles(0.0, -HALF_PI, POS, previous=-1.0), -HALF_PI)


def test_vectorised_call_matches_scalar_calls():
    theta, beta = _random_inputs(12, 1)
    theta, beta = theta.reshape(3, 4), beta.reshape(3, 4)
    delta = kin.wheel_angles(theta, beta, POS)
    assert delta.shape == (3, 4, 8)
    jac = kin.wheel_angle_jacobian(theta, beta, POS)
    for i, j in itertools.product(range(3), range(4)):   # scalar calls take math.sin/cos
        np.testing.assert_array_equal(delta[i, j], kin.wheel_angles(theta[i, j], beta[i, j], POS))
        np.testing.assert_array_equal(jac[i, j], kin.wheel_angle_jacobian(theta[i, j], beta[i, j], POS))


def test_rolling_direction_is_perpendicular_to_icr_radius():
    theta, beta = _random_inputs(4000, 2)
    theta = np.where(np.abs(theta) < 1e-3, 1e-3, theta)  # finite ICR
    delta = kin.wheel_angles(theta, beta, POS)
    cot = 1.0 / np.tan(theta)
    b0, c0 = (-cot * np.sin(beta))[:, None], (cot * np.cos(beta))[:, None]  # SPEC.md map
    wx, wy = X - b0, Y - c0  # ICR -> wheel
    dot = np.cos(delta) * wx + np.sin(delta) * wy
    assert np.all(np.abs(dot) <= 1e-9 * np.hypot(wx, wy))


def test_rolling_direction_is_parallel_to_rigid_body_wheel_velocity():
    # Independent of the ICR: unit CG speed in direction beta_R with yaw rate tan(theta_R), all
    # scaled by cos(theta_R) so theta_R = 0 and +-pi/2 are included.
    theta, beta = _random_inputs(4000, 3, lim=HALF_PI)
    theta[:5] = [0.0, HALF_PI, -HALF_PI, 1e-14, -1e-14]
    delta = kin.wheel_angles(theta, beta, POS)
    ct, st = np.cos(theta)[:, None], np.sin(theta)[:, None]
    vwx = ct * np.cos(beta)[:, None] - st * Y
    vwy = ct * np.sin(beta)[:, None] + st * X
    cross = np.cos(delta) * vwy - np.sin(delta) * vwx
    assert np.all(np.abs(cross) <= 1e-12 * (1 + np.hypot(vwx, vwy)))


def test_angles_lie_in_half_open_interval():
    theta, beta = _random_inputs(20000, 4, lim=HALF_PI)
    delta = kin.wheel_angles(theta, beta, POS)
    assert np.all(delta > -HALF_PI) and np.all(delta <= HALF_PI)
    for t, b in [(0.0, -HALF_PI), (HALF_PI, HALF_PI), (-HALF_PI, -HALF_PI), (0.0, 0.0)]:
        d = kin.wheel_angles(t, b, POS)
        assert np.all(d > -HALF_PI) and np.all(d <= HALF_PI)


@pytest.mark.parametrize("h", [1e-5, 1e-9, 1e-13])
def test_no_singularity_at_straight_driving(h):
    beta = np.linspace(-1.4, 1.4, 29)
    at0 = kin.wheel_angles(np.zeros_like(beta), beta, POS)
    # |d delta / d theta_R| = |x cos b + y sin b| <= |x| + |y| < 5 at theta_R = 0
    for side in (+h, -h):
        near = kin.wheel_angles(np.full_like(beta, side), beta, POS)
        assert np.all(np.isfinite(near))
        assert np.max(np.abs(near - at0)) <= 5.0 * h + 1e-15


@pytest.mark.parametrize("b0", [10.0, 0.5, -20.0])
def test_limit_rule_on_a_wheel_lateral_line(b0):
    """ICR on the left wheels' line C0 = +M/2: left wheels at +-pi/2, `previous` picks the side."""
    theta, beta = kin.inputs_from_icr(b0, VEH.half_track)
    on_line = kin.wheel_angles(theta, beta, POS)
    np.testing.assert_allclose(on_line[LEFT], HALF_PI)  # default side
    assert np.all(np.abs(on_line[~LEFT]) < HALF_PI)
    step = 1e-7
    below = kin.wheel_angles(*kin.inputs_from_icr(b0, VEH.half_track - step), POS)
    above = kin.wheel_angles(*kin.inputs_from_icr(b0, VEH.half_track + step), POS)
    # the one-sided limits of arctan((x - B0) / (C0 - y)): +-(pi/2) sgn(B0 - x)
    side = np.sign(b0 - X[LEFT])
    np.testing.assert_allclose(below[LEFT], HALF_PI * side, atol=1e-5)
    np.testing.assert_allclose(above[LEFT], -HALF_PI * side, atol=1e-5)
    for approach in (below, above):
        chosen = kin.wheel_angles(theta, beta, POS, previous=approach)
        np.testing.assert_allclose(chosen[LEFT], np.sign(approach[LEFT]) * HALF_PI)  # continuity
        np.testing.assert_array_equal(chosen[~LEFT], on_line[~LEFT])  # `previous` only acts on the line


def test_icr_on_a_wheel_pivot_gives_zero_angle_and_zero_jacobian_row():
    theta, beta = kin.inputs_from_icr(X[0], Y[0])  # axle 1 left pivot
    delta = kin.wheel_angles(theta, beta, POS)
    assert delta[0] == 0.0
    assert kin.wheel_angles(theta, beta, POS, previous=-1.0)[0] == 0.0
    # the other wheel of the axle is perpendicular to the axle line through the ICR
    np.testing.assert_allclose(delta[1], 0.0, atol=1e-12)
    jac = kin.wheel_angle_jacobian(theta, beta, POS)
    np.testing.assert_array_equal(jac[0], 0.0)
    assert np.all(np.isfinite(jac))


@pytest.mark.parametrize("theta", [HALF_PI, -HALF_PI])
def test_icr_at_cg_puts_wheels_perpendicular_to_their_position(theta):
    for beta in (-1.2, 0.0, 0.7, HALF_PI):
        delta = kin.wheel_angles(theta, beta, POS)
        np.testing.assert_allclose(np.cos(delta) * X + np.sin(delta) * Y, 0.0, atol=1e-12)
    b0, c0 = kin.icr(theta, 0.7)
    assert abs(b0) < 1e-15 and abs(c0) < 1e-15


# ----------------------------------------------------------------------------- ICR and inverses
def test_icr_matches_the_spec_map():
    theta, beta = _random_inputs(200, 5)
    for t, b in zip(theta, beta):
        b0, c0 = kin.icr(t, b)
        assert b0 == pytest.approx(-math.sin(b) / math.tan(t), rel=1e-12)
        assert c0 == pytest.approx(math.cos(b) / math.tan(t), rel=1e-12)


def test_icr_at_straight_driving_is_at_infinity():
    assert kin.icr(0.0, 0.0) == (0.0, math.inf)  # LoSDM: B0 finite, C0 infinite
    assert kin.icr(0.0, 0.4) == (-math.inf, math.inf)  # DSDM: both infinite
    assert kin.icr(0.0, -0.4) == (math.inf, math.inf)
    assert kin.icr(0.0, HALF_PI) == (-math.inf, 0.0)  # LaSDM: B0 infinite, C0 finite
    assert kin.icr(0.0, -HALF_PI) == (math.inf, 0.0)
    for b in (0.4, -0.4, 1.3):  # the signs are those of the limit theta_R -> 0+
        b0_small, c0_small = kin.icr(1e-9, b)
        b0, c0 = kin.icr(0.0, b)
        assert math.copysign(1, b0) == math.copysign(1, b0_small) and c0 > 0 and c0_small > 0


def test_inputs_from_icr_inverts_icr():
    theta, beta = _random_inputs(500, 6)
    theta = np.where(np.abs(theta) < 1e-3, 1e-3, theta)
    for t, b in zip(theta, beta):
        t2, b2 = kin.inputs_from_icr(*kin.icr(t, b))
        assert t2 == pytest.approx(t, abs=1e-12) and b2 == pytest.approx(b, abs=1e-12)


def test_icr_inverts_inputs_from_icr():
    rng = np.random.default_rng(7)
    icrs = list(rng.uniform(-30, 30, (300, 2))) + [(5.0, 0.0), (-2.0, 0.0), (0.0, 3.0), (0.0, -3.0)]
    for b0, c0 in icrs:
        t, b = kin.inputs_from_icr(b0, c0)
        assert abs(t) <= HALF_PI and abs(b) <= HALF_PI
        b1, c1 = kin.icr(t, b)
        assert b1 == pytest.approx(b0, abs=1e-9) and c1 == pytest.approx(c0, abs=1e-9)
    assert kin.inputs_from_icr(0.0, 0.0) == (HALF_PI, 0.0)
    assert kin.inputs_from_icr(3.0, math.inf) == (0.0, 0.0)
    assert kin.inputs_from_icr(3.0, -math.inf) == (0.0, 0.0)
    assert kin.inputs_from_icr(math.inf, 1.0) == (0.0, HALF_PI)
    with pytest.raises(ValueError):
        kin.inputs_from_icr(math.inf, -math.inf)
    with pytest.raises(ValueError):
        kin.inputs_from_icr(math.nan, 1.0)


def test_inputs_from_radius():
    for radius in (40.0, -40.0, 1.0, -0.3, 1e6):
        for beta in (0.0, 0.5, -HALF_PI):
            t, b = kin.inputs_from_radius(radius, beta)
            assert b == beta and 1.0 / math.tan(t) == pytest.approx(radius, rel=1e-12)
            b0, c0 = kin.icr(t, b)
            assert b0 == pytest.approx(-radius * math.sin(beta), abs=1e-9 * abs(radius))
            assert c0 == pytest.approx(radius * math.cos(beta), abs=1e-9 * abs(radius))
    assert kin.inputs_from_radius(math.inf, 0.3) == (0.0, 0.3)
    assert kin.inputs_from_radius(-math.inf, 0.3) == (0.0, 0.3)
    assert kin.inputs_from_radius(0.0, 0.3) == (HALF_PI, 0.3)
    # the paper's figure-eight: R = 40 m turning left, beta_R = 30 deg
    t, b = kin.inputs_from_radius(40.0, math.radians(30))
    assert t == pytest.approx(math.atan(1 / 40)) and t > 0
    for bad in [(math.nan, 0.0), (1.0, math.nan), (1.0, 2.0), (1.0, math.inf)]:
        with pytest.raises(ValueError):
            kin.inputs_from_radius(*bad)


# ----------------------------------------------------------------------------- motion modes
def _mode_at_icr(b0, c0, vehicle=VEH):
    return kin.motion_mode(*kin.inputs_from_icr(b0, c0), vehicle)


def test_straight_driving_modes():
    assert kin.motion_mode(0.0, 0.0, VEH) is MotionMode.LoSDM
    for beta in (0.4, -1.0, 1.5):
        assert kin.motion_mode(0.0, beta, VEH) is MotionMode.DSDM
    assert kin.motion_mode(0.0, HALF_PI, VEH) is MotionMode.LaSDM
    assert kin.motion_mode(0.0, -HALF_PI, VEH) is MotionMode.LaSDM


@pytest.mark.parametrize("b0, c0", [(0.0, 1.5), (2.0, -1.37), (-50.0, 3.0), (10.0, 40.0), (-3.55, -200.0)])
def test_losm_when_icr_outside_the_track(b0, c0):
    assert _mode_at_icr(b0, c0) is MotionMode.LoSM


@pytest.mark.parametrize("b0, c0", [(5.0, 0.3), (-4.0, -1.0), (100.0, 0.0), (-3.6, 1.35)])
def test_lasm_when_icr_inside_the_track_and_outside_the_axle_span(b0, c0):
    assert _mode_at_icr(b0, c0) is MotionMode.LaSM


@pytest.mark.parametrize("b0, c0", [(0.0, 0.0), (2.0, 0.5), (-3.5, -1.3), (3.54, 1.35)])
def test_psm_when_icr_inside_the_wheel_envelope(b0, c0):
    assert _mode_at_icr(b0, c0) is MotionMode.PSM


def test_mode_boundaries_are_exact():
    # |C0| = M/2 exactly: choose the track so that the ICR of (0.6, 0) lies on the wheel line.
    _, c0 = kin.icr(0.6, 0.0)
    on_track = dataclasses.replace(VEH, track=2.0 * c0)
    assert on_track.half_track == c0
    assert kin.motion_mode(0.6, 0.0, on_track) is MotionMode.PSM  # lateral group, B0 = 0 inside
    assert kin.motion_mode(0.6, 0.0, dataclasses.replace(VEH, track=2.0 * c0 * (1 - 1e-12))) is MotionMode.LoSM
    # B0 = X_A1 and B0 = X_AN exactly (|C0| < M/2): LaSM; just inside: PSM.
    b0, c0 = kin.icr(0.3, -1.5)
    assert 0 < b0 and abs(c0) < VEH.half_track
    first_on = dataclasses.replace(VEH, axle_x=(b0, 1.75, -1.75, -3.55))
    assert kin.motion_mode(0.3, -1.5, first_on) is MotionMode.LaSM
    first_beyond = dataclasses.replace(VEH, axle_x=(b0 * (1 + 1e-12), 1.75, -1.75, -3.55))
    assert kin.motion_mode(0.3, -1.5, first_beyond) is MotionMode.PSM
    b0, c0 = kin.icr(0.3, 1.5)
    last_on = dataclasses.replace(VEH, axle_x=(3.55, 1.75, -1.75, b0))
    assert b0 < 0 and kin.motion_mode(0.3, 1.5, last_on) is MotionMode.LaSM


def test_mode_matches_table_1_theta_beta_column_on_samples():
    theta, beta = _random_inputs(3000, 8, lim=HALF_PI - 1e-6)
    theta = np.where(np.abs(theta) < 1e-6, 1e-6, theta)
    cot = 1.0 / np.tan(theta)
    c0, b0 = cot * np.cos(beta), -cot * np.sin(beta)
    lo, hi = VEH.axle_x[-1], VEH.axle_x[0]
    expected = np.where(np.abs(c0) > VEH.half_track, "LoSM", np.where((b0 > lo) & (b0 < hi), "PSM", "LaSM"))
    got = np.array([kin.motion_mode(t, b, VEH).name for t, b in zip(theta, beta)])
    np.testing.assert_array_equal(got, expected)
    assert {"LoSM", "LaSM", "PSM"} <= set(got)  # the sample covers all steering modes


def test_left_right_sign_rule_of_the_paper():
    """LoSM: left and right wheels of an axle steer the same way; LaSM/PSM: opposite ways."""
    theta, beta = _random_inputs(5000, 9)
    theta = np.where(np.abs(theta) < 1e-3, 1e-3, theta)
    delta = kin.wheel_angles(theta, beta, POS)
    seen = set()
    for t, b, d in zip(theta, beta, delta):
        mode = kin.motion_mode(t, b, VEH)
        b0, c0 = kin.icr(t, b)
        usable = np.abs(VEH.axle_x - np.float64(b0)) > 1e-6  # x = B0 puts both wheels at 0
        usable &= np.abs(np.abs(c0) - VEH.half_track) > 1e-6  # not on a wheel line
        prod = (np.sign(d[0::2]) * np.sign(d[1::2]))[usable]
        if mode is MotionMode.LoSM:
            assert np.all(prod == 1)
        else:
            assert np.all(prod == -1)
        seen.add(mode)
    assert seen == {MotionMode.LoSM, MotionMode.LaSM, MotionMode.PSM}


def test_switch_rule():
    for a, b in itertools.product(MotionMode, MotionMode):
        same_group = (a in kin.LONGITUDINAL_GROUP) == (b in kin.LONGITUDINAL_GROUP)
        assert kin.switch_needs_standstill(a, b) is (not same_group)
    assert kin.LONGITUDINAL_GROUP == {MotionMode.LoSDM, MotionMode.DSDM, MotionMode.LoSM}
    assert kin.LATERAL_GROUP == {MotionMode.LaSDM, MotionMode.LaSM, MotionMode.PSM}
    assert not kin.switch_needs_standstill(MotionMode.DSDM, MotionMode.LoSM)
    assert kin.switch_needs_standstill(MotionMode.LoSM, MotionMode.PSM)
    with pytest.raises(ValueError):
        kin.switch_needs_standstill("LoSM", MotionMode.PSM)


# ----------------------------------------------------------------------------- Jacobian
def test_jacobian_matches_central_differences():
    theta, beta = _random_inputs(3000, 10, lim=1.5)
    st, ct, sb, cb = np.sin(theta)[:, None], np.cos(theta)[:, None], np.sin(beta)[:, None], np.cos(beta)[:, None]
    num, den = X * st + sb * ct, cb * ct - Y * st
    keep = np.all((num**2 + den**2 > 0.05) & (np.abs(den) > 1e-3), axis=1)  # away from singular wheels
    theta, beta = theta[keep], beta[keep]
    assert theta.size > 1000
    h = 1e-6
    jac = kin.wheel_angle_jacobian(theta, beta, POS)
    assert jac.shape == (theta.size, 8, 2)
    fd_t = (kin.wheel_angles(theta + h, beta, POS) - kin.wheel_angles(theta - h, beta, POS)) / (2 * h)
    fd_b = (kin.wheel_angles(theta, beta + h, POS) - kin.wheel_angles(theta, beta - h, POS)) / (2 * h)
    np.testing.assert_allclose(jac[..., 0], fd_t, atol=1e-6, rtol=1e-6)
    np.testing.assert_allclose(jac[..., 1], fd_b, atol=1e-6, rtol=1e-6)


def test_jacobian_at_straight_driving_and_at_cg():
    for beta in (0.0, 0.6, -1.1):
        jac = kin.wheel_angle_jacobian(0.0, beta, POS)
        np.testing.assert_allclose(jac[:, 0], X * math.cos(beta) + Y * math.sin(beta), atol=1e-14)
        np.testing.assert_allclose(jac[:, 1], 1.0, atol=1e-14)  # all wheels follow beta_R
    jac = kin.wheel_angle_jacobian(HALF_PI, 0.3, POS)
    np.testing.assert_allclose(jac[:, 1], 0.0, atol=1e-15)  # ICR at the CG: beta_R has no effect


# ----------------------------------------------------------------------------- bad inputs
@pytest.mark.parametrize("func", [kin.wheel_angles, kin.wheel_angle_jacobian])
def test_bad_inputs_raise(func):
    for t, b in [(math.nan, 0.0), (0.0, math.nan), (math.inf, 0.0), (2.0, 0.0), (0.0, -1.6)]:
        with pytest.raises(ValueError, match="theta_R"):
            func(t, b, POS)
    for pos in [POS[:, :1], np.zeros((8, 3)), X, np.zeros((0, 2)), np.where(POS > 3, np.nan, POS)]:
        with pytest.raises(ValueError, match="wheel_positions"):
            func(0.1, 0.2, pos)


def test_bad_inputs_raise_in_icr_and_motion_mode():
    with pytest.raises(ValueError):
        kin.icr(math.nan, 0.0)
    with pytest.raises(ValueError):
        kin.icr(0.1, 1.6)
    with pytest.raises(ValueError):
        kin.motion_mode(math.nan, 0.0, VEH)
    with pytest.raises(ValueError):
        kin.motion_mode(-1.7, 0.0, VEH)
