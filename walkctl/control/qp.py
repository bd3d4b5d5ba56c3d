"""The QP solver adapters shared by the whole-body QP and the footstep MPC: the only module that
knows OSQP and DAQP. Both QPs are written in OSQP's form
min 1/2 x^T P x + q^T x  s.t.  l <= A x <= u  (P its upper triangle, CSC).

- ``QPSettings``: the OSQP settings a QP is set up with.
- ``QPStatus``: OSQP's outcomes by name (mapped from ``osqp.SolverStatus``); ``SOLVED`` is the
  set of those whose ``x`` is a solution. DAQP's exit flags are mapped onto them.
- ``OSQPProblem``: one problem set up once, then updated in place and warm-started every tick,
  through the extension object's calls (no Python-side bookkeeping per tick).
- ``DAQPProblem``: the same interface over DAQP's dense dual active-set solver (``daqp.Model``),
  warm-started from its last working set.
- ``ScaledProblem``: either of them solved in scaled variables (x = d * x'), same interface.
- ``make_problem``: the one of the two a ``solver`` name (``"osqp"``, ``"daqp"``) stands for.
- ``QPWorkspace``: a problem over a fixed sparsity pattern given as dense masks, for a problem
  whose matrices change every tick (the whole-body QP).
"""

from __future__ import annotations

import enum
from typing import NamedTuple

import daqp
import numpy as np
import osqp
import scipy.sparse as sp

from walkctl.control.params import QPSettings, QPSolver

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
INFEASIBLE = frozenset({QPStatus.PRIMAL_INFEASIBLE, QPStatus.PRIMAL_INFEASIBLE_INACCURATE})  # no x exists
_STATUS = {int(s): s for s in QPStatus}  # OSQP's integer -> QPStatus, without the enum's lookup


def _status(value: int) -> QPStatus:
    return _STATUS.get(value, QPStatus.UNSOLVED)  # a value this osqp does not list: not solved


class QPResult(NamedTuple):
    status: QPStatus
    status_text: str  # the solver's own wording of the status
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


