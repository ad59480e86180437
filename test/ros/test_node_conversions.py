"""Message layouts of the ROS layer: round trips and rejection of malformed messages."""
import math

import numpy as np
import pytest

pytest.importorskip("rclpy")

from awoisv_ros.frenet import load_scenario  # noqa: E402
from awoisv_ros.nodes import conversions as cv  # noqa: E402


def test_stamp_round_trip_is_exact_in_ns():
    for t_ns in (0, 20_000_000, 123_456_789_012, 10**18 + 7):
        assert cv.ns_from_stamp(cv.stamp_from_ns(t_ns)) == t_ns


@pytest.mark.parametrize("yaw", [0.0, 0.3, -2.9, math.pi - 1e-9, -math.pi / 2])
def test_yaw_quaternion_round_trip(yaw):
    assert cv.quaternion_yaw(cv.yaw_quaternion(yaw)) == pytest.approx(yaw, abs=1e-12)


def test_command_messages_refilled_in_place_match_new_ones():
    vec = cv.vector3_msg(cv.stamp_from_ns(1), 1.0, 2.0, 1.0)
    kept_stamp = vec.header.stamp
    refilled = cv.vector3_msg(cv.stamp_from_ns(2), 0.5, 0.25, 0.0, reuse=vec)
    assert refilled is vec and refilled == cv.vector3_msg(cv.stamp_from_ns(2), 0.5, 0.25, 0.0)
    assert cv.ns_from_stamp(kept_stamp) == 1   # a stamp kept by a subscriber is replaced, not written


def test_wheel_command_refilled_in_place_matches_a_new_one():
    from rclpy.serialization import serialize_message
    names = cv.wheel_joint_names(4)
    first = cv.joint_state_msg(cv.stamp_from_ns(1), names, np.linspace(-0.3, 0.3, 8), np.ones(8))
    kept = first.position
    for position, velocity in ((np.arange(8) * 0.01, np.zeros(8)), ([0.1] * 8, None)):
        refilled = cv.joint_state_msg(cv.stamp_from_ns(2), names, position, velocity, reuse=first)
        new = cv.joint_state_msg(cv.stamp_from_ns(2), names, position, velocity)
        assert refilled is first and refilled == new
        assert serialize_message(refilled) == serialize_message(new)
    assert list(kept) == np.linspace(-0.3, 0.3, 8).tolist()   # a kept field is replaced, not written
    assert cv.joint_state_msg(cv.stamp_from_ns(3), tuple(names), np.zeros(8), reuse=first) is first
    other = cv.joint_state_msg(cv.stamp_from_ns(3), names[:2], [0.0, 0.0], reuse=first)
    assert other is not first and other.name == names[:2]   # other joints: a new message
    for bad in (0.5, np.zeros((2, 4))):
        with pytest.raises(TypeError, match="1-D"):
            cv.joint_state_msg(cv.stamp_from_ns(3), names, bad)


def test_odometry_rejects_inf_twist_and_unnormalised_quaternion():
    msg = cv.odometry_msg(cv.stamp_from_ns(0), "odom", "base_link", 0, 0, 0, float("inf"), 0, 0)
    with pytest.raises(cv.MalformedMessage, match="twist"):
        cv.pose_from_odometry(msg)
    msg = cv.odometry_msg(cv.stamp_from_ns(0), "odom", "base_link", 0, 0, 0, 1, 0, 0)
    msg.pose.pose.orientation.w = 2.0
    with pytest.raises(cv.MalformedMessage, match="quaternion"):
        cv.pose_from_odometry(msg)


STATE = (150.0, -0.3, 0.25, -0.2, 0.05, 5.0)   # s, d, e_psi, beta, r, v


def test_horizon_round_trip_keeps_every_stage_and_the_measured_state():
    path = load_scenario("case3").path
    h = path.horizon(150.0, 5.0, 0.25, 20)
    v_cmd = np.linspace(5.0, 6.0, 21)
    msg = cv.horizon_msg(cv.stamp_from_ns(0), "odom", h, v_cmd, STATE)
    data = cv.horizon_from_msg(msg)
    for name in ("s", "kappa", "e_psi_ref", "v_ref", "psi_path"):
        np.testing.assert_array_equal(getattr(data, name), getattr(h, name))
    np.testing.assert_array_equal(data.v_cmd, v_cmd)
    assert data.dt == pytest.approx(0.25, abs=1e-9)
    assert data.state == STATE   # exact: float64 all the way
    assert all(len(p.effort) == 0 for p in msg.points[1:])


