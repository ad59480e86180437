"""Unfinished MCAP bags: scan the intact records, rebuild a finished bag (`awoisv-bag-reindex BAG`).

A recorder killed with SIGKILL or stopped by a full disk leaves an MCAP without summary and footer
and no metadata.yaml. `scan_mcap` reads such a file front to back and keeps every complete
record: schemas, channels, messages (also the complete messages of a cut-off last chunk, when
it is uncompressed), the custom data record of bag/writer.py. It stops at the first record that
is cut off or malformed. `reindex(bag)` writes those messages into a new, finished MCAP with
metadata.yaml (rosbags' writer) and swaps it in; the original file is kept as `<name>.mcap.orig`.
Like `ros2 bag reindex`, nothing is invented: messages after the cut are gone.
"""
from __future__ import annotations

import argparse
import struct
import sys
import zlib
from dataclasses import dataclass, field
from pathlib import Path

MAGIC = b"\x89MCAP0\r\n"
_OP_HEADER, _OP_FOOTER, _OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK = 0x01, 0x02, 0x03, 0x04, 0x05, 0x06
_OP_METADATA, _OP_DATA_END = 0x0C, 0x0F


class BagError(ValueError):
    """A bag that cannot be read (missing, empty, garbage, truncated): one line, what to do."""


@dataclass
class Channel:
    id: int
    topic: str
    msgtype: str
    encoding: str
    metadata: dict


@dataclass
class McapScan:
    """What an MCAP file holds intact. messages: (channel id, log time ns, data) in file order."""

    path: Path
    size: int
    channels: dict = field(default_factory=dict)    # id -> Channel
    schemas: dict = field(default_factory=dict)     # id -> (name, encoding, text)
    messages: list = field(default_factory=list)
    custom_data: dict = field(default_factory=dict)
    intact_bytes: int = 0        # file offset up to which every record was read
    complete: bool = False       # a data-end record (and so a summary/footer) follows
    stop_reason: str = ""

    @property
    def end_time_ns(self) -> int | None:
        return max((t for _, t, _ in self.messages), default=None)


class _Cut(Exception):
    """A record runs past the end of the data (cut off)."""


class _Buf:
    def __init__(self, data, pos: int = 0, end: int | None = None):
        self.data, self.pos, self.end = data, pos, len(data) if end is None else end

    def take(self, n: int) -> bytes:
        if n < 0 or self.pos + n > self.end:
            raise _Cut
        out = bytes(self.data[self.pos:self.pos + n])
        self.pos += n
        return out

    def u16(self) -> int:
        return struct.unpack("<H", self.take(2))[0]

    def u32(self) -> int:
        return struct.unpack("<I", self.take(4))[0]

    def u64(self) -> int:
        return struct.unpack("<Q", self.take(8))[0]

    def string(self) -> str:
        return self.take(self.u32()).decode("utf-8")

    def mapping(self) -> dict:
        inner = _Buf(self.take(self.u32()))
        out = {}
        while inner.pos < inner.end:
            key = inner.string()
            out[key] = inner.string()
        return out


def _decompress(data: bytes, compression: str, size: int) -> bytes:
    """Chunk payload; the recorder writes uncompressed chunks (other bags: rosbags' own reader)."""
    if compression == "":
        return data
    raise ValueError(f"compressed chunks ({compression!r}) are not recovered")


def _records(scan: McapScan, buf: _Buf, in_chunk: bool) -> None:
    """Read records from buf into scan; raises _Cut/ValueError at the first bad one."""
    while buf.pos < buf.end:
        op = buf.take(1)[0]
        length = buf.u64()
        if buf.pos + length > buf.end:
            if in_chunk or op != _OP_CHUNK:
                raise _Cut
            body = None       # a cut-off chunk: salvage its complete messages below
        else:
            body = _Buf(buf.data, buf.pos, buf.pos + length)
        if op == _OP_CHUNK and not in_chunk:
            chunk = body or _Buf(buf.data, buf.pos, buf.end)
            chunk.take(16)                        # message start / end time
            size, crc = chunk.u64(), chunk.u32()
            compression = chunk.string()
            stored = chunk.u64()
            if body is None:
                if compression:
                    raise _Cut                    # a cut-off compressed chunk cannot be read
                inner = _Buf(chunk.data, chunk.pos, min(chunk.pos + stored, chunk.end))
                try:
                    _records(scan, inner, True)
                except _Cut:
                    pass
                raise _Cut
            data = _decompress(chunk.take(stored), compression, size)
            if len(data) != size or (crc and zlib.crc32(data) != crc):
                raise ValueError("chunk size or CRC mismatch")
            _records(scan, _Buf(data), True)
        elif body is None:
            raise _Cut
        elif op == _OP_SCHEMA:
            sid = body.u16()
            scan.schemas[sid] = (body.string(), body.string(), body.take(body.u32()))
        elif op == _OP_CHANNEL:
            cid, sid = body.u16(), body.u16()
            topic, encoding = body.string(), body.string()
            meta = body.mapping()
            name = scan.schemas.get(sid, ("",))[0]
            scan.channels[cid] = Channel(cid, topic, name, encoding, meta)
        elif op == _OP_MESSAGE:
            cid = body.u16()
            body.u32()
            t_ns = body.u64()
            body.u64()
            if cid not in scan.channels:
                raise ValueError(f"message on unknown channel {cid}")
            scan.messages.append((cid, t_ns, body.take(body.end - body.pos)))
        elif op == _OP_METADATA:
            if body.string() == "awoisv_custom_data":
                scan.custom_data = body.mapping()
        elif op == _OP_DATA_END and not in_chunk:
            scan.complete = True
            scan.intact_bytes = buf.pos + length
            return
        elif op in (_OP_HEADER, _OP_FOOTER):
            raise ValueError("misplaced header/footer record")
        buf.pos = buf.pos + length
        if not in_chunk:
            scan.intact_bytes = buf.pos


