"""mpc_solver node (rclpy, one process): one step per horizon, outputs, watchdog safe stop, bad input."""
import pytest

pytest.importorskip("rclpy")

from rclpy.parameter import Parameter  # noqa: E402

from awoisv_ros.control import MeasuredState, MpcConfig, make_controller  # noqa: E402
from awoisv_ros.frenet import load_scenario  # noqa: E402
from awoisv_ros.nodes import conversions as cv  # noqa: E402
from awoisv_ros.nodes import qos  # noqa: E402
from awoisv_ros.nodes.diagnostics import ERROR, level_of, status_values  # noqa: E402
from awoisv_ros.nodes.mpc_solver import MpcSolverNode  # noqa: E402
from awoisv_ros.vehicle import VehicleParams  # noqa: E402

DOMAIN_ID = 72
STATE = (50.0, 0.1, 0.05, 0.0, 0.0, 3.0)   # s, d, e_psi, beta, r, v


def _setup(ros, collect, **params):
    node = ros.add(MpcSolverNode(context=ros.context, parameter_overrides=[
        Parameter(k, value=v) for k, v in params.items()]))
    test = ros.node("mpc_test")
    pubs = {n: qos.publisher(test, n) for n in (qos.REFERENCE_HORIZON,)}
    outs = {n: collect(test, n) for n in (qos.STEER_CMD, qos.SPEED_CMD, qos.MPC_STATUS, qos.DIAGNOSTICS)}
    for p in pubs.values():
        ros.wait_matched(p)
    for p in (node.steer_pub, node.speed_pub, node.status_pub):
        ros.wait_matched(p)
    path = load_scenario("case3").path
    return node, pubs, outs, path


@pytest.fixture
def setup(ros, collect):
    # a watchdog window of 10 periods (0.2 s): on a loaded machine a horizon can reach the node more
    # than the default 3 periods after its stamp, and the node must not step on such a horizon
    return _setup(ros, collect, watchdog_periods=10)


def _send(ros, pubs, path, t_ns, state=STATE, dt=0.25):
    s, d, e, beta, r, v = state
    h = path.horizon(s, v, dt, 20)
    pubs[qos.REFERENCE_HORIZON].publish(cv.horizon_msg(cv.stamp_from_ns(t_ns), "odom", h, 3.5, state))
    return h


def test_one_step_per_horizon_with_the_controllers_output(ros, setup):
    node, pubs, outs, path = setup
    NS = ros.now_ns()
    h = _send(ros, pubs, path, NS)
    assert ros.spin_until(lambda: len(outs[qos.MPC_STATUS]) == 1, 10.0)
    ros.spin_for(0.05)
    # the step's outputs carry the horizon's stamp (on a loaded machine the watchdog's safe stop, with
    # the node clock's stamp, may follow them before the test looks)
    steer, speed = ([m for m in outs[n].msgs if cv.ns_from_stamp(m.header.stamp) == NS]
                    for n in (qos.STEER_CMD, qos.SPEED_CMD))
    assert len(steer) == len(speed) == 1
    steer, speed = steer[0], speed[0]
    assert cv.ns_from_stamp(outs[qos.MPC_STATUS].last.header.stamp) == NS
    reference = make_controller("ft-ltvmpc", VehicleParams.default(), MpcConfig.from_yaml())
    cmd = reference.step(MeasuredState(*STATE), h)
    assert (steer.vector.x, steer.vector.y) == pytest.approx((cmd.theta_R, cmd.beta_R), abs=1e-6)
    assert (speed.vector.x, speed.vector.y, speed.vector.z) == (3.5, 1.0, 0.0)
    status = status_values(outs[qos.MPC_STATUS].last.status[0])
    assert status["status"] == "solved" and int(status["iterations"]) > 0
    assert float(status["solve_time_ms"]) > 0 and "feedback_error_d" in status
    # the same horizon again (a duplicate delivery) is not stepped on twice
    _send(ros, pubs, path, NS)
    ros.spin_for(0.3)
    assert node.steps == 1


def test_the_node_prepares_the_next_step_after_its_commands(ros, setup):
    node, pubs, outs, path = setup
    NS = ros.now_ns()
    second = (STATE[0] + 0.07, STATE[1] - 0.01) + tuple(STATE[2:])
    h1 = _send(ros, pubs, path, NS)
    assert ros.spin_until(lambda: len(outs[qos.MPC_STATUS]) == 1, 10.0)
    h2 = _send(ros, pubs, path, NS + 20_000_000, state=second)
    assert ros.spin_until(lambda: len(outs[qos.MPC_STATUS]) == 2, 10.0)
    status = status_values(outs[qos.MPC_STATUS].last.status[0])
    assert status["prepared"] == "True" and float(status["prepare_time_ms"]) > 0
    # the same commands as a controller that prepares inside its steps (offline loops)
    reference = make_controller("ft-ltvmpc", VehicleParams.default(), MpcConfig.from_yaml())
    reference.step(MeasuredState(*STATE), h1)
    cmd = reference.step(MeasuredState(*second), h2)
    steer = [m for m in outs[qos.STEER_CMD].msgs if cv.ns_from_stamp(m.header.stamp) == NS + 20_000_000]
    assert len(steer) == 1 and (steer[0].vector.x, steer[0].vector.y) == pytest.approx((cmd.theta_R, cmd.beta_R),
                                                                                       abs=1e-6)


