"""Pacejka magic-formula tire of the truth plant (tire frame, SI units), vectorised over wheels.

Sign convention as in awoisv_ros.tire: the lateral force opposes the slip angle alpha (rad,
alpha > 0 when the contact patch slides to the left); the longitudinal force follows the slip
ratio kappa (-, kappa > 0 when the wheel spins faster than it rolls: traction).

Pure slip, with D = mu(Fz) Fz:
  Fy0 = -D sin(C_y atan(B_y a - E_y (B_y a - atan(B_y a)))),  B_y C_y D = K(Fz)
  Fx0 =  D sin(C_x atan(B_x k - E_x (B_x k - atan(B_x k)))),  B_x C_x D = c_k Fz
  K(Fz) = K0 sin(2 atan(Fz/(p Fz0))) / sin(2 atan(1/p))     (= K0 at Fz0, peak at p Fz0)
  mu(Fz) = mu0 (1 - k_mu (Fz - Fz0)/Fz0), floored at 0.1 mu0
Combined slip (Pacejka's cosine weighting with C = 1, then the friction circle):
  Fx = Fx0 cos(atan(B_xa a)), Fy = Fy0 cos(atan(B_yk k)), |(Fx, Fy)| <= mu Fz.
"""
from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike


class MagicFormulaTire:
    """Magic-formula tire with load-dependent stiffness and friction.

    cornering_stiffness: K0 in N/rad at the nominal load fz_nominal (N); friction: mu0 (-);
    the shape parameters are the PlantConfig mf_* fields (see config/plant.yaml).
    """

    def __init__(self, cornering_stiffness: float, friction: float, fz_nominal: float, *,
                 lateral_shape: float, lateral_curvature: float, stiffness_peak_load: float,
                 mu_load_sensitivity: float, longitudinal_stiffness: float,
                 longitudinal_shape: float, longitudinal_curvature: float,
                 combined_lateral: float, combined_longitudinal: float) -> None:
        for name, value in (("cornering_stiffness", cornering_stiffness), ("friction", friction),
                            ("fz_nominal", fz_nominal), ("lateral_shape", lateral_shape),
                            ("stiffness_peak_load", stiffness_peak_load),
                            ("longitudinal_stiffness", longitudinal_stiffness),
                            ("longitudinal_shape", longitudinal_shape)):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name}: must be positive and finite, got {value}")
        if not (lateral_curvature < 1.0 and longitudinal_curvature < 1.0):
            raise ValueError("magic-formula curvatures E must be < 1")
        self.fz_nominal = float(fz_nominal)
        self.mu0 = float(friction)
        self.c_y, self.e_y = float(lateral_shape), float(lateral_curvature)
        self.c_x, self.e_x = float(longitudinal_shape), float(longitudinal_curvature)
        self.k_x = float(longitudinal_stiffness)
        self.b_yk, self.b_xa = float(combined_lateral), float(combined_longitudinal)
        # K(Fz) = K0 / sin(2 atan(1/p)) * 2u / (1 + u^2), u = Fz / (p Fz0)
        self._u_gain = 1.0 / (stiffness_peak_load * fz_nominal)
        self._k_gain = 2.0 * cornering_stiffness / math.sin(2.0 * math.atan(1.0 / stiffness_peak_load))
        # mu(Fz) = a - b Fz
        self._mu_a = friction * (1.0 + mu_load_sensitivity)
        self._mu_b = friction * mu_load_sensitivity / fz_nominal
        self._mu_floor = 0.1 * friction

    def cornering_stiffness(self, fz: ArrayLike) -> np.ndarray:
        """K(Fz) in N/rad for loads fz in N (>= 0)."""
        u = np.maximum(fz, 0.0) * self._u_gain
        return self._k_gain * u / (1.0 + u * u)

    def friction(self, fz: ArrayLike) -> np.ndarray:
        """Peak friction coefficient mu(Fz)."""
        return np.maximum(self._mu_a - self._mu_b * np.asarray(fz, dtype=float), self._mu_floor)

    def forces(self, kappa: ArrayLike, alpha: ArrayLike, fz: ArrayLike,
               combined: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Fx, Fy, mu) in N, N, - for slip ratios kappa, slip angles alpha (rad), loads fz (N)."""
        fz = np.maximum(fz, 0.0)
        mu = self.friction(fz)
        d = mu * fz
        x = (self.k_x / (self.c_x * mu)) * kappa
        if self.e_x != 0.0:
            x = (1.0 - self.e_x) * x + self.e_x * np.arctan(x)
        fx = d * np.sin(self.c_x * np.arctan(x))
        stiffness = self.cornering_stiffness(fz)
        y = stiffness / (self.c_y * np.maximum(d, 1e-9)) * alpha
        if self.e_y != 0.0:
            y = (1.0 - self.e_y) * y + self.e_y * np.arctan(y)
        fy = -d * np.sin(self.c_y * np.arctan(y))
        if combined:
            fx = fx / np.sqrt(1.0 + (self.b_xa * alpha) ** 2)
            fy = fy / np.sqrt(1.0 + (self.b_yk * kappa) ** 2)
        return fx, fy, mu


def friction_circle(fx: np.ndarray, fy: np.ndarray, limit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Scale (fx, fy) in N onto the circle of radius `limit` (N) where they lie outside it."""
    total = np.hypot(fx, fy)
    outside = total > limit
    if not outside.any():
        return fx, fy
    scale = np.where(outside, limit / np.maximum(total, 1e-12), 1.0)
    return fx * scale, fy * scale
