"""FT-LTVMPC error filter: Kalman smoothing and the hysteresis of Eq. 51."""
import numpy as np
import pytest

from awoisv_ros.control.error_filter import FilteredError


def test_kalman_filter_reduces_noise_on_a_constant_error():
    rng = np.random.default_rng(3)
    sigma = np.array([0.0, 0.075, 0.022, 0.022, 0.009])
    f = FilteredError(np.full(5, 1e-5), np.maximum(sigma, 1e-6) ** 2, np.zeros(5))
    true = np.array([0.0, 0.1, -0.03, 0.02, 0.0])
    out = np.array([f.update(true + sigma * rng.standard_normal(5), np.eye(5)) for _ in range(400)])
    late = out[200:]
    assert np.all(np.abs(late.mean(axis=0) - true) < 0.3 * np.maximum(sigma, 1e-3))
    # Q/R gives steady Kalman gains 0.04-0.3, so the filtered noise is at most half the raw noise
    assert np.all(late[:, 1:].std(axis=0) < 0.5 * sigma[1:])


def test_hysteresis_holds_small_changes_and_follows_large_ones():
    eps = np.array([0.0, 0.05, 0.05, 0.05, 0.05])
    f = FilteredError(np.full(5, 1.0), np.full(5, 1e-6), eps)  # almost no filtering
    first = f.update(np.array([0, 0.2, 0.2, 0.2, 0.2]), np.eye(5))
    held = f.update(first + np.array([0, 0.02, -0.03, 0.01, 0.0]), np.eye(5))
    np.testing.assert_allclose(held[1:], first[1:])
    moved = f.update(first + np.array([0, 0.2, 0.0, 0.0, 0.0]), np.eye(5))
    assert abs(moved[1] - first[1] - 0.2) < 1e-3 and moved[2] == first[2]


def test_predict_then_correct_is_update():
    """The controller predicts when a step ends and corrects with the next sample: the same numbers."""
    rng = np.random.default_rng(7)
    args = (np.full(5, 1e-3), np.full(5, 4e-4), np.array([0.0, 0.01, 0.003, 0.003, 0.002]))
    whole, split = FilteredError(*args), FilteredError(*args)
    for _ in range(50):
        e, a_e, drive = 0.05 * rng.standard_normal(5), np.eye(5) + 0.01 * rng.standard_normal((5, 5)), \
            1e-3 * rng.standard_normal(5)
        expected = whole.update(e, a_e, drive)
        split.predict(a_e, drive)
        np.testing.assert_array_equal(split.correct(e), expected)
    np.testing.assert_array_equal(split.kf.P, whole.kf.P)


def _reference_filter(process_var, measurement_var):
    """filterpy's KalmanFilter driven the plain way (predict, then update(z)), with FilteredError's
    inverse (LAPACK LU)."""
    from filterpy.kalman import KalmanFilter

    from awoisv_ros.control.error_filter import lapack_inverse
    kf = KalmanFilter(dim_x=5, dim_z=5)
    kf.inv = lapack_inverse
    kf.H, kf.B = np.eye(5), np.eye(5)
    kf.Q, kf.R = np.diag(process_var), np.diag(measurement_var)
    kf.x, kf.P = np.zeros((5, 1)), kf.R.copy()
    return kf


@pytest.mark.parametrize("schedule", ["predict-correct", "with-extra-corrections", "with-resets",
                                      "with-extra-predictions"])
def test_the_gain_prepared_in_predict_gives_filterpys_update(schedule):
    """predict() computes the gain and posterior covariance ahead, correct() only applies the gain:
    the estimate and covariance equal a plain filterpy predict + update bit for bit, also when a
    sample comes without a prediction before it (after a reset, or a second sample) and when two
    predictions come before one."""
    rng = np.random.default_rng(11)
    q, r = np.full(5, 1e-3), np.full(5, 4e-4)
    ours, ref = FilteredError(q, r, np.zeros(5)), _reference_filter(q, r)
    for k in range(60):
        e = 0.05 * rng.standard_normal(5)
        if schedule == "with-resets" and k % 7 == 3:
            ours.reset()
            ref.x, ref.P = np.zeros((5, 1)), ref.R.copy()
        elif not (schedule == "with-extra-corrections" and k % 5 == 2):
            for _ in range(2 if schedule == "with-extra-predictions" and k % 4 == 1 else 1):
                a_e, drive = np.eye(5) + 0.01 * rng.standard_normal((5, 5)), 1e-3 * rng.standard_normal(5)
                ours.predict(a_e, drive)
                ref.F = a_e
                ref.predict(u=drive.reshape(5, 1))
        out = ours.correct(e)
        ref.update(e.reshape(5, 1))
        for name in ("x", "P", "K", "y", "z", "x_post", "P_post"):
            np.testing.assert_array_equal(getattr(ours.kf, name), getattr(ref, name), err_msg=name)
        assert ours.kf.log_likelihood == ref.log_likelihood
        np.testing.assert_array_equal(out, ref.x.ravel())   # hysteresis 0: the estimate itself


def test_reset_clears_state():
    f = FilteredError(np.full(5, 1e-3), np.full(5, 1e-3), np.zeros(5))
    f.update(np.ones(5), np.eye(5))
    f.reset()
    np.testing.assert_array_equal(f.output, np.zeros(5))
    np.testing.assert_array_equal(f.kf.x.ravel(), np.zeros(5))


def test_lapack_inverse_matches_numpy_and_refuses_a_singular_matrix():
    from awoisv_ros.control.error_filter import lapack_inverse

    rng = np.random.default_rng(5)
    a = rng.standard_normal((5, 5))
    s = a @ a.T + np.diag(np.full(5, 1e-3))
    np.testing.assert_allclose(lapack_inverse(s), np.linalg.inv(s), rtol=1e-12, atol=1e-12)
    with pytest.raises(np.linalg.LinAlgError, match="singular"):
        lapack_inverse(np.zeros((5, 5)))
