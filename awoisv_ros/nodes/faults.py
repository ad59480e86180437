"""Fault injection in the node runtime: the fault parameters of every node and the publisher hook.

`node_spec(node)` declares the fault parameters (FAULT_PARAMS, config/nodes.yaml section `/**`)
once per node and returns its FaultSpec. `wrap_publisher(node, publisher, topic)` is the one hook
point (qos.publisher calls it): it returns `publisher` itself when no topic fault covers `topic`
(zero cost when off), else a FaultyPublisher. Delayed messages are copied (publishers may refill
their message objects) and sent from a steady-clock one-shot timer of the node for in-process
hand-over publishers (their callbacks must run on the executor thread), else from a delivery
thread (rclpy publish is thread-safe; the plant publishes from its own thread).
"""
from __future__ import annotations

import copy
import heapq
import threading
import time

from rclpy.clock import Clock, ClockType

from ..faults import FAULT_FIELDS, FaultInjector, FaultSpec
from . import intra_process
from .params import Param, declare

FAULT_PARAMS = tuple(Param(f.name, f.default, f.unit, f.description) for f in FAULT_FIELDS)
_STEADY = Clock(clock_type=ClockType.STEADY_TIME)


def node_spec(node) -> FaultSpec:
    """The node's FaultSpec (parameters declared on the first call; ValueError names a bad one)."""
    spec = getattr(node, "_awoisv_fault_spec", None)
    if spec is None:
        spec = FaultSpec.from_params(declare(node, FAULT_PARAMS))
        node._awoisv_fault_spec = spec
        if spec.enabled:
            changed = {f.name: getattr(spec, f.name) for f in FAULT_FIELDS
                       if getattr(spec, f.name) != FaultSpec.__dataclass_fields__[f.name].default}
            node.get_logger().warning(f"FAULT INJECTION ON: {changed}")
    return spec


def wrap_publisher(node, publisher, topic: str):
    spec = node_spec(node)
    if not spec.applies_to(topic):
        return publisher
    return FaultyPublisher(node, publisher, topic, spec)


def _shift_stamp(msg, offset_s: float) -> None:
    header = getattr(msg, "header", None)
    if header is None:
        return
    ns = header.stamp.sec * 1_000_000_000 + header.stamp.nanosec + int(round(offset_s * 1e9))
    stamp = type(header.stamp)()
    stamp.sec, stamp.nanosec = max(0, ns) // 1_000_000_000, max(0, ns) % 1_000_000_000
    header.stamp = stamp


class FaultyPublisher:
    """A publisher (rclpy or intra_process.LocalPublisher) with drops, delays, stalls and stamp
    offsets decided by a FaultInjector; `counts` holds what it did."""

    def __init__(self, node, publisher, topic: str, spec: FaultSpec):
        self._node, self._publisher, self._topic = node, publisher, topic
        self.injector = FaultInjector(spec, topic)
        self._on_executor = isinstance(publisher, intra_process.LocalPublisher)
        self._queue: list = []
        self._seq = 0
        self._cv = threading.Condition()
        self._thread: threading.Thread | None = None
        self._closed = False

    @property
    def counts(self) -> dict:
        return self.injector.counts

    def publish(self, msg) -> None:
        decision = self.injector.decide(time.monotonic())
        if decision.drop:
            return
        if decision.stamp_offset or decision.delay:
            msg = copy.deepcopy(msg)
            if decision.stamp_offset:
                _shift_stamp(msg, decision.stamp_offset)
        if not decision.delay:
            self._publisher.publish(msg)
        elif self._on_executor:
            self._later_on_executor(msg, decision.delay)
        else:
            self._later_on_thread(msg, decision.delay)

    def _later_on_executor(self, msg, delay: float) -> None:
        timer, pending = None, [msg]

        def fire():      # once: a periodic rclpy timer, cancelled at its first call
            timer.cancel()
            self._node.destroy_timer(timer)
            if pending:
                self._publisher.publish(pending.pop())

        timer = self._node.create_timer(delay, fire, clock=_STEADY)

    def _later_on_thread(self, msg, delay: float) -> None:
        with self._cv:
            if self._thread is None:
                self._thread = threading.Thread(target=self._deliver, name=f"fault{self._topic}", daemon=True)
                self._thread.start()
            self._seq += 1
            heapq.heappush(self._queue, (time.monotonic() + delay, self._seq, msg))
            self._cv.notify()

    def _deliver(self) -> None:
        with self._cv:
            while not self._closed:
                if not self._queue:
                    self._cv.wait()
                    continue
                due = self._queue[0][0] - time.monotonic()
                if due > 0:
                    self._cv.wait(due)
                    continue
                _, _, msg = heapq.heappop(self._queue)
                try:
                    self._publisher.publish(msg)
                except Exception:   # publisher destroyed at shutdown: stop delivering
                    self._closed = True

    def close(self) -> None:
        with self._cv:
            self._closed = True
            self._cv.notify()

    def get_subscription_count(self) -> int:
        return self._publisher.get_subscription_count()

    def __getattr__(self, name):
        return getattr(self._publisher, name)


def wrap_bus(node, bus):
    """The python-can bus of a node with its CAN faults (the bus itself when none is set)."""
    spec = node_spec(node)
    if not spec.can_faults:
        return bus
    from msg_bridge.faulty_bus import FaultyBus
    return FaultyBus(bus, FaultInjector(spec, f"can:{node.get_name()}"))
