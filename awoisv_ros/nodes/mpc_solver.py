"""mpc_solver: the selected path-tracking controller, one step per reference horizon (50 Hz).

A step runs on each reference horizon message (the reference at the N+1 stages and the measured
Frenet state it belongs to); the outputs carry its stamp. Publishes the theta_R-beta_R command,
the speed command (set-point from the reference, or a safe stop) and a per-cycle solver status on
/awoisv/mpc_status in the pattern of Autoware's MPC solve checker. A watchdog on the node clock
turns inputs older than `watchdog_periods` periods into a safe stop (held theta_R-beta_R,
deceleration at `safe_deceleration`) with an ERROR diagnostic until the inputs have been fresh for
`rearm_periods` watchdog checks in a row (flickering input cannot flicker the drive commands; a
trip within `rearm_window` of the last recovery doubles the run, up to `rearm_max_periods`:
watchdog.RearmGate, as in can_bridge). A horizon older than the watchdog window is never
stepped on (its command would be a drive command from
stale data): while inputs are stale or refused the only output is the watchdog's safe stop, one
per control period. Inputs stamped outside [now - max_stamp_age, now + max_stamp_future] of the
node clock are refused (WARN, counted) and do not feed the watchdog.
"""
from __future__ import annotations

import time
from dataclasses import fields

from rclpy.node import Node

from ..config_check import Limit
from ..control import MeasuredState, MpcConfig, SolveStatus, make_controller
from ..control.config import CONTROLLER_NAMES, PARAM_DOCS
from ..control.config import LIMITS as CONTROLLER_LIMITS
from ..control.layout import STATE_NAMES
from ..vehicle import VEHICLE_FILE, VehicleParams
from . import conversions as cv
from . import qos
from .diagnostics import ERROR, OK, WARN, DiagnosticReporter, array_msg, status_msg
from .hot_path import reusable
from .params import (
    REARM_ESCALATION_PARAMS,
    STAMP_PARAMS,
    Param,
    config_path,
    declare,
    help_text,
    mpc_file,
    one_of,
    positive,
    rearm_gate,
    stamp_window,
)
from .runtime import main_for
from .sample_log import receive_log, write_receive_log
from .watchdog import DropCounter, FreshnessWatchdog


def controller_params() -> tuple[Param, ...]:
    """The controller parameters as node parameters: MpcConfig's defaults, control.config's units,
    descriptions (PARAM_DOCS) and ranges (LIMITS)."""
    defaults = MpcConfig()
    out = []
    for f in fields(MpcConfig):
        if f.name == "extra":
            continue
        check, rule = (one_of(*CONTROLLER_NAMES), "a controller name") if f.name == "controller" else (None, "")
        unit, description = PARAM_DOCS[f.name]
        out.append(Param(f.name, getattr(defaults, f.name), unit, description, check, rule,
                         CONTROLLER_LIMITS.get(f.name) if f.type in ("float", "int") else None))
    return tuple(out)


NODE_PARAMS = (
    Param("vehicle_file", "", "-", "vehicle YAML ('' = config/vehicle_4axle.yaml)",
          default_file="config/vehicle_4axle.yaml"),
    Param("watchdog_periods", 3, "periods", "inputs older than this -> safe stop + ERROR", positive, "> 0"),
    Param("rearm_periods", 5, "periods", "after a stale trip: fresh watchdog checks in a row before stepping again",
          positive, "> 0", Limit("periods", 1, 1000)),
    *REARM_ESCALATION_PARAMS,
    Param("accel_limit", 1.0, "m/s^2", "acceleration limit sent with the speed set-point", positive, "> 0"),
    Param("diagnostics_period", 0.5, "s", "period of the /diagnostics status", positive, "> 0"),
    Param("stats_file", "", "-",
          "real time: write the reference horizon receive times (JSON) here at shutdown ('' = off)"),
    *STAMP_PARAMS,
)


def __getattr__(name: str):
    """PARAMS: the node's own parameters and the controller's (control.config.PARAM_DOCS)."""
    if name == "PARAMS":
        return NODE_PARAMS + controller_params()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def node_help() -> str:
    return help_text("mpc_solver", NODE_PARAMS + controller_params(),
                     f"Controller parameter defaults are MpcConfig's; awoisv-hil and the launch file load "
                     f"{mpc_file()} on top.")


