"""Tests of awoisv_ros.dynamics: body force balance, vx-vy-r and v-beta-r forms, low-speed hand-over."""
import dataclasses
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import root

from awoisv_ros import dynamics as dyn
from awoisv_ros import kinematics as kin
from awoisv_ros.tire import fiala_lateral_force
from awoisv_ros.vehicle import GRAVITY, VehicleParams

VEH = VehicleParams.default()
POS = VEH.wheel_positions
N_W = VEH.n_wheels
MIRROR = np.arange(N_W).reshape(-1, 2)[:, ::-1].ravel()            # left <-> right of each axle
ROTATE = np.arange(N_W)[::-1].copy()                                 # (x, y) -> (-x, -y): axle i L <-> axle N+1-i R


def _steady(rhs2, y0, t_end=60.0):
    """Steady state of a 2-state system (beta, r) or (vy, r): integrate onto the attractor, then
    polish the equilibrium with a root finder and check both agree."""
    sol = solve_ivp(lambda t, s: rhs2(s), (0.0, t_end), y0, method="LSODA", rtol=1e-7, atol=1e-10)
    assert sol.success
    settled = sol.y[:, -1]
    polished = root(rhs2, settled, tol=1e-13)
    assert np.max(np.abs(rhs2(polished.x))) < 1e-10
    np.testing.assert_allclose(polished.x, settled, rtol=1e-4, atol=1e-7)
    return polished.x


def _random_states(n, seed, v_range=(1.0, 12.0)):
    rng = np.random.default_rng(seed)
    v = rng.uniform(*v_range, n) * rng.choice([-1.0, 1.0], n)
    beta = rng.uniform(-1.3, 1.3, n)
    r = rng.uniform(-0.8, 0.8, n)
    delta = rng.uniform(-1.5, 1.5, (n, N_W))
    fx = rng.uniform(-3000.0, 3000.0, (n, N_W))
    return v, beta, r, delta, fx


def test_geometry_permutations_are_what_they_claim():
    np.testing.assert_array_equal(POS[MIRROR], POS * [1, -1])
    np.testing.assert_array_equal(POS[ROTATE], -POS)


# ----------------------------------------------------------------------------- linear bicycle limit
@pytest.mark.parametrize("a, b, speeds", [(1.2, 1.8, (2.0, 5.0, 10.0, 15.0)),   # understeer
                                          (1.5, 1.5, (2.0, 5.0, 10.0, 15.0)),   # neutral
                                          (1.8, 1.2, (2.0, 5.0, 8.0))])         # oversteer, below v_crit
def test_two_axle_front_steer_reduces_to_linear_bicycle(a, b, speeds):
    veh = dataclasses.replace(VEH, axle_x=(a, -b))
    m, length, mu = veh.mass, a + b, veh.friction_coefficient
    c_f = c_r = 2 * veh.cornering_stiffness  # two tires per axle
    k_us = m / length**2 * (b / c_f - a / c_r)  # stability factor (s^2/m^2): r = v delta / (L (1 + K v^2))
    delta_f = 0.002
    delta = np.array([delta_f, delta_f, 0.0, 0.0])
    for v in speeds:
        vy, r = _steady(lambda s: dyn.vxvyr_rhs([v, s[0], s[1]], delta, veh)[1:], [0.0, 0.0])
        r_lin = v * delta_f / (length * (1 + k_us * v * v))
        # Linearisation error budget: (i) the Fiala term C^2 |tan a| tan a / (3 Fymax) lowers every
        # tire's secant stiffness by the factor (1 - eps), eps = a_y / (3 mu g), the same for all axles
        # (each axle carries lateral force in proportion to its static load); that turns K into
        # K / (1 - eps) and r into r_lin (1 - eps K v^2 / (1 + K v^2 - eps)); (ii) tan/atan/sin/cos
        # of beta, alpha, delta replaced by their arguments: second order in these angles, amplified
        # like any geometric error by 1 / (1 + K v^2) when the vehicle oversteers.
        a_y = v * r_lin
        eps = a_y / (3 * mu * GRAVITY)
        alpha_f, alpha_r = m * b / length * a_y / c_f, m * a / length * a_y / c_r
        beta_lin = b * r_lin / v - alpha_r
        amplification = max(1.0, 1.0 / abs(1 + k_us * v * v))
        second_order = amplification * (beta_lin**2 + delta_f**2 + max(alpha_f, alpha_r) ** 2)
        budget_r = eps * abs(k_us * v * v / (1 + k_us * v * v - eps)) + second_order
        assert abs(r - r_lin) <= budget_r * abs(r_lin), (v, r, r_lin)
        # beta = b r / v - alpha_r: the rear slip grows by eps alpha_r
        assert abs(vy / v - beta_lin) <= eps * alpha_r * amplification + second_order, (v, vy / v, beta_lin)


