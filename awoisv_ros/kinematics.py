"""theta_R-beta_R kinematics: ICR, wheel steering angles, motion modes (paper Sec. 2, SPEC.md).

Body frame: origin at CG, x forward, y left. Inputs theta_R, beta_R in rad. The ICR is at
B0 = -cot(theta_R) sin(beta_R), C0 = cot(theta_R) cos(beta_R). All wheel-angle formulas are written
with sin/cos of theta_R (the tan(theta_R) form of SPEC.md multiplied through by cos(theta_R) > 0),
so they are finite at theta_R = 0 (straight driving) and at theta_R = +-pi/2 (ICR at the CG).
"""
from __future__ import annotations

import enum
import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:
    from .vehicle import VehicleParams

HALF_PI = 0.5 * math.pi
_SINGULAR_EPS = 1e-12  # |numerator|, |denominator| below this count as zero (dimensionless, m)


class MotionMode(enum.Enum):
    """Motion modes of the paper's Table 1."""

    LoSDM = "longitudinal straight driving"
    DSDM = "diagonal straight driving"
    LaSDM = "lateral straight driving"
    LoSM = "longitudinal steering"
    LaSM = "lateral steering"
    PSM = "pivot steering"


LONGITUDINAL_GROUP = frozenset({MotionMode.LoSDM, MotionMode.DSDM, MotionMode.LoSM})
LATERAL_GROUP = frozenset({MotionMode.LaSDM, MotionMode.LaSM, MotionMode.PSM})


def _check_inputs(theta_R: ArrayLike, beta_R: ArrayLike,
                  name: str = "kinematics") -> tuple[np.ndarray, np.ndarray]:
    theta = np.asarray(theta_R, dtype=float)
    beta = np.asarray(beta_R, dtype=float)
    if not (np.all(np.isfinite(theta)) and np.all(np.isfinite(beta))):
        raise ValueError(f"{name}: theta_R and beta_R must be finite")
    if np.any(np.abs(theta) > HALF_PI + 1e-12) or np.any(np.abs(beta) > HALF_PI + 1e-12):
        raise ValueError(f"{name}: theta_R and beta_R must lie in [-pi/2, pi/2]")
    return theta, beta


def _check_positions(wheel_positions: ArrayLike) -> np.ndarray:
    pos = np.asarray(wheel_positions, dtype=float)
    if pos.ndim != 2 or pos.shape[1] != 2 or pos.shape[0] < 1:
        raise ValueError(f"wheel_positions must have shape (n_wheels, 2), got {pos.shape}")
    if not np.all(np.isfinite(pos)):
        raise ValueError("wheel_positions must be finite")
    return pos


def icr(theta_R: float, beta_R: float) -> tuple[float, float]:
    """ICR (B0, C0) in m in the body frame; infinite components at theta_R = 0 (straight driving)."""
    theta, beta = _check_inputs(theta_R, beta_R, "icr")
    theta, beta = float(theta), float(beta)
    sb, cb = math.sin(beta), math.cos(beta)
    if abs(theta) < _SINGULAR_EPS:
        b0 = 0.0 if abs(sb) < _SINGULAR_EPS else -math.copysign(math.inf, sb)
        c0 = 0.0 if abs(cb) < _SINGULAR_EPS else math.inf  # cos(beta) >= 0 on [-pi/2, pi/2]
        return b0, c0
    cot = math.cos(theta) / math.sin(theta)
    return -cot * sb, cot * cb


def _trig(theta: np.ndarray, beta: np.ndarray) -> tuple[float | np.ndarray, ...]:
    """sin/cos of theta_R and beta_R, shaped to broadcast against the wheels' axis: Python floats
    for scalar inputs (the controller's and wheel_angles' per-cycle call: no 0-d array
    overhead; with this numpy build math.sin/cos give numpy's values bit for bit, elsewhere
    within an ulp), else arrays of shape (..., 1)."""
    if theta.ndim == 0 and beta.ndim == 0:
        t, b = float(theta), float(beta)
        return math.sin(t), math.cos(t), math.sin(b), math.cos(b)
    return np.sin(theta)[..., None], np.cos(theta)[..., None], np.sin(beta)[..., None], np.cos(beta)[..., None]


