"""Topic table of the ROS 2 layer: name, message type and QoS of every project topic.

The table is the single source for publishers, subscribers, the recorder and docs/ros.md.
High-rate (50 Hz) data and commands are best-effort, keep-last 1 (the ROS norm: a late sample is
worth less than the next one, and a stuck reader must not back-pressure the 50 Hz loop); the
reference path is latched (reliable, transient-local); diagnostics and /clock are reliable.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from ..topic_layout import FRENET_STATE_FIELDS, HORIZON_JOINTS
from . import faults, intra_process

HIGH_RATE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                       reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.VOLATILE)
LATCHED = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1,
                     reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
RELIABLE = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10,
                      reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
PROFILES = {"high_rate": HIGH_RATE, "latched": LATCHED, "reliable": RELIABLE}
RECORDER_DEPTH = 100  # samples buffered per topic by the recorder's subscriptions


@dataclass(frozen=True)
class Topic:
    """One project topic: ROS name, message type 'pkg/msg/Type', QoS profile key, who publishes."""

    name: str
    msgtype: str
    qos_key: str
    publisher: str
    content: str

    @property
    def qos(self) -> QoSProfile:
        return PROFILES[self.qos_key]

    @property
    def msg_class(self):
        pkg, _, cls = self.msgtype.split("/")
        return getattr(importlib.import_module(f"{pkg}.msg"), cls)


_TABLE = (
    Topic("/odom", "nav_msgs/msg/Odometry", "high_rate", "plant_simulator",
          "measured pose (frame odom) and body twist (child base_link) of the CG"),
    Topic("/awoisv/ground_truth", "nav_msgs/msg/Odometry", "high_rate", "plant_simulator",
          "true pose and body twist of the CG, no noise (simulation only; reference of the report)"),
    Topic("/awoisv/wheel_state", "sensor_msgs/msg/JointState", "high_rate", "plant_simulator",
          "actual wheel steering angles (position, rad) and rates (velocity, rad/s)"),
    Topic("/clock", "rosgraph_msgs/msg/Clock", "reliable", "plant_simulator",
          "simulated time (sim-time mode only)"),
    Topic("/awoisv/reference_path", "nav_msgs/msg/Path", "latched", "path_preprocessor",
          "reference path (frame odom), pose orientation = path heading"),
    Topic("/awoisv/reference_horizon", "trajectory_msgs/msg/JointTrajectory", "high_rate",
          "path_preprocessor", f"reference at the N+1 MPC stages (joints {', '.join(HORIZON_JOINTS)}) and, in "
          f"point 0's effort, the measured Frenet state ({', '.join(FRENET_STATE_FIELDS)})"),
    Topic("/awoisv/steer_cmd", "geometry_msgs/msg/Vector3Stamped", "high_rate", "mpc_solver",
          "x = theta_R, y = beta_R (rad), z = 0"),
    Topic("/awoisv/speed_cmd", "geometry_msgs/msg/Vector3Stamped", "high_rate", "mpc_solver",
          "x = speed set-point (m/s), y = acceleration limit (m/s^2), z = 1 safe stop / 0 drive"),
    Topic("/awoisv/mpc_status", "diagnostic_msgs/msg/DiagnosticArray", "high_rate", "mpc_solver",
          "per-cycle solver status, iterations, solve time, tube and filter error"),
    Topic("/awoisv/wheel_cmd", "sensor_msgs/msg/JointState", "high_rate", "wheel_angles",
          "commanded wheel steering angles (position, rad) and rates (velocity, rad/s)"),
    Topic("/awoisv/path_input", "nav_msgs/msg/Path", "latched", "external (optional)",
          "path to track when path_preprocessor has path_source = topic"),
    Topic("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", "reliable", "all nodes",
          "node health: watchdogs, dropped messages, ECU state and counters"),
)
TOPICS = {t.name: t for t in _TABLE}
ODOM, WHEEL_STATE, CLOCK, REFERENCE_PATH = "/odom", "/awoisv/wheel_state", "/clock", "/awoisv/reference_path"
GROUND_TRUTH = "/awoisv/ground_truth"
REFERENCE_HORIZON = "/awoisv/reference_horizon"
STEER_CMD, SPEED_CMD, MPC_STATUS = "/awoisv/steer_cmd", "/awoisv/speed_cmd", "/awoisv/mpc_status"
WHEEL_CMD, DIAGNOSTICS, PATH_INPUT = "/awoisv/wheel_cmd", "/diagnostics", "/awoisv/path_input"


def recorder_qos(topic: Topic) -> QoSProfile:
    """Subscription QoS of the recorder: the topic's reliability and durability, deeper buffer."""
    base = topic.qos
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(base.depth, RECORDER_DEPTH),
                      reliability=base.reliability, durability=base.durability)


def publisher(node, name: str):
    """Publisher of a table topic with its type and QoS (with in-process hand-over when the
    topic's publisher is composed with subscribers, see intra_process.py, and the node's topic
    faults when fault injection is on, see faults.py)."""
    topic = TOPICS[name]
    pub = node.create_publisher(topic.msg_class, name, topic.qos)
    pub = intra_process.LocalPublisher(pub, name) if intra_process.is_local(name) else pub
    return faults.wrap_publisher(node, pub, name)   # the publisher itself unless a fault is set


def subscription(node, name: str, callback):
    """Subscription to a table topic with its type and QoS (in-process when its publisher is
    composed in this process)."""
    if intra_process.is_local(name):
        return intra_process.subscribe(name, callback)
    topic = TOPICS[name]
    if intra_process.active():
        callback = intra_process.batched(callback)
    return node.create_subscription(topic.msg_class, name, callback, topic.qos)
