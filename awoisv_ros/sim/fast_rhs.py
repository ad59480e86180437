"""Compiled (numba) right-hand side and RK4 step of the truth plant: the same equations as
TruthPlant's Python reference (`TruthPlant._rhs`, docs/plant.md), written per wheel as loops.

State layout (as TruthPlant): x, y, psi (global, m, rad), vx, vy, r (body, m/s, rad/s), omega
(2N, rad/s), delta (2N, rad), kappa (2N, -), tan(alpha) (2N, -), lagged ax, ay (m/s^2).
The constants come in one float array (index names below, built by `kernel_constants`) and the
per-wheel/per-axle vectors as arrays; numba compiles on first use and caches the machine code on
disk (cache=True), so later processes only load it. test/test_plant_fast_rhs.py checks that this
kernel and the reference agree to 1e-9 on random states and inputs.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

if TYPE_CHECKING:
    from .plant import TruthPlant

# Indices into the constants array.
(N_WHEELS, STEERING, LOAD_TRANSFER, COMBINED, FIALA, WEIGHT, INV_MASS, INV_INERTIA, WHEEL_RADIUS,
 INV_WHEEL_INERTIA, STEER_RATE_MAX, INV_STEER_TAU, STEER_MAX, SLIP_FLOOR, INV_SIGMA_LON, INV_SIGMA_LAT,
 INV_TAU_LOAD, INV_LOW_SPEED, DAMP_LON, DAMP_LAT, ROLLING_GAIN, INV_ROLLING_SPEED, MU_A, MU_B,
 MU_FLOOR, K_X, C_X, E_X, U_GAIN, K_GAIN, C_Y, E_Y, B_XA, B_YK, FIALA_C, FIALA_MU) = range(36)
N_CONSTANTS = 36
_BODY = 6


def kernel_constants(plant: TruthPlant) -> np.ndarray:
    """The constants array of a TruthPlant (its true vehicle, config and tire model)."""
    cfg, tv, tire = plant.config, plant.true_vehicle, plant._tire_model
    c = np.zeros(N_CONSTANTS)
    c[N_WHEELS] = plant._n
    c[STEERING] = float(cfg.steering_actuators)
    c[LOAD_TRANSFER] = float(cfg.load_transfer)
    c[COMBINED] = float(cfg.combined_slip)
    c[FIALA] = float(cfg.tire_model == "fiala")
    c[WEIGHT] = plant._weight
    c[INV_MASS] = plant._inv_mass
    c[INV_INERTIA] = plant._inv_inertia
    c[WHEEL_RADIUS] = tv.wheel_radius
    c[INV_WHEEL_INERTIA] = 1.0 / tv.wheel_inertia
    c[STEER_RATE_MAX] = tv.steer_rate_max
    c[INV_STEER_TAU] = 1.0 / tv.steer_time_constant
    c[STEER_MAX] = tv.steer_max
    c[SLIP_FLOOR] = cfg.slip_speed_floor
    c[INV_SIGMA_LON] = plant._inv_sigma_lon
    c[INV_SIGMA_LAT] = plant._inv_sigma_lat
    c[INV_TAU_LOAD] = plant._inv_tau_load
    c[INV_LOW_SPEED] = plant._inv_low_speed
    c[DAMP_LON] = cfg.low_speed_damping_lon
    c[DAMP_LAT] = cfg.low_speed_damping_lat
    c[ROLLING_GAIN] = plant._rolling_gain
    c[INV_ROLLING_SPEED] = plant._inv_rolling_speed
    c[MU_A], c[MU_B], c[MU_FLOOR] = tire._mu_a, tire._mu_b, tire._mu_floor
    c[K_X], c[C_X], c[E_X] = tire.k_x, tire.c_x, tire.e_x
    c[U_GAIN], c[K_GAIN], c[C_Y], c[E_Y] = tire._u_gain, tire._k_gain, tire.c_y, tire.e_y
    c[B_XA], c[B_YK] = tire.b_xa, tire.b_yk
    c[FIALA_C], c[FIALA_MU] = tv.cornering_stiffness, tv.friction_coefficient
    return c


@njit(cache=True)
def _loads(ax, ay, c, axle_static, long_gain, lat_gain, fz_static, fz):
    """Wheel loads (N) into fz, as TruthPlant._loads."""
    n = fz.shape[0]
    if c[LOAD_TRANSFER] == 0.0:
        fz[:] = fz_static
        return
    lowest = np.inf
    for k in range(n // 2):
        axle = 0.5 * (axle_static[k] + long_gain[k] * ax)
        shift = lat_gain[k] * ay
        fz[2 * k] = axle - shift
        fz[2 * k + 1] = axle + shift
        lowest = min(lowest, fz[2 * k], fz[2 * k + 1])
    if lowest < 0.0:  # wheel lift: clamp and keep sum(Fz) = m g
        total = 0.0
        for i in range(n):
            fz[i] = max(fz[i], 0.0)
            total += fz[i]
        scale = c[WEIGHT] / total
        for i in range(n):
            fz[i] *= scale


@njit(cache=True)
def _tire(kappa, alpha, fz, c):
    """(Fx, Fy, mu) of one tire, as MagicFormulaTire.forces (and the Fiala lateral force)."""
    load = max(fz, 0.0)
    mu = max(c[MU_A] - c[MU_B] * load, c[MU_FLOOR])
    d = mu * load
    x = (c[K_X] / (c[C_X] * mu)) * kappa
    if c[E_X] != 0.0:
        x = (1.0 - c[E_X]) * x + c[E_X] * math.atan(x)
    fx = d * math.sin(c[C_X] * math.atan(x))
    u = load * c[U_GAIN]
    stiffness = c[K_GAIN] * u / (1.0 + u * u)
    y = stiffness / (c[C_Y] * max(d, 1e-9)) * alpha
    if c[E_Y] != 0.0:
        y = (1.0 - c[E_Y]) * y + c[E_Y] * math.atan(y)
    fy = -d * math.sin(c[C_Y] * math.atan(y))
    combined = c[COMBINED] != 0.0
    if combined:
        fx = fx / math.sqrt(1.0 + (c[B_XA] * alpha) ** 2)
        fy = fy / math.sqrt(1.0 + (c[B_YK] * kappa) ** 2)
    if c[FIALA] != 0.0:
        fx_used = fx if combined else 0.0
        cs = c[FIALA_C]
        fymax = math.sqrt(max((c[FIALA_MU] * load) ** 2 - fx_used * fx_used, 0.0))
        if fymax > 0.0:
            t = math.tan(min(max(alpha, -0.5 * math.pi + 1e-9), 0.5 * math.pi - 1e-9))
            if abs(t) >= 3.0 * fymax / cs:
                fy = -fymax * np.sign(alpha)
            else:
                fy = (-cs * t + cs * cs / (3.0 * fymax) * abs(t) * t
                      - cs ** 3 / (27.0 * fymax * fymax) * t ** 3)
        else:
            fy = 0.0
    return fx, fy, mu


@njit(cache=True)
def rhs(s: np.ndarray, cmd: np.ndarray, torque: np.ndarray, c: np.ndarray, px: np.ndarray, py: np.ndarray,
        axle_static: float, long_gain: float, lat_gain: float, fz_static: np.ndarray, out: np.ndarray) -> None:
    """State derivative of the truth plant into `out` (same layout as s)."""
    n = px.shape[0]
    o_omega, o_delta, o_kappa, o_tan = _BODY, _BODY + n, _BODY + 2 * n, _BODY + 3 * n
    size = s.shape[0]
    vx, vy, r, psi = s[3], s[4], s[5], s[2]
    fz = np.empty(n)
    _loads(s[size - 2], s[size - 1], c, axle_static, long_gain, lat_gain, fz_static, fz)
    v_lon = np.empty(n)
    v_lat = np.empty(n)
    fx = np.empty(n)
    fy = np.empty(n)
    limit = np.empty(n)
    cos_d = np.empty(n)
    sin_d = np.empty(n)
    radius = c[WHEEL_RADIUS]
    fade_needed = False
    for i in range(n):
        delta = s[o_delta + i]
        cd, sd = math.cos(delta), math.sin(delta)
        cos_d[i], sin_d[i] = cd, sd
        v_wx = vx - r * py[i]
        v_wy = vy + r * px[i]
        v_lon[i] = v_wx * cd + v_wy * sd
        v_lat[i] = v_wy * cd - v_wx * sd
        fx[i], fy[i], mu = _tire(s[o_kappa + i], math.atan(s[o_tan + i]), fz[i], c)
        limit[i] = mu * fz[i]
        if abs(v_lon[i]) * c[INV_LOW_SPEED] < 1.0:
            fade_needed = True
    f_bx_sum = 0.0
    f_by_sum = 0.0
    mz = 0.0
    for i in range(n):
        fxi, fyi = fx[i], fy[i]
        if fade_needed:  # low-speed contact-patch damping, cosine fade to 0 at v_low
            fade = 0.5 * (1.0 + math.cos(math.pi * min(abs(v_lon[i]) * c[INV_LOW_SPEED], 1.0)))
            fxi = fxi + fade * c[DAMP_LON] * (s[o_omega + i] * radius - v_lon[i])
            fyi = fyi - fade * c[DAMP_LAT] * v_lat[i]
        if c[COMBINED] != 0.0:  # friction circle
            total = math.hypot(fxi, fyi)
            if total > limit[i]:
                scale = limit[i] / max(total, 1e-12)
                fxi, fyi = fxi * scale, fyi * scale
        fx[i] = fxi
        f_bx = fxi * cos_d[i] - fyi * sin_d[i]
        f_by = fxi * sin_d[i] + fyi * cos_d[i]
        f_bx_sum += f_bx
        f_by_sum += f_by
        mz += px[i] * f_by - py[i] * f_bx
    ax = f_bx_sum * c[INV_MASS]
    ay = f_by_sum * c[INV_MASS]
    cp, sp = math.cos(psi), math.sin(psi)
    out[0] = vx * cp - vy * sp
    out[1] = vx * sp + vy * cp
    out[2] = r
    out[3] = ax + r * vy
    out[4] = ay - r * vx
    out[5] = mz * c[INV_INERTIA]
    floor = c[SLIP_FLOOR]
    rate_max = c[STEER_RATE_MAX]
    for i in range(n):
        rolling_speed = s[o_omega + i] * radius
        rolling = c[ROLLING_GAIN] * fz[i] * math.tanh(rolling_speed * c[INV_ROLLING_SPEED])
        out[o_omega + i] = (torque[i] - radius * fx[i] - rolling) * c[INV_WHEEL_INERTIA]
        if c[STEERING] != 0.0:
            rate = (cmd[i] - s[o_delta + i]) * c[INV_STEER_TAU]
            out[o_delta + i] = min(max(rate, -rate_max), rate_max)
        else:
            out[o_delta + i] = 0.0
        abs_lon = abs(v_lon[i])
        den_lon = max(max(abs_lon, abs(rolling_speed)), floor)
        out[o_kappa + i] = (rolling_speed - v_lon[i] - den_lon * s[o_kappa + i]) * c[INV_SIGMA_LON]
        den_lat = max(abs_lon, floor)
        out[o_tan + i] = (v_lat[i] - den_lat * s[o_tan + i]) * c[INV_SIGMA_LAT]
    out[size - 2] = (ax - s[size - 2]) * c[INV_TAU_LOAD]
    out[size - 1] = (ay - s[size - 1]) * c[INV_TAU_LOAD]


@njit(cache=True)
def rk4_steps(s: np.ndarray, cmd: np.ndarray, torque: np.ndarray, h: float, substeps: int, c: np.ndarray,
              px: np.ndarray, py: np.ndarray, axle_static: float, long_gain: float, lat_gain: float,
              fz_static: np.ndarray) -> np.ndarray:
    """`substeps` RK4 steps of length h (s) from s with the commands held; the actual wheel
    angles are clipped to +-steer_max after each step (as TruthPlant.step). Returns a new array."""
    n = px.shape[0]
    size = s.shape[0]
    y = s.copy()
    k1, k2, k3, k4 = np.empty(size), np.empty(size), np.empty(size), np.empty(size)
    tmp = np.empty(size)
    half, sixth = 0.5 * h, h / 6.0
    steer_max = c[STEER_MAX]
    args = (c, px, py, axle_static, long_gain, lat_gain, fz_static)
    for _ in range(substeps):
        rhs(y, cmd, torque, *args, k1)
        for j in range(size):
            tmp[j] = y[j] + half * k1[j]
        rhs(tmp, cmd, torque, *args, k2)
        for j in range(size):
            tmp[j] = y[j] + half * k2[j]
        rhs(tmp, cmd, torque, *args, k3)
        for j in range(size):
            tmp[j] = y[j] + h * k3[j]
        rhs(tmp, cmd, torque, *args, k4)
        for j in range(size):
            y[j] = y[j] + sixth * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        for i in range(_BODY + n, _BODY + 2 * n):
            y[i] = min(max(y[i], -steer_max), steer_max)
    return y


def warm_cache() -> float:
    """Compile (or load) the kernel for the default vehicle and plant; returns the seconds taken."""
    import time

    from ..vehicle import VehicleParams
    from .plant import TruthPlant

    t0 = time.perf_counter()
    TruthPlant(VehicleParams.default(), rhs="numba")
    return time.perf_counter() - t0


if __name__ == "__main__":
    print(f"awoisv_ros.sim.fast_rhs: kernel compiled or loaded from numba's cache in {warm_cache():.1f} s")
