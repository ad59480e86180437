"""Read a HIL bag (rosbags, no rclpy) into per-topic arrays keyed by header stamp.

`read_run(path) -> BagRun`. Every stamped project topic becomes a `Series` (stamps in ns plus
named arrays); the per-cycle controller status (/awoisv/mpc_status) defines the control steps.
Layouts: awoisv_ros.topic_layout and nodes/conversions.py (docs/ros.md).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from rosbags.highlevel import AnyReader

from ..topic_layout import FRENET_STATE_FIELDS, HORIZON_JOINTS
from .recover import BagError, mcap_file, scan_mcap
from .writer import TYPESTORE


@dataclass
class Series:
    """Samples of one topic: stamps (ns, int64) and named columns (equal first dimension)."""

    stamp_ns: np.ndarray
    columns: dict

    def __getitem__(self, key):
        return self.columns[key]

    def __len__(self) -> int:
        return int(self.stamp_ns.size)

    def at(self, stamps_ns) -> "Series":
        """Rows whose stamps equal `stamps_ns` (all must be present; the first of duplicates)."""
        order = np.argsort(self.stamp_ns, kind="stable")
        sorted_stamps = self.stamp_ns[order]
        idx = np.searchsorted(sorted_stamps, stamps_ns)
        idx = np.clip(idx, 0, max(len(self) - 1, 0))
        if len(self) == 0 or not np.array_equal(sorted_stamps[idx], stamps_ns):
            raise ValueError("stamps missing from the series")
        rows = order[idx]
        return Series(np.asarray(stamps_ns), {k: v[rows] for k, v in self.columns.items()})

    def has(self, stamps_ns) -> np.ndarray:
        return np.isin(stamps_ns, self.stamp_ns)


@dataclass
class BagRun:
    """Decoded bag: series per topic name, reference path (x, y), diagnostics, bag metadata."""

    path: Path
    metadata: dict
    series: dict = field(default_factory=dict)
    path_xy: np.ndarray | None = None
    diagnostics: list = field(default_factory=list)   # (t_ns, name, level, message, values)
    counts: dict = field(default_factory=dict)
    unfinished: str = ""    # why the bag was read from its intact records ('' = a finished bag)

    def get(self, topic: str) -> Series | None:
        return self.series.get(topic)


def _ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _yaw(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _odometry(m) -> dict:
    p, t = m.pose.pose, m.twist.twist
    return {"x": p.position.x, "y": p.position.y, "yaw": _yaw(p.orientation), "vx": t.linear.x,
            "vy": t.linear.y, "r": t.angular.z}


def _joint_state(m) -> dict:
    return {"names": tuple(m.name), "position": np.asarray(m.position, dtype=float),
            "velocity": np.asarray(m.velocity, dtype=float)}


def _horizon(m) -> dict:
    """Stage 0 of the reference (HORIZON_JOINTS) and the measured Frenet state, its fields named
    measured_<field> (NaN when the message carries none)."""
    if tuple(m.joint_names) != HORIZON_JOINTS or not m.points:
        raise ValueError("unexpected reference_horizon layout")
    first = np.asarray(m.points[0].positions, dtype=float)
    state = np.asarray(m.points[0].effort, dtype=float)
    if state.size != len(FRENET_STATE_FIELDS):
        state = np.full(len(FRENET_STATE_FIELDS), np.nan)
    return {**dict(zip(HORIZON_JOINTS, first)),
            **{f"measured_{name}": value for name, value in zip(FRENET_STATE_FIELDS, state)}}


def _status(m) -> dict:
    st = m.status[0]
    values = {kv.key: kv.value for kv in st.values}
    return {"status": values.get("status", ""), "iterations": float(values.get("iterations", "nan")),
            "solve_time_s": float(values.get("solve_time_ms", "nan")) * 1e-3,
            "step_time_s": float(values.get("step_time_ms", "nan")) * 1e-3,
            "prepare_time_s": float(values.get("prepare_time_ms", "0")) * 1e-3,
            "prepared": values.get("prepared") == "True",
            "level": int(st.level), "message": st.message}


def _vector(m) -> dict:
    return {"x": m.vector.x, "y": m.vector.y, "z": m.vector.z}


_DECODERS = {
    "/odom": _odometry, "/awoisv/ground_truth": _odometry,
    "/awoisv/wheel_state": _joint_state, "/awoisv/wheel_cmd": _joint_state,
    "/awoisv/reference_horizon": _horizon, "/awoisv/mpc_status": _status,
    "/awoisv/steer_cmd": _vector, "/awoisv/speed_cmd": _vector,
}


def _metadata(path: Path) -> dict:
    """rosbag2_bagfile_information of metadata.yaml; BagError naming the file on any problem."""
    try:
        info = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise BagError(f"{path}: cannot read ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise BagError(f"{path}: not UTF-8 text (binary or corrupted metadata.yaml)") from None
    except yaml.YAMLError as exc:
        raise BagError(f"{path}: invalid YAML ({' '.join(str(exc).split())})") from None
    if not isinstance(info, dict) or not isinstance(info.get("rosbag2_bagfile_information"), dict):
        raise BagError(f"{path}: no rosbag2_bagfile_information mapping")
    info = info["rosbag2_bagfile_information"]
    if not isinstance(info.get("custom_data") or {}, dict):
        raise BagError(f"{path}: custom_data must be a mapping")
    return info


def _finished_messages(path: Path):
    """(topic, msgtype, t_ns, raw) of a finished bag, through rosbags."""
    with AnyReader([path], default_typestore=TYPESTORE) as reader:
        for conn, t_ns, raw in reader.messages():
            yield conn.topic, conn.msgtype, t_ns, raw


def _open(path: Path):
    """(custom data, message iterator, unfinished reason or '') of the bag directory `path`."""
    if not path.is_dir():
        raise BagError(f"{path}: {'not a directory' if path.exists() else 'does not exist'} "
                       "(a rosbag2 bag is a directory)")
    meta_file = path / "metadata.yaml"
    mcaps = sorted(path.glob("*.mcap"))
    if meta_file.exists():
        info = _metadata(meta_file)
        custom = dict(info.get("custom_data") or {})
        try:   # rosbags checks the MCAP summary and footer when it opens the bag
            with AnyReader([path], default_typestore=TYPESTORE):
                pass
            return custom, _finished_messages(path), ""
        except Exception as exc:  # noqa: BLE001 - rosbags raises several types; fall back or say so
            if len(mcaps) != 1:
                raise BagError(f"{path}: cannot open the bag ({' '.join(str(exc).split())})") from None
            reason = f"unfinished MCAP ({' '.join(str(exc).split())})"
    elif not mcaps:
        raise BagError(f"{path}: not a rosbag2 directory (no metadata.yaml and no .mcap file)")
    else:
        custom, reason = {}, "no metadata.yaml"
    scan = scan_mcap(mcap_file(path))
    custom = custom or dict(scan.custom_data)
    order = sorted(range(len(scan.messages)), key=lambda i: scan.messages[i][1])
    channels = scan.channels

    def messages():
        for i in order:
            cid, t_ns, raw = scan.messages[i]
            yield channels[cid].topic, channels[cid].msgtype, t_ns, raw
    return custom, messages(), f"{reason}; read {len(order)} intact messages, {scan.stop_reason}"


def read_run(path: str | Path) -> BagRun:
    """Decode the project topics of the bag at `path` (a rosbag2 directory). An unfinished MCAP
    (no metadata.yaml, no summary) is read from its intact records (bag/recover.py) and
    `BagRun.unfinished` says so; BagError (one line) when the bag cannot be read at all."""
    path = Path(path)
    rows: dict[str, list] = {topic: [] for topic in _DECODERS}
    custom, messages, unfinished = _open(path)
    run = BagRun(path, custom, unfinished=unfinished)
    try:
        for topic, msgtype, t_ns, raw in messages:
            run.counts[topic] = run.counts.get(topic, 0) + 1
            if topic not in _DECODERS and topic not in ("/diagnostics", "/awoisv/reference_path"):
                continue
            try:
                msg = TYPESTORE.deserialize_cdr(raw, msgtype)
                if topic == "/awoisv/reference_path":
                    run.path_xy = np.array([[p.pose.position.x, p.pose.position.y] for p in msg.poses])
                elif topic == "/diagnostics":
                    for st in msg.status:
                        run.diagnostics.append((_ns(msg.header.stamp), st.name, int(st.level), st.message,
                                                {kv.key: kv.value for kv in st.values}))
                else:
                    rows[topic].append((_ns(msg.header.stamp), _DECODERS[topic](msg)))
            except Exception as exc:  # noqa: BLE001 - any decoding fault of recorded bytes
                raise BagError(f"{path}: a {msgtype} message on {topic} at {t_ns} ns cannot be decoded "
                               f"({type(exc).__name__}: {exc})") from None
    except BagError:
        raise
    except Exception as exc:  # noqa: BLE001 - rosbags' reader errors on a damaged file
        raise BagError(f"{path}: cannot read the bag ({' '.join(str(exc).split())})") from None
    for topic, samples in rows.items():
        if not samples:
            continue
        stamps = np.array([s for s, _ in samples], dtype=np.int64)
        columns = {}
        for k in samples[0][1]:
            values = [row[k] for _, row in samples]
            if isinstance(values[0], (str, tuple)):
                column = np.empty(len(values), dtype=object)
                column[:] = values
            else:
                column = np.asarray(values, dtype=float)
            columns[k] = column
        run.series[topic] = Series(stamps, columns)
    return run
