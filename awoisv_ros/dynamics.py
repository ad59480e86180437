"""Generalized AWOISV body dynamics for any N >= 2 axles (SPEC.md, corrected paper Eqs. 9-18).

Body frame: origin at CG, x forward, y left; per-wheel steering angles delta (2N,) in rad ordered
axle 1 left, axle 1 right, ...; per-wheel longitudinal tire forces Fx (2N,) in N in the tire frame.
States: vx-vy-r form [vx, vy, r] (m/s, m/s, rad/s) and v-beta-r form [v, beta, r] with
vx = v cos(beta), vy = v sin(beta); v may be negative (reverse) with beta in (-pi/2, pi/2).
Lateral tire forces come from the improved Fiala model with static loads (no load transfer: that
belongs to the truth plant in awoisv_ros.sim, not to this control-oriented model).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from .tire import fiala_lateral_force

if TYPE_CHECKING:
    from .vehicle import VehicleParams

SLIP_SPEED_FLOOR = 0.1      # m/s, |v_lon| floor in the slip-angle ratio (keeps alpha finite at rest)
HANDOVER_SPEED = (0.3, 1.0)  # m/s, below the first: kinematic limit; above the second: dynamics
KINEMATIC_TIME_CONSTANT = 0.05  # s, convergence of beta and r to the kinematic limit at low speed
MAX_KINEMATIC_CURVATURE = 10.0  # 1/m, bound on r/v in the kinematic limit (ICR near the CG)


def _wheel_inputs(delta: ArrayLike, vehicle: VehicleParams,
                  fx: ArrayLike | None) -> tuple[np.ndarray, np.ndarray]:
    delta = np.asarray(delta, dtype=float)
    if delta.shape != (vehicle.n_wheels,):
        raise ValueError(f"delta must have shape ({vehicle.n_wheels},), got {delta.shape}")
    if not np.all(np.isfinite(delta)):
        raise ValueError("delta must be finite")
    if fx is None:
        fx = np.zeros(vehicle.n_wheels)
    fx = np.asarray(fx, dtype=float)
    if fx.shape != (vehicle.n_wheels,) or not np.all(np.isfinite(fx)):
        raise ValueError(f"Fx must be a finite array of shape ({vehicle.n_wheels},)")
    return delta, fx


def tire_frame_velocities(vx: float, vy: float, r: float, delta: ArrayLike,
                          wheel_positions: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-wheel (v_lon, v_lat) in m/s in the tire frame for body velocities vx, vy (m/s), r (rad/s)."""
    x, y = wheel_positions[:, 0], wheel_positions[:, 1]
    v_wx = vx - r * y
    v_wy = vy + r * x
    c, s = np.cos(delta), np.sin(delta)
    return v_wx * c + v_wy * s, -v_wx * s + v_wy * c


def slip_angles(v_lon: ArrayLike, v_lat: ArrayLike) -> np.ndarray:
    """Slip angle alpha = atan(v_lat / |v_lon|) in rad; |v_lon| floored at SLIP_SPEED_FLOOR.

    Using |v_lon| keeps the lateral force opposing the lateral sliding when the wheel rolls backwards.
    """
    return np.arctan(v_lat / np.maximum(np.abs(v_lon), SLIP_SPEED_FLOOR))


def body_forces(vx: float, vy: float, r: float, delta: ArrayLike, vehicle: VehicleParams,
                fx: ArrayLike | None = None, fz: ArrayLike | None = None) -> tuple[float, float, float]:
    """Sum of tire forces in the body frame: (FX in N, FY in N, MZ in N m about the CG)."""
    delta, fx = _wheel_inputs(delta, vehicle, fx)
    pos = vehicle.wheel_positions
    fz = vehicle.static_wheel_loads if fz is None else np.asarray(fz, dtype=float)
    v_lon, v_lat = tire_frame_velocities(vx, vy, r, delta, pos)
    fy = fiala_lateral_force(slip_angles(v_lon, v_lat), fz, vehicle.cornering_stiffness,
                             vehicle.friction_coefficient, fx)
    c, s = np.cos(delta), np.sin(delta)
    f_bx = fx * c - fy * s
    f_by = fx * s + fy * c
    mz = pos[:, 0] * f_by - pos[:, 1] * f_bx
    return float(f_bx.sum()), float(f_by.sum()), float(mz.sum())


