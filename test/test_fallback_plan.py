"""Fallback counter (issue 11 item 3): degraded steps interleaved with inaccurate or isolated good
solves still reach the safe stop after max_fallback_steps; a run of accurate solves clears the
count before that, and nothing clears it after: the safe stop latches until reset."""
import dataclasses

import numpy as np

from awoisv_ros.control import MeasuredState, MpcConfig, Reference, SolveStatus, make_controller
from awoisv_ros.control.ltvmpc import FallbackPlan
from awoisv_ros.vehicle import VehicleParams

U, X = np.zeros((20, 2)), np.zeros((21, 5))


def test_alternating_failures_and_inaccurate_solves_exhaust_the_plan():
    plan = FallbackPlan(3)
    plan.store(U, X)
    outcomes = []
    for _ in range(4):                       # failure, inaccurate, failure, inaccurate, ...
        outcomes.append(plan.next(0.02, 0.25) is not None)
        plan.store(U, X, accurate=False)
    assert outcomes == [True, True, True, False] and plan.exhausted


def test_isolated_accurate_solves_do_not_clear_the_count_but_a_run_does_before_the_limit():
    plan = FallbackPlan(3)
    plan.store(U, X)
    for _ in range(2):
        assert plan.next(0.02, 0.25) is not None
        plan.store(U, X, accurate=True)      # one good solve between failures
    for _ in range(3):
        plan.store(U, X, accurate=True)      # a run of accurate solves: the count starts again
    assert plan.steps == 0
    for _ in range(3):
        assert plan.next(0.02, 0.25) is not None
        plan.store(U, X, accurate=True)
    assert plan.exhausted and plan.next(0.02, 0.25) is None


def test_the_exhausted_plan_stays_exhausted_whatever_solves_follow():
    plan = FallbackPlan(3)
    plan.store(U, X)
    for _ in range(3):
        plan.next(0.02, 0.25)
    for _ in range(50):
        plan.store(U, X, accurate=True)
    assert plan.exhausted and plan.next(0.02, 0.25) is None
    plan.clear()
    plan.store(U, X)
    assert not plan.exhausted


def test_ltvmpc_with_alternating_fallback_and_inaccurate_solves_reaches_the_safe_stop():
    """The real controller, its OSQP outcome forced to alternate failed / inaccurate: the fault
    campaign's pattern, which never reached max_fallback_steps before."""
    ctrl = make_controller("ltvmpc", VehicleParams.default(), MpcConfig(max_fallback_steps=3))
    ref = Reference(np.full(21, 1 / 30), np.full(21, 0.3))
    assert ctrl.step(MeasuredState(0.0, 0.3, 0.0, 0.0, 0.0, 5.0), ref).status is SolveStatus.SOLVED
    solve = ctrl.qp.solve
    calls = []

    def degraded():
        sol = solve()
        calls.append(1)
        if len(calls) % 2:
            return dataclasses.replace(sol, ok=False, status="maximum iterations reached")
        return dataclasses.replace(sol, status="solved inaccurate")

    ctrl.qp.solve = degraded
    statuses = [ctrl.step(MeasuredState(0.1 * k, 0.3, 0.02, 0.01, 0.01, 5.0), ref).status for k in range(10)]
    shifted, inaccurate = SolveStatus.SHIFTED_PREVIOUS, SolveStatus.SOLVED_INACCURATE
    assert statuses[:5] == [shifted, inaccurate, shifted, inaccurate, shifted]   # 3 replayed steps
    assert statuses[5:] == [SolveStatus.SAFE_STOP] * 5      # latched: inaccurate solves do not re-arm
    ctrl.qp.solve = solve
    after = [ctrl.step(MeasuredState(1.0, 0.3, 0.02, 0.01, 0.01, 5.0), ref) for _ in range(10)]
    assert all(c.status is SolveStatus.SAFE_STOP and "latched" in c.reason for c in after)   # good solves: still
    ctrl.reset()
    assert ctrl.step(MeasuredState(1.0, 0.3, 0.02, 0.01, 0.01, 5.0), ref).status is SolveStatus.SOLVED
