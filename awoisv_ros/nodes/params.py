"""Typed ROS parameter declarations with units (one table per node, checked against config/nodes.yaml).

`Param(name, default, unit, description, check, rule, limit)`: the ROS type follows the default
(bool, int, float, str, list of float, list of str); `limit` (config_check.Limit) is the physical
range (COMMON_LIMITS by name when not given), declared to ROS as a FloatingPointRange/IntegerRange.
Nodes declare their table with
`declare(node, PARAMS)`, which returns a plain dict and raises ConfigError naming the parameter
(and the params files) for a wrong type, a value outside its range or `check`, or a parameter in
the files that the node does not declare. `check_params_files` runs the same checks on the files
before any node starts (the HIL runner), naming the file and the key.
`help_text` is what a node prints for --help. Config files are found by awoisv_ros.resources.
"""
from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.exceptions import ParameterException

from ..config_check import ConfigError, Limit, check_number, is_number, read_yaml
from ..resources import config_file, describe

_TYPES = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
          float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING}
_ARRAY_TYPES = {float: ParameterType.PARAMETER_DOUBLE_ARRAY, str: ParameterType.PARAMETER_STRING_ARRAY,
                int: ParameterType.PARAMETER_INTEGER_ARRAY}


# Physical ranges of the parameters several nodes share (or that have no better home), by name;
# a Param without its own `limit` takes the one listed here. Values beyond these are typos or
# nonsense on a HIL bench (a 1e6 s control period, a 1e4 m/s speed) and are refused at start.
COMMON_LIMITS = {
    "control_period": Limit("s", 1e-3, 1.0),
    "diagnostics_period": Limit("s", 0.01, 60.0),
    "watchdog_periods": Limit("periods", 1, 1000),
    "can_bitrate": Limit("bit/s", 10_000, 1_000_000),          # classical CAN
    "speed": Limit("m/s", 0.0, 20.0),                           # DBC SpeedRef range
    "topic_path_speed": Limit("m/s", 0.0, 20.0, lo_open=True),
    "accel_limit": Limit("m/s^2", 0.0, 10.0, lo_open=True),     # DBC AccelLimit range
    "ecu_safe_deceleration": Limit("m/s^2", 0.0, 10.0, lo_open=True),
    "ecu_timeout_periods": Limit("periods", 1, 1000),
    "ecu_rearm_cycles": Limit("cycles", 1, 1000),
    "send_timeout": Limit("s", 1e-4, 1.0),
    "status_period": Limit("s", 0.01, 10.0),
    "lockstep_timeout": Limit("s", 1e-3, 3600.0),
    "startup_timeout": Limit("s", 0.0, 3600.0),
    "settle_time": Limit("s", 0.0, 60.0),
    "speed_kp": Limit("1/s", 0.0, 100.0),
    "speed_ki": Limit("1/s^2", 0.0, 100.0),
    "standstill_speed": Limit("m/s", 0.0, 1.0, lo_open=True),
    "steer_rate_max": Limit("rad/s", 0.0, 100.0),
    "path_publish_spacing": Limit("m", 0.01, 100.0),
    "search_window": Limit("m", 0.1, 1000.0),
    "duration": Limit("s", 0.0, 1e5),
    "max_rx_frames": Limit("frames", 1, 100_000),
    "max_path_poses": Limit("poses", 2, 1_000_000),
    "match_check_period": Limit("s", 1e-3, 10.0),
    "min_topic_subscribers": Limit("-", 0, 100),
    "min_odom_subscribers": Limit("-", 0, 100),
    "min_clock_subscribers": Limit("-", 0, 100),
    "min_ground_truth_subscribers": Limit("-", 0, 100),
}


@dataclass(frozen=True)
class Param:
    """A node parameter: default value (fixes the type), unit ('-' if none), description, check."""

    name: str
    default: Any
    unit: str
    description: str
    check: Callable[[Any], bool] | None = None
    rule: str = ""
    limit: Limit | None = None
    default_file: str = ""   # share-layout file the default stands for, e.g. config/vehicle_4axle.yaml

    def __post_init__(self) -> None:
        if self.limit is None and isinstance(self.default, (int, float)) and not isinstance(self.default, bool):
            object.__setattr__(self, "limit", COMMON_LIMITS.get(self.name))

    def describe_default(self) -> str:
        """The default, with the file it resolves to for file parameters."""
        if not self.default_file:
            return repr(self.default)
        return f"{self.default!r} -> {describe(self.default_file)}"

    @property
    def ros_type(self) -> int:
        if isinstance(self.default, (list, tuple)):
            if not self.default:
                raise ValueError(f"{self.name}: array defaults must be non-empty to fix the type")
            return _ARRAY_TYPES[type(self.default[0])]
        return _TYPES[type(self.default)]

    @property
    def type_name(self) -> str:
        if isinstance(self.default, (list, tuple)):
            return f"{type(self.default[0]).__name__}[]"
        return type(self.default).__name__


def positive(x) -> bool:
    return x > 0


def non_negative(x) -> bool:
    return x >= 0


def one_of(*choices):
    return lambda x: x in choices