def _angle_terms(trig: tuple[float | np.ndarray, ...], pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator of tan(delta), both scaled by cos(theta_R) > 0; shape (..., n).
    trig: _trig(theta_R, beta_R)."""
    st, ct, sb, cb = trig
    x, y = pos[:, 0], pos[:, 1]
    num = x * st + sb * ct
    den = cb * ct - y * st
    return num, den


def wheel_angles(theta_R: ArrayLike, beta_R: ArrayLike, wheel_positions: ArrayLike,
                 previous: ArrayLike | None = None) -> np.ndarray:
    """Wheel steering angles delta in rad, in (-pi/2, pi/2], shape (..., n_wheels).

    delta = arctan((x - B0) / (C0 - y)). Where the ICR lies on a wheel's lateral line (C0 = y) the
    wheel is at 90 deg (paper Eqs. 5-7): returned as +pi/2, or as the sign nearest `previous`
    (rad, same shape) so an actuator coming from one side keeps that side; where the ICR sits on the
    wheel pivot itself (0/0) the angle is undetermined and 0 is returned, as the paper's rule does.
    theta_R, beta_R may be scalars or equal-shape arrays (vectorised over leading axes).
    """
    theta, beta = _check_inputs(theta_R, beta_R, "wheel_angles")
    return wheel_angles_unchecked(theta, beta, _check_positions(wheel_positions), previous)


def _as_equal_shape(theta: ArrayLike, beta: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """theta_R, beta_R as float arrays of one shape (broadcast only when the shapes differ)."""
    theta, beta = np.asarray(theta, dtype=float), np.asarray(beta, dtype=float)
    if theta.shape != beta.shape:
        theta, beta = np.broadcast_arrays(theta, beta)
    return theta, beta


def wheel_angles_unchecked(theta: ArrayLike, beta: ArrayLike, pos: np.ndarray,
                           previous: ArrayLike | None = None) -> np.ndarray:
    """`wheel_angles` without input validation, for hot loops that already validated."""
    num, den = _angle_terms(_trig(*_as_equal_shape(theta, beta)), pos)
    if previous is not None:   # shaped before the fast path: an incompatible `previous` fails every time
        prev = np.asarray(previous, dtype=float)
        if prev.shape != num.shape:
            prev = np.broadcast_to(prev, num.shape)
    on_line = np.abs(den) < _SINGULAR_EPS
    if not on_line.any():   # no wheel at 90 deg: the common case
        return np.arctan(num / den)
    safe_den = np.where(on_line, 1.0, den)
    delta = np.arctan(num / safe_den)
    lateral = np.where(np.abs(num) < _SINGULAR_EPS, 0.0, HALF_PI)
    if previous is not None:
        lateral = np.where((lateral != 0.0) & (prev < 0.0), -HALF_PI, lateral)
    return np.where(on_line, lateral, delta)


def wheel_angle_jacobian(theta_R: ArrayLike, beta_R: ArrayLike, wheel_positions: ArrayLike) -> np.ndarray:
    """d(delta)/d(theta_R, beta_R), shape (..., n_wheels, 2), dimensionless.

    With n = x sin(t) + sin(b) cos(t), d = cos(b) cos(t) - y sin(t), delta = arctan(n / d):
    d delta/d theta_R = (x cos b + y sin b) / (n^2 + d^2),
    d delta/d beta_R  = cos t (cos t + sin t (x sin b - y cos b)) / (n^2 + d^2).
    Where the ICR coincides with a wheel pivot (n = d = 0) the row is set to zero.
    """
    theta, beta = _check_inputs(theta_R, beta_R, "wheel_angle_jacobian")
    return wheel_angle_jacobian_unchecked(theta, beta, _check_positions(wheel_positions))


def wheel_angle_jacobian_unchecked(theta: ArrayLike, beta: ArrayLike, pos: np.ndarray) -> np.ndarray:
    """`wheel_angle_jacobian` without input validation, for hot loops that already validated."""
    trig = _trig(*_as_equal_shape(theta, beta))
    num, den = _angle_terms(trig, pos)
    norm2 = num * num + den * den
    singular = norm2 < _SINGULAR_EPS**2
    inv = np.where(singular, 0.0, 1.0 / np.where(singular, 1.0, norm2)) if singular.any() else 1.0 / norm2
    st, ct, sb, cb = trig
    x, y = pos[:, 0], pos[:, 1]
    jac = np.empty(num.shape + (2,))
    jac[..., 0] = (x * cb + y * sb) * inv
    jac[..., 1] = ct * (ct + st * (x * sb - y * cb)) * inv
    return jac


def motion_mode(theta_R: float, beta_R: float, vehicle: VehicleParams) -> MotionMode:
    """Motion mode of Table 1 for inputs (rad) and a VehicleParams (uses track and axle span).

    Boundaries: |C0| = M/2 exactly (ICR on a wheel line) is not LoSM (the LoSM set is open) and is
    classed in the lateral group; B0 on X_A1 or X_AN is LaSM (the PSM interval is open).
    """
    theta, beta = _check_inputs(theta_R, beta_R, "motion_mode")
    theta, beta = float(theta), float(beta)
    if abs(theta) < _SINGULAR_EPS:
        if abs(beta) < _SINGULAR_EPS:
            return MotionMode.LoSDM
        if abs(abs(beta) - HALF_PI) < _SINGULAR_EPS:
            return MotionMode.LaSDM
        return MotionMode.DSDM
    b0, c0 = icr(theta, beta)
    if abs(c0) > vehicle.half_track:
        return MotionMode.LoSM
    if vehicle.axle_x[-1] < b0 < vehicle.axle_x[0]:
        return MotionMode.PSM
    return MotionMode.LaSM


def switch_needs_standstill(mode_from: MotionMode, mode_to: MotionMode) -> bool:
    """True when switching between the two modes is only allowed at standstill.

    Continuous switching stays inside {LoSDM, DSDM, LoSM} or inside {LaSDM, LaSM, PSM}.
    """
    if not isinstance(mode_from, MotionMode) or not isinstance(mode_to, MotionMode):
        raise ValueError("switch_needs_standstill: arguments must be MotionMode members")
    return (mode_from in LONGITUDINAL_GROUP) != (mode_to in LONGITUDINAL_GROUP)


def inputs_from_radius(radius: float, beta: float) -> tuple[float, float]:
    """(theta_R, beta_R) for a signed CG-to-ICR distance `radius` in m (= cot theta_R; > 0 turns left,
    +-inf is straight) and a sideslip `beta` in rad in [-pi/2, pi/2]."""
    radius, beta = float(radius), float(beta)
    if math.isnan(radius) or not math.isfinite(beta):
        raise ValueError("inputs_from_radius: radius must not be NaN and beta must be finite")
    if abs(beta) > HALF_PI + 1e-12:
        raise ValueError(f"inputs_from_radius: beta must lie in [-pi/2, pi/2], got {beta}")
    if math.isinf(radius):
        return 0.0, beta
    if radius == 0.0:
        return HALF_PI, beta
    return math.atan(1.0 / radius), beta


def inputs_from_icr(b0: float, c0: float) -> tuple[float, float]:
    """(theta_R, beta_R) for a finite or axis-infinite ICR (B0, C0) in m (inverse of `icr`).

    C0 = 0 (ICR on the body x axis) gives beta_R = +pi/2. Both coordinates infinite fix no
    direction: use inputs_from_radius(inf, beta) instead.
    """
    b0, c0 = float(b0), float(c0)
    if math.isnan(b0) or math.isnan(c0):
        raise ValueError("inputs_from_icr: B0 and C0 must not be NaN")
    if math.isinf(b0) and math.isinf(c0):
        raise ValueError("inputs_from_icr: both B0 and C0 infinite; give (radius=inf, beta) instead")
    if math.isinf(c0):
        return 0.0, 0.0
    if math.isinf(b0):
        return 0.0, HALF_PI
    if c0 == 0.0:
        if b0 == 0.0:
            return HALF_PI, 0.0
        return math.atan(-1.0 / b0), HALF_PI
    beta = math.atan(-b0 / c0)
    radius = math.copysign(math.hypot(b0, c0), c0)
    return math.atan(1.0 / radius), beta
