"""wheel_angles node (rclpy, one process): geometry, range, rate limit, standstill hold, bad input."""
import math

import numpy as np
import pytest

pytest.importorskip("rclpy")

from rclpy.parameter import Parameter  # noqa: E402

from awoisv_ros import kinematics  # noqa: E402
from awoisv_ros.nodes import conversions as cv  # noqa: E402
from awoisv_ros.nodes import qos  # noqa: E402
from awoisv_ros.nodes.wheel_angles import WheelAnglesNode  # noqa: E402
from awoisv_ros.vehicle import VehicleParams  # noqa: E402

DOMAIN_ID = 71


def _setup(ros, collect, **params):
    node = ros.add(WheelAnglesNode(context=ros.context, parameter_overrides=[
        Parameter(k, value=v) for k, v in params.items()]))
    test = ros.node("wheel_test")
    pubs = {name: qos.publisher(test, name) for name in (qos.STEER_CMD, qos.SPEED_CMD, qos.ODOM)}
    out = collect(test, qos.WHEEL_CMD)
    diag = collect(test, qos.DIAGNOSTICS)
    for p in pubs.values():
        ros.wait_matched(p)
    ros.wait_matched(node.pub)
    return node, pubs, out, diag


def _motion(ros, pubs, speed: float, node):
    """Publish a measured speed and a set-point and wait until the node has both (a ready
    signal, not a fixed sleep: delivery takes longer on a loaded machine)."""
    stamp = cv.stamp_from_ns(0)
    pubs[qos.SPEED_CMD].publish(cv.vector3_msg(stamp, speed, 1.0, 0.0))
    pubs[qos.ODOM].publish(cv.odometry_msg(stamp, "odom", "base_link", 0, 0, 0, speed, 0, 0))
    assert ros.spin_until(lambda: node.set_point is not None and node.set_point.speed == speed
                          and abs(node.speed - speed) < 1e-9, 10.0), "speed and odometry not received"


def _steer(ros, pubs, out, theta, beta, t_ns):
    n = len(out)
    pubs[qos.STEER_CMD].publish(cv.vector3_msg(cv.stamp_from_ns(t_ns), theta, beta))
    assert ros.spin_until(lambda: len(out) > n, 5.0), "no wheel_cmd"
    msg = out.last
    assert cv.ns_from_stamp(msg.header.stamp) == t_ns   # the command keeps its source stamp
    return cv.joint_positions(msg, cv.wheel_joint_names(4))


def test_angles_follow_the_icr_geometry_then_the_rate_limit(ros, collect):
    node, pubs, out, _ = _setup(ros, collect)
    NS = ros.now_ns()
    _motion(ros, pubs, 3.0, node)
    pos = VehicleParams.default().wheel_positions
    angles, _ = _steer(ros, pubs, out, 0.05, 0.1, NS)
    np.testing.assert_allclose(angles, kinematics.wheel_angles(0.05, 0.1, pos), atol=1e-12)
    # a 0.5 rad jump in beta_R 20 ms later: every wheel moves at most 90 deg/s * 20 ms toward the target
    angles2, rates = _steer(ros, pubs, out, 0.05, 0.6, NS + 20_000_000)
    step = math.radians(90.0) * 0.02
    target = kinematics.wheel_angles(0.05, 0.6, pos)
    assert np.max(np.abs(angles2 - angles)) == pytest.approx(step, rel=1e-9)
    assert np.all(np.sign(angles2 - angles) == np.sign(target - angles))
    np.testing.assert_allclose(rates, (angles2 - angles) / 0.02, rtol=1e-9)
    assert node.shaper.rate_limited >= 1


def test_angles_are_clipped_to_the_range(ros, collect):
    node, pubs, out, _ = _setup(ros, collect, angle_limit=0.3, steer_rate_max=100.0)
    NS = ros.now_ns()
    _motion(ros, pubs, 3.0, node)
    angles, _ = _steer(ros, pubs, out, 0.0, 0.5, NS)        # crabbing at 0.5 rad: every wheel at 0.5
    np.testing.assert_allclose(angles, 0.3, atol=1e-12)
    assert node.shaper.clipped == 1


def test_standstill_holds_the_wheels_until_motion_is_demanded(ros, collect):
    node, pubs, out, _ = _setup(ros, collect, steer_rate_max=100.0)
    NS = ros.now_ns()
    _motion(ros, pubs, 2.0, node)
    first, _ = _steer(ros, pubs, out, 0.02, 0.1, NS)
    _motion(ros, pubs, 0.0, node)                                   # stopped, set-point 0
    held, _ = _steer(ros, pubs, out, -0.05, -0.3, NS + 200_000_000)
    np.testing.assert_array_equal(held, first)
    assert node.shaper.held == 1
    _motion(ros, pubs, 0.0, node)
    pubs[qos.SPEED_CMD].publish(cv.vector3_msg(cv.stamp_from_ns(0), 0.3, 1.0, 0.0))  # creep demanded
    assert ros.spin_until(lambda: node.set_point.speed == 0.3, 10.0)
    moved, _ = _steer(ros, pubs, out, -0.05, -0.3, NS + 400_000_000)
    np.testing.assert_allclose(moved, kinematics.wheel_angles(-0.05, -0.3, VehicleParams.default().wheel_positions))


def test_nan_command_is_dropped_and_counted_then_steer_cmd_goes_stale(ros, collect, diags):
    node, pubs, out, diag = _setup(ros, collect)
    NS = ros.now_ns()
    _motion(ros, pubs, 3.0, node)
    _steer(ros, pubs, out, 0.0, 0.0, NS)
    n = len(out)
    pubs[qos.STEER_CMD].publish(cv.vector3_msg(cv.stamp_from_ns(NS + 20_000_000), float("nan"), 0.0))
    def reported_drops():
        return [kv.value for s in diags(diag, "wheel_angles") for kv in s.values if kv.key == "dropped"]
    assert ros.spin_until(lambda: "1" in reported_drops(), 3.0)   # counted on /diagnostics
    assert len(out) == n and node.drops.counts["malformed steer_cmd"] == 1
    # no steer_cmd for > 3 periods: ERROR diagnostic
    assert ros.spin_until(lambda: any(s.level == b"\x02" and "stale" in s.message
                                      for s in diags(diag, "wheel_angles")), 3.0)