_LEVELS = {SolveStatus.SOLVED: OK, SolveStatus.SOLVED_INACCURATE: WARN, SolveStatus.SHIFTED_PREVIOUS: WARN,
           SolveStatus.REJECTED_INPUT: ERROR, SolveStatus.SAFE_STOP: ERROR}


class MpcSolverNode(Node):
    def __init__(self, **kwargs):
        super().__init__("mpc_solver", **kwargs)
        values = declare(self, NODE_PARAMS + controller_params())
        self.p = {p.name: values[p.name] for p in NODE_PARAMS}
        self.cfg = MpcConfig.from_dict({p.name: values[p.name] for p in controller_params()})
        self.vehicle = VehicleParams.from_yaml(config_path(self.p["vehicle_file"], VEHICLE_FILE))
        self.controller = make_controller(self.cfg.controller, self.vehicle, self.cfg)
        self.get_logger().info(f"controller {self.cfg.controller}, N = {self.cfg.horizon}, "
                               f"T_mpc = {self.cfg.mpc_period} s (parameters: {mpc_file().name})")
        self.horizon = None     # (stamp_ns, stamp, HorizonData) of the last admitted horizon
        self.last_solved_ns = None
        self.last_steer = (0.0, 0.0)
        self.rearm = rearm_gate(self.p)
        self.controller_stop = ""
        self._speed_msg = self._steer_msg = None   # refilled each step (conversions.vector3_msg)
        self.steps = 0
        self.failures = 0
        self.drops = DropCounter()
        self._last_drop = ""
        self.watchdog = FreshnessWatchdog(("reference_horizon",), self.cfg.control_period,
                                          self.p["watchdog_periods"], window=stamp_window(self.p))
        self.stale_refused = 0   # horizons not stepped on: older than the watchdog window
        self.receive_log = receive_log(self.p["stats_file"], self.get_parameter("use_sim_time").value)
        self.diag = DiagnosticReporter(self, "solver", self.p["diagnostics_period"])
        self.steer_pub = qos.publisher(self, qos.STEER_CMD)
        self.speed_pub = qos.publisher(self, qos.SPEED_CMD)
        self.status_pub = qos.publisher(self, qos.MPC_STATUS)
        qos.subscription(self, qos.REFERENCE_HORIZON, self._on_horizon)
        self.create_timer(self.cfg.control_period, self._check_watchdog)

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _drop(self, reason: str, detail: str) -> None:
        if self.drops.drop(reason):
            self.get_logger().warning(f"dropped message ({reason}, {self.drops.counts[reason]} so far): {detail}")
        self._last_drop = reason

    def _on_horizon(self, msg) -> None:
        received_ns = time.time_ns()
        try:
            horizon = cv.horizon_from_msg(msg)
            if horizon.s.size < self.cfg.horizon + 1:
                raise cv.MalformedMessage(f"reference_horizon: {horizon.s.size} stages, the controller "
                                          f"needs {self.cfg.horizon + 1}")
            if abs(horizon.dt - self.cfg.mpc_period) > 1e-6:
                raise cv.MalformedMessage(f"reference_horizon: stage spacing {horizon.dt} s, the "
                                          f"controller uses mpc_period = {self.cfg.mpc_period} s")
        except cv.MalformedMessage as exc:
            self._drop("malformed reference_horizon", str(exc))
            return
        stamp_ns = cv.ns_from_stamp(msg.header.stamp)
        refusal = self.watchdog.admit("reference_horizon", stamp_ns * 1e-9, self._now())
        if refusal:
            self._drop("reference_horizon stamp refused", refusal)
            return
        self.horizon = (stamp_ns, msg.header.stamp, horizon)
        if self.receive_log is not None:
            self.receive_log.add(stamp_ns, received_ns)
        self._try_step()

    def _try_step(self) -> None:
        if self.horizon is None:
            return
        stamp_ns, stamp, horizon = self.horizon
        if stamp_ns == self.last_solved_ns:
            return
        if self.rearm.active:   # the watchdog's safe stop holds until its re-arm run of fresh checks
            self.stale_refused += 1
            return
        if self.watchdog.too_old(stamp_ns * 1e-9, self._now()):
            self.stale_refused += 1   # the watchdog's timer sends the safe stop, once per period
            self._last_drop = "stale input: horizon not stepped on"
            return
        self.last_solved_ns = stamp_ns
        cmd = self.controller.step(MeasuredState(*horizon.state), horizon)
        self.steps += 1
        if not cmd.solved:
            self.failures += 1
        if cmd.safe_stop:
            speed = (0.0, self.cfg.safe_deceleration, 1.0)
        else:
            speed = (float(horizon.v_cmd[0]), self.p["accel_limit"], 0.0)
        self.last_steer = (cmd.theta_R, cmd.beta_R)
        self.controller_stop = cmd.reason if cmd.safe_stop else ""
        # Refilled in place unless a subscriber still holds them (hot_path.reusable); the
        # watchdog's safe stop publishes messages of its own.
        self._speed_msg = cv.vector3_msg(stamp, *speed, reuse=reusable(self._speed_msg))
        self._steer_msg = cv.vector3_msg(stamp, cmd.theta_R, cmd.beta_R, 0.0, reuse=reusable(self._steer_msg))
        self.speed_pub.publish(self._speed_msg)
        self.steer_pub.publish(self._steer_msg)
        self.status_pub.publish(array_msg(stamp, [self._solve_status(cmd)]))
        self.controller.prepare()   # the next step's linearisation, now that the commands are out

    def _solve_status(self, cmd):
        values = {"controller": self.cfg.controller, "status": cmd.status.value, "iterations": cmd.iterations,
                  "solve_time_ms": cmd.solve_time_s * 1e3, "step_time_ms": cmd.step_time_s * 1e3,
                  "prepared": cmd.prepared, "prepare_time_ms": cmd.prepare_time_s * 1e3,
                  "theta_R": cmd.theta_R, "beta_R": cmd.beta_R, "safe_stop": cmd.safe_stop,
                  "slack_max": cmd.slack_max, "failures": self.failures, "steps": self.steps}
        for label, vec in (("tube_error", cmd.tube_error), ("feedback_error", cmd.feedback_error)):
            if vec is not None:
                values.update({f"{label}_{n}": float(v) for n, v in zip(STATE_NAMES, vec)})
        message = cmd.status.value + (f": {cmd.reason}" if cmd.reason else "")
        return status_msg(f"{self.get_name()}: mpc solve checker", _LEVELS[cmd.status], message, values)

    def _publish_safe_stop(self) -> None:
        """Hold theta_R-beta_R (so the wheels hold) and decelerate to standstill."""
        stamp = self.get_clock().now().to_msg()
        self.speed_pub.publish(cv.vector3_msg(stamp, 0.0, self.cfg.safe_deceleration, 1.0))
        self.steer_pub.publish(cv.vector3_msg(stamp, *self.last_steer, 0.0))

    def _check_watchdog(self) -> None:
        now = self._now()
        stale = self.watchdog.check(now)
        counts = dict(steps=self.steps, solver_failures=self.failures, stale_trips=self.watchdog.trips,
                      dropped=self.drops.total, stale_horizons_refused=self.stale_refused,
                      stamps_refused=self.watchdog.refused, controller=self.cfg.controller)
        if stale:
            self._publish_safe_stop()
            if not self.rearm.active:
                self.get_logger().error(f"stale input {', '.join(stale)}: safe stop")
            self.rearm.trip(now)
            cause = f" ({self._last_drop})" if self._last_drop else ""
            self.diag.update(ERROR, f"stale input: {', '.join(stale)}{cause}{self.rearm.note()}; safe stop",
                             **counts)
            self._last_drop = ""
            return
        if self.rearm.active:   # steps resume after the re-arm run of fresh checks in a row
            if not self.rearm.admit(now):
                self._publish_safe_stop()
                self.diag.update(ERROR, f"inputs fresh for {self.rearm.fresh} of {self.rearm.needed} periods after "
                                        f"a stale trip{self.rearm.note()}; safe stop", **counts)
                return
            self.get_logger().info("inputs fresh again: stepping")
            self._try_step()
        if self.controller_stop:
            self.diag.update(ERROR, f"controller safe stop: {self.controller_stop}", **counts)
        elif self._last_drop:
            self.diag.update(WARN, f"dropped messages: {self._last_drop}", **counts)
        else:
            self.diag.update(OK, "solving", **counts)
        self._last_drop = ""

    def close(self) -> None:
        write_receive_log(self.p["stats_file"], self.receive_log)


main = main_for("mpc_solver")

if __name__ == "__main__":
    raise SystemExit(main())
