"""ROS message <-> core data conversions, with validation.

Every `*_from_msg` raises MalformedMessage (a ValueError naming the field) for NaN/Inf, a wrong
array size or unknown joint names, so nodes can drop the message and count it. Layouts of the
standard messages used with a project meaning (docs/ros.md):
- Reference horizon, trajectory_msgs/JointTrajectory, one per odometry sample and the only
  input of the controller: joint_names = HORIZON_JOINTS (awoisv_ros.topic_layout), point k
  holds their values at MPC stage k, time_from_start = k * mpc_period; point 0's `effort` holds
  the measured Frenet state the horizon was looked up for, FRENET_STATE_FIELDS (s, d (m, > 0
  left), e_psi (rad), beta (rad), r (rad/s), v (m/s)); the other points' effort is empty.
- steer_cmd, geometry_msgs/Vector3Stamped: x = theta_R, y = beta_R (rad), z = 0.
- speed_cmd, geometry_msgs/Vector3Stamped: x = speed set-point (m/s), y = acceleration limit
  (m/s^2, > 0), z = 1 for a safe stop (hold wheels, decelerate at y to standstill) else 0.
"""
from __future__ import annotations

import array
import functools
import math
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Quaternion, Vector3Stamped
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from ..topic_layout import FRENET_STATE_FIELDS, HORIZON_JOINTS

NS = 1_000_000_000


class MalformedMessage(ValueError):
    """A message that cannot be used (NaN/Inf, wrong size, wrong layout)."""