def vxvyr_rhs(state: ArrayLike, delta: ArrayLike, vehicle: VehicleParams,
              fx: ArrayLike | None = None) -> np.ndarray:
    """d/dt [vx, vy, r] of the body balance m(dvx - r vy) = FX, m(dvy + r vx) = FY, Iz dr = MZ."""
    vx, vy, r = _check_state(state)
    f_x, f_y, m_z = body_forces(vx, vy, r, delta, vehicle, fx)
    return np.array([f_x / vehicle.mass + r * vy, f_y / vehicle.mass - r * vx, m_z / vehicle.yaw_inertia])


def kinematic_motion(delta: ArrayLike, wheel_positions: np.ndarray) -> tuple[float, float]:
    """No-slip motion the wheel angles ask for: (beta_kin in rad, curvature r/v in 1/m).

    Solves the zero-lateral-slip conditions of all wheels, -vx sin d + vy cos d + r (x cos d + y sin d)
    = 0, in the least-squares sense (SVD null vector), so inconsistent angles (actuator lag) still
    give the best-fitting ICR. Curvature is bounded by MAX_KINEMATIC_CURVATURE.
    """
    delta = np.asarray(delta, dtype=float)
    x, y = wheel_positions[:, 0], wheel_positions[:, 1]
    c, s = np.cos(delta), np.sin(delta)
    rows = np.column_stack([-s, c, x * c + y * s])
    null = np.linalg.svd(rows)[2][-1]
    a, b, k = null
    if a < 0.0 or (a == 0.0 and b < 0.0):
        a, b, k = -a, -b, -k
    speed_dir = np.hypot(a, b)
    if speed_dir < 1e-9:
        return 0.0, float(np.sign(k) * MAX_KINEMATIC_CURVATURE)
    beta = float(np.arctan2(b, a))
    curvature = float(np.clip(k / speed_dir, -MAX_KINEMATIC_CURVATURE, MAX_KINEMATIC_CURVATURE))
    return beta, curvature


def handover_weight(v: float) -> float:
    """Weight of the dynamic model (1) against the kinematic limit (0): smoothstep in |v| over
    HANDOVER_SPEED."""
    lo, hi = HANDOVER_SPEED
    t = min(max((abs(float(v)) - lo) / (hi - lo), 0.0), 1.0)
    return float(t * t * (3.0 - 2.0 * t))


def vbr_rhs(state: ArrayLike, delta: ArrayLike, vehicle: VehicleParams,
            Fx: ArrayLike | None = None) -> np.ndarray:
    """d/dt [v, beta, r] of the generalized v-beta-r model (SPEC.md clean form):

    dv/dt    = (1/m)     sum(Fx cos(d - b) - Fy sin(d - b))
    dbeta/dt = (1/(m v)) sum(Fx sin(d - b) + Fy cos(d - b)) - r
    dr/dt    = (1/Iz)    sum(Fx (x sin d - y cos d) + Fy (x cos d + y sin d))

    Low-speed hand-over: below HANDOVER_SPEED the beta and r equations blend (smoothstep in |v|)
    into first-order convergence to the kinematic limit of the wheel angles (beta -> beta_kin,
    r -> v * curvature_kin, time constant KINEMATIC_TIME_CONSTANT), so nothing divides by v -> 0.
    """
    v, beta, r = _check_state(state)
    vx, vy = v * np.cos(beta), v * np.sin(beta)
    f_x, f_y, m_z = body_forces(vx, vy, r, delta, vehicle, Fx)
    cb, sb = np.cos(beta), np.sin(beta)
    dv = (f_x * cb + f_y * sb) / vehicle.mass
    dr_dyn = m_z / vehicle.yaw_inertia
    w = handover_weight(v)
    if w == 1.0:
        return np.array([dv, (-f_x * sb + f_y * cb) / (vehicle.mass * v) - r, dr_dyn])
    beta_kin, curvature = kinematic_motion(delta, vehicle.wheel_positions)
    dbeta_kin = (beta_kin - beta) / KINEMATIC_TIME_CONSTANT
    dr_kin = (v * curvature - r) / KINEMATIC_TIME_CONSTANT
    if w == 0.0:
        return np.array([dv, dbeta_kin, dr_kin])
    dbeta_dyn = (-f_x * sb + f_y * cb) / (vehicle.mass * v) - r
    return np.array([dv, w * dbeta_dyn + (1 - w) * dbeta_kin, w * dr_dyn + (1 - w) * dr_kin])


def _check_state(state: ArrayLike) -> tuple[float, float, float]:
    state = np.asarray(state, dtype=float)
    if state.shape != (3,) or not np.all(np.isfinite(state)):
        raise ValueError(f"state must be 3 finite numbers, got {state!r}")
    return float(state[0]), float(state[1]), float(state[2])
