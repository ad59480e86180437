"""Vehicle parameters of an N-axle AWOISV (body frame: origin at CG, x forward, y left)."""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import yaml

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

    def __post_init__(self) -> None:
        axle_x = tuple(float(a) for a in np.atleast_1d(np.asarray(self.axle_x, dtype=float)))
        object.__setattr__(self, "axle_x", axle_x)
        if len(axle_x) < 2:
            raise ValueError(f"axle_x: need at least 2 axles, got {len(axle_x)}")
        if not all(math.isfinite(a) for a in axle_x):
            raise ValueError(f"axle_x: non-finite axle position in {axle_x}")
        if any(a <= b for a, b in zip(axle_x, axle_x[1:])):
            raise ValueError(f"axle_x: axles must be strictly descending (front to rear), got {axle_x}")
        if not axle_x[0] > 0.0 > axle_x[-1]:
            raise ValueError(f"axle_x: the CG (x = 0) must lie between the first and last axle, got {axle_x}")
        for f in fields(self):
            if f.name == "axle_x":
                continue
            value = getattr(self, f.name)
            try:
                value = float(value)
            except (TypeError, ValueError):
                raise ValueError(f"{f.name}: not a number ({value!r})") from None
            if not math.isfinite(value):
                raise ValueError(f"{f.name}: must be finite, got {value}")
            if value <= 0.0 and f.name != "cg_height":
                raise ValueError(f"{f.name}: must be positive, got {value}")
            if value < 0.0:
                raise ValueError(f"{f.name}: must be non-negative, got {value}")
            object.__setattr__(self, f.name, value)
        if self.steer_max > math.pi / 2 + 1e-12:
            raise ValueError(f"steer_max: must be <= pi/2, got {self.steer_max}")
        self.static_wheel_loads  # validates that every static axle load is positive

    @classmethod
    def from_dict(cls, data: dict) -> "VehicleParams":
        """Build from a mapping with exactly the dataclass field names."""
        if not isinstance(data, dict):
            raise ValueError(f"vehicle parameters must be a mapping, got {type(data).__name__}")
        names = [f.name for f in fields(cls)]
        missing = [n for n in names if n not in data]
        if missing:
            raise ValueError(f"missing vehicle parameter(s): {', '.join(missing)}")
        unknown = sorted(set(data) - set(names))
        if unknown:
            raise ValueError(f"unknown vehicle parameter(s): {', '.join(unknown)}")
        return cls(**{n: data[n] for n in names})

    @classmethod
    def from_yaml(cls, path: str | Path | None = None) -> "VehicleParams":
        """Load from a YAML file holding a top-level `vehicle:` mapping (or the bare mapping);
        None: the default vehicle file (config/vehicle_4axle.yaml, see resources.py)."""
        path = Path(path) if path is not None else default_vehicle_file()
        try:
            data = yaml.safe_load(path.read_text())
        except (OSError, yaml.YAMLError) as exc:
            raise ValueError(f"cannot read vehicle file {path}: {exc}") from None
        if isinstance(data, dict) and "vehicle" in data:
            data = data["vehicle"]
        return cls.from_dict(data)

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
