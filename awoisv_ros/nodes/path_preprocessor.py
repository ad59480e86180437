"""path_preprocessor: reference path, and per odometry sample the reference horizon for the controller.

Loads a scenario (or takes a nav_msgs/Path on /awoisv/path_input), publishes it latched on
/awoisv/reference_path and, for every odometry sample, one message: the reference at the N+1 MPC
stages with the measured Frenet state it was looked up for, stamped with the odometry stamp
(the controller's only input: one serialisation, transport and wake-up per state). Reports
'finished' on /diagnostics when the scenario's stop rule (or `duration`) is met.

Refused input (WARN diagnostic, counted, nothing published for it): odometry in another frame,
not newer than the last, or stamped outside [now - max_stamp_age, now + max_stamp_future] of the
node clock (a clock that jumps back forgets the last stamp, so the node recovers); a Path in
another frame than `frame_id`, with more than `max_path_poses` poses or fewer than 2 finite ones.
"""
from __future__ import annotations

import time

import numpy as np
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
from rclpy.node import Node

from ..control.config import LIMITS as CONTROLLER_LIMITS
from ..frenet import ReferencePath, StopRule, load_scenario
from ..frenet.horizon import horizon_speed
from . import conversions as cv
from . import qos
from .diagnostics import ERROR, OK, WARN, DiagnosticReporter
from .hot_path import reusable
from .params import STAMP_PARAMS, Param, declare, non_negative, one_of, positive, stamp_window
from .runtime import main_for
from .sample_log import receive_log, write_receive_log
from .watchdog import DropCounter, FreshnessWatchdog

PARAMS = (
    Param("scenario", "case3", "-", "scenario name (config/scenarios) or scenario YAML file",
          default_file="config/scenarios/case3.yaml"),
    Param("speed", 0.0, "m/s", "peak target speed override (0: the scenario's own)", non_negative, ">= 0"),
    Param("path_source", "scenario", "-", "scenario | topic (nav_msgs/Path on /awoisv/path_input)",
          one_of("scenario", "topic"), "scenario or topic"),
    Param("topic_path_speed", 2.0, "m/s", "constant reference speed of a path taken from the topic",
          positive, "> 0"),
    Param("horizon", 20, "stages", "MPC horizon N; must equal mpc_solver.horizon", positive, "> 0",
          CONTROLLER_LIMITS["horizon"]),
    Param("mpc_period", 0.25, "s", "spacing of the MPC stages; must equal mpc_solver.mpc_period",
          positive, "> 0", CONTROLLER_LIMITS["mpc_period"]),
    Param("control_period", 0.02, "s", "odometry period (time base of the watchdog)", positive, "> 0",
          CONTROLLER_LIMITS["control_period"]),
    Param("watchdog_periods", 3, "periods", "odometry older than this -> ERROR diagnostic", positive, "> 0"),
    Param("duration", 0.0, "s", "report 'finished' after this time from the first odometry "
          "(0: the scenario's stop rule only)", non_negative, ">= 0"),
    Param("frame_id", "odom", "-", "frame of /odom and of /awoisv/reference_path"),
    Param("path_publish_spacing", 0.5, "m", "pose spacing of /awoisv/reference_path", positive, "> 0"),
    Param("search_window", 5.0, "m", "half-width of the projection search around the previous s",
          positive, "> 0"),
    Param("diagnostics_period", 0.5, "s", "period of the /diagnostics status", positive, "> 0"),
    Param("stats_file", "", "-", "real time: write the odometry receive times (JSON) here at shutdown ('' = off)"),
    Param("max_path_poses", 20000, "poses", "refuse a /awoisv/path_input Path with more poses", positive, "> 0"),
    *STAMP_PARAMS,
)


