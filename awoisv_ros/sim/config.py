"""Configuration of the truth plant (config/plant.yaml); units as in the field comments."""
from __future__ import annotations

from dataclasses import dataclass, fields, replace
from pathlib import Path

from ..config_check import ConfigError, Limit, check_number, read_yaml
from ..resources import config_file

PLANT_FILE = "plant.yaml"  # default plant configuration, found by resources.config_file
MAX_DT = 0.002  # s, the plant must integrate at >= 500 Hz
TIRE_MODELS = ("magic_formula", "fiala")

_BOOL_FIELDS = ("steering_actuators", "load_transfer", "combined_slip", "measurement_noise")

_SCALE = Limit("-", 0.1, 10.0)         # model-mismatch factors of the truth plant
_NOISE = Limit("-", 0.0, 10.0)         # measurement noise standard deviations (unit per field)
# physical ranges of the numeric fields (units as in the field comments)
LIMITS = {
    "dt": Limit("s", 1e-5, MAX_DT), "seed": Limit("-", 0, 2**32 - 1),
    "mass_scale": _SCALE, "yaw_inertia_scale": _SCALE, "cornering_stiffness_scale": _SCALE, "friction_scale": _SCALE,
    "relaxation_length_lon": Limit("m", 0.0, 10.0, lo_open=True),
    "relaxation_length_lat": Limit("m", 0.0, 10.0, lo_open=True),
    "slip_speed_floor": Limit("m/s", 0.0, 5.0, lo_open=True),
    "low_speed_damping_speed": Limit("m/s", 0.0, 10.0, lo_open=True),
    "low_speed_damping_lon": Limit("N s/m", 0.0, 1e7), "low_speed_damping_lat": Limit("N s/m", 0.0, 1e7),
    "rolling_resistance": Limit("-", 0.0, 0.5), "rolling_resistance_speed": Limit("m/s", 0.0, 5.0, lo_open=True),
    "load_transfer_time_constant": Limit("s", 0.0, 10.0, lo_open=True),
    "mf_lateral_shape": Limit("-", 0.0, 10.0, lo_open=True),
    "mf_lateral_curvature": Limit("-", -100.0, 1.0, hi_open=True),
    "mf_stiffness_peak_load": Limit("-", 0.0, 100.0, lo_open=True), "mf_mu_load_sensitivity": Limit("-", 0.0, 1.0),
    "mf_longitudinal_stiffness": Limit("1/slip", 0.0, 1000.0, lo_open=True),
    "mf_longitudinal_shape": Limit("-", 0.0, 10.0, lo_open=True),
    "mf_longitudinal_curvature": Limit("-", -100.0, 1.0, hi_open=True),
    "mf_combined_lateral": Limit("-", 0.0, 1000.0), "mf_combined_longitudinal": Limit("1/rad", 0.0, 1000.0),
    "noise_position": _NOISE, "noise_heading": _NOISE, "noise_sideslip": _NOISE, "noise_yaw_rate": _NOISE,
    "noise_speed": _NOISE, "noise_wheel_angle": _NOISE, "noise_wheel_speed": _NOISE,
}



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
                    raise ConfigError(None, f.name, f"must be true or false, got {value!r}")
            elif f.name == "tire_model":
                if value not in TIRE_MODELS:
                    raise ConfigError(None, "tire_model", f"must be one of {TIRE_MODELS}, got {value!r}")
            else:
                object.__setattr__(self, f.name, check_number(value, f.name, LIMITS[f.name], integer=f.name == "seed"))

    @classmethod
    def default(cls) -> "PlantConfig":
        """The defaults of config/plant.yaml (identical to the dataclass defaults)."""
        return cls()

    @classmethod
    def from_dict(cls, data: dict) -> "PlantConfig":
        """Build from a mapping of field names; missing keys keep their defaults."""
        if not isinstance(data, dict):
            raise ConfigError(None, "plant", f"plant configuration must be a mapping, got {type(data).__name__}")
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(map(str, data)) - names)
        if unknown:
            raise ConfigError(None, "plant", f"unknown plant parameter(s): {', '.join(unknown)}")
        return cls(**data)

    @classmethod
    def from_yaml(cls, path: str | Path | None = None) -> "PlantConfig":
        """Load a YAML file holding a top-level `plant:` mapping (or the bare mapping);
        None: the default plant file (config/plant.yaml, see resources.py)."""
        path = Path(path) if path is not None else default_plant_file()
        data = read_yaml(path, "plant")
        if isinstance(data, dict) and "plant" in data:
            data = data["plant"]
        try:
            return cls.from_dict(data if data is not None else {})
        except ConfigError as exc:
            raise exc.in_file(path) from None

    def with_changes(self, **changes: object) -> "PlantConfig":
        """Copy with some fields replaced (validated again)."""
        return replace(self, **changes)
