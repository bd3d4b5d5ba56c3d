"""OSQP workspace for the whole-body QP: the sparsity pattern is fixed at set-up, matrices
are updated in place every tick, and the solver is warm-started.

The only module that knows OSQP's form:  min 1/2 x^T P x + q^T x  s.t.  l <= A x <= u.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import osqp
import scipy.sparse as sp

SOLVED = {1, 2}  # OSQP_SOLVED, OSQP_SOLVED_INACCURATE
_TINY = 1e-30  # stands in for a structural entry that happens to be 0 at set-up
OSQP_INFINITY = 1e30


class FastOSQP:
    """The per-tick calls of an ``osqp.OSQP`` (1.x) without the Python wrapper's bookkeeping
    (derivative caches, a results namespace built on every solve: ~50 us a tick here).
    Falls back to the public API if the extension object is not where 1.x keeps it."""

    def __init__(self, solver: osqp.OSQP) -> None:
        self.solver = solver
        self._ext = getattr(solver, "_solver", None)
        if self._ext is None or not hasattr(self._ext, "update_data_vec"):
            self._ext = None
        self._bound_buffers: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # OSQP copies what it is given

    def update(self, q=None, l=None, u=None, Px=None, Ax=None) -> None:  # noqa: E741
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

    def solve(self) -> tuple[int, str, int, np.ndarray | None]:
        """(status_val, status, iterations, x); x is a fresh array that the caller may keep."""
        if self._ext is None:
            result = self.solver.solve(raise_error=False)
            x = None if result.x is None else np.array(result.x)
            return result.info.status_val, result.info.status, result.info.iter, x
        self._ext.solve()
        info = self._ext.info
        return info.status_val, info.status, info.iter, self._ext.solution.x  # a new array per access


@dataclass(frozen=True)
class QPSettings:
    eps_abs: float = 1e-5
    eps_rel: float = 1e-5
    max_iter: int = 2000
    polish: bool = False
    rho: float = 0.1
    adaptive_rho_interval: int = 25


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
    """Set up once with pattern masks for P (upper triangle used) and A."""

    def __init__(self, p_mask: np.ndarray, a_mask: np.ndarray, settings: QPSettings = QPSettings()) -> None:
        n = p_mask.shape[0]
        self._p = _Pattern(np.triu(p_mask | np.eye(n, dtype=bool)))
        self._a = _Pattern(a_mask)
        self._px = np.zeros(len(self._p.rows))
        self._ax = np.zeros(len(self._a.rows))
        self.settings = settings
        self._solver: osqp.OSQP | None = None
        self._fast: FastOSQP | None = None
        self.n, self.m = n, a_mask.shape[0]
        self.last_status = "not run"
        self.last_iterations = 0

    def _setup(self, Px: np.ndarray, q: np.ndarray, Ax: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
        s = self.settings
        self._solver = osqp.OSQP()
        self._solver.setup(
            self._p.matrix(Px),
            q,
            self._a.matrix(Ax),
            lower,
            upper,
            verbose=False,
            eps_abs=s.eps_abs,
            eps_rel=s.eps_rel,
            max_iter=s.max_iter,
            polishing=s.polish,
            warm_starting=True,
            rho=s.rho,
            adaptive_rho_interval=s.adaptive_rho_interval,
        )
        self._fast = FastOSQP(self._solver)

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
        if self._solver is None:
            self._setup(Px, q, Ax, lower, upper)
        else:
            self._fast.update(q=q, l=lower, u=upper, Px=Px, Ax=Ax)
        return self._result()

    def _result(self) -> np.ndarray | None:
        status_val, self.last_status, self.last_iterations, x = self._fast.solve()
        if status_val not in SOLVED or x is None or not np.isfinite(x).all():
            return None
        return x

    def covers(self, P: np.ndarray, A: np.ndarray) -> bool:
        """True if every nonzero of P (upper) and A lies in the fixed pattern (for tests)."""
        p_in = np.zeros(P.shape, bool)
        p_in[self._p.rows, self._p.cols] = True
        a_in = np.zeros(A.shape, bool)
        a_in[self._a.rows, self._a.cols] = True
        return bool(np.all((np.triu(P) != 0) <= p_in) and np.all((A != 0) <= a_in))
