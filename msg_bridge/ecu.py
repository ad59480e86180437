"""Receiving (ECU) side of the AWOISV link and a sender helper; no ROS dependency.

Counter rule (per frame ID): the first frame of an ID after start is accepted with any
counter value. After that a frame is accepted only if its counter is the previous one + 1
(mod 16; with SecOC the 8-bit freshness, mod 256). A repeat (same counter) or a jump is
counted as bad_counter and dropped; the received value becomes the new reference, so after a
jump the next frame in sequence is accepted again (one lost frame costs its ID two cycles).
The references are kept through a timeout: a silent sender is not trusted again on its first
frame.

Faults (latched in state FAULT until reset() or a restart, safe command): the same counter
on `timeout_periods` consecutive frames of one ID (STUCK_COUNTER, a frozen or replaying
sender); one counter value with two different payloads within the timeout, or a counter
jump by more than 2 (one lost frame) less than half a period after the previous frame of its
ID (SECOND_SENDER, two senders on one ID); a MAC failure with SecOC (AUTHENTICATION).

A wheel-angle set is committed only when all N SteerCmd_Axle frames carrying the same
counter value have been accepted within timeout_periods * period_s (the sender sends every
axle frame every cycle, so their counters run in step). The ECU is fresh while both the
last committed set and the last accepted DriveCmd are at most timeout_periods * period_s
old; otherwise it enters TIMEOUT_SAFE_STOP, holds the angles it had and demands standstill.
It re-arms (OK, or SAFE_STOP while the last DriveCmd requests a safe stop) only after
`rearm_cycles` consecutive complete cycles without a counter error.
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
    COMMAND_IDS,
    COUNTER_MODULO,
    DEFAULT_MAX_STEER_RAD,
    ECU_TX_IDS,
    AuthenticationError,
    AwoisvCodec,
    AxleSteerCommand,
    ChecksumError,
    DriveCommand,
    EcuFault,
    EcuState,
    MalformedFrameError,
    UnknownFrameError,
    build_frame,
    check_max_steer,
    check_n_axles,
    decode_frame,
)
from .timeout import TIME_TOLERANCE_S as _TIME_TOLERANCE_S
from .timeout import CommandTimeout

_SECOC_COUNTER_MODULO = 256  # the SecOC frames' 8-bit truncated freshness value


@dataclass
class EcuCounters:
    """Frame counts since construction; timeouts and second_sender count events.

    Every fed frame is counted in exactly one of the first eight fields.
    """

    accepted: int = 0
    bad_checksum: int = 0
    bad_mac: int = 0
    bad_counter: int = 0
    unknown_id: int = 0
    malformed: int = 0
    out_of_range: int = 0
    own_id_ignored: int = 0
    timeouts: int = 0
    second_sender: int = 0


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


def _count(field: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise ValueError(f"{field}: expected an integer >= {minimum}, got {value!r}")
    return int(value)


class SteeringEcu:
    """ECU model fed with received frames and monotonic timestamps t [s].

    Never raises on a bad frame: it is counted in `counters` and dropped.

    period_s: command period [s]; timeout_periods: allowed age of the last complete command,
    in periods; rearm_cycles: consecutive complete cycles [cycles] needed to leave
    TIMEOUT_SAFE_STOP; max_steer_rad: steering limit [rad] beyond which a command is rejected
    (out_of_range); safe_decel_mps2: deceleration [m/s^2] of a safe stop and the least one used
    to stop on DriveEnable = 0 or SpeedRef = 0; security: a msg_bridge.secoc.SecOc for
    authenticated command frames (awoisv_secoc.dbc), None for awoisv.dbc.
    """

    def __init__(
        self,
        n_axles: int,
        period_s: float = 0.02,
        timeout_periods: int = 3,
        *,
        rearm_cycles: int = 5,
        max_steer_rad: float = DEFAULT_MAX_STEER_RAD,
        safe_decel_mps2: float = 2.0,
        security=None,
    ):
        self.n_axles = check_n_axles(n_axles)
        self.period_s = _positive("period_s", period_s)
        self.timeout_periods = _count("timeout_periods", timeout_periods, 1)
        self.timeout_s = self.timeout_periods * self.period_s
        self.rearm_cycles = _count("rearm_cycles", rearm_cycles, 1)
        self.max_steer_rad = check_max_steer(max_steer_rad)
        self.safe_decel_mps2 = _positive("safe_decel_mps2", safe_decel_mps2)
        self.security = security
        self._modulo = COUNTER_MODULO if security is None else _SECOC_COUNTER_MODULO
        self._codec = AwoisvCodec(self.n_axles)
        self._counters = EcuCounters()
        self._t: float | None = None
        self._timeout = CommandTimeout(self.timeout_s, self.rearm_cycles)
        self.reset()

    def reset(self) -> None:
        """Explicit reset (as a restart): clears a latched fault and all references -> WAITING."""
        self._timeout.reset()
        self._fault = EcuFault.NONE
        self._last: dict[int, tuple[int, float, bytes]] = {}  # id -> (counter, t [s], data)
        self._repeats: dict[int, int] = {}  # id -> consecutive repeats of its counter
        self._pending: dict[int, tuple[float, float]] = {}  # axle -> (left, right) [rad]
        self._pending_counter = 0
        self._pending_since = 0.0
        self._wheel_angles: np.ndarray | None = None
        self._held: np.ndarray | None = None  # angles held in TIMEOUT_SAFE_STOP / FAULT
        self._drive: DriveCommand | None = None
        self._last_set_t: float | None = None
        self._last_drive_t: float | None = None
        self._set_since_drive = False

    @property
    def state(self) -> EcuState:
        """State as of the last feed/poll."""
        return self._state

    @property
    def _state(self) -> EcuState:
        """FAULT while a fault is latched, else the command-timeout rule's state."""
        return EcuState.FAULT if self._fault is not EcuFault.NONE else self._timeout.state

    @property
    def fault(self) -> EcuFault:
        """Latched fault (NONE unless the state is FAULT)."""
        return self._fault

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
        """Snapshot of the frame, timeout and second-sender counters."""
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
        held = self._held if self._state in (EcuState.TIMEOUT_SAFE_STOP, EcuState.FAULT) else None
        return EcuCommand(
            held if held is not None else self._wheel_angles, 0.0, self.safe_decel_mps2, True
        )

    def command(self) -> EcuCommand:
        """Command to actuate now: the latest accepted one in OK, else safe_command().

        DriveEnable = 0 and SpeedRef = 0 stop the vehicle at least at safe_decel_mps2.
        """
        if self._state is not EcuState.OK:
            return self.safe_command()
        drive = self._drive
        if drive.drive_enable and drive.speed_mps != 0.0:
            return EcuCommand(self._wheel_angles, drive.speed_mps, drive.accel_limit_mps2, False)
        decel = max(drive.accel_limit_mps2, self.safe_decel_mps2)
        return EcuCommand(self._wheel_angles, 0.0, decel, False)

    def status_message(self) -> can.Message:
        """EcuStatus heartbeat frame for the current state, fault and counters."""
        c = self._counters
        return self._codec.encode_status(
            self._state,
            fault=self._fault,
            rejected_checksum=c.bad_checksum + c.bad_mac,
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

    def _latch(self, fault: EcuFault) -> None:
        if self._fault is EcuFault.NONE:
            if self._timeout.state is not EcuState.TIMEOUT_SAFE_STOP:
                self._held = self._wheel_angles
            self._fault = fault

    def _update_state(self, t: float) -> None:
        if self._fault is not EcuFault.NONE:
            return   # latched: only reset() leaves FAULT
        fresh = self._timeout.fresh(t, self._last_set_t, self._last_drive_t)
        if self._timeout.update(fresh, fresh and self._drive.safe_stop):   # lapsed just now
            self._counters.timeouts += 1
            self._held = self._wheel_angles
            self._pending = {}

    def _decode(self, msg: can.Message):
        if self.security is not None and msg.arbitration_id in COMMAND_IDS:
            signals, _ = self.security.verify(msg)  # the truncated freshness is the counter
            return build_frame(msg.arbitration_id, {**signals, "Counter": signals["Freshness"]})
        return decode_frame(msg)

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
            frame = self._decode(msg)
        except ChecksumError:
            c.bad_checksum += 1
            return False
        except UnknownFrameError:
            c.unknown_id += 1
            return False
        except MalformedFrameError:
            c.malformed += 1
            return False
        except AuthenticationError:
            c.bad_mac += 1
            self._latch(EcuFault.AUTHENTICATION)
            return False
        is_axle = isinstance(frame, AxleSteerCommand) and frame.axle <= self.n_axles
        if not (is_axle or isinstance(frame, DriveCommand)):
            c.unknown_id += 1  # SteerCmd for an axle this vehicle does not have
            return False
        if not self._counter_in_sequence(msg.arbitration_id, frame.counter, bytes(msg.data), t):
            c.bad_counter += 1
            self._timeout.break_run()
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
            if frame.drive_enable and not frame.safe_stop and frame.accel_limit_mps2 <= 0.0:
                c.out_of_range += 1  # an enabled drive that could never reach SpeedRef
                return False
            self._add_drive(frame, t)
        c.accepted += 1
        return True

    def _counter_in_sequence(self, frame_id: int, counter: int, data: bytes, t: float) -> bool:
        """Counter rule; latches STUCK_COUNTER or SECOND_SENDER (see the module docstring)."""
        previous = self._last.get(frame_id)
        self._last[frame_id] = (counter, t, data)
        if previous is None or counter == (previous[0] + 1) % self._modulo:
            self._repeats[frame_id] = 0
            return True
        prev_counter, prev_t, prev_data = previous
        age = t - prev_t
        ahead = (counter - prev_counter) % self._modulo  # a lost frame gives 2
        if counter == prev_counter and data != prev_data and age <= self.timeout_s:
            self._second_sender()
        elif ahead > 2 and age < 0.5 * self.period_s:
            self._second_sender()
        elif counter == prev_counter:
            self._repeats[frame_id] = self._repeats.get(frame_id, 0) + 1
            if self._repeats[frame_id] >= self.timeout_periods:
                self._latch(EcuFault.STUCK_COUNTER)
        return False

    def _second_sender(self) -> None:
        self._counters.second_sender += 1
        self._latch(EcuFault.SECOND_SENDER)

    def _add_drive(self, frame: DriveCommand, t: float) -> None:
        gap_ok = (
            self._last_drive_t is not None
            and t - self._last_drive_t <= self.timeout_s + _TIME_TOLERANCE_S
        )
        if self._set_since_drive:
            self._timeout.cycle(gap_ok)
        else:
            self._timeout.break_run()
        self._set_since_drive = False
        self._drive = frame
        self._last_drive_t = t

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
            self._set_since_drive = True
            self._pending = {}


class SteeringCommandSender:
    """Encodes one control cycle (SteerCmd_Axle1..N, then DriveCmd) and sends it on a bus.

    send_timeout_s [s] bounds each bus.send so a full TX queue cannot hang the caller;
    security: a msg_bridge.secoc.SecOc for authenticated command frames (None: awoisv.dbc).
    """

    def __init__(
        self,
        bus: can.BusABC,
        n_axles: int,
        *,
        max_steer_rad: float = DEFAULT_MAX_STEER_RAD,
        send_timeout_s: float = 0.01,
        security=None,
    ):
        self.bus = bus
        self.codec = AwoisvCodec(n_axles, max_steer_rad, security)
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