# ----------------------------------------------------------------------------- form consistency
def test_vbeta_r_form_is_the_transformed_vx_vy_r_form():
    for v, beta, r, delta, fx in zip(*_random_states(400, 1)):
        vx, vy = v * math.cos(beta), v * math.sin(beta)
        dvx, dvy, dr_xy = dyn.vxvyr_rhs([vx, vy, r], delta, VEH, fx)
        dv, dbeta, dr = dyn.vbr_rhs([v, beta, r], delta, VEH, fx)
        ax, ay = dvx - r * vy, dvy + r * vx  # body-frame accelerations: FX/m, FY/m
        scale = 1 + abs(ax) + abs(ay)
        assert dv == pytest.approx(math.cos(beta) * ax + math.sin(beta) * ay, abs=1e-12 * scale)
        assert dbeta == pytest.approx((-math.sin(beta) * ax + math.cos(beta) * ay) / v - r, abs=1e-12 * scale)
        assert dr == pytest.approx(dr_xy, abs=1e-12 * (1 + abs(dr)))
        # and back: d/dt (v cos b) = dvx, d/dt (v sin b) = dvy
        assert dv * math.cos(beta) - v * math.sin(beta) * dbeta == pytest.approx(dvx, abs=1e-11 * scale)
        assert dv * math.sin(beta) + v * math.cos(beta) * dbeta == pytest.approx(dvy, abs=1e-11 * scale)


def test_power_of_the_tire_forces_equals_rate_of_kinetic_energy_and_is_dissipative():
    v, beta, r, delta, _ = _random_states(400, 2, v_range=(0.0, 12.0))
    for vk, bk, rk, dk in zip(v, beta, r, delta):
        vx, vy = vk * math.cos(bk), vk * math.sin(bk)
        dvx, dvy, dr = dyn.vxvyr_rhs([vx, vy, rk], dk, VEH)
        dkin = VEH.mass * (vx * dvx + vy * dvy) + VEH.yaw_inertia * rk * dr
        # per wheel: lateral force against the lateral sliding velocity (computed independently)
        v_wx, v_wy = vx - rk * POS[:, 1], vy + rk * POS[:, 0]
        v_lat = -v_wx * np.sin(dk) + v_wy * np.cos(dk)
        v_lon = v_wx * np.cos(dk) + v_wy * np.sin(dk)
        fy = fiala_lateral_force(np.arctan(v_lat / np.maximum(np.abs(v_lon), dyn.SLIP_SPEED_FLOOR)),
                                 VEH.static_wheel_loads, VEH.cornering_stiffness, VEH.friction_coefficient)
        power = fy * v_lat
        assert np.all(power <= 0.0)
        assert dkin == pytest.approx(power.sum(), rel=1e-9, abs=1e-6)


def test_tire_frame_velocities_and_slip_angles():
    # wheel steered along its own velocity: pure rolling, no lateral velocity
    vx, vy, r = 3.0, 1.0, 0.2
    v_wx, v_wy = vx - r * POS[:, 1], vy + r * POS[:, 0]
    along = np.arctan(v_wy / v_wx)
    v_lon, v_lat = dyn.tire_frame_velocities(vx, vy, r, along, POS)
    np.testing.assert_allclose(v_lat, 0.0, atol=1e-14)
    np.testing.assert_allclose(v_lon, np.hypot(v_wx, v_wy), rtol=1e-14)
    # wheel at 90 deg to its velocity: all lateral
    v_lon, v_lat = dyn.tire_frame_velocities(vx, vy, r, along - math.pi / 2, POS)
    np.testing.assert_allclose(v_lon, 0.0, atol=1e-14)
    np.testing.assert_allclose(v_lat, np.hypot(v_wx, v_wy), rtol=1e-14)
    assert dyn.slip_angles(0.0, 0.0) == 0.0
    assert dyn.slip_angles(0.0, 1.0) == pytest.approx(math.atan(1 / dyn.SLIP_SPEED_FLOOR))
    assert dyn.slip_angles(-2.0, 0.5) == dyn.slip_angles(2.0, 0.5) == pytest.approx(math.atan(0.25))
    assert dyn.slip_angles(2.0, -0.5) < 0


