"""The MPC quadratic program on OSQP, built once with a fixed sparsity pattern.

Decision vector z = [x_0..x_N (NX each), u_0..u_{N-1} (NU each), eps_beta_1..N, eps_r_1..N, eps_f]:
states x = [s, d, e_psi, beta, r], inputs u = [theta_R, beta_R], slacks of the soft constraints.

    min  sum_k |x_k - xref_k|_Q^2 + |u_k - uref_k|_R^2 + |x_N - xref_N|_Pf^2
         + sum(w2 eps^2 + w1 eps)
    s.t. x_0 = x_init,  x_{k+1} = Ad x_k + Bd u_k + c_k
         |beta_k - beta_R,k'| <= beta_band + eps_beta_k        (soft, k' = min(k, N-1))
         |r_k| <= r_max + eps_r_k                                (soft)
         terminal set |d_N| <= d_f + eps_f, |e_N - eref_N| <= e_f + eps_f   (soft)
         u_lo <= u_k <= u_hi                                     (hard boxes)
         |theta_R,k| <= a + b beta_R,k                           (LoSM, convexified: hard)
         |C_delta (u_k - u_{k-1})| <= omega_max T_mpc            (steering rate between stages)
         |C_delta (u_0 - u_prev)|  <= omega_max T_control        (the command applied now)

Each step only values change: `update_matrix` writes the A-matrix values of a linearisation (kept
in CSC order; OSQP refactorises its KKT matrix) and `update_vectors` q, l, u, in place through
precomputed index maps (no setup, no sparse rebuild); OSQP keeps its workspace and warm start. The
two parts are separate so that a controller can write the matrix before its measurement arrives
(LtvMpc.prepare); `update` writes both. Two backends carry the per-step calls: `OsqpBackend`
(reference) through OSQP's public Python API, and `OsqpDirectBackend` (default, the fast path)
straight to the extension solver (`OSQP._solver`, osqp 1.1), skipping what the wrapper adds per
call (clipping l, u to +-OSQP_INFTY, stored clipped here from the start; the derivative cache; a
copy of every info field). Both give the same solutions (test/test_qp.py); without the extension attribute the
direct backend falls back to the public API.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import osqp
import scipy.sparse as sp
from numpy.typing import ArrayLike

from .layout import BETA, E_PSI, NU, NX, D, R

INF = osqp.constant("OSQP_INFTY")  # OSQP's infinite bound (it clips larger values to it)
# the per-step bound scalars of MpcQp.update_vectors, in the order it writes them after the constants
_BOUND_SCALARS = ("zero", "inf", "-inf", "-beta_band", "beta_band", "-r_max", "r_max", "-d_f", "d_f",
                  "e_lo", "e_hi", "-losm_a", "losm_a", "-losm_a_first", "losm_a_first", "-rate", "rate")
_K = {name: i for i, name in enumerate(_BOUND_SCALARS)}


@dataclass(frozen=True)
class QpWeights:
    """Diagonal weights: q (NX,), r (NU,), pf (NX,), slack quadratic/linear weights."""

    q: np.ndarray
    r: np.ndarray
    pf: np.ndarray
    slack_quadratic: float
    slack_linear: float


@dataclass(frozen=True)
class QpSolution:
    """Raw OSQP outcome: status string, iterations, solve time (s) and the primal split up."""

    status: str
    ok: bool
    iterations: int
    solve_time_s: float
    x: np.ndarray          # (N+1, NX)
    u: np.ndarray          # (N, NU)
    slack_max: float       # largest soft-constraint violation (rad, rad/s or m)


class _EntryTable:
    """COO entries collected group by group, mapped to positions in the CSC data array."""

    def __init__(self) -> None:
        self.rows: list[np.ndarray] = []
        self.cols: list[np.ndarray] = []
        self.vals: list[np.ndarray] = []
        self.count = 0

    def add(self, rows: ArrayLike, cols: ArrayLike, vals: ArrayLike) -> slice:
        rows, cols = np.asarray(rows).ravel(), np.asarray(cols).ravel()
        vals = np.broadcast_to(np.asarray(vals, dtype=float), rows.shape).ravel()
        self.rows.append(rows)
        self.cols.append(cols)
        self.vals.append(vals.copy())
        start = self.count
        self.count += rows.size
        return slice(start, self.count)

    def to_csc(self, shape: tuple[int, int]) -> tuple[sp.csc_matrix, np.ndarray]:
        """(CSC matrix, position of each entry in its data array)."""
        rows, cols = np.concatenate(self.rows), np.concatenate(self.cols)
        ids = np.arange(1, self.count + 1, dtype=float)
        mat = sp.csc_matrix((ids, (rows, cols)), shape=shape)
        if mat.nnz != self.count:
            raise RuntimeError("duplicate entries in the QP sparsity pattern")
        perm = mat.data.astype(np.int64) - 1
        mat.data = np.concatenate(self.vals)[perm]
        position = np.empty(self.count, dtype=np.int64)
        position[perm] = np.arange(self.count)
        return mat, position


class OsqpBackend:
    """OSQP through its public Python API (setup, update, solve): the reference backend."""

    name = "osqp"

    def __init__(self, p_mat: sp.csc_matrix, q: np.ndarray, a_mat: sp.csc_matrix, lo: np.ndarray, hi: np.ndarray,
                 settings: dict) -> None:
        self.solver = osqp.OSQP()
        self.solver.setup(p_mat, q, a_mat, lo, hi, **settings)

    def update_matrix(self, a_values: np.ndarray) -> None:
        self.solver.update(Ax=a_values)

    def update_vectors(self, q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
        self.solver.update(q=q, l=lo, u=hi)

    def solve(self) -> tuple[Any, np.ndarray | None]:
        """(info with status, iter, prim_res, dual_res; primal solution or None)."""
        result = self.solver.solve(raise_error=False)
        return result.info, result.x


class OsqpDirectBackend(OsqpBackend):
    """The same OSQP problem, per-step calls straight to the extension solver (osqp 1.1's
    `OSQP._solver`); the public API when that attribute is missing."""

    name = "osqp-direct"

    def __init__(self, p_mat: sp.csc_matrix, q: np.ndarray, a_mat: sp.csc_matrix, lo: np.ndarray, hi: np.ndarray,
                 settings: dict) -> None:
        super().__init__(p_mat, q, a_mat, lo, hi, settings)
        self._ext = getattr(self.solver, "_solver", None)

    def update_matrix(self, a_values: np.ndarray) -> None:
        if self._ext is None:
            return super().update_matrix(a_values)
        self._ext.update_data_mat(P_x=None, P_i=None, A_x=a_values, A_i=None)

    def update_vectors(self, q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
        if self._ext is None:
            return super().update_vectors(q, lo, hi)
        self._ext.update_data_vec(q=q, l=lo, u=hi)

    def solve(self) -> tuple[Any, np.ndarray | None]:
        if self._ext is None:
            return super().solve()
        self._ext.solve()
        return self._ext.info, self._ext.solution.x


BACKENDS = {b.name: b for b in (OsqpBackend, OsqpDirectBackend)}


class MpcQp:
    """The OSQP problem for a horizon of n stages and n_wheels steering-rate rows per stage;
    `backend`: a name in BACKENDS (osqp-direct, the default, or osqp, the public-API reference)."""

    def __init__(self, horizon: int, n_wheels: int, weights: QpWeights, osqp_settings: dict,
                 accept_residual: float = 0.0, backend: str = OsqpDirectBackend.name) -> None:
        n = self.n = int(horizon)
        self.n_wheels = n_wheels
        self.accept_residual = accept_residual
        self.ix = lambda k, i: k * NX + i
        self.iu0 = NX * (n + 1)
        self.iu = lambda k, j: self.iu0 + k * NU + j
        self.ieb0 = self.iu0 + NU * n
        self.ier0 = self.ieb0 + n
        self.ief = self.ier0 + n
        self.nz = self.ief + 1
        self._build_cost(weights)
        self._build_constraints()
        if backend not in BACKENDS:
            raise ValueError(f"QP backend {backend!r}: one of {', '.join(BACKENDS)}")
        self.backend = BACKENDS[backend](self.p_mat, self.q, self.a_mat, self.l, self.u, osqp_settings)

    # ---- construction -------------------------------------------------------------------------
    def _build_cost(self, w: QpWeights) -> None:
        n = self.n
        diag = np.zeros(self.nz)
        for k in range(n):
            diag[self.ix(k, 0):self.ix(k, 0) + NX] = w.q
            diag[self.iu(k, 0):self.iu(k, 0) + NU] = w.r
        diag[self.ix(n, 0):self.ix(n, 0) + NX] = w.pf
        diag[self.ieb0:] = w.slack_quadratic
        self.p_mat = sp.diags(2.0 * diag).tocsc()  # OSQP minimises 1/2 z'Pz + q'z
        self.q = np.zeros(self.nz)
        self.q[self.ieb0:] = w.slack_linear
        # q of the tracking terms is scale * reference: -2 Q (stages 0..N-1), -2 Pf (stage N), -2 R
        self._q_state_scale = np.vstack([np.tile(-2.0 * w.q, (n, 1)), -2.0 * w.pf])
        self._q_input_scale = -2.0 * w.r
        self._q_states = self.q[:self.iu0].reshape(n + 1, NX)       # views into q
        self._q_inputs = self.q[self.iu0:self.ieb0].reshape(n, NU)

    def _build_constraints(self) -> None:
        n, nw = self.n, self.n_wheels
        t = _EntryTable()
        row = 0
        lo, hi = [], []

        def bounds(count: int, lo_val: float = 0.0, hi_val: float = 0.0) -> None:
            lo.append(np.full(count, lo_val))
            hi.append(np.full(count, hi_val))

        # initial state
        self.r_init = slice(row, row + NX)
        t.add(np.arange(NX) + row, [self.ix(0, i) for i in range(NX)], 1.0)
        bounds(NX)
        row += NX
        # dynamics: x_{k+1} - Ad x_k - Bd u_k = c_k
        self.r_dyn = slice(row, row + NX * n)
        a_slices, b_slices = [], []
        for k in range(n):
            r0 = row + NX * k
            t.add(r0 + np.arange(NX), [self.ix(k + 1, i) for i in range(NX)], 1.0)
            rr, cc = np.meshgrid(r0 + np.arange(NX), [self.ix(k, i) for i in range(NX)], indexing="ij")
            a_slices.append(t.add(rr, cc, -1.0))
            rr, cc = np.meshgrid(r0 + np.arange(NX), [self.iu(k, j) for j in range(NU)], indexing="ij")
            b_slices.append(t.add(rr, cc, -1.0))
        bounds(NX * n)
        row += NX * n
        # beta band (soft): beta_k - beta_R,k' +- eps
        self.r_beta = slice(row, row + 2 * n)
        for k in range(1, n + 1):
            kp = min(k, n - 1)
            for sign in (1.0, -1.0):
                t.add([row] * 3, [self.ix(k, BETA), self.iu(kp, 1), self.ieb0 + k - 1], [1.0, -1.0, sign])
                row += 1
        bounds(2 * n)
        # yaw rate (soft)
        self.r_yaw = slice(row, row + 2 * n)
        for k in range(1, n + 1):
            for sign in (1.0, -1.0):
                t.add([row] * 2, [self.ix(k, R), self.ier0 + k - 1], [1.0, sign])
                row += 1
        bounds(2 * n)
        # terminal set (soft): d_N +- eps_f, e_N +- eps_f
        self.r_term = slice(row, row + 4)
        for state in (D, E_PSI):
            for sign in (1.0, -1.0):
                t.add([row] * 2, [self.ix(n, state), self.ief], [1.0, sign])
                row += 1
        bounds(4)
        # slacks >= 0
        n_slack = self.nz - self.ieb0
        t.add(row + np.arange(n_slack), self.ieb0 + np.arange(n_slack), 1.0)
        bounds(n_slack, 0.0, INF)
        row += n_slack
        # input boxes
        self.r_ubox = slice(row, row + NU * n)
        t.add(row + np.arange(NU * n), self.iu0 + np.arange(NU * n), 1.0)
        bounds(NU * n)
        row += NU * n
        # LoSM half-planes: theta - b beta <= a ; theta + b beta >= -a
        self.r_losm = slice(row, row + 2 * n)
        losm_slices = []
        for k in range(n):
            for sign in (-1.0, 1.0):
                t.add([row], [self.iu(k, 0)], 1.0)
                losm_slices.append(t.add([row], [self.iu(k, 1)], sign))
                row += 1
        bounds(2 * n)
        # steering rate: C (u_k - u_{k-1})
        self.r_rate = slice(row, row + nw * n)
        rate_now, rate_prev = [], []
        for k in range(n):
            rr = np.repeat(row + np.arange(nw), NU)
            cols = np.tile([self.iu(k, 0), self.iu(k, 1)], nw)
            rate_now.append(t.add(rr, cols, 1.0))
            if k > 0:
                cols = np.tile([self.iu(k - 1, 0), self.iu(k - 1, 1)], nw)
                rate_prev.append(t.add(rr, cols, -1.0))
            row += nw
        bounds(nw * n)
        self.n_rows = row
        self.a_mat, position = t.to_csc((row, self.nz))
        self._values = self.a_mat.data.copy()   # A values in CSC order, as OSQP takes them
        self.l, self.u = np.concatenate(lo), np.concatenate(hi)
        self._a_idx = np.concatenate([position[s] for s in a_slices])
        self._b_idx = np.concatenate([position[s] for s in b_slices])
        self._losm_idx = np.array([position[s.start] for s in losm_slices])
        self._losm_sign = np.tile([-1.0, 1.0], n)
        self._rate_now_idx = np.concatenate([position[s] for s in rate_now])
        self._rate_prev_idx = np.concatenate([position[s] for s in rate_prev])
        self._views = v = self._index_views()
        # the one-sided rows keep their infinite side for good
        self.u[v["band_lo"]] = self.u[v["yaw_lo"]] = self.u[v["losm_lo"]] = INF
        self.l[v["band_hi"]] = self.l[v["yaw_hi"]] = self.l[v["losm_hi"]] = -INF
        self._build_gather_maps()

    def _build_gather_maps(self) -> None:
        """Index maps of update_matrix and update_vectors: the A values are one gather from [Ad, Bd,
        C_delta, b] times a sign, and l, u are each one gather from [x_init, c, u_lo, u_hi, the
        first steering-rate bounds, the bound scalars and the constants 0, +-INF], so a step writes
        three arrays with a few numpy calls instead of a few dozen slice writes (the cost of those
        calls, not of the copying, is what a step pays once other work has swept the caches)."""
        n, nw, v = self.n, self.n_wheels, self._views
        # A values: source [Ad (NX*NX), Bd (NX*NU), C_delta (nw*NU), losm_b]
        a_src = np.arange(NX * NX)
        b_src = NX * NX + np.arange(NX * NU)
        c_src = NX * NX + NX * NU + np.arange(nw * NU)
        losm_src = NX * NX + NX * NU + nw * NU
        self._a_src = np.empty(losm_src + 1)
        self._a_pos = np.concatenate([v["a"].ravel(), v["b"].ravel(), self._losm_idx,
                                      v["rate_now"].ravel(), v["rate_prev"].ravel()])
        self._a_gather = np.concatenate([np.tile(a_src, n), np.tile(b_src, n), np.full(2 * n, losm_src),
                                         np.tile(c_src, n), np.tile(c_src, n - 1)])
        self._a_sign = np.concatenate([np.full(NX * NX * n, -1.0), np.full(NX * NU * n, -1.0), self._losm_sign,
                                       np.ones(nw * NU * n), np.full(nw * NU * (n - 1), -1.0)])
        # bounds: source [x_init (NX), c (n*NX), u_lo (NU), u_hi (NU), first rate lo (nw), hi (nw), scalars]
        offsets = np.cumsum([0, NX, n * NX, NU, NU, nw, nw])
        o_x, o_c, o_ulo, o_uhi, o_rlo, o_rhi, o_k = (int(o) for o in offsets)
        self._bound_scalars = np.zeros(len(_BOUND_SCALARS))
        self._bound_scalars[[_K["inf"], _K["-inf"]]] = INF, -INF
        self._b_src = np.empty(o_k + len(_BOUND_SCALARS))
        self._b_parts = (slice(o_x, o_c), slice(o_c, o_ulo), slice(o_ulo, o_uhi), slice(o_uhi, o_rlo),
                         slice(o_rlo, o_rhi), slice(o_rhi, o_k), slice(o_k, None))
        constant = {0.0: o_k + _K["zero"], INF: o_k + _K["inf"], -INF: o_k + _K["-inf"]}
        maps = []
        for fixed in (self.l, self.u):   # every entry not written per step holds 0 or +-INF
            maps.append(np.array([constant[float(value)] for value in fixed], dtype=np.int64))
        lo_map, hi_map = maps
        lo_map[self.r_init] = hi_map[self.r_init] = o_x + np.arange(NX)
        lo_map[self.r_dyn] = hi_map[self.r_dyn] = o_c + np.arange(n * NX)
        lo_map[v["band_lo"]], hi_map[v["band_hi"]] = o_k + _K["-beta_band"], o_k + _K["beta_band"]
        lo_map[v["yaw_lo"]], hi_map[v["yaw_hi"]] = o_k + _K["-r_max"], o_k + _K["r_max"]
        term = self.r_term.start   # rows d+, d-, e+, e- (d_N + eps >= -d_f, d_N - eps <= d_f, ...)
        lo_map[term:term + 4] = [o_k + _K["-d_f"], o_k + _K["-inf"], o_k + _K["e_lo"], o_k + _K["-inf"]]
        hi_map[term:term + 4] = [o_k + _K["inf"], o_k + _K["d_f"], o_k + _K["inf"], o_k + _K["e_hi"]]
        lo_map[self.r_ubox] = np.tile(o_ulo + np.arange(NU), n)
        hi_map[self.r_ubox] = np.tile(o_uhi + np.arange(NU), n)
        lo_map[v["losm_lo"]], hi_map[v["losm_hi"]] = o_k + _K["-losm_a"], o_k + _K["losm_a"]
        lo_map[v["losm_first_lo"]], hi_map[v["losm_first_hi"]] = o_k + _K["-losm_a_first"], o_k + _K["losm_a_first"]
        lo_map[self.r_rate], hi_map[self.r_rate] = o_k + _K["-rate"], o_k + _K["rate"]
        lo_map[v["rate_first"]] = o_rlo + np.arange(nw)
        hi_map[v["rate_first"]] = o_rhi + np.arange(nw)
        self._lo_map, self._hi_map = lo_map, hi_map

    def _index_views(self) -> dict:
        """(stage, entry)-shaped index arrays into the A values; slices (strided over the row
        pairs of the two-sided constraints) into l and u."""
        n, nw = self.n, self.n_wheels
        beta, yaw, losm = self.r_beta.start, self.r_yaw.start, self.r_losm.start
        return {
            "a": self._a_idx.reshape(n, NX * NX), "b": self._b_idx.reshape(n, NX * NU),
            "rate_now": self._rate_now_idx.reshape(n, nw * NU),
            "rate_prev": self._rate_prev_idx.reshape(n - 1, nw * NU),
            "band_lo": slice(beta, self.r_beta.stop, 2), "band_hi": slice(beta + 1, self.r_beta.stop, 2),
            "yaw_lo": slice(yaw, self.r_yaw.stop, 2), "yaw_hi": slice(yaw + 1, self.r_yaw.stop, 2),
            "losm_lo": slice(losm + 1, self.r_losm.stop, 2), "losm_hi": slice(losm, self.r_losm.stop, 2),
            "losm_first_lo": losm + 1, "losm_first_hi": losm,
            "rate_first": slice(self.r_rate.start, self.r_rate.start + nw),
        }

    # ---- per-step update -----------------------------------------------------------------------
    def update(self, *, x_init: np.ndarray, ad: np.ndarray, bd: np.ndarray, c: np.ndarray, x_ref: np.ndarray,
               u_ref: np.ndarray, u_lo: np.ndarray, u_hi: np.ndarray, beta_band: float, r_max: float,
               terminal_halfwidth: tuple[float, float], losm_a: float, losm_a_first: float, losm_b: float,
               c_delta: np.ndarray, u_prev: np.ndarray, rate_bound: float, rate_bound_first: float) -> None:
        """Write all of this step's numbers: update_matrix, then update_vectors (arguments there)."""
        self.update_matrix(ad=ad, bd=bd, c_delta=c_delta, losm_b=losm_b)
        self.update_vectors(x_init=x_init, c=c, x_ref=x_ref, u_ref=u_ref, u_lo=u_lo, u_hi=u_hi, beta_band=beta_band,
                            r_max=r_max, terminal_halfwidth=terminal_halfwidth, losm_a=losm_a,
                            losm_a_first=losm_a_first, c_delta=c_delta, u_prev=u_prev, rate_bound=rate_bound,
                            rate_bound_first=rate_bound_first)

    def update_matrix(self, *, ad: np.ndarray, bd: np.ndarray, c_delta: np.ndarray, losm_b: float) -> None:
        """Write the constraint matrix of a linearisation: ad (NX,NX), bd (NX,NU) shared by all
        stages; c_delta (n_wheels, NU) of the steering-rate rows; losm_b, the LoSM slope (rad/rad,
        beta rows sign-mirrored). One gather from [Ad, Bd, C_delta, b] through _build_gather_maps."""
        src = self._a_src
        np.concatenate((ad.ravel(), bd.ravel(), c_delta.ravel(), (losm_b,)), out=src)
        vals = self._values
        vals[self._a_pos] = src[self._a_gather] * self._a_sign
        self.backend.update_matrix(vals)

    def update_vectors(self, *, x_init: np.ndarray, c: np.ndarray, x_ref: np.ndarray, u_ref: np.ndarray,
                       u_lo: np.ndarray, u_hi: np.ndarray, beta_band: float, r_max: float,
                       terminal_halfwidth: tuple[float, float], losm_a: float, losm_a_first: float,
                       c_delta: np.ndarray, u_prev: np.ndarray, rate_bound: float, rate_bound_first: float) -> None:
        """Write q, l and u. x_init (NX,); c (n, NX); x_ref (n+1, NX); u_ref (n, NU); u_lo/u_hi (NU,);
        beta_band, r_max scalars (tightened); terminal_halfwidth (d_f, e_f); LoSM |theta| <= losm_a
        + losm_b beta, losm_a_first: the (untightened) bound of stage 0, which must keep u_prev
        feasible; c_delta (n_wheels, NU) as written by update_matrix; u_prev (NU,); rate_bound: max
        |delta change| between stages (rad); rate_bound_first: max |delta change| from u_prev to u_0
        (rad, one control period). One gather each from the sources of _build_gather_maps."""
        np.multiply(self._q_state_scale, x_ref, out=self._q_states)
        np.multiply(self._q_input_scale, u_ref, out=self._q_inputs)
        d_f, e_f = terminal_halfwidth
        e_ref_n = float(x_ref[-1, E_PSI])
        k = self._bound_scalars   # in _BOUND_SCALARS order (the constants zero, +-inf stay)
        k[_K["-beta_band"]:] = (-beta_band, beta_band, -r_max, r_max, -d_f, d_f, e_ref_n - e_f, e_ref_n + e_f,
                                -losm_a, losm_a, -losm_a_first, losm_a_first, -rate_bound, rate_bound)
        prev_rate = c_delta @ u_prev
        b_src, (p_x, p_c, p_ulo, p_uhi, p_rlo, p_rhi, p_k) = self._b_src, self._b_parts
        b_src[p_x], b_src[p_c], b_src[p_ulo], b_src[p_uhi] = x_init, c.ravel(), u_lo, u_hi
        np.subtract(prev_rate, rate_bound_first, out=b_src[p_rlo])
        np.add(prev_rate, rate_bound_first, out=b_src[p_rhi])
        b_src[p_k] = k
        b_src.take(self._lo_map, out=self.l, mode="clip")   # clip: unbuffered (valid maps)
        b_src.take(self._hi_map, out=self.u, mode="clip")
        self.backend.update_vectors(self.q, self.l, self.u)

    def solve(self) -> QpSolution:
        t0 = time.perf_counter()
        info, primal = self.backend.solve()
        elapsed = time.perf_counter() - t0
        status = info.status
        finite = primal is not None and bool(np.isfinite(primal).all())
        capped = status in ("maximum iterations reached", "run time limit reached")
        near = capped and max(info.prim_res, info.dual_res) < self.accept_residual
        ok = finite and (status in ("solved", "solved inaccurate") or near)
        if near:
            status = "solved inaccurate"
        z = primal if ok else np.full(self.nz, np.nan)
        x = z[:self.iu0].reshape(self.n + 1, NX)
        u = z[self.iu0:self.ieb0].reshape(self.n, NU)
        slack = float(z[self.ieb0:].max()) if ok else float("nan")
        return QpSolution(status, ok, int(info.iter), elapsed, x, u, slack)
