"""LTV-MPC on OSQP: linearise the Frenet model at one point, exact ZOH, one QP per step.

The same class runs the nominal LTVMPC; awoisv_ros.control.tube_mpc adds the tube feedback.
Per step: validate -> linearise (casadi, one point: A, B, the affine term and the wheel angles'
Jacobian) -> ZOH (scipy expm; curvature of each stage enters the affine term) -> update the
persistent OSQP problem -> solve -> project the input into the exact LoSM set -> wheel angles.
A failed solve reuses the previous plan shifted in time for up to `max_fallback_steps` steps,
then asks for a safe stop.

Linearisation point (`linearization_point`): `measured` linearises at the step's initial state
(the paper). `predicted` splits the step as a real-time iteration does: each step
predicts its initial state one control period ahead with its own model and input (for the tube
variants, the next nominal state), and `prepare()`, called once the command is out, linearises,
discretises and writes the QP matrix there; the next step, once its measurement arrives, only
writes vectors and solves. That step uses the prepared linearisation when its initial state,
speed and curvature lie within `prepare_tolerance` of the predicted ones (and its input is the
one prepared for); otherwise it linearises at its own point, as `measured` does. In every mode
prepare() also runs the last step's bookkeeping for the next one (the tube's nominal state and
filter prediction). step() runs what prepare() did not (offline loops): the results are the same.
`auto` (default) is `predicted` for the tube variants, whose initial state is their nominal state,
known one step ahead but for the nominal correction, and `measured` for LTVMPC and C-MPC, which
start from the noisy measurement itself (docs/results.md, "Linearisation point": predicting it
cost LTVMPC 3.5 % of its heading median).
"""
from __future__ import annotations

import math
import time
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike

from .. import dynamics, kinematics
from ..vehicle import VehicleParams
from .config import MpcConfig
from .delay import DeadTimePredictor, shift_reference
from .discretization import zoh
from .layout import BETA, E_PSI, NX, D, R, S
from .prediction_model import FrenetModel
from .qp import MpcQp, QpSolution, QpWeights
from .types import Command, MeasuredState, Reference, SolveStatus, validate_inputs

_UNIT_S = np.eye(NX)[S]   # adds the arc length s0 back to QP states (which start at s = 0)
_PREVIEW_DENOM_MIN = 0.1  # floor of |1 - kappa d| in the curvature preview's ds/dt (d near 1/kappa)


def losm_theta_limit(beta_r: ArrayLike, half_width: float) -> float | np.ndarray:
    """Largest |theta_R| (rad) keeping |C0| = |cot(theta_R) cos(beta_R)| >= half_width (m)."""
    return np.arctan(np.cos(beta_r) / half_width)


def losm_tangent(beta0: float, half_width: float) -> tuple[float, float]:
    """(a, b) of the LoSM bound |theta_R| <= a + b beta_R linearised at beta0.

    The exact set {|theta| <= atan(cos(beta)/h)} is convex (atan(cos/h) is concave on
    (-pi/2, pi/2)), so its tangent half-planes contain it; the first-order error at |beta - beta0|
    = 0.1 rad is below 0.004 rad and is covered by `losm_margin` on h. The applied input is
    projected onto the exact set afterwards.
    """
    c = math.cos(beta0)
    g = math.atan(c / half_width)
    slope = (-math.sin(beta0) / half_width) / (1.0 + (c / half_width) ** 2)
    return g - slope * beta0, slope


def project_input(u: ArrayLike, input_limit: float, half_width: float) -> np.ndarray:
    """Clip u = (theta_R, beta_R) into the input box |u| <= input_limit (rad) and the exact LoSM
    set |C0| >= half_width (m)."""
    beta_r = min(max(float(u[1]), -input_limit), input_limit)
    theta_max = float(losm_theta_limit(beta_r, half_width))
    return np.array([min(max(float(u[0]), -theta_max), theta_max), beta_r])


def input_feedforward(kappa: np.ndarray, e_ref: np.ndarray, out: np.ndarray) -> np.ndarray:
    """u_ff (n, 2) into `out`: the kinematic input of the path with the body at the reference heading,
    [atan(kappa_k), -e_psi_ref,k] (rad) for the first n of the stage samples kappa (1/m) and e_ref
    (rad); the input reference R weighs u against with `input_reference: feedforward`."""
    n = out.shape[0]
    np.arctan(kappa[:n], out=out[:, 0])
    np.negative(e_ref[:n], out=out[:, 1])
    return out


