"""Dead-time compensation (control/delay.py, LtvMpc) and the closed loop's transport delay line."""
import math

import numpy as np
import pytest

from awoisv_ros.closed_loop.runner import simulate
from awoisv_ros.control import MeasuredState, MpcConfig, make_controller
from awoisv_ros.control.delay import DeadTimePredictor, shift_reference
from awoisv_ros.frenet import load_scenario
from awoisv_ros.vehicle import VehicleParams

VEHICLE = VehicleParams.default()
DT = 0.02


def predictor(delay=0, model="none"):
    return DeadTimePredictor(delay, model, DT, VEHICLE.steer_time_constant, VEHICLE.steer_rate_max,
                             VEHICLE.wheel_positions)


def test_the_paper_defaults_predict_nothing_forward():
    cfg = MpcConfig.from_yaml()
    assert cfg.actuator_model == "none" and cfg.delay_compensation_steps == 0
    for name in ("ltvmpc", "t-ltvmpc", "ft-ltvmpc"):
        assert not make_controller(name, VEHICLE, cfg).dead_time.active


def test_transit_commands_act_in_the_order_they_were_sent():
    p = predictor(delay=2)
    assert p.window == pytest.approx(2 * DT)
    a, b, c = np.array([0.01, 0.0]), np.array([0.02, 0.1]), np.array([0.03, 0.2])
    p.sent(a)
    p.sent(b)
    assert [u.tolist() for u in p.window_inputs(b)] == [a.tolist(), b.tolist()]
    p.sent(c)
    assert [u.tolist() for u in p.window_inputs(c)] == [b.tolist(), c.tolist()]
    assert p.actuated.tolist() == a.tolist()   # the oldest command has reached the actuator


def test_lag_state_follows_a_first_order_lag_under_the_rate_limit():
    p = predictor(model="lag")
    assert p.lag_steps == round(VEHICLE.steer_time_constant / DT)
    small = np.array([0.0, 0.01])
    p.sent(small)
    assert p.actuated[1] == pytest.approx(0.01 * (1 - math.exp(-DT / VEHICLE.steer_time_constant)))
    p.reset()
    big = np.array([0.0, 1.0])   # far step: the wheels move at most steer_rate_max * DT per period
    p.sent(big)
    assert 0 < p.actuated[1] <= VEHICLE.steer_rate_max * DT * 1.05
    inputs = p.window_inputs(big)
    assert len(inputs) == p.lag_steps and all(np.diff([u[1] for u in inputs]) > 0)


def test_shift_reference_interpolates_between_stages_and_holds_the_end():
    v = np.array([0.0, 1.0, 2.0, 2.0])
    assert shift_reference(v, 0.5).tolist() == [0.5, 1.5, 2.0, 2.0]
    assert shift_reference(v, 0.0).tolist() == v.tolist()


def test_measurement_is_predicted_over_the_inputs_already_sent():
    cfg = MpcConfig.from_yaml().replace(delay_compensation_steps=3)
    ctrl = make_controller("ltvmpc", VEHICLE, cfg)
    sent = [np.array([0.02, 0.05]), np.array([0.03, 0.06]), np.array([0.04, 0.07])]
    for u in sent:
        ctrl.dead_time.sent(u)
    ctrl.u_applied = sent[-1]
    v, kappa = 5.0, 0.01
    x0 = np.array([10.0, 0.05, 0.02, 0.01, 0.05])
    predicted = ctrl._predict_dead_time(x0, kappa, v)
    # reference: RK4 on the nonlinear Frenet model with the same inputs
    x = x0.copy()
    for u in sent:
        for _ in range(10):
            h = DT / 10
            k1 = ctrl.model.f(x, u, kappa, v)
            k2 = ctrl.model.f(x + h / 2 * k1, u, kappa, v)
            k3 = ctrl.model.f(x + h / 2 * k2, u, kappa, v)
            k4 = ctrl.model.f(x + h * k3, u, kappa, v)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    moved = np.abs(x - x0)
    assert moved[0] == pytest.approx(v * 3 * DT, rel=0.02)
    assert np.all(np.abs(predicted - x) <= 0.05 * moved + 1e-5)


def test_compensating_controller_steps_and_solves():
    cfg = MpcConfig.from_yaml().replace(delay_compensation_steps=2, actuator_model="lag")
    scenario = load_scenario("case2")
    for name in ("ltvmpc", "ft-ltvmpc"):
        ctrl = make_controller(name, VEHICLE, cfg)
        ref = scenario.path.horizon(5.0, 5.0, cfg.mpc_period, cfg.horizon)
        for _ in range(5):
            cmd = ctrl.step(MeasuredState(5.0, 0.05, 0.0, 0.0, 0.0, 5.0), ref)
            assert cmd.solved and np.isfinite(cmd.wheel_angles).all()


def test_transport_delay_line_holds_commands_for_k_periods():
    scenario = load_scenario("case2")
    k = 3
    run = simulate(scenario, "ltvmpc", duration=0.5, progress=False, transport_delay_steps=k)
    actual, cmd = run.series["wheel_actual"], run.series["wheel_cmd"]
    assert np.abs(cmd[0]).max() > 1e-3                   # the controller steers from the first period
    assert np.all(actual[:k + 1] == actual[0])           # ... the wheels only k periods later
    assert np.abs(actual[k + 1] - actual[0]).max() > 0
    with pytest.raises(ValueError, match="transport_delay_steps"):
        simulate(scenario, "ltvmpc", duration=0.5, progress=False, transport_delay_steps=-1)
