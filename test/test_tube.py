"""Tube ingredients: feedback gain stability, RPI box, table round trip."""
import numpy as np
import pytest

from awoisv_ros.control import MpcConfig
from awoisv_ros.control.tube import (TubeTable, error_model, feedback_gain, rpi_box, spectral_radius,
                                     synthesize)


@pytest.mark.parametrize("speed", [1.0, 2.0, 5.0, 8.0, 10.0])
def test_paper_gain_unstable_with_its_sign_and_schur_negated(frenet_model, speed):
    cfg = MpcConfig()
    k_paper = cfg.k_e_matrix
    ad, bd = error_model(frenet_model, speed, cfg.control_period)
    assert spectral_radius(ad, bd, k_paper) > 1.0          # u = u_bar + K_e e, Table 3 as printed
    assert spectral_radius(ad, bd, -k_paper) < 1.0         # what 'paper' uses
    ad_mpc, bd_mpc = error_model(frenet_model, speed, cfg.mpc_period)
    assert spectral_radius(ad_mpc, bd_mpc, k_paper) > 1.0  # also unstable at T_mpc


@pytest.mark.parametrize("weight", [1.0, 100.0])
def test_lqr_gain_is_schur_over_the_speed_range(frenet_model, weight):
    cfg = MpcConfig(feedback_gain="lqr", feedback_input_weight=weight)
    k = feedback_gain(cfg, frenet_model)
    assert np.all(k[:, 0] == 0.0)  # s is not fed back
    for speed in (1.0, 3.0, 5.0, 8.0):
        ad, bd = error_model(frenet_model, speed, cfg.control_period)
        assert spectral_radius(ad, bd, k) < 1.0


def test_rpi_box_contains_simulated_error_trajectories(frenet_model):
    cfg = MpcConfig()
    k = feedback_gain(cfg, frenet_model)
    ad, bd = error_model(frenet_model, 5.0, cfg.control_period)
    a_e = (ad + bd @ k)[1:, 1:]
    w = np.array([0.002, 0.001, 0.002, 0.002])
    h = rpi_box(a_e, w)
    rng = np.random.default_rng(0)
    e = np.zeros((200, 4))
    worst = np.zeros(4)
    for _ in range(3000):
        e = e @ a_e.T + rng.choice([-1.0, 1.0], size=e.shape) * w  # extreme-point disturbances
        worst = np.maximum(worst, np.abs(e).max(axis=0))
    assert np.all(worst <= h)
    assert np.all(h >= w)


def test_rpi_box_rejects_unstable_dynamics_and_bad_disturbance():
    with pytest.raises(ValueError, match="Schur"):
        rpi_box(np.diag([1.01, 0.5]), np.array([0.1, 0.1]))
    with pytest.raises(ValueError, match="positive"):
        rpi_box(np.diag([0.5, 0.5]), np.array([0.0, 0.1]))


def test_table_round_trip_and_interpolation(tmp_path, vehicle):
    table = synthesize(vehicle, MpcConfig(), [0.002, 0.001, 0.002, 0.002], speeds=[-2.0, 1.0, 5.0])
    path = tmp_path / "tube.json"
    table.save(path)
    loaded = TubeTable.load(path)
    np.testing.assert_allclose(loaded.half_widths, table.half_widths)
    np.testing.assert_allclose(loaded.gains, table.gains)
    assert loaded.fingerprint == table.fingerprint
    h, k = loaded.at(3.0)
    np.testing.assert_allclose(h, 0.5 * (table.half_widths[1] + table.half_widths[2]))
    np.testing.assert_allclose(k, 0.5 * (table.gains[1] + table.gains[2]))
    np.testing.assert_allclose(loaded.at(9.0)[0], table.half_widths[2])  # clamped to the grid


def test_reverse_gain_is_stabilising_and_differs_from_forward(frenet_model):
    cfg = MpcConfig()
    k_fwd, k_rev = feedback_gain(cfg, frenet_model, 2.0), feedback_gain(cfg, frenet_model, -2.0)
    ad, bd = error_model(frenet_model, -2.0, cfg.control_period)
    assert spectral_radius(ad, bd, k_rev) < 1.0
    assert spectral_radius(ad, bd, k_fwd) > spectral_radius(ad, bd, k_rev)
    assert np.sign(k_rev[1, 1]) == -np.sign(k_fwd[1, 1])  # d -> beta_R feedback flips in reverse
