"""Improved Fiala brush model for the lateral tire force (SPEC.md form of the paper's Eq. 10)."""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def fiala_max_lateral_force(fz: ArrayLike, mu: ArrayLike, fx: ArrayLike = 0.0) -> np.ndarray:
    """Friction-ellipse limit Fymax = sqrt((mu Fz)^2 - Fx^2) in N, 0 where Fx uses all the grip."""
    fz = np.asarray(fz, dtype=float)
    fx = np.asarray(fx, dtype=float)
    return np.sqrt(np.maximum((mu * np.maximum(fz, 0.0)) ** 2 - fx * fx, 0.0))


def fiala_lateral_force(alpha: ArrayLike, fz: ArrayLike, cornering_stiffness: float, mu: float,
                        fx: ArrayLike = 0.0) -> np.ndarray:
    """Lateral tire force Fy in N (tire frame, opposing the slip angle alpha in rad), vectorised.

    Fy = -C tan a + C^2/(3 Fymax) |tan a| tan a - C^3/(27 Fymax^2) tan^3 a   for |a| < a_sl,
    Fy = -Fymax sgn(a)                                                     otherwise,
    with a_sl = atan(3 Fymax / C). dFy/da = -C at a = 0; Fy reaches -Fymax sgn(a) at a_sl.
    fz: vertical load in N (>= 0), fx: longitudinal force in N already using part of the grip.
    """
    alpha = np.asarray(alpha, dtype=float)
    if not np.all(np.isfinite(alpha)):
        raise ValueError("fiala_lateral_force: alpha must be finite")
    if not (np.isfinite(cornering_stiffness) and cornering_stiffness > 0):
        raise ValueError("fiala_lateral_force: cornering_stiffness must be positive and finite")
    if not (np.isfinite(mu) and mu >= 0):
        raise ValueError("fiala_lateral_force: mu must be non-negative and finite")
    fz = np.asarray(fz, dtype=float)
    fx = np.asarray(fx, dtype=float)
    if not np.all(np.isfinite(fz)):
        raise ValueError("fiala_lateral_force: fz must be finite")
    if not np.all(np.isfinite(fx)):
        raise ValueError("fiala_lateral_force: fx must be finite")
    c = float(cornering_stiffness)
    shape = np.broadcast_shapes(alpha.shape, fz.shape, fx.shape)
    alpha = np.broadcast_to(alpha, shape)
    fymax = np.broadcast_to(fiala_max_lateral_force(fz, mu, fx), shape)
    has_grip = fymax > 0.0
    f = np.where(has_grip, fymax, 1.0)
    t = np.tan(np.clip(alpha, -0.5 * np.pi + 1e-9, 0.5 * np.pi - 1e-9))
    brush = -c * t + c * c / (3.0 * f) * np.abs(t) * t - c**3 / (27.0 * f * f) * t**3
    sliding = np.abs(t) >= 3.0 * f / c
    fy = np.where(sliding, -f * np.sign(alpha), brush)
    return np.where(has_grip, fy, 0.0)