# ---- time ---------------------------------------------------------------------------------------
def stamp_from_ns(t_ns: int) -> Time:
    return Time(sec=int(t_ns // NS), nanosec=int(t_ns % NS))


def ns_from_stamp(stamp) -> int:
    """Nanoseconds of a builtin_interfaces Time or Duration (sec, nanosec)."""
    return int(stamp.sec) * NS + int(stamp.nanosec)


def seconds_from_stamp(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


# ---- helpers ------------------------------------------------------------------------------------
def yaw_quaternion(yaw: float) -> Quaternion:
    return Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw))


def quaternion_yaw(q) -> float:
    """Yaw (rad, (-pi, pi]) of a quaternion; the roll and pitch parts are ignored."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _finite(field: str, *values: float) -> None:
    for v in values:
        if not math.isfinite(v):
            raise MalformedMessage(f"{field}: {v} is not finite")


def speed_and_sideslip(vx: float, vy: float) -> tuple[float, float]:
    """Signed speed v (m/s, sign of vx) and sideslip beta (rad, (-pi/2, pi/2]) of a body velocity."""
    if vx != 0.0:
        return math.copysign(math.hypot(vx, vy), vx), math.atan(vy / vx)
    return vy, (math.pi / 2 if vy != 0.0 else 0.0)


# ---- odometry -----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Pose2D:
    """Planar pose and body twist: x, y (m), psi (rad), vx, vy (m/s, body), r (rad/s)."""

    x: float
    y: float
    psi: float
    vx: float
    vy: float
    r: float

    @property
    def v(self) -> float:
        return speed_and_sideslip(self.vx, self.vy)[0]

    @property
    def beta(self) -> float:
        return speed_and_sideslip(self.vx, self.vy)[1]


def odometry_msg(stamp: Time, frame_id: str, child_frame_id: str, x: float, y: float, yaw: float,
                 vx: float, vy: float, r: float, pose_var=None, twist_var=None) -> Odometry:
    """Odometry with planar pose/twist; pose_var/twist_var: variances of (x, y, yaw) and (vx, vy, r)."""
    msg = Odometry()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    _set_planar_state(msg, x, y, yaw, vx, vy, r)
    if pose_var is not None:
        cov = np.zeros(36)
        cov[[0, 7, 35]] = pose_var
        msg.pose.covariance = cov
    if twist_var is not None:
        cov = np.zeros(36)
        cov[[0, 7, 35]] = twist_var
        msg.twist.covariance = cov
    return msg


def _set_planar_state(msg: Odometry, x: float, y: float, yaw: float, vx: float, vy: float, r: float) -> None:
    """Write the planar pose (m, rad) and body twist (m/s, rad/s) of an Odometry in place (the
    orientation's x, y stay 0, as in a new message)."""
    p = msg.pose.pose
    p.position.x, p.position.y = float(x), float(y)
    half_yaw = 0.5 * float(yaw)
    p.orientation.z, p.orientation.w = math.sin(half_yaw), math.cos(half_yaw)
    t = msg.twist.twist
    t.linear.x, t.linear.y, t.angular.z = float(vx), float(vy), float(r)


def pose_from_odometry(msg: Odometry) -> Pose2D:
    p, q, t = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    _finite("odometry pose", p.x, p.y, q.x, q.y, q.z, q.w)
    _finite("odometry twist", t.linear.x, t.linear.y, t.angular.z)
    if abs(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w - 1.0) > 1e-3:
        raise MalformedMessage("odometry orientation: quaternion is not normalised")
    return Pose2D(p.x, p.y, quaternion_yaw(q), t.linear.x, t.linear.y, t.angular.z)


# ---- reference horizon --------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class HorizonData:
    """Decoded reference horizon: arrays of the N+1 stages (units as in ReferenceHorizon), dt (s),
    and the measured Frenet state it belongs to (FRENET_STATE_FIELDS order and units)."""

    s: np.ndarray
    kappa: np.ndarray
    e_psi_ref: np.ndarray
    v_ref: np.ndarray
    v_cmd: np.ndarray
    psi_path: np.ndarray
    dt: float
    state: tuple[float, float, float, float, float, float]


def horizon_msg(stamp: Time, frame_id: str, horizon, v_cmd, state,
                reuse: JointTrajectory | None = None) -> JointTrajectory:
    """JointTrajectory of a ReferenceHorizon plus the speed set-points v_cmd (m/s) per stage and
    the measured Frenet state `state` (FRENET_STATE_FIELDS) in point 0's effort.

    reuse: a message returned by an earlier call, refilled in place and returned when it has the
    same stages (count and spacing); building the N+1 point objects is most of the cost of a new
    message. Its publisher must be done with it: a DDS publish has serialised it already, and an
    in-process subscriber must not keep it beyond its callback (intra_process.py).
    """
    by_name = {"s": horizon.s, "kappa": horizon.kappa, "e_psi_ref": horizon.e_psi_ref, "v_ref": horizon.v_ref,
               "v_cmd": v_cmd, "psi_path": horizon.psi_path}
    columns = [by_name[name] for name in HORIZON_JOINTS]
    stages, width, dt_ns = horizon.s.size, len(columns), round(horizon.dt * NS)
    table = np.empty((stages, width))
    for j, column in enumerate(columns):   # column assignment broadcasts a scalar v_cmd
        table[:, j] = column
    values = array.array("d", table.tobytes())   # row-major: stage k is values[k w:(k + 1) w]
    msg = reuse
    if msg is None or len(msg.points) != stages or ns_from_stamp(msg.points[1].time_from_start) != dt_ns:
        msg = JointTrajectory()
        msg.joint_names = list(HORIZON_JOINTS)
        msg.points = [JointTrajectoryPoint(time_from_start=Duration(sec=k * dt_ns // NS, nanosec=k * dt_ns % NS))
                      for k in range(stages)]
    for k, point in enumerate(msg.points):
        point.positions = values[k * width:(k + 1) * width]
    msg.points[0].effort = array.array("d", state)
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    return msg


def horizon_from_msg(msg: JointTrajectory) -> HorizonData:
    if tuple(msg.joint_names) != HORIZON_JOINTS:
        raise MalformedMessage(f"reference_horizon joint_names: expected {list(HORIZON_JOINTS)}, "
                               f"got {list(msg.joint_names)}")
    points = msg.points
    if len(points) < 2:
        raise MalformedMessage("reference_horizon points: need at least 2 stages")
    width = len(HORIZON_JOINTS)
    rows = [p.positions for p in points]   # array.array('d') (the generated field type)
    if any(len(row) != width for row in rows):
        raise MalformedMessage(f"reference_horizon positions: need {width} values per point")
    table = np.frombuffer(b"".join(rows)).reshape(len(rows), width)
    if not np.isfinite(table).all():
        raise MalformedMessage("reference_horizon positions: NaN/Inf")
    state = points[0].effort
    if len(state) != len(FRENET_STATE_FIELDS):
        raise MalformedMessage(f"reference_horizon points[0].effort: need the {len(FRENET_STATE_FIELDS)} "
                               f"Frenet state values {list(FRENET_STATE_FIELDS)}, got {len(state)}")
    _finite("reference_horizon Frenet state", *state)
    offsets = [p.time_from_start for p in points]
    times = [d.sec + 1e-9 * d.nanosec for d in offsets]   # s
    dt = times[1] - times[0]
    if dt <= 0.0 or any(abs(b - a - dt) > 1e-6 for a, b in zip(times, times[1:])):
        raise MalformedMessage("reference_horizon time_from_start: stages must be equally spaced")
    return HorizonData(**dict(zip(HORIZON_JOINTS, table.T.copy())), dt=dt, state=tuple(state))


# ---- commands -----------------------------------------------------------------------------------
def vector3_msg(stamp: Time, x: float, y: float, z: float = 0.0, frame_id: str = "base_link",
                reuse: Vector3Stamped | None = None) -> Vector3Stamped:
    """Vector3Stamped command (layouts in the module doc). reuse: a message returned by an earlier
    call, refilled in place and returned; as for horizon_msg, its publisher must be done with it."""
    msg = Vector3Stamped() if reuse is None else reuse
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.vector.x, msg.vector.y, msg.vector.z = float(x), float(y), float(z)
    return msg


def steer_from_msg(msg: Vector3Stamped, limit: float = math.pi / 2) -> tuple[float, float]:
    """(theta_R, beta_R) in rad; both must lie in (-limit, limit)."""
    theta, beta = msg.vector.x, msg.vector.y
    _finite("steer_cmd", theta, beta)
    if abs(theta) >= limit or abs(beta) >= limit:
        raise MalformedMessage(f"steer_cmd: theta_R = {theta:.4f}, beta_R = {beta:.4f} rad outside "
                               f"(-{limit:.4f}, {limit:.4f})")
    return theta, beta


@dataclass(frozen=True)
class SpeedCommand:
    """Decoded speed_cmd: set-point (m/s), acceleration limit (m/s^2), safe-stop request."""

    speed: float
    accel_limit: float
    safe_stop: bool


def speed_from_msg(msg: Vector3Stamped) -> SpeedCommand:
    v, a, flag = msg.vector.x, msg.vector.y, msg.vector.z
    _finite("speed_cmd", v, a, flag)
    if a <= 0.0:
        raise MalformedMessage(f"speed_cmd y (acceleration limit): must be > 0, got {a}")
    if flag not in (0.0, 1.0):
        raise MalformedMessage(f"speed_cmd z (safe stop): must be 0 or 1, got {flag}")
    return SpeedCommand(v, a, flag == 1.0)


# ---- wheels -------------------------------------------------------------------------------------
def wheel_joint_names(n_axles: int) -> list[str]:
    """Steering joint names in the project's wheel order (axle 1 left, axle 1 right, ...)."""
    return [f"axle{i}_{side}_steer" for i in range(1, n_axles + 1) for side in ("left", "right")]


def _doubles(values) -> array.array:
    """float64[] field value (the generated type, array.array('d')) from a 1-D sequence of numbers,
    copied as one buffer rather than element by element (TypeError for anything else)."""
    vec = np.asarray(values, dtype=float)
    if vec.ndim != 1:
        raise TypeError(f"a float64[] field needs a 1-D sequence of numbers, got shape {vec.shape}")
    return array.array("d", vec.tobytes())


def joint_state_msg(stamp: Time, names, position, velocity=None,
                    reuse: JointState | None = None) -> JointState:
    """JointState of `names` (rad, rad/s). reuse: a message returned by an earlier call for the
    same names, refilled in place and returned; as for horizon_msg, its publisher must be done
    with it."""
    msg = reuse
    if msg is None or msg.name != list(names):
        msg = JointState()
        msg.name = list(names)
    msg.header.stamp = stamp
    msg.position = _doubles(position)
    msg.velocity = _doubles(() if velocity is None else velocity)
    return msg


@functools.lru_cache(maxsize=16)
def _joint_order(msg_names: tuple, names: tuple) -> tuple[np.ndarray | None, tuple[str, ...]]:
    """(read-only indices of `names` in `msg_names`, ()) or (None, the missing names)."""
    index = {n: i for i, n in enumerate(msg_names)}
    missing = tuple(n for n in names if n not in index)
    if missing:
        return None, missing
    order = np.array([index[n] for n in names], dtype=np.intp)
    order.flags.writeable = False
    return order, ()


def joint_positions(msg: JointState, names) -> tuple[np.ndarray, np.ndarray | None]:
    """(positions, velocities or None) of `names` in that order; all joints must be present."""
    order, missing = _joint_order(tuple(msg.name), tuple(names))
    if missing:
        raise MalformedMessage(f"joint_state name: missing joints {list(missing)}")
    if len(msg.position) != len(msg.name):
        raise MalformedMessage(f"joint_state position: {len(msg.position)} values for {len(msg.name)} names")
    pos = np.asarray(msg.position, dtype=float)[order]
    if not np.isfinite(pos).all():
        raise MalformedMessage("joint_state position: NaN/Inf")
    vel = None
    if len(msg.velocity):
        if len(msg.velocity) != len(msg.name):
            raise MalformedMessage(f"joint_state velocity: {len(msg.velocity)} values for {len(msg.name)} names")
        vel = np.asarray(msg.velocity, dtype=float)[order]
        if not np.isfinite(vel).all():
            raise MalformedMessage("joint_state velocity: NaN/Inf")
    return pos, vel
