"""can_bridge: wheel-angle and speed commands -> CAN frames (msg_bridge DBC) on a python-can bus.

Each /awoisv/wheel_cmd is sent at once as one cycle (SteerCmd_Axle1..N, DriveCmd) with the
latest speed command; a speed command older than the watchdog window, or no fresh wheel command
for `watchdog_periods` periods, makes the bridge send the held angles with SafeStopReq set (ERROR
diagnostic), one cycle per period, until `rearm_periods` fresh commands have come in a row (the
first ones are answered with that SafeStopReq cycle too, so intermittent input cannot flicker drive
cycles through the safe stop; a trip within `rearm_window` of the last recovery doubles the run,
up to `rearm_max_periods`: watchdog.RearmGate). A wheel command already older
than the window when it arrives, or stamped outside the watchdog's stamp window, is never driven on
(counted in stale_refused): late commands do not interleave drive cycles with the SafeStopReq ones.
A command the DBC cannot carry (speed beyond SpeedRef's range, an acceleration limit beyond
AccelLimit's, angles beyond the steering limit) is replaced by a SafeStopReq cycle with the held
angles (ERROR diagnostic), at the same rate. ECU
heartbeats (EcuStatus) read back from the bus are reported on /diagnostics; at most
`max_rx_frames` frames are read per period, so a bus flood cannot starve the command cycle (the
flood is reported). In real-time mode the bridge records the latency from the command's stamp
(the odometry stamp it was computed from) to the end of the DriveCmd send.
"""
from __future__ import annotations

import json
import time
from pathlib import Path

import can
import numpy as np
from rclpy.node import Node

from msg_bridge import (
    ACCEL_LIMIT_MAX_MPS2,
    ECU_TX_IDS,
    EcuStatus,
    FrameError,
    SteeringCommandSender,
    clamp_wheel_angles,
    decode_frame,
    open_bus,
)
from msg_bridge.bus import SUPPORTED_INTERFACES
from msg_bridge.secoc import SECURITY_MODES, security_from_params

from ..config_check import Limit
from ..vehicle import VEHICLE_FILE, VehicleParams
from . import conversions as cv
from . import faults, qos
from .diagnostics import ERROR, OK, WARN, DiagnosticReporter
from .params import REARM_ESCALATION_PARAMS, Param, config_path, declare, one_of, positive, rearm_gate
from .runtime import main_for
from .sample_log import receive_log
from .watchdog import DropCounter, FreshnessWatchdog

PARAMS = (
    Param("vehicle_file", "", "-", "vehicle YAML ('' = config/vehicle_4axle.yaml)",
          default_file="config/vehicle_4axle.yaml"),
    Param("can_interface", "virtual", "-", "python-can interface: virtual | socketcan | udp_multicast",
          one_of(*SUPPORTED_INTERFACES), " | ".join(SUPPORTED_INTERFACES)),
    Param("can_channel", "awoisv", "-", "bus channel: virtual name, socketcan device (vcan0) or IPv4 group"),
    Param("can_bitrate", 500000, "bit/s", "nominal bit rate", positive, "> 0"),
    Param("control_period", 0.02, "s", "command period (watchdog time base)", positive, "> 0"),
    Param("watchdog_periods", 3, "periods", "commands older than this -> SafeStopReq + ERROR", positive, "> 0"),
    Param("rearm_periods", 5, "periods", "after a stale trip: fresh wheel commands in a row before driving "
          "again (SafeStopReq with the held angles until then)", positive, "> 0", Limit("periods", 1, 1000)),
    *REARM_ESCALATION_PARAMS,
    Param("safe_deceleration", 2.0, "m/s^2", "AccelLimit sent with a bridge-initiated safe stop",
          lambda x: 0 < x <= ACCEL_LIMIT_MAX_MPS2, f"in (0, {ACCEL_LIMIT_MAX_MPS2:g}] (DBC AccelLimit range)"),
    Param("can_security", "none", "-", "command frames: none (awoisv.dbc) | secoc (awoisv_secoc.dbc, MAC)",
          one_of(*SECURITY_MODES), " | ".join(SECURITY_MODES)),
    Param("can_key_file", "", "-", "AES-128 key file (32 hex digits) for can_security secoc"),
    Param("max_rx_frames", 64, "frames", "bus frames read per period at most (a flood beyond is reported)",
          positive, "> 0"),
    Param("send_timeout", 0.01, "s", "bound on each bus.send", positive, "> 0"),
    Param("stats_file", "", "-", "write latency samples (JSON) here at shutdown ('' = off)"),
    Param("diagnostics_period", 0.5, "s", "period of the /diagnostics status", positive, "> 0"),
)


