"""plant_simulator: the truth plant (awoisv_ros.sim.TruthPlant) behind the ECU.

Wheel and drive commands come from CAN through msg_bridge.SteeringEcu (command_source 'can': bad
counter/checksum frames are rejected and counted, a sender missing for `ecu_timeout_periods`
periods puts the plant in the ECU safe state: wheels held, deceleration to standstill) or from
/awoisv/wheel_cmd + /awoisv/speed_cmd (command_source 'topic', same timeout rule and ranges: a
command out of range is rejected with an ERROR diagnostic and the ECU safe state). Publishes
/odom (measured, with the configured noise), /awoisv/wheel_state and, in sim-time mode, /clock.

time_mode 'sim': the plant is the time master and runs in lock-step: it publishes /clock and the
state at t_k, waits for the command cycle computed from it, then advances by one control period
(faster than real time when the loop is faster). A cycle missing after `lockstep_timeout` wall
seconds is a dropped period: the plant advances with what the ECU holds (its timeout applies).
time_mode 'realtime': a 50 Hz wall-clock loop that publishes the state on each tick; the command
cycle computed from it acts from its arrival on (the previous command until then) and a period
in which none arrives is a missed period. The period is integrated once the cycle arrived, so
the plant does not compete with the tracker while it computes; a plant that finishes after the
next tick publishes at once (an overrun) and keeps the 50 Hz grid.

Drive: the ECU ramps its speed set-point toward SpeedRef at AccelLimit (that acceleration is the
feed-forward while the ramp limits, 0 otherwise) and the SpeedController turns it into wheel
torques along the direction the commanded wheel angles drive (their kinematic sideslip, = beta_R).
"""
from __future__ import annotations

import json
import threading
import time
from pathlib import Path

import numpy as np
from rclpy._rclpy_pybind11 import RCLError
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from msg_bridge import DB, EcuCommand, EcuState, SteeringEcu, open_bus
from msg_bridge.bus import SUPPORTED_INTERFACES
from msg_bridge.secoc import SECURITY_MODES, security_from_params
from msg_bridge.timeout import CommandTimeout

from ..dynamics import kinematic_motion
from ..frenet import load_scenario
from ..sim import PlantConfig, SpeedController, TruthPlant
from ..sim.config import PLANT_FILE
from ..sim.speed_control import SpeedRamp
from ..sim.tick_grid import TickGrid
from ..vehicle import VEHICLE_FILE, VehicleParams
from . import conversions as cv
from . import faults, qos
from .diagnostics import ERROR, MATCHED_TOPICS_KEY, OK, WARN, DiagnosticReporter, status_values
from .params import Param, config_path, declare, non_negative, one_of, positive
from .runtime import main_for

DRIVE_ID = DB.get_message_by_name("DriveCmd").frame_id
MAX_TIMING_EVENTS = 10_000   # real time: missed-period and overrun records kept for the stats file

