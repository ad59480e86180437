"""Controller configuration (config/mpc.yaml, shared with the mpc_solver node's ROS parameters)."""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from pathlib import Path

import numpy as np
import yaml

from ..resources import config_file

MPC_FILE = "mpc.yaml"  # default controller configuration, found by resources.config_file
CONTROLLER_NAMES = ("ltvmpc", "t-ltvmpc", "ft-ltvmpc", "nmpc", "cmpc")
_VECTOR_SIZES = {"q_diag": 5, "r_diag": 2, "pf_diag": 5, "k_e": 10, "noise_bound": 5,
                 "feedback_integral_weight": 2, "kalman_process_var": 5, "kalman_measurement_var": 5,
                 "hysteresis": 5}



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
        if self.controller not in CONTROLLER_NAMES:
            raise ValueError(f"controller: must be one of {CONTROLLER_NAMES}, got {self.controller!r}")
        if self.input_reference not in ("feedforward", "absolute"):
            raise ValueError(f"input_reference: feedforward or absolute, got {self.input_reference!r}")
        if self.actuator_model not in ("none", "lag"):
            raise ValueError(f"actuator_model: none or lag, got {self.actuator_model!r}")
        if isinstance(self.delay_compensation_steps, bool) or not isinstance(self.delay_compensation_steps, int) \
                or self.delay_compensation_steps < 0:
            raise ValueError("delay_compensation_steps: an integer >= 0 (control periods), "
                             f"got {self.delay_compensation_steps!r}")
        if self.feedback_gain not in ("paper", "lqr"):
            raise ValueError(f"feedback_gain: paper or lqr, got {self.feedback_gain!r}")
        for name, size in _VECTOR_SIZES.items():
            vec = np.asarray(getattr(self, name), dtype=float).ravel()
            if vec.size != size or not np.all(np.isfinite(vec)):
                raise ValueError(f"{name}: need {size} finite numbers, got {getattr(self, name)!r}")
            object.__setattr__(self, name, tuple(float(v) for v in vec))
        for f in fields(self):
            if f.type in ("float", "int"):
                value = getattr(self, f.name)
                if not (isinstance(value, (int, float)) and math.isfinite(value)) or value < 0:
                    raise ValueError(f"{f.name}: must be a finite non-negative number, got {value!r}")
        if any(w < 0 for w in self.feedback_integral_weight):
            raise ValueError("feedback_integral_weight: weights must be >= 0 (0 = off), "
                             f"got {self.feedback_integral_weight}")
        if 0 < self.integral_leak_time < self.control_period:
            raise ValueError("integral_leak_time: 0 (pure integrators) or >= control_period, "
                             f"got {self.integral_leak_time}")
        if 0 < self.nominal_correction_time < self.control_period:
            raise ValueError("nominal_correction_time: 0 (off) or >= control_period, "
                             f"got {self.nominal_correction_time}")
        if self.horizon < 2 or int(self.horizon) != self.horizon:
            raise ValueError(f"horizon: integer >= 2 required, got {self.horizon}")
        if not 0 < self.control_period <= self.mpc_period:
            raise ValueError("control_period: must be positive and <= mpc_period")
        if not 0 < self.input_limit < math.pi / 2:
            raise ValueError("input_limit: must lie in (0, pi/2)")

    @classmethod
    def from_dict(cls, data: dict) -> "MpcConfig":
        names = {f.name for f in fields(cls)} - {"extra"}
        unknown = sorted(set(data) - names)
        if unknown:
            raise ValueError(f"unknown controller parameter(s): {', '.join(unknown)}")
        return cls(**data)

    @classmethod
    def from_yaml(cls, path: str | Path | None = None, **overrides) -> "MpcConfig":
        """Read the `mpc_solver.ros__parameters` block (or a bare mapping); overrides win.
        None: the default controller file (config/mpc.yaml, see resources.py)."""
        path = Path(path) if path is not None else default_mpc_file()
        try:
            data = yaml.safe_load(Path(path).read_text())
        except OSError as exc:
            raise ValueError(f"cannot read controller file {path}: {exc}") from None
        if isinstance(data, dict) and "mpc_solver" in data:
            data = data["mpc_solver"]["ros__parameters"]
        if not isinstance(data, dict):
            raise ValueError(f"{path}: expected a mapping of controller parameters")
        data = {**data, **overrides}
        return cls.from_dict(data)

    def replace(self, **changes) -> "MpcConfig":
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        return MpcConfig(**values)

    @property
    def k_e_matrix(self) -> np.ndarray:
        return np.asarray(self.k_e).reshape(2, 5)
