"""rosbag2 writer for serialized (CDR) messages, on the rosbags library (no rclpy).

Bags are rosbag2 version 9 with MCAP storage by default (sqlite3 on request), message
definitions from the ROS 2 Jazzy typestore, so `ros2 bag info/play` on a full ROS install reads
them. `close()` is idempotent and writes the MCAP summary and metadata.yaml.

Crash safety (MCAP): the pending chunk is closed and handed to the kernel (`flush()`) once it
spans `flush_period` seconds of message time, holds `chunk_bytes` bytes, or `flush_period`
seconds of steady time have passed since the last flush (checked on each write; a recorder also
calls `flush()` from a timer). A process killed with SIGKILL therefore loses at most the last
`flush_period` of messages (the kernel still writes what it was given; a power loss is not
covered: no fsync). The custom metadata is stored at once in the MCAP data section as well
(metadata record `awoisv_custom_data`), so `awoisv-bag-reindex` (bag/recover.py) can rebuild
metadata.yaml of an unfinished bag with it. A failed write (ENOSPC, EIO) raises BagWriteError
once; later writes are dropped and counted in `dropped`.
"""
from __future__ import annotations

import errno
import time
from io import BytesIO
from pathlib import Path

from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.storage_mcap import write_record, write_string, write_uint32
from rosbags.typesys import Stores, get_typestore

STORAGES = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}
TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
CUSTOM_DATA_RECORD = "awoisv_custom_data"   # MCAP metadata record holding the custom data
FLUSH_PERIOD = 0.5       # s, default bound on the message time held in memory (MCAP)
CHUNK_BYTES = 1 << 20    # bytes, default bound on a pending chunk (rosbags' own bound)
_ZERO = QosTime(0, 0)


class BagWriteError(OSError):
    """Writing the bag failed (disk full, I/O error); the message says what is kept and what to do."""


def qos(depth: int, reliable: bool, transient_local: bool) -> Qos:
    """Offered QoS profile as stored in metadata.yaml."""
    return Qos(QosHistory.KEEP_LAST, depth, QosReliability.RELIABLE if reliable else QosReliability.BEST_EFFORT,
               QosDurability.TRANSIENT_LOCAL if transient_local else QosDurability.VOLATILE,
               _ZERO, _ZERO, QosLiveliness.AUTOMATIC, _ZERO, False)


class BagWriter:
    """Open a new bag at `path` (must not exist); `add_topic`, then `write(topic, t_ns, cdr_bytes)`.

    flush_period (s) and chunk_bytes bound what an MCAP bag holds in memory (module doc)."""

    def __init__(self, path: str | Path, storage: str = "mcap", flush_period: float = FLUSH_PERIOD,
                 chunk_bytes: int = CHUNK_BYTES):
        if storage not in STORAGES:
            raise ValueError(f"storage: {storage!r}; choose from {', '.join(STORAGES)}")
        if not 0 < flush_period <= 10.0:
            raise ValueError(f"flush_period: must lie in (0, 10] s, got {flush_period!r}")
        if not 1024 <= chunk_bytes <= CHUNK_BYTES:  # rosbags closes a chunk itself above 1 MiB
            raise ValueError(f"chunk_bytes: must lie in [1 KiB, 1 MiB], got {chunk_bytes!r}")
        self.path = Path(path)
        if self.path.exists():
            raise ValueError(f"bag path {self.path} exists already")
        self.flush_period_ns = int(flush_period * 1e9)
        self.chunk_bytes = int(chunk_bytes)
        self.counts: dict[str, int] = {}
        self.flushed = 0          # messages handed to the kernel
        self.dropped = 0          # messages not written after a write error
        self.error: BagWriteError | None = None
        self.closed = False
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._writer = Writer(self.path, version=9, storage_plugin=STORAGES[storage])
            self._writer.open()
        except OSError as exc:
            raise BagWriteError(exc.errno, f"cannot create bag {self.path}: {exc.strerror or exc}") from None
        self._mcap = storage == "mcap"
        self._connections = {}
        self._pending = 0
        self._last_flush = time.monotonic()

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
        if self._mcap and self.error is None:
            rec = BytesIO()
            write_string(rec, CUSTOM_DATA_RECORD)
            entries = BytesIO()
            for k, v in self._writer.custom_data.items():
                write_string(entries, k)
                write_string(entries, v)
            write_uint32(rec, entries.tell())
            rec.write(entries.getbuffer())
            self._guard(lambda: (write_record(self._writer.storage.bio, 0x0C, rec),
                                 self._writer.storage.bio.flush()))

    def write(self, topic: str, t_ns: int, data: bytes) -> None:
        """Store one message (receive time t_ns); raises BagWriteError once when the disk fails."""
        if self.closed:
            return
        if self.error is not None:
            self.dropped += 1
            return
        self._guard(lambda: self._writer.write(self._connections[topic], int(t_ns), data))
        self.counts[topic] += 1
        self._pending += 1
        if self._mcap:
            chunk = self._writer.storage.chunk
            if (chunk.bio.tell() >= self.chunk_bytes
                    or chunk.message_end_time - chunk.message_start_time >= self.flush_period_ns
                    or time.monotonic() - self._last_flush >= self.flush_period_ns * 1e-9):
                self.flush()

    def flush(self) -> None:
        """Close the pending MCAP chunk and hand it to the kernel (no-op when nothing is pending)."""
        self._last_flush = time.monotonic()
        if self.closed or self.error is not None or not self._mcap or not self._pending:
            return
        storage = self._writer.storage
        self._guard(lambda: (storage.close_chunk(), storage.bio.flush()))
        self.flushed += self._pending
        self._pending = 0

    def _guard(self, action) -> None:
        try:
            action()
        except OSError as exc:
            raise self._fail(exc) from None

    def _fail(self, exc: OSError) -> BagWriteError:
        reason = "disk full (ENOSPC)" if exc.errno == errno.ENOSPC else (exc.strerror or str(exc))
        self.error = BagWriteError(
            exc.errno, f"bag {self.path}: write failed: {reason}; {self.flushed} messages were "
            f"written before it, later ones are dropped; after freeing space run "
            f"`awoisv-bag-reindex {self.path}` to make the bag readable")
        self._pending = 0
        return self.error

    def close(self) -> None:
        """Finish the bag (summary, metadata.yaml). After a write error the bag stays unfinished
        (what was flushed is kept for awoisv-bag-reindex) and the error is raised again."""
        if self.closed:
            return
        self.closed = True
        if self.error is None:
            try:
                self._writer.close()
                self.flushed += self._pending
                self._pending = 0
                return
            except OSError as exc:
                self._fail(exc)
        try:
            self._writer.abort()
        except OSError:
            pass
        raise self.error

    def __enter__(self) -> "BagWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