PARAMS = (
    Param("scenario", "case3", "-", "scenario whose initial state the plant starts in",
          default_file="config/scenarios/case3.yaml"),
    Param("speed", 0.0, "m/s", "peak target speed override of the scenario (0: its own)", non_negative, ">= 0"),
    Param("vehicle_file", "", "-", "vehicle YAML ('' = config/vehicle_4axle.yaml)",
          default_file="config/vehicle_4axle.yaml"),
    Param("plant_file", "", "-", "plant YAML ('' = config/plant.yaml)",
          default_file="config/plant.yaml"),
    Param("time_mode", "sim", "-", "sim (lock-step, publishes /clock) | realtime (wall-clock 50 Hz)",
          one_of("sim", "realtime"), "sim or realtime"),
    Param("control_period", 0.02, "s", "plant step = control period", positive, "> 0"),
    Param("command_source", "can", "-", "can (SteeringEcu on the bus) | topic (wheel_cmd/speed_cmd)",
          one_of("can", "topic"), "can or topic"),
    Param("can_interface", "virtual", "-", "python-can interface: virtual | socketcan | udp_multicast",
          one_of(*SUPPORTED_INTERFACES), " | ".join(SUPPORTED_INTERFACES)),
    Param("can_channel", "awoisv", "-", "bus channel: virtual name, socketcan device (vcan0) or IPv4 group"),
    Param("can_bitrate", 500000, "bit/s", "nominal bit rate", positive, "> 0"),
    Param("ecu_timeout_periods", 3, "periods", "ECU timeout: no complete command for this long -> safe state",
          positive, "> 0"),
    Param("ecu_safe_deceleration", 2.0, "m/s^2", "deceleration of the ECU safe state", positive, "> 0"),
    Param("ecu_rearm_cycles", 5, "cycles", "ECU: consecutive complete cycles needed to leave a timeout",
          positive, "> 0"),
    Param("can_security", "none", "-", "command frames: none (awoisv.dbc) | secoc (awoisv_secoc.dbc, MAC)",
          one_of(*SECURITY_MODES), " | ".join(SECURITY_MODES)),
    Param("can_key_file", "", "-", "AES-128 key file (32 hex digits) for can_security secoc"),
    Param("status_period", 0.1, "s", "EcuStatus heartbeat period on the bus", positive, "> 0"),
    Param("lockstep_timeout", 0.5, "s (wall)", "sim mode: wait this long for a period's command, "
          "then count the period as dropped", positive, "> 0"),
    Param("startup_timeout", 30.0, "s (wall)", "wait at most this long for wait_for_topics (0: start at once)",
          non_negative, ">= 0"),
    Param("wait_for_topics", ["/awoisv/reference_horizon", "/awoisv/steer_cmd",
                              "/awoisv/speed_cmd", "/awoisv/wheel_cmd"], "-",
          "topics that need a publisher and subscribers before the run starts"),
    Param("min_topic_subscribers", 1, "-", "DDS subscribers each wait_for_topics topic needs before the run "
          "starts (the HIL runner: 2 when the tracker's nodes are separate processes, node and recorder)",
          positive, "> 0"),
    Param("wait_for_recorder", False, "-", "also wait until the recorder reports (/diagnostics, "
          "matched_topics) that it has matched a publisher of each wait_for_topics topic (the HIL "
          "runner: true, so the bag holds them from the first period)"),
    Param("min_odom_subscribers", 1, "-", "subscribers /odom needs before the run starts", non_negative, ">= 0"),
    Param("min_clock_subscribers", 0, "-", "sim mode: subscribers /clock needs before the run starts (the "
          "sim-time nodes)", non_negative, ">= 0"),
    Param("min_ground_truth_subscribers", 0, "-", "subscribers /awoisv/ground_truth needs before the run "
          "starts (the recorder, so the bag holds the truth from the first period)", non_negative, ">= 0"),
    Param("settle_time", 0.5, "s (wall)", "extra wait after the graph is complete (endpoint matching)",
          non_negative, ">= 0"),
    Param("publish_ground_truth", True, "-", "also publish the noise-free state on /awoisv/ground_truth"),
    Param("frame_id", "odom", "-", "frame of /odom"),
    Param("child_frame_id", "base_link", "-", "body frame of /odom"),
    Param("speed_kp", 4.0, "1/s", "speed loop proportional gain", non_negative, ">= 0"),
    Param("speed_ki", 4.0, "1/s^2", "speed loop integral gain", non_negative, ">= 0"),
    Param("stats_file", "", "-", "write timing and ECU counters (JSON) here at shutdown ('' = off)"),
    Param("diagnostics_period", 0.5, "s", "period of the /diagnostics status", positive, "> 0"),
)


_SPEED_SIGNAL = DB.get_message_by_name("DriveCmd").get_signal_by_name("SpeedRef")
_ACCEL_SIGNAL = DB.get_message_by_name("DriveCmd").get_signal_by_name("AccelLimit")


