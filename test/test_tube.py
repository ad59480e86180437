"""Tube ingredients: feedback gain stability, RPI box, table round trip."""
import numpy as np
import pytest

from awoisv_ros.control import MpcConfig
from awoisv_ros.control.tube import (
    TubeTable,
    active_states,
    error_model,
    feedback_gain,
    paper_gain,
    rpi_box,
    spectral_radius,
    synthesize,
)


@pytest.mark.parametrize("speed", [1.0, 2.0, 5.0, 8.0, 10.0])
def test_paper_gain_unstable_with_its_sign_and_schur_negated(frenet_model, speed):
    cfg = MpcConfig()
    k_paper = -paper_gain(cfg)  # u = u_bar + K_e e, Table 3 as printed
    ad, bd = error_model(frenet_model, speed, cfg.control_period)
    assert spectral_radius(ad, bd, k_paper) > 1.0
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
    cfg = MpcConfig()  # default gain: with the leaky d integrator
    k = feedback_gain(cfg, frenet_model)
    ad, bd = error_model(frenet_model, 5.0, cfg.control_period, cfg.integral_leak_time)
    idx = active_states(k)
    assert idx == [1, 2, 3, 4, 5]
    a_e = (ad + bd @ k)[np.ix_(idx, idx)]
    w = np.array([0.002, 0.001, 0.002, 0.002, 0.002 * cfg.control_period])
    h = rpi_box(a_e, w)
    rng = np.random.default_rng(0)
    e = np.zeros((200, 5))
    worst = np.zeros(5)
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


@pytest.mark.parametrize("speed", [-2.0, 1.0, 5.0, 8.0])
def test_integral_gain_closes_the_integrators_and_is_schur(frenet_model, speed):
    plain = MpcConfig(feedback_integral_weight=(0.0, 0.0))
    integral = MpcConfig(feedback_integral_weight=(20.0, 20.0))
    k0, k = feedback_gain(plain, frenet_model, speed), feedback_gain(integral, frenet_model, speed)
    assert np.all(k0[:, 5:] == 0.0)               # weight 0: the paper's plain tube
    assert np.any(np.abs(k[:, 5:]) > 1e-3)        # on: the integrals are fed back
    ad, bd = error_model(frenet_model, speed, integral.control_period, integral.integral_leak_time)
    assert spectral_radius(ad, bd, k) < 1.0       # includes the two integrator modes


def test_integral_feedback_removes_a_constant_input_offset(frenet_model):
    """Error dynamics with a constant input disturbance (the plant needing other inputs than the
    nominal model): the plain gain leaves a steady d and e_psi offset, pure integrators none, and
    leaky integrators (the default) a smaller d offset than the plain gain."""
    offset = np.array([0.01, -0.01])  # rad on (theta_R, beta_R)
    configs = {"plain": MpcConfig(feedback_integral_weight=(0.0, 0.0)),
               "pure": MpcConfig(feedback_integral_weight=(20.0, 20.0), integral_leak_time=0.0),
               "leaky": MpcConfig(feedback_integral_weight=(10.0, 0.0), integral_leak_time=2.0)}
    finals = {}
    for name, cfg in configs.items():
        k = feedback_gain(cfg, frenet_model, 5.0)
        ad, bd = error_model(frenet_model, 5.0, cfg.control_period, cfg.integral_leak_time)
        x = np.zeros(7)
        for _ in range(20000):  # 400 s at 50 Hz
            x = (ad + bd @ k) @ x + bd @ offset
            x[0] = 0.0
        finals[name] = x
    assert abs(finals["plain"][1]) > 1e-3 or abs(finals["plain"][2]) > 1e-3
    assert abs(finals["pure"][1]) < 1e-6 and abs(finals["pure"][2]) < 1e-6
    assert abs(finals["leaky"][1]) < 0.5 * abs(finals["plain"][1])


def test_integral_table_has_integrator_half_widths(vehicle):
    table = synthesize(vehicle, MpcConfig(feedback_integral_weight=(20.0, 20.0)), [0.002, 0.001, 0.002, 0.002],
                       speeds=[1.0, 5.0])
    assert table.gains.shape == (2, 2, 7) and table.half_widths.shape == (2, 7)
    assert np.all(table.half_widths[:, 5:] > 0.0)


def test_rpi_doubling_tail_is_an_outer_bound_of_the_exact_series():
    rng = np.random.default_rng(3)
    for _ in range(5):
        a = rng.normal(size=(4, 4))
        a *= 0.995 / np.max(np.abs(np.linalg.eigvals(a)))      # slow: many terms
        w = rng.uniform(0.5, 1.5, 4)
        exact = rpi_box(a, w, exact_terms=200000)
        tail = rpi_box(a, w, exact_terms=50)                  # most of it by doubling
        assert np.all(tail >= exact * (1 - 1e-12))


def test_shipped_table_was_made_for_the_default_configuration(vehicle):
    """The controllers load data/tube_table.json only when its fingerprint matches; a stale table
    would be re-synthesised on every build of a tube controller instead."""
    from awoisv_ros.control.tube import gain_fingerprint
    from awoisv_ros.resources import tube_table_file

    path = tube_table_file()
    assert path is not None
    assert TubeTable.load(path).fingerprint == gain_fingerprint(MpcConfig.from_yaml(), vehicle)


@pytest.mark.parametrize("reference, weights", [("feedforward", (19.1, 4.8)), ("absolute", (3.0, 7.0))])
def test_the_lqr_weighs_inputs_as_the_mpc_cost_does(frenet_model, reference, weights):
    """input_weight: r_feedforward_diag with input_reference feedforward, r_diag with absolute; the
    LQR gain follows it (and not the other vector)."""
    cfg = MpcConfig(input_reference=reference, r_diag=(3.0, 7.0), r_feedforward_diag=(19.1, 4.8))
    assert cfg.input_weight == weights
    same = MpcConfig(input_reference="absolute", r_diag=weights)
    np.testing.assert_array_equal(feedback_gain(cfg, frenet_model, 5.0), feedback_gain(same, frenet_model, 5.0))
    other = MpcConfig(input_reference="absolute", r_diag=(19.1, 19.1))
    assert not np.allclose(feedback_gain(cfg, frenet_model, 5.0), feedback_gain(other, frenet_model, 5.0))
