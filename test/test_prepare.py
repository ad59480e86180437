"""The LTV controllers' preparation phase (LtvMpc.prepare, linearization_point predicted): the same
commands whether a node calls prepare() after each step or step() prepares itself; a prepared
linearisation used only within prepare_tolerance of the step's point; the fallback to the step's
own point computing what `measured` computes; `auto` per controller; tracking with the prediction
as with the paper's measured point."""
from dataclasses import replace

import numpy as np
import pytest
from ideal_loop import run_ideal_loop

from awoisv_ros.control import MeasuredState, MpcConfig, Reference, make_controller

LTV_FAMILY = ("ltvmpc", "t-ltvmpc", "ft-ltvmpc", "cmpc")
N = MpcConfig().horizon
PREDICTED = MpcConfig(linearization_point="predicted")


def _inputs(steps: int, seed: int = 0) -> list:
    """A drifting, noisy measurement on a curved path with a swinging heading reference."""
    rng = np.random.default_rng(seed)
    pairs = []
    for k in range(steps):
        s = 0.1 * k
        x = np.array([s, 0.3 - 0.002 * k, 0.05, 0.01, 0.02]) + [0.0, 0.01, 0.003, 0.003, 0.002] * rng.standard_normal(5)
        stages = s + 1.25 * np.arange(N + 1)
        pairs.append((MeasuredState(*x, 5.0), Reference(np.sin(stages / 20.0) / 40.0, 0.2 * np.sin(stages / 15.0))))
    return pairs


def _fields(cmd):
    return (cmd.theta_R, cmd.beta_R, tuple(cmd.wheel_angles), cmd.iterations, cmd.status)


@pytest.mark.parametrize("name", LTV_FAMILY)
def test_prepare_after_each_step_gives_the_commands_of_steps_that_prepare_themselves(vehicle, name):
    by_node, offline = make_controller(name, vehicle, PREDICTED), make_controller(name, vehicle, PREDICTED)
    node_cmds, offline_cmds = [], []
    for pair in _inputs(60):
        node_cmds.append(by_node.step(*pair))
        by_node.prepare()
        offline_cmds.append(offline.step(*pair))
    assert [_fields(c) for c in node_cmds] == [_fields(c) for c in offline_cmds]
    assert not node_cmds[0].prepared and all(c.prepared for c in node_cmds[1:])
    assert all(c.prepare_time_s > 0.0 for c in node_cmds[1:])         # timed outside the step
    assert all(c.prepare_time_s == 0.0 for c in offline_cmds)          # inside step_time_s there


@pytest.mark.parametrize("name", LTV_FAMILY)
def test_zero_tolerance_falls_back_to_the_measured_point(vehicle, name):
    measured = make_controller(name, vehicle, MpcConfig(linearization_point="measured"))
    zero_tol = make_controller(name, vehicle, PREDICTED.replace(prepare_tolerance=(0.0,) * 6))
    a = [measured.step(*pair) for pair in _inputs(40)]
    b = [zero_tol.step(*pair) for pair in _inputs(40)]
    assert [_fields(c) for c in a] == [_fields(c) for c in b]
    assert not any(c.prepared for c in a + b)


@pytest.mark.parametrize("component, offset", [("d", 1.0), ("e_psi", 0.3), ("beta", 0.3), ("r", 0.3), ("v", 2.0)])
def test_a_point_beyond_the_tolerance_is_linearised_itself(vehicle, component, offset):
    ctrl = make_controller("ltvmpc", vehicle, PREDICTED)
    pairs = _inputs(3)
    ctrl.step(*pairs[0])
    ctrl.prepare()
    near = ctrl.step(*pairs[1])
    ctrl.prepare()
    meas, ref = pairs[2]
    far = ctrl.step(replace(meas, **{component: getattr(meas, component) + offset}), ref)
    assert near.prepared and not far.prepared and far.solved


def test_any_schedule_of_prepare_calls_gives_the_commands_of_steps_that_prepare_themselves(vehicle):
    """prepare() once, twice or not at all between steps; a refused input, a jump that re-centres
    the tube and a reset on the way."""
    pairs = _inputs(40, seed=2)
    pairs[12] = (replace(pairs[12][0], d=float("nan")), pairs[12][1])
    pairs[18] = (replace(pairs[18][0], d=pairs[18][0].d + 1.5), pairs[18][1])
    for name in ("ltvmpc", "ft-ltvmpc"):
        by_node, offline = make_controller(name, vehicle, PREDICTED), make_controller(name, vehicle, PREDICTED)
        node_cmds, offline_cmds = [], []
        for k, pair in enumerate(pairs):
            if k == 25:
                by_node.reset()
                offline.reset()
            node_cmds.append(by_node.step(*pair))
            offline_cmds.append(offline.step(*pair))
            for _ in range(k % 3):   # 0, 1 or 2 calls
                by_node.prepare()
        assert [_fields(c) for c in node_cmds] == [_fields(c) for c in offline_cmds]
        assert node_cmds[12].safe_stop and not node_cmds[13].prepared and not node_cmds[25].prepared
        assert not node_cmds[18].prepared and not node_cmds[19].prepared   # 1.5 m off, then back
    assert by_node.resets >= 3   # (FT-LTVMPC) the start, the jump, the return; then the reset's start