class FallbackPlan:
    """The last good plan, replayed shifted in time after solver failures. Degraded steps (each
    replayed step) are counted until `max_steps` consecutive accurate solves clear the count, so
    failures interleaved with inaccurate or isolated good solves still reach the limit; an
    inaccurate solve stores its plan but does not clear the count. Once `max_steps` degraded steps
    are used up the plan is exhausted for good: the safe stop latches until reset (a new run or
    a restart of the controller), so persistent solver trouble cannot alternate stop and drive."""

    def __init__(self, max_steps: int) -> None:
        self.max_steps = max_steps
        self.clear()

    def clear(self) -> None:
        self.u: np.ndarray | None = None   # (N, 2) inputs
        self.x: np.ndarray | None = None   # (N+1, 5) predicted states, absolute s
        self.age = 0        # control steps since the plan was stored
        self.steps = 0      # degraded (replayed) steps since the last run of accurate solves
        self.clean_run = 0  # consecutive accurate solves

    def store(self, u: np.ndarray, x: np.ndarray, accurate: bool = True) -> None:
        self.u, self.x, self.age = u.copy(), x.copy(), 0
        self.clean_run = self.clean_run + 1 if accurate else 0
        if self.clean_run >= self.max_steps and not self.exhausted:
            self.steps = 0

    @property
    def exhausted(self) -> bool:
        """max_steps degraded steps used up: the safe stop latches (until reset)."""
        return self.steps >= self.max_steps

    def exhausted_reason(self, solver_status: str) -> str:
        return (f"solver: {solver_status}; {self.steps} degraded steps: safe stop latched until the "
                "controller is reset (new run or restart)")

    def next(self, control_period: float, mpc_period: float) -> tuple[np.ndarray, np.ndarray] | None:
        """(input, remaining predicted states) at the elapsed time, or None when exhausted."""
        self.clean_run = 0
        if self.u is None or self.exhausted:
            return None
        self.steps += 1
        self.age += 1
        k = min(int(self.age * control_period / mpc_period), len(self.u) - 1)
        return self.u[k], self.x[k:]


class Linearisation(NamedTuple):
    """The model linearised and discretised at one point (state with s = 0, input, curvature 1/m,
    speed m/s): ZOH matrices at (mpc_period, control_period), the wheel angles' Jacobian and the
    LoSM tangent (a rad, b rad/rad) at that input."""

    x: np.ndarray
    u: np.ndarray
    kappa: float
    v: float
    ad: np.ndarray        # (2, NX, NX)
    bd: np.ndarray        # (2, NX, NU)
    cd: np.ndarray        # (2, NX)
    c_delta: np.ndarray   # (n_wheels, NU)
    losm_a: float
    losm_b: float