def _descriptor(p: Param) -> ParameterDescriptor:
    text = f"{p.description} [{p.unit}]"
    if p.default_file:
        text += f"; default {p.describe_default()}"
    descriptor = ParameterDescriptor(name=p.name, type=p.ros_type, description=text)
    lim = p.limit
    if lim is not None and math.isfinite(lim.lo) and math.isfinite(lim.hi):
        if p.ros_type == ParameterType.PARAMETER_DOUBLE:
            descriptor.floating_point_range = [FloatingPointRange(from_value=float(lim.lo), to_value=float(lim.hi),
                                                                  step=0.0)]
        elif p.ros_type == ParameterType.PARAMETER_INTEGER:
            descriptor.integer_range = [IntegerRange(from_value=int(lim.lo), to_value=int(lim.hi), step=1)]
    return descriptor


def check_value(p: Param, value, key: str, file=None):
    """`value` of parameter `p` checked for its type (as ROS: no int for a double, no bool for a
    number), its limit and its check; ConfigError naming file and key."""
    default = p.default
    if isinstance(default, (list, tuple)):
        kind = type(default[0])
        if not isinstance(value, (list, tuple)) or not all(
                isinstance(v, kind) and not (kind is not bool and isinstance(v, bool)) for v in value):
            raise ConfigError(file, key, f"must be a list of {kind.__name__}, got {value!r}")
        value = list(value)
    elif isinstance(default, bool):
        if not isinstance(value, bool):
            raise ConfigError(file, key, f"must be true or false, got {value!r}")
    elif isinstance(default, (int, float)):
        if not is_number(value) or (isinstance(default, int) and not isinstance(value, int)) or \
                (isinstance(default, float) and not isinstance(value, float)):
            kind = "an integer" if isinstance(default, int) else "a float (e.g. 1.0)"
            raise ConfigError(file, key, f"must be {kind}, "
                              f"got {type(value).__name__} {value!r}")
        value = check_number(value, key, p.limit, integer=isinstance(default, int), file=file)
    elif not isinstance(value, str):
        raise ConfigError(file, key, f"must be a string, got {type(value).__name__} {value!r}")
    if p.check is not None and not p.check(value):
        raise ConfigError(file, key, f"{value!r}: {p.rule or 'out of range'}")
    return value


def params_file_args(argv) -> list[str]:
    """The files given as `--params-file FILE` in a node's command line."""
    return [argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "--params-file"]


def _params_files(argv) -> str:
    return ", ".join(params_file_args(argv)) or None


def declare(node, params) -> dict:
    """Declare every Param on `node` (values from --params-file or overrides) and return them;
    ConfigError for a bad value or for a parameter the node does not declare."""
    files = _params_files(sys.argv)
    where = f"{node.get_name()}."
    values = {}
    for p in params:
        default = list(p.default) if isinstance(p.default, tuple) else p.default
        try:
            value = node.declare_parameter(p.name, default, _descriptor(p)).value
        except ParameterException as exc:
            raise ConfigError(files, where + p.name, " ".join(str(exc).split())) from None
        if isinstance(value, (list, tuple)) or hasattr(value, "tolist"):
            value = list(value)
        values[p.name] = check_value(p, value, where + p.name, files)
    from .faults import FAULT_PARAMS  # late: faults imports this module; every node declares them

    common = {f.name for f in FAULT_PARAMS}
    unknown = sorted(n for n in getattr(node, "_parameter_overrides", {})
                     if not node.has_parameter(n) and n not in common)
    if unknown:
        raise ConfigError(files, where.rstrip("."), f"unknown parameter(s) {', '.join(unknown)}; declared: "
                          f"{', '.join(p.name for p in params)}")
    return values


def node_tables() -> dict:
    """Node name -> its Param table (imported here, late: the node modules import this one)."""
    from . import can_bridge, mpc_solver, path_preprocessor, plant_simulator, recorder, wheel_angles
    return {"path_preprocessor": path_preprocessor.PARAMS, "mpc_solver": mpc_solver.PARAMS,
            "wheel_angles": wheel_angles.PARAMS, "can_bridge": can_bridge.PARAMS,
            "plant_simulator": plant_simulator.PARAMS, "recorder": recorder.PARAMS}


ALL_NODES = "/**"   # the params-file key that applies to every node
_ROS_OWN = {"use_sim_time": Param("use_sim_time", False, "-", "rclpy: use /clock")}