class TopicCommandLink:
    """Commands from /awoisv/wheel_cmd and /awoisv/speed_cmd with the ECU's timeout rule
    (msg_bridge.timeout.CommandTimeout: a cycle is a wheel command with a speed command; after a
    timeout, `rearm_cycles` cycles in a row re-arm) and its ranges (the DBC's SpeedRef and
    AccelLimit ranges, wheel angles within the vehicle's steer_max): a command out of range is
    rejected (counted, `rejection` says why) and puts the plant in the ECU safe state (wheels
    held, deceleration at safe_decel) until a valid cycle follows it. `now` is the time base of
    `command(t)`: the plant's simulated time or time.monotonic()."""

    def __init__(self, node, names, period: float, timeout_periods: int, safe_decel: float, max_steer: float,
                 rearm_cycles: int = 5):
        self.names = names
        self.rule = CommandTimeout(period * timeout_periods, rearm_cycles)
        self.safe_decel, self.max_steer = safe_decel, max_steer
        self.angles = None
        self.speed = None
        self.t_wheels = self.t_speed = None
        self.now = time.monotonic
        self.cycle = threading.Event()
        self.cycle_at = 0.0   # time.monotonic() of the last complete cycle, s
        self.cycles = 0
        self.rejected = 0
        self.rejection = ""           # why the last command was rejected ('' once a valid cycle followed)
        self._valid_since = set()     # kinds (wheels, speed) valid since the last rejection
        self.state = EcuState.WAITING   # as reported: SAFE_STOP while a rejection holds, else the rule's
        qos.subscription(node, qos.WHEEL_CMD, self._on_wheels)
        qos.subscription(node, qos.SPEED_CMD, self._on_speed)

    def _reject(self, reason: str) -> None:
        self.rejected += 1
        self.rejection = reason
        self._valid_since.clear()

    def _valid(self, kind: str) -> None:
        self._valid_since.add(kind)
        if self._valid_since >= {"wheels", "speed"}:
            self.rejection = ""

    def _on_wheels(self, msg) -> None:
        try:
            angles = cv.joint_positions(msg, self.names)[0]
        except cv.MalformedMessage as exc:
            self._reject(str(exc))
            return
        if float(np.max(np.abs(angles))) > self.max_steer + 1e-9:
            self._reject(f"wheel_cmd: angle {float(np.max(np.abs(angles))):.4g} rad beyond steer_max "
                         f"{self.max_steer:.4g} rad")
            return
        now = self.now()
        self.rule.cycle(self.rule.fresh(now, self.t_wheels, self.t_speed))   # run goes on if still fresh
        self.angles = angles
        self._valid("wheels")
        self.t_wheels = now
        self.cycles += 1
        self.cycle_at = time.monotonic()
        self.cycle.set()

    def _on_speed(self, msg) -> None:
        try:
            speed = cv.speed_from_msg(msg)
        except cv.MalformedMessage as exc:
            self._reject(str(exc))
            return
        if not _SPEED_SIGNAL.minimum <= speed.speed <= _SPEED_SIGNAL.maximum:
            self._reject(f"speed_cmd: speed {speed.speed:.4g} m/s outside [{_SPEED_SIGNAL.minimum:g}, "
                         f"{_SPEED_SIGNAL.maximum:g}] m/s")
            return
        if speed.accel_limit > _ACCEL_SIGNAL.maximum:
            self._reject(f"speed_cmd: acceleration limit {speed.accel_limit:.4g} m/s^2 above "
                         f"{_ACCEL_SIGNAL.maximum:g} m/s^2")
            return
        self.speed = speed
        self._valid("speed")
        self.t_speed = self.now()

    @property
    def timeouts(self) -> int:
        return self.rule.timeouts

    def command(self, t: float) -> EcuCommand:
        fresh = self.rule.fresh(t, self.t_wheels, self.t_speed)
        if self.rejection:
            self.state = EcuState.SAFE_STOP
            return EcuCommand(self.angles, 0.0, self.safe_decel, True)
        self.rule.update(fresh, fresh and self.speed.safe_stop)
        self.state = self.rule.state
        if self.state is not EcuState.OK:   # timed out, re-arming, waiting, or the command's own stop
            accel = self.speed.accel_limit if self.state is EcuState.SAFE_STOP else self.safe_decel
            return EcuCommand(self.angles, 0.0, accel, True)
        return EcuCommand(self.angles, self.speed.speed, self.speed.accel_limit, False)

    def values(self) -> dict:
        return {"ecu_state": self.state.name, "cycles": self.cycles, "rejected": self.rejected,
                "timeouts": self.timeouts}

    def close(self) -> None:
        pass