class CanBridgeNode(Node):
    def __init__(self, **kwargs):
        super().__init__("can_bridge", **kwargs)
        self.p = p = declare(self, PARAMS)
        vehicle = VehicleParams.from_yaml(config_path(p["vehicle_file"], VEHICLE_FILE))
        self.names = cv.wheel_joint_names(vehicle.n_axles)
        security = security_from_params(p["can_security"], p["can_key_file"])
        self.steer_max = vehicle.steer_max
        # socketcan filters in the kernel: only the ECU's IDs reach Python
        filters = ([{"can_id": i, "can_mask": 0x7FF, "extended": False} for i in sorted(ECU_TX_IDS)]
                   if p["can_interface"] == "socketcan" else None)
        self.bus = faults.wrap_bus(self, open_bus(p["can_interface"], p["can_channel"], p["can_bitrate"],
                                                  can_filters=filters))
        self.sender = SteeringCommandSender(self.bus, vehicle.n_axles, max_steer_rad=vehicle.steer_max,
                                            send_timeout_s=p["send_timeout"], security=security)
        self.timeout_ns = int(p["watchdog_periods"] * p["control_period"] * 1e9)
        self.sim_time = self.get_parameter("use_sim_time").value
        self.speed = None           # (stamp_ns, SpeedCommand)
        self.last_angles: np.ndarray | None = None   # rad, of the last cycle sent
        self.held_angles: np.ndarray | None = None   # rad, of the first command (clamped): held if none was sent
        self.stale_refused = 0    # wheel commands not driven on: stamp refused, too old, or watchdog tripped
        self.cycles = self.safe_cycles = self.send_errors = self.refused = 0
        self.rx_frames = self.rx_ignored = self.rx_bound_hits = 0
        self._error = ""          # since the last tick: why a command was refused (ERROR)
        self._flood = False       # since the last tick: the receive bound was hit
        # real time with a stats file: (command stamp, stamp -> sent) in ns, bounded (sample_log)
        self.latency_ns = receive_log(p["stats_file"], self.sim_time)   # (stamp, last frame sent - stamp)
        self.receive_log = receive_log(p["stats_file"], self.sim_time)  # (stamp, wheel_cmd received)
        self.ecu: EcuStatus | None = None
        self.ecu_frames = 0
        self.drops = DropCounter()
        self._last_drop = ""
        self.watchdog = FreshnessWatchdog(("wheel_cmd",), p["control_period"], p["watchdog_periods"])
        self.rearm = rearm_gate(p)
        self.diag = DiagnosticReporter(self, "can", p["diagnostics_period"])
        qos.subscription(self, qos.WHEEL_CMD, self._on_wheels)
        qos.subscription(self, qos.SPEED_CMD, self._on_speed)
        self.create_timer(p["control_period"], self._tick)
        self.get_logger().info(f"CAN {p['can_interface']}:{p['can_channel']}")

    def _drop(self, reason: str, detail: str) -> None:
        if self.drops.drop(reason):
            self.get_logger().warning(f"dropped message ({reason}, {self.drops.counts[reason]} so far): {detail}")
        self._last_drop = reason

    def _on_speed(self, msg) -> None:
        try:
            self.speed = (cv.ns_from_stamp(msg.header.stamp), cv.speed_from_msg(msg))
        except cv.MalformedMessage as exc:
            self._drop("malformed speed_cmd", str(exc))

    def _transmit(self, angles, speed: float, accel: float, safe_stop: bool) -> bool:
        """Send one cycle; False on a bus error (counted). ValueError: not encodable, nothing sent."""
        try:
            self.sender.send(angles, speed, accel, drive_enable=True, safe_stop=safe_stop)
        except can.CanError as exc:
            self.send_errors += 1
            self._last_drop = "CAN send error"
            self.get_logger().error(f"CAN send failed: {exc}")
            return False
        self.cycles += 1
        self.safe_cycles += int(safe_stop)
        self.last_angles = np.asarray(angles, dtype=float)
        return True

    def _send(self, angles, speed: float, accel: float, safe_stop: bool) -> bool:
        try:
            return self._transmit(angles, speed, accel, safe_stop)
        except ValueError as exc:
            return self._refuse(angles, f"not encodable: {exc}")

    def _refuse(self, angles, reason: str) -> bool:
        """Send a SafeStopReq cycle with the held angles instead of a command the link cannot carry."""
        self.refused += 1
        self._error = reason
        if self.drops.drop("command refused"):
            self.get_logger().error(f"command refused ({self.drops.counts['command refused']} so far), "
                                    f"sending SafeStopReq: {reason}")
        try:
            held = self.last_angles if self.last_angles is not None else clamp_wheel_angles(angles, self.steer_max)[0]
            return self._transmit(held, 0.0, self.p["safe_deceleration"], True)
        except ValueError as exc:   # not reachable: angles were checked finite, safe_deceleration at start
            self.get_logger().error(f"SafeStopReq not encodable: {exc}")
            return False

    def _on_wheels(self, msg) -> None:
        received_ns = time.time_ns()
        try:
            angles = cv.joint_positions(msg, self.names)[0]
        except cv.MalformedMessage as exc:
            self._drop("malformed wheel_cmd", str(exc))
            return
        stamp_ns = cv.ns_from_stamp(msg.header.stamp)
        now = self._now()
        self.watchdog.arm(now)   # a first command that is refused still starts the watchdog
        if self.held_angles is None:
            self.held_angles = clamp_wheel_angles(angles, self.steer_max)[0]
        refusal = self.watchdog.admit("wheel_cmd", stamp_ns * 1e-9, now)
        if not refusal and self.watchdog.too_old(stamp_ns * 1e-9, now):
            refusal = f"wheel_cmd {now - stamp_ns * 1e-9:.3f} s old (watchdog {self.watchdog.timeout:.3f} s)"
        if refusal:   # not driven on: while no fresh command comes the tick sends SafeStopReq per period
            self.stale_refused += 1
            self._drop("wheel_cmd not driven on", refusal)
            return
        if not self.rearm.admit(now):   # intermittent input must not flicker drive cycles through the safe stop
            self._send(self.last_angles if self.last_angles is not None else self.held_angles,
                       0.0, self.p["safe_deceleration"], True)
            return
        if self.receive_log is not None:
            self.receive_log.add(stamp_ns, received_ns)
        if self.speed is not None and abs(stamp_ns - self.speed[0]) <= self.timeout_ns:
            cmd = self.speed[1]
            sent = self._send(angles, cmd.speed, cmd.accel_limit, cmd.safe_stop)
        else:
            self._last_drop = "speed_cmd missing or stale"
            sent = self._send(angles, 0.0, self.p["safe_deceleration"], True)
        if sent and self.latency_ns is not None:
            self.latency_ns.add(stamp_ns, time.time_ns() - stamp_ns)

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _read_bus(self) -> None:
        for _ in range(self.p["max_rx_frames"]):
            msg = self.bus.recv(timeout=0.0)
            if msg is None:
                return
            self.rx_frames += 1
            if msg.is_extended_id or msg.arbitration_id not in ECU_TX_IDS:
                self.rx_ignored += 1   # our own frames (udp_multicast echoes them) and foreign IDs
                continue
            try:
                frame = decode_frame(msg)
            except FrameError as exc:
                self._drop("bad ECU frame", str(exc))
                continue
            self.ecu_frames += 1
            if isinstance(frame, EcuStatus):
                self.ecu = frame
        self.rx_bound_hits += 1   # more frames may be waiting: a flood, read on in the next periods
        self._flood = True

    def _tick(self) -> None:
        self._read_bus()
        stale = self.watchdog.check(self._now())
        held = self.last_angles if self.last_angles is not None else self.held_angles
        if stale:
            self.rearm.trip(self._now())
            if held is not None:
                self._send(held, 0.0, self.p["safe_deceleration"], True)
        counts = dict(cycles=self.cycles, safe_stop_cycles=self.safe_cycles, send_errors=self.send_errors,
                      dropped=self.drops.total, stale_trips=self.watchdog.trips, ecu_frames=self.ecu_frames,
                      refused=self.refused, rx_frames=self.rx_frames, rx_ignored=self.rx_ignored,
                      rx_bound_hits=self.rx_bound_hits, stale_refused=self.stale_refused,
                      stamps_refused=self.watchdog.refused, rearm_escalations=self.rearm.escalations)
        if self.ecu is not None:
            e = self.ecu
            counts.update(ecu_state=e.state.name, ecu_fault=e.fault.name, ecu_rejected_checksum=e.rejected_checksum,
                          ecu_rejected_counter=e.rejected_counter, ecu_rejected_malformed=e.rejected_malformed,
                          ecu_rejected_unknown=e.rejected_unknown, ecu_timeouts=e.timeouts)
        if self._error:
            self.diag.update(ERROR, f"command refused, SafeStopReq sent: {self._error}", **counts)
        elif stale or self.rearm.active:
            state = "stale" if stale else f"fresh for {self.rearm.fresh} of {self.rearm.needed} after a stale trip"
            self.diag.update(ERROR, f"wheel_cmd {state}{self.rearm.note()}: holding angles, SafeStopReq", **counts)
        elif self._flood:
            self.diag.update(WARN, f"bus flood: more than {self.p['max_rx_frames']} frames in a period, "
                                   "reading bounded (rx_bound_hits)", **counts)
        elif self._last_drop:
            self.diag.update(WARN, f"dropped messages: {self._last_drop}", **counts)
        else:
            self.diag.update(OK, "sending", **counts)
        self._last_drop = self._error = ""
        self._flood = False

    def close(self) -> None:
        log = self.latency_ns
        if self.p["stats_file"]:
            Path(self.p["stats_file"]).write_text(json.dumps({
                "latency_ms": [] if log is None else np.round(log.column(1) * 1e-6, 4).tolist(),
                "latency_stamp_ns": [] if log is None else log.column(0).tolist(),
                "latency_samples_dropped": 0 if log is None else log.dropped,
                **({} if self.receive_log is None else
                   {"receive_" + k: v for k, v in self.receive_log.columns("stamp_ns", "ns").items()}),
                "cycles": self.cycles,
                "safe_stop_cycles": self.safe_cycles, "send_errors": self.send_errors,
                "dropped": dict(self.drops.counts)}))
        self.bus.shutdown()


main = main_for("can_bridge")

if __name__ == "__main__":
    raise SystemExit(main())
