"""Controller inputs and outputs shared by all five controllers."""
from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .config import MpcConfig


@dataclass(frozen=True)
class MeasuredState:
    """Vehicle state relative to the path: s, d (m, d > 0 left), e_psi = psi - psi_path (rad),
    sideslip beta (rad), yaw rate r (rad/s), forward speed v (m/s, < 0 reversing)."""

    s: float
    d: float
    e_psi: float
    beta: float
    r: float
    v: float

    def as_array(self) -> np.ndarray:
        return np.array([self.s, self.d, self.e_psi, self.beta, self.r], dtype=float)


@dataclass(frozen=True)
class Reference:
    """Path data over the horizon, sampled at the MPC stages k = 0..N: curvature (1/m) and
    reference relative heading (rad). Any object with these two attributes is accepted."""

    kappa: np.ndarray
    e_psi_ref: np.ndarray


class SolveStatus(str, enum.Enum):
    SOLVED = "solved"
    SOLVED_INACCURATE = "solved_inaccurate"
    SHIFTED_PREVIOUS = "shifted_previous"   # solver failed: previous plan, shifted in time
    REJECTED_INPUT = "rejected_input"       # measurement or reference refused: safe command
    SAFE_STOP = "safe_stop"                 # repeated failures: safe command


@dataclass(frozen=True)
class Command:
    """One control step's output. Angles in rad; times in s. `safe_stop` asks the speed loop to
    decelerate to standstill while the wheel angles are held."""

    theta_R: float
    beta_R: float
    wheel_angles: np.ndarray
    status: SolveStatus
    iterations: int = 0
    solve_time_s: float = 0.0
    step_time_s: float = 0.0
    reason: str = ""
    safe_stop: bool = False
    slack_max: float = 0.0
    predicted_states: np.ndarray | None = None   # (N+1, 5) nominal prediction
    tube_error: np.ndarray | None = None         # e = x - x_bar (5,)
    feedback_error: np.ndarray | None = None     # error actually fed back (raw or filtered) (5,)
    prepared: bool = False       # the step used the linearisation at its predicted point (LtvMpc.prepare)
    prepare_time_s: float = 0.0  # time of prepare() run ahead of this step (not in step_time_s; 0: the step ran it)

    @property
    def solved(self) -> bool:
        return self.status in (SolveStatus.SOLVED, SolveStatus.SOLVED_INACCURATE)


def validate_inputs(meas: MeasuredState, ref: Reference, horizon: int, cfg: MpcConfig) -> str:
    """Reason why (meas, ref) cannot be used, or '' when they are fine."""
    if not isinstance(meas, MeasuredState):
        return f"measured state must be a MeasuredState, got {type(meas).__name__}"
    for value in (meas.s, meas.d, meas.e_psi, meas.beta, meas.r, meas.v):
        if not (isinstance(value, (int, float, np.floating)) and math.isfinite(value)):
            return "measured state has NaN/Inf or non-numeric values"
    if abs(meas.d) > cfg.max_abs_d:
        return f"|d| = {abs(meas.d):.2f} m exceeds max_abs_d = {cfg.max_abs_d} m"
    if abs(meas.e_psi) > math.pi + 1e-9:
        return f"e_psi = {meas.e_psi:.3f} rad is not wrapped to [-pi, pi]"
    if abs(meas.beta) >= math.pi / 2:
        return f"|beta| = {abs(meas.beta):.3f} rad is outside (-pi/2, pi/2)"
    if abs(meas.r) > cfg.max_abs_r:
        return f"|r| = {abs(meas.r):.2f} rad/s exceeds max_abs_r = {cfg.max_abs_r}"
    if abs(meas.v) > cfg.max_abs_speed:
        return f"|v| = {abs(meas.v):.2f} m/s exceeds max_abs_speed = {cfg.max_abs_speed}"
    try:
        kappa = np.asarray(ref.kappa, dtype=float)
        e_ref = np.asarray(ref.e_psi_ref, dtype=float)
    except (AttributeError, TypeError, ValueError):
        return "reference must provide numeric arrays kappa and e_psi_ref"
    if kappa.ndim != 1 or e_ref.ndim != 1 or kappa.size < horizon + 1 or e_ref.size < horizon + 1:
        return f"reference arrays must be 1-D with at least {horizon + 1} samples"
    # one max per array (every control step): it is NaN or Inf exactly when a sample is, and
    # max|kappa| |d| is max|kappa d| exactly (rounding is monotonic and sign-symmetric)
    kappa_max = float(np.abs(kappa[:horizon + 1]).max())
    e_ref_max = float(np.abs(e_ref[:horizon + 1]).max())
    if not (math.isfinite(kappa_max) and math.isfinite(e_ref_max)):
        return "reference has NaN/Inf values"
    if e_ref_max >= math.pi / 2:
        return "reference relative heading outside (-pi/2, pi/2)"
    if kappa_max > 1.0:
        return "reference curvature above 1 1/m"
    if kappa_max * abs(meas.d) >= 0.9:
        return "|kappa d| >= 0.9: the vehicle is near the path's centre of curvature"
    return ""