class PathPreprocessorNode(Node):
    def __init__(self, **kwargs):
        super().__init__("path_preprocessor", **kwargs)
        self.p = p = declare(self, PARAMS)
        self.path: ReferencePath | None = None
        self.stop_rule = StopRule()
        self.s_hint: float | None = None
        self.t_first_ns: int | None = None
        self.last_stamp_ns = -1
        # real time with a stats file: (odometry stamp, wall receive time) in ns, bounded (sample_log)
        self.receive_log = receive_log(p["stats_file"], self.get_parameter("use_sim_time").value)
        self.finished = False
        self._horizon_msg = None   # refilled each sample (conversions.horizon_msg)
        self.drops = DropCounter()
        self._last_drop = ""
        self.watchdog = FreshnessWatchdog(("odom",), p["control_period"], p["watchdog_periods"],
                                          window=stamp_window(p))
        self.diag = DiagnosticReporter(self, "reference", p["diagnostics_period"])
        self.path_pub = qos.publisher(self, qos.REFERENCE_PATH)
        self.horizon_pub = qos.publisher(self, qos.REFERENCE_HORIZON)
        if p["path_source"] == "scenario":
            scenario = load_scenario(p["scenario"], speed=p["speed"] or None)
            self.stop_rule = scenario.stop_rule(p["duration"])
            self._set_path(scenario.path)
        else:
            qos.subscription(self, qos.PATH_INPUT, self._on_path)
        qos.subscription(self, qos.ODOM, self._on_odom)
        self.create_timer(p["control_period"], self._check_watchdog)

    # ---- path ------------------------------------------------------------------------------------
    def _set_path(self, path: ReferencePath) -> None:
        self.path = path
        self.s_hint = None
        n = max(2, int(np.ceil(path.length / self.p["path_publish_spacing"])) + 1)
        s = np.linspace(0.0, path.length, n)
        xy, psi = path.position(s), path.heading(s)
        msg = Path()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = self.p["frame_id"]
        for (x, y), yaw in zip(xy, psi):
            pose = PoseStamped()
            pose.header = msg.header
            pose.pose.position.x, pose.pose.position.y = float(x), float(y)
            pose.pose.orientation = cv.yaw_quaternion(float(yaw))
            msg.poses.append(pose)
        self.path_pub.publish(msg)
        self.get_logger().info(f"reference path: {path.length:.1f} m, {n} poses published")

    def _on_path(self, msg: Path) -> None:
        try:
            if msg.header.frame_id != self.p["frame_id"]:
                raise ValueError(f"path_input: header.frame_id {msg.header.frame_id!r}, expected "
                                 f"{self.p['frame_id']!r} (no transforms here)")
            if len(msg.poses) > self.p["max_path_poses"]:
                raise ValueError(f"path_input: {len(msg.poses)} poses, more than max_path_poses = "
                                 f"{self.p['max_path_poses']}")
            xy = np.array([[ps.pose.position.x, ps.pose.position.y] for ps in msg.poses], dtype=float)
            if xy.shape[0] < 2 or not np.all(np.isfinite(xy)):
                raise ValueError("path_input: need >= 2 finite poses")
            path = ReferencePath.from_xy(xy, dedupe=True, v_ref=self.p["topic_path_speed"])
        except ValueError as exc:
            self._drop("bad path", str(exc))
            return
        self.stop_rule = StopRule(path.length).within(self.p["duration"])
        self._set_path(path)

    # ---- per sample ------------------------------------------------------------------------------
    def _drop(self, reason: str, detail: str) -> None:
        if self.drops.drop(reason):
            self.get_logger().warning(f"dropped message ({reason}, {self.drops.counts[reason]} so far): {detail}")
        self._last_drop = reason

    def _on_odom(self, msg) -> None:
        received_ns = time.time_ns()
        stamp_ns = cv.ns_from_stamp(msg.header.stamp)
        if self.path is None:
            self._drop("no path yet", "waiting for /awoisv/path_input")
            return
        now = self._now()
        if self.last_stamp_ns * 1e-9 > now + self.watchdog.window.max_future:
            self.get_logger().warning(f"node clock {now:.3f} s fell behind the last odometry stamp "
                                      f"{self.last_stamp_ns * 1e-9:.3f} s (clock jumped back): forgotten")
            self.last_stamp_ns = -1
        refusal = self.watchdog.window.refusal(stamp_ns * 1e-9, now)
        if refusal:
            self._drop("odometry stamp refused", refusal)
            return
        try:
            if msg.header.frame_id != self.p["frame_id"]:
                raise cv.MalformedMessage(f"odometry header.frame_id {msg.header.frame_id!r}, "
                                          f"expected {self.p['frame_id']!r}")
            if stamp_ns <= self.last_stamp_ns:
                raise cv.MalformedMessage(f"odometry stamp {stamp_ns} ns not after the previous one")
            pose = cv.pose_from_odometry(msg)
        except cv.MalformedMessage as exc:
            self._drop("malformed odometry", str(exc))
            return
        self.last_stamp_ns = stamp_ns
        if self.receive_log is not None:
            self.receive_log.add(stamp_ns, received_ns)
        if self.t_first_ns is None:
            self.t_first_ns = stamp_ns
        path, p = self.path, self.p
        s, d, e_psi = path.frenet_state(pose.x, pose.y, pose.psi, s_hint=self.s_hint, window=p["search_window"])
        self.s_hint = s
        v, beta = cv.speed_and_sideslip(pose.vx, pose.vy)
        horizon = path.horizon(s, horizon_speed(v), p["mpc_period"], p["horizon"])
        v_cmd = path.speed_profile.command(horizon.s)
        # Refilled in place unless a subscriber still holds it (hot_path.reusable)
        self._horizon_msg = cv.horizon_msg(msg.header.stamp, p["frame_id"], horizon, v_cmd,
                                           (s, d, e_psi, beta, pose.r, v), reuse=reusable(self._horizon_msg))
        self.horizon_pub.publish(self._horizon_msg)
        self.watchdog.admit("odom", stamp_ns * 1e-9, now)
        t_run = (stamp_ns - self.t_first_ns) * 1e-9
        if self.stop_rule.finished(s, t_run) and not self.finished:
            self.finished = True
            self.get_logger().info(f"scenario finished at s = {s:.2f} m, t = {t_run:.2f} s")
        self.diag.values.update(s=s, d=d, e_psi=e_psi, t=t_run, finished=self.finished)
        if self.finished and self.diag.message != "finished":
            self.diag.update(OK, "finished")

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _check_watchdog(self) -> None:
        now = self._now()
        stale = self.watchdog.check(now)
        counts = dict(stale_trips=self.watchdog.trips, dropped=self.drops.total,
                      odom_age_s=self.watchdog.age("odom", now))
        if stale:
            cause = f" ({self._last_drop})" if self._last_drop else ""
            self.diag.update(ERROR, f"odometry stale{cause}", **counts)
        elif self._last_drop:
            self.diag.update(WARN, f"dropped messages: {self._last_drop}", **counts)
        else:
            self.diag.update(OK, "finished" if self.finished else "tracking", **counts)
        self._last_drop = ""


    def close(self) -> None:
        write_receive_log(self.p["stats_file"], self.receive_log)


main = main_for("path_preprocessor")

if __name__ == "__main__":
    raise SystemExit(main())
