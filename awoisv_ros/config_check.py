"""Configuration errors and value checks shared by the config loaders (ROS-free).

`ConfigError(file, key, reason)`: one error type for every bad configuration value or file; its
text names the file (when known) and the key, and command-line tools and nodes print it as one
line and exit non-zero. `Limit(unit, lo, hi)` is the physical range of one parameter, kept next
to its declaration (dataclass field or node Param); `check_number` enforces type (strict: no
str -> float coercion, no bool as a number), finiteness and the range. `read_yaml` reads a YAML
file and turns unreadable, binary, non-UTF-8 and syntactically broken files into ConfigError.
"""
from __future__ import annotations

import math
import numbers
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml


class ConfigError(ValueError):
    """A bad configuration file or value: file (None if not from a file), key (dotted), reason."""

    def __init__(self, file, key: str | None, reason: str):
        self.file = None if file is None else str(file)
        self.key, self.reason = key, reason
        super().__init__(self._text())

    def _text(self) -> str:
        where = ": ".join(str(p) for p in (self.file, self.key) if p)
        return f"{where}: {self.reason}" if where else self.reason

    def in_file(self, file) -> "ConfigError":
        """The same error with the file filled in (when it was not known where it was raised)."""
        return self if self.file else ConfigError(file, self.key, self.reason)


@dataclass(frozen=True)
class Limit:
    """Physical range [lo, hi] of a parameter in `unit` (lo_open/hi_open: exclusive bound)."""

    unit: str
    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False

    def text(self) -> str:
        lo = "(" if self.lo_open else "["
        hi = ")" if self.hi_open else "]"
        return f"{lo}{self.lo:g}, {self.hi:g}{hi} {self.unit}".rstrip()

    def contains(self, x: float) -> bool:
        above = x > self.lo if self.lo_open else x >= self.lo
        below = x < self.hi if self.hi_open else x <= self.hi
        return above and below


def is_number(value) -> bool:
    """A real number that is not a bool (YAML `true` is not 1) and not a string."""
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def check_number(value, key: str, limit: Limit | None = None, integer: bool = False, file=None):
    """`value` as float (or int when integer), finite and inside `limit`; ConfigError otherwise."""
    kind = "an integer" if integer else "a number"
    if not is_number(value) or (integer and not isinstance(value, numbers.Integral)):
        raise ConfigError(file, key, f"must be {kind}, got {type(value).__name__} {value!r}")
    number = int(value) if integer else float(value)
    if not math.isfinite(number):
        raise ConfigError(file, key, f"must be finite, got {value!r}")
    if limit is not None and not limit.contains(number):
        raise ConfigError(file, key, f"{number:g} is outside {limit.text()}")
    return number


def read_yaml(path, what: str = "configuration"):
    """Parsed content of the YAML file `path`; ConfigError naming the file on any problem."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except IsADirectoryError:
        raise ConfigError(path, None, f"cannot read {what} file: is a directory") from None
    except OSError as exc:
        raise ConfigError(path, None, f"cannot read {what} file: {exc.strerror or exc}") from None
    if b"\x00" in raw:
        raise ConfigError(path, None, f"binary file, not a YAML {what} file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(path, None, f"not UTF-8 text (byte {exc.start})") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(path, None, f"YAML syntax error{at}: {problem}") from None


def writable_dir(path, key: str = "--out") -> Path:
    """Create directory `path` (parents too) and check a file can be created in it, so a run
    fails before it starts rather than when it writes its results; ConfigError otherwise."""
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / f".awoisv_write_check_{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise ConfigError(None, key, f"cannot write into {path}: {exc.strerror or exc}") from None
    return path
