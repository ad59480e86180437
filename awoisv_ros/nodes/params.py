"""Typed ROS parameter declarations with units (one table per node, checked against config/nodes.yaml).

`Param(name, default, unit, description)`: the ROS type follows the default (bool, int, float, str,
list of float, list of str). Nodes declare their table with `declare(node, PARAMS)`, which returns
a plain dict and raises ValueError naming the parameter when a value is out of its `check`.
`help_text` is what a node prints for --help. Config files are found by awoisv_ros.resources.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from rcl_interfaces.msg import ParameterDescriptor, ParameterType

from ..resources import config_file, describe

_TYPES = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
          float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING}
_ARRAY_TYPES = {float: ParameterType.PARAMETER_DOUBLE_ARRAY, str: ParameterType.PARAMETER_STRING_ARRAY,
                int: ParameterType.PARAMETER_INTEGER_ARRAY}


@dataclass(frozen=True)
class Param:
    """A node parameter: default value (fixes the type), unit ('-' if none), description, check."""

    name: str
    default: Any
    unit: str
    description: str
    check: Callable[[Any], bool] | None = None
    rule: str = ""
    default_file: str = ""   # share-layout file the default stands for, e.g. config/vehicle_4axle.yaml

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


def declare(node, params) -> dict:
    """Declare every Param on `node` (values from --params-file or overrides) and return them."""
    values = {}
    for p in params:
        text = f"{p.description} [{p.unit}]"
        if p.default_file:
            text += f"; default {p.describe_default()}"
        descriptor = ParameterDescriptor(name=p.name, type=p.ros_type, description=text)
        default = list(p.default) if isinstance(p.default, tuple) else p.default
        value = node.declare_parameter(p.name, default, descriptor).value
        if isinstance(value, (list, tuple)) or hasattr(value, "tolist"):
            value = list(value)
        if p.check is not None and not p.check(value):
            raise ValueError(f"parameter {p.name} = {value!r}: {p.rule or 'out of range'}")
        values[p.name] = value
    return values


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