def test_horizon_with_the_wrong_stage_spacing_is_dropped(ros, setup):
    node, pubs, outs, path = setup
    NS = ros.now_ns()
    _send(ros, pubs, path, NS, dt=0.2)
    assert ros.spin_until(lambda: node.drops.counts["malformed reference_horizon"] == 1, 5.0)
    ros.spin_for(0.2)
    assert node.steps == 0
    assert all(cv.ns_from_stamp(m.header.stamp) != NS for m in outs[qos.STEER_CMD].msgs)


def test_stale_inputs_give_a_safe_stop_and_an_error_until_they_return(ros, setup):
    node, pubs, outs, path = setup
    NS = ros.now_ns()
    _send(ros, pubs, path, NS)
    assert ros.spin_until(lambda: node.steps == 1 and len(outs[qos.STEER_CMD]) >= 1, 10.0)
    held = (outs[qos.STEER_CMD].last.vector.x, outs[qos.STEER_CMD].last.vector.y)
    # nothing for > 10 periods: speed_cmd asks for a safe stop, steer_cmd holds theta_R-beta_R
    assert ros.spin_until(lambda: len(outs[qos.SPEED_CMD]) and outs[qos.SPEED_CMD].last.vector.z == 1.0, 3.0)
    speed = outs[qos.SPEED_CMD].last
    assert (speed.vector.x, speed.vector.y) == (0.0, node.cfg.safe_deceleration)
    assert (outs[qos.STEER_CMD].last.vector.x, outs[qos.STEER_CMD].last.vector.y) == held
    diag = outs[qos.DIAGNOSTICS]
    assert ros.spin_until(lambda: any(level_of(s) == ERROR and "stale input" in s.message
                                      for m in diag.msgs for s in m.status), 3.0)
    # inputs return: normal command and an OK status again
    for k in range(5):
        _send(ros, pubs, path, ros.now_ns())
        ros.spin_for(0.02)
    assert ros.spin_until(lambda: outs[qos.SPEED_CMD].last.vector.z == 0.0, 3.0)
    assert ros.spin_until(lambda: diag.msgs[-1].status[0].message == "solving", 3.0)
    assert node.watchdog.recoveries >= 1


def test_delayed_inputs_give_safe_stops_only_never_a_drive_command(ros, setup):
    """/odom delayed 0.5 s (fault campaign: 0.1-1 s): every horizon is older than the watchdog window.
    The node used to step on each one (drive commands) while its watchdog sent safe stops: both on
    the bus at twice the rate. Now no step runs and the only commands are the watchdog's."""
    node, pubs, outs, path = setup
    for _ in range(25):
        _send(ros, pubs, path, ros.now_ns() - 500_000_000)
        ros.spin_for(0.02)
    assert ros.spin_until(lambda: node.stale_refused >= 3, 30.0)
    assert node.steps == 0 and len(outs[qos.MPC_STATUS]) == 0
    speeds = outs[qos.SPEED_CMD].msgs
    assert speeds and all((m.vector.x, m.vector.z) == (0.0, 1.0) for m in speeds)   # SafeStop only
    assert ros.spin_until(lambda: any(level_of(s) == ERROR and "stale input" in s.message
                                      for m in outs[qos.DIAGNOSTICS].msgs for s in m.status), 30.0)


def test_input_stamped_in_the_future_is_refused_and_cannot_hold_the_watchdog_fresh(ros, setup):
    node, pubs, outs, path = setup
    _send(ros, pubs, path, ros.now_ns())
    assert ros.spin_until(lambda: node.steps == 1, 10.0)
    _send(ros, pubs, path, ros.now_ns() + 3600 * 10**9)        # 1 h ahead
    assert ros.spin_until(lambda: node.drops.counts["reference_horizon stamp refused"] == 1, 5.0)
    assert node.steps == 1
    # nothing fresh after it: the watchdog goes stale (the future stamp did not feed it)
    assert ros.spin_until(lambda: len(outs[qos.SPEED_CMD]) and outs[qos.SPEED_CMD].last.vector.z == 1.0, 3.0)
    assert node.watchdog.is_stale


def test_flickering_inputs_after_a_stale_trip_give_no_drive_command_until_the_rearm_run(ros, collect):
    """drop_odom_10pct of the fault campaign: inputs returning for a period or two between stale
    spells made drive commands flicker through the safe stop. A burst of 2 horizons keeps the inputs
    fresh for about 10 + 1 checks, fewer than rearm_periods = 20: no drive command."""
    node, pubs, outs, path = _setup(ros, collect, watchdog_periods=10, rearm_periods=20)
    _send(ros, pubs, path, ros.now_ns())
    assert ros.spin_until(lambda: node.steps == 1, 10.0)
    assert ros.spin_until(lambda: node.rearm.active, 5.0)            # stale: tripped
    first = len(outs[qos.SPEED_CMD].msgs)
    for _ in range(3):
        for _ in range(2):
            _send(ros, pubs, path, ros.now_ns())
            ros.spin_for(0.02)
        assert ros.spin_until(lambda: node.rearm.fresh == 0 and node.rearm.active, 5.0)   # stale again
    flicker = outs[qos.SPEED_CMD].msgs[first:]
    assert flicker and all(m.vector.z == 1.0 for m in flicker) and node.steps == 1
    sent = 0
    while node.rearm.active and sent < 500:   # sustained input: re-arms after 20 fresh checks
        _send(ros, pubs, path, ros.now_ns())
        ros.spin_for(0.02)
        sent += 1
    assert not node.rearm.active and sent >= 5
    assert ros.spin_until(lambda: outs[qos.SPEED_CMD].last.vector.z == 0.0, 5.0)
