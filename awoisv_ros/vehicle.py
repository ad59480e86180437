"""Vehicle parameters of an N-axle AWOISV (body frame: origin at CG, x forward, y left)."""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np

from .config_check import ConfigError, Limit, check_number, read_yaml
from .resources import config_file

GRAVITY = 9.81  # m/s^2

VEHICLE_FILE = "vehicle_4axle.yaml"  # default vehicle, found by resources.config_file


def default_vehicle_file() -> Path:
    """The default vehicle file where the package is installed (or in the source tree)."""
    return config_file(VEHICLE_FILE)


@dataclass(frozen=True)
class VehicleParams:
    """Physical parameters; SI units (kg, m, rad, s, N)."""

    mass: float                  # kg
    yaw_inertia: float           # kg m^2
    axle_x: tuple[float, ...]    # m, front to rear, strictly descending
    track: float                 # m, wheel track M
    cg_height: float             # m
    cornering_stiffness: float   # N/rad per tire
    friction_coefficient: float  # -
    wheel_radius: float          # m
    wheel_inertia: float         # kg m^2 per wheel
    steer_max: float             # rad
    steer_rate_max: float        # rad/s
    steer_time_constant: float   # s
    max_wheel_torque: float      # N m

    # physical ranges of the fields (a heavy multi-axle vehicle down to a small robot)
    LIMITS = {
        "mass": Limit("kg", 10.0, 1e6), "yaw_inertia": Limit("kg m^2", 0.1, 1e9),
        "axle_x": Limit("m", -50.0, 50.0), "track": Limit("m", 0.2, 10.0), "cg_height": Limit("m", 0.0, 10.0),
        "cornering_stiffness": Limit("N/rad", 10.0, 1e8), "friction_coefficient": Limit("-", 0.01, 3.0),
        "wheel_radius": Limit("m", 0.02, 3.0), "wheel_inertia": Limit("kg m^2", 1e-4, 1e5),
        "steer_max": Limit("rad", 0.0, math.pi / 2 + 1e-12, lo_open=True),
        "steer_rate_max": Limit("rad/s", 0.0, 50.0, lo_open=True),
        "steer_time_constant": Limit("s", 0.0, 10.0, lo_open=True),
        "max_wheel_torque": Limit("N m", 0.0, 1e7, lo_open=True),
    }

    def __post_init__(self) -> None:
        raw = self.axle_x
        if isinstance(raw, (str, bytes)) or not isinstance(raw, (list, tuple, np.ndarray)):
            raise ConfigError(None, "axle_x", f"must be a list of axle positions in m, got {raw!r}")
        axle_x = tuple(check_number(a, f"axle_x[{i}]", self.LIMITS["axle_x"]) for i, a in enumerate(raw))
        object.__setattr__(self, "axle_x", axle_x)
        if len(axle_x) < 2:
            raise ConfigError(None, "axle_x", f"need at least 2 axles, got {len(axle_x)}")
        if len(axle_x) > 64:
            raise ConfigError(None, "axle_x", f"at most 64 axles, got {len(axle_x)}")
        if any(a <= b for a, b in zip(axle_x, axle_x[1:])):
            raise ConfigError(None, "axle_x", f"axles must be strictly descending (front to rear), got {axle_x}")
        if not axle_x[0] > 0.0 > axle_x[-1]:
            raise ConfigError(None, "axle_x", f"the CG (x = 0) must lie between the first and last axle, got {axle_x}")
        for f in fields(self):
            if f.name != "axle_x":
                object.__setattr__(self, f.name, check_number(getattr(self, f.name), f.name, self.LIMITS[f.name]))
        self.static_wheel_loads  # validates that every static axle load is positive

    @classmethod
    def from_dict(cls, data: dict) -> "VehicleParams":
        """Build from a mapping with exactly the dataclass field names."""
        if not isinstance(data, dict):
            raise ConfigError(None, "vehicle", f"vehicle parameters must be a mapping, got {type(data).__name__}")
        names = [f.name for f in fields(cls)]
        missing = [n for n in names if n not in data]
        if missing:
            raise ConfigError(None, "vehicle", f"missing vehicle parameter(s): {', '.join(missing)}")
        unknown = sorted(set(map(str, data)) - set(names))
        if unknown:
            raise ConfigError(None, "vehicle", f"unknown vehicle parameter(s): {', '.join(unknown)}")
        return cls(**{n: data[n] for n in names})

    @classmethod
    def from_yaml(cls, path: str | Path | None = None) -> "VehicleParams":
        """Load from a YAML file holding a top-level `vehicle:` mapping (or the bare mapping);
        None: the default vehicle file (config/vehicle_4axle.yaml, see resources.py)."""
        path = Path(path) if path is not None else default_vehicle_file()
        data = read_yaml(path, "vehicle")
        if isinstance(data, dict) and "vehicle" in data:
            data = data["vehicle"]
        try:
            return cls.from_dict(data)
        except ConfigError as exc:
            raise exc.in_file(path) from None

    @classmethod
    def default(cls) -> "VehicleParams":
        """The paper's 4-axle vehicle (config/vehicle_4axle.yaml)."""
        return cls.from_yaml(None)

    def scaled(self, **factors: float) -> "VehicleParams":
        """Copy with fields multiplied by factors, e.g. scaled(mass=1.1, cornering_stiffness=0.9)."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        for name, factor in factors.items():
            if name not in values or name == "axle_x":
                raise ValueError(f"scaled: cannot scale field {name!r}")
            values[name] = values[name] * float(factor)
        return VehicleParams(**values)

    @property
    def n_axles(self) -> int:
        return len(self.axle_x)

    @property
    def n_wheels(self) -> int:
        return 2 * len(self.axle_x)

    @property
    def half_track(self) -> float:
        return 0.5 * self.track

    @property
    def wheel_positions(self) -> np.ndarray:
        """(2N, 2) wheel pivot [x, y] in m: axle 1 left, axle 1 right, axle 2 left, ..."""
        xs = np.repeat(np.asarray(self.axle_x), 2)
        ys = np.tile([self.half_track, -self.half_track], self.n_axles)
        return np.column_stack([xs, ys])

    @property
    def static_wheel_loads(self) -> np.ndarray:
        """(2N,) static vertical load per wheel in N, left = right.

        N > 2 axles are statically indeterminate; we assume a rigid body on equal, linear axle
        springs, so the axle load is affine in x: A_i = a + b x_i with sum A_i = m g and
        sum A_i x_i = 0 (no pitch moment about the CG). See docs/model.md.
        """
        x = np.asarray(self.axle_x)
        n = x.size
        lhs = np.array([[n, x.sum()], [x.sum(), (x * x).sum()]])
        a, b = np.linalg.solve(lhs, [self.mass * GRAVITY, 0.0])
        axle_loads = a + b * x
        if np.any(axle_loads <= 0.0):
            raise ValueError(f"axle_x: layout gives a non-positive static axle load {axle_loads} N")
        return np.repeat(axle_loads / 2.0, 2)
