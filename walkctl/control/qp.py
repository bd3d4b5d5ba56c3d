"""The OSQP adapter shared by the whole-body QP and the footstep MPC: the only module that knows
OSQP's form  min 1/2 x^T P x + q^T x  s.t.  l <= A x <= u  and its status codes.

- ``QPSettings``: the solver settings a QP is set up with.
- ``QPStatus``: OSQP's outcomes by name (mapped from ``osqp.SolverStatus``); ``SOLVED`` is the
  set of those whose ``x`` is a solution.
- ``OSQPProblem``: one problem set up once, then updated in place and warm-started every tick,
  through the extension object's calls (no Python-side bookkeeping per tick).
- ``QPWorkspace``: an ``OSQPProblem`` over a fixed sparsity pattern given as dense masks, for
  a problem whose matrices change every tick (the whole-body QP).
"""

from __future__ import annotations

import enum
from typing import NamedTuple

import numpy as np
import osqp
import scipy.sparse as sp

from walkctl.control.params import QPSettings

_TINY = 1e-30  # stands in for a structural entry that happens to be 0 at set-up
OSQP_INFINITY = 1e30  # OSQP treats bounds beyond this as infinite; larger ones are clipped to it


class QPStatus(enum.IntEnum):
    """OSQP's solver statuses by name, with OSQP's own values."""

    SOLVED = osqp.SolverStatus.OSQP_SOLVED
    SOLVED_INACCURATE = osqp.SolverStatus.OSQP_SOLVED_INACCURATE
    PRIMAL_INFEASIBLE = osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE
    PRIMAL_INFEASIBLE_INACCURATE = osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE_INACCURATE
    DUAL_INFEASIBLE = osqp.SolverStatus.OSQP_DUAL_INFEASIBLE
    DUAL_INFEASIBLE_INACCURATE = osqp.SolverStatus.OSQP_DUAL_INFEASIBLE_INACCURATE
    MAX_ITER_REACHED = osqp.SolverStatus.OSQP_MAX_ITER_REACHED
    TIME_LIMIT_REACHED = osqp.SolverStatus.OSQP_TIME_LIMIT_REACHED
    NON_CONVEX = osqp.SolverStatus.OSQP_NON_CVX
    INTERRUPTED = osqp.SolverStatus.OSQP_SIGINT
    UNSOLVED = osqp.SolverStatus.OSQP_UNSOLVED


SOLVED = frozenset({QPStatus.SOLVED, QPStatus.SOLVED_INACCURATE})  # x is a solution
_STATUS = {int(s): s for s in QPStatus}  # OSQP's integer -> QPStatus, without the enum's lookup


def _status(value: int) -> QPStatus:
    return _STATUS.get(value, QPStatus.UNSOLVED)  # a value this osqp does not list: not solved


class QPResult(NamedTuple):
    status: QPStatus
    status_text: str  # OSQP's own wording of the status
    iterations: int
    x: np.ndarray | None  # a fresh array that the caller may keep; None if OSQP returned none


class OSQPProblem:
    """An ``osqp.OSQP`` (1.x) set up once; the per-tick calls go to its extension object,
    without the Python wrapper's bookkeeping (derivative caches, a results namespace built on
    every solve: ~50 us a tick for the whole-body QP). Falls back to the public API if the
    extension object is not where 1.x keeps it."""

    def __init__(
        self,
        P: sp.csc_matrix,
        q: np.ndarray,
        A: sp.csc_matrix,
        lower: np.ndarray,
        upper: np.ndarray,
        settings: QPSettings,
    ) -> None:
        self.solver = osqp.OSQP()
        self.solver.setup(P, q, A, lower, upper, verbose=False, **settings.osqp_kwargs())
        self._ext = getattr(self.solver, "_solver", None)
        if self._ext is None or not hasattr(self._ext, "update_data_vec"):
            self._ext = None
        self._bound_buffers: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # OSQP copies what it is given

    def update(self, q=None, l=None, u=None, Px=None, Ax=None) -> None:  # noqa: E741
        """New values of the vectors and of the matrices' stored entries (in CSC order)."""
        if self._ext is None:
            kwargs = {k: v for k, v in {"q": q, "l": l, "u": u, "Px": Px, "Ax": Ax}.items() if v is not None}
            self.solver.update(**kwargs)
            return
        if l is not None or u is not None:
            n = len(l) if l is not None else len(u)
            buffers = self._bound_buffers.get(n)
            if buffers is None:
                buffers = self._bound_buffers[n] = (np.empty(n), np.empty(n))
            if l is not None:
                l = np.maximum(l, -OSQP_INFINITY, out=buffers[0])  # noqa: E741
            if u is not None:
                u = np.minimum(u, OSQP_INFINITY, out=buffers[1])
        if q is not None or l is not None or u is not None:
            self._ext.update_data_vec(q=q, l=l, u=u)
        if Px is not None or Ax is not None:
            self._ext.update_data_mat(P_x=Px, P_i=None, A_x=Ax, A_i=None)

    def warm_start(self, x: np.ndarray) -> None:
        """Start the next solve from this primal point."""
        self.solver.warm_start(x=x)

    def update_settings(self, **settings) -> None:
        """OSQP's ``update_settings`` (the settings that may change after set-up)."""
        self.solver.update_settings(**settings)

    def solve(self) -> QPResult:
        if self._ext is None:
            result = self.solver.solve(raise_error=False)
            x = None if result.x is None else np.array(result.x)
            return QPResult(_status(result.info.status_val), result.info.status, result.info.iter, x)
        self._ext.solve()
        info = self._ext.info
        return QPResult(_status(info.status_val), info.status, info.iter, self._ext.solution.x)  # new x per access


