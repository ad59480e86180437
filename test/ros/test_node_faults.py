"""Fault injection in the node runtime: the fault parameters (config/nodes.yaml `/**`), the
publisher hook (qos.publisher), drops, delays, stamp offsets, and the CAN wrapper of a node."""
import pytest

pytest.importorskip("rclpy")

import rclpy  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from awoisv_ros.nodes import conversions as cv  # noqa: E402
from awoisv_ros.nodes import faults, intra_process, qos  # noqa: E402
from awoisv_ros.nodes.params import nodes_file  # noqa: E402
from msg_bridge import open_bus  # noqa: E402
from msg_bridge.faulty_bus import FaultyBus  # noqa: E402

DOMAIN_ID = 88


def _node(ros, name, cli_args=None, **params):
    return ros.add(rclpy.create_node(name, context=ros.context, cli_args=cli_args,
                                     parameter_overrides=[Parameter(k, value=v) for k, v in params.items()]))


def _odom(k: int):
    return cv.odometry_msg(cv.stamp_from_ns(k * 20_000_000), "odom", "base_link", k, 0, 0, 1, 0, 0)


def test_nodes_yaml_leaves_faults_off_and_the_publisher_unwrapped(ros):
    node = _node(ros, "plain", cli_args=["--ros-args", "--params-file", str(nodes_file())])
    pub = qos.publisher(node, qos.ODOM)
    assert not faults.node_spec(node).enabled
    assert not isinstance(pub, faults.FaultyPublisher)          # zero cost when off
    bus = open_bus("virtual", "faults_node_test")
    try:
        assert faults.wrap_bus(node, bus) is bus
    finally:
        bus.shutdown()


def test_wildcard_section_of_a_params_file_reaches_every_node(ros, tmp_path, collect):
    params = tmp_path / "faults.yaml"
    params.write_text("/**:\n  ros__parameters:\n    fault_drop_rate: 1.0\n    fault_topics: [/odom]\n")
    node = _node(ros, "dropper", cli_args=["--ros-args", "--params-file", str(params)])
    pub = qos.publisher(node, qos.ODOM)
    other = qos.publisher(node, qos.WHEEL_STATE)
    assert isinstance(pub, faults.FaultyPublisher) and not isinstance(other, faults.FaultyPublisher)
    sub = collect(ros.node("listener"), qos.ODOM)
    ros.wait_matched(pub)
    for k in range(20):
        pub.publish(_odom(k))
    ros.spin_for(0.3)
    assert len(sub) == 0 and pub.counts["dropped"] == 20


def test_bad_fault_parameter_is_refused_by_name(ros):
    node = _node(ros, "bad", fault_drop_rate=2.0)
    with pytest.raises(ValueError, match="fault_drop_rate"):
        qos.publisher(node, qos.ODOM)


def test_stamp_offset_on_the_first_messages_only(ros, collect):
    node = _node(ros, "future", fault_stamp_offset=3600.0, fault_stamp_offset_count=2)
    pub = qos.publisher(node, qos.ODOM)
    sub = collect(ros.node("listener"), qos.ODOM)
    ros.wait_matched(pub)
    sent = []
    for k in range(1, 6):
        msg = _odom(k)
        sent.append(cv.ns_from_stamp(msg.header.stamp))
        pub.publish(msg)
        assert cv.ns_from_stamp(msg.header.stamp) == sent[-1]      # the caller's message is untouched
        assert ros.spin_until(lambda: len(sub) == k)
    got = [cv.ns_from_stamp(m.header.stamp) for m in sub.msgs]
    assert [g - s for g, s in zip(got, sent)] == [3600 * 10**9] * 2 + [0] * 3


def test_delayed_in_process_messages_arrive_later_on_the_executor_as_copies(ros):
    try:
        topic = qos.Topic("/faults_test", "nav_msgs/msg/Odometry", "high_rate", "pub_node", "test")
        intra_process.configure(["pub_node", "sub_node"], [topic])
        node = _node(ros, "pub_node", fault_delay=0.05, fault_jitter=0.05)
        local = intra_process.LocalPublisher(node.create_publisher(topic.msg_class, topic.name, topic.qos),
                                             topic.name)
        pub = faults.wrap_publisher(node, local, topic.name)
        got = []
        intra_process.subscribe(topic.name, got.append)
        msgs = [_odom(k) for k in range(5)]
        for m in msgs:
            pub.publish(m)
        assert got == []                          # not handed over synchronously: delayed
        assert ros.spin_until(lambda: len(got) == 5)
        ros.spin_for(0.3)                         # the one-shot timers fire once: no duplicates
        assert len(got) == 5 and sorted(int(m.pose.pose.position.x) for m in got) == list(range(5))
        assert all(g is not m for g in got for m in msgs)    # copies: the publisher may refill its own
        assert pub.counts["delayed"] == 5
    finally:
        intra_process.configure([], [])


def test_delayed_dds_messages_arrive_in_full(ros, collect):
    node = _node(ros, "delayer", fault_delay=0.1, fault_jitter=0.1, fault_seed=3)
    pub = qos.publisher(node, qos.ODOM)
    sub = collect(ros.node("listener"), qos.ODOM, qos.recorder_qos(qos.TOPICS[qos.ODOM]))
    ros.wait_matched(pub)
    for k in range(10):
        pub.publish(_odom(k))
    assert ros.spin_until(lambda: len(sub) == 10)
    assert sorted(int(m.pose.pose.position.x) for m in sub.msgs) == list(range(10))
    pub.close()


def test_can_faults_wrap_the_nodes_bus(ros):
    node = _node(ros, "canfault", can_fault_loss_rate=0.5)
    bus = open_bus("virtual", "faults_node_test")
    try:
        wrapped = faults.wrap_bus(node, bus)
        assert isinstance(wrapped, FaultyBus) and wrapped.bus is bus
    finally:
        bus.shutdown()
