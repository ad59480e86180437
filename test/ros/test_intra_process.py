"""Intra-process hand-over of composed nodes: wheel_angles + can_bridge in one process get each
command once, without DDS between them, while other processes still see every message on DDS."""
import gc
import os

import pytest

pytest.importorskip("rclpy")

from rclpy.parameter import Parameter  # noqa: E402

from awoisv_ros.nodes import conversions as cv  # noqa: E402
from awoisv_ros.nodes import intra_process, qos  # noqa: E402
from awoisv_ros.nodes.can_bridge import CanBridgeNode  # noqa: E402
from awoisv_ros.nodes.wheel_angles import WheelAnglesNode  # noqa: E402

DOMAIN_ID = 79


def commanded(bridge) -> int:
    """CAN cycles sent for wheel commands (not the watchdog's safe-stop cycles between them)."""
    return bridge.cycles - bridge.safe_cycles


@pytest.fixture
def composed():
    local = intra_process.configure(["wheel_angles", "can_bridge"], qos.TOPICS.values())
    yield local
    intra_process.configure([], qos.TOPICS.values())


def test_only_topics_published_in_the_process_are_handed_over(composed):
    assert composed == {qos.WHEEL_CMD}           # steer_cmd comes from mpc_solver, outside
    tracker = intra_process.configure(["path_preprocessor", "mpc_solver", "wheel_angles", "can_bridge"],
                                      qos.TOPICS.values())
    assert {qos.REFERENCE_HORIZON, qos.STEER_CMD, qos.SPEED_CMD, qos.WHEEL_CMD} <= tracker
    assert qos.ODOM not in tracker and qos.DIAGNOSTICS not in tracker
    with_plant = intra_process.configure(["plant_simulator", "path_preprocessor"], qos.TOPICS.values())
    assert qos.ODOM not in with_plant            # published from the plant's own thread
    assert intra_process.configure(["mpc_solver"], qos.TOPICS.values()) == frozenset()


def test_composed_bridge_gets_each_wheel_command_once_and_dds_still_carries_it(ros, collect, composed, request):
    channel = f"test_intra_{os.getpid()}_{request.node.name}"
    wheels = ros.add(WheelAnglesNode(context=ros.context))
    # a 1 s watchdog window: between the test's commands (and on a loaded machine) the bridge must
    # not go into its stale safe stop, in which it would not send a late command
    bridge = ros.add(CanBridgeNode(context=ros.context, parameter_overrides=[
        Parameter("can_interface", value="virtual"), Parameter("can_channel", value=channel),
        Parameter("watchdog_periods", value=50)]))
    assert isinstance(wheels.pub, intra_process.LocalPublisher)
    test = ros.node("intra_test")
    steer, speed = qos.publisher(test, qos.STEER_CMD), qos.publisher(test, qos.SPEED_CMD)
    outside = collect(test, qos.WHEEL_CMD)
    ros.wait_matched(steer)
    ros.wait_matched(speed)
    ros.wait_matched(wheels.pub, 2)              # the DDS collector + the in-process bridge
    for k in range(5):
        stamp = cv.stamp_from_ns(ros.now_ns())   # fresh: the bridge sends no cycle for a stale command
        speed.publish(cv.vector3_msg(stamp, 2.0, 1.0, 0.0))
        ros.spin_for(0.02)
        n = commanded(bridge)
        steer.publish(cv.vector3_msg(stamp, 0.01 * k, 0.0))
        assert ros.spin_until(lambda: commanded(bridge) > n, 5.0)
        ros.spin_for(0.05)
        assert commanded(bridge) == n + 1            # exactly one commanded CAN cycle per command
    assert ros.spin_until(lambda: len(outside) >= 5, 5.0)
    assert len(outside) == 5


def test_dds_side_is_held_back_until_the_outermost_batch_ends(composed):
    class FakePublisher:
        def __init__(self):
            self.sent = []

        def publish(self, msg):
            self.sent.append(msg)

    dds = FakePublisher()
    pub = intra_process.LocalPublisher(dds, qos.WHEEL_CMD)
    seen = []
    sub = intra_process.subscribe(qos.WHEEL_CMD, lambda m: seen.append((m, len(dds.sent))))
    try:
        with intra_process.batch():
            with intra_process.batch():
                pub.publish("a")
            pub.publish("b")
            assert dds.sent == []                        # held back, local delivery done
            assert seen == [("a", 0), ("b", 0)]
        assert dds.sent == ["a", "b"]                    # in publication order
        pub.publish("c")                                 # outside a batch: at once
        assert dds.sent == ["a", "b", "c"] and seen[-1] == ("c", 2)
    finally:
        sub.destroy()


def test_automatic_garbage_collection_waits_for_the_outermost_batch():
    assert gc.isenabled()
    with intra_process.batch():
        with intra_process.batch():
            assert not gc.isenabled()
        assert not gc.isenabled()
    assert gc.isenabled()
    gc.disable()   # a process that runs without automatic collection keeps it off
    try:
        with intra_process.batch():
            pass
        assert not gc.isenabled()
    finally:
        gc.enable()
