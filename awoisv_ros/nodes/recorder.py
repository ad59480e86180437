"""recorder: raw (serialized) subscriptions to the project topics written to a rosbag2 (MCAP).

Each message is stored as received (CDR bytes, no deserialisation) with the receive time on the
node clock (simulated time when use_sim_time is set). The bag is closed cleanly on SIGINT and
SIGTERM (rclpy turns both into a shutdown; `close()` writes the MCAP summary and metadata.yaml).
The /diagnostics status lists the topics whose subscription has matched a publisher
(`matched_topics`), sent at once when that changes and every `diagnostics_period` (steady clock,
also before a sim-time run starts): the plant simulator starts its run only when they include
the tracker's topics (DDS matching between two other processes is not visible in the ROS graph).
Crash safety: the MCAP is flushed at least every `flush_period` (bag/writer.py), so a SIGKILL
loses at most that much at the end (`awoisv-bag-reindex` or `awoisv-report` read the rest). A
write error (disk full) turns the status to ERROR with the reason and the reindex hint; later
messages are dropped and counted (`dropped`), the node stays up and the other nodes are unaffected.
"""
from __future__ import annotations

import datetime

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

from ..bag.writer import FLUSH_PERIOD, STORAGES, BagWriteError, BagWriter
from ..bag.writer import qos as bag_qos
from ..config_check import ConfigError, Limit
from . import qos
from .diagnostics import ERROR, MATCHED_TOPICS_KEY, OK, DiagnosticReporter
from .params import Param, declare, one_of, positive
from .runtime import main_for

PARAMS = (
    Param("bag_path", "", "-", "new bag directory ('' = ./awoisv_<date>_<time>)"),
    Param("topics", list(qos.TOPICS), "-", "topics to record (must be in the project topic table)"),
    Param("metadata", ["recorded_by=awoisv_ros recorder"], "-",
          "key=value pairs stored in the bag's metadata.yaml custom_data (the HIL runner adds the scenario)",
          lambda v: all("=" in kv for kv in v), "entries of the form key=value"),
    Param("storage", "mcap", "-", "rosbag2 storage: mcap | sqlite3", one_of(*STORAGES), "mcap or sqlite3"),
    Param("diagnostics_period", 1.0, "s", "period of the /diagnostics status", positive, "> 0"),
    Param("match_check_period", 0.1, "s", "period of the check which topics have matched a publisher "
          "(a change is reported on /diagnostics at once)", positive, "> 0"),
    Param("flush_period", FLUSH_PERIOD, "s", "MCAP: messages are handed to the kernel at least this often "
          "(bag time and steady time); a killed recorder loses at most this much", limit=Limit("s", 0.001, 10.0)),
)


class RecorderNode(Node):
    def __init__(self, **kwargs):
        super().__init__("recorder", **kwargs)
        self.p = p = declare(self, PARAMS)
        unknown = [t for t in p["topics"] if t not in qos.TOPICS]
        if unknown:
            raise ValueError(f"parameter topics: not project topics: {unknown}")
        path = p["bag_path"] or datetime.datetime.now().strftime("awoisv_%Y%m%d_%H%M%S")
        try:
            self.bag = BagWriter(path, p["storage"], flush_period=p["flush_period"])
        except (BagWriteError, ValueError) as exc:
            raise ConfigError(None, "recorder.bag_path", str(exc)) from None
        for entry in p["metadata"]:
            key, _, value = entry.partition("=")
            self.bag.set_metadata(key.strip(), value.strip())
        # timers on the steady clock: in sim time /clock only runs once the plant, which waits for
        # the recorder's matched_topics, starts
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.diag = DiagnosticReporter(self, "recording", p["diagnostics_period"], clock=steady)
        self._subs = []
        for name in p["topics"]:
            topic = qos.TOPICS[name]
            profile = qos.recorder_qos(topic)
            self.bag.add_topic(name, topic.msgtype, bag_qos(
                topic.qos.depth, topic.qos.reliability == ReliabilityPolicy.RELIABLE,
                topic.qos.durability == DurabilityPolicy.TRANSIENT_LOCAL))
            self._subs.append(self.create_subscription(topic.msg_class, name, self._writer_for(name),
                                                       profile, raw=True))
        self.matched: tuple = ()
        self.diag.values[MATCHED_TOPICS_KEY] = ""
        self.create_timer(p["diagnostics_period"], self._report, clock=steady)
        self.create_timer(p["match_check_period"], self._check_matched, clock=steady)
        self.create_timer(p["flush_period"], self._flush, clock=steady)
        self.get_logger().info(f"recording {len(p['topics'])} topics to {self.bag.path}")

    def _writer_for(self, name: str):
        def write(data: bytes) -> None:
            try:
                self.bag.write(name, self.get_clock().now().nanoseconds, data)
            except BagWriteError as exc:
                self._failed(exc)
        return write

    def _flush(self) -> None:
        try:
            self.bag.flush()
        except BagWriteError as exc:
            self._failed(exc)

    def _failed(self, exc: BagWriteError) -> None:
        self.get_logger().error(str(exc))
        self.diag.update(ERROR, f"recording failed: {exc}", path=str(self.bag.path), dropped=self.bag.dropped)

    def _check_matched(self) -> None:
        matched = tuple(name for name, sub in zip(self.p["topics"], self._subs) if sub.get_publisher_count() > 0)
        if matched != self.matched:
            self.matched = matched
            self.diag.values[MATCHED_TOPICS_KEY] = ",".join(matched)
            self.diag.publish()

    def _report(self) -> None:
        if self.bag.error is not None:
            self.diag.update(ERROR, f"recording failed: {self.bag.error}", dropped=self.bag.dropped)
            return
        self.diag.update(OK, "recording", path=str(self.bag.path), messages=sum(self.bag.counts.values()))

    def close(self) -> None:
        try:
            self.bag.close()
        except BagWriteError as exc:
            self.get_logger().error(f"bag left unfinished: {exc} ({self.bag.dropped} messages dropped)")
            return
        self.get_logger().info(f"bag closed: {self.bag.path} ({sum(self.bag.counts.values())} messages)")


main = main_for("recorder")

if __name__ == "__main__":
    raise SystemExit(main())
