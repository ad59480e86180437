"""Encode and decode the AWOISV CAN frames defined in ``awoisv.dbc`` with cantools.

API angles are in rad (0 = straight ahead, positive = counter-clockwise seen from above);
the DBC carries degrees with a 0.01 deg LSB. Wheel-angle arrays hold 2N values ordered
axle 1 left, axle 1 right, axle 2 left, ... Every frame carries a 4-bit rolling counter
(per frame ID) and a CRC-8 checksum, see :func:`frame_checksum` and docs/can.md.
"""

from __future__ import annotations

import enum
import math
import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from importlib import resources
from typing import TYPE_CHECKING

import can
import cantools
import numpy as np
from crccheck.crc import Crc8Base, Crc8SaeJ1850
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from .secoc import SecOc

DB = cantools.database.load_string(
    resources.files(__package__).joinpath("awoisv.dbc").read_text(encoding="ascii"),
    database_format="dbc",
)
"""The loaded DBC (cantools Database), loaded once at import."""

MAX_AXLES = 8
FRAME_LENGTH = 8
COUNTER_MODULO = 16
DEFAULT_MAX_STEER_RAD = math.pi / 2
TRACKER_NODE = "Tracker"
ECU_NODE = "SteerEcu"

_STEER_CMD = tuple(DB.get_message_by_name(f"SteerCmd_Axle{i}") for i in range(1, MAX_AXLES + 1))
_STEER_FB = tuple(DB.get_message_by_name(f"SteerFb_Axle{i}") for i in range(1, MAX_AXLES + 1))
_DRIVE = DB.get_message_by_name("DriveCmd")
_STATUS = DB.get_message_by_name("EcuStatus")
_ANGLE_SIGNAL = _STEER_CMD[0].get_signal_by_name("LeftAngle")
_SPEED_SIGNAL = _DRIVE.get_signal_by_name("SpeedRef")
_ACCEL_SIGNAL = _DRIVE.get_signal_by_name("AccelLimit")

ANGLE_SIGNAL_LIMIT_RAD = math.radians(_ANGLE_SIGNAL.maximum)
"""Largest angle magnitude [rad] the angle signals can carry (DBC range, 100 deg)."""

ANGLE_RESOLUTION_RAD = math.radians(_ANGLE_SIGNAL.scale)
"""Angle LSB [rad] (0.01 deg)."""

SPEED_REF_LIMIT_MPS = float(_SPEED_SIGNAL.maximum)
"""Largest speed magnitude [m/s] DriveCmd.SpeedRef can carry (DBC range)."""

ACCEL_LIMIT_MAX_MPS2 = float(_ACCEL_SIGNAL.maximum)
"""Largest acceleration limit [m/s^2] DriveCmd.AccelLimit can carry (DBC range)."""

COMMAND_IDS = frozenset((*(m.frame_id for m in _STEER_CMD), _DRIVE.frame_id))
"""Frame IDs of the commands (SteerCmd_Axle1..8, DriveCmd)."""

TRACKER_TX_IDS = frozenset(m.frame_id for m in DB.messages if TRACKER_NODE in m.senders)
"""Frame IDs sent by the path tracker (SteerCmd_Axle1..8, DriveCmd)."""

ECU_TX_IDS = frozenset(m.frame_id for m in DB.messages if ECU_NODE in m.senders)
"""Frame IDs sent by the ECU (SteerFb_Axle1..8, EcuStatus)."""

ANGLE_TOLERANCE_RAD = 1e-9
"""Float round-off [rad] accepted beyond an angle limit; such values are snapped to it."""

_COUNT_MAX = 255  # EcuStatus rejection/timeout counts saturate here
CHECKSUM_BYTE = FRAME_LENGTH - 1


def _check_checksum_layout(db: cantools.database.can.Database) -> None:
    """Every frame must carry Checksum as its last byte (frame_checksum and the encoder rely on it)."""
    for message in db.messages:
        sig = message.get_signal_by_name("Checksum")
        if (sig.start, sig.length, sig.byte_order) != (8 * CHECKSUM_BYTE, 8, "little_endian"):
            raise ValueError(f"awoisv.dbc: {message.name}.Checksum must be byte {CHECKSUM_BYTE}")


