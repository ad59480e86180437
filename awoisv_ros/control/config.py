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
_VECTOR_SIZES = {"q_diag": 5, "r_diag": 2, "r_feedforward_diag": 2, "pf_diag": 5, "k_e": 10, "noise_bound": 5,
                 "feedback_integral_weight": 2, "kalman_process_var": 5, "kalman_measurement_var": 5,
                 "hysteresis": 5, "prepare_tolerance": 6}

_WEIGHT = Limit("-", 0.0, 1e9)
# physical ranges of the numeric fields (units as in config/mpc.yaml); vectors: per element
LIMITS = {
    "control_period": Limit("s", 1e-3, 1.0), "mpc_period": Limit("s", 1e-3, 5.0), "horizon": Limit("stages", 2, 500),
    "q_diag": _WEIGHT, "r_diag": _WEIGHT, "r_feedforward_diag": _WEIGHT, "pf_diag": _WEIGHT,
    "beta_band": Limit("rad", 0.0, math.pi / 2), "r_max": Limit("rad/s", 0.0, 10.0, lo_open=True),
    "steer_rate_max": Limit("rad/s", 0.0, 50.0, lo_open=True),
    "input_limit": Limit("rad", 0.0, math.pi / 2, lo_open=True, hi_open=True), "losm_margin": Limit("m", 0.0, 100.0),
    "terminal_d": Limit("m", 0.0, 1000.0), "terminal_e_psi": Limit("rad", 0.0, math.pi),
    "slack_quadratic": _WEIGHT, "slack_linear": _WEIGHT,
    "osqp_eps_abs": Limit("-", 0.0, 1.0), "osqp_eps_rel": Limit("-", 0.0, 1.0),
    "osqp_max_iter": Limit("iterations", 1, 1_000_000), "accept_residual": Limit("-", 0.0, 1e3),
    "osqp_scaling": Limit("iterations", 0, 100),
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
    "prepare_tolerance": Limit("m, rad, rad, rad/s, m/s, 1/m", 0.0, 1e3),
}

