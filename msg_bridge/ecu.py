"""Receiving (ECU) side of the AWOISV link and a sender helper; no ROS dependency.

Counter rule (per frame ID): the first frame of an ID, at start and after a timeout, is
accepted with any counter value. After that a frame is accepted only if its counter is the
previous one + 1 (mod 16). A repeat (same counter) or a jump is counted as bad_counter and
dropped; the received value becomes the new reference, so after a jump the next frame in
sequence is accepted again (one lost frame thus costs its ID two cycles).

A wheel-angle set is committed only when all N SteerCmd_Axle frames carrying the same
counter value have been accepted within timeout_periods * period_s (the sender sends every
axle frame every cycle, so their counters run in step). The ECU is fresh while both the
last committed set and the last accepted DriveCmd are at most timeout_periods * period_s
old; otherwise it enters TIMEOUT_SAFE_STOP, holds the last committed angles and demands
standstill. It leaves that state as soon as both are fresh again: OK, or SAFE_STOP while
the last DriveCmd requests a safe stop.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass

import can
import numpy as np

from .codec import (
    ANGLE_TOLERANCE_RAD,
    COUNTER_MODULO,
    DEFAULT_MAX_STEER_RAD,
    ECU_TX_IDS,
    AwoisvCodec,
    AxleSteerCommand,
    ChecksumError,
    DriveCommand,
    EcuState,
    MalformedFrameError,
    UnknownFrameError,
    check_max_steer,
    check_n_axles,
    decode_frame,
)

_TIME_TOLERANCE_S = 1e-9  # float round-off allowed on the timeout boundary


@dataclass
class EcuCounters:
    """Frame counts since construction and entries into TIMEOUT_SAFE_STOP (timeouts).

    Every fed frame is counted in exactly one of the first seven fields.
    """

    accepted: int = 0
    bad_checksum: int = 0
    bad_counter: int = 0
    unknown_id: int = 0
    malformed: int = 0
    out_of_range: int = 0
    own_id_ignored: int = 0
    timeouts: int = 0


@dataclass(frozen=True, eq=False)
class EcuCommand:
    """What the ECU actuates: wheel angles [rad], speed [m/s], acceleration limit [m/s^2].

    wheel_angles holds 2N values, or None before the first committed set (keep the wheels
    where they are).
    """

    wheel_angles: np.ndarray | None
    speed_mps: float
    accel_limit_mps2: float
    safe_stop: bool


def _positive(field: str, value) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{field}: expected a number, got {value!r}") from None
    if not (math.isfinite(x) and x > 0.0):
        raise ValueError(f"{field} = {value!r} must be finite and > 0")
    return x


class SteeringEcu:
    """ECU model fed with received frames and monotonic timestamps t [s].

    Never raises on a bad frame: it is counted in `counters` and dropped.

    period_s: command period [s]; timeout_periods: allowed age of the last complete command,
    in periods; max_steer_rad: steering limit [rad] beyond which a command is rejected
    (out_of_range); safe_decel_mps2: deceleration [m/s^2] demanded in a safe stop.
    """

    def __init__(
        self,
        n_axles: int,
        period_s: float = 0.02,
        timeout_periods: int = 3,
        *,
        max_steer_rad: float = DEFAULT_MAX_STEER_RAD,
        safe_decel_mps2: float = 2.0,
    ):
        self.n_axles = check_n_axles(n_axles)
        self.period_s = _positive("period_s", period_s)
        if (
            isinstance(timeout_periods, bool)
            or not isinstance(timeout_periods, numbers.Integral)
            or timeout_periods < 1
        ):
            raise ValueError(f"timeout_periods: expected an integer >= 1, got {timeout_periods!r}")
        self.timeout_periods = int(timeout_periods)
        self.timeout_s = self.timeout_periods * self.period_s
        self.max_steer_rad = check_max_steer(max_steer_rad)
        self.safe_decel_mps2 = _positive("safe_decel_mps2", safe_decel_mps2)
        self._codec = AwoisvCodec(self.n_axles)
        self._counters = EcuCounters()
        self._state = EcuState.WAITING
        self._t: float | None = None
        self._last_counter: dict[int, int] = {}
        self._pending: dict[int, tuple[float, float]] = {}  # axle -> (left, right) [rad]
        self._pending_counter = 0
        self._pending_since = 0.0
        self._wheel_angles: np.ndarray | None = None
        self._drive: DriveCommand | None = None
        self._last_set_t: float | None = None
        self._last_drive_t: float | None = None

    @property
    def state(self) -> EcuState:
        """State as of the last feed/poll."""
        return self._state

    @property
    def wheel_angles(self) -> np.ndarray | None:
        """Last committed 2N wheel angles [rad] (read-only array), None before the first set."""
        return self._wheel_angles

    @property
    def drive(self) -> DriveCommand | None:
        """Last accepted DriveCmd, None before the first one."""
        return self._drive

    @property
    def counters(self) -> EcuCounters:
        """Snapshot of the frame and timeout counters."""
        return dataclasses.replace(self._counters)

    def feed(self, msg: can.Message, t: float) -> bool:
        """Process one received frame at time t [s]; True if it was accepted."""
        self._advance(t)
        accepted = self._handle(msg, t)
        self._update_state(t)
        return accepted

    def poll(self, t: float) -> EcuState:
        """Update the timeout supervision at time t [s] and return the state."""
        self._advance(t)
        return self._state

    def safe_command(self) -> EcuCommand:
        """Held wheel angles, speed reference 0, safe deceleration, safe-stop flag set."""
        return EcuCommand(self._wheel_angles, 0.0, self.safe_decel_mps2, True)

    def command(self) -> EcuCommand:
        """Command to actuate now: the latest accepted one in OK, else safe_command()."""
        if self._state is not EcuState.OK:
            return self.safe_command()
        drive = self._drive
        speed = drive.speed_mps if drive.drive_enable else 0.0
        return EcuCommand(self._wheel_angles, speed, drive.accel_limit_mps2, False)

    def status_message(self) -> can.Message:
        """EcuStatus heartbeat frame for the current state and counters."""
        c = self._counters
        return self._codec.encode_status(
            self._state,
            rejected_checksum=c.bad_checksum,
            rejected_counter=c.bad_counter,
            rejected_malformed=c.malformed + c.out_of_range,
            rejected_unknown=c.unknown_id,
            timeouts=c.timeouts,
        )

    def _advance(self, t: float) -> None:
        try:
            t = float(t)
        except (TypeError, ValueError):
            raise ValueError(f"t: expected a time in s, got {t!r}") from None
        if not math.isfinite(t):
            raise ValueError(f"t = {t} is not finite")
        if self._t is not None and t < self._t:
            raise ValueError(
                f"t = {t} s is earlier than the previous t = {self._t} s (must be monotonic)"
            )
        self._t = t
        self._update_state(t)

    def _fresh(self, t: float) -> bool:
        return (
            self._last_set_t is not None
            and self._last_drive_t is not None
            and t - self._last_set_t <= self.timeout_s + _TIME_TOLERANCE_S
            and t - self._last_drive_t <= self.timeout_s + _TIME_TOLERANCE_S
        )

    def _update_state(self, t: float) -> None:
        if self._fresh(t):
            self._state = EcuState.SAFE_STOP if self._drive.safe_stop else EcuState.OK
        elif self._state in (EcuState.OK, EcuState.SAFE_STOP):
            self._state = EcuState.TIMEOUT_SAFE_STOP
            self._counters.timeouts += 1
            self._last_counter.clear()
            self._pending = {}

    def _handle(self, msg: can.Message, t: float) -> bool:
        c = self._counters
        if (
            isinstance(msg, can.Message)
            and not msg.is_extended_id
            and msg.arbitration_id in ECU_TX_IDS
        ):
            c.own_id_ignored += 1
            return False
        try:
            frame = decode_frame(msg)
        except ChecksumError:
            c.bad_checksum += 1
            return False
        except UnknownFrameError:
            c.unknown_id += 1
            return False
        except MalformedFrameError:
            c.malformed += 1
            return False
        is_axle = isinstance(frame, AxleSteerCommand) and frame.axle <= self.n_axles
        if not (is_axle or isinstance(frame, DriveCommand)):
            c.unknown_id += 1  # SteerCmd for an axle this vehicle does not have
            return False
        if not self._counter_in_sequence(msg.arbitration_id, frame.counter):
            c.bad_counter += 1
            return False
        if is_axle:
            if (
                max(abs(frame.left_rad), abs(frame.right_rad))
                > self.max_steer_rad + ANGLE_TOLERANCE_RAD
            ):
                c.out_of_range += 1
                return False
            self._add_axle(frame, t)
        else:
            self._drive = frame
            self._last_drive_t = t
        c.accepted += 1
        return True

    def _counter_in_sequence(self, frame_id: int, counter: int) -> bool:
        previous = self._last_counter.get(frame_id)
        self._last_counter[frame_id] = counter
        return previous is None or counter == (previous + 1) % COUNTER_MODULO

    def _add_axle(self, frame: AxleSteerCommand, t: float) -> None:
        stale = t - self._pending_since > self.timeout_s + _TIME_TOLERANCE_S
        if not self._pending or frame.counter != self._pending_counter or stale:
            self._pending = {}
            self._pending_counter = frame.counter
            self._pending_since = t
        self._pending[frame.axle] = (frame.left_rad, frame.right_rad)
        if len(self._pending) == self.n_axles:
            angles = np.array(
                [a for axle in range(1, self.n_axles + 1) for a in self._pending[axle]]
            )
            angles.setflags(write=False)
            self._wheel_angles = angles
            self._last_set_t = t
            self._pending = {}


class SteeringCommandSender:
    """Encodes one control cycle (SteerCmd_Axle1..N, then DriveCmd) and sends it on a bus.

    send_timeout_s [s] bounds each bus.send so a full TX queue cannot hang the caller.
    """

    def __init__(
        self,
        bus: can.BusABC,
        n_axles: int,
        *,
        max_steer_rad: float = DEFAULT_MAX_STEER_RAD,
        send_timeout_s: float = 0.01,
    ):
        self.bus = bus
        self.codec = AwoisvCodec(n_axles, max_steer_rad)
        self.send_timeout_s = _positive("send_timeout_s", send_timeout_s)

    def send(
        self,
        wheel_angles,
        speed_mps: float,
        accel_limit_mps2: float,
        *,
        drive_enable: bool = True,
        safe_stop: bool = False,
    ) -> list[can.Message]:
        """Send 2N wheel angles [rad], speed [m/s], acceleration limit [m/s^2]; return the frames.

        Bad input raises ValueError before anything is sent. A bus failure raises can.CanError;
        the counters have advanced anyway, so the receiver drops the next frame of each unsent
        ID as a counter jump.
        """
        frames = self.codec.encode_cycle(
            wheel_angles, speed_mps, accel_limit_mps2, drive_enable, safe_stop
        )
        for frame in frames:
            self.bus.send(frame, timeout=self.send_timeout_s)
        return frames