def check_params_files(paths) -> dict:
    """Check ROS 2 params files (node: ros__parameters: {...}) against the node tables: structure,
    unknown nodes and parameters, types, ranges; later files override earlier ones. Returns
    node -> {parameter: value} merged; ConfigError naming the file and node.parameter."""
    from .faults import FAULT_PARAMS  # late: faults imports this module

    tables = node_tables()
    merged: dict[str, dict] = {}
    for path in paths:
        data = read_yaml(path, "ROS parameter")
        if not isinstance(data, dict) or not data:
            raise ConfigError(path, None, "expected a mapping node_name: {ros__parameters: {...}}")
        for node, block in data.items():
            if node != ALL_NODES and node not in tables:
                raise ConfigError(path, str(node), f"unknown node; expected {ALL_NODES} or one of "
                                  f"{', '.join(tables)}")
            if not isinstance(block, dict) or set(block) != {"ros__parameters"} or \
                    not isinstance(block["ros__parameters"], dict):
                raise ConfigError(path, node, "needs exactly one key, ros__parameters, holding a mapping")
            # every node declares the ROS and fault parameters; /** may set only those (it reaches all)
            table = {**_ROS_OWN, **{p.name: p for p in FAULT_PARAMS},
                     **({} if node == ALL_NODES else {p.name: p for p in tables[node]})}
            for key, value in block["ros__parameters"].items():
                if key not in table:
                    raise ConfigError(path, f"{node}.{key}", "unknown parameter (not declared by the node"
                                      + (" or not one every node declares)" if node == ALL_NODES else ")"))
                value = check_value(table[key], value, f"{node}.{key}", path)
                for target in (tables if node == ALL_NODES else (node,)):
                    merged.setdefault(target, {})[key] = value
    _check_core_files(merged, ", ".join(map(str, paths)))
    return merged


def _check_core_files(merged: dict, files: str) -> None:
    """The values the ROS-free core checks as a whole: the controller configuration and the
    vehicle and plant files the nodes name."""
    from ..control.config import MpcConfig
    from ..sim.config import PLANT_FILE, PlantConfig
    from ..vehicle import VEHICLE_FILE, VehicleParams

    controller = {k: v for k, v in merged.get("mpc_solver", {}).items() if k in MpcConfig.__dataclass_fields__}
    try:
        MpcConfig.from_dict(controller)
    except ConfigError as exc:
        raise ConfigError(files, f"mpc_solver.{exc.key}", exc.reason) from None
    for node, values in merged.items():
        if values.get("vehicle_file"):
            VehicleParams.from_yaml(config_path(values["vehicle_file"], VEHICLE_FILE))
        if values.get("plant_file"):
            PlantConfig.from_yaml(config_path(values["plant_file"], PLANT_FILE))


def nodes_file() -> Path:
    """config/nodes.yaml of the installed package (or the source tree)."""
    return config_file("nodes.yaml")


def mpc_file() -> Path:
    """config/mpc.yaml of the installed package (or the source tree)."""
    return config_file("mpc.yaml")


def config_path(value: str, default_name: str) -> Path:
    """A config file parameter: '' -> the package's `default_name` (e.g. 'vehicle_4axle.yaml'); an
    absolute or existing path as given; another relative path -> under the package config dir.
    ValueError (naming every place searched) when there is no such file."""
    try:
        return config_file(default_name, value or None)
    except FileNotFoundError as exc:
        raise ValueError(str(exc)) from None


def help_text(node: str, params, extra: str = "") -> str:
    """--help of a node: usage and every parameter with type, unit, default and description."""
    lines = [f"usage: {node} [-h] [--ros-args [-p NAME:=VALUE ...] [--params-file FILE]]", "",
             f"ROS 2 node {node} of awoisv_ros. Parameters (name: type [unit] = default; description):"]
    for p in params:
        lines.append(f"  {p.name}: {p.type_name} [{p.unit}] = {p.describe_default()}")
        lines.append(f"      {p.description}" + (f" ({p.rule})" if p.rule else ""))
    lines += ["", f"Parameter file with every node's defaults: {describe('config/nodes.yaml')}"]
    if extra:
        lines.append(extra)
    return "\n".join(lines)


# Bounds of the accepted header stamps against the node clock (nodes/watchdog.py StampWindow)
STAMP_PARAMS = (
    Param("max_stamp_future", 0.5, "s", "refuse input stamped further ahead of the node clock (diagnosed)",
          non_negative, ">= 0"),
    Param("max_stamp_age", 2.0, "s", "refuse input stamped further behind the node clock (diagnosed)",
          positive, "> 0"),
)


def stamp_window(values: dict):
    """The StampWindow of a node's declared STAMP_PARAMS values."""
    from .watchdog import StampWindow
    return StampWindow(values["max_stamp_future"], values["max_stamp_age"])


# Escalation of the re-arm run after repeated stale trips (nodes/watchdog.py RearmGate); each node
# declares its own `rearm_periods` before these
REARM_ESCALATION_PARAMS = (
    Param("rearm_max_periods", 50, "periods", "a trip within rearm_window of the last recovery doubles the "
          "re-arm run, up to this", positive, "> 0", Limit("periods", 1, 1000)),
    Param("rearm_window", 1.0, "s", "trips closer than this to the last recovery escalate the re-arm run",
          lambda x: 0 <= x < float("inf"), ">= 0"),
)


def rearm_gate(values: dict):
    """The RearmGate of a node's `rearm_periods` and REARM_ESCALATION_PARAMS values."""
    from .watchdog import RearmGate
    if values["rearm_max_periods"] < values["rearm_periods"]:
        raise ConfigError(None, "rearm_max_periods", f"must be >= rearm_periods ({values['rearm_periods']}), "
                          f"got {values['rearm_max_periods']}")
    return RearmGate(values["rearm_periods"], values["rearm_max_periods"], values["rearm_window"])