class LtvMpc:
    """Nominal LTVMPC (paper Sec. 4.2) with the Frenet model of SPEC.md. `model`: FrenetModel
    by default (one per controller); another model must provide linearize_affine."""

    name = "ltvmpc"
    auto_point = "measured"   # what linearization_point auto means for this controller

    def __init__(self, vehicle: VehicleParams, config: MpcConfig | None = None,
                 model: FrenetModel | None = None) -> None:
        self.vehicle = vehicle
        self.cfg = cfg = config or MpcConfig()
        self.n = cfg.horizon
        self.model = model or FrenetModel(vehicle)
        self._weights = QpWeights(np.asarray(cfg.q_diag), np.asarray(cfg.input_weight),
                                  np.asarray(cfg.pf_diag), cfg.slack_quadratic, cfg.slack_linear)
        settings = dict(eps_abs=cfg.osqp_eps_abs, eps_rel=cfg.osqp_eps_rel, max_iter=cfg.osqp_max_iter,
                        time_limit=cfg.osqp_time_limit or 1e10, warm_starting=True, polishing=False,
                        verbose=False, check_termination=5, scaling=cfg.osqp_scaling)
        self.qp = MpcQp(self.n, vehicle.n_wheels, self._weights, settings, cfg.accept_residual, cfg.qp_backend)
        self._losm_h = vehicle.half_track + cfg.losm_margin
        self._wheel_pos = vehicle.wheel_positions
        self._zoh_steps = np.array([cfg.mpc_period, cfg.control_period])   # s
        point = self.auto_point if cfg.linearization_point == "auto" else cfg.linearization_point
        self._predict_point = point == "predicted"
        self._tolerance_list = [float(t) for t in cfg.prepare_tolerance[:4]]   # d, e_psi, beta, r
        self._v_tolerance, self._kappa_tolerance = cfg.prepare_tolerance[4:]
        self._kappa_step = cfg.control_period / cfg.mpc_period              # stage 0 -> 1 in one period
        self._feedforward = cfg.input_reference == "feedforward"
        self._c_stages = np.empty((self.n, NX))        # per-step buffers of step(): affine terms,
        self._x_ref = np.zeros((self.n + 1, NX))       # state and input references (qp.update
        self._u_ref = np.zeros((self.n, 2))            # copies them into the QP)
        self.dead_time = DeadTimePredictor(cfg.delay_compensation_steps, cfg.actuator_model, cfg.control_period,
                                           vehicle.steer_time_constant, vehicle.steer_rate_max,
                                           self._wheel_pos)
        self.reset()

    def reset(self) -> None:
        """Forget the previous plan and input (start of a run)."""
        self.u_applied = np.zeros(2)
        self.wheel_angles = np.zeros(self.vehicle.n_wheels)
        self._speed = 0.0
        self.plan = FallbackPlan(self.cfg.max_fallback_steps)
        self.dead_time.reset()
        self._pending: tuple | None = None           # (x_first, u_nominal, lin, kappa_next) of the last step
        self._prepared: Linearisation | None = None  # the next step's linearisation, QP matrix written
        self._ahead_s = 0.0                          # time of the last prepare() run ahead of a step

    def prepare(self) -> None:
        """Preparation phase, to call once the command is sent: the last step's bookkeeping for the
        next one (its predicted state, the tube's nominal state and filter prediction), then, with
        linearization_point predicted, the linearisation, discretisation and QP matrix at the
        predicted point (nothing to do before the first step and after a refused or safe-stop step)."""
        t0 = time.perf_counter()
        if self._prepare_next():
            self._ahead_s = time.perf_counter() - t0

    def _prepare_next(self) -> bool:
        pending, self._pending = self._pending, None
        if pending is not None:
            x_first, u_nominal, lin, kappa_next = pending
            x_next = lin.ad[1] @ x_first + lin.bd[1] @ u_nominal + lin.cd[1]
            self._after_command(x_next, u_nominal, lin.ad[1], lin.bd[1])
            if self._predict_point:
                point = x_next.copy()
                point[S] = 0.0
                self._prepared = self._linearise(point, self._project(self._previous_input()), kappa_next,
                                                 self._speed)
                self._write_matrix(self._prepared)
        return pending is not None

    def _linearise(self, x: np.ndarray, u: np.ndarray, kappa: float, v: float) -> Linearisation:
        """Linearisation and ZOH at (x, u, kappa, v)."""
        a, b, c, c_delta = self.model.linearize_affine(x, u, kappa, v)
        ad, bd, cd = zoh(a, b, c, self._zoh_steps)
        losm_a, losm_b = losm_tangent(float(u[1]), self._losm_h)
        return Linearisation(x, u, kappa, v, ad, bd, cd, c_delta, losm_a, losm_b)

    def _write_matrix(self, lin: Linearisation) -> None:
        self.qp.update_matrix(ad=lin.ad[0], bd=lin.bd[0], c_delta=lin.c_delta, losm_b=lin.losm_b)

    def _usable(self, lin: Linearisation | None, x: np.ndarray, u: np.ndarray, kappa: float, v: float) -> bool:
        """True when the prepared `lin` may stand in for a linearisation at (x, u, kappa, v)."""
        if lin is None or not (abs(v - lin.v) <= self._v_tolerance and abs(kappa - lin.kappa) <= self._kappa_tolerance):
            return False
        # on floats: four numpy calls on four values cost more than the comparisons (cold cache)
        if not all(abs(a - b) <= t for a, b, t in zip(x[D:].tolist(), lin.x[D:].tolist(), self._tolerance_list)):
            return False
        return np.array_equal(u, lin.u)

    # ---- hooks for the tube variants ------------------------------------------------------------
    def _initial_state(self, x_meas: np.ndarray) -> np.ndarray:
        return x_meas

    def _feedback(self, x_meas: np.ndarray) -> np.ndarray:
        return np.zeros(2)

    def _input_box(self, limit: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) input bounds of the QP for the symmetric limits `limit` (rad)."""
        return -limit, limit

    def _previous_input(self) -> np.ndarray:
        """Input the model is linearised about and the steering-rate rows start from."""
        return self.u_applied

    def _tightening(self, losm_b: float) -> dict:
        """Constraint tightening of the nominal problem (tube variants): beta band, r, inputs, LoSM."""
        return dict(beta=0.0, r=0.0, u=np.zeros(2), theta=0.0)

    def _after_command(self, x_next: np.ndarray, u_nominal: np.ndarray, ad_c: np.ndarray, bd_c: np.ndarray) -> None:
        """Called once the command is out (prepare, or the next step's start) with the state
        predicted one control period ahead (absolute s), the nominal input and the control-period
        discretisation."""

    def _tube_info(self) -> tuple[np.ndarray | None, np.ndarray | None]:
        return None, None

    # ---- main step -------------------------------------------------------------------------------
    def step(self, meas: MeasuredState, ref: Reference) -> Command:
        """One control step: measured state relative to the path and the reference over the
        horizon (kappa, e_psi_ref sampled at the N+1 MPC stages)."""
        t0 = time.perf_counter()
        ahead_s, self._ahead_s = self._ahead_s, 0.0
        self._prepare_next()   # when prepare() was not called since the last step
        prepared, self._prepared = self._prepared, None
        reason = validate_inputs(meas, ref, self.n, self.cfg)
        if reason:
            return self._safe_command(reason, SolveStatus.REJECTED_INPUT, t0)
        cfg, n = self.cfg, self.n
        v = self._speed = float(meas.v)
        x_meas = self._low_speed_measurement(meas.as_array(), v)
        kappa = np.asarray(ref.kappa, dtype=float)[:n + 1]
        e_ref = np.asarray(ref.e_psi_ref, dtype=float)[:n + 1]
        if self.dead_time.active:
            x_meas = self._predict_dead_time(x_meas, float(kappa[0]), v)
            shift = self.dead_time.window / cfg.mpc_period
            kappa, e_ref = shift_reference(kappa, shift), shift_reference(e_ref, shift)
        x_init = self._initial_state(x_meas)
        s0 = x_init[S]
        x_init = x_init.copy()
        x_init[S] = 0.0  # the QP works with s relative to now: nothing in the model depends on s
        # the input prepared for is the projected previous input, fixed since the last command
        u_lin = prepared.u if prepared is not None else self._project(self._previous_input())
        kappa0 = float(kappa[0])
        lin = prepared if self._usable(prepared, x_init, u_lin, kappa0, v) else self._linearise(x_init, u_lin,
                                                                                               kappa0, v)
        c_stages, x_ref, u_ref = self._c_stages, self._x_ref, self._u_ref   # written in full below
        c_stages[:] = lin.cd[0]
        # curvature preview: stage k uses kappa_k in ds/dt and de_psi/dt (first order over a step), in
        # place of the linearisation's curvature and speed (a prepared one's are the prediction's)
        cos_heading = math.cos(x_init[E_PSI] + x_init[BETA])
        denom = 1.0 - kappa[:n] * x_init[D]
        ds_k = v * cos_heading / np.where(np.abs(denom) < _PREVIEW_DENOM_MIN, _PREVIEW_DENOM_MIN, denom)
        if lin is prepared:
            denom_lin = 1.0 - lin.kappa * x_init[D]
            if abs(denom_lin) < _PREVIEW_DENOM_MIN:   # the same floor on a float (no 0-d numpy)
                denom_lin = _PREVIEW_DENOM_MIN
            kappa_lin, ds_lin = lin.kappa, lin.v * cos_heading / denom_lin
        else:
            kappa_lin, ds_lin = kappa[0], ds_k[0]
        c_stages[:, S] += (ds_k - ds_lin) * cfg.mpc_period
        c_stages[:, E_PSI] -= (kappa[:n] * ds_k - kappa_lin * ds_lin) * cfg.mpc_period
        x_ref[:, E_PSI] = e_ref   # the other columns stay zero
        if self._feedforward:
            input_feedforward(kappa, e_ref, u_ref)
        tight = self._tightening(lin.losm_b)
        u_lo, u_hi = self._input_box(cfg.input_limit - tight["u"])
        self.qp.update_vectors(x_init=x_init, c=c_stages, x_ref=x_ref, u_ref=u_ref, u_lo=u_lo, u_hi=u_hi,
                               beta_band=max(cfg.beta_band - tight["beta"], 0.0),
                               r_max=max(cfg.r_max - tight["r"], 0.0),
                               terminal_halfwidth=(cfg.terminal_d, cfg.terminal_e_psi),
                               losm_a=lin.losm_a - tight["theta"], losm_a_first=lin.losm_a, c_delta=lin.c_delta,
                               u_prev=u_lin, rate_bound=cfg.steer_rate_max * cfg.mpc_period,
                               rate_bound_first=cfg.steer_rate_max * cfg.control_period)
        if lin is not prepared:
            self._write_matrix(lin)   # after the vectors, as before the split (with osqp_scaling > 0 the order shows)
        sol = self.qp.solve()
        if sol.ok:
            status = SolveStatus.SOLVED if sol.status == "solved" else SolveStatus.SOLVED_INACCURATE
            predicted = sol.x + _UNIT_S * s0
            self.plan.store(sol.u, predicted, accurate=status is SolveStatus.SOLVED)
            if self.plan.exhausted:
                return self._safe_command(self.plan.exhausted_reason(sol.status), SolveStatus.SAFE_STOP, t0, sol)
            u_nominal, reason = sol.u[0], ""
        else:
            plan = self.plan.next(cfg.control_period, cfg.mpc_period)
            if plan is None:
                reason = (self.plan.exhausted_reason(sol.status) if self.plan.u is not None
                          else f"solver: {sol.status}; no previous plan to fall back on")
                return self._safe_command(reason, SolveStatus.SAFE_STOP, t0, sol)
            u_nominal, predicted = plan
            status, reason = SolveStatus.SHIFTED_PREVIOUS, f"solver: {sol.status}"
        u = self._project(u_nominal + self._feedback(x_meas))
        cmd = self._emit(u, status, sol, t0, reason, predicted, lin is prepared, ahead_s)
        x_first = (sol.x[0] if sol.ok else x_init) + _UNIT_S * s0
        self._pending = (x_first, u_nominal, lin, kappa0 + (float(kappa[1]) - kappa0) * self._kappa_step)
        return cmd

    # ---- helpers ---------------------------------------------------------------------------------
    def _predict_dead_time(self, x: np.ndarray, kappa0: float, v: float) -> np.ndarray:
        """The measurement predicted over the dead-time window (delay.py) with the inputs acting in
        it: per control period, the model linearised at the current (x, u) and ZOH-discretised."""
        step = [self.cfg.control_period]
        for u in self.dead_time.window_inputs(self.u_applied):
            a, b, c, _ = self.model.linearize_affine(x, u, kappa0, v)
            ad, bd, cd = zoh(a, b, c, step)
            x = ad[0] @ x + bd[0] @ u + cd[0]
        return x

    def _low_speed_measurement(self, x: np.ndarray, v: float) -> np.ndarray:
        """Below the model's hand-over speed the measured sideslip (the angle of a near-zero, noisy
        velocity) and yaw rate carry no information: blend them, with the same weight as the
        model, into their kinematic values beta_R and v tan(theta_R) of the last command."""
        w = dynamics.handover_weight(v)
        if w == 1.0:
            return x
        x = x.copy()
        theta_r, beta_r = self.u_applied
        x[BETA] = w * x[BETA] + (1.0 - w) * beta_r
        x[R] = w * x[R] + (1.0 - w) * v * math.tan(theta_r)
        return x

    def _project(self, u: ArrayLike) -> np.ndarray:
        return project_input(u, self.cfg.input_limit, self._losm_h)

    def _emit(self, u: np.ndarray, status: SolveStatus, sol: QpSolution, t0: float, reason: str,
              predicted: np.ndarray | None, prepared: bool, ahead_s: float) -> Command:
        delta = kinematics.wheel_angles_unchecked(u[0], u[1], self._wheel_pos, previous=self.wheel_angles)
        self.u_applied, self.wheel_angles = u, delta
        self.dead_time.sent(u)
        e, e_fb = self._tube_info()
        return Command(float(u[0]), float(u[1]), delta, status, sol.iterations, sol.solve_time_s,
                       time.perf_counter() - t0, reason, False, sol.slack_max if sol.ok else 0.0,
                       predicted, e, e_fb, prepared, ahead_s)

    def _safe_command(self, reason: str, status: SolveStatus, t0: float, sol: QpSolution | None = None) -> Command:
        """Hold the last wheel angles and ask for deceleration to standstill."""
        self.dead_time.sent(self.u_applied)
        return Command(float(self.u_applied[0]), float(self.u_applied[1]), self.wheel_angles.copy(),
                       status, sol.iterations if sol else 0, sol.solve_time_s if sol else 0.0,
                       time.perf_counter() - t0, reason, True)
