"""The OSQP problem: fixed sparsity, in-place updates, one setup, constraints honoured."""
import numpy as np
import pytest
from ideal_loop import run_ideal_loop

from awoisv_ros.control import MeasuredState, MpcConfig, Reference
from awoisv_ros.control.ltvmpc import LtvMpc
from awoisv_ros.control.qp import MpcQp


def _reference(n, kappa=1 / 40, e_ref=0.2):
    return Reference(np.full(n + 1, kappa), np.full(n + 1, e_ref))


def test_pattern_is_fixed_and_setup_runs_once(vehicle, monkeypatch):
    calls = {"setup": 0}
    original = MpcQp.__init__

    def counting_init(self, *a, **k):
        calls["setup"] += 1
        original(self, *a, **k)

    monkeypatch.setattr(MpcQp, "__init__", counting_init)
    ctrl = LtvMpc(vehicle)
    indptr, indices = ctrl.qp.a_mat.indptr.copy(), ctrl.qp.a_mat.indices.copy()
    nnz = ctrl.qp.a_mat.nnz
    for k in range(15):
        ctrl.step(MeasuredState(k * 0.1, 0.3 - 0.02 * k, 0.05, 0.1, 0.02, 5.0), _reference(ctrl.n))
    assert calls["setup"] == 1
    assert ctrl.qp.a_mat.nnz == nnz
    np.testing.assert_array_equal(ctrl.qp.a_mat.indptr, indptr)
    np.testing.assert_array_equal(ctrl.qp.a_mat.indices, indices)


def test_solution_respects_hard_constraints_and_dynamics(vehicle, frenet_model):
    cfg = MpcConfig()
    ctrl = LtvMpc(vehicle, cfg)
    states, cmds = run_ideal_loop(ctrl, frenet_model, 40, 6.0, lambda s: np.full_like(s, 1 / 40),
                                  lambda s: np.full_like(s, 0.4), [0.0, 0.5, 0.0, 0.0, 0.0])
    assert all(c.solved for c in cmds)
    meas = MeasuredState(*states[-2], 6.0)
    cmd = cmds[-1]
    x, u = cmd.predicted_states, ctrl.plan.u
    assert np.all(np.abs(u) <= cfg.input_limit + 1e-3)
    # LoSM: |C0| = |cot(theta) cos(beta)| >= M/2 (+ margin, up to the tangent linearisation error)
    c0 = np.abs(np.cos(u[:, 1]) / np.tan(np.where(u[:, 0] == 0, 1e-9, u[:, 0])))
    assert np.all(c0 >= vehicle.half_track)
    # steering-rate rows: linearised wheel-angle change per stage within omega_max T_mpc (+ tol)
    jac = np.asarray(ctrl.qp._values[ctrl.qp._rate_now_idx[:vehicle.n_wheels * 2]]).reshape(-1, 2)
    rate = np.abs(np.diff(u, axis=0) @ jac.T)
    assert np.all(rate <= cfg.steer_rate_max * cfg.mpc_period + 2e-3)
    # the plan starts at the measured state (s is relative inside the QP)
    np.testing.assert_allclose(x[0], meas.as_array(), atol=2e-3)


def test_infeasible_reference_gives_bounded_commands_and_reports_the_violation(vehicle):
    """Curvature 1/12 1/m at 8 m/s needs r = 0.67 rad/s > r_max = 0.3: soft constraints keep the
    problem solvable; every output is bounded and says what happened."""
    ctrl = LtvMpc(vehicle)
    ref = Reference(np.full(ctrl.n + 1, 1 / 12.0), np.zeros(ctrl.n + 1))
    cmds = [ctrl.step(MeasuredState(0.0, 0.0, 0.0, 0.0, 0.3, 8.0), ref) for _ in range(6)]
    assert all(np.all(np.isfinite(c.wheel_angles)) and np.all(np.abs(c.wheel_angles) <= np.pi / 2)
               for c in cmds)
    assert all(c.reason for c in cmds if not c.solved)
    solved = [c for c in cmds if c.solved]
    assert solved and max(c.slack_max for c in solved) > 0.1  # rad/s above r_max, reported


