"""Tracking metrics shared by the offline closed loop and the bag report (metrics.json keys).

Errors are taken from the true plant state (not the noisy measurement). Input smoothness is the
paper's Eqs. 57-58: the sliding standard deviation of each wheel-angle command over windows of
SMOOTHNESS_WINDOW samples (0.5 s at 50 Hz; the paper does not give W), averaged over all wheels.
"""
from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from numpy.typing import ArrayLike

SMOOTHNESS_WINDOW = 25  # samples
LAG_MIN_RATE_STD = 0.01  # rad/s: heading_lag is fitted only where the heading reference moves
SOLVED_STATUSES = ("solved", "solved_inaccurate")
# controller key -> the name tables and figures show
CONTROLLER_DISPLAY = {"ltvmpc": "LTVMPC", "t-ltvmpc": "T-LTVMPC", "ft-ltvmpc": "FT-LTVMPC", "nmpc": "NMPC",
                      "cmpc": "C-MPC"}


def sliding_std(signal: ArrayLike, window: int = SMOOTHNESS_WINDOW) -> float:
    """sigma_mov of Eq. 57: sqrt(mean over windows of the within-window variance); a signal
    shorter than the window is one window."""
    signal = np.asarray(signal, dtype=float)
    if signal.size == 0:
        raise ValueError("sliding_std: empty signal")
    window = min(window, signal.size)
    return float(np.sqrt(np.mean(np.var(sliding_window_view(signal, window), axis=-1))))


def input_smoothness(wheel_angles: ArrayLike, window: int = SMOOTHNESS_WINDOW) -> float:
    """sigma_avg of Eq. 58 for wheel angles (n_samples, n_wheels) in rad."""
    angles = np.asarray(wheel_angles, dtype=float)
    return float(np.mean([sliding_std(angles[:, j], window) for j in range(angles.shape[1])]))


def _stats(values: ArrayLike, scale: float = 1.0, prefix: str = "") -> dict[str, float]:
    a = np.abs(np.asarray(values, dtype=float)) * scale
    return {f"{prefix}max": float(a.max()), f"{prefix}median": float(np.median(a)),
            f"{prefix}rms": float(math.sqrt(np.mean(a * a)))}


def heading_lag(heading_error_rad: ArrayLike, heading_reference_rad: ArrayLike, times_s: ArrayLike) -> float | None:
    """Time (s) by which the heading follows a moving heading reference: minus the least-squares
    slope of the signed heading error e_psi - e_psi,ref (rad) on the reference's rate (rad/s,
    np.gradient over times_s), fitted with an offset. A heading lagging by tau gives
    e_psi(t) = e_psi,ref(t - tau), an error of -tau d(e_psi,ref)/dt. None when the reference rate's
    standard deviation is below LAG_MIN_RATE_STD: a heading reference that holds still, or ramps at
    one rate throughout, where a lag cannot be told from an offset. A step in e_psi,ref (no ramp)
    gives a rate spike that weighs heavily in the fit; the scenario files ramp it."""
    error = np.asarray(heading_error_rad, dtype=float)
    ref = np.asarray(heading_reference_rad, dtype=float)   # (-pi/2, pi/2): no wrapping
    t = np.asarray(times_s, dtype=float)
    if error.size < 3 or ref.size != error.size or t.size != error.size or np.any(np.diff(t) <= 0):
        return None
    rate = np.gradient(ref, t)
    if rate.std() < LAG_MIN_RATE_STD:
        return None
    rate_c = rate - rate.mean()
    return float(-(rate_c @ (error - error.mean())) / (rate_c @ rate_c))


def compute_metrics(lateral_error_m: ArrayLike, heading_error_rad: ArrayLike, wheel_angles_rad: ArrayLike,
                    solve_time_s: ArrayLike, iterations: ArrayLike, statuses: Iterable[object],
                    heading_reference_rad: ArrayLike | None = None, times_s: ArrayLike | None = None) -> dict:
    """metrics.json dictionary from per-step arrays (equal length, one entry per control step);
    with the heading reference (rad) and the step times (s) also heading_lag_s (heading_lag)."""
    lateral = np.asarray(lateral_error_m, dtype=float)
    heading = np.asarray(heading_error_rad, dtype=float)
    if lateral.size == 0 or lateral.size != heading.size:
        raise ValueError("compute_metrics: lateral and heading errors must be non-empty, equal length")
    if not (np.all(np.isfinite(lateral)) and np.all(np.isfinite(heading))):
        raise ValueError("compute_metrics: errors contain NaN/Inf")
    times_ms = np.asarray(solve_time_s, dtype=float) * 1e3
    iters = np.asarray(iterations, dtype=float)
    statuses = [str(s) for s in statuses]
    out = {}
    out.update({f"lateral_error_{k}_m": v for k, v in _stats(lateral).items()})
    out.update({f"heading_error_{k}_deg": v for k, v in _stats(heading, 180.0 / math.pi).items()})
    out["input_smoothness_sigma_avg"] = input_smoothness(wheel_angles_rad)
    out["input_smoothness_window_samples"] = min(SMOOTHNESS_WINDOW, lateral.size)
    out["solve_time_median_ms"] = float(np.median(times_ms))
    out["solve_time_p99_ms"] = float(np.percentile(times_ms, 99))
    out["solve_time_max_ms"] = float(times_ms.max())
    out["iterations_median"] = float(np.median(iters))
    out["iterations_max"] = int(iters.max())
    out["solver_failures"] = int(sum(s not in SOLVED_STATUSES for s in statuses))
    out["samples"] = int(lateral.size)
    if heading_reference_rad is not None and times_s is not None:
        out["heading_lag_s"] = heading_lag(heading, heading_reference_rad, times_s)
    return out
