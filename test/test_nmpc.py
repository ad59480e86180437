"""Tests of awoisv_ros.control.nmpc: the NMPC baseline (casadi + IPOPT on the Frenet model)."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from awoisv_ros import kinematics
from awoisv_ros.control import MeasuredState, MpcConfig, Reference, SolveStatus, make_controller
from awoisv_ros.control.nmpc import Nmpc
from awoisv_ros.vehicle import VehicleParams

VEH = VehicleParams.default()
CFG = MpcConfig(controller="nmpc")
N = CFG.horizon
POS = VEH.wheel_positions
LOSM_H = VEH.half_track + CFG.losm_margin
RATE = CFG.steer_rate_max * CFG.mpc_period


def _ref(kappa, e_ref):
    return Reference(np.full(N + 1, kappa), np.full(N + 1, e_ref))


STRAIGHT = _ref(0.0, 0.0)
HARD = (MeasuredState(0.1, 1.0, 0.0, 0.0, 0.0, 5.0), _ref(0.5, 0.6))   # needs ~80-100 iterations


TEST_TIME_CAP = 5.0   # s per solve: the test machine may be loaded; iteration counts are checked


@pytest.fixture(scope="module")
def ctrl():
    return Nmpc(VEH, CFG, max_time=TEST_TIME_CAP)


@pytest.fixture()
def nmpc(ctrl):
    ctrl.reset()
    return ctrl


def _rk4_plant(model, x, u, kappa, v, dt=0.02, h=0.001):
    """The nonlinear Frenet model itself as the plant: RK4 at h over one control period."""
    for _ in range(round(dt / h)):
        k1 = model.f(x, u, kappa, v)
        k2 = model.f(x + h / 2 * k1, u, kappa, v)
        k3 = model.f(x + h / 2 * k2, u, kappa, v)
        k4 = model.f(x + h * k3, u, kappa, v)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def test_factory_builds_the_nmpc():
    controller = make_controller("nmpc", VEH, MpcConfig())
    assert isinstance(controller, Nmpc) and controller.name == "nmpc"
    assert controller.cfg.controller == "nmpc" and controller.n == CFG.horizon


def test_solves_from_a_nominal_state(nmpc):
    meas = MeasuredState(0.0, 0.5, 0.0, 0.0, 0.0, 5.0)
    cmd = nmpc.step(meas, STRAIGHT)
    assert cmd.status is SolveStatus.SOLVED and cmd.solved and not cmd.safe_stop
    assert cmd.iterations >= 1 and 0 < cmd.solve_time_s <= cmd.step_time_s
    assert cmd.predicted_states.shape == (N + 1, 5)
    np.testing.assert_allclose(cmd.predicted_states[0], meas.as_array())
    # left of the path: the plan steers right and brings d down over the horizon
    assert abs(cmd.predicted_states[-1, 1]) < 0.5 * meas.d
    assert max(abs(cmd.theta_R), abs(cmd.beta_R)) <= CFG.input_limit
    np.testing.assert_allclose(cmd.wheel_angles, kinematics.wheel_angles(cmd.theta_R, cmd.beta_R, POS))
    np.testing.assert_allclose(nmpc.u_applied, [cmd.theta_R, cmd.beta_R])
    np.testing.assert_allclose(nmpc.wheel_angles, cmd.wheel_angles)


@pytest.mark.parametrize("speed", [1.0, 5.0])
def test_collocation_prediction_tracks_the_continuous_model(nmpc, speed):
    """Stage by stage, the solver's states match a tight-tolerance integration of the model
    with the planned (piecewise-constant) inputs, also at 1 m/s where beta/r are stiffest."""
    s = speed * CFG.mpc_period * np.arange(N + 1)
    ref = Reference(np.sin(s / 10.0) / 25.0, np.radians(20.0) * np.cos(s / 8.0))
    cmd = nmpc.step(MeasuredState(0.0, 0.5, 0.1, 0.05, 0.02, speed), ref)
    assert cmd.solved
    plan_x, plan_u = cmd.predicted_states, nmpc.planned_inputs
    x = plan_x[0]
    for k in range(N):
        sol = solve_ivp(lambda t, y: nmpc.model.f(y, plan_u[k], ref.kappa[k], speed),
                        (0.0, CFG.mpc_period), x, method="LSODA", rtol=1e-9, atol=1e-11)
        assert sol.success
        x = sol.y[:, -1]
        assert abs(x[1] - plan_x[k + 1, 1]) < 5e-3, f"d at stage {k + 1}"
        assert abs(x[2] - plan_x[k + 1, 2]) < 5e-3, f"e_psi at stage {k + 1}"


def test_constraints_hold_on_the_solution(nmpc):
    """Tight curve with a large reference heading from straight wheels: the steering-rate and
    LoSM bounds become active and hold; soft violations are exactly what the slack reports."""
    ref = _ref(0.8, 0.5)
    cmd = nmpc.step(MeasuredState(0.0, 0.3, 0.0, 0.0, 0.0, 2.0), ref)
    assert cmd.solved
    x, u = cmd.predicted_states, nmpc.planned_inputs
    assert np.all(np.abs(u) <= CFG.input_limit + 1e-9)
    c0 = np.abs(np.cos(u[:, 1]) / np.tan(u[:, 0]))
    assert np.all(c0 >= LOSM_H - 1e-6)
    assert np.min(c0) < LOSM_H + 1e-3                      # LoSM active
    delta = np.vstack([np.zeros(VEH.n_wheels), kinematics.wheel_angles(u[:, 0], u[:, 1], POS)])
    rate = np.abs(np.diff(delta, axis=0))
    assert np.all(rate <= RATE + 1e-6)
    assert rate.max() > RATE - 1e-4                        # steering rate active
    gap = np.abs(x[1:, 3] - u[np.minimum(np.arange(1, N + 1), N - 1), 1])
    violations = [gap.max() - CFG.beta_band, np.abs(x[1:, 4]).max() - CFG.r_max,
                  abs(x[N, 1]) - CFG.terminal_d, abs(x[N, 2] - ref.e_psi_ref[N]) - CFG.terminal_e_psi]
    assert np.all(gap <= CFG.beta_band + cmd.slack_max + 1e-6)
    assert np.all(np.abs(x[1:, 4]) <= CFG.r_max + cmd.slack_max + 1e-6)
    assert cmd.slack_max == pytest.approx(max(max(violations), 0.0), abs=1e-4)
    # the applied command respects the exact LoSM set as well
    assert abs(math.cos(cmd.beta_R) / math.tan(cmd.theta_R)) >= LOSM_H - 1e-9


def test_closed_loop_on_the_nonlinear_model_converges(nmpc):
    """Constant curve (R = 30 m) at 5 m/s with a 15 deg reference heading, starting 0.5 m left
    and 6 deg off: lateral and heading errors shrink within 1.2 s."""
    kappa, e_ref, speed = 1.0 / 30.0, math.radians(15.0), 5.0
    ref = _ref(kappa, e_ref)
    x = np.array([0.0, 0.5, 0.15, 0.0, 0.0])
    err0 = np.array([abs(x[1]), abs(x[2] - e_ref)])
    for _ in range(60):
        cmd = nmpc.step(MeasuredState(*x, speed), ref)
        assert cmd.solved, cmd.reason
        x = _rk4_plant(nmpc.model, x, np.array([cmd.theta_R, cmd.beta_R]), kappa, speed)
    err = np.array([abs(x[1]), abs(x[2] - e_ref)])
    assert err[0] < 0.1 * err0[0]
    assert err[1] < 0.2 * err0[1]


def test_nan_and_malformed_inputs_get_a_safe_command(nmpc):
    good = nmpc.step(MeasuredState(0.0, 0.3, 0.0, 0.0, 0.0, 5.0), STRAIGHT)
    assert good.solved
    bad_inputs = [(MeasuredState(0.0, float("nan"), 0.0, 0.0, 0.0, 5.0), STRAIGHT),
                  (MeasuredState(0.0, 0.3, 0.0, 0.0, 0.0, 5.0),
                   Reference(np.r_[np.nan, np.zeros(N)], np.zeros(N + 1))),
                  (MeasuredState(0.0, 0.3, 0.0, 0.0, 0.0, 5.0), Reference(np.zeros(N), np.zeros(N)))]
    for meas, ref in bad_inputs:
        cmd = nmpc.step(meas, ref)
        assert cmd.status is SolveStatus.REJECTED_INPUT and cmd.safe_stop and cmd.reason
        np.testing.assert_array_equal(cmd.wheel_angles, good.wheel_angles)
        assert (cmd.theta_R, cmd.beta_R) == (good.theta_R, good.beta_R)
        assert np.all(np.isfinite(cmd.wheel_angles))
    assert nmpc.step(MeasuredState(0.1, 0.3, 0.0, 0.0, 0.0, 5.0), STRAIGHT).solved


def test_warm_start_needs_far_fewer_iterations_than_a_cold_start(nmpc):
    """Ten closed-loop steps in, the same problem (state, reference, previous input) is solved
    warm and then cold from scratch: the same answer in at most half the iterations."""
    kappa, e_ref, speed = 1.0 / 30.0, math.radians(15.0), 5.0
    ref = _ref(kappa, e_ref)
    x = np.array([0.0, 0.5, 0.15, 0.0, 0.0])
    for _ in range(10):
        cmd = nmpc.step(MeasuredState(*x, speed), ref)
        x = _rk4_plant(nmpc.model, x, np.array([cmd.theta_R, cmd.beta_R]), kappa, speed)
    u_prev = nmpc.u_applied.copy()
    warm = nmpc.step(MeasuredState(*x, speed), ref)
    nmpc.reset()
    nmpc.u_applied = u_prev
    cold = nmpc.step(MeasuredState(*x, speed), ref)
    assert warm.status is SolveStatus.SOLVED and cold.status is SolveStatus.SOLVED
    assert 2 * warm.iterations <= cold.iterations, (warm.iterations, cold.iterations)
    np.testing.assert_allclose([warm.theta_R, warm.beta_R], [cold.theta_R, cold.beta_R], atol=1e-4)


def test_solver_failure_falls_back_to_the_shifted_plan_then_safe_stop():
    capped = Nmpc(VEH, CFG.replace(max_fallback_steps=2), max_iter=10, max_time=TEST_TIME_CAP)
    first = capped.step(MeasuredState(0.0, 0.0, 0.0, 0.0, 0.0, 5.0), STRAIGHT)
    assert first.status is SolveStatus.SOLVED, first.reason      # ~7 iterations
    plan = capped.planned_inputs
    for _ in range(2):
        cmd = capped.step(*HARD)
        assert cmd.status is SolveStatus.SHIFTED_PREVIOUS and not cmd.safe_stop
        assert "Maximum_Iterations_Exceeded" in cmd.reason and cmd.iterations == 10
        np.testing.assert_allclose([cmd.theta_R, cmd.beta_R], plan[0])   # 40 ms < T_mpc: stage 0
        np.testing.assert_allclose(cmd.predicted_states, first.predicted_states)
    stop = capped.step(*HARD)                                   # max_fallback_steps used up
    assert stop.status is SolveStatus.SAFE_STOP and stop.safe_stop
    np.testing.assert_allclose(stop.wheel_angles, capped.wheel_angles)
    capped.reset()
    fresh = capped.step(*HARD)                                  # no previous plan at all
    assert fresh.status is SolveStatus.SAFE_STOP and fresh.safe_stop and "no previous plan" in fresh.reason
    np.testing.assert_array_equal(fresh.wheel_angles, np.zeros(VEH.n_wheels))


def test_solver_time_out_is_a_failure():
    hurried = Nmpc(VEH, CFG, max_time=1e-4)
    cmd = hurried.step(MeasuredState(0.0, 0.5, 0.0, 0.0, 0.0, 5.0), STRAIGHT)
    assert cmd.status is SolveStatus.SAFE_STOP and cmd.safe_stop
    assert "Time_Exceeded" in cmd.reason, cmd.reason


@pytest.mark.parametrize("kwargs", [dict(max_iter=0), dict(max_iter=2.5), dict(max_time=0.0),
                                    dict(max_time=float("nan"))])
def test_bad_solver_caps_are_refused(kwargs):
    with pytest.raises(ValueError, match=next(iter(kwargs))):
        Nmpc(VEH, CFG, **kwargs)
