"""Controller configuration (config/mpc.yaml, shared with the mpc_solver node's ROS parameters)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np

from ..config_check import ConfigError, Limit, check_number, read_yaml
from ..resources import config_file

MPC_FILE = "mpc.yaml"  # default controller configuration, found by resources.config_file
CONTROLLER_NAMES = ("ltvmpc", "t-ltvmpc", "ft-ltvmpc", "nmpc", "cmpc")
_VECTOR_SIZES = {"q_diag": 5, "r_diag": 2, "pf_diag": 5, "k_e": 10, "noise_bound": 5,
                 "feedback_integral_weight": 2, "kalman_process_var": 5, "kalman_measurement_var": 5,
                 "hysteresis": 5}

_WEIGHT = Limit("-", 0.0, 1e9)
# physical ranges of the numeric fields (units as in config/mpc.yaml); vectors: per element
LIMITS = {
    "control_period": Limit("s", 1e-3, 1.0), "mpc_period": Limit("s", 1e-3, 5.0), "horizon": Limit("stages", 2, 500),
    "q_diag": _WEIGHT, "r_diag": _WEIGHT, "pf_diag": _WEIGHT,
    "beta_band": Limit("rad", 0.0, math.pi / 2), "r_max": Limit("rad/s", 0.0, 10.0, lo_open=True),
    "steer_rate_max": Limit("rad/s", 0.0, 50.0, lo_open=True),
    "input_limit": Limit("rad", 0.0, math.pi / 2, lo_open=True, hi_open=True), "losm_margin": Limit("m", 0.0, 100.0),
    "terminal_d": Limit("m", 0.0, 1000.0), "terminal_e_psi": Limit("rad", 0.0, math.pi),
    "slack_quadratic": _WEIGHT, "slack_linear": _WEIGHT,
    "osqp_eps_abs": Limit("-", 0.0, 1.0), "osqp_eps_rel": Limit("-", 0.0, 1.0),
    "osqp_max_iter": Limit("iterations", 1, 1_000_000), "accept_residual": Limit("-", 0.0, 1e3),
    "osqp_time_limit": Limit("s", 0.0, 10.0), "feedback_input_weight": Limit("-", 0.0, 1e9, lo_open=True),
    "feedback_integral_weight": _WEIGHT, "integral_limit": Limit("rad", 0.0, 10.0),
    "integral_leak_time": Limit("s", 0.0, 1e4), "k_e": Limit("rad/m, rad/rad, rad s/rad", -1e6, 1e6),
    "noise_bound": Limit("m, rad, rad/s", 0.0, 1e3), "tube_reset_factor": Limit("-", 0.0, 1e9),
    "max_tightening": Limit("-", 0.0, 1.0), "kalman_process_var": Limit("m^2, rad^2, rad^2/s^2", 0.0, 1e6),
    "kalman_measurement_var": Limit("m^2, rad^2, rad^2/s^2", 0.0, 1e6), "hysteresis": Limit("m, rad, rad/s", 0.0, 1e3),
    "max_abs_d": Limit("m", 0.0, 1e4, lo_open=True), "max_abs_r": Limit("rad/s", 0.0, 100.0, lo_open=True),
    "max_abs_speed": Limit("m/s", 0.0, 100.0, lo_open=True),
    "safe_deceleration": Limit("m/s^2", 0.0, 10.0, lo_open=True),   # 10: the CAN AccelLimit range
    "max_fallback_steps": Limit("steps", 1, 100_000),
    "delay_compensation_steps": Limit("control periods", 0, 50),
    "nominal_correction_time": Limit("s", 0.0, 1e4),
}



def default_mpc_file() -> Path:
    """The default controller file where the package is installed (or in the source tree)."""
    return config_file(MPC_FILE)


@dataclass(frozen=True)
class MpcConfig:
    """All controller parameters; units as in config/mpc.yaml."""

    controller: str = "ft-ltvmpc"
    control_period: float = 0.02
    mpc_period: float = 0.25
    horizon: int = 20
    q_diag: tuple = (0.0, 10.0, 11.7, 0.0, 0.0)
    r_diag: tuple = (19.1, 19.1)
    pf_diag: tuple = (0.0, 3.3, 3.9, 0.0, 0.0)
    input_reference: str = "feedforward"
    actuator_model: str = "none"
    delay_compensation_steps: int = 0
    beta_band: float = math.radians(10.0)
    r_max: float = 0.3
    steer_rate_max: float = math.radians(90.0)
    input_limit: float = math.radians(89.0)
    losm_margin: float = 0.3
    terminal_d: float = 1.0
    terminal_e_psi: float = 0.35
    slack_quadratic: float = 100.0
    slack_linear: float = 10.0
    osqp_eps_abs: float = 1e-3
    osqp_eps_rel: float = 1e-3
    osqp_max_iter: int = 400
    accept_residual: float = 0.01
    osqp_time_limit: float = 0.0
    qp_backend: str = "osqp-direct"
    feedback_gain: str = "lqr"
    feedback_input_weight: float = 300.0
    feedback_integral_weight: tuple = (10.0, 0.0)
    integral_limit: float = 0.1
    integral_leak_time: float = 2.0
    k_e: tuple = (0.0, 0.35, 4.66, 0.05, 1.27, 0.0, 3.09, 2.12, 1.66, 0.02)
    noise_bound: tuple = (0.0, 0.075, 0.022, 0.022, 0.009)
    tube_reset_factor: float = 3.0
    nominal_correction_time: float = 0.0
    max_tightening: float = 0.5
    kalman_process_var: tuple = (1e-3, 1e-3, 3e-4, 3e-4, 3e-4)
    kalman_measurement_var: tuple = (0.0056, 0.0056, 0.00048, 0.00048, 0.000081)
    hysteresis: tuple = (0.0, 0.01, 0.003, 0.003, 0.002)
    max_abs_d: float = 20.0
    max_abs_r: float = 3.0
    max_abs_speed: float = 30.0
    safe_deceleration: float = 1.0
    max_fallback_steps: int = 12
    extra: dict = field(default_factory=dict, compare=False, repr=False)

    def __post_init__(self) -> None:
        for name, value in (("controller", self.controller), ("input_reference", self.input_reference),
                            ("feedback_gain", self.feedback_gain), ("qp_backend", self.qp_backend)):
            if not isinstance(value, str):
                raise ConfigError(None, name, f"must be a string, got {type(value).__name__} {value!r}")
        if self.controller not in CONTROLLER_NAMES:
            raise ConfigError(None, "controller", f"must be one of {CONTROLLER_NAMES}, got {self.controller!r}")
        if self.input_reference not in ("feedforward", "absolute"):
            raise ConfigError(None, "input_reference", f"feedforward or absolute, got {self.input_reference!r}")
        if self.actuator_model not in ("none", "lag"):
            raise ConfigError(None, "actuator_model", f"none or lag, got {self.actuator_model!r}")
        if self.qp_backend not in ("osqp-direct", "osqp"):
            raise ConfigError(None, "qp_backend", f"osqp-direct or osqp, got {self.qp_backend!r}")
        if self.feedback_gain not in ("paper", "lqr"):
            raise ConfigError(None, "feedback_gain", f"paper or lqr, got {self.feedback_gain!r}")
        for name, size in _VECTOR_SIZES.items():
            raw = getattr(self, name)
            if isinstance(raw, (str, bytes, dict)) or not hasattr(raw, "__len__") or len(raw) != size:
                raise ConfigError(None, name, f"need a list of {size} numbers, got {raw!r}")
            object.__setattr__(self, name, tuple(check_number(v, f"{name}[{i}]", LIMITS[name])
                                                 for i, v in enumerate(np.asarray(raw, dtype=object).ravel())))
        for f in fields(self):
            if f.type in ("float", "int"):
                object.__setattr__(self, f.name, check_number(getattr(self, f.name), f.name, LIMITS[f.name],
                                                              integer=f.type == "int"))
        if 0 < self.integral_leak_time < self.control_period:
            raise ConfigError(None, "integral_leak_time", "0 (pure integrators) or >= control_period, "
                             f"got {self.integral_leak_time}")
        if 0 < self.nominal_correction_time < self.control_period:
            raise ConfigError(None, "nominal_correction_time", "0 (off) or >= control_period, "
                              f"got {self.nominal_correction_time}")
        if not self.control_period <= self.mpc_period:
            raise ConfigError(None, "control_period", f"must be <= mpc_period ({self.mpc_period} s), "
                              f"got {self.control_period} s")

    @classmethod
    def from_dict(cls, data: dict) -> "MpcConfig":
        if not isinstance(data, dict):
            raise ConfigError(None, "mpc_solver.ros__parameters", f"must be a mapping, got {type(data).__name__}")
        names = {f.name for f in fields(cls)} - {"extra"}
        unknown = sorted(set(map(str, data)) - names)
        if unknown:
            raise ConfigError(None, "mpc_solver.ros__parameters",
                              f"unknown controller parameter(s): {', '.join(unknown)}")
        return cls(**data)

    @classmethod
    def from_yaml(cls, path: str | Path | None = None, **overrides: object) -> "MpcConfig":
        """Read the `mpc_solver.ros__parameters` block (or a bare mapping); overrides win.
        None: the default controller file (config/mpc.yaml, see resources.py)."""
        path = Path(path) if path is not None else default_mpc_file()
        data = read_yaml(path, "controller")
        if isinstance(data, dict) and "mpc_solver" in data:
            node = data["mpc_solver"]
            if not isinstance(node, dict) or not isinstance(node.get("ros__parameters"), dict):
                raise ConfigError(path, "mpc_solver", "needs a ros__parameters mapping (ROS 2 params file layout)")
            data = node["ros__parameters"]
        if not isinstance(data, dict):
            raise ConfigError(path, None, "expected a mapping of controller parameters (or mpc_solver: "
                              "ros__parameters: ...)")
        try:
            return cls.from_dict({**data, **overrides})
        except ConfigError as exc:
            raise exc.in_file(path) from None

    def replace(self, **changes: object) -> "MpcConfig":
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        return MpcConfig(**values)

    @property
    def k_e_matrix(self) -> np.ndarray:
        return np.asarray(self.k_e).reshape(2, 5)