def scan_mcap(path: str | Path) -> McapScan:
    """Intact content of an MCAP file (finished or not); BagError when it is not MCAP at all."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise BagError(f"{path}: cannot read ({exc.strerror or exc})") from None
    scan = McapScan(path, len(data))
    if not data:
        raise BagError(f"{path}: empty file (no MCAP header)")
    if not data.startswith(MAGIC):
        raise BagError(f"{path}: not an MCAP file (bad magic)")
    buf = _Buf(memoryview(data), len(MAGIC))
    try:
        if buf.take(1)[0] != _OP_HEADER:
            raise ValueError("first record is not the header")
        header = _Buf(buf.take(buf.u64()))
        if header.string() != "ros2":
            raise ValueError("MCAP profile is not ros2")
        scan.intact_bytes = buf.pos
        _records(scan, buf, False)
        scan.stop_reason = "" if scan.complete else "end of file without summary"
    except _Cut:
        scan.stop_reason = f"record cut off at byte {scan.intact_bytes} of {scan.size}"
    except (ValueError, UnicodeDecodeError, struct.error) as exc:
        scan.stop_reason = f"malformed record after byte {scan.intact_bytes}: {exc}"
    return scan


def mcap_file(bag: Path) -> Path:
    """The one .mcap file of a rosbag2 directory."""
    files = sorted(p for p in bag.glob("*.mcap"))
    if not bag.is_dir():
        raise BagError(f"{bag}: not a directory (a rosbag2 bag is a directory)")
    if len(files) != 1:
        raise BagError(f"{bag}: expected one .mcap file, found {len(files)}")
    return files[0]


def _qos_profiles(channel: Channel) -> list:
    from rosbags.rosbag2.metadata import parse_qos
    text = channel.metadata.get("offered_qos_profiles", "")
    try:
        return parse_qos(text)
    except Exception:  # noqa: BLE001 - QoS is informational; a bad entry must not stop recovery
        return []


@dataclass
class ReindexResult:
    bag: Path
    messages: int
    end_time_ns: int | None
    kept_original: Path
    stop_reason: str


def reindex(bag: str | Path) -> ReindexResult:
    """Rebuild a finished MCAP and metadata.yaml of `bag` from its intact records (module doc)."""
    from .writer import TYPESTORE, BagWriter

    bag = Path(bag)
    source = mcap_file(bag)
    scan = scan_mcap(source)
    missing = sorted({c.msgtype for c in scan.channels.values()} - set(TYPESTORE.types))
    if missing:
        raise BagError(f"{source}: message types not in the ROS 2 Jazzy typestore: {missing}")
    work = bag.with_name(bag.name + ".reindex")
    if work.exists():
        raise BagError(f"{work} exists (an interrupted reindex?): remove it and run again")
    order = sorted(range(len(scan.messages)), key=lambda i: scan.messages[i][1])
    with BagWriter(work, "mcap") as writer:
        for channel in scan.channels.values():
            profiles = _qos_profiles(channel)
            writer.add_topic(channel.topic, channel.msgtype, profiles[0] if profiles else None)
        for key, value in scan.custom_data.items():
            writer.set_metadata(key, value)
        names = {cid: c.topic for cid, c in scan.channels.items()}
        for i in order:
            cid, t_ns, data = scan.messages[i]
            writer.write(names[cid], t_ns, data)
    kept = source.with_name(source.name + ".orig")
    source.replace(kept)
    (work / f"{work.name}.mcap").replace(source)
    if (bag / "metadata.yaml").exists():
        (bag / "metadata.yaml").replace(bag / "metadata.yaml.orig")
    text = (work / "metadata.yaml").read_text().replace(f"{work.name}.mcap", source.name)
    (bag / "metadata.yaml").write_text(text)
    (work / "metadata.yaml").unlink()
    work.rmdir()
    return ReindexResult(bag, len(scan.messages), scan.end_time_ns, kept, scan.stop_reason)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="awoisv-bag-reindex", description=__doc__.splitlines()[0])
    ap.add_argument("bag", help="rosbag2 directory with one unfinished (or finished) .mcap file")
    args = ap.parse_args(argv)
    try:
        result = reindex(args.bag)
    except (BagError, OSError) as exc:
        print(f"awoisv-bag-reindex: {exc}", file=sys.stderr)
        return 2
    end = "-" if result.end_time_ns is None else f"{result.end_time_ns * 1e-9:.3f} s"
    print(f"awoisv-bag-reindex: {result.bag}: {result.messages} messages kept (last at {end}); "
          f"{result.stop_reason or 'file was complete'}; original kept as {result.kept_original.name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