class CanCommandLink:
    """SteeringEcu fed by a reader thread; a complete cycle is an accepted DriveCmd."""

    def __init__(self, bus, ecu: SteeringEcu):
        self.bus, self.ecu = bus, ecu
        self.lock = threading.Lock()
        self.now = time.monotonic
        self.cycle = threading.Event()
        self.cycle_at = 0.0   # time.monotonic() of the last complete cycle, s
        self.cycles = 0
        self._running = True
        self._thread = threading.Thread(target=self._read, name="ecu_rx", daemon=True)
        self._thread.start()

    def _read(self) -> None:
        while self._running:
            try:
                msg = self.bus.recv(timeout=0.05)
            except Exception:  # bus closed under us at shutdown
                return
            if msg is None:
                continue
            with self.lock:
                accepted = self.ecu.feed(msg, self.now())
            if accepted and msg.arbitration_id == DRIVE_ID:
                self.cycles += 1
                self.cycle_at = time.monotonic()
                self.cycle.set()

    def command(self, t: float) -> EcuCommand:
        with self.lock:
            self.ecu.poll(max(t, self.now()))
            return self.ecu.command()

    def status_frame(self):
        with self.lock:
            return self.ecu.status_message()

    def values(self) -> dict:
        with self.lock:
            c = self.ecu.counters
            state = self.ecu.state
            fault = self.ecu.fault
        return {"ecu_state": state.name, "ecu_fault": fault.name, "cycles": self.cycles, "accepted": c.accepted,
                "bad_checksum": c.bad_checksum, "bad_mac": c.bad_mac, "bad_counter": c.bad_counter,
                "unknown_id": c.unknown_id, "malformed": c.malformed, "out_of_range": c.out_of_range,
                "own_id_ignored": c.own_id_ignored, "timeouts": c.timeouts, "second_sender": c.second_sender}

    def close(self) -> None:
        self._running = False
        self._thread.join(timeout=1.0)