def test_horizon_message_refilled_in_place_matches_a_new_one():
    path = load_scenario("case3").path
    first = cv.horizon_msg(cv.stamp_from_ns(1), "odom", path.horizon(10.0, 5.0, 0.25, 20), 5.0, STATE)
    kept_stamp = first.header.stamp
    h = path.horizon(150.0, 4.0, 0.25, 20)
    state = (150.0, 0.1, -0.05, 0.02, 0.01, 4.0)
    fresh = cv.horizon_msg(cv.stamp_from_ns(2), "odom", h, 4.5, state)
    refilled = cv.horizon_msg(cv.stamp_from_ns(2), "odom", h, 4.5, state, reuse=first)
    assert refilled is first
    assert refilled == fresh   # rosidl messages compare field by field
    assert cv.ns_from_stamp(kept_stamp) == 1   # a stamp kept by a subscriber is replaced, not written
    # another stage count or spacing: a new message, the old one untouched
    other = cv.horizon_msg(cv.stamp_from_ns(3), "odom", path.horizon(150.0, 4.0, 0.2, 20), 4.5, state, reuse=first)
    assert other is not first and other.points[1].time_from_start.nanosec == 200_000_000
    shorter = cv.horizon_msg(cv.stamp_from_ns(3), "odom", path.horizon(150.0, 4.0, 0.25, 10), 4.5, state, reuse=first)
    assert shorter is not first and len(shorter.points) == 11
    assert first == fresh


def _renamed(m):
    m.joint_names = ["kappa", "s", "e_psi_ref", "v_ref", "v_cmd", "psi_path"]


def _nan_position(m):
    m.points[3].positions[1] = float("nan")


def _short_point(m):
    m.points[4].positions = m.points[4].positions[:5]


def _uneven(m):
    m.points[2].time_from_start.nanosec += 1000


def _short_state(m):
    m.points[0].effort = m.points[0].effort[:5]


def _inf_state(m):
    m.points[0].effort[1] = float("inf")


@pytest.mark.parametrize("corrupt, message", [
    (_renamed, "joint_names"), (_nan_position, "NaN"), (_short_point, "6 values per point"),
    (_uneven, "equally spaced"), (_short_state, "Frenet state"), (_inf_state, "not finite")])
def test_horizon_rejects_wrong_layout_nan_uneven_stages_and_a_missing_state(corrupt, message):
    h = load_scenario("case3").path.horizon(10.0, 2.0, 0.25, 5)
    msg = cv.horizon_msg(cv.stamp_from_ns(0), "odom", h, 1.0, STATE)
    corrupt(msg)
    with pytest.raises(cv.MalformedMessage, match=message):
        cv.horizon_from_msg(msg)


def test_commands_are_validated():
    assert cv.steer_from_msg(cv.vector3_msg(cv.stamp_from_ns(0), 0.1, -0.2)) == (0.1, -0.2)
    with pytest.raises(cv.MalformedMessage):
        cv.steer_from_msg(cv.vector3_msg(cv.stamp_from_ns(0), math.pi / 2, 0.0))
    sp = cv.speed_from_msg(cv.vector3_msg(cv.stamp_from_ns(0), 3.0, 1.0, 1.0))
    assert (sp.speed, sp.accel_limit, sp.safe_stop) == (3.0, 1.0, True)
    for bad in ((3.0, 0.0, 0.0), (3.0, 1.0, 0.5), (float("nan"), 1.0, 0.0)):
        with pytest.raises(cv.MalformedMessage):
            cv.speed_from_msg(cv.vector3_msg(cv.stamp_from_ns(0), *bad))


def test_joint_positions_by_name_in_any_order():
    names = cv.wheel_joint_names(4)
    assert names[:3] == ["axle1_left_steer", "axle1_right_steer", "axle2_left_steer"]
    angles = np.arange(8) * 0.1
    msg = cv.joint_state_msg(cv.stamp_from_ns(0), names[::-1], angles[::-1], angles[::-1] * 2)
    pos, vel = cv.joint_positions(msg, names)
    np.testing.assert_allclose(pos, angles)
    np.testing.assert_allclose(vel, angles * 2)
    with pytest.raises(cv.MalformedMessage, match="missing"):
        cv.joint_positions(msg, names + ["axle5_left_steer"])
    msg.position = [float("nan")] * 8
    with pytest.raises(cv.MalformedMessage, match="NaN"):
        cv.joint_positions(msg, names)
