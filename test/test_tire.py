"""Tests of awoisv_ros.tire: improved Fiala brush model (SPEC.md form of the paper's Eq. 10)."""
import math

import numpy as np
import pytest

from awoisv_ros.tire import fiala_lateral_force, fiala_max_lateral_force

C = 40000.0  # N/rad, paper Table 2
MU = 0.85
FZ = 10000.0 * 9.81 / 8  # N, static load of one tire of the 4-axle vehicle
FYMAX = MU * FZ
A_SL = math.atan(3 * FYMAX / C)


def fy(alpha, fz=FZ, fx=0.0):
    return fiala_lateral_force(alpha, fz, C, MU, fx)


def test_slope_at_zero_is_minus_cornering_stiffness():
    h = 1e-7
    slope = (fy(h) - fy(-h)) / (2 * h)
    assert slope == pytest.approx(-C, rel=1e-6)
    assert fy(0.0) == 0.0
    # the slope at zero does not depend on the load or on the longitudinal force
    for fz, fx in [(2000.0, 0.0), (FZ, 0.9 * FYMAX)]:
        assert (fy(h, fz, fx) - fy(-h, fz, fx)) / (2 * h) == pytest.approx(-C, rel=1e-5)


def test_odd_symmetry():
    alpha = np.random.default_rng(0).uniform(-1.5, 1.5, 2000)
    np.testing.assert_allclose(fy(-alpha), -fy(alpha), rtol=1e-15, atol=0)  # equal up to rounding


def test_known_value_halfway_to_sliding():
    # tan(a) = 1.5 Fymax / C: -1.5 + 0.75 - 0.125 = -0.875 Fymax (only with F_max^2 in the cubic term)
    assert fy(math.atan(1.5 * FYMAX / C)) == pytest.approx(-0.875 * FYMAX, rel=1e-12)


def test_saturation_beyond_sliding_angle():
    alpha = np.concatenate([np.linspace(A_SL + 1e-9, math.pi / 2, 200), [2.0]])
    np.testing.assert_array_equal(fy(alpha), -FYMAX)
    np.testing.assert_array_equal(fy(-alpha), FYMAX)
    assert fy(A_SL) == pytest.approx(-FYMAX, rel=1e-12)


def test_brush_curve_is_a_cubic_that_closes_at_sliding():
    # -C t + C^2 t|t| / (3 F) - C^3 t^3 / (27 F^2) = -F (1 - (1 - t / t_sl)^3) for t = tan(a) in [0, t_sl]
    t_sl = 3 * FYMAX / C
    alpha = np.linspace(0.0, A_SL, 1001)
    expected = -FYMAX * (1 - (1 - np.tan(alpha) / t_sl) ** 3)
    np.testing.assert_allclose(fy(alpha), expected, rtol=1e-12, atol=1e-9)


def test_continuous_with_zero_slope_at_sliding_angle():
    t_sl = 3 * FYMAX / C
    for h in (1e-3, 1e-4):
        below, above = fy(A_SL - h), fy(A_SL + h)
        assert above == -FYMAX
        # the gap closes with the third power of the distance (zero slope and curvature at a_sl)
        gap = FYMAX * (1 - math.tan(A_SL - h) / t_sl) ** 3
        assert below + FYMAX == pytest.approx(gap, rel=1e-4)
        assert gap < FYMAX * (2 * h / t_sl) ** 3


def test_monotone_up_to_sliding():
    alpha = np.linspace(0.0, A_SL, 5001)
    force = fy(alpha)
    assert np.all(np.diff(force) < 0)
    assert np.all(force >= -FYMAX - 1e-9) and np.all(force <= 0)


def test_magnitude_never_exceeds_linear_model_or_friction():
    alpha = np.linspace(-1.5, 1.5, 3001)
    force = fy(alpha)
    assert np.all(np.abs(force) <= np.minimum(C * np.abs(np.tan(alpha)), FYMAX) + 1e-9)


def test_friction_ellipse():
    fx = 0.6 * FYMAX
    ellipse = math.sqrt(FYMAX**2 - fx**2)
    assert fiala_max_lateral_force(FZ, MU, fx) == pytest.approx(ellipse, rel=1e-14)
    assert fiala_max_lateral_force(FZ, MU, -fx) == pytest.approx(ellipse, rel=1e-14)  # sign of Fx irrelevant
    assert fy(1.0, fx=fx) == pytest.approx(-ellipse, rel=1e-14)
    assert abs(fy(0.1, fx=fx)) < abs(fy(0.1))  # braking/driving costs lateral grip
    alpha = np.linspace(-1.5, 1.5, 101)
    for full in (FYMAX, 1.2 * FYMAX, -FYMAX):
        np.testing.assert_array_equal(fy(alpha, fx=full), 0.0)
        assert fiala_max_lateral_force(FZ, MU, full) == 0.0


def test_zero_load_or_friction_gives_zero_force():
    alpha = np.linspace(-1.5, 1.5, 101)
    np.testing.assert_array_equal(fy(alpha, fz=0.0), 0.0)
    np.testing.assert_array_equal(fiala_lateral_force(alpha, FZ, C, 0.0), 0.0)
    np.testing.assert_array_equal(fy(alpha, fz=-500.0), 0.0)  # lifted wheel: no load, no force


def test_vectorised_shapes_broadcast():
    alpha = np.linspace(-0.5, 0.5, 5)[:, None]
    fz = np.linspace(1000.0, 20000.0, 8)[None, :]
    out = fy(alpha, fz)
    assert out.shape == (5, 8)
    for i in range(5):
        for j in range(8):
            assert out[i, j] == fy(float(alpha[i, 0]), float(fz[0, j]))
    fx = np.linspace(0.0, 5000.0, 8)
    assert fy(alpha, FZ, fx).shape == (5, 8)
    assert fy(0.1, FZ, fx).shape == (8,)  # fx alone carries the shape
    np.testing.assert_array_equal(fy(0.1, FZ, fx), [fy(0.1, FZ, f) for f in fx])


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"alpha": math.nan}, "alpha"),
        ({"alpha": np.array([0.1, math.inf])}, "alpha"),
        ({"fz": math.nan}, "fz"),
        ({"cornering_stiffness": 0.0}, "cornering_stiffness"),
        ({"cornering_stiffness": -C}, "cornering_stiffness"),
        ({"cornering_stiffness": math.nan}, "cornering_stiffness"),
        ({"mu": -0.1}, "mu"),
        ({"mu": math.nan}, "mu"),
        ({"fx": math.nan}, "fx"),
    ],
)
def test_bad_inputs_raise(kwargs, field):
    args = {"alpha": 0.1, "fz": FZ, "cornering_stiffness": C, "mu": MU, "fx": 0.0}
    args.update(kwargs)
    with pytest.raises(ValueError, match=field):
        fiala_lateral_force(**args)
