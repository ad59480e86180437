"""Intra-process delivery between composed nodes (rclpy has none; rclcpp's intra-process
communication is the model).

When several nodes are composed in one process (runtime.spin with more than one name), a table
topic whose publisher node is in the process is handed over directly to the subscribers in the
same process: `publish()` calls the in-process callbacks synchronously with the same message
object and sends the message on DDS (for the recorder and every other process), so a cycle
odometry -> reference horizon -> solver -> wheel angles -> CAN runs without a DDS round trip per hop.
Those in-process subscribers take no DDS subscription on that topic, so they see each message
exactly once. Callbacks must not modify the message they receive, nor keep it after they return
(a publisher may refill the same object for its next message: path_preprocessor's reference
horizon, mpc_solver's speed and steer commands, wheel_angles' wheel command; a stamp object kept
by a subscriber stays valid, as the refill assigns a new one).

DDS publishing (message conversion and serialisation, 0.1-0.3 ms each here) and the garbage
collector's automatic runs are deferred while a callback that came in over DDS runs: every
subscription callback of a composed process runs in a `batch()`, and the messages its chain
published go out on DDS when it returns. The in-process chain to the CAN frames therefore runs
first.

Not handed over: topics of publishers that publish from their own thread (the plant simulator's
loop), whose callbacks would otherwise run outside the executor thread.

Differences from DDS delivery, none of which matters for the project's topic table (one
publisher per topic, no in-process subscriber of a latched topic): an in-process subscriber
does not see other processes' publishers on a handed-over topic, gets no transient-local replay
of a message published before it subscribed, and an exception in its callback propagates into
the publishing callback (and, like any callback exception, ends the process).
"""
from __future__ import annotations

import gc
from collections import defaultdict
from contextlib import contextmanager

THREADED_PUBLISHERS = frozenset({"plant_simulator"})

_local_topics: frozenset = frozenset()
_callbacks: dict = defaultdict(list)
_pending: list | None = None   # (rclpy publisher, message) held back while a batch is open


def configure(node_names, topics) -> frozenset:
    """Enable hand-over in this process for the table topics (iterable of qos.Topic) published by
    one of `node_names`; only when more than one node shares the process. Returns the topics."""
    global _local_topics
    names = set(node_names)
    _callbacks.clear()
    if len(names) < 2:
        _local_topics = frozenset()
    else:
        _local_topics = frozenset(t.name for t in topics
                                  if t.publisher in names and t.publisher not in THREADED_PUBLISHERS)
    return _local_topics


def is_local(topic: str) -> bool:
    return topic in _local_topics


def active() -> bool:
    """True when this process hands some topic over in-process."""
    return bool(_local_topics)


@contextmanager
def batch():
    """Hold back the DDS side of LocalPublisher.publish until the outermost batch ends. The
    garbage collector's automatic runs are held back too (a collection triggered inside the
    chain would delay its CAN frames); they resume, if due, once the chain is done."""
    global _pending
    if _pending is not None:
        yield
        return
    _pending = []
    collecting = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if collecting:
            gc.enable()
        pending, _pending = _pending, None
        for publisher, msg in pending:
            publisher.publish(msg)


def batched(callback):
    """`callback` run inside a batch (the wrapper of DDS subscription callbacks when active)."""
    def run(msg):
        with batch():
            callback(msg)
    return run


def subscribe(topic: str, callback) -> "LocalSubscription":
    _callbacks[topic].append(callback)
    return LocalSubscription(topic, callback)


class LocalSubscription:
    """Handle of an in-process subscription (what the node keeps instead of an rclpy one)."""

    def __init__(self, topic: str, callback):
        self.topic_name, self.callback = topic, callback

    def destroy(self) -> None:
        if self.callback in _callbacks[self.topic_name]:
            _callbacks[self.topic_name].remove(self.callback)


class LocalPublisher:
    """An rclpy publisher that also hands each message to the in-process subscribers."""

    def __init__(self, publisher, topic: str):
        self._publisher, self._topic = publisher, topic

    def publish(self, msg) -> None:
        for callback in tuple(_callbacks[self._topic]):
            callback(msg)
        if _pending is not None:
            _pending.append((self._publisher, msg))
        else:
            self._publisher.publish(msg)

    def get_subscription_count(self) -> int:
        """DDS subscribers plus the in-process ones."""
        return self._publisher.get_subscription_count() + len(_callbacks[self._topic])

    def __getattr__(self, name):
        return getattr(self._publisher, name)