class DAQPProblem:
    """DAQP (a dual active-set method on the dense problem, ``daqp.Model``) behind
    ``OSQPProblem``'s interface: set up from OSQP's data (``P`` as CSC or dense, of which, as
    OSQP, only the upper triangle is read), updated with values in the same CSC order as OSQP's
    (that triangle's stored entries), solved to DAQP's own tolerances.

    - Rows with ``l == u`` are passed as equalities (DAQP's sense 5, immutable), the others as
      two-sided inequalities; bounds at or beyond ``OSQP_INFINITY`` are DAQP's infinity. When
      the set of equality rows changes (a support switch) the senses are passed again, keeping
      the inequalities active in the last solution.
    - Each solve starts from the previous solve's working set (``daqp.Model`` keeps it between
      updates); ``warm_start(x)`` instead starts from the inequalities active at ``x``.
      ``settings.warm_start = False`` starts every solve from the equalities alone.
    - ``eq_reduction``: DAQP's equality reduction (-1 off, 0 automatic: only on cold solves,
      1 forced on); the other ``QPSettings`` (ADMM's) do not apply.
    - Rows with ``l > u`` are reported primal infeasible without a solve (DAQP rejects them
      in ``update``); after any failed update the next solve sets DAQP up from scratch.
    - A solve that is not optimal returns ``x = None`` (an active-set iterate is no answer), and
      the next solve starts from the equalities alone.
    """

    _NAMES = {
        1: ("solved", QPStatus.SOLVED),
        2: ("solved (soft constraints violated)", QPStatus.SOLVED_INACCURATE),
        -1: ("primal infeasible", QPStatus.PRIMAL_INFEASIBLE),
        -2: ("cycling", QPStatus.UNSOLVED),
        -3: ("unbounded", QPStatus.DUAL_INFEASIBLE),
        -4: ("iteration limit reached", QPStatus.MAX_ITER_REACHED),
        -5: ("nonconvex", QPStatus.NON_CONVEX),
        -6: ("initial working set overdetermined", QPStatus.UNSOLVED),
    }
    _EQUALITY, _ACTIVE, _LOWER = 5, 1, 2  # DAQP's sense bits: immutable + active, active, at the lower bound

    def __init__(
        self,
        P: sp.csc_matrix | np.ndarray,
        q: np.ndarray,
        A: sp.csc_matrix | np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        settings: QPSettings = QPSettings(),
        eq_reduction: int = 1,
    ) -> None:
        P = sp.triu(P if sp.issparse(P) else sp.csc_matrix(P), format="csc")  # what OSQP keeps of P
        A = sp.csc_matrix(A)
        n, m = P.shape[0], A.shape[0]
        p_rows, p_cols = P.indices, np.repeat(np.arange(n), np.diff(P.indptr))
        a_rows, a_cols = A.indices, np.repeat(np.arange(n), np.diff(A.indptr))
        self._p_upper, self._p_lower = p_rows * n + p_cols, p_cols * n + p_rows  # flat indices into H
        self._a_flat = a_rows * n + a_cols
        self._H, self._A = np.zeros((n, n)), np.zeros((m, n))
        self._H.flat[self._p_upper] = P.data
        self._H.flat[self._p_lower] = P.data
        self._A.flat[self._a_flat] = A.data
        self._f = np.array(q, dtype=float)
        self._l, self._u = np.empty(m), np.empty(m)
        self._set_bounds(lower, upper)
        self._equality = self._l == self._u
        self._sense = np.where(self._equality, self._EQUALITY, 0).astype(np.int32)
        self._warm = settings.warm_start
        self._eq_reduction = eq_reduction
        self._lam: np.ndarray | None = None
        self._model: daqp.Model | None = None  # set up by the next solve
        self._pending: dict[str, np.ndarray] = {}  # what the next solve passes to daqp.Model.update

    def _set_bounds(self, lower, upper) -> None:
        if lower is not None:
            np.maximum(lower, -OSQP_INFINITY, out=self._l)
        if upper is not None:
            np.minimum(upper, OSQP_INFINITY, out=self._u)

    def update(self, q=None, l=None, u=None, Px=None, Ax=None) -> None:  # noqa: E741
        """New values of the vectors and of the matrices' stored entries (OSQP's CSC order)."""
        pending = self._pending
        if q is not None:
            self._f[:] = q
            pending["f"] = self._f
        if Px is not None:
            self._H.flat[self._p_upper] = Px
            self._H.flat[self._p_lower] = Px
            pending["H"] = self._H
        if Ax is not None:
            self._A.flat[self._a_flat] = Ax
            pending["A"] = self._A
        if l is not None or u is not None:
            self._set_bounds(l, u)
            pending["blower"], pending["bupper"] = self._l, self._u
            equality = self._l == self._u
            if not np.array_equal(equality, self._equality):
                self._equality = equality
                self._set_sense(self._working_set())
        if not self._warm:
            self._set_sense(np.zeros(len(self._l), bool))

    def _working_set(self) -> np.ndarray:
        """The inequalities active in the last solution (by their multipliers)."""
        return np.zeros(len(self._l), bool) if self._lam is None else self._lam != 0.0

    def _set_sense(self, active: np.ndarray, at_lower: np.ndarray | None = None) -> None:
        """Equalities, and these inequalities active (at their lower bound where ``at_lower``;
        by default where the last multiplier is negative, DAQP's sign for a lower bound)."""
        if at_lower is None:
            at_lower = self._lam < 0.0 if self._lam is not None else np.zeros(len(self._l), bool)
        active = active & ~self._equality
        sense = np.where(active, self._ACTIVE, 0) + np.where(active & at_lower, self._LOWER, 0)
        self._sense = np.where(self._equality, self._EQUALITY, sense).astype(np.int32)
        self._pending["sense"] = self._sense

    def warm_start(self, x: np.ndarray) -> None:
        """Start the next solve from the inequalities active at this primal point."""
        if not self._warm:
            return
        r = self._A @ x
        tol = 1e-9 * (1.0 + np.abs(r))
        at_upper = (self._u < OSQP_INFINITY) & (r >= self._u - tol)
        at_lower = (self._l > -OSQP_INFINITY) & (r <= self._l + tol) & ~at_upper
        self._set_sense(at_upper | at_lower, at_lower)

    def _setup(self) -> int:
        self._model = daqp.Model()
        self._model.settings = {"eq_reduction": self._eq_reduction}
        self._pending = {}
        exitflag, _ = self._model.setup(self._H, self._f, self._A, self._u, self._l, self._sense)
        return exitflag

    def solve(self) -> QPResult:
        if np.any(self._l > self._u):
            self._model, self._lam = None, None
            self._set_sense(np.zeros(len(self._l), bool))
            return QPResult(QPStatus.PRIMAL_INFEASIBLE, "primal infeasible (l > u)", 0, None)
        exitflag = 1
        if self._model is None:
            exitflag = self._setup()
        elif self._pending:
            exitflag = self._model.update(**self._pending)
            self._pending = {}
            if exitflag >= 0:
                exitflag = 1
        if exitflag < 0:  # rejected data: no solve; set up from scratch, cold, next time
            self._model, self._lam = None, None
            self._set_sense(np.zeros(len(self._l), bool))
        else:
            x, _, exitflag, info = self._model.solve()
            if exitflag == -6 and np.any(self._sense & self._ACTIVE & ~self._equality):
                self._set_sense(np.zeros(len(self._l), bool))  # a dependent warm start: cold retry
                self._model.update(sense=self._sense)
                self._pending = {}
                x, _, exitflag, info = self._model.solve()
            text, status = self._NAMES.get(exitflag, (f"exit flag {exitflag}", QPStatus.UNSOLVED))
            if status in SOLVED:
                self._lam = info["lam"]
                return QPResult(status, text, info["iterations"], x)
            self._lam = None
            self._set_sense(np.zeros(len(self._l), bool))  # the next solve starts cold
            return QPResult(status, text, info["iterations"], None)
        text, status = self._NAMES.get(exitflag, (f"exit flag {exitflag}", QPStatus.UNSOLVED))
        return QPResult(status, text, 0, None)


