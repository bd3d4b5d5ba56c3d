"""The two QP adapters of walkctl/control/qp.py: OSQP and DAQP take the same data (OSQP's form,
P's upper triangle as CSC, updates in CSC order) and give the same answers."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from walkctl.control.footsteps import FootstepMPC
from walkctl.control.qp import SOLVED, DAQPProblem, OSQPProblem, QPSettings, QPStatus, QPWorkspace, make_problem

TIGHT = QPSettings(eps_abs=1e-10, eps_rel=1e-10, max_iter=20000, polish=True)


def _qp(seed: int, n: int = 8, m: int = 10):
    """A strictly convex QP with equality rows, two-sided, one-sided and free rows."""
    rng = np.random.default_rng(seed)
    M = rng.normal(size=(n, n))
    P = M @ M.T + 0.1 * np.eye(n)
    q = rng.normal(size=n)
    A = rng.normal(size=(m, n))
    A[rng.random((m, n)) < 0.3] = 0.0
    r = A @ rng.normal(size=n)  # feasible at that point
    lower, upper = r - 0.3, r + 0.3
    lower[:2] = upper[:2] = r[:2]  # equalities
    lower[2] = -np.inf  # one-sided
    upper[3] = 1e40  # beyond OSQP's infinity
    lower[4], upper[4] = -np.inf, np.inf  # free
    return sp.csc_matrix(np.triu(P)), q, sp.csc_matrix(A), lower, upper


@pytest.mark.parametrize("seed", range(4))
def test_daqp_and_osqp_agree_on_the_same_qp_and_its_updates(seed: int) -> None:
    P, q, A, lower, upper = _qp(seed)
    osqp_problem = OSQPProblem(P, q, A, lower, upper, TIGHT)
    daqp_problem = DAQPProblem(P, q, A, lower, upper)
    rng = np.random.default_rng(100 + seed)
    for tick in range(4):
        a, b = osqp_problem.solve(), daqp_problem.solve()
        assert a.status is QPStatus.SOLVED and b.status is QPStatus.SOLVED, (a.status_text, b.status_text)
        np.testing.assert_allclose(b.x, a.x, atol=1e-6)
        dense_A = A.toarray()
        assert np.all(dense_A @ b.x >= np.maximum(lower, -1e30) - 1e-8)
        assert np.all(dense_A @ b.x <= np.minimum(upper, 1e30) + 1e-8)
        # new values at the same pattern, as the controllers send them every tick
        Px = P.data * (1.0 + 0.1 * rng.random(P.nnz))
        Px[P.indices == np.repeat(np.arange(P.shape[0]), np.diff(P.indptr))] += 0.5  # keep it convex
        Ax = A.data + 0.05 * rng.normal(size=A.nnz)
        q = rng.normal(size=len(q))
        r = sp.csc_matrix((Ax, A.indices, A.indptr), A.shape) @ b.x  # still feasible there
        lower, upper = np.where(np.isfinite(lower), r - 0.2, lower), np.where(upper < 1e30, r + 0.2, upper)
        lower[:2] = upper[:2] = r[:2]
        if tick == 1:  # an equality row becomes an inequality and back: the senses change
            lower[0] -= 0.2
        for problem in (osqp_problem, daqp_problem):
            problem.update(q=q, l=lower, u=upper, Px=Px, Ax=Ax)
        P, A = sp.csc_matrix((Px, P.indices, P.indptr), P.shape), sp.csc_matrix((Ax, A.indices, A.indptr), A.shape)


@pytest.mark.parametrize("solver", ["daqp", "osqp"])
def test_a_scaled_problem_has_the_same_optimum_through_updates(solver: str) -> None:
    """ScaledProblem (x = d * x'): the same answers, in the original variables, as the problem
    solved as it is, set up and after updates of every array; a warm start is mapped too."""
    P, q, A, lower, upper = _qp(5)
    d = np.logspace(-2, 3, P.shape[0])
    plain = make_problem(solver, P, q, A, lower, upper, TIGHT)
    scaled = make_problem(solver, P, q, A, lower, upper, TIGHT, column_scale=d)
    rng = np.random.default_rng(6)
    for _ in range(3):
        a, b = plain.solve(), scaled.solve()
        assert a.status is QPStatus.SOLVED and b.status is QPStatus.SOLVED
        np.testing.assert_allclose(b.x, a.x, rtol=1e-6, atol=1e-6)
        Px = P.data * (1.0 + 0.1 * rng.random(P.nnz))
        Px[P.indices == np.repeat(np.arange(P.shape[0]), np.diff(P.indptr))] += 0.5
        Ax = A.data + 0.05 * rng.normal(size=A.nnz)
        q = rng.normal(size=len(q))
        for problem in (plain, scaled):
            problem.update(q=q, Px=Px, Ax=Ax)
        P = sp.csc_matrix((Px, P.indices, P.indptr), P.shape)
    scaled.warm_start(a.x)
    assert scaled.solve().status is QPStatus.SOLVED
    with pytest.raises(ValueError, match="positive"):
        make_problem(solver, P, q, A, lower, upper, TIGHT, column_scale=-d)


def test_daqp_accepts_a_dense_hessian_and_a_warm_start() -> None:
    P, q, A, lower, upper = _qp(7)
    dense = P.toarray() + np.triu(P.toarray(), 1).T
    problem = DAQPProblem(dense, q, A.toarray(), lower, upper)
    x = problem.solve().x
    problem.warm_start(x)  # the working set active at x: the same problem solves at once
    again = problem.solve()
    assert again.status in SOLVED and again.iterations <= 1
    np.testing.assert_allclose(again.x, x, atol=1e-9)


def test_daqp_reports_crossed_bounds_as_infeasible_and_recovers() -> None:
    P, q, A, lower, upper = _qp(3)
    problem = DAQPProblem(P, q, A, lower, upper)
    assert problem.solve().status is QPStatus.SOLVED
    bad = lower.copy()
    bad[5] = upper[5] + 1.0
    problem.update(l=bad)
    result = problem.solve()
    assert result.status is QPStatus.PRIMAL_INFEASIBLE and result.x is None and result.status not in SOLVED
    problem.update(l=lower)
    assert problem.solve().status is QPStatus.SOLVED


def test_solver_names() -> None:
    P, q, A, lower, upper = _qp(0)
    assert isinstance(make_problem("daqp", P, q, A, lower, upper, QPSettings()), DAQPProblem)
    assert isinstance(make_problem("osqp", P, q, A, lower, upper, QPSettings()), OSQPProblem)
    with pytest.raises(ValueError, match="'osqp' or 'daqp'"):
        make_problem("gurobi", P, q, A, lower, upper, QPSettings())
    workspace = QPWorkspace(np.ones((8, 8), bool), A.toarray() != 0, solver="daqp")
    x = workspace.solve(P.toarray() + np.triu(P.toarray(), 1).T, q, A.toarray(), lower, upper)
    assert x is not None and isinstance(workspace.problem, DAQPProblem)


def test_footstep_mpc_plans_the_same_steps_with_daqp() -> None:
    plans = []
    for solver, settings in (
        ("osqp", QPSettings(eps_abs=1e-9, eps_rel=1e-9, max_iter=20000, polish=True)),
        ("daqp", QPSettings()),
    ):
        mpc = FootstepMPC(5, 0.5, 1.05, 0.25, settings=settings, solver=solver, closed_form=False)
        args = (np.array([0.02, 0.01]), np.array([0.3, -0.1]), np.array([0.0, 0.1]), 0.2, True, np.array([0.4, 0.0]))
        first = mpc.plan(*args)
        pinned = mpc.plan(*args, fixed_next=np.array([0.2, -0.15]))  # an equality row more
        assert first.solved and pinned.solved, solver
        plans.append((first.footsteps, pinned.footsteps))
    for a, b in zip(*plans, strict=True):
        np.testing.assert_allclose(b, a, atol=1e-5)