_check_checksum_layout(DB)


class FrameError(ValueError):
    """A received frame cannot be used; subclasses give the reason."""


class UnknownFrameError(FrameError):
    """Frame ID not in the DBC (or an extended 29-bit ID)."""


class MalformedFrameError(FrameError):
    """Wrong DLC, error/remote/CAN FD frame, or a signal outside its DBC range."""


class ChecksumError(FrameError):
    """Checksum byte does not match the CRC of the frame."""


class AuthenticationError(FrameError):
    """The MAC of an authenticated (SecOC) command frame does not match: forged, replayed or
    sent with another key."""


class EcuState(enum.IntEnum):
    """ECU state as carried in EcuStatus.EcuState."""

    WAITING = 0
    OK = 1
    SAFE_STOP = 2
    TIMEOUT_SAFE_STOP = 3
    FAULT = 4


class EcuFault(enum.IntEnum):
    """Cause of a latched FAULT as carried in EcuStatus.FaultCode (NONE outside FAULT)."""

    NONE = 0
    STUCK_COUNTER = 1
    SECOND_SENDER = 2
    AUTHENTICATION = 3


@dataclass(frozen=True)
class AxleSteerCommand:
    """Decoded SteerCmd_Axle<axle>: commanded wheel angles [rad]; axle is 1-based."""

    axle: int
    left_rad: float
    right_rad: float
    counter: int


@dataclass(frozen=True)
class DriveCommand:
    """Decoded DriveCmd: speed reference [m/s], acceleration limit [m/s^2], mode bits."""

    speed_mps: float
    accel_limit_mps2: float
    drive_enable: bool
    safe_stop: bool
    counter: int


@dataclass(frozen=True)
class AxleSteerFeedback:
    """Decoded SteerFb_Axle<axle>: measured wheel angles [rad] and status bits."""

    axle: int
    left_rad: float
    right_rad: float
    left_fault: bool
    right_fault: bool
    at_target: bool
    counter: int


@dataclass(frozen=True)
class EcuStatus:
    """Decoded EcuStatus heartbeat; counts are frames (timeouts: events), saturating at 255."""

    state: EcuState
    fault: EcuFault
    rejected_checksum: int
    rejected_counter: int
    rejected_malformed: int
    rejected_unknown: int
    timeouts: int
    counter: int


Frame = AxleSteerCommand | DriveCommand | AxleSteerFeedback | EcuStatus


class _Crc8SaeJ1850Register(Crc8Base):
    """CRC-8/SAE-J1850's polynomial from a zero register without output XOR: its value for one
    byte b is the lookup-table entry of b."""

    _poly = Crc8SaeJ1850._poly
    _initvalue = 0x00
    _xor_output = 0x00


# Byte-wise lookup table of CRC-8/SAE-J1850 (crccheck's bit-serial loop costs about 12 us per
# frame here, the table 1 us; test_can_codec checks both agree).
_CRC8_TABLE = tuple(_Crc8SaeJ1850Register.calc(bytes([b])) for b in range(256))


def frame_checksum(frame_id: int, payload: bytes) -> int:
    """Checksum byte (byte 7) of a frame: CRC-8/SAE-J1850 over ID and payload bytes 0..6.

    CRC-8/SAE-J1850: poly 0x1D, init 0xFF, xorout 0xFF, no reflection. Input: the 11-bit
    frame ID as 2 bytes big-endian, then payload bytes 0..6.
    """
    if not 0 <= frame_id <= 0x7FF:
        raise ValueError(f"frame_id: 0x{frame_id:X} is not an 11-bit ID")
    if len(payload) < FRAME_LENGTH - 1:
        raise ValueError(f"payload: need at least {FRAME_LENGTH - 1} bytes, got {len(payload)}")
    crc, table = Crc8SaeJ1850._initvalue, _CRC8_TABLE
    for byte in (frame_id >> 8, frame_id & 0xFF, *bytes(payload[: FRAME_LENGTH - 1])):
        crc = table[crc ^ byte]
    return crc ^ Crc8SaeJ1850._xor_output