class ScaledProblem:
    """A problem handed to its solver in scaled variables, x = d * x' (``column_scale`` d > 0,
    one per variable), behind the same interface in the original ones: the solver sees
    P' = D P D, q' = D q, A' = A D (the bounds are those of the same rows), and ``solve``
    returns x = D x'. The optimum is the same point; what changes is how ADMM sees it. The
    whole-body QP's wrenches in kN and kN m (d = 1e3 on them) give its nearly flat directions
    (the feet's squeeze, a stance force through the CoM) a million times their curvature,
    which OSQP's relative stopping tests then resolve (docs/wbc.md, Solvers). The per-entry
    factors are computed once; each update multiplies the new values into buffers."""

    def __init__(self, make, P: sp.csc_matrix, q, A: sp.csc_matrix, lower, upper, column_scale) -> None:
        P, A = sp.csc_matrix(P), sp.csc_matrix(A)
        d = np.array(column_scale, float)
        if d.shape != (P.shape[0],) or not np.all(d > 0):
            raise ValueError(f"column_scale must be {P.shape[0]} positive numbers")
        self._d = d
        self._p_factor = d[P.indices] * d[np.repeat(np.arange(P.shape[1]), np.diff(P.indptr))]
        self._a_factor = d[np.repeat(np.arange(A.shape[1]), np.diff(A.indptr))]
        self._q, self._px, self._ax = np.empty(len(d)), np.empty(len(self._p_factor)), np.empty(len(self._a_factor))
        P = sp.csc_matrix((P.data * self._p_factor, P.indices, P.indptr), P.shape)
        A = sp.csc_matrix((A.data * self._a_factor, A.indices, A.indptr), A.shape)
        self.inner = make(P, np.asarray(q, float) * d, A, lower, upper)

    def update(self, q=None, l=None, u=None, Px=None, Ax=None) -> None:  # noqa: E741
        """New values of the original problem (the solver copies what it is given)."""
        self.inner.update(
            q=None if q is None else np.multiply(q, self._d, out=self._q),
            l=l,
            u=u,
            Px=None if Px is None else np.multiply(Px, self._p_factor, out=self._px),
            Ax=None if Ax is None else np.multiply(Ax, self._a_factor, out=self._ax),
        )

    def warm_start(self, x: np.ndarray) -> None:
        self.inner.warm_start(x / self._d)

    def update_settings(self, **settings) -> None:
        self.inner.update_settings(**settings)

    def solve(self) -> QPResult:
        result = self.inner.solve()
        return result if result.x is None else result._replace(x=result.x * self._d)