@pytest.mark.parametrize("speed", [0.0, 0.3, 2.0])
def test_low_speed_and_standstill_solve(vehicle, speed):
    ctrl = LtvMpc(vehicle)
    cmd = ctrl.step(MeasuredState(0.0, 0.1, 0.05, 0.0, 0.0, speed), _reference(ctrl.n))
    assert cmd.solved and np.all(np.isfinite(cmd.wheel_angles))


def test_direct_solver_calls_pass_the_problem_the_public_interface_would(vehicle):
    """update()/solve() call OSQP's extension solver directly: a fresh OSQP set up through the
    public interface with the same data must find the same solution. Both solve to 1e-9, so the
    comparison sees the problem data, not the default tolerance (1e-3) at which the two iterates
    may differ by more than that."""
    import osqp
    import scipy.sparse as sp

    ctrl = LtvMpc(vehicle, MpcConfig(osqp_eps_abs=1e-9, osqp_eps_rel=1e-9, osqp_max_iter=200000))
    for k in range(5):
        cmd = ctrl.step(MeasuredState(k * 0.1, 0.3 - 0.02 * k, 0.05, 0.1, 0.02, 5.0), _reference(ctrl.n))
    assert cmd.solved
    qp = ctrl.qp
    a_now = sp.csc_matrix((qp._values.copy(), qp.a_mat.indices, qp.a_mat.indptr), shape=qp.a_mat.shape)
    fresh = osqp.OSQP()
    fresh.setup(qp.p_mat, qp.q.copy(), a_now, qp.l.copy(), qp.u.copy(), verbose=False, eps_abs=1e-9,
                eps_rel=1e-9, max_iter=200000, polishing=True)
    reference = fresh.solve(raise_error=False)
    assert reference.info.status == "solved"
    ours = qp.solve()
    assert ours.ok
    z = np.concatenate([ours.x.ravel(), ours.u.ravel()])
    np.testing.assert_allclose(z, reference.x[:z.size], atol=1e-6)


def test_a_solution_is_not_changed_by_the_next_solve(vehicle):
    """The plan keeps sol.u and sol.x for a shifted fallback: the extension solver must hand out
    copies, not views of its workspace."""
    ctrl = LtvMpc(vehicle)
    ctrl.step(MeasuredState(0.0, 0.3, 0.05, 0.1, 0.02, 5.0), _reference(ctrl.n))
    first = ctrl.qp.solve()
    kept_u, kept_x = first.u.copy(), first.x.copy()
    ctrl.step(MeasuredState(0.1, -0.4, -0.1, 0.0, 0.0, 6.0), _reference(ctrl.n, kappa=-1 / 30, e_ref=-0.3))
    second = ctrl.qp.solve()
    assert not np.array_equal(second.u, kept_u)
    np.testing.assert_array_equal(first.u, kept_u)
    np.testing.assert_array_equal(first.x, kept_x)


def test_public_api_and_direct_backends_give_identical_solutions(vehicle):
    """The reference backend (OSQP's public API) and the fast path (its extension solver) on the
    same sequence of steps: the same commands, bit for bit."""
    ctrls = {b: LtvMpc(vehicle, MpcConfig.from_yaml(qp_backend=b)) for b in ("osqp", "osqp-direct")}
    assert {c.qp.backend.name for c in ctrls.values()} == {"osqp", "osqp-direct"}
    for k in range(30):
        meas = MeasuredState(k * 0.1, 0.3 - 0.02 * k, 0.05 - 0.003 * k, 0.1, 0.02, 5.0)
        a, b = (c.step(meas, _reference(c.n, kappa=1 / (40 + k))) for c in ctrls.values())
        assert (a.theta_R, a.beta_R, a.status, a.iterations) == (b.theta_R, b.beta_R, b.status, b.iterations)


def test_unknown_qp_backend_is_refused():
    from awoisv_ros.config_check import ConfigError
    with pytest.raises(ConfigError, match="qp_backend"):
        MpcConfig(qp_backend="gurobi")


