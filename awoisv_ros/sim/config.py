"""Configuration of the truth plant (config/plant.yaml); units as in the field comments."""
from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from pathlib import Path

import yaml

from ..resources import config_file

PLANT_FILE = "plant.yaml"  # default plant configuration, found by resources.config_file
MAX_DT = 0.002  # s, the plant must integrate at >= 500 Hz
TIRE_MODELS = ("magic_formula", "fiala")

_BOOL_FIELDS = ("steering_actuators", "load_transfer", "combined_slip", "measurement_noise")
_NON_NEGATIVE = ("rolling_resistance", "low_speed_damping_lon", "low_speed_damping_lat",
                 "mf_mu_load_sensitivity", "mf_combined_lateral", "mf_combined_longitudinal",
                 "noise_position", "noise_heading", "noise_sideslip", "noise_yaw_rate", "noise_speed",
                 "noise_wheel_angle", "noise_wheel_speed")



def default_plant_file() -> Path:
    """The default plant file where the package is installed (or in the source tree)."""
    return config_file(PLANT_FILE)

@dataclass(frozen=True)
class PlantConfig:
    """Switches and parameters of TruthPlant; see config/plant.yaml and docs/plant.md."""

    dt: float = 0.002                       # s, RK4 step
    seed: int = 0                           # -, measurement-noise seed
    steering_actuators: bool = True
    load_transfer: bool = True
    combined_slip: bool = True
    tire_model: str = "magic_formula"
    mass_scale: float = 1.08                # -
    yaw_inertia_scale: float = 1.12         # -
    cornering_stiffness_scale: float = 0.9  # -
    friction_scale: float = 0.95            # -
    relaxation_length_lon: float = 0.3      # m
    relaxation_length_lat: float = 0.6      # m
    slip_speed_floor: float = 0.1           # m/s
    low_speed_damping_speed: float = 1.0    # m/s
    low_speed_damping_lon: float = 15000.0  # N s/m per tire
    low_speed_damping_lat: float = 20000.0  # N s/m per tire
    rolling_resistance: float = 0.008       # -
    rolling_resistance_speed: float = 0.02  # m/s
    load_transfer_time_constant: float = 0.1  # s
    mf_lateral_shape: float = 1.3           # -
    mf_lateral_curvature: float = -1.0      # -
    mf_stiffness_peak_load: float = 2.0     # - (x nominal load)
    mf_mu_load_sensitivity: float = 0.1     # -
    mf_longitudinal_stiffness: float = 12.0  # 1/slip (per N of load)
    mf_longitudinal_shape: float = 1.65     # -
    mf_longitudinal_curvature: float = 0.0  # -
    mf_combined_lateral: float = 6.0        # -
    mf_combined_longitudinal: float = 8.0   # 1/rad
    measurement_noise: bool = True
    noise_position: float = 0.075           # m
    noise_heading: float = 0.022            # rad
    noise_sideslip: float = 0.022           # rad
    noise_yaw_rate: float = 0.009           # rad/s
    noise_speed: float = 0.02               # m/s
    noise_wheel_angle: float = 0.002        # rad
    noise_wheel_speed: float = 0.05         # rad/s

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in _BOOL_FIELDS:
                if not isinstance(value, bool):
                    raise ValueError(f"{f.name}: must be true or false, got {value!r}")
            elif f.name == "tire_model":
                if value not in TIRE_MODELS:
                    raise ValueError(f"tire_model: must be one of {TIRE_MODELS}, got {value!r}")
            elif f.name == "seed":
                if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                    raise ValueError(f"seed: must be a non-negative integer, got {value!r}")
            else:
                try:
                    number = float(value)
                except (TypeError, ValueError):
                    raise ValueError(f"{f.name}: not a number ({value!r})") from None
                if not math.isfinite(number):
                    raise ValueError(f"{f.name}: must be finite, got {value}")
                if f.name in _NON_NEGATIVE:
                    if number < 0.0:
                        raise ValueError(f"{f.name}: must be non-negative, got {value}")
                elif f.name.endswith("_curvature"):
                    if number >= 1.0:
                        raise ValueError(f"{f.name}: magic-formula curvature must be < 1, got {value}")
                elif number <= 0.0:
                    raise ValueError(f"{f.name}: must be positive, got {value}")
                object.__setattr__(self, f.name, number)
        if self.dt > MAX_DT:
            raise ValueError(f"dt: must be <= {MAX_DT} s (>= 500 Hz), got {self.dt}")

    @classmethod
    def default(cls) -> "PlantConfig":
        """The defaults of config/plant.yaml (identical to the dataclass defaults)."""
        return cls()

    @classmethod
    def from_dict(cls, data: dict) -> "PlantConfig":
        """Build from a mapping of field names; missing keys keep their defaults."""
        if not isinstance(data, dict):
            raise ValueError(f"plant configuration must be a mapping, got {type(data).__name__}")
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise ValueError(f"unknown plant parameter(s): {', '.join(unknown)}")
        return cls(**data)

    @classmethod
    def from_yaml(cls, path: str | Path | None = None) -> "PlantConfig":
        """Load a YAML file holding a top-level `plant:` mapping (or the bare mapping);
        None: the default plant file (config/plant.yaml, see resources.py)."""
        path = Path(path) if path is not None else default_plant_file()
        try:
            data = yaml.safe_load(path.read_text())
        except OSError as exc:
            raise ValueError(f"cannot read plant file {path}: {exc}") from None
        if isinstance(data, dict) and "plant" in data:
            data = data["plant"]
        return cls.from_dict(data if data is not None else {})

    def with_changes(self, **changes) -> "PlantConfig":
        """Copy with some fields replaced (validated again)."""
        return replace(self, **changes)