# ----------------------------------------------------------------------------- special motions
def test_straight_driving_has_no_lateral_force():
    delta = np.zeros(N_W)
    assert dyn.body_forces(5.0, 0.0, 0.0, delta, VEH) == (0.0, 0.0, 0.0)
    np.testing.assert_array_equal(dyn.vbr_rhs([5.0, 0.0, 0.0], delta, VEH), 0.0)
    np.testing.assert_array_equal(dyn.vxvyr_rhs([-5.0, 0.0, 0.0], delta, VEH), 0.0)


@pytest.mark.parametrize("beta", [math.radians(45), -0.7, 1.4])
def test_diagonal_driving_is_driven_by_longitudinal_forces_only(beta):
    """DSDM: wheels along the velocity; equal Fx accelerates along beta with no sideslip or yaw change."""
    delta = np.full(N_W, beta)
    fx = np.full(N_W, 800.0)
    dv, dbeta, dr = dyn.vbr_rhs([4.0, beta, 0.0], delta, VEH, fx)
    assert dv == pytest.approx(N_W * 800.0 / VEH.mass, rel=1e-12)
    assert abs(dbeta) < 1e-12 and abs(dr) < 1e-12
    dvx, dvy, _ = dyn.vxvyr_rhs([4 * math.cos(beta), 4 * math.sin(beta), 0.0], delta, VEH, fx)
    assert dvy / dvx == pytest.approx(math.tan(beta), rel=1e-12)


def test_left_steer_pushes_left_and_yaws_left():
    delta = np.array([0.02, 0.02, 0, 0, 0, 0, -0.02, -0.02])  # front left, rear right
    fx_, fy_, mz = dyn.body_forces(5.0, 0.0, 0.0, delta, VEH)
    assert fy_ == pytest.approx(0.0, abs=1e-6) and mz > 0
    fx_, fy_, mz = dyn.body_forces(5.0, 0.0, 0.0, np.full(N_W, 0.02), VEH)
    assert fy_ > 0 and abs(mz) < 1e-6 and fx_ < 0  # crab left: lateral force left, drag backwards


def test_mirror_symmetry():
    v, beta, r, delta, fx = _random_states(200, 3, v_range=(0.0, 12.0))
    for vk, bk, rk, dk, fk in zip(v, beta, r, delta, fx):
        direct = dyn.vbr_rhs([vk, bk, rk], dk, VEH, fk)
        mirrored = dyn.vbr_rhs([vk, -bk, -rk], -dk[MIRROR], VEH, fk[MIRROR])
        np.testing.assert_allclose(mirrored, direct * [1, -1, -1], rtol=1e-10, atol=1e-9)
        vx, vy = vk * math.cos(bk), vk * math.sin(bk)
        direct = dyn.vxvyr_rhs([vx, vy, rk], dk, VEH, fk)
        mirrored = dyn.vxvyr_rhs([vx, -vy, -rk], -dk[MIRROR], VEH, fk[MIRROR])
        np.testing.assert_allclose(mirrored, direct * [1, -1, -1], rtol=1e-10, atol=1e-9)


def test_reverse_driving_is_forward_driving_seen_from_the_rear():
    """Rotating the body frame by pi maps (v, beta, r) to (-v, beta, r), wheel k to the wheel at
    (-x, -y) with the same steering line and reversed Fx; the symmetric vehicle must agree."""
    v, beta, r, delta, fx = _random_states(200, 4, v_range=(0.0, 12.0))
    for vk, bk, rk, dk, fk in zip(v, beta, r, delta, fx):
        forward = dyn.vbr_rhs([vk, bk, rk], dk, VEH, fk)
        reverse = dyn.vbr_rhs([-vk, bk, rk], dk[ROTATE], VEH, -fk[ROTATE])
        assert np.all(np.isfinite(reverse))
        np.testing.assert_allclose(reverse, forward * [-1, 1, 1], rtol=1e-10, atol=1e-9)


