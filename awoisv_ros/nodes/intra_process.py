"""Intra-process delivery between composed nodes (rclpy has none; rclcpp's intra-process
communication is the model).

When several nodes are composed in one process (runtime.spin with more than one name), a table
topic whose publisher node is in the process is handed over directly to the subscribers in the
same process: `publish()` sends the message on DDS (for the recorder and every other process) and
then calls the in-process callbacks synchronously with the same message object, so a cycle
odometry -> Frenet state -> solver -> wheel angles -> CAN runs without a DDS round trip per hop.
Those in-process subscribers take no DDS subscription on that topic, so they see each message
exactly once. Callbacks must not modify the message they receive.

Not handed over: topics of publishers that publish from their own thread (the plant simulator's
loop), whose callbacks would otherwise run outside the executor thread.
"""
from __future__ import annotations

from collections import defaultdict

THREADED_PUBLISHERS = frozenset({"plant_simulator"})

_local_topics: frozenset = frozenset()
_callbacks: dict = defaultdict(list)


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
        self._publisher.publish(msg)
        for callback in tuple(_callbacks[self._topic]):
            callback(msg)

    def get_subscription_count(self) -> int:
        """DDS subscribers plus the in-process ones."""
        return self._publisher.get_subscription_count() + len(_callbacks[self._topic])

    def __getattr__(self, name):
        return getattr(self._publisher, name)
