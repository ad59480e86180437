"""Frenet-frame prediction model of the MPC (SPEC.md "Frenet predictive model (corrected)").

State x = [s, d, e_psi, beta, r] (m, m, rad, rad, rad/s), input u = [theta_R, beta_R] (rad),
parameters p = [kappa (1/m), v (m/s), w (-)]: path curvature at the stage, forward speed held over
the horizon, and the low-speed hand-over weight w = dynamics.handover_weight(v):

    ds/dt     = v cos(e_psi + beta) / (1 - kappa d)
    dd/dt     = v sin(e_psi + beta)
    de_psi/dt = r - kappa ds/dt
    dbeta/dt  = w [ (1/(m v)) sum Fy cos(delta - beta) - r ] + (1 - w) (beta_R - beta) / tau
    dr/dt     = w [ (1/Iz) sum Fy (x cos delta + y sin delta) ] + (1 - w) (v tan(theta_R) - r) / tau

with delta = wheel angles of (theta_R, beta_R), Fx neglected, the Fiala tire at static loads.
Built symbolically with casadi once; `linearize` returns exact (automatic) Jacobians and
`linearize_point` the same for one point through casadi's preallocated evaluation buffer (no
argument conversion per call: about 7 us instead of 150 us here); `linearize_affine`, the
controller's per-step call, reads the affine term and the wheel-angle Jacobian of the same
evaluation.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from .. import dynamics
from ..vehicle import VehicleParams
from .layout import NU, NX

NP = 3   # parameters: curvature (1/m), speed (m/s), hand-over weight (-)
INPUT_NAMES = ("theta_R", "beta_R")


def _fiala(alpha: ca.SX, fz: float, c: float, mu: float) -> ca.SX:
    fymax = mu * fz
    t = ca.tan(alpha)
    brush = -c * t + c**2 / (3 * fymax) * ca.fabs(t) * t - c**3 / (27 * fymax**2) * t**3
    return ca.if_else(ca.fabs(t) >= 3 * fymax / c, -fymax * ca.sign(alpha), brush)


def wheel_angle_exprs(vehicle: VehicleParams, u: ca.SX) -> list[ca.SX]:
    """casadi expressions of the wheel angles delta_i (rad) of u = (theta_R, beta_R), as
    kinematics.wheel_angles away from 90 deg (the LoSM inputs the model is used with)."""
    theta_r, beta_r = u[0], u[1]
    st, ct, sb, cb = ca.sin(theta_r), ca.cos(theta_r), ca.sin(beta_r), ca.cos(beta_r)
    return [ca.atan((float(xi) * st + sb * ct) / (cb * ct - float(yi) * st)) for xi, yi in vehicle.wheel_positions]


def frenet_rhs_expr(vehicle: VehicleParams, x: ca.SX, u: ca.SX, p: ca.SX) -> ca.SX:
    """casadi expression of the Frenet model right-hand side."""
    _, d, e_psi, beta, r = (x[i] for i in range(NX))
    theta_r, beta_r = u[0], u[1]
    kappa, v, w = p[0], p[1], p[2]
    pos = vehicle.wheel_positions
    fz = vehicle.static_wheel_loads
    v_safe = ca.if_else(v >= 0, 1, -1) * ca.fmax(ca.fabs(v), dynamics.HANDOVER_SPEED[0])
    vx, vy = v_safe * ca.cos(beta), v_safe * ca.sin(beta)
    fy_body_x = 0
    fy_body_y = 0
    moment = 0
    for i, delta in enumerate(wheel_angle_exprs(vehicle, u)):
        xi, yi = float(pos[i, 0]), float(pos[i, 1])
        cd, sd = ca.cos(delta), ca.sin(delta)
        v_wx, v_wy = vx - r * yi, vy + r * xi
        v_lon = v_wx * cd + v_wy * sd
        v_lat = -v_wx * sd + v_wy * cd
        alpha = ca.atan(v_lat / ca.fmax(ca.fabs(v_lon), dynamics.SLIP_SPEED_FLOOR))
        fy = _fiala(alpha, float(fz[i]), vehicle.cornering_stiffness, vehicle.friction_coefficient)
        fy_body_x += -fy * sd
        fy_body_y += fy * cd
        moment += fy * (xi * cd + yi * sd)
    m, iz, tau = vehicle.mass, vehicle.yaw_inertia, dynamics.KINEMATIC_TIME_CONSTANT
    dbeta_dyn = (-fy_body_x * ca.sin(beta) + fy_body_y * ca.cos(beta)) / (m * v_safe) - r
    dr_dyn = moment / iz
    dbeta = w * dbeta_dyn + (1 - w) * (beta_r - beta) / tau
    dr = w * dr_dyn + (1 - w) * (v * ca.tan(theta_r) - r) / tau
    ds = v * ca.cos(e_psi + beta) / (1 - kappa * d)
    return ca.vertcat(ds, v * ca.sin(e_psi + beta), r - kappa * ds, dbeta, dr)


class FrenetModel:
    """Numeric and linearised Frenet model for one vehicle (casadi functions built once)."""

    def __init__(self, vehicle: VehicleParams) -> None:
        self.vehicle = vehicle
        x = ca.SX.sym("x", NX)
        u = ca.SX.sym("u", NU)
        p = ca.SX.sym("p", NP)
        f = frenet_rhs_expr(vehicle, x, u, p)
        self.rhs = ca.Function("frenet_rhs", [x, u, p], [f])
        a_x, b_u = ca.jacobian(f, x), ca.jacobian(f, u)
        self.jacobian = ca.Function("frenet_jac", [x, u, p], [f, a_x, b_u])
        self._jac_maps: dict[int, ca.Function] = {}
        # one point: f, A, B, the affine term c = f - A x - B u and the wheel angles' Jacobian
        c_aff = f - ca.mtimes(a_x, x) - ca.mtimes(b_u, u)
        c_delta = ca.jacobian(ca.vertcat(*wheel_angle_exprs(vehicle, u)), u)
        self._jac_dense = ca.Function("frenet_jac_dense", [x, u, p],
                                      [f, ca.densify(a_x), ca.densify(b_u), ca.densify(c_aff), ca.densify(c_delta)])
        self._bind_point_buffer()

    def _bind_point_buffer(self) -> None:
        """casadi evaluation buffers of f, linearize_point and linearize_affine: inputs are copied
        into, and results read from, these arrays (the buffers keep views of them). One per model:
        not re-entrant."""
        self._point_in = (np.zeros(NX), np.zeros(NU), np.zeros(NP))
        self._point_out = (np.zeros(NX), np.zeros(NX * NX), np.zeros(NX * NU), np.zeros(NX),
                           np.zeros(self.vehicle.n_wheels * NU))
        self._point_buffer, self._point_eval = self._jac_dense.buffer()
        for i, array in enumerate(self._point_in):
            self._point_buffer.set_arg(i, memoryview(array))
        for i, array in enumerate(self._point_out):
            self._point_buffer.set_res(i, memoryview(array))
        self._rhs_in = (np.zeros(NX), np.zeros(NU), np.zeros(NP))
        self._rhs_out = np.zeros(NX)
        self._rhs_buffer, self._rhs_eval = self.rhs.buffer()
        for i, array in enumerate(self._rhs_in):
            self._rhs_buffer.set_arg(i, memoryview(array))
        self._rhs_buffer.set_res(0, memoryview(self._rhs_out))
        self._busy = False

    def __getstate__(self) -> dict:   # the buffer is a native object: rebuilt on unpickling / copying
        return {k: v for k, v in self.__dict__.items()
                if not k.startswith(("_point_", "_rhs_"))}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._bind_point_buffer()

    @staticmethod
    def parameters(kappa: ArrayLike, v: float) -> np.ndarray:
        """Parameter vector(s) [kappa, v, w] for curvature(s) kappa (1/m) and speed v (m/s)."""
        kappa = np.atleast_1d(np.asarray(kappa, dtype=float))
        w = dynamics.handover_weight(v)
        return np.vstack([kappa, np.full_like(kappa, v), np.full_like(kappa, w)])

    def f(self, x: ArrayLike, u: ArrayLike, kappa: float, v: float) -> np.ndarray:
        """dx/dt (NX,) at state x, input u, curvature kappa (1/m) and speed v (m/s), as a new array."""
        self._write_inputs(self._rhs_in, x, u, kappa, v)
        try:
            self._rhs_eval()
            return self._rhs_out.copy()
        finally:
            self._busy = False

    def linearize_point(self, x0: ArrayLike, u0: ArrayLike, kappa: float,
                        v: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Continuous-time (f0 (NX,), A (NX, NX), B (NX, NU)) at one point (x0, u0), curvature kappa
        (1/m) and speed v (m/s): the values of `linearize` for a single stage, as new arrays."""
        self._write_inputs(self._point_in, x0, u0, kappa, v)
        try:
            self._point_eval()
            f0, a, b = self._point_out[:3]
            return f0.copy(), a.reshape(NX, NX, order="F").copy(), b.reshape(NX, NU, order="F").copy()
        finally:
            self._busy = False

    def linearize_affine(self, x0: ArrayLike, u0: ArrayLike, kappa: float,
                         v: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The controller's per-step linearisation at one point, as new arrays: A (NX, NX),
        B (NX, NU), the affine term c = f0 - A x0 - B u0 (NX,) of dx/dt ~ A x + B u + c, and the
        wheel angles' Jacobian d(delta)/d(theta_R, beta_R) at u0 (n_wheels, NU) of the steering-rate
        rows, all from the same casadi evaluation (kinematics.wheel_angle_jacobian's values for
        LoSM inputs, test_prediction_model)."""
        self._write_inputs(self._point_in, x0, u0, kappa, v)
        try:
            self._point_eval()
            _, a, b, c, c_delta = self._point_out
            return (a.reshape(NX, NX, order="F").copy(), b.reshape(NX, NU, order="F").copy(), c.copy(),
                    c_delta.reshape(-1, NU, order="F").copy())
        finally:
            self._busy = False

    def _write_inputs(self, buffers, x, u, kappa: float, v: float) -> None:
        """Write x, u and the parameters into an evaluation buffer's input arrays and hold the
        buffers (`_busy`, released by the caller in a finally once it has read the results; a plain
        try/finally per call, no context manager: this is the controller's per-step path). Guard
        (nodes/hot_path.py, trick 4): a call while another is in progress (another thread, or
        re-entered) would overwrite its inputs."""
        if self._busy:
            raise RuntimeError("FrenetModel: evaluation buffers in use by another call (one thread "
                               "per model; build a FrenetModel per thread)")
        self._busy = True
        try:
            x_in, u_in, p_in = buffers
            x_in[:] = x
            u_in[:] = u
            p_in[:] = (kappa, v, dynamics.handover_weight(v))
        except BaseException:
            self._busy = False
            raise

    def linearize(self, x0: ArrayLike, u0: ArrayLike, kappa: ArrayLike,
                  v: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Continuous-time (f0, A, B) at (x0, u0) for each stage curvature in `kappa` (n,).

        x0: (n, NX) or (NX,), u0: (n, NU) or (NU,). Returns f0 (n, NX), A (n, NX, NX), B (n, NX, NU).
        """
        kappa = np.atleast_1d(np.asarray(kappa, dtype=float))
        n = kappa.size
        xs = np.broadcast_to(np.asarray(x0, dtype=float), (n, NX)).T
        us = np.broadcast_to(np.asarray(u0, dtype=float), (n, NU)).T
        fmap = self._jac_maps.get(n)
        if fmap is None:
            fmap = self._jac_maps[n] = self.jacobian.map(n)
        f0, a, b = fmap(xs, us, self.parameters(kappa, v))
        f0 = np.asarray(f0).T
        a = np.asarray(a).reshape(NX, n, NX).transpose(1, 0, 2)
        b = np.asarray(b).reshape(NX, n, NU).transpose(1, 0, 2)
        return f0, a, b
