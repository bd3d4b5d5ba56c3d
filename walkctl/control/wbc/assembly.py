"""The whole-body QP's per-tick numbers, written straight into OSQP's vectors.

``problem.WbcProblem.build`` assembles the QP from its terms as dense matrices; OSQP then only
needs the values at the fixed sparsity pattern (``Px``, ``Ax``) and the vectors ``q``, ``l``,
``u``. ``Assembly`` computes exactly those numbers from the same terms, on preallocated buffers:

  - ``Px``, ``q``: ``Assembly`` is the tasks' ``ObjectiveSink`` on the fast path. The Hessian
    lives in the 18 x 18 acceleration block (Jacobian rows and diagonals there) and in the
    12 x 12 wrench block (diagonal rows and quadratic forms there); each block is added in the
    tasks' order, then ``Px`` is one gather.
  - ``Ax``: every pattern entry of the constraint matrix is either a constant (cone, identity
    rows, zeros) or an entry of M or of a sole Jacobian, possibly negated. Which one is found
    once, by building the constraints of a state whose M and Jacobians hold distinct integer
    codes; every tick is then one gather from [M, J_left, J_right, constants].
  - ``l``, ``u``: each constraint's constant bounds, from a template per support and form, then
    its per-tick bounds written into views of its rows.

``check`` compares ``fill`` with ``build`` on probe states, in every support, in the problem's
form (exact, or soft); ``WholeBodyController`` runs it at set-up for both problems.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from walkctl.control.wbc.problem import WbcProblem
from walkctl.control.wbc.request import WbcRequest
from walkctl.robot.model import SIDES, RobotState

_CODE_BASE = 1 << 20  # codes are integers far above any constant of the constraint rows


class Assembly:
    def __init__(self, problem: WbcProblem, probe: RobotState, p_rows, p_cols, a_rows, a_cols) -> None:
        self.problem = problem
        self._p_rows, self._p_cols, self._a_rows, self._a_cols = p_rows, p_cols, a_rows, a_cols
        L = problem.layout
        nv, nq = problem.model.nv, L.n_qdd
        self.nv, self.nq = nv, nq
        self.active = L.active_v

        # --- A: sources of every pattern entry ------------------------------------------------
        sizes = (nv * nv, 6 * nv, 6 * nv)
        offsets = np.cumsum((0, *sizes))

        def coded(shift: float) -> RobotState:
            codes = [(_CODE_BASE * (k + 1) + shift + np.arange(n, dtype=float)) for k, n in enumerate(sizes)]
            return dataclasses.replace(
                probe,
                mass_matrix=codes[0].reshape(nv, nv),
                jacobian_sole_local={s: codes[1 + i].reshape(6, nv) for i, s in enumerate(SIDES)},
            )

        g1 = problem.constraint_matrix(coded(0.0))[a_rows, a_cols]
        g2 = problem.constraint_matrix(coded(0.25))[a_rows, a_cols]
        constant = g1 == g2
        magnitude = np.abs(g1)
        block = np.floor(magnitude / _CODE_BASE).astype(int) - 1
        index = np.where(constant, 0, magnitude - _CODE_BASE * (block + 1)).astype(int)
        if np.any(~constant & ((block < 0) | (block > 2) | (np.abs(g2) - np.abs(g1) != 0.25))):
            raise AssertionError("constraint matrix entries that are neither constants nor entries of M or J")
        n_src = int(offsets[-1])
        self._a_constants = np.where(constant, g1, 0.0)[constant]
        self._a_index = np.where(constant, n_src + np.cumsum(constant) - 1, offsets[np.clip(block, 0, 2)] + index)
        self._a_sign = np.where(constant, 1.0, np.sign(g1))
        self._a_src = np.empty(n_src + len(self._a_constants))
        self._a_src[n_src:] = self._a_constants
        self._src_m = self._a_src[: offsets[1]]
        self._src_j = {s: self._a_src[offsets[1 + i] : offsets[2 + i]] for i, s in enumerate(SIDES)}
        self.Ax = np.empty(len(a_rows))

        # --- P, q: the pattern's entries in [acceleration block (nq x nq), wrench block (nw x nw)] ---
        nw = L.n - nq
        in_block = (p_rows < nq) & (p_cols < nq)
        in_wrench_block = (p_rows >= nq) & (p_cols >= nq)
        if not np.all(in_block | in_wrench_block):
            raise AssertionError("Hessian pattern entries outside the acceleration and the wrench blocks")
        self._p_index = np.where(in_block, p_rows * nq + p_cols, nq * nq + (p_rows - nq) * nw + p_cols - nq)
        self._p_src = np.empty(nq * nq + nw * nw)
        self._hqq = self._p_src[: nq * nq].reshape(nq, nq)
        self._hqq_diag = self._hqq.reshape(-1)[:: nq + 1]  # a view of the block's diagonal
        self._hww_block = self._p_src[nq * nq :].reshape(nw, nw)
        self._hww = self._hww_block.reshape(-1)[:: nw + 1]  # a view of the wrench block's diagonal
        self.Px = np.empty(len(p_rows))
        self.q = np.zeros(L.n)
        # task rows (CoM: 3, foot: 6) over all the variables, zero on the wrenches; their
        # acceleration block is where a Jacobian's active columns are gathered
        self._diagonal_views: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}
        self._task_rows: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        for k in (3, 6):
            rows = np.zeros((k, L.n))
            self._task_rows[k] = rows, rows[:, :nq]

        # --- l, u ---------------------------------------------------------------------------------
        self.lower = np.zeros(problem.n_rows)
        self.upper = np.zeros(problem.n_rows)
        self._constraints = [
            (term, self.lower[rows], self.upper[rows])
            for term, rows in zip(problem.constraints, problem.constraint_rows, strict=True)
        ]
        self._bounds: dict[tuple[bool, ...], tuple[np.ndarray, np.ndarray]] = {}

    # --- ObjectiveSink ----------------------------------------------------------------------------

    def jacobian_rows(self, jacobian: np.ndarray, target: np.ndarray, weight: float) -> None:
        rows = self._task_rows.get(len(target))
        if rows is None:
            rows = np.zeros((len(target), len(self.q)))
            rows = self._task_rows[len(target)] = rows, rows[:, : self.nq]
        full, ja = rows
        jacobian.take(self.active, axis=1, out=ja)
        self._hqq += 2.0 * (ja.T * weight) @ ja
        # the gradient from the full-width rows, as the dense build: a matrix-vector product's
        # rounding depends on where an entry falls in BLAS's blocks
        self.q += -2.0 * (full.T * weight) @ target

    def diagonal_rows(self, columns: slice, target: np.ndarray | None, weight: float) -> None:
        key = (columns.start, columns.stop)
        views = self._diagonal_views.get(key)
        if views is None:
            views = self._diagonal_views[key] = self._diagonal(columns)
        hessian, gradient = views
        hessian += 2.0 * weight
        if target is not None:
            gradient += (-2.0 * weight) * target

    def quadratic(self, columns: slice, Q: np.ndarray) -> None:
        nq = self.nq
        if columns.start < nq:
            raise ValueError(f"quadratic form on {columns}: only the wrench columns take one")
        part = slice(columns.start - nq, columns.stop - nq)
        self._hww_block[part, part] += 2.0 * Q

    def _diagonal(self, columns: slice) -> tuple[np.ndarray, np.ndarray]:
        """Views of the Hessian's diagonal and of q at these columns (acceleration block or wrenches)."""
        nq = self.nq
        if columns.stop <= nq:
            return self._hqq_diag[columns], self.q[columns]
        if columns.start >= nq:
            return self._hww[columns.start - nq : columns.stop - nq], self.q[columns]
        raise ValueError(f"diagonal rows {columns} straddle the accelerations and the wrenches")

    # --- per tick -----------------------------------------------------------------------------

    def fill(self, state: RobotState, request: WbcRequest, relaxed: bool | None = None) -> None:
        """Px, Ax, q, lower, upper of ``build(state, request, relaxed)`` at the pattern (the
        problem's own form unless ``relaxed`` says otherwise)."""
        relaxed = self.problem.soft if relaxed is None else relaxed
        # A: one gather
        self._src_m[:] = state.mass_matrix.reshape(-1)
        jac = state.jacobian_sole_local
        for side in SIDES:
            self._src_j[side][:] = jac[side].reshape(-1)
        np.multiply(self._a_src.take(self._a_index), self._a_sign, out=self.Ax)

        # P and q: the tasks' blocks, summed onto zeros in the tasks' order
        self._p_src.fill(0.0)
        self.q.fill(0.0)
        for task in self.problem.tasks:
            task.write(state, request, relaxed, self)
        self._hqq += 0.0  # as the dense build: no negative zeros
        self._hww_block += 0.0
        self.q += 0.0
        self._p_src.take(self._p_index, out=self.Px)

        # l, u: the support's constant rows from a template, then this tick's
        contact = request.in_contact
        key = (*(contact[side] for side in SIDES), relaxed)
        template = self._bounds.get(key)
        if template is None:
            template = self._bounds[key] = self._bounds_template(contact, relaxed)
        np.copyto(self.lower, template[0])
        np.copyto(self.upper, template[1])
        for term, lower, upper in self._constraints:
            term.bounds(state, request, relaxed, lower, upper)

    def _bounds_template(self, contact: dict[str, bool], relaxed: bool) -> tuple[np.ndarray, np.ndarray]:
        lower, upper = np.zeros(self.problem.n_rows), np.zeros(self.problem.n_rows)
        for term, rows in zip(self.problem.constraints, self.problem.constraint_rows, strict=True):
            term.constant_bounds(contact, relaxed, lower[rows], upper[rows])
        return lower, upper

    def check(self, state: RobotState, seed: int = 1) -> None:
        """Raise if ``fill`` and ``build`` disagree (beyond rounding) on perturbations of
        ``state``, in every support, in the problem's form."""
        problem, model = self.problem, self.problem.model
        rng = np.random.default_rng(seed)
        for k in range(2):
            q = state.q.copy()
            q[7:] += rng.normal(0.0, 0.1 * k, len(q) - 7)
            probe = model.update(q, state.v + rng.normal(0.0, 0.1 * k, model.nv)) if k else state
            for support in ((True, True), (True, False), (False, True)):
                contact = dict(zip(SIDES, support, strict=True))
                swing = {s: rng.normal(size=6) for s in SIDES if not contact[s]}
                request = WbcRequest(contact, rng.normal(size=3), rng.normal(size=3), swing)
                for relaxed in (problem.soft,):
                    objective, constraint = problem.build(probe, request, relaxed)
                    self.fill(probe, request, relaxed)
                    reference = (
                        objective.H[self._p_rows, self._p_cols],
                        objective.c,
                        constraint.G[self._a_rows, self._a_cols],
                        constraint.lower,
                        constraint.upper,
                    )
                    for name, ref, got in zip(("P", "q", "A", "l", "u"), reference, self.values(), strict=True):
                        finite = np.isfinite(ref)
                        if not np.array_equal(finite, np.isfinite(got)) or not np.array_equal(
                            ref[~finite], got[~finite]
                        ):
                            raise AssertionError(f"WBC assembly: infinite bounds of {name} differ from build()")
                        scale = 1.0 + np.max(np.abs(ref[finite]), initial=0.0)
                        if np.max(np.abs(ref[finite] - got[finite]), initial=0.0) > 1e-12 * scale:
                            raise AssertionError(f"WBC assembly: {name} differs from build()")

    def values(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        return self.Px, self.q, self.Ax, self.lower, self.upper
