"""Authenticated command frames in the style of AUTOSAR SecOC (``awoisv_secoc.dbc``); no ROS.

Layout of every command frame (SteerCmd_Axle<i>, DriveCmd), classic CAN, 8 bytes: bytes 0..3
the signals of awoisv.dbc at the same bits, byte 4 `Freshness` = the 8 low bits of a 64-bit
freshness value FV, bytes 5..7 `Mac` = the first 24 bits of AES-128-CMAC(key, frame ID as
2 bytes big-endian || bytes 0..3 || FV as 8 bytes big-endian). FV is kept per frame ID, starts
at 0 per session (sender and receiver start together) and rises by 1 on every transmission.

The receiver reconstructs FV from its last accepted value L: the candidate is the smallest
value > L whose low 8 bits match (so up to 255 lost frames are bridged), or L itself when the
low bits repeat (an exact repeat, left to the counter rule of ecu.py). Anything that fails
the MAC check raises AuthenticationError. ECU frames are not authenticated (see docs/can.md).
"""

from __future__ import annotations

import hmac
import secrets
import sys
from importlib import resources
from pathlib import Path

import can
import cantools
from cryptography.hazmat.primitives import cmac
from cryptography.hazmat.primitives.ciphers import algorithms

from .codec import (
    COMMAND_IDS,
    FRAME_LENGTH,
    AuthenticationError,
    MalformedFrameError,
    UnknownFrameError,
    signal_values_in_range,
)

SECOC_DB = cantools.database.load_string(
    resources.files(__package__).joinpath("awoisv_secoc.dbc").read_text(encoding="ascii"),
    database_format="dbc",
)
"""The SecOC variant of the DBC (cantools Database), loaded once at import."""

KEY_BYTES = 16            # AES-128
FRESHNESS_BITS = 8        # truncated freshness value carried in byte 4
MAC_BYTES = 3             # truncated MAC carried in bytes 5..7 (24 bits)
DATA_BYTES = 4            # authentic payload bytes 0..3
_FV_MODULO = 1 << FRESHNESS_BITS
_FV_BYTE = DATA_BYTES
SECURITY_MODES = ("none", "secoc")

_SPECS = {fid: SECOC_DB.get_message_by_frame_id(fid) for fid in COMMAND_IDS}


def _check_layout() -> None:
    """Freshness must be byte 4 and Mac bytes 5..7 of every command frame (protect relies on it)."""
    for spec in _SPECS.values():
        fresh, mac = spec.get_signal_by_name("Freshness"), spec.get_signal_by_name("Mac")
        if (fresh.start, fresh.length) != (8 * _FV_BYTE, 8) or (mac.start, mac.length) != (40, 24):
            raise ValueError(f"awoisv_secoc.dbc: {spec.name} must carry Freshness in byte 4, Mac in 5..7")


_check_layout()


