"""NMPC baseline (paper Sec. 4.2 with the nonlinear Frenet model of SPEC.md): casadi + IPOPT.

The same cost and constraints as the LTVMPC (qp.py), in their nonlinear form:

    min  sum_k |x_k - xref_k|_Q^2 + |u_k - uref_k|_R^2 + |x_N - xref_N|_Pf^2 + sum(w2 eps^2 + w1 eps)
    s.t. x_{k+1} = Phi(x_k, u_k; kappa_k, v, w)                    (nonlinear Frenet model)
         |beta_k - beta_R,k'| <= beta_band + eps_beta_k, |r_k| <= r_max + eps_r_k   (k = 1..N)
         |d_N| <= d_f + eps_f, |e_N - eref_N| <= e_f + eps_f,  |u_k| <= input_limit
         +-h sin(theta_R,k) <= cos(theta_R,k) cos(beta_R,k)   (LoSM exactly: |C0| >= h = M/2 + margin)
         |delta_i(u_k) - delta_i(u_{k-1})| <= omega_max T_mpc,  u_{-1} = previous applied input

Phi integrates one MPC stage T_mpc by Radau IIA collocation (degree COLLOCATION_DEGREE, the
collocation states are decision variables). Radau IIA is L-stable, so the stiff beta/r modes
(eigenvalues down to -72 1/s near 1 m/s, h |lambda| = 18 over a stage) need no sub-steps. Explicit
RK4 needs at least 7 sub-steps per stage there (stability limit h |lambda| < 2.785), 8 with a
margin; measured on the default vehicle, 8 made each exact-Hessian evaluation 13x and the build
10x slower than collocation, for the same solution.

Decision vector z = [x_0..x_N, u_0..u_{N-1}, eps_beta_1..N, eps_r_1..N, eps_f, collocation
states]; parameters p = [kappa_0..N-1, eref_0..N, v, w, u_prev] with w = handover_weight(v).
Built once; each step warm-starts from the previous solution moved forward by the elapsed time
(primal) and its multipliers.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from .. import dynamics, kinematics
from ..vehicle import VehicleParams
from .config import MpcConfig
from .layout import BETA, E_PSI, NU, NX, D, R, S
from .ltvmpc import FallbackPlan, input_feedforward, project_input
from .prediction_model import NP, FrenetModel, frenet_rhs_expr
from .types import Command, MeasuredState, Reference, SolveStatus, validate_inputs

COLLOCATION_DEGREE = 3
IPOPT_MAX_ITER = 100
IPOPT_MAX_TIME = 0.5        # s, wall- and CPU-time cap of one solve
IPOPT_TOL = 1e-6
IPOPT_ACCEPTABLE_TOL = 1e-4
WARM_MU_INIT = 1e-4         # barrier parameter when starting from the previous solution
ROLLOUT_STEP = 0.02         # s, RK4 step of the cold-start rollout (h |lambda| <= 1.5)
WARM_PUSH = 1e-6            # IPOPT warm-start bound pushes (primal, multipliers, slacks)


def wheel_angle_expr(vehicle: VehicleParams, u: ca.SX) -> ca.SX:
    """casadi wheel angles (n_wheels,) of u = [theta_R, beta_R]: atan2 of SPEC.md's ratio, equal
    to its arctan wherever the denominator is positive, which LoSM guarantees."""
    st, ct, sb, cb = ca.sin(u[0]), ca.cos(u[0]), ca.sin(u[1]), ca.cos(u[1])
    return ca.vertcat(*[ca.atan2(float(xi) * st + sb * ct, cb * ct - float(yi) * st)
                        for xi, yi in vehicle.wheel_positions])


def _collocation_rollout(vehicle: VehicleParams, dt: float, tau: np.ndarray) -> ca.Function:
    """casadi Function (x, u, p) -> states (NX, len(tau)) at times tau * dt (s), RK4 with steps
    of at most ROLLOUT_STEP (stable for the stiffest beta/r mode)."""
    x, u, p = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("p", NP)
    f = ca.Function("f", [x, u, p], [frenet_rhs_expr(vehicle, x, u, p)])
    out, xk, t_prev = [], x, 0.0
    for t in tau * dt:
        m = max(1, math.ceil((t - t_prev) / ROLLOUT_STEP))
        h = (t - t_prev) / m
        for _ in range(m):
            k1 = f(xk, u, p)
            k2 = f(xk + h / 2 * k1, u, p)
            k3 = f(xk + h / 2 * k2, u, p)
            k4 = f(xk + h * k3, u, p)
            xk = xk + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(xk)
        t_prev = t
    return ca.Function("rollout", [x, u, p], [ca.horzcat(*out)])


@dataclass(frozen=True)
class NlpOutcome:
    """IPOPT outcome: return status, usable / fully converged flags, iterations, wall time (s),
    states (N+1, NX), inputs (N, NU), largest soft-constraint violation."""

    status: str
    ok: bool
    accurate: bool
    iterations: int
    solve_time_s: float
    x: np.ndarray
    u: np.ndarray
    slack_max: float


class Nmpc:
    """Nonlinear MPC on the Frenet model (IPOPT, exact Hessian), same interface as LtvMpc.
    `max_iter` and `max_time` (s) cap each IPOPT solve."""

    name = "nmpc"

    def __init__(self, vehicle: VehicleParams, config: MpcConfig | None = None,
                 model: FrenetModel | None = None, *, max_iter: int = IPOPT_MAX_ITER,
                 max_time: float = IPOPT_MAX_TIME) -> None:
        if int(max_iter) != max_iter or max_iter < 1:
            raise ValueError(f"max_iter: integer >= 1 required, got {max_iter!r}")
        if not (math.isfinite(max_time) and max_time > 0):
            raise ValueError(f"max_time: positive number of seconds required, got {max_time!r}")
        self.vehicle = vehicle
        self.cfg = cfg = config or MpcConfig()
        self.n = cfg.horizon
        self.model = model or FrenetModel(vehicle)
        self._losm_h = vehicle.half_track + cfg.losm_margin
        self._tau = np.asarray(ca.collocation_points(COLLOCATION_DEGREE, "radau"))
        self._grid = np.concatenate([[0.0], (np.arange(self.n)[:, None] + self._tau).ravel()])
        self._stage_rollout = _collocation_rollout(vehicle, cfg.mpc_period, self._tau)
        nlp = self._build_nlp()
        ipopt = {"print_level": 0, "sb": "yes", "max_iter": int(max_iter),
                 "max_cpu_time": float(max_time), "max_wall_time": float(max_time),
                 "tol": IPOPT_TOL, "acceptable_tol": IPOPT_ACCEPTABLE_TOL, "acceptable_iter": 5}
        warm = {**ipopt, "warm_start_init_point": "yes", "mu_init": WARM_MU_INIT,
                "warm_start_bound_push": WARM_PUSH, "warm_start_mult_bound_push": WARM_PUSH,
                "warm_start_slack_bound_push": WARM_PUSH}
        common = {"print_time": False, "error_on_fail": False}
        self._cold = ca.nlpsol("nmpc_cold", "ipopt", nlp, {**common, "ipopt": ipopt})
        self._warm = ca.nlpsol("nmpc_warm", "ipopt", nlp, {**common, "ipopt": warm})
        self.reset()

    # ---- construction ----------------------------------------------------------------------------
    def _build_nlp(self) -> dict:
        vehicle, cfg, n, deg = self.vehicle, self.cfg, self.n, COLLOCATION_DEGREE
        self._iu0 = NX * (n + 1)
        self._ieb0 = self._iu0 + NU * n
        self._ic0 = self._ieb0 + 2 * n + 1
        self.nz = self._ic0 + NX * deg * n
        z = ca.SX.sym("z", self.nz)
        xs = ca.reshape(z[:self._iu0], NX, n + 1)
        us = ca.reshape(z[self._iu0:self._ieb0], NU, n)
        slacks = z[self._ieb0:self._ic0]
        eps_b, eps_r, eps_f = slacks[:n], slacks[n:2 * n], slacks[2 * n]
        xc = ca.reshape(z[self._ic0:], NX, deg * n)
        p = ca.SX.sym("p", 2 * n + 3 + NU)
        kappa, e_ref = p[:n], p[n:2 * n + 1]
        v, w, u_prev = p[2 * n + 1], p[2 * n + 2], p[2 * n + 3:]

        sq = {key: np.sqrt(np.asarray(getattr(cfg, key), dtype=float))
              for key in ("q_diag", "pf_diag", "input_weight")}
        cost = cfg.slack_quadratic * ca.sumsqr(slacks) + cfg.slack_linear * ca.sum1(slacks)
        for k in range(n + 1):
            err = xs[:, k] - ca.vertcat(0, 0, e_ref[k], 0, 0)
            cost += ca.sumsqr((sq["pf_diag"] if k == n else sq["q_diag"]) * err)
        for k in range(n):
            u_ref = ca.vertcat(ca.atan(kappa[k]), -e_ref[k]) \
                if cfg.input_reference == "feedforward" else ca.DM.zeros(NU)
            cost += ca.sumsqr(sq["input_weight"] * (us[:, k] - u_ref))

        g, lo, hi = [], [], []

        def add(expr: ca.SX, lo_val: float, hi_val: float) -> None:
            g.append(expr)
            lo.append(np.full(expr.numel(), lo_val))
            hi.append(np.full(expr.numel(), hi_val))

        inf = np.inf
        # dynamics: Radau IIA collocation over each stage, end state = last collocation point
        xx, uu, pp = ca.SX.sym("x", NX), ca.SX.sym("u", NU), ca.SX.sym("p", NP)
        rhs = ca.Function("frenet_rhs", [xx, uu, pp], [frenet_rhs_expr(vehicle, xx, uu, pp)])
        c_mat, d_vec, _ = ca.collocation_coeff(list(self._tau))
        for k in range(n):
            pts = ca.horzcat(xs[:, k], xc[:, deg * k:deg * (k + 1)])
            pk = ca.vertcat(kappa[k], v, w)
            for j in range(deg):
                add(pts @ c_mat[:, j] - cfg.mpc_period * rhs(pts[:, j + 1], us[:, k], pk), 0.0, 0.0)
            add(xs[:, k + 1] - pts @ d_vec, 0.0, 0.0)
        # soft state constraints
        band = cfg.beta_band
        for k in range(1, n + 1):
            gap = xs[BETA, k] - us[1, min(k, n - 1)]
            add(gap - eps_b[k - 1], -inf, band)
            add(gap + eps_b[k - 1], -band, inf)
            add(xs[R, k] - eps_r[k - 1], -inf, cfg.r_max)
            add(xs[R, k] + eps_r[k - 1], -cfg.r_max, inf)
        # soft terminal set
        add(xs[D, n] - eps_f, -inf, cfg.terminal_d)
        add(xs[D, n] + eps_f, -cfg.terminal_d, inf)
        add(xs[E_PSI, n] - e_ref[n] - eps_f, -inf, cfg.terminal_e_psi)
        add(xs[E_PSI, n] - e_ref[n] + eps_f, -cfg.terminal_e_psi, inf)
        # LoSM: |tan theta_R| <= cos(beta_R) / h, multiplied out by cos(theta_R) > 0
        for k in range(n):
            bound = ca.cos(us[0, k]) * ca.cos(us[1, k])
            add(self._losm_h * ca.sin(us[0, k]) - bound, -inf, 0.0)
            add(-self._losm_h * ca.sin(us[0, k]) - bound, -inf, 0.0)
        # wheel steering rate on the exact wheel angles
        rate = cfg.steer_rate_max * cfg.mpc_period
        delta_prev = wheel_angle_expr(vehicle, u_prev)
        for k in range(n):
            delta_k = wheel_angle_expr(vehicle, us[:, k])
            add(delta_k - delta_prev, -rate, rate)
            delta_prev = delta_k

        self._lbg, self._ubg = np.concatenate(lo), np.concatenate(hi)
        self._lbx, self._ubx = np.full(self.nz, -inf), np.full(self.nz, inf)
        self._lbx[self._iu0:self._ieb0] = -cfg.input_limit
        self._ubx[self._iu0:self._ieb0] = cfg.input_limit
        self._lbx[self._ieb0:self._ic0] = 0.0
        return {"x": z, "p": p, "f": cost, "g": ca.vertcat(*g)}

    def reset(self) -> None:
        """Forget the previous plan, input and warm start (start of a run)."""
        self.u_applied = np.zeros(2)
        self.wheel_angles = np.zeros(self.vehicle.n_wheels)
        self.plan = FallbackPlan(self.cfg.max_fallback_steps)
        self._guess: np.ndarray | None = None     # last good primal solution z
        self._duals: tuple | None = None          # (lam_g, lam_x) of that solution, if usable
        self._since_guess = 0                     # control steps since that solution

    def prepare(self) -> None:
        """Nothing to prepare ahead: IPOPT solves the full nonlinear problem from the measurement
        (its warm start is the previous solution, already at hand)."""

    @property
    def planned_inputs(self) -> np.ndarray | None:
        """Inputs (N, NU) of the last successful solve, or None."""
        return None if self.plan.u is None else self.plan.u.copy()

    # ---- main step -------------------------------------------------------------------------------
    def step(self, meas: MeasuredState, ref: Reference) -> Command:
        """One control step: measured state relative to the path and the reference over the
        horizon (kappa, e_psi_ref sampled at the N+1 MPC stages)."""
        t0 = time.perf_counter()
        reason = validate_inputs(meas, ref, self.n, self.cfg)
        if reason:
            return self._safe_command(reason, SolveStatus.REJECTED_INPUT, t0)
        n, v = self.n, float(meas.v)
        kappa = np.asarray(ref.kappa, dtype=float)[:n]
        e_ref = np.asarray(ref.e_psi_ref, dtype=float)[:n + 1]
        u_prev = self._project(self.u_applied)
        params = np.concatenate([kappa, e_ref, [v, dynamics.handover_weight(v)], u_prev])
        sol = self._solve(meas.as_array(), params)
        if sol.ok:
            status = SolveStatus.SOLVED if sol.accurate else SolveStatus.SOLVED_INACCURATE
            self.plan.store(sol.u, sol.x, accurate=sol.accurate)
            if self.plan.exhausted:
                return self._safe_command(self.plan.exhausted_reason(sol.status), SolveStatus.SAFE_STOP, t0, sol)
            u_nominal, reason, predicted = sol.u[0], "", sol.x
        else:
            plan = self.plan.next(self.cfg.control_period, self.cfg.mpc_period)
            if plan is None:
                reason = (self.plan.exhausted_reason(sol.status) if self.plan.u is not None
                          else f"solver: {sol.status}; no previous plan to fall back on")
                return self._safe_command(reason, SolveStatus.SAFE_STOP, t0, sol)
            u_nominal, predicted = plan
            status, reason = SolveStatus.SHIFTED_PREVIOUS, f"solver: {sol.status}"
        u = self._project(u_nominal)
        delta = kinematics.wheel_angles(u[0], u[1], self.vehicle.wheel_positions,
                                        previous=self.wheel_angles)
        self.u_applied, self.wheel_angles = u, delta
        return Command(float(u[0]), float(u[1]), delta, status, sol.iterations, sol.solve_time_s,
                       time.perf_counter() - t0, reason, False, sol.slack_max if sol.ok else 0.0,
                       predicted)

    # ---- solver ----------------------------------------------------------------------------------
    def _solve(self, x0: np.ndarray, params: np.ndarray) -> NlpOutcome:
        lbx, ubx = self._lbx.copy(), self._ubx.copy()
        lbx[:NX] = ubx[:NX] = x0
        self._since_guess += 1
        args = {"p": params, "lbx": lbx, "ubx": ubx, "lbg": self._lbg, "ubg": self._ubg}
        if self._guess is None:
            solver, args["x0"] = self._cold, self._initial_guess(x0, params)
        elif self._duals is None:
            solver, args["x0"] = self._cold, self._shifted_guess(x0)
        else:
            solver = self._warm
            args.update(x0=self._shifted_guess(x0), lam_g0=self._duals[0], lam_x0=self._duals[1])
        t0 = time.perf_counter()
        try:
            res = solver(**args)
            stats = solver.stats()
            status, iterations = str(stats["return_status"]), int(stats.get("iter_count", 0))
        except RuntimeError as exc:   # casadi evaluation error
            res, status, iterations = None, f"error: {exc}", 0
        elapsed = time.perf_counter() - t0
        accurate = status == "Solve_Succeeded"
        z = np.asarray(res["x"]).ravel() if res is not None else np.full(self.nz, np.nan)
        ok = (accurate or status == "Solved_To_Acceptable_Level") and bool(np.all(np.isfinite(z)))
        if ok:
            self._guess, self._since_guess = z.copy(), 0
            self._duals = (np.asarray(res["lam_g"]).ravel(), np.asarray(res["lam_x"]).ravel())
        else:
            self._duals = None    # a failed iterate's multipliers are no warm start
            z = np.full(self.nz, np.nan)
        x = z[:self._iu0].reshape(self.n + 1, NX)
        u = z[self._iu0:self._ieb0].reshape(self.n, NU)
        slack = max(float(np.max(z[self._ieb0:self._ic0])), 0.0) if ok else float("nan")
        return NlpOutcome(status, ok, accurate, iterations, elapsed, x, u, slack)

    def _initial_guess(self, x0: np.ndarray, params: np.ndarray) -> np.ndarray:
        """Cold start: the input reference (or zero) reached from the previous input within the
        steering-rate bound, the states rolled out with RK4 onto the collocation time grid, the
        slacks at the soft-constraint violations of that rollout."""
        n, cfg = self.n, self.cfg
        kappa, e_ref = params[:n], params[n:2 * n + 1]
        v_w, u_prev = params[2 * n + 1:2 * n + 3], params[2 * n + 3:]
        target = np.zeros((n, NU))
        if cfg.input_reference == "feedforward":
            input_feedforward(kappa, e_ref, target)
        us = np.zeros((n, NU))
        u = u_prev
        for k in range(n):
            u = us[k] = self._rate_limited(u, self._project(target[k]))
        traj = np.zeros((self._grid.size, NX))
        traj[0] = x0
        for k in range(n):
            rows = slice(COLLOCATION_DEGREE * k + 1, COLLOCATION_DEGREE * (k + 1) + 1)
            pts = self._stage_rollout(traj[COLLOCATION_DEGREE * k], us[k], np.r_[kappa[k], v_w])
            traj[rows] = np.asarray(pts).T
        if not np.all(np.isfinite(traj)):
            traj[:] = x0
        z = self._pack(traj, us)
        xs = traj[::COLLOCATION_DEGREE]
        slacks = z[self._ieb0:self._ic0]
        gap = xs[1:, BETA] - us[np.minimum(np.arange(1, n + 1), n - 1), 1]
        slacks[:n] = np.maximum(np.abs(gap) - cfg.beta_band, 0.0)
        slacks[n:2 * n] = np.maximum(np.abs(xs[1:, R]) - cfg.r_max, 0.0)
        slacks[2 * n] = max(abs(xs[n, D]) - cfg.terminal_d,
                            abs(xs[n, E_PSI] - e_ref[n]) - cfg.terminal_e_psi, 0.0)
        return z

    def _rate_limited(self, u_from: np.ndarray, u_to: np.ndarray) -> np.ndarray:
        """Farthest point on the segment u_from -> u_to whose wheel angles differ from those of
        u_from by at most the per-stage steering-rate bound (bisection)."""
        pos, rate = self.vehicle.wheel_positions, self.cfg.steer_rate_max * self.cfg.mpc_period
        d_from = kinematics.wheel_angles(u_from[0], u_from[1], pos)

        def within(t: float) -> bool:
            u = u_from + t * (u_to - u_from)
            return np.max(np.abs(kinematics.wheel_angles(u[0], u[1], pos) - d_from)) <= rate

        if within(1.0):
            return np.array(u_to, dtype=float)
        lo, hi = 0.0, 1.0
        for _ in range(20):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if within(mid) else (lo, mid)
        return u_from + lo * (u_to - u_from)

    def _shifted_guess(self, x0: np.ndarray) -> np.ndarray:
        """Last good solution moved forward by the time since it was computed (linear
        interpolation on the collocation time grid, the end held), its first state set to x0."""
        n, z, grid = self.n, self._guess, self._grid
        shift = self._since_guess * self.cfg.control_period / self.cfg.mpc_period
        traj = np.vstack([z[:NX], z[self._ic0:].reshape(-1, NX)])
        traj = np.column_stack([np.interp(grid + shift, grid, traj[:, i]) for i in range(NX)])
        traj[:, S] += x0[S] - traj[0, S]
        traj[0] = x0
        us = z[self._iu0:self._ieb0].reshape(n, NU)
        stages = np.arange(n, dtype=float)
        us = np.column_stack([np.interp(stages + shift, stages, us[:, j]) for j in range(NU)])
        out = self._pack(traj, us)
        out[self._ieb0:self._ic0] = z[self._ieb0:self._ic0]
        return out

    def _pack(self, traj: np.ndarray, us: np.ndarray) -> np.ndarray:
        """Decision vector from the states on the collocation time grid (1 + deg N, NX) and the
        inputs (N, NU); slacks zero."""
        z = np.zeros(self.nz)
        z[:self._iu0] = traj[::COLLOCATION_DEGREE].ravel()
        z[self._iu0:self._ieb0] = us.ravel()
        z[self._ic0:] = traj[1:].ravel()
        return z

    # ---- helpers ---------------------------------------------------------------------------------
    def _project(self, u: ArrayLike) -> np.ndarray:
        return project_input(u, self.cfg.input_limit, self._losm_h)

    def _safe_command(self, reason: str, status: SolveStatus, t0: float, sol: NlpOutcome | None = None) -> Command:
        """Hold the last wheel angles and ask for deceleration to standstill."""
        return Command(float(self.u_applied[0]), float(self.u_applied[1]), self.wheel_angles.copy(),
                       status, sol.iterations if sol else 0, sol.solve_time_s if sol else 0.0,
                       time.perf_counter() - t0, reason, True)

