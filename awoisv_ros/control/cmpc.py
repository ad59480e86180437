"""C-MPC baseline: conventional MPC on the linear 2-DOF single-track model in normal steering mode.

Normal steering mode (NSM) keeps the ICR on the body's lateral axis through the CG (B0 = 0), i.e.
beta_R = 0 and only theta_R steers; small angles give delta_i = x_i tan(theta_R) ~ x_i theta_R.
Linear tires (cornering stiffness C per tire, two tires per axle), slip alpha_i = beta + x_i r / v
- x_i theta_R, lateral force -C alpha_i:

    dbeta/dt = -(2C / (m v)) sum_i (beta + x_i r / v - x_i theta_R) - r
    dr/dt    = -(2C / Iz)    sum_i x_i (beta + x_i r / v - x_i theta_R)
    ds/dt = v, dd/dt = v (e_psi + beta), de_psi/dt = r - kappa v

Same QP, cost and constraints as LtvMpc, with beta_R pinned to 0. It cannot hold a relative
heading: with beta ~ 0 the body stays aligned with its velocity (paper Case 2).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from .. import kinematics
from .layout import NU, NX
from .ltvmpc import LtvMpc

if TYPE_CHECKING:
    from ..vehicle import VehicleParams
    from .config import MpcConfig

MIN_MODEL_SPEED = 0.5  # m/s, the model divides by v


class SingleTrackModel:
    """Linear single-track model with the FrenetModel `linearize` / `linearize_point` /
    `linearize_affine` interface."""

    def __init__(self, vehicle: VehicleParams) -> None:
        self.vehicle = vehicle
        x = np.asarray(vehicle.axle_x)
        c2 = 2.0 * vehicle.cornering_stiffness
        self._sums = (c2 * x.size, c2 * x.sum(), c2 * (x * x).sum())

    def matrices(self, v: float) -> tuple[np.ndarray, np.ndarray, float]:
        """Continuous (A, B, c(kappa) factor) at speed v (m/s)."""
        vehicle = self.vehicle
        v = float(np.sign(v) or 1.0) * max(abs(v), MIN_MODEL_SPEED)
        c0, c1, c2 = self._sums
        m, iz = vehicle.mass, vehicle.yaw_inertia
        a = np.zeros((NX, NX))
        b = np.zeros((NX, NU))
        a[1, 2] = a[1, 3] = v
        a[2, 4] = 1.0
        a[3, 3], a[3, 4] = -c0 / (m * v), -c1 / (m * v * v) - 1.0
        a[4, 3], a[4, 4] = -c1 / iz, -c2 / (iz * v)
        b[3, 0], b[4, 0] = c1 / (m * v), c2 / iz
        return a, b, v

    def f(self, x: ArrayLike, u: ArrayLike, kappa: float, v: float) -> np.ndarray:
        a, b, v_model = self.matrices(v)
        drift = np.array([v_model, 0.0, -kappa * v_model, 0.0, 0.0])
        return a @ np.asarray(x, dtype=float) + b @ np.asarray(u, dtype=float) + drift

    def linearize(self, x0: ArrayLike, u0: ArrayLike, kappa: ArrayLike,
                  v: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        kappa = np.atleast_1d(np.asarray(kappa, dtype=float))
        a, b, _ = self.matrices(v)
        f0 = np.array([self.f(x0, u0, k, v) for k in kappa])
        n = kappa.size
        return f0, np.broadcast_to(a, (n, NX, NX)).copy(), np.broadcast_to(b, (n, NX, NU)).copy()

    def linearize_point(self, x0: ArrayLike, u0: ArrayLike, kappa: float,
                        v: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(f0 (NX,), A, B) at one point: `linearize` for a single curvature."""
        a, b, _ = self.matrices(v)
        return self.f(x0, u0, kappa, v), a, b

    def linearize_affine(self, x0: ArrayLike, u0: ArrayLike, kappa: float,
                         v: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, c = f0 - A x0 - B u0, d(delta)/du of the vehicle's wheels at u0): FrenetModel's
        per-step call; the wheel angles are the real vehicle's (kinematics)."""
        x0, u0 = np.asarray(x0, dtype=float), np.asarray(u0, dtype=float)
        f0, a, b = self.linearize_point(x0, u0, kappa, v)
        c_delta = kinematics.wheel_angle_jacobian_unchecked(u0[0], u0[1], self.vehicle.wheel_positions)
        return a, b, f0 - a @ x0 - b @ u0, c_delta


class ConventionalMpc(LtvMpc):
    """C-MPC: LtvMpc machinery on the single-track model with beta_R = 0."""

    name = "cmpc"

    def __init__(self, vehicle: VehicleParams, config: MpcConfig | None = None) -> None:
        super().__init__(vehicle, config, model=SingleTrackModel(vehicle))

    def _input_box(self, limit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.array([-limit[0], 0.0]), np.array([limit[0], 0.0])

    def _project(self, u: ArrayLike) -> np.ndarray:
        return super()._project(np.array([u[0], 0.0]))