def make_problem(
    solver: QPSolver,
    P: sp.csc_matrix,
    q: np.ndarray,
    A: sp.csc_matrix,
    lower: np.ndarray,
    upper: np.ndarray,
    settings: QPSettings,
    column_scale: np.ndarray | None = None,
) -> OSQPProblem | DAQPProblem | ScaledProblem:
    """The problem of the named solver (``"osqp"`` or ``"daqp"``), set up with this data;
    with ``column_scale``, solved in those scaled variables (:class:`ScaledProblem`)."""
    if solver not in ("osqp", "daqp"):
        raise ValueError(f"unknown QP solver {solver!r}: expected 'osqp' or 'daqp'")
    cls = OSQPProblem if solver == "osqp" else DAQPProblem
    if column_scale is not None:
        return ScaledProblem(lambda *data: cls(*data, settings), P, q, A, lower, upper, column_scale)
    return cls(P, q, A, lower, upper, settings)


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
    """Set up once with pattern masks for P (upper triangle used) and A; the solver (``solver``:
    ``"osqp"`` or ``"daqp"``) is set up by the first solve, with its values (in the variables
    scaled by ``column_scale``, if given)."""

    def __init__(
        self,
        p_mask: np.ndarray,
        a_mask: np.ndarray,
        settings: QPSettings = QPSettings(),
        solver: QPSolver = "osqp",
        column_scale: np.ndarray | None = None,
    ) -> None:
        n = p_mask.shape[0]
        self.column_scale = column_scale  # None: the variables as they are (see ScaledProblem)
        self._p = _Pattern(np.triu(p_mask | np.eye(n, dtype=bool)))
        self._a = _Pattern(a_mask)
        self._px = np.zeros(len(self._p.rows))
        self._ax = np.zeros(len(self._a.rows))
        self.settings = settings
        self.solver = solver
        self.problem: OSQPProblem | DAQPProblem | None = None
        self.n, self.m = n, a_mask.shape[0]
        self.last_status = "not run"  # the solver's wording
        self.last_code = QPStatus.UNSOLVED  # the same status by name
        self.last_iterations = 0

    def solve(
        self,
        P: np.ndarray,
        q: np.ndarray,
        A: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
    ) -> np.ndarray | None:
        """Solve with the dense matrices' values at the fixed pattern; None if it did not solve."""
        return self.solve_values(self._p.values(P, self._px), q, self._a.values(A, self._ax), lower, upper)

    @property
    def pattern(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(rows, cols) of P's stored entries (upper triangle), then of A's, in CSC order."""
        return self._p.rows, self._p.cols, self._a.rows, self._a.cols

    def solve_values(
        self, Px: np.ndarray, q: np.ndarray, Ax: np.ndarray, lower: np.ndarray, upper: np.ndarray
    ) -> np.ndarray | None:
        """As ``solve``, given the values at the pattern (``Px``: P's upper triangle, ``Ax``; in CSC
        order). The first call sets the solver up with them, later ones update it in place."""
        if self.problem is None:
            self.problem = make_problem(
                self.solver, self._p.matrix(Px), q, self._a.matrix(Ax), lower, upper, self.settings, self.column_scale
            )
        else:
            self.problem.update(q=q, l=lower, u=upper, Px=Px, Ax=Ax)
        status, self.last_status, self.last_iterations, x = self.problem.solve()
        self.last_code = status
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