# name -> (unit, description) of every MpcConfig field: the mpc_solver node's ROS declarations,
# the README table and config/mpc.yaml's comments come from here (tools/param_tables.py)
PARAM_DOCS = {
    'controller': ('-', 'ltvmpc | t-ltvmpc | ft-ltvmpc | nmpc | cmpc'),
    'control_period': ('s', 's, 50 Hz'),
    'mpc_period': ('s', 's, T_mpc'),
    'horizon': ('stages', 'stages'),
    'q_diag': ('1/m^2, 1/rad^2', 'weights on [s (1/m^2), d (1/m^2), e_psi, beta, r (1/rad^2)]'),
    'r_diag': ('1/rad^2',
        'weights on [theta_R, beta_R] (1/rad^2), the paper\'s J_3: used with input_reference absolute'),
    'r_feedforward_diag': ('1/rad^2',
        'weights on [theta_R - theta_ff, beta_R - beta_ff] (1/rad^2) with input_reference feedforward (the MPC cost '
        'and, x feedback_input_weight, the tube\'s LQR)'),
    'pf_diag': ('1/m^2, 1/rad^2', 'terminal weights, as q_diag'),
    'input_reference': ('-', 'feedforward: r_feedforward_diag weighs u - u_ff(kappa, e_psi_ref); absolute: r_diag '
                             'weighs u (the paper)'),
    'actuator_model': ('-',
        'none: inputs act at once (the paper) | lag: steering lag state (vehicle steer_time_constant, '
        'steer_rate_max) predicted over its dead time'),
    'delay_compensation_steps': ('periods',
        'control periods of transport delay predicted forward over the inputs already sent (0 = off, the '
        'paper)'),
    'beta_band': ('rad', 'rad, |beta - beta_R| <= 10 deg (soft)'),
    'r_max': ('rad/s', 'rad/s, |r| bound (soft)'),
    'steer_rate_max': ('rad/s', 'rad/s, wheel steering rate bound (90 deg/s)'),
    'input_limit': ('rad', 'rad, |theta_R|, |beta_R| <= 89 deg (open interval (-pi/2, pi/2))'),
    'losm_margin': ('m', 'm, ICR kept at |C0| >= M/2 + margin (LoSM)'),
    'terminal_d': ('m', 'm, terminal set half-width on d (soft)'),
    'terminal_e_psi': ('rad', 'rad, terminal set half-width on e_psi - e_psi_ref (soft)'),
    'slack_quadratic': ('-', 'weight on squared soft-constraint violation'),
    'slack_linear': ('-', 'weight on soft-constraint violation (exact penalty)'),
    'osqp_eps_abs': ('-', 'OSQP absolute tolerance'),
    'osqp_eps_rel': ('-', 'OSQP relative tolerance'),
    'osqp_max_iter': ('iterations', 'OSQP iteration cap'),
    'osqp_scaling': ('iterations',
        "OSQP's Ruiz equilibration iterations, rerun on every matrix update (0 = off: 12 % of an FT-LTVMPC "
        "step, same closed loop, docs/campaigns/osqp_scaling.yaml; OSQP's own default 10)"),
    'accept_residual': ('-', 'accept an iteration-/time-capped OSQP iterate with primal and dual residuals below this'),
    'osqp_time_limit': ('s',
        's, OSQP wall-time cap per solve (0 = none: offline runs stay load-independent; the iteration cap '
        'bounds the time)'),
    'linearization_point': ('-',
        'auto: predicted for T-/FT-LTVMPC, measured for LTVMPC and C-MPC | predicted: linearise at the point the '
        'previous step predicted for this one, prepared after that step\'s command (real-time iteration: the step '
        'then only writes vectors and solves) | measured: at this step\'s initial state (the paper)'),
    'prepare_tolerance': ('m, rad, rad, rad/s, m/s, 1/m',
        'a prepared linearisation is used when its point is within this of the step\'s [d, e_psi, beta, r, v, '
        'kappa]; otherwise the step linearises at its own point'),
    'qp_backend': ('-',
        "osqp-direct: per-step calls to OSQP's extension solver (fast path) | osqp: OSQP's public API "
        '(reference, same solutions)'),
    'feedback_gain': ('-', 'lqr: DARE gain at the control period (docs/control.md) | paper: -K_e of Table 3'),
    'feedback_input_weight': ('-',
        "-, LQR input weight = the MPC cost's input weights (r_feedforward_diag, or r_diag with input_reference "
        "absolute) x this (keeps the 50 Hz feedback below the steering actuators' bandwidth)"),
    'feedback_integral_weight': ('1/(m s)^2, 1/(rad s)^2',
        'LQR weights on the integrals of the d (1/(m s)^2) and e_psi (1/(rad s)^2) tube errors (0 = no '
        'integral action)'),
    'integral_limit': ('rad', 'rad, anti-windup: |K_i z| per input at most this'),
    'integral_leak_time': ('s', "s, time constant of the integrators' leak (0 = pure integrators)"),
    'k_e': ('rad/m, rad/rad, rad s/rad', '2x5 row-major, Table 3'),
    'noise_bound': ('m, rad, rad/s', 'M_e: disturbance box on [s, d, e_psi, beta, r]'),
    'tube_reset_factor': ('-', 're-centre the nominal state when |e_i| > factor * tube half-width'),
    'nominal_correction_time': ('s',
        's, time constant with which the nominal state is pulled towards the measurement (x_bar += T/this e; '
        "0 = off, the paper's tube; 0.1 from the campaigns of docs/results.md)"),
    'max_tightening': ('-', '-, tube tightening capped at this fraction of each bound'),
    'kalman_process_var': ('m^2, rad^2, rad^2/s^2', 'Q_k diagonal'),
    'kalman_measurement_var': ('m^2, rad^2, rad^2/s^2', 'R_k diagonal (M_e^2)'),
    'hysteresis': ('m, rad, rad/s', 'epsilon_i of Eq. 51 on [s, d, e_psi, beta, r]'),
    'max_abs_d': ('m', 'm'),
    'max_abs_r': ('rad/s', 'rad/s'),
    'max_abs_speed': ('m/s', 'm/s'),
    'safe_deceleration': ('m/s^2', 'm/s^2, demanded when refusing or failing'),
    'max_fallback_steps': ('steps', 'control steps on the shifted previous solution before safe stop'),
}
SECTIONS = {   # config/mpc.yaml: a comment line before these parameters
    'feedback_gain': 'tube (T-LTVMPC, FT-LTVMPC)',
    'kalman_process_var': 'filter (FT-LTVMPC)',
    'max_abs_d': 'measurement validation (refused outside: safe command)',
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
    r_feedforward_diag: tuple = (19.1, 4.8)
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
    osqp_scaling: int = 0
    accept_residual: float = 0.01
    osqp_time_limit: float = 0.0
    linearization_point: str = "auto"
    prepare_tolerance: tuple = (0.5, 0.1, 0.1, 0.1, 0.5, 0.01)
    qp_backend: str = "osqp-direct"
    feedback_gain: str = "lqr"
    feedback_input_weight: float = 300.0
    feedback_integral_weight: tuple = (10.0, 0.0)
    integral_limit: float = 0.1
    integral_leak_time: float = 2.0
    k_e: tuple = (0.0, 0.35, 4.66, 0.05, 1.27, 0.0, 3.09, 2.12, 1.66, 0.02)
    noise_bound: tuple = (0.0, 0.075, 0.022, 0.022, 0.009)
    tube_reset_factor: float = 3.0
    nominal_correction_time: float = 0.1   # campaigns of docs/results.md ("Nominal correction"); 0: the paper's tube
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
                            ("feedback_gain", self.feedback_gain), ("qp_backend", self.qp_backend),
                            ("linearization_point", self.linearization_point)):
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
        if self.linearization_point not in ("auto", "predicted", "measured"):
            raise ConfigError(None, "linearization_point",
                              f"auto, predicted or measured, got {self.linearization_point!r}")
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
    def input_weight(self) -> tuple:
        """The MPC cost's input weights (1/rad^2): r_feedforward_diag on u - u_ff with input_reference
        feedforward, r_diag on u with absolute."""
        return self.r_feedforward_diag if self.input_reference == "feedforward" else self.r_diag

    @property
    def k_e_matrix(self) -> np.ndarray:
        return np.asarray(self.k_e).reshape(2, 5)