def _wheel_label(index: int) -> str:
    return f"axle {index // 2 + 1} {'left' if index % 2 == 0 else 'right'}"


def _as_vector(field: str, values: ArrayLike, length: int | None = None) -> np.ndarray:
    """Copy of values as a 1-D float array, of the given length if one is given."""
    try:
        vec = np.array(values, dtype=float, ndmin=1)
    except (TypeError, ValueError):
        raise ValueError(f"{field}: expected a sequence of numbers, got {values!r}") from None
    if vec.ndim != 1 or (length is not None and vec.shape[0] != length):
        want = f"({length},)" if length is not None else "a 1-D array"
        raise ValueError(f"{field}: expected shape {want}, got {vec.shape}")
    return vec


def _as_flags(field: str, values: Sequence[bool] | None, length: int) -> list[bool]:
    if values is None:
        return [False] * length
    try:
        flags = [bool(v) for v in values]
    except TypeError:
        raise ValueError(
            f"{field}: expected a sequence of {length} flags, got {values!r}"
        ) from None
    if len(flags) != length:
        raise ValueError(f"{field}: expected {length} flags, got {len(flags)}")
    return flags


def _check_finite_angles(field: str, angles) -> None:
    for i, a in enumerate(angles):
        if not math.isfinite(a):
            raise ValueError(f"{field}[{i}] ({_wheel_label(i)}) = {a} is not finite")


def _angle_values(field: str, values: ArrayLike, length: int) -> list[float]:
    """`length` angles as a list of floats: a plain 1-D float64 array or a list/tuple of Python
    floats directly (numpy's per-call cost on eight values is a large part of a cold 50 Hz
    cycle), anything else (other dtypes, ndarray subclasses, numpy scalars) through _as_vector
    and its checks."""
    if type(values) is np.ndarray and values.ndim == 1 and values.dtype == np.float64:
        angles = values.tolist()
    elif isinstance(values, (list, tuple)) and all(type(v) is float for v in values):
        angles = list(values)
    else:
        return _as_vector(field, values, length).tolist()
    if len(angles) != length:
        raise ValueError(f"{field}: expected shape ({length},), got ({len(angles)},)")
    return angles


def _angles_to_deg(field: str, angles: list[float], limit_rad: float) -> list[float]:
    """Validate angles [rad] against +-limit_rad and return them in deg for the DBC."""
    _check_finite_angles(field, angles)
    limit_deg, bound = math.degrees(limit_rad), limit_rad + ANGLE_TOLERANCE_RAD
    for i, a in enumerate(angles):
        if abs(a) > bound:
            raise ValueError(
                f"{field}[{i}] ({_wheel_label(i)}) = {a:.6g} rad "
                f"({math.degrees(a):.6g} deg) outside +-{limit_rad:.6g} rad "
                f"({limit_deg:.6g} deg)"
            )
    return [min(max(math.degrees(a), -limit_deg), limit_deg) for a in angles]