class _Pattern:
    """A fixed CSC pattern and the (row, col) of each stored entry, in CSC order."""

    def __init__(self, mask: np.ndarray) -> None:
        cols, rows = np.nonzero(mask.T)  # column-major order = CSC order
        self.rows, self.cols = rows, cols
        self.shape = mask.shape

    def values(self, dense: np.ndarray, out: np.ndarray) -> np.ndarray:
        np.take(dense.ravel(), self.rows * self.shape[1] + self.cols, out=out)
        return out

    def matrix(self, values: np.ndarray) -> sp.csc_matrix:
        """The CSC matrix of the pattern with these values (in CSC order)."""
        data = np.array(values, dtype=float)
        data[data == 0.0] = _TINY
        return sp.csc_matrix((data, (self.rows, self.cols)), shape=self.shape)


class QPWorkspace:
    """Set up once with pattern masks for P (upper triangle used) and A; OSQP itself is set up
    by the first solve, with its values."""

    def __init__(self, p_mask: np.ndarray, a_mask: np.ndarray, settings: QPSettings = QPSettings()) -> None:
        n = p_mask.shape[0]
        self._p = _Pattern(np.triu(p_mask | np.eye(n, dtype=bool)))
        self._a = _Pattern(a_mask)
        self._px = np.zeros(len(self._p.rows))
        self._ax = np.zeros(len(self._a.rows))
        self.settings = settings
        self.problem: OSQPProblem | None = None
        self.n, self.m = n, a_mask.shape[0]
        self.last_status = "not run"  # OSQP's wording
        self.last_iterations = 0

    def solve(
        self,
        P: np.ndarray,
        q: np.ndarray,
        A: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
    ) -> np.ndarray | None:
        """Solve with the dense matrices' values at the fixed pattern; None if OSQP did not solve."""
        return self.solve_values(self._p.values(P, self._px), q, self._a.values(A, self._ax), lower, upper)

    @property
    def pattern(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(rows, cols) of P's stored entries (upper triangle), then of A's, in CSC order."""
        return self._p.rows, self._p.cols, self._a.rows, self._a.cols

    def solve_values(
        self, Px: np.ndarray, q: np.ndarray, Ax: np.ndarray, lower: np.ndarray, upper: np.ndarray
    ) -> np.ndarray | None:
        """As ``solve``, given the values at the pattern (``Px``: P's upper triangle, ``Ax``; in CSC
        order). The first call sets OSQP up with them, later ones update it in place."""
        if self.problem is None:
            self.problem = OSQPProblem(self._p.matrix(Px), q, self._a.matrix(Ax), lower, upper, self.settings)
        else:
            self.problem.update(q=q, l=lower, u=upper, Px=Px, Ax=Ax)
        status, self.last_status, self.last_iterations, x = self.problem.solve()
        if status not in SOLVED or x is None or not np.isfinite(x).all():
            return None
        return x

    def covers(self, P: np.ndarray, A: np.ndarray) -> bool:
        """True if every nonzero of P (upper) and A lies in the fixed pattern (for tests)."""
        p_in = np.zeros(P.shape, bool)
        p_in[self._p.rows, self._p.cols] = True
        a_in = np.zeros(A.shape, bool)
        a_in[self._a.rows, self._a.cols] = True
        return bool(np.all((np.triu(P) != 0) <= p_in) and np.all((A != 0) <= a_in))
