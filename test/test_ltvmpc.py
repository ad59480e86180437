"""LTVMPC family behaviour: tracking on the ideal model, refusal of bad input, solver-failure
fallback, standstill, reverse, and recovery from far off the path."""
import math

import numpy as np
import pytest
from ideal_loop import run_ideal_loop

from awoisv_ros.control import MeasuredState, MpcConfig, Reference, SolveStatus, make_controller

LTV_FAMILY = ("ltvmpc", "t-ltvmpc", "ft-ltvmpc")


def _const(value):
    return lambda s: np.full_like(np.asarray(s, dtype=float), value)


def _sine_kappa(s):
    return np.sin(2 * np.pi * np.asarray(s) / 150.0) / 30.0


def _sine_eref(s):
    return np.radians(20.0) * np.sin(2 * np.pi * np.asarray(s) / 100.0)


@pytest.mark.parametrize("name", LTV_FAMILY)
def test_tracks_lateral_position_and_heading_on_the_ideal_model(vehicle, frenet_model, name):
    ctrl = make_controller(name, vehicle)
    states, cmds = run_ideal_loop(ctrl, frenet_model, 400, 5.0, _sine_kappa, _sine_eref,
                                  [0.0, 0.5, 0.0, 0.0, 0.0])
    late = states[150:]
    assert np.abs(late[:, 1]).max() < 0.06                                   # m
    assert np.degrees(np.abs(late[:, 2] - _sine_eref(late[:, 0]))).max() < 3.0  # deg
    assert sum(c.solved for c in cmds) >= 0.98 * len(cmds)


def test_cmpc_keeps_beta_r_zero_and_cannot_hold_the_heading(vehicle, frenet_model):
    ctrl = make_controller("cmpc", vehicle)
    states, cmds = run_ideal_loop(ctrl, frenet_model, 300, 5.0, _sine_kappa, _sine_eref,
                                  [0.0, 0.0, 0.0, 0.0, 0.0])
    assert all(c.beta_R == 0.0 for c in cmds)
    heading_err = np.degrees(np.abs(states[100:, 2] - _sine_eref(states[100:, 0])))
    assert heading_err.max() > 10.0  # the reference swings +-20 deg, C-MPC stays near the path tangent


@pytest.mark.parametrize("name", LTV_FAMILY + ("cmpc",))
@pytest.mark.parametrize("bad", [dict(d=math.nan), dict(r=math.inf), dict(d=50.0), dict(beta=2.0),
                                 dict(v=-math.inf), dict(e_psi=7.0)])
def test_bad_measurement_is_refused_with_a_safe_command(vehicle, name, bad):
    ctrl = make_controller(name, vehicle)
    n = ctrl.cfg.horizon
    ref = Reference(np.zeros(n + 1), np.zeros(n + 1))
    good = ctrl.step(MeasuredState(0.0, 0.1, 0.0, 0.0, 0.0, 3.0), ref)
    values = dict(s=1.0, d=0.1, e_psi=0.0, beta=0.0, r=0.0, v=3.0) | bad
    cmd = ctrl.step(MeasuredState(**values), ref)
    assert cmd.status is SolveStatus.REJECTED_INPUT and cmd.safe_stop and cmd.reason
    np.testing.assert_array_equal(cmd.wheel_angles, good.wheel_angles)  # held
    assert np.all(np.isfinite(cmd.wheel_angles))


@pytest.mark.parametrize("bad_ref", [Reference(np.full(21, np.nan), np.zeros(21)),
                                     Reference(np.zeros(5), np.zeros(5)), object()])
def test_bad_reference_is_refused(vehicle, bad_ref):
    ctrl = make_controller("ft-ltvmpc", vehicle)
    cmd = ctrl.step(MeasuredState(0.0, 0.0, 0.0, 0.0, 0.0, 3.0), bad_ref)
    assert cmd.status is SolveStatus.REJECTED_INPUT and cmd.safe_stop


def test_solver_failure_uses_the_shifted_plan_then_stops_safely(vehicle):
    cfg = MpcConfig(max_fallback_steps=3, accept_residual=0.0)
    ctrl = make_controller("ltvmpc", vehicle, cfg)
    ref = Reference(np.full(21, 1 / 30), np.full(21, 0.3))
    meas = MeasuredState(0.0, 0.3, 0.0, 0.0, 0.0, 5.0)
    first = ctrl.step(meas, ref)
    assert first.solved
    ctrl.qp.backend.solver.update_settings(max_iter=1)
    statuses = [ctrl.step(MeasuredState(0.1 * k, 0.3, 0.02, 0.01, 0.01, 5.0), ref) for k in range(5)]
    assert [c.status for c in statuses[:3]] == [SolveStatus.SHIFTED_PREVIOUS] * 3
    assert all("maximum iterations" in c.reason for c in statuses[:3])
    assert statuses[3].status is SolveStatus.SAFE_STOP and statuses[3].safe_stop
    assert all(np.all(np.isfinite(c.wheel_angles)) for c in statuses)


@pytest.mark.parametrize("name", LTV_FAMILY)
def test_standstill_gives_finite_commands(vehicle, name):
    ctrl = make_controller(name, vehicle)
    ref = Reference(np.full(21, 1 / 40), np.full(21, 0.2))
    for _ in range(10):
        cmd = ctrl.step(MeasuredState(0.0, 0.2, 0.0, 0.0, 0.0, 0.0), ref)
        assert cmd.solved and np.all(np.isfinite(cmd.wheel_angles))


@pytest.mark.parametrize("name", LTV_FAMILY)
def test_reverse_driving_converges_to_the_path(vehicle, frenet_model, name):
    ctrl = make_controller(name, vehicle)
    states, cmds = run_ideal_loop(ctrl, frenet_model, 600, -2.0, _const(0.0), _const(0.0),
                                  [0.0, 0.6, 0.05, 0.0, 0.0])
    assert states[-1, 0] < -20.0                 # moved backwards along the path
    assert abs(states[-1, 1]) < 0.05 and abs(states[-1, 2]) < math.radians(2)
    assert all(np.all(np.isfinite(c.wheel_angles)) for c in cmds)


@pytest.mark.parametrize("name", LTV_FAMILY)
def test_recovers_from_5_m_off_and_90_deg_heading_error(vehicle, frenet_model, name):
    ctrl = make_controller(name, vehicle)
    states, cmds = run_ideal_loop(ctrl, frenet_model, 1000, 3.0, _const(0.0), _const(0.0),
                                  [0.0, 5.0, math.pi / 2, 0.0, 0.0])
    assert np.all(np.isfinite(states))
    assert np.abs(states[:, 1]).max() < 10.0      # no blow-up on the way
    assert abs(states[-1, 1]) < 0.1 and abs(states[-1, 2]) < math.radians(3)


@pytest.mark.parametrize("reference, weights", [("feedforward", (19.1, 4.8)), ("absolute", (3.0, 7.0))])
def test_the_qp_weighs_inputs_with_the_configured_input_weight(vehicle, reference, weights):
    cfg = MpcConfig(input_reference=reference, r_diag=(3.0, 7.0), r_feedforward_diag=(19.1, 4.8))
    ctrl = make_controller("ltvmpc", vehicle, cfg)
    first_input = slice(ctrl.qp.iu(0, 0), ctrl.qp.iu(0, 0) + 2)
    np.testing.assert_array_equal(ctrl.qp.p_mat.diagonal()[first_input], 2.0 * np.array(weights))
