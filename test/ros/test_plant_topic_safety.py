"""plant_simulator with command_source 'topic' (issue 11 item 7): commands out of range are
rejected with an ERROR diagnostic and the ECU safe state; in real time fresh commands drive."""
import numpy as np
import pytest

pytest.importorskip("rclpy")

from rclpy.parameter import Parameter  # noqa: E402

from awoisv_ros.nodes import conversions as cv  # noqa: E402
from awoisv_ros.nodes import qos  # noqa: E402
from awoisv_ros.nodes.diagnostics import ERROR, level_of  # noqa: E402
from awoisv_ros.nodes.plant_simulator import PlantSimulatorNode  # noqa: E402

DOMAIN_ID = 91
NAMES = cv.wheel_joint_names(4)


def _plant(ros, collect, time_mode):
    node = ros.add(PlantSimulatorNode(context=ros.context, parameter_overrides=[
        Parameter("command_source", value="topic"), Parameter("time_mode", value=time_mode),
        Parameter("startup_timeout", value=0.0), Parameter("settle_time", value=0.0),
        Parameter("lockstep_timeout", value=0.25), Parameter("scenario", value="case1"),
        Parameter("diagnostics_period", value=0.1)]))
    test = ros.node("plant_topic_safety")
    pubs = {n: qos.publisher(test, n) for n in (qos.WHEEL_CMD, qos.SPEED_CMD)}
    odom, diag = collect(test, qos.ODOM), collect(test, qos.DIAGNOSTICS)
    for p in pubs.values():
        ros.wait_matched(p)
    assert ros.spin_until(lambda: len(odom) >= 1, 10.0)
    return node, pubs, odom, diag


def _cycle(ros, pubs, odom, speed, angles=0.0):
    n = len(odom)
    stamp = odom.last.header.stamp
    pubs[qos.SPEED_CMD].publish(cv.vector3_msg(stamp, speed, 1.0, 0.0))
    pubs[qos.WHEEL_CMD].publish(cv.joint_state_msg(stamp, NAMES, np.full(8, angles), np.zeros(8)))
    assert ros.spin_until(lambda: len(odom) > n, 5.0)


def test_speed_set_point_out_of_range_is_rejected_and_the_plant_stops_safely(ros, collect, diags):
    node, pubs, odom, diag = _plant(ros, collect, "sim")
    for _ in range(5):
        _cycle(ros, pubs, odom, 4.0)
    assert node.stats()["ecu_state"] == "OK"
    v_before = node.plant.state.vx
    for _ in range(50):                      # 1e4 m/s: used to latch and make the plant diverge
        _cycle(ros, pubs, odom, 1e4)
    assert node.link.rejected >= 50 and "outside [-20, 20] m/s" in node.link.rejection
    assert node.stats()["ecu_state"] == "SAFE_STOP" and not node.failure
    assert np.isfinite(node.plant.state.vx) and node.plant.state.vx < v_before
    assert ros.spin_until(lambda: any(level_of(s) == ERROR and "command rejected" in s.message
                                      for s in diags(diag, "plant_simulator")), 5.0)
    for _ in range(3):                       # a valid command clears it
        _cycle(ros, pubs, odom, 4.0)
    assert node.link.rejection == "" and node.stats()["ecu_state"] == "OK"


def test_wheel_angle_beyond_the_steering_range_is_rejected(ros, collect):
    node, pubs, odom, diag = _plant(ros, collect, "sim")
    _cycle(ros, pubs, odom, 2.0, angles=3.0)
    assert "beyond steer_max" in node.link.rejection and node.stats()["ecu_state"] == "SAFE_STOP"


def test_real_time_topic_commands_drive_the_plant(ros, collect):
    """In real time the link's clock stayed 0: no command was ever fresh, the plant never drove."""
    node, pubs, odom, diag = _plant(ros, collect, "realtime")
    v0 = node.plant.state.vx
    for _ in range(40):
        pubs[qos.SPEED_CMD].publish(cv.vector3_msg(odom.last.header.stamp, v0 + 2.0, 1.0, 0.0))
        pubs[qos.WHEEL_CMD].publish(cv.joint_state_msg(odom.last.header.stamp, NAMES, np.zeros(8), np.zeros(8)))
        ros.spin_for(0.02)
    assert node.link.rejected == 0
    assert node.plant.state.vx > v0 + 0.1     # the set-point v0 + 2 m/s was followed