class PlantSimulatorNode(Node):
    def __init__(self, **kwargs):
        super().__init__("plant_simulator", **kwargs)
        self.p = p = declare(self, PARAMS)
        if p["time_mode"] == "sim" and self.get_parameter("use_sim_time").value:
            raise ValueError("use_sim_time: the plant is the time master in sim mode; leave it false")
        self.vehicle = VehicleParams.from_yaml(config_path(p["vehicle_file"], VEHICLE_FILE))
        self.config = PlantConfig.from_yaml(config_path(p["plant_file"], PLANT_FILE))
        self.plant = TruthPlant(self.vehicle, self.config)
        self.speed_loop = SpeedController(self.vehicle, kp=p["speed_kp"], ki=p["speed_ki"])
        scenario = load_scenario(p["scenario"], speed=p["speed"] or None)
        x, y, psi = scenario.initial_pose()
        self.plant.reset(x=x, y=y, psi=psi, vx=scenario.initial.v)
        self.ramp = SpeedRamp(scenario.initial.v)
        self.names = cv.wheel_joint_names(self.vehicle.n_axles)
        self.period_ns = round(p["control_period"] * 1e9)
        cfg = self.config
        self.pose_var = (cfg.noise_position ** 2, cfg.noise_position ** 2, cfg.noise_heading ** 2)
        self.twist_var = (cfg.noise_speed ** 2, cfg.noise_speed ** 2, cfg.noise_yaw_rate ** 2)
        self.sim = p["time_mode"] == "sim"
        self.t_ns = 0
        self.ticks = self.missed = 0
        self.grid = TickGrid(p["control_period"])   # real time: the 50 Hz wall-clock grid
        self.timing_events_dropped = 0
        self.timing_events: list[dict] = []
        self.wall_start = None
        self.failure = ""
        self.bus = None
        if p["command_source"] == "can":
            self.bus = faults.wrap_bus(self, open_bus(p["can_interface"], p["can_channel"], p["can_bitrate"]))
            security = security_from_params(p["can_security"], p["can_key_file"])
            ecu = SteeringEcu(self.vehicle.n_axles, p["control_period"], p["ecu_timeout_periods"],
                              rearm_cycles=p["ecu_rearm_cycles"], max_steer_rad=self.vehicle.steer_max,
                              safe_decel_mps2=p["ecu_safe_deceleration"], security=security)
            self.link = CanCommandLink(self.bus, ecu)
        else:
            self.link = TopicCommandLink(self, self.names, p["control_period"], p["ecu_timeout_periods"],
                                         p["ecu_safe_deceleration"], self.vehicle.steer_max, p["ecu_rearm_cycles"])
        if self.sim:
            self.link.now = lambda: self.t_ns * 1e-9
        self.odom_pub = qos.publisher(self, qos.ODOM)
        self.wheel_pub = qos.publisher(self, qos.WHEEL_STATE)
        self.truth_pub = qos.publisher(self, qos.GROUND_TRUTH) if p["publish_ground_truth"] else None
        self.clock_pub = qos.publisher(self, qos.CLOCK) if self.sim else None
        # in sim mode the plant's diagnostics carry the simulated time, like every other node's
        self.diag = DiagnosticReporter(self, "plant", p["diagnostics_period"], stamp=self._now_stamp)
        self.recorder_matched: frozenset = frozenset()   # topics the recorder has matched (start-up)
        if p["wait_for_recorder"]:
            qos.subscription(self, qos.DIAGNOSTICS, self._on_diagnostics)
        self.create_timer(p["diagnostics_period"], self._report)
        self._running = True
        self._thread = threading.Thread(target=self._run, name="plant_loop", daemon=True)
        self._thread.start()

    # ---- loop ------------------------------------------------------------------------------------
    def _graph_ready(self) -> bool:
        topics_ok = all(self.count_publishers(t) > 0 and self.count_subscribers(t) >= self.p["min_topic_subscribers"]
                        and self._recorder_on(t)
                        for t in self.p["wait_for_topics"])
        clock_ok = self.clock_pub is None or self.clock_pub.get_subscription_count() >= self.p["min_clock_subscribers"]
        truth_ok = self.truth_pub is None or \
            self.truth_pub.get_subscription_count() >= self.p["min_ground_truth_subscribers"]
        return topics_ok and clock_ok and truth_ok and \
            self.odom_pub.get_subscription_count() >= self.p["min_odom_subscribers"]

    def _recorder_on(self, topic: str) -> bool:
        """The recorder has matched a publisher of `topic` (or is not waited for)."""
        return not self.p["wait_for_recorder"] or topic in self.recorder_matched

    def _on_diagnostics(self, msg) -> None:
        for status in msg.status:
            if status.name.startswith("recorder:"):
                matched = status_values(status).get(MATCHED_TOPICS_KEY)
                if matched is not None:
                    self.recorder_matched = frozenset(t for t in matched.split(",") if t)

    def _wait_ready(self) -> None:
        if self.p["startup_timeout"] == 0:
            return
        deadline = time.monotonic() + self.p["startup_timeout"]
        while self._running and not self._graph_ready():
            if time.monotonic() > deadline:
                self.get_logger().error("startup_timeout: graph incomplete, starting anyway")
                break
            time.sleep(0.05)
        time.sleep(self.p["settle_time"])

    def _now_stamp(self):
        return cv.stamp_from_ns(self.t_ns) if self.sim else self.get_clock().now().to_msg()

    def _publish(self, meas) -> int:
        """Publish the state (and /clock); returns the stamp in ns."""
        stamp = self._now_stamp()
        if self.clock_pub is not None:
            self.clock_pub.publish(Clock(clock=stamp))
        self.odom_pub.publish(cv.odometry_msg(stamp, self.p["frame_id"], self.p["child_frame_id"], meas.x, meas.y,
                                              meas.psi, meas.vx, meas.vy, meas.r, self.pose_var, self.twist_var))
        self.wheel_pub.publish(cv.joint_state_msg(stamp, self.names, meas.delta, meas.delta_rate))
        if self.truth_pub is not None:
            true = self.plant.state
            self.truth_pub.publish(cv.odometry_msg(stamp, self.p["frame_id"], self.p["child_frame_id"], true.x,
                                                   true.y, true.psi, true.vx, true.vy, true.r))
        return cv.ns_from_stamp(stamp)

    def _advance(self, meas, cmd, duration: float) -> None:
        """Integrate `duration` s with the ECU command `cmd` and the speed loop on `meas`."""
        delta = self.plant.state.delta if cmd.wheel_angles is None else cmd.wheel_angles
        v_set, a_ff = self.ramp.step(0.0 if cmd.safe_stop else cmd.speed_mps, cmd.accel_limit_mps2, duration)
        beta_ref = None if cmd.wheel_angles is None else kinematic_motion(delta, self.vehicle.wheel_positions)[0]
        torques = self.speed_loop.torques(v_set, a_ff, meas, duration, beta_ref=beta_ref)
        self.plant.step(np.asarray(delta, dtype=float), torques, duration)

    def _realtime_period(self, meas, held, t_pub: float, dt: float):
        """One real-time period from the tick t_pub (monotonic s): wait for the command cycle computed
        from the state just published, then integrate the period with the previous command up to
        its arrival and the new one after it (at once, so the integration does not compete with
        the tracker while it computes). Returns (a cycle arrived in the period, command to hold)."""
        arrived = self.link.cycle.wait(max(t_pub + dt - time.monotonic(), 0.0))
        offset = time.monotonic() - t_pub
        cmd = self.link.command(time.monotonic())
        if arrived and held is not None and 0.0 < offset < dt:
            self._advance(meas, held, offset)
            self._advance(meas, cmd, dt - offset)
        else:
            self._advance(meas, cmd, dt)
        return arrived or self.link.cycles == 0, cmd   # start-up (no cycle yet) is not a miss

    def _run(self) -> None:
        self._wait_ready()
        dt = self.p["control_period"]
        status_every = max(1, round(self.p["status_period"] / dt))
        self.wall_start = self.grid.start()
        held = None   # real time: the command acting at the start of the period
        while self._running:
            meas = self.plant.measure()
            self.link.cycle.clear()
            t_published = time.monotonic()
            try:
                stamp_ns = self._publish(meas)
            except RCLError:  # context shut down (SIGINT/SIGTERM) while the loop was running
                return
            try:
                if self.sim:
                    got = self.link.cycle.wait(self.p["lockstep_timeout"])
                    if not self._running:
                        break
                    self._advance(meas, self.link.command(self.t_ns * 1e-9), dt)
                else:
                    t_tick = self.grid.begin()
                    got, held = self._realtime_period(meas, held, t_tick, dt)
            except (FloatingPointError, ValueError) as exc:
                self.failure = str(exc)
                self.get_logger().error(f"plant stopped: {exc}")
                return
            self.missed += int(not got)
            if not self.sim:  # publish the next state on the tick (late: at once, keeping the grid)
                late = self.grid.lateness()
                if late > 0.0 or not got:
                    if len(self.timing_events) < MAX_TIMING_EVENTS:
                        self.timing_events.append(self._timing_event(stamp_ns, got, t_tick, t_published, late))
                    else:
                        self.timing_events_dropped += 1
                self.grid.end(late)
            self.t_ns += self.period_ns
            self.ticks += 1
            if self.bus is not None and self.ticks % status_every == 0:
                self.bus.send(self.link.status_frame(), timeout=0.01)

    def _timing_event(self, stamp_ns: int, got: bool, t_tick: float, t_published: float, next_late: float) -> dict:
        """Record of a real-time period that was missed or overran (times in ms): how late the
        publication of the state began after its tick (its stamp is taken then), when the command
        cycle arrived after that (None: none in the period) and how late the loop was for the
        next tick. t_tick, t_published: time.monotonic() s; next_late: s."""
        arrival = self.link.cycle_at - t_published
        return {"tick": self.ticks, "stamp_ns": stamp_ns, "missed": not got,
                "publish_late_ms": round((t_published - t_tick) * 1e3, 3),
                "cycle_after_publish_ms": round(arrival * 1e3, 3) if got and arrival > 0.0 else None,
                "next_tick_late_ms": round(max(next_late, 0.0) * 1e3, 3)}

    # ---- diagnostics -----------------------------------------------------------------------------
    def stats(self) -> dict:
        wall = time.monotonic() - self.wall_start if self.wall_start else 0.0
        sim_time = self.ticks * self.p["control_period"]
        return {"time_mode": self.p["time_mode"], "command_source": self.p["command_source"],
                "ticks": self.ticks, "sim_time_s": sim_time, "wall_time_s": wall,
                "real_time_factor": sim_time / wall if wall > 0 else 0.0,
                "missed_periods": self.missed, "overruns": self.grid.overruns, "max_late_ms": self.grid.max_late * 1e3,
                "skipped_periods": self.grid.skipped, "timing_events_dropped": self.timing_events_dropped,
                **self.link.values()}

    def _report(self) -> None:
        values = self.stats()
        state = values.get("ecu_state")
        rejection = getattr(self.link, "rejection", "")
        if self.failure:
            self.diag.update(ERROR, f"plant stopped: {self.failure}", **values)
        elif rejection:
            self.diag.update(ERROR, f"command rejected: {rejection}; safe state", **values)
        elif state == EcuState.FAULT.name:
            self.diag.update(ERROR, f"ECU fault latched ({values['ecu_fault']}): safe state until restart", **values)
        elif state == EcuState.TIMEOUT_SAFE_STOP.name:
            self.diag.update(ERROR, "command timeout: safe state (wheels held, decelerating)", **values)
        elif state == EcuState.SAFE_STOP.name:
            self.diag.update(WARN, "safe stop requested", **values)
        else:
            self.diag.update(OK, "running" if self.ticks else "waiting for the graph", **values)

    def close(self) -> None:
        self._running = False
        self._thread.join(timeout=2.0)
        self.link.close()
        if self.p["stats_file"]:
            Path(self.p["stats_file"]).write_text(json.dumps({**self.stats(), "timing_events": self.timing_events},
                                                             indent=1))
        if self.bus is not None:
            self.bus.shutdown()


main = main_for("plant_simulator")

if __name__ == "__main__":
    raise SystemExit(main())
