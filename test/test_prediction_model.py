"""Frenet prediction model: Jacobians, eigenvalues (SPEC.md), exact ZOH vs forward Euler."""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from awoisv_ros import dynamics, kinematics
from awoisv_ros.control.discretization import zoh


@pytest.mark.parametrize("speed", [0.2, 1.0, 5.0, 8.0])
def test_jacobians_match_finite_differences(frenet_model, speed):
    rng = np.random.default_rng(1)
    for _ in range(10):
        x = np.array([3.0, *rng.uniform(-0.5, 0.5, 2), rng.uniform(-0.4, 0.4), rng.uniform(-0.1, 0.1)])
        u = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.4, 0.4)])
        kappa = rng.uniform(-0.04, 0.04)
        _, a, b = frenet_model.linearize(x, u, kappa, speed)
        eps = 1e-6
        a_fd = np.column_stack([(frenet_model.f(x + eps * e, u, kappa, speed)
                                 - frenet_model.f(x - eps * e, u, kappa, speed)) / (2 * eps) for e in np.eye(5)])
        b_fd = np.column_stack([(frenet_model.f(x, u + eps * e, kappa, speed)
                                 - frenet_model.f(x, u - eps * e, kappa, speed)) / (2 * eps) for e in np.eye(2)])
        np.testing.assert_allclose(a[0], a_fd, atol=1e-5 * (1 + np.abs(a_fd).max()))
        np.testing.assert_allclose(b[0], b_fd, atol=1e-5 * (1 + np.abs(b_fd).max()))


@pytest.mark.parametrize("speed", [0.2, 1.0, 5.0, 8.0])
def test_single_point_linearization_equals_the_batched_one(frenet_model, speed):
    rng = np.random.default_rng(2)
    results = []
    for _ in range(5):
        x = np.array([3.0, *rng.uniform(-0.5, 0.5, 2), rng.uniform(-0.4, 0.4), rng.uniform(-0.1, 0.1)])
        u = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.4, 0.4)])
        kappa = float(rng.uniform(-0.04, 0.04))
        f0, a, b = frenet_model.linearize(x, u, kappa, speed)
        point = frenet_model.linearize_point(x, u, kappa, speed)
        for batched, single in zip((f0[0], a[0], b[0]), point):
            np.testing.assert_array_equal(single, batched)
        results.append(point)
    # each call returns new arrays: the buffer's outputs are not shared with earlier results
    assert not np.array_equal(results[0][1], results[-1][1])


def test_model_copies_get_their_own_evaluation_buffer(frenet_model):
    import copy
    import pickle
    x, u = np.array([1.0, 0.2, 0.05, 0.01, 0.02]), np.array([0.02, 0.1])
    expected = frenet_model.linearize_point(x, u, 0.01, 5.0)
    for clone in (copy.deepcopy(frenet_model), pickle.loads(pickle.dumps(frenet_model))):
        assert clone._point_buffer is not frenet_model._point_buffer
        for a, b in zip(clone.linearize_point(x, u, 0.01, 5.0), expected):
            np.testing.assert_array_equal(a, b)


def test_single_track_point_linearization_equals_the_batched_one(vehicle):
    from awoisv_ros.control.cmpc import SingleTrackModel
    model = SingleTrackModel(vehicle)
    x, u = np.array([2.0, 0.3, -0.05, 0.01, 0.02]), np.array([0.03, 0.0])
    f0, a, b = model.linearize(x, u, 0.02, 4.0)
    for batched, single in zip((f0[0], a[0], b[0]), model.linearize_point(x, u, 0.02, 4.0)):
        np.testing.assert_array_equal(single, batched)


def test_beta_r_rows_agree_with_vbr_model(frenet_model, vehicle):
    x = np.array([0.0, 0.1, 0.05, 0.2, 0.04])
    u = np.array([0.04, 0.25])
    delta = kinematics.wheel_angles(u[0], u[1], vehicle.wheel_positions)
    f = frenet_model.f(x, u, 0.01, 5.0)
    ref = dynamics.vbr_rhs([5.0, x[3], x[4]], delta, vehicle)
    np.testing.assert_allclose(f[3:], ref[1:], rtol=1e-9, atol=1e-9)
    assert f[1] == pytest.approx(5.0 * np.sin(x[2] + x[3]))


@pytest.mark.parametrize("speed,expected", [(5.0, (-6.4, -14.4)), (1.0, (-32.0, -72.0))])
def test_beta_r_eigenvalues_match_spec(frenet_model, speed, expected):
    _, a, _ = frenet_model.linearize(np.zeros(5), np.zeros(2), 0.0, speed)
    eig = np.sort(np.linalg.eigvals(a[0][3:, 3:]).real)[::-1]
    np.testing.assert_allclose(eig, expected, rtol=0.01)


