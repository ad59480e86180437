"""wheel_angles: theta_R-beta_R -> per-wheel steering angles (sensor_msgs/JointState).

position = commanded angle (rad), velocity = its rate over the last step (rad/s), shaped by
awoisv_ros.wheel_command (ICR geometry, clip to +-angle_limit, rate limit to steer_rate_max, hold
at standstill with no motion demanded). The node holds the parameters, converts the messages and
watches the input: a steer_cmd stamped outside [now - max_stamp_age, now + max_stamp_future] of
the node clock is refused (WARN, counted, nothing published for it), so it can neither hold the
watchdog fresh nor steer.
"""
from __future__ import annotations

import math
import time

from rclpy.node import Node

from ..vehicle import VEHICLE_FILE, VehicleParams
from ..wheel_command import StandstillRule, WheelCommandShaper
from . import conversions as cv
from . import qos
from .diagnostics import ERROR, OK, WARN, DiagnosticReporter
from .hot_path import reusable
from .params import STAMP_PARAMS, Param, config_path, declare, non_negative, positive, stamp_window
from .runtime import main_for
from .sample_log import receive_log, write_receive_log
from .watchdog import DropCounter, FreshnessWatchdog

PARAMS = (
    Param("vehicle_file", "", "-", "vehicle YAML ('' = config/vehicle_4axle.yaml)",
          default_file="config/vehicle_4axle.yaml"),
    Param("control_period", 0.02, "s", "command period (watchdog time base)", positive, "> 0"),
    Param("angle_limit", math.pi / 2, "rad", "wheel angle range +-angle_limit (at most pi/2)",
          lambda x: 0 < x <= math.pi / 2, "in (0, pi/2]"),
    Param("steer_rate_max", 0.0, "rad/s", "wheel steering-rate limit (0: the vehicle's steer_rate_max)",
          non_negative, ">= 0"),
    Param("hold_at_standstill", True, "-", "hold the wheel angles at standstill with no motion demanded"),
    Param("standstill_speed", 0.05, "m/s", "|v| and |set-point| below this count as standstill",
          positive, "> 0"),
    Param("watchdog_periods", 3, "periods", "steer_cmd older than this -> ERROR diagnostic", positive, "> 0"),
    Param("diagnostics_period", 0.5, "s", "period of the /diagnostics status", positive, "> 0"),
    Param("stats_file", "", "-", "real time: write the steer_cmd receive times (JSON) here at shutdown ('' = off)"),
    *STAMP_PARAMS,
)


class WheelAnglesNode(Node):
    def __init__(self, **kwargs):
        super().__init__("wheel_angles", **kwargs)
        self.p = p = declare(self, PARAMS)
        self.vehicle = VehicleParams.from_yaml(config_path(p["vehicle_file"], VEHICLE_FILE))
        self.names = cv.wheel_joint_names(self.vehicle.n_axles)
        self.speed = 0.0                        # latest measured signed speed (m/s)
        self.set_point = None                   # latest SpeedCommand
        self._wheel_msg = None                  # refilled each command (conversions.joint_state_msg)
        self.shaper = WheelCommandShaper(
            self.vehicle.wheel_positions, min(p["angle_limit"], self.vehicle.steer_max),
            p["steer_rate_max"] or self.vehicle.steer_rate_max, p["watchdog_periods"] * p["control_period"],
            StandstillRule(p["hold_at_standstill"], p["standstill_speed"]))
        self.drops = DropCounter()
        self._last_drop = ""
        self.watchdog = FreshnessWatchdog(("steer_cmd",), p["control_period"], p["watchdog_periods"],
                                          window=stamp_window(p))
        self.diag = DiagnosticReporter(self, "wheel angles", p["diagnostics_period"])
        self.receive_log = receive_log(p["stats_file"], self.get_parameter("use_sim_time").value)
        self.pub = qos.publisher(self, qos.WHEEL_CMD)
        qos.subscription(self, qos.STEER_CMD, self._on_steer)
        qos.subscription(self, qos.SPEED_CMD, self._on_speed)
        qos.subscription(self, qos.ODOM, self._on_odom)
        self._wheel_state_sub = qos.subscription(self, qos.WHEEL_STATE, self._on_wheel_state)
        self.create_timer(p["control_period"], self._check_watchdog)

    def _drop(self, reason: str, detail: str) -> None:
        if self.drops.drop(reason):
            self.get_logger().warning(f"dropped message ({reason}, {self.drops.counts[reason]} so far): {detail}")
        self._last_drop = reason

    def _on_odom(self, msg) -> None:
        try:
            self.speed = cv.pose_from_odometry(msg).v
        except cv.MalformedMessage as exc:
            self._drop("malformed odometry", str(exc))

    def _on_speed(self, msg) -> None:
        try:
            self.set_point = cv.speed_from_msg(msg)
        except cv.MalformedMessage as exc:
            self._drop("malformed speed_cmd", str(exc))

    def _on_wheel_state(self, msg) -> None:
        """The actual angles are only needed to rate-limit the very first command: one sample."""
        try:
            self.shaper.prime(cv.joint_positions(msg, self.names)[0])
        except cv.MalformedMessage as exc:
            self._drop("malformed wheel_state", str(exc))
            return
        if self._wheel_state_sub is not None:
            self.destroy_subscription(self._wheel_state_sub)
            self._wheel_state_sub = None

    def _at_standstill(self) -> bool:
        sp = self.set_point
        return self.shaper.standstill.holds(self.speed, None if sp is None else sp.speed,
                                            sp is not None and sp.safe_stop)

    def _on_steer(self, msg) -> None:
        received_ns = time.time_ns()
        try:
            theta_r, beta_r = cv.steer_from_msg(msg)
        except cv.MalformedMessage as exc:
            self._drop("malformed steer_cmd", str(exc))
            return
        stamp_ns = cv.ns_from_stamp(msg.header.stamp)
        refusal = self.watchdog.admit("steer_cmd", stamp_ns * 1e-9, self.get_clock().now().nanoseconds * 1e-9)
        if refusal:
            self._drop("steer_cmd stamp refused", refusal)
            return
        if self.receive_log is not None:
            self.receive_log.add(stamp_ns, received_ns)
        angles, rates = self.shaper.command(theta_r, beta_r, stamp_ns, self._at_standstill())
        # Refilled in place unless a subscriber still holds it (hot_path.reusable)
        self._wheel_msg = cv.joint_state_msg(msg.header.stamp, self.names, angles, rates,
                                             reuse=reusable(self._wheel_msg))
        self.pub.publish(self._wheel_msg)

    def _check_watchdog(self) -> None:
        stale = self.watchdog.check(self.get_clock().now().nanoseconds * 1e-9)
        sh = self.shaper
        counts = dict(clipped=sh.clipped, rate_limited=sh.rate_limited, held_at_standstill=sh.held,
                      dropped=self.drops.total, stale_trips=self.watchdog.trips, stamps_refused=self.watchdog.refused)
        if stale:
            self.diag.update(ERROR, "steer_cmd stale", **counts)
        elif self._last_drop:
            self.diag.update(WARN, f"dropped messages: {self._last_drop}", **counts)
        else:
            self.diag.update(OK, "converting", **counts)
        self._last_drop = ""

    def close(self) -> None:
        write_receive_log(self.p["stats_file"], self.receive_log)


main = main_for("wheel_angles")

if __name__ == "__main__":
    raise SystemExit(main())
