"""Node health on /diagnostics: one DiagnosticStatus per node, sent every `period` and at once when
its level changes (so an ERROR reaches the bag and the HIL monitor within one control period)."""
from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from . import qos

OK, WARN, ERROR, STALE = (DiagnosticStatus.OK[0], DiagnosticStatus.WARN[0], DiagnosticStatus.ERROR[0],
                          DiagnosticStatus.STALE[0])
LEVEL_NAMES = {OK: "OK", WARN: "WARN", ERROR: "ERROR", STALE: "STALE"}
HARDWARE_ID = "awoisv"
# recorder status value: comma-separated topics whose subscription has matched a publisher (the
# plant's start-up waits for its tracker topics there, so the bag holds them from the first period)
MATCHED_TOPICS_KEY = "matched_topics"


def status_msg(name: str, level: int, message: str, values: dict) -> DiagnosticStatus:
    return DiagnosticStatus(level=bytes([level]), name=name, message=message, hardware_id=HARDWARE_ID,
                            values=[KeyValue(key=str(k), value=_text(v)) for k, v in values.items()])


def _text(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def array_msg(stamp, statuses) -> DiagnosticArray:
    msg = DiagnosticArray()
    msg.header.stamp = stamp
    msg.status = list(statuses)
    return msg


def status_values(status) -> dict:
    return {kv.key: kv.value for kv in status.values}


def level_of(status) -> int:
    level = status.level
    return level[0] if isinstance(level, (bytes, bytearray)) else int(level)


class DiagnosticReporter:
    """Publishes the node's status `<node name>: <aspect>`; `update` sets level/message/values."""

    def __init__(self, node, aspect: str, period: float, stamp=None, clock=None):
        """stamp: callable returning the header stamp (default: the node clock's now); clock: of
        the periodic timer (default: the node clock, i.e. simulated time under use_sim_time)."""
        self._node = node
        self._stamp = stamp or (lambda: node.get_clock().now().to_msg())
        self.name = f"{node.get_name()}: {aspect}"
        self._pub = qos.publisher(node, qos.DIAGNOSTICS)
        self.level, self.message, self.values = OK, "starting", {}
        self._timer = node.create_timer(period, self.publish, clock=clock) if period > 0 else None

    def update(self, level: int, message: str, **values) -> None:
        changed = level != self.level or message != self.message
        self.level, self.message = level, message
        self.values.update(values)
        if changed:
            self.publish()

    def publish(self) -> None:
        self._pub.publish(array_msg(self._stamp(), [status_msg(self.name, self.level, self.message, self.values)]))