def _reference_update(qp, *, x_init, ad, bd, c, x_ref, u_ref, u_lo, u_hi, beta_band, r_max, terminal_halfwidth,
                      losm_a, losm_a_first, losm_b, c_delta, u_prev, rate_bound, rate_bound_first):
    """MpcQp.update written row group by row group (the implementation the gather maps replaced):
    (A values, q, l, u) as new arrays, from the problem's index views."""
    from awoisv_ros.control.qp import INF
    vals, v, n = qp._values.copy(), qp._views, qp.n
    vals[v["a"]] = -ad.ravel()
    vals[v["b"]] = -bd.ravel()
    vals[qp._losm_idx] = qp._losm_sign * losm_b
    vals[v["rate_now"]] = c_delta.ravel()
    vals[v["rate_prev"]] = -c_delta.ravel()
    q = qp.q.copy()
    q[:qp.iu0] = (qp._q_state_scale * x_ref).ravel()
    q[qp.iu0:qp.ieb0] = (qp._q_input_scale * u_ref).ravel()
    lo, hi = qp.l.copy(), qp.u.copy()
    lo[qp.r_init] = hi[qp.r_init] = x_init
    lo[qp.r_dyn] = hi[qp.r_dyn] = c.ravel()
    lo[v["band_lo"]], hi[v["band_hi"]] = -beta_band, beta_band
    lo[v["yaw_lo"]], hi[v["yaw_hi"]] = -r_max, r_max
    d_f, e_f = terminal_halfwidth
    e_ref_n = x_ref[-1, 2]
    lo[qp.r_term] = [-d_f, -INF, e_ref_n - e_f, -INF]
    hi[qp.r_term] = [INF, d_f, INF, e_ref_n + e_f]
    lo[qp.r_ubox].reshape(n, 2)[:], hi[qp.r_ubox].reshape(n, 2)[:] = u_lo, u_hi
    lo[v["losm_lo"]], hi[v["losm_hi"]] = -losm_a, losm_a
    lo[v["losm_first_lo"]], hi[v["losm_first_hi"]] = -losm_a_first, losm_a_first
    lo[qp.r_rate], hi[qp.r_rate] = -rate_bound, rate_bound
    prev_rate = c_delta @ u_prev
    lo[v["rate_first"]] = prev_rate - rate_bound_first
    hi[v["rate_first"]] = prev_rate + rate_bound_first
    return vals, q, lo, hi


def test_gathered_update_writes_what_the_row_by_row_writes_would(vehicle):
    """update() fills A values, l and u by gathers through index maps (q by two products): on
    random numbers it must give the row-group-by-row-group writes bit for bit (every entry: the
    ones it does not write per step keep their 0 / +-INF)."""
    ctrl = LtvMpc(vehicle)
    qp, n, nw = ctrl.qp, ctrl.n, vehicle.n_wheels
    rng = np.random.default_rng(7)
    for _ in range(5):
        numbers = dict(x_init=rng.standard_normal(5), ad=rng.standard_normal((5, 5)), bd=rng.standard_normal((5, 2)),
                       c=rng.standard_normal((n, 5)), x_ref=rng.standard_normal((n + 1, 5)),
                       u_ref=rng.standard_normal((n, 2)), u_lo=-rng.uniform(0, 1, 2), u_hi=rng.uniform(0, 1, 2),
                       beta_band=rng.uniform(), r_max=rng.uniform(), terminal_halfwidth=tuple(rng.uniform(0, 1, 2)),
                       losm_a=rng.uniform(), losm_a_first=rng.uniform(), losm_b=rng.standard_normal(),
                       c_delta=rng.standard_normal((nw, 2)), u_prev=rng.standard_normal(2),
                       rate_bound=rng.uniform(), rate_bound_first=rng.uniform())
        expected = _reference_update(qp, **numbers)
        qp.update(**numbers)
        for got, want in zip((qp._values, qp.q, qp.l, qp.u), expected):
            np.testing.assert_array_equal(got, want)
