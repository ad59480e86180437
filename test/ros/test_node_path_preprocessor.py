"""path_preprocessor node (rclpy, one process): latched path, one horizon with the Frenet state per odometry,
bad odometry dropped, 'finished' report, path from a nav_msgs/Path topic; stamps bounded against
the node clock, bounded and frame-checked topic paths (issue 11 items 1 and 14)."""
import math

import numpy as np
import pytest

pytest.importorskip("rclpy")

from geometry_msgs.msg import PoseStamped  # noqa: E402
from nav_msgs.msg import Path  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from awoisv_ros.frenet import load_scenario  # noqa: E402
from awoisv_ros.nodes import conversions as cv  # noqa: E402
from awoisv_ros.nodes import qos  # noqa: E402
from awoisv_ros.nodes.path_preprocessor import PathPreprocessorNode  # noqa: E402

DOMAIN_ID = 73
NS = 1_000_000_000
# the tests of the per-sample logic use small stamps (s since 1970): a stamp window that takes them
ANY_STAMP = {"max_stamp_future": 1e10, "max_stamp_age": 1e10}


def _setup(ros, collect, **params):
    params = {**ANY_STAMP, **params}
    node = ros.add(PathPreprocessorNode(context=ros.context, parameter_overrides=[
        Parameter(k, value=v) for k, v in params.items()]))
    test = ros.node("pp_test")
    odom = qos.publisher(test, qos.ODOM)
    outs = {n: collect(test, n) for n in (qos.REFERENCE_HORIZON, qos.DIAGNOSTICS)}
    ros.wait_matched(odom)
    ros.wait_matched(node.horizon_pub)
    return node, test, odom, outs


def _odom(pub, t_ns, x, y, psi, vx=3.0, vy=0.0, r=0.0, frame="odom", ros=None):
    """Publish one odometry sample; with `ros`, spin so that it is taken before the next (depth 1)."""
    pub.publish(cv.odometry_msg(cv.stamp_from_ns(t_ns), frame, "base_link", x, y, psi, vx, vy, r))
    if ros is not None:
        ros.spin_for(0.1)


def test_latched_path_reaches_a_late_subscriber(ros, collect):
    node, test, _, _ = _setup(ros, collect)
    late = collect(ros.node("late_joiner"), qos.REFERENCE_PATH, qos.LATCHED)
    assert ros.spin_until(lambda: len(late) == 1, 10.0)
    path = load_scenario("case3").path
    poses = late.last.poses
    assert len(poses) == math.ceil(path.length / 0.5) + 1
    assert (poses[0].pose.position.x, poses[0].pose.position.y) == pytest.approx(tuple(path.position(0.0)))
    assert cv.quaternion_yaw(poses[-1].pose.orientation) == pytest.approx(
        math.remainder(path.heading(path.length), 2 * math.pi), abs=1e-9)


def test_one_horizon_with_the_frenet_state_per_odometry_with_its_stamp(ros, collect):
    node, test, odom, outs = _setup(ros, collect)
    path = load_scenario("case3").path
    (x, y), psi = path.cartesian(30.0, 0.4), path.heading(30.0) + 0.1
    _odom(odom, 5 * NS, x, y, psi, vx=3.0, vy=0.3, r=0.02)
    assert ros.spin_until(lambda: len(outs[qos.REFERENCE_HORIZON]) == 1)
    msg = outs[qos.REFERENCE_HORIZON].last
    assert cv.ns_from_stamp(msg.header.stamp) == 5 * NS
    data = cv.horizon_from_msg(msg)
    s, d, e_psi, beta, r, v = data.state
    assert (s, d, e_psi, r) == pytest.approx((30.0, 0.4, 0.1, 0.02), abs=1e-6)
    assert (v, beta) == pytest.approx((math.hypot(3.0, 0.3), math.atan(0.1)), abs=1e-12)
    ref = path.horizon(s, v, 0.25, 20)
    np.testing.assert_allclose(data.kappa, ref.kappa, atol=1e-12)
    np.testing.assert_allclose(data.e_psi_ref, ref.e_psi_ref, atol=1e-12)
    np.testing.assert_allclose(data.v_cmd, path.speed_profile.command(ref.s), atol=1e-12)


def test_bad_odometry_is_dropped_and_counted(ros, collect, diags):
    node, test, odom, outs = _setup(ros, collect)
    NS = ros.now_ns() // 2
    _odom(odom, 2 * NS, 0.0, float("nan"), 0.0, ros=ros)       # NaN
    _odom(odom, 2 * NS, 0.0, 0.0, 0.0, frame="map", ros=ros)   # wrong frame
    _odom(odom, 2 * NS, 1.0, 0.0, 0.0, ros=ros)                # good
    _odom(odom, 1 * NS, 1.0, 0.0, 0.0, ros=ros)                # older than the previous one
    assert ros.spin_until(lambda: node.drops.total == 3, 5.0)
    ros.spin_for(0.1)
    assert len(outs[qos.REFERENCE_HORIZON]) == 1
    assert ros.spin_until(lambda: any(kv.key == "dropped" and kv.value == "3"
                                      for s in diags(outs[qos.DIAGNOSTICS], "path_preprocessor") for kv in s.values))