def test_a_curvature_step_within_the_tolerance_is_previewed(vehicle):
    """An arc just inside the curvature tolerance after two straight steps: the stage curvatures
    are taken relative to the prepared linearisation's (straight) curvature, so the command follows
    the arc (a preview relative to the step's own curvature left it 0.59 deg off, at the
    straight's command)."""
    straight, arc = Reference(np.zeros(N + 1), np.zeros(N + 1)), Reference(np.full(N + 1, 0.009), np.zeros(N + 1))
    cmds = {}
    for point in ("measured", "predicted"):
        ctrl = make_controller("ltvmpc", vehicle, MpcConfig(linearization_point=point))
        for s, ref in ((0.0, straight), (0.1, straight), (0.2, arc)):
            cmd = ctrl.step(MeasuredState(s, 0.1, 0.0, 0.0, 0.0, 5.0), ref)
            ctrl.prepare()
        cmds[point] = cmd
    assert cmds["predicted"].prepared and not cmds["measured"].prepared
    assert abs(cmds["predicted"].theta_R - cmds["measured"].theta_R) < np.radians(0.2)


def test_a_curvature_jump_beyond_the_tolerance_is_linearised_itself(vehicle):
    ctrl = make_controller("ft-ltvmpc", vehicle)
    meas = MeasuredState(0.0, 0.1, 0.0, 0.0, 0.0, 5.0)
    straight, arc = Reference(np.zeros(N + 1), np.zeros(N + 1)), Reference(np.full(N + 1, 0.05), np.zeros(N + 1))
    ctrl.step(meas, straight)
    assert ctrl.step(replace(meas, s=0.1), straight).prepared
    assert not ctrl.step(replace(meas, s=0.2), arc).prepared


@pytest.mark.parametrize("name, predicts", [("ltvmpc", False), ("cmpc", False), ("t-ltvmpc", True),
                                            ("ft-ltvmpc", True)])
def test_auto_predicts_the_tube_variants_nominal_state_only(vehicle, name, predicts):
    ctrl = make_controller(name, vehicle, MpcConfig(linearization_point="auto"))
    cmds = []
    for pair in _inputs(5):
        cmds.append(ctrl.step(*pair))
        ctrl.prepare()
    assert [c.prepared for c in cmds[1:]] == [predicts] * 4


def test_nothing_is_prepared_after_a_refused_input_or_a_reset(vehicle):
    ctrl = make_controller("ft-ltvmpc", vehicle)
    pairs = _inputs(4)
    ctrl.step(*pairs[0])
    refused = ctrl.step(replace(pairs[1][0], d=float("nan")), pairs[1][1])
    ctrl.prepare()
    after_refusal = ctrl.step(*pairs[2])
    ctrl.reset()
    ctrl.prepare()
    after_reset = ctrl.step(*pairs[3])
    assert refused.safe_stop and not after_refusal.prepared and not after_reset.prepared
    assert after_refusal.solved and after_reset.solved


@pytest.mark.parametrize("name", ("ltvmpc", "ft-ltvmpc"))
def test_the_predicted_point_tracks_like_the_measured_one_on_the_ideal_model(vehicle, frenet_model, name):
    def kappa(s):
        return np.sin(2 * np.pi * np.asarray(s) / 150.0) / 30.0

    def e_ref(s):
        return np.radians(20.0) * np.sin(2 * np.pi * np.asarray(s) / 100.0)

    runs = {}
    for point in ("measured", "predicted"):   # (auto: predicted for FT-LTVMPC only)
        ctrl = make_controller(name, vehicle, MpcConfig(linearization_point=point))
        states, cmds = run_ideal_loop(ctrl, frenet_model, 300, 5.0, kappa, e_ref, [0.0, 0.5, 0.0, 0.0, 0.0],
                                      noise=[0.0, 0.02, 0.005, 0.005, 0.002], seed=3)
        runs[point] = (states, cmds)
    (xm, cm), (xp, cp) = runs["measured"], runs["predicted"]
    assert sum(c.prepared for c in cp) >= 0.95 * len(cp)
    assert all(c.solved for c in cm + cp)
    late_m, late_p = np.abs(xm[100:, 1]), np.abs(xp[100:, 1])
    assert late_p.max() < 0.06 and abs(np.median(late_p) - np.median(late_m)) < 0.005   # m
    inputs = np.array([[c.theta_R, c.beta_R] for c in cm]) - np.array([[c.theta_R, c.beta_R] for c in cp])
    assert np.abs(inputs).max() < np.radians(1.0)