def test_steady_reverse_turn_yaws_with_the_sign_of_v_tan_theta():
    theta = math.atan(1 / 15)  # ICR 15 m to the left
    delta = kin.wheel_angles(theta, 0.0, POS)
    for v in (-1.0, -3.0, -5.0):
        beta, r = _steady(lambda s: dyn.vbr_rhs([v, s[0], s[1]], delta, VEH)[1:], [0.0, v * math.tan(theta)])
        assert r < 0
        assert r == pytest.approx(v * math.tan(theta), rel=0.01)  # beta_R = 0 steers neutrally


# ----------------------------------------------------------------------------- low-speed hand-over
def test_handover_weight():
    lo, hi = dyn.HANDOVER_SPEED
    assert dyn.handover_weight(0.0) == 0.0 and dyn.handover_weight(lo) == 0.0
    assert dyn.handover_weight(hi) == 1.0 and dyn.handover_weight(-hi - 1) == 1.0
    assert dyn.handover_weight(0.5 * (lo + hi)) == pytest.approx(0.5)
    speeds = np.linspace(lo, hi, 101)
    weights = [dyn.handover_weight(s) for s in speeds]
    assert np.all(np.diff(weights) > 0)
    assert weights == [dyn.handover_weight(-s) for s in speeds]


@pytest.mark.parametrize("theta, beta", [(math.atan(1 / 15), 0.5), (math.atan(1 / 5), -0.4), (-0.3, 1.0), (0.8, 0.2)])
def test_standstill_and_tiny_speed_are_finite(theta, beta):
    delta = kin.wheel_angles(theta, beta, POS)
    for v in (0.0, 1e-12, -1e-9, 1e-6):
        out = dyn.vbr_rhs([v, 0.0, 0.3], delta, VEH)
        assert np.all(np.isfinite(out))
        assert out[1] == pytest.approx((beta - 0.0) / dyn.KINEMATIC_TIME_CONSTANT, rel=1e-9)
        assert out[2] == pytest.approx((v * math.tan(theta) - 0.3) / dyn.KINEMATIC_TIME_CONSTANT, rel=1e-9)
    assert np.all(np.isfinite(dyn.vxvyr_rhs([0.0, 0.0, 0.0], delta, VEH)))


@pytest.mark.parametrize("theta, beta", [(math.atan(1 / 15), 0.5), (math.atan(1 / 5), -0.4), (-0.3, 1.0)])
def test_low_speed_converges_to_the_kinematic_limit(theta, beta):
    delta = kin.wheel_angles(theta, beta, POS)
    errors = []
    for v in (0.0, 0.3, 0.4, 0.5, 0.65, 0.8, 1.0):
        b_ss, r_ss = _steady(lambda s: dyn.vbr_rhs([v, s[0], s[1]], delta, VEH)[1:],
                             [beta + 0.05, v * math.tan(theta) - 0.02])
        if v <= dyn.HANDOVER_SPEED[0]:  # kinematic limit exactly
            assert b_ss == pytest.approx(beta, abs=1e-9)
            assert r_ss == pytest.approx(v * math.tan(theta), abs=1e-9)
        errors.append(abs(b_ss - beta))
        # above: tire slip of the order m a_y / (2N C) holds the centripetal force
        slip_scale = VEH.mass * v * v * abs(math.tan(theta)) / (N_W * VEH.cornering_stiffness)
        assert abs(b_ss - beta) <= 2 * slip_scale + 1e-9
    assert np.all(np.diff(errors) >= -1e-12)  # the deviation grows continuously from zero with speed