def test_reports_finished_after_the_duration(ros, collect, diags):
    node, test, odom, outs = _setup(ros, collect, duration=0.1)
    _odom(odom, 0, 0.0, 0.0, 0.0, vx=0.0, ros=ros)
    _odom(odom, 50_000_000, 0.0, 0.0, 0.0, vx=0.0, ros=ros)
    ros.spin_for(0.2)
    assert not node.finished
    _odom(odom, 100_000_000, 0.01, 0.0, 0.0, vx=0.1)
    assert ros.spin_until(lambda: any(s.message == "finished"
                                      for s in diags(outs[qos.DIAGNOSTICS], "path_preprocessor")))


def test_path_from_the_topic(ros, collect):
    node, test, odom, outs = _setup(ros, collect, path_source="topic", topic_path_speed=1.5)
    path_pub = qos.publisher(test, qos.PATH_INPUT)
    ros.wait_matched(path_pub)
    msg = Path()
    msg.header.frame_id = "odom"
    for x in np.linspace(0.0, 20.0, 21):
        pose = PoseStamped()
        pose.pose.position.x, pose.pose.position.y = float(x), 2.0
        msg.poses.append(pose)
    _odom(odom, NS, 5.0, 2.5, 0.0)                             # before any path: dropped
    assert ros.spin_until(lambda: node.drops.counts["no path yet"] == 1)
    path_pub.publish(msg)
    assert ros.spin_until(lambda: node.path is not None)
    _odom(odom, 2 * NS, 5.0, 2.5, 0.0)
    assert ros.spin_until(lambda: len(outs[qos.REFERENCE_HORIZON]) == 1)
    data = cv.horizon_from_msg(outs[qos.REFERENCE_HORIZON].last)
    assert data.state[:3] == pytest.approx((5.0, 0.5, 0.0), abs=1e-6)
    assert data.v_cmd[0] == pytest.approx(1.5)


def test_odometry_stamped_an_hour_ahead_is_refused_and_does_not_block_the_samples_after_it(ros, collect, diags):
    """The fault campaign's case: one /odom stamped 1 h in the future used to be taken, every later
    sample was dropped as not newer, and its t finished the scenario at once."""
    node, test, odom, outs = _setup(ros, collect, max_stamp_future=0.5, max_stamp_age=2.0)
    t0 = ros.now_ns()
    _odom(odom, t0, 1.0, 0.0, 0.0, ros=ros)
    _odom(odom, t0 + 3600 * NS, 1.1, 0.0, 0.0, ros=ros)         # 1 h ahead: refused
    _odom(odom, t0 - 10 * NS, 1.1, 0.0, 0.0, ros=ros)           # 10 s old: refused
    assert ros.spin_until(lambda: node.drops.counts["odometry stamp refused"] == 2, 5.0)
    for k in range(1, 4):                                       # sane samples go on being taken
        _odom(odom, ros.now_ns(), 1.0 + 0.1 * k, 0.0, 0.0, ros=ros)
    assert ros.spin_until(lambda: len(outs[qos.REFERENCE_HORIZON]) == 4, 5.0)
    stamps = [cv.ns_from_stamp(m.header.stamp) for m in outs[qos.REFERENCE_HORIZON].msgs]
    assert stamps[0] == t0 and all(t < t0 + 3600 * NS for t in stamps)
    assert not node.finished and node.watchdog.age("odom", node._now()) >= 0.0
    assert ros.spin_until(lambda: any("odometry stamp refused" in s.message
                                      for s in diags(outs[qos.DIAGNOSTICS], "path_preprocessor")), 5.0)


def test_odometry_is_taken_again_after_the_clock_jumped_back(ros, collect):
    node, test, odom, outs = _setup(ros, collect, max_stamp_future=0.5, max_stamp_age=2.0)
    node.last_stamp_ns = ros.now_ns() + 60 * NS    # left by a clock that has since jumped back 60 s
    _odom(odom, ros.now_ns(), 1.0, 0.0, 0.0, ros=ros)
    assert ros.spin_until(lambda: len(outs[qos.REFERENCE_HORIZON]) == 1, 5.0)


def _path_msg(n: int, frame: str = "odom") -> Path:
    msg = Path()
    msg.header.frame_id = frame
    for x in np.linspace(0.0, 20.0, n):
        pose = PoseStamped()
        pose.pose.position.x, pose.pose.position.y = float(x), 2.0
        msg.poses.append(pose)
    return msg


def test_topic_path_in_another_frame_or_too_long_is_refused_with_a_diagnostic(ros, collect, diags):
    node, test, odom, outs = _setup(ros, collect, path_source="topic", max_path_poses=100)
    path_pub = qos.publisher(test, qos.PATH_INPUT)
    ros.wait_matched(path_pub)
    path_pub.publish(_path_msg(21, frame="map"))
    assert ros.spin_until(lambda: node.drops.counts["bad path"] == 1, 5.0)
    path_pub.publish(_path_msg(101))
    assert ros.spin_until(lambda: node.drops.counts["bad path"] == 2, 5.0)
    assert node.path is None
    assert ros.spin_until(lambda: any("bad path" in s.message for s in diags(outs[qos.DIAGNOSTICS],
                                                                               "path_preprocessor")), 5.0)
    path_pub.publish(_path_msg(100))
    assert ros.spin_until(lambda: node.path is not None, 5.0)