def _scalar_in_signal_range(field: str, value: float, signal: cantools.database.can.Signal, unit: str) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{field}: expected a number, got {value!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{field} = {x} is not finite")
    if not signal.minimum <= x <= signal.maximum:
        raise ValueError(f"{field} = {x:.6g} {unit} outside [{signal.minimum}, {signal.maximum}]")
    return x


def _check_count(field: str, value: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < 0:
        raise ValueError(f"{field}: expected a non-negative integer, got {value!r}")
    return min(int(value), _COUNT_MAX)


def check_n_axles(n_axles: int) -> int:
    """Validate an axle count (1..8) and return it as int."""
    if isinstance(n_axles, bool) or not isinstance(n_axles, numbers.Integral):
        raise ValueError(f"n_axles: expected an integer, got {n_axles!r}")
    if not 1 <= n_axles <= MAX_AXLES:
        raise ValueError(f"n_axles = {n_axles} outside [1, {MAX_AXLES}]")
    return int(n_axles)


def check_max_steer(max_steer_rad: float) -> float:
    """Validate a steering limit [rad]: finite, > 0 and within the DBC angle range."""
    try:
        x = float(max_steer_rad)
    except (TypeError, ValueError):
        raise ValueError(f"max_steer_rad: expected a number, got {max_steer_rad!r}") from None
    if not (math.isfinite(x) and 0.0 < x <= ANGLE_SIGNAL_LIMIT_RAD):
        raise ValueError(
            f"max_steer_rad = {max_steer_rad!r} outside (0, {ANGLE_SIGNAL_LIMIT_RAD:.6g}]"
        )
    return x


def clamp_wheel_angles(
    wheel_angles: ArrayLike, max_steer_rad: float = DEFAULT_MAX_STEER_RAD
) -> tuple[np.ndarray, bool]:
    """Clamp wheel angles [rad] to +-max_steer_rad.

    Returns (clamped copy, True if any value was changed). NaN/Inf are not clamped but
    raise ValueError, because no physical angle can stand in for them.
    """
    limit = check_max_steer(max_steer_rad)
    angles = _as_vector("wheel_angles", wheel_angles)
    _check_finite_angles("wheel_angles", angles)
    clamped = np.clip(angles, -limit, limit)
    return clamped, bool(np.any(clamped != angles))


def signal_values_in_range(spec: cantools.database.can.Message, signals: dict) -> None:
    for sig in spec.signals:
        value = signals[sig.name]
        half_lsb = 0.5 * sig.scale
        if not sig.minimum - half_lsb <= value <= sig.maximum + half_lsb:
            raise MalformedFrameError(
                f"{spec.name}.{sig.name} = {value} outside [{sig.minimum}, {sig.maximum}]"
            )


def _steer_cmd_builder(axle: int) -> Callable[[dict], Frame]:
    return lambda s: AxleSteerCommand(
        axle, math.radians(s["LeftAngle"]), math.radians(s["RightAngle"]), int(s["Counter"])
    )


def _steer_fb_builder(axle: int) -> Callable[[dict], Frame]:
    return lambda s: AxleSteerFeedback(
        axle,
        math.radians(s["LeftAngle"]),
        math.radians(s["RightAngle"]),
        bool(s["LeftFault"]),
        bool(s["RightFault"]),
        bool(s["AtTarget"]),
        int(s["Counter"]),
    )


def _drive_builder(s: dict) -> Frame:
    return DriveCommand(
        float(s["SpeedRef"]),
        float(s["AccelLimit"]),
        bool(s["DriveEnable"]),
        bool(s["SafeStopReq"]),
        int(s["Counter"]),
    )


def _status_builder(s: dict) -> Frame:
    return EcuStatus(
        EcuState(int(s["EcuState"])),
        EcuFault(int(s["FaultCode"])),
        int(s["RejChecksum"]),
        int(s["RejCounter"]),
        int(s["RejMalformed"]),
        int(s["RejUnknown"]),
        int(s["Timeouts"]),
        int(s["Counter"]),
    )


_BUILDERS: dict[int, Callable[[dict], Frame]] = {
    **{m.frame_id: _steer_cmd_builder(i) for i, m in enumerate(_STEER_CMD, start=1)},
    **{m.frame_id: _steer_fb_builder(i) for i, m in enumerate(_STEER_FB, start=1)},
    _DRIVE.frame_id: _drive_builder,
    _STATUS.frame_id: _status_builder,
}


def decode_frame(msg: can.Message) -> Frame:
    """Check and decode any AWOISV frame into its typed result.

    Raises UnknownFrameError, MalformedFrameError or ChecksumError (all ValueError).
    The rolling counter is returned, not checked: that needs receiver state (see ecu.py).
    """
    if not isinstance(msg, can.Message):
        raise MalformedFrameError(f"expected can.Message, got {type(msg).__name__}")
    if msg.is_error_frame or msg.is_remote_frame or msg.is_fd:
        raise MalformedFrameError(
            f"frame 0x{msg.arbitration_id:X}: error, remote and CAN FD frames are not used"
        )
    if msg.is_extended_id or msg.arbitration_id not in _BUILDERS:
        kind = "extended" if msg.is_extended_id else "standard"
        raise UnknownFrameError(f"{kind} frame ID 0x{msg.arbitration_id:X} is not in the DBC")
    spec = DB.get_message_by_frame_id(msg.arbitration_id)
    data = bytes(msg.data)
    if msg.dlc != FRAME_LENGTH or len(data) != FRAME_LENGTH:
        raise MalformedFrameError(
            f"{spec.name}: DLC {msg.dlc} with {len(data)} data bytes, expected {FRAME_LENGTH}"
        )
    signals = spec.decode(data, decode_choices=False)
    expected = frame_checksum(spec.frame_id, data)
    if signals["Checksum"] != expected:
        raise ChecksumError(
            f"{spec.name}: checksum 0x{signals['Checksum']:02X}, expected 0x{expected:02X}"
        )
    signal_values_in_range(spec, signals)
    return _BUILDERS[spec.frame_id](signals)


def build_frame(frame_id: int, signals: dict) -> Frame:
    """Typed frame of a known ID from its decoded signal values (no checks)."""
    return _BUILDERS[frame_id](signals)


def decode_feedback(msg: can.Message) -> AxleSteerFeedback:
    """Decode a SteerFb_Axle<i> frame (measured angles in rad); FrameError for anything else."""
    frame = decode_frame(msg)
    if not isinstance(frame, AxleSteerFeedback):
        raise UnknownFrameError(f"frame 0x{msg.arbitration_id:X} is not a SteerFb_Axle frame")
    return frame


class AwoisvCodec:
    """Frame encoder for an n-axle vehicle, keeping one 4-bit rolling counter per frame ID.

    Every encode method validates all its inputs before touching a counter, so a
    ValueError leaves the counters unchanged and yields no frame. With `security` (a
    msg_bridge.secoc.SecOc) the command frames take the authenticated layout of
    awoisv_secoc.dbc (freshness value and MAC instead of counter and checksum).
    """

    def __init__(
        self, n_axles: int = 4, max_steer_rad: float = DEFAULT_MAX_STEER_RAD, security: SecOc | None = None
    ) -> None:
        self.n_axles = check_n_axles(n_axles)
        self.max_steer_rad = check_max_steer(max_steer_rad)
        self.security = security
        self._counters: dict[int, int] = {}

    def next_counter(self, frame_id: int) -> int:
        """Counter value the next frame with this ID will carry (0..15)."""
        return self._counters.get(frame_id, 0)

    def _frame(self, spec: cantools.database.can.Message, signals: dict) -> can.Message:
        frame_id = spec.frame_id
        if self.security is not None and frame_id in COMMAND_IDS:
            return can.Message(
                arbitration_id=frame_id,
                is_extended_id=False,
                dlc=FRAME_LENGTH,
                data=self.security.protect(frame_id, signals),
            )
        counter = self.next_counter(frame_id)
        values = {**signals, "Counter": counter, "Checksum": 0}
        # Every signal value was range-checked by the encode_* method: cantools' own check
        # (strict) would double the cost of the 50 Hz cycle. The checksum goes into the last byte.
        data = bytearray(spec.encode(values, strict=False))
        data[CHECKSUM_BYTE] = frame_checksum(frame_id, data)
        self._counters[frame_id] = (counter + 1) % COUNTER_MODULO
        return can.Message(
            arbitration_id=frame_id, is_extended_id=False, dlc=FRAME_LENGTH, data=data
        )

    def _steer_signals(self, wheel_angles: ArrayLike) -> list[dict]:
        angles = _angle_values("wheel_angles", wheel_angles, 2 * self.n_axles)
        deg = _angles_to_deg("wheel_angles", angles, self.max_steer_rad)
        return [
            {"LeftAngle": deg[2 * k], "RightAngle": deg[2 * k + 1]} for k in range(self.n_axles)
        ]

    @staticmethod
    def _drive_signals(speed_mps: float, accel_limit_mps2: float, drive_enable: bool, safe_stop: bool) -> dict:
        return {
            "SpeedRef": _scalar_in_signal_range("speed_mps", speed_mps, _SPEED_SIGNAL, "m/s"),
            "AccelLimit": _scalar_in_signal_range(
                "accel_limit_mps2", accel_limit_mps2, _ACCEL_SIGNAL, "m/s^2"
            ),
            "DriveEnable": int(bool(drive_enable)),
            "SafeStopReq": int(bool(safe_stop)),
        }

    def encode_steering(self, wheel_angles: ArrayLike) -> list[can.Message]:
        """SteerCmd_Axle1..N frames for 2N wheel angles [rad] within +-max_steer_rad."""
        return [
            self._frame(_STEER_CMD[k], s) for k, s in enumerate(self._steer_signals(wheel_angles))
        ]

    def encode_drive(
        self,
        speed_mps: float,
        accel_limit_mps2: float,
        drive_enable: bool = True,
        safe_stop: bool = False,
    ) -> can.Message:
        """DriveCmd frame: speed [m/s] in [-20, 20], acceleration limit [m/s^2] in [0, 10]."""
        return self._frame(
            _DRIVE, self._drive_signals(speed_mps, accel_limit_mps2, drive_enable, safe_stop)
        )

    def encode_cycle(
        self,
        wheel_angles: ArrayLike,
        speed_mps: float,
        accel_limit_mps2: float,
        drive_enable: bool = True,
        safe_stop: bool = False,
    ) -> list[can.Message]:
        """One control cycle: SteerCmd_Axle1..N then DriveCmd; all inputs checked first."""
        steer = self._steer_signals(wheel_angles)
        drive = self._drive_signals(speed_mps, accel_limit_mps2, drive_enable, safe_stop)
        frames = [self._frame(_STEER_CMD[k], s) for k, s in enumerate(steer)]
        frames.append(self._frame(_DRIVE, drive))
        return frames

    def encode_feedback(
        self,
        wheel_angles: ArrayLike,
        faults: Sequence[bool] | None = None,
        at_target: Sequence[bool] | None = None,
    ) -> list[can.Message]:
        """SteerFb_Axle1..N frames (ECU side) for 2N measured angles [rad] within the DBC range.

        faults: 2N actuator fault flags in wheel order; at_target: N per-axle flags
        (both default to all False).
        """
        angles = _angle_values("wheel_angles", wheel_angles, 2 * self.n_axles)
        deg = _angles_to_deg("wheel_angles", angles, ANGLE_SIGNAL_LIMIT_RAD)
        fault_flags = _as_flags("faults", faults, 2 * self.n_axles)
        target_flags = _as_flags("at_target", at_target, self.n_axles)
        return [
            self._frame(
                _STEER_FB[k],
                {
                    "LeftAngle": deg[2 * k],
                    "RightAngle": deg[2 * k + 1],
                    "LeftFault": int(fault_flags[2 * k]),
                    "RightFault": int(fault_flags[2 * k + 1]),
                    "AtTarget": int(target_flags[k]),
                },
            )
            for k in range(self.n_axles)
        ]

    def encode_status(
        self,
        state: EcuState,
        *,
        fault: EcuFault = EcuFault.NONE,
        rejected_checksum: int = 0,
        rejected_counter: int = 0,
        rejected_malformed: int = 0,
        rejected_unknown: int = 0,
        timeouts: int = 0,
    ) -> can.Message:
        """EcuStatus heartbeat (ECU side); counts are non-negative integers, saturated at 255."""
        try:
            state = EcuState(state)
        except ValueError:
            raise ValueError(f"state: {state!r} is not an EcuState") from None
        try:
            fault = EcuFault(fault)
        except ValueError:
            raise ValueError(f"fault: {fault!r} is not an EcuFault") from None
        return self._frame(
            _STATUS,
            {
                "EcuState": int(state),
                "FaultCode": int(fault),
                "RejChecksum": _check_count("rejected_checksum", rejected_checksum),
                "RejCounter": _check_count("rejected_counter", rejected_counter),
                "RejMalformed": _check_count("rejected_malformed", rejected_malformed),
                "RejUnknown": _check_count("rejected_unknown", rejected_unknown),
                "Timeouts": _check_count("timeouts", timeouts),
            },
        )
