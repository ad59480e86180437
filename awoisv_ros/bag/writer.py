"""rosbag2 writer for serialized (CDR) messages, on the rosbags library (no rclpy).

Bags are rosbag2 version 9 with MCAP storage by default (sqlite3 on request), message
definitions from the ROS 2 Jazzy typestore, so `ros2 bag info/play` on a full ROS install reads
them. `close()` is idempotent and writes the MCAP summary and metadata.yaml.
"""
from __future__ import annotations

from pathlib import Path

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

STORAGES = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
_ZERO = QosTime(0, 0)


def qos(depth: int, reliable: bool, transient_local: bool) -> Qos:
    """Offered QoS profile as stored in metadata.yaml."""
    return Qos(QosHistory.KEEP_LAST, depth, QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
               QosDurability.TRANSIENT_LOCAL if transient_local else QosDurability.VOLATILE,
               _ZERO, _ZERO, QosLiveliness.AUTOMATIC, _ZERO, False)


class BagWriter:
    """Open a new bag at `path` (must not exist); `add_topic`, then `write(topic, t_ns, cdr_bytes)`."""

    def __init__(self, path: str | Path, storage: str = "mcap"):
        if storage not in STORAGES:
            raise ValueError(f"storage: {storage!r}; choose from {', '.join(STORAGES)}")
        self.path = Path(path)
        if self.path.exists():
            raise ValueError(f"bag path {self.path} exists already")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._writer = Writer(self.path, version=9, storage_plugin=STORAGES[storage])
        self._writer.open()
        self._connections = {}
        self.counts: dict[str, int] = {}
        self.closed = False

    def add_topic(self, topic: str, msgtype: str, offered_qos: Qos | None = None) -> None:
        if msgtype not in TYPESTORE.types:
            raise ValueError(f"{topic}: message type {msgtype} is not in the ROS 2 Jazzy typestore")
        self._connections[topic] = self._writer.add_connection(
            topic, msgtype, typestore=TYPESTORE, serialization_format="cdr",
            offered_qos_profiles=[offered_qos] if offered_qos else ())
        self.counts[topic] = 0

    def set_metadata(self, key: str, value: str) -> None:
        """Key/value pair stored in metadata.yaml custom_data (e.g. the scenario of a HIL run)."""
        self._writer.set_custom_data(str(key), str(value))

    def write(self, topic: str, t_ns: int, data: bytes) -> None:
        if self.closed:
            return
        self._writer.write(self._connections[topic], int(t_ns), data)
        self.counts[topic] += 1

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            self._writer.close()

    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
