"""Fixtures of the ROS 2 tests: a private rclpy context on a test-specific domain, localhost-only
discovery, and a helper that spins until a condition holds (DDS matching can take seconds here)."""
from __future__ import annotations

import os
import time

import pytest

pytest.importorskip("rclpy")

import rclpy  # noqa: E402
import rclpy.clock  # noqa: E402
import rclpy.signals  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402


class RosHarness:
    """Nodes of one test on one executor; `spin_until(pred, timeout)` spins until pred() is true."""

    def __init__(self, context):
        self.context = context
        self.executor = SingleThreadedExecutor(context=context)
        self.nodes = []

    def add(self, node):
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def node(self, name: str):
        return self.add(rclpy.create_node(name, context=self.context))

    def spin_until(self, predicate, timeout: float = 10.0) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.02)
        return bool(predicate())

    @staticmethod
    def now_ns() -> int:
        """ROS (system) time now in ns: stamps of test messages are fresh data for the watchdogs."""
        return rclpy.clock.Clock().now().nanoseconds

    def spin_for(self, seconds: float) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.01)

    def wait_matched(self, publisher, count: int = 1, timeout: float = 10.0) -> None:
        assert self.spin_until(lambda: publisher.get_subscription_count() >= count, timeout), \
            f"{publisher.topic_name}: no subscriber matched within {timeout} s"

    def close(self) -> None:
        for node in reversed(self.nodes):
            close = getattr(node, "close", None)
            if close is not None:
                close()
            self.executor.remove_node(node)
            node.destroy_node()
        self.executor.shutdown()


@pytest.fixture
def ros(request):
    """A RosHarness on ROS_DOMAIN_ID = the module's DOMAIN_ID (default 70), localhost only."""
    domain = getattr(request.module, "DOMAIN_ID", 70)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.pop("ROS_LOCALHOST_ONLY", None)
    context = rclpy.Context()
    rclpy.init(args=[], context=context, domain_id=domain,
               signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    harness = RosHarness(context)
    try:
        yield harness
    finally:
        harness.close()
        rclpy.try_shutdown(context=context)


class Collector:
    """Messages received on a table topic (awoisv_ros.nodes.qos), in arrival order."""

    def __init__(self, node, topic: str, qos_profile=None):
        from awoisv_ros.nodes import qos
        t = qos.TOPICS[topic]
        self.msgs = []
        self.sub = node.create_subscription(t.msg_class, topic, self.msgs.append, qos_profile or qos.recorder_qos(t))

    def __len__(self) -> int:
        return len(self.msgs)

    @property
    def last(self):
        return self.msgs[-1]


def diag_statuses(collector, prefix: str):
    """DiagnosticStatus entries whose name starts with prefix, in arrival order."""
    return [st for msg in collector.msgs for st in msg.status if st.name.startswith(prefix)]


@pytest.fixture
def collect():
    return Collector


@pytest.fixture
def diags():
    return diag_statuses
