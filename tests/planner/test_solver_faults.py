"""Solver faults simulated by monkeypatching (issue 12): Clarabel stopping early, cvxpy's
``SolverError``, a degenerate grasp matrix, HiGHS failing. The evaluation reports each
status; candidates without a verdict are decided by the exact 2D HiGHS test or dropped;
no planner ever returns a grasp that was not verified."""

from __future__ import annotations

import cvxpy as cp
import numpy as np
import pytest

from experiments.bench_robustness import check_grasp
from experiments.scenarios import canonical_tasks
from planner import Stage, plan
from planner.convex.forceclosure import INACCURATE, SOLVER_ERROR, socp


@pytest.fixture(scope="module")
def task():
    return canonical_tasks()["sponge-heart"]


@pytest.fixture(scope="module")
def reference(task):
    """The convex plan with the solver path and no fault."""
    return plan(task, method="convex", evaluation="solver")


def stop_early(monkeypatch):
    real = socp.solve_clarabel

    def one_iteration(problem, solver_options=None, **kw):
        return real(problem, {**(solver_options or {}), "max_iter": 1}, **kw)

    monkeypatch.setattr(socp, "solve_clarabel", one_iteration)


def raise_solver_error(monkeypatch):
    def fail(self, *args, **kwargs):
        raise cp.error.SolverError("simulated Clarabel failure")

    monkeypatch.setattr(cp.Problem, "solve", fail)


@pytest.mark.parametrize(
    "fault, status", [(stop_early, INACCURATE), (raise_solver_error, SOLVER_ERROR)]
)
def test_solver_fault_is_reported_and_decided_by_the_exact_test(
    monkeypatch, task, reference, fault, status
):
    fault(monkeypatch)
    result = plan(task, method="convex", evaluation="solver")
    ev = result.details.evaluation
    assert np.all(ev.free_status == status) and np.all(ev.hand_status == status)
    assert ev.exact_fallback.all()
    assert result.grasps and all(check_grasp(g, task) == [] for g in result.grasps)
    # the exact 2D test decides as the solver would have: the same holdable set and best
    ref = reference.details.evaluation
    np.testing.assert_array_equal(ev.hand_feasible, ref.hand_feasible)
    np.testing.assert_allclose(result.best.contacts, reference.best.contacts, atol=1e-9)
    assert result.funnel[Stage.FORCE_CLOSURE_HAND] == reference.funnel[Stage.FORCE_CLOSURE_HAND]


def test_solver_fault_and_highs_failure_drop_every_candidate(monkeypatch, task):
    raise_solver_error(monkeypatch)

    class Failed:
        status, x, message = 4, None, "simulated HiGHS failure"

    monkeypatch.setattr("planner.convex.forceclosure.lp.linprog", lambda *a, **k: Failed())
    result = plan(task, method="convex", evaluation="solver")
    assert result.best is None and result.failed_stage is Stage.FORCE_CLOSURE_HAND
    assert result.funnel[Stage.FORCE_CLOSURE_FREE] == 0
    assert np.all(result.details.evaluation.free_status == SOLVER_ERROR)


@pytest.mark.parametrize("method", ["convex", "exhaustive"])
def test_degenerate_grasp_matrix_is_never_force_closure(monkeypatch, task, method):
    def rank_two(points, normals, mu):
        return np.full(np.asarray(points).shape[0], 2, dtype=np.int64)

    monkeypatch.setattr("planner.convex.forceclosure.batch.grasp_matrix_rank", rank_two)
    options = {"theta_step_deg": 4.0, "phi_step_deg": 4.0} if method == "exhaustive" else {}
    result = plan(task, method=method, **options)
    assert result.best is None and result.failed_stage is Stage.FORCE_CLOSURE_HAND
    assert result.funnel[Stage.FORCE_CLOSURE_HAND] == 0
