"""wheel_angles: theta_R-beta_R -> per-wheel steering angles (sensor_msgs/JointState).

position = commanded angle (rad), velocity = its rate over the last step (rad/s). The angles come
from the ICR geometry (awoisv_ros.kinematics.wheel_angles), are clipped to +-angle_limit and
rate-limited to steer_rate_max against the previous command (elapsed time from the stamps), and
held while the vehicle stands still with no motion demanded (no steering in place).
"""
from __future__ import annotations

import math

import numpy as np
from rclpy.node import Node

from .. import kinematics
from ..vehicle import VEHICLE_FILE, VehicleParams
from . import conversions as cv
from . import qos
from .diagnostics import ERROR, OK, WARN, DiagnosticReporter
from .params import Param, config_path, declare, non_negative, positive
from .runtime import main_for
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
)


class WheelAnglesNode(Node):
    def __init__(self, **kwargs):
        super().__init__("wheel_angles", **kwargs)
        self.p = p = declare(self, PARAMS)
        self.vehicle = VehicleParams.from_yaml(config_path(p["vehicle_file"], VEHICLE_FILE))
        self.positions = self.vehicle.wheel_positions
        self.names = cv.wheel_joint_names(self.vehicle.n_axles)
        self.limit = min(p["angle_limit"], self.vehicle.steer_max)
        self.rate = p["steer_rate_max"] or self.vehicle.steer_rate_max
        self.angles: np.ndarray | None = None   # last commanded angles (rad)
        self.last_stamp_ns: int | None = None
        self.actual: np.ndarray | None = None   # latest wheel_state angles (rad)
        self.speed = 0.0                        # latest measured signed speed (m/s)
        self.set_point = None                   # latest SpeedCommand
        self.clipped = self.rate_limited = self.held = 0
        self.drops = DropCounter()
        self._last_drop = ""
        self.watchdog = FreshnessWatchdog(("steer_cmd",), p["control_period"], p["watchdog_periods"])
        self.diag = DiagnosticReporter(self, "wheel angles", p["diagnostics_period"])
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
            self.actual = cv.joint_positions(msg, self.names)[0]
        except cv.MalformedMessage as exc:
            self._drop("malformed wheel_state", str(exc))
            return
        if self._wheel_state_sub is not None:
            self.destroy_subscription(self._wheel_state_sub)
            self._wheel_state_sub = None

    def _standstill(self) -> bool:
        if not self.p["hold_at_standstill"] or abs(self.speed) >= self.p["standstill_speed"]:
            return False
        sp = self.set_point
        return sp is None or sp.safe_stop or abs(sp.speed) < self.p["standstill_speed"]

    def command(self, theta_r: float, beta_r: float, stamp_ns: int) -> tuple[np.ndarray, np.ndarray]:
        """Angles (rad) and rates (rad/s) for one theta_R-beta_R command stamped stamp_ns."""
        previous = self.angles if self.angles is not None else self.actual
        # theta_R, beta_R: finite and inside (-pi/2, pi/2) (steer_from_msg); positions: the vehicle's
        target = kinematics.wheel_angles_unchecked(theta_r, beta_r, self.positions, previous=previous)
        # np.minimum/np.maximum instead of np.clip (same values): a fraction of its call overhead
        clipped = np.minimum(np.maximum(target, -self.limit), self.limit)
        self.clipped += int((clipped != target).any())
        if previous is not None and self._standstill():
            clipped = np.array(previous, dtype=float)
            self.held += 1
        dt = 0.0
        if previous is not None and self.last_stamp_ns is not None:
            dt = min(max((stamp_ns - self.last_stamp_ns) * 1e-9, 0.0), self.watchdog.timeout)
        if previous is not None:
            step = self.rate * dt
            limited = previous + np.minimum(np.maximum(clipped - previous, -step), step)
            self.rate_limited += int((limited != clipped).any())
            clipped = limited
        rates = (clipped - previous) / dt if previous is not None and dt > 0 else np.zeros_like(clipped)
        self.angles, self.last_stamp_ns = clipped, stamp_ns
        return clipped, rates

    def _on_steer(self, msg) -> None:
        try:
            theta_r, beta_r = cv.steer_from_msg(msg)
        except cv.MalformedMessage as exc:
            self._drop("malformed steer_cmd", str(exc))
            return
        angles, rates = self.command(theta_r, beta_r, cv.ns_from_stamp(msg.header.stamp))
        self.pub.publish(cv.joint_state_msg(msg.header.stamp, self.names, angles, rates))
        self.watchdog.feed("steer_cmd", cv.ns_from_stamp(msg.header.stamp) * 1e-9)

    def _check_watchdog(self) -> None:
        stale = self.watchdog.check(self.get_clock().now().nanoseconds * 1e-9)
        counts = dict(clipped=self.clipped, rate_limited=self.rate_limited, held_at_standstill=self.held,
                      dropped=self.drops.total, stale_trips=self.watchdog.trips)
        if stale:
            self.diag.update(ERROR, "steer_cmd stale", **counts)
        elif self._last_drop:
            self.diag.update(WARN, f"dropped messages: {self._last_drop}", **counts)
        else:
            self.diag.update(OK, "converting", **counts)
        self._last_drop = ""


main = main_for("wheel_angles")

if __name__ == "__main__":
    raise SystemExit(main())