@pytest.mark.parametrize("speed", [1.0, 5.0])
def test_zoh_is_exact_for_the_linear_model_and_euler_is_unstable(frenet_model, speed):
    x0 = np.array([0.0, 0.3, 0.1, 0.05, 0.0])
    u = np.array([0.02, -0.1])
    f0, a, b = frenet_model.linearize(x0, u, 0.0, speed)
    a, b = a[0], b[0]
    c = f0[0] - a @ x0 - b @ u
    t_mpc, n = 0.25, 20
    ad, bd, cd = zoh(a, b, c, [t_mpc])
    sol = solve_ivp(lambda t, x: a @ x + b @ u + c, (0, n * t_mpc), x0,
                    t_eval=t_mpc * np.arange(1, n + 1), rtol=1e-10, atol=1e-12, method="Radau")
    x_zoh, x_euler = x0.copy(), x0.copy()
    err_zoh, err_euler = [], []
    for k in range(n):
        x_zoh = ad[0] @ x_zoh + bd[0] @ u + cd[0]
        x_euler = x_euler + t_mpc * (a @ x_euler + b @ u + c)
        err_zoh.append(np.abs(x_zoh - sol.y[:, k]).max())
        err_euler.append(np.abs(x_euler - sol.y[:, k]).max())
    assert max(err_zoh) < 1e-6
    # forward Euler at T_mpc (the paper's scheme) diverges on the beta/r modes (SPEC.md)
    assert np.max(np.abs(np.linalg.eigvals(np.eye(5) + t_mpc * a))) > 1.0
    assert max(err_euler) > 100.0  # m or rad: diverged


@pytest.mark.parametrize("speed,growth", [(5.0, 2.6), (1.0, 17.0)])
def test_forward_euler_growth_factor_matches_spec(frenet_model, speed, growth):
    _, a, _ = frenet_model.linearize(np.zeros(5), np.zeros(2), 0.0, speed)
    rho = np.max(np.abs(np.linalg.eigvals(np.eye(2) + 0.25 * a[0][3:, 3:])))
    assert rho == pytest.approx(growth, rel=0.03)


@pytest.mark.parametrize("speed", [1.0, 5.0, 8.0])
def test_discrete_prediction_tracks_the_nonlinear_model_over_the_horizon(frenet_model, speed):
    """Near the linearisation point (a steady crab with small corrections) the ZOH prediction of
    the LTV model follows the nonlinear continuous model over the whole 5 s horizon."""
    x0 = np.array([0.0, 0.2, 0.15, -0.12, 0.0])
    u = np.array([0.0, -0.15])
    f0, a, b = frenet_model.linearize(x0, u, 0.0, speed)
    c = f0[0] - a[0] @ x0 - b[0] @ u
    ad, bd, cd = zoh(a[0], b[0], c, [0.25])
    sol = solve_ivp(lambda t, x: frenet_model.f(x, u, 0.0, speed), (0, 5.0), x0,
                    t_eval=0.25 * np.arange(1, 21), rtol=1e-9, atol=1e-11, method="Radau")
    x = x0.copy()
    for k in range(20):
        x = ad[0] @ x + bd[0] @ u + cd[0]
        assert abs(x[1] - sol.y[1, k]) < 0.01 * max(1.0, speed)   # d, m
        assert abs(x[2] - sol.y[2, k]) < 0.005                   # e_psi, rad
        assert abs(x[3] - sol.y[3, k]) < 0.005                   # beta, rad


def test_zoh_batches_step_lengths(frenet_model):
    _, a, b = frenet_model.linearize(np.zeros(5), np.zeros(2), 0.0, 5.0)
    ad, bd, cd = zoh(a[0], b[0], np.ones(5), [0.02, 0.25])
    assert ad.shape == (2, 5, 5) and bd.shape == (2, 5, 2) and cd.shape == (2, 5)
    # two steps of 0.02 s compose exactly like one of 0.04 s
    ad2, _, _ = zoh(a[0], b[0], np.zeros(5), [0.04])
    np.testing.assert_allclose(ad[0] @ ad[0], ad2[0], atol=1e-12)


def test_the_per_step_linearisation_gives_the_affine_term_and_the_wheel_angle_jacobian(frenet_model, vehicle):
    """linearize_affine: A, B as linearize_point, c = f0 - A x - B u, and d(delta)/du as
    kinematics.wheel_angle_jacobian for LoSM inputs (both in the projected input set)."""
    from awoisv_ros.control.ltvmpc import project_input
    rng = np.random.default_rng(11)
    h = vehicle.half_track + 0.3
    for speed in (0.2, 1.0, 5.0, -2.0):
        for _ in range(20):
            x = np.array([0.0, *rng.uniform(-0.5, 0.5, 2), rng.uniform(-0.4, 0.4), rng.uniform(-0.1, 0.1)])
            u = project_input(rng.uniform(-0.5, 0.5, 2), 1.2, h)
            kappa = rng.uniform(-0.04, 0.04)
            a, b, c, c_delta = frenet_model.linearize_affine(x, u, kappa, speed)
            f0, a_ref, b_ref = frenet_model.linearize_point(x, u, kappa, speed)
            np.testing.assert_array_equal(a, a_ref)
            np.testing.assert_array_equal(b, b_ref)
            np.testing.assert_allclose(c, f0 - a_ref @ x - b_ref @ u, rtol=1e-12, atol=1e-12)
            jac = kinematics.wheel_angle_jacobian(u[0], u[1], vehicle.wheel_positions)
            np.testing.assert_allclose(c_delta, jac, rtol=1e-12, atol=1e-14)