def load_key(path: str | Path) -> bytes:
    """Read an AES-128 key file: one line of 32 hex digits. ValueError names the file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="ascii").strip()
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"can_key_file {path}: cannot read the key ({exc})") from None
    try:
        key = bytes.fromhex(text)
    except ValueError:
        key = b""
    if len(key) != KEY_BYTES:
        raise ValueError(
            f"can_key_file {path}: expected {2 * KEY_BYTES} hex digits (an AES-128 key), "
            f"e.g. from `python -m msg_bridge.secoc keygen FILE`"
        )
    return key


def write_key_file(path: str | Path) -> Path:
    """Write a fresh random key file (mode 0600) and return its path."""
    path = Path(path)
    path.touch(mode=0o600, exist_ok=False)
    path.write_text(secrets.token_hex(KEY_BYTES) + "\n", encoding="ascii")
    return path


def security_from_params(mode: str, key_file: str) -> SecOc | None:
    """SecOc for can_security 'secoc' (key from key_file), None for 'none'; ValueError otherwise."""
    if mode == "none":
        return None
    if mode != "secoc":
        raise ValueError(f"can_security: {mode!r} is not one of {', '.join(SECURITY_MODES)}")
    if not key_file:
        raise ValueError("can_key_file: can_security 'secoc' needs a key file")
    return SecOc(load_key(key_file))


class SecOc:
    """AES-128-CMAC authenticator of one session: next FV to send and last FV accepted, per ID."""

    def __init__(self, key: bytes) -> None:
        if not isinstance(key, bytes | bytearray) or len(key) != KEY_BYTES:
            raise ValueError(f"key: expected {KEY_BYTES} bytes (AES-128)")
        self._cipher = algorithms.AES(bytes(key))
        self._tx: dict[int, int] = {}
        self._rx: dict[int, int] = {}

    def mac(self, frame_id: int, data: bytes, fv: int) -> bytes:
        """Truncated MAC (3 bytes) of frame ID, authentic bytes 0..3 and freshness value fv."""
        c = cmac.CMAC(self._cipher)
        c.update(frame_id.to_bytes(2, "big") + bytes(data[:DATA_BYTES]) + fv.to_bytes(8, "big"))
        return c.finalize()[:MAC_BYTES]

    def protect(self, frame_id: int, signals: dict) -> bytearray:
        """8 data bytes of a command frame carrying `signals` (range-checked by the caller)."""
        spec = _SPECS[frame_id]
        fv = self._tx.get(frame_id, 0)
        data = bytearray(
            spec.encode({**signals, "Freshness": fv % _FV_MODULO, "Mac": 0}, strict=False)
        )
        data[_FV_BYTE + 1:] = self.mac(frame_id, data, fv)
        self._tx[frame_id] = fv + 1
        return data

    def verify(self, msg: can.Message) -> tuple[dict, int]:
        """Check a received command frame; return (decoded signals, FV).

        Raises UnknownFrameError (not a command ID), MalformedFrameError (frame type, DLC,
        signal range) or AuthenticationError (MAC). The last accepted FV advances on success.
        """
        if not isinstance(msg, can.Message):
            raise MalformedFrameError(f"expected can.Message, got {type(msg).__name__}")
        if msg.is_error_frame or msg.is_remote_frame or msg.is_fd:
            raise MalformedFrameError(
                f"frame 0x{msg.arbitration_id:X}: error, remote and CAN FD frames are not used"
            )
        fid = msg.arbitration_id
        if msg.is_extended_id or fid not in _SPECS:
            raise UnknownFrameError(f"frame ID 0x{fid:X} is not a SecOC command frame")
        spec = _SPECS[fid]
        data = bytes(msg.data)
        if msg.dlc != FRAME_LENGTH or len(data) != FRAME_LENGTH:
            raise MalformedFrameError(
                f"{spec.name}: DLC {msg.dlc} with {len(data)} data bytes, expected {FRAME_LENGTH}"
            )
        tfv, last = data[_FV_BYTE], self._rx.get(fid)
        if last is None:
            fv = tfv  # first frame of the session: FV < 256
        elif tfv == last % _FV_MODULO:
            fv = last  # repeat of the last accepted value
        else:
            fv = last - last % _FV_MODULO + tfv
            if fv <= last:
                fv += _FV_MODULO
        if not hmac.compare_digest(self.mac(fid, data, fv), data[_FV_BYTE + 1:]):
            raise AuthenticationError(f"{spec.name}: MAC does not match (freshness {fv})")
        self._rx[fid] = fv
        signals = spec.decode(data, decode_choices=False)
        signal_values_in_range(spec, signals)
        return signals, fv


def main(argv: list[str] | None = None) -> int:
    """`python -m msg_bridge.secoc keygen FILE`: write a new random key file (mode 0600)."""
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2 or argv[0] != "keygen":
        print("usage: python -m msg_bridge.secoc keygen FILE", file=sys.stderr)
        return 2
    try:
        print(write_key_file(argv[1]))
    except OSError as exc:
        print(f"keygen: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