def test_kinematic_motion_recovers_the_inputs():
    rng = np.random.default_rng(5)
    theta = rng.uniform(-math.atan(9.5), math.atan(9.5), 500)
    beta = rng.uniform(-1.5, 1.5, 500)
    theta[:3], beta[:3] = 0.0, [0.0, 0.4, -1.2]
    for t, b in zip(theta, beta):
        beta_kin, curvature = dyn.kinematic_motion(kin.wheel_angles(t, b, POS), POS)
        assert beta_kin == pytest.approx(b, abs=1e-9)
        assert curvature == pytest.approx(math.tan(t), abs=1e-8 * (1 + abs(math.tan(t))))
    # the ICR on a wheel line (a wheel at 90 deg, either side) does not disturb the fit
    t, b = kin.inputs_from_icr(2.0, VEH.half_track)
    for previous in (1.0, -1.0):
        beta_kin, curvature = dyn.kinematic_motion(kin.wheel_angles(t, b, POS, previous=previous), POS)
        assert beta_kin == pytest.approx(b, abs=1e-9) and curvature == pytest.approx(math.tan(t), rel=1e-9)
    # ICR at (or very near) the CG: curvature bounded
    _, curvature = dyn.kinematic_motion(kin.wheel_angles(1.5, 0.2, POS), POS)
    assert curvature == dyn.MAX_KINEMATIC_CURVATURE


def test_kinematic_motion_is_a_least_squares_fit_for_inconsistent_angles():
    t, b = math.atan(1 / 8), 0.3
    delta = kin.wheel_angles(t, b, POS)
    noise = 1e-4 * np.random.default_rng(6).standard_normal(N_W)
    beta_kin, curvature = dyn.kinematic_motion(delta + noise, POS)
    assert beta_kin == pytest.approx(b, abs=1e-3) and curvature == pytest.approx(math.tan(t), abs=1e-3)


# ----------------------------------------------------------------------------- paper Sec. 3.3, LoSM
def test_losm_steer_characteristic_follows_the_sign_of_beta_R():
    """theta_R = arccot(15) (left turn): beta_R = +30 deg understeers (R grows with v), -30 deg
    oversteers (R shrinks), 0 is neutral (R nearly constant); the actual beta falls with v."""
    theta = math.atan(1 / 15)
    speeds = (1.0, 2.0, 3.0, 4.0, 5.0)
    radius, sideslip = {}, {}
    for beta_deg in (30, -30, 0):
        beta_r = math.radians(beta_deg)
        delta = kin.wheel_angles(theta, beta_r, POS)
        steady = [_steady(lambda s: dyn.vbr_rhs([v, s[0], s[1]], delta, VEH)[1:], [beta_r, v * math.tan(theta)])
                  for v in speeds]
        radius[beta_deg] = np.array([v / r for v, (_, r) in zip(speeds, steady)])
        sideslip[beta_deg] = np.array([b for b, _ in steady])
    assert np.all(np.diff(radius[30]) > 0)
    assert np.all(np.diff(radius[-30]) < 0)
    span = {k: radius[k][-1] - radius[k][0] for k in radius}
    assert abs(span[0]) < 0.1 * min(abs(span[30]), abs(span[-30]))
    assert radius[0][0] == pytest.approx(15.0, rel=1e-3)
    for k in sideslip:
        assert np.all(np.diff(sideslip[k]) < 0)


# ----------------------------------------------------------------------------- bad inputs
@pytest.mark.parametrize("delta", [np.zeros(N_W - 1), np.zeros((N_W, 1)), np.full(N_W, np.nan), [0.1] * 7])
def test_bad_delta_raises(delta):
    for func in (dyn.vbr_rhs, dyn.vxvyr_rhs):
        with pytest.raises(ValueError, match="delta"):
            func([3.0, 0.1, 0.0], delta, VEH)
    with pytest.raises(ValueError, match="delta"):
        dyn.body_forces(3.0, 0.0, 0.0, delta, VEH)


@pytest.mark.parametrize("state", [[np.nan, 0.0, 0.0], [3.0, np.inf, 0.0], [3.0, 0.0], [[3.0, 0.0, 0.0]]])
def test_bad_state_raises(state):
    for func in (dyn.vbr_rhs, dyn.vxvyr_rhs):
        with pytest.raises(ValueError, match="state"):
            func(state, np.zeros(N_W), VEH)


@pytest.mark.parametrize("fx", [np.zeros(N_W - 1), np.full(N_W, np.nan)])
def test_bad_longitudinal_force_raises(fx):
    with pytest.raises(ValueError, match="Fx"):
        dyn.vbr_rhs([3.0, 0.1, 0.0], np.zeros(N_W), VEH, fx)
    with pytest.raises(ValueError, match="Fx"):
        dyn.vxvyr_rhs([3.0, 0.1, 0.0], np.zeros(N_W), VEH, fx)
