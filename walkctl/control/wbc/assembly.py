"""The whole-body QP's per-tick numbers, written straight into OSQP's vectors.

``WholeBodyController.build`` assembles the QP from the readable task and constraint functions
(``tasks.py``, ``constraints.py``) as dense matrices; OSQP then only needs the values at the
fixed sparsity pattern (``Px``, ``Ax``) and the vectors ``q``, ``l``, ``u``. ``Assembly``
computes exactly those numbers with a handful of NumPy calls on preallocated buffers:

  - ``Ax``: every pattern entry of the constraint matrix is either a constant (cone, identity
    rows, zeros) or an entry of M or of a sole Jacobian, possibly negated. Which one is found
    once, by building the constraints of a state whose M and Jacobians hold distinct integer
    codes; every tick is then one gather from [M, J_left, J_right, constants].
  - ``Px``: the Hessian lives in the 18 x 18 acceleration block (CoM, torso, swing-foot and
    relaxed-contact tasks, regularisation) and on the wrench diagonal (force distribution); both
    are summed in ``build``'s order, then gathered.
  - ``q``, ``l``, ``u``: the same expressions as ``build``, slice by slice.

``build`` stays the reference: at set-up ``WholeBodyController`` checks that both give the same
QP on probe states, in every support and in the relaxed form.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from walkctl.control.wbc import tasks
from walkctl.control.wbc.layout import Layout
from walkctl.robot.model import SIDES, RobotState

INF = np.inf
_CODE_BASE = 1 << 20  # codes are integers far above any constant of the constraint rows


class Assembly:
    def __init__(self, wbc, probe: RobotState, p_rows: np.ndarray, p_cols: np.ndarray, a_rows, a_cols) -> None:
        from walkctl.control.wbc.controller import WbcRequest, regulate_com_acceleration

        self.wbc = wbc
        self._p_rows, self._p_cols, self._a_rows, self._a_cols = p_rows, p_cols, a_rows, a_cols
        self._regulate = regulate_com_acceleration
        L: Layout = wbc.layout
        model = wbc.model
        nv, nq = model.nv, L.n_qdd
        self.nv, self.nq = nv, nq
        self.active = L.active_v
        self.leg_v = model.leg_v_indices
        self.leg_q = model.leg_v_indices + 1
        self.eom_rows_leg = model.leg_v_indices
        self.upper_rows = np.arange(6, nv)
        self.w = {s: L.wrench(s) for s in SIDES}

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

        request = WbcRequest(dict.fromkeys(SIDES, True), np.zeros(3), np.zeros(3))
        g1 = wbc.build(coded(0.0), request)[1].G[a_rows, a_cols]
        g2 = wbc.build(coded(0.25), request)[1].G[a_rows, a_cols]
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

        # --- P: the pattern's entries in [acceleration block (nq x nq), wrench diagonal] ----------
        in_block = (p_rows < nq) & (p_cols < nq)
        on_wrench_diag = (p_rows == p_cols) & (p_rows >= nq)
        if not np.all(in_block | on_wrench_diag):
            raise AssertionError("Hessian pattern entries outside the acceleration block and the wrench diagonal")
        self._p_index = np.where(in_block, p_rows * nq + p_cols, nq * nq + p_rows - nq)
        self._p_src = np.empty(nq * nq + 6 * len(SIDES))
        self._hqq = self._p_src[: nq * nq].reshape(nq, nq)
        self._hww = self._p_src[nq * nq :]
        self.Px = np.empty(len(p_rows))
        w = wbc.weights
        base = tasks.weighted(tasks.base_angular_acceleration(probe, L, np.zeros(3)), w.base_orientation)
        self._hqq_diag = self._hqq.reshape(-1)[:: nq + 1]  # views of the block's diagonal
        self._hqq_base_diag = self._hqq_diag[3:6]
        self._base_h = np.diag(base.H)[3:6].copy()
        self._reg_h = np.diag(wbc._reg_qdd.H)[:nq].copy()
        self._wrench_h = {s: np.diag(wbc._wrench_unit[s].H)[self.w[s]].copy() for s in SIDES}
        self.q = np.zeros(L.n)
        # task rows (CoM: 3, foot: 6) over all the variables, zero on the wrenches
        self._task_rows = {k: np.zeros((k, L.n)) for k in (3, 6)}

        # --- l, u ---------------------------------------------------------------------------------
        m = len(wbc.cone)
        self.rows_fb = slice(0, 6)
        self.rows_acc = {s: slice(6 + 6 * i, 12 + 6 * i) for i, s in enumerate(SIDES)}
        start = 6 + 6 * len(SIDES)
        self.rows_wrench = {s: slice(start + m * i, start + m * (i + 1)) for i, s in enumerate(SIDES)}
        start += m * len(SIDES)
        n_leg = len(self.leg_v)
        self.rows_tau = slice(start, start + n_leg)
        self.rows_range = slice(start + n_leg, start + 2 * n_leg)
        self.n_rows = start + 2 * n_leg
        self.lower = np.zeros(self.n_rows)
        self.upper = np.zeros(self.n_rows)
        self._neg_effort = -wbc.leg_effort
        self._bounds: dict[tuple[bool, ...], tuple[np.ndarray, np.ndarray]] = {}
        self._range_limits = np.stack([wbc.leg_lower, wbc.leg_upper])
        self._range = np.empty_like(self._range_limits)

    def fill(self, state: RobotState, request, relaxed: bool = False) -> None:
        """Px, Ax, q, lower, upper of ``build(state, request, relaxed)`` at the pattern."""
        wbc, w, active = self.wbc, self.wbc.weights, self.active
        # A: one gather
        self._src_m[:] = state.mass_matrix.reshape(-1)
        jac = state.jacobian_sole_local
        for side in SIDES:
            self._src_j[side][:] = jac[side].reshape(-1)
        np.multiply(self._a_src.take(self._a_index), self._a_sign, out=self.Ax)

        # P and q, in build's order of summation
        com_acc = self._regulate(request.acceleration_com_in_world, wbc.friction)
        hqq, c = self._hqq, self.q
        rows = self._task_rows[3]
        ja = rows[:, : self.nq]
        state.jacobian_com.take(active, axis=1, out=ja)
        np.matmul(2.0 * (ja.T * w.com), ja, out=hqq)
        # the gradient from the full-width rows, as build: a matrix-vector product's rounding
        # depends on where an entry falls in BLAS's blocks
        np.matmul(-2.0 * (rows.T * w.com), com_acc - state.bias_com, out=c)
        cq = c[: self.nq]
        self._hqq_base_diag += self._base_h
        cq[3:6] += (-2.0 * w.base_orientation) * (
            state.rotation_base_to_world.T @ request.angular_acceleration_base_in_world
        )
        self._hqq_diag += self._reg_h
        soles = {s: state.transform_sole_to_world[s].translation for s in SIDES}
        share = tasks.force_distribution_weights(state.position_com_in_world, soles)
        wrench_diag = self._hww
        for i, side in enumerate(SIDES):
            part = slice(6 * i, 6 * i + 6)
            if request.in_contact[side]:
                wrench_diag[part] = self._wrench_h[side] * (
                    w.wrench_regularization + w.force_distribution * share[side]
                )
            else:
                wrench_diag[part] = self._wrench_h[side] * w.wrench_regularization
                target = request.acceleration_sole_local.get(side)
                if target is not None:
                    self._foot_task(state, side, target, w.swing_foot, hqq, c)
        if relaxed:
            for side in SIDES:
                if request.in_contact[side]:
                    self._foot_task(state, side, np.zeros(6), w.relaxed_contact, hqq, c)
        hqq += 0.0  # build sums onto zeros: no negative zeros either
        c += 0.0
        self._p_src.take(self._p_index, out=self.Px)

        # l, u: the support's constant rows from a template, then this state's
        lo, up, h = self.lower, self.upper, state.nonlinear_effects
        contact = request.in_contact
        key = (*(contact[side] for side in SIDES), relaxed)
        templates = self._bounds.get(key)
        if templates is None:
            templates = self._bounds[key] = self._bounds_template(contact, relaxed)
        np.copyto(lo, templates[0])
        np.copyto(up, templates[1])
        np.negative(h[:6], out=lo[self.rows_fb])
        up[self.rows_fb] = lo[self.rows_fb]
        if not relaxed:
            damping = request.contact_damping
            for side in SIDES:
                if contact[side]:
                    rows = self.rows_acc[side]
                    np.negative(state.bias_sole_local[side], out=lo[rows])
                    if damping:  # no work when off
                        lo[rows] -= damping * state.velocity_sole_local[side]
                    up[rows] = lo[rows]
        h_leg = h.take(self.leg_v)
        np.subtract(self._neg_effort, h_leg, out=lo[self.rows_tau])
        np.subtract(wbc.leg_effort, h_leg, out=up[self.rows_tau])
        if not relaxed:  # constraints.joint_position_limits, both sides of the range at once
            q, v = state.q.take(self.leg_q), state.v.take(self.leg_v)
            hz = wbc.limit_horizon
            a_max = wbc.limit_acceleration
            r = self._range
            np.subtract(self._range_limits, q, out=r)
            r -= v * hz
            r *= 2.0
            r /= hz**2
            brake = -v / hz
            np.minimum(r[0], brake, out=r[0])
            np.maximum(r[1], brake, out=r[1])
            np.maximum(r, -a_max, out=r)  # = np.clip
            np.minimum(r, a_max, out=r)
            np.minimum(r[0], r[1], out=lo[self.rows_range])
            np.maximum(r[0], r[1], out=up[self.rows_range])

    def _bounds_template(self, contact: dict[str, bool], relaxed: bool) -> tuple[np.ndarray, np.ndarray]:
        lo, up = np.zeros(self.n_rows), np.zeros(self.n_rows)
        for side in SIDES:
            if not contact[side] or relaxed:
                lo[self.rows_acc[side]] = -INF
                up[self.rows_acc[side]] = INF
            rows = self.rows_wrench[side]
            up[rows] = INF
            up[rows.start] = self.wbc.max_normal_force if contact[side] else 0.0
        if relaxed:
            lo[self.rows_range] = -INF
            up[self.rows_range] = INF
        return lo, up

    def _foot_task(self, state, side, target, weight, hqq, c) -> None:
        rows = self._task_rows[6]
        ja = rows[:, : self.nq]
        state.jacobian_sole_local[side].take(self.active, axis=1, out=ja)
        hqq += 2.0 * (ja.T * weight) @ ja
        c += -2.0 * (rows.T * weight) @ (target - state.bias_sole_local[side])

    def check(self, state: RobotState, seed: int = 1) -> None:
        """Raise if ``fill`` and ``build`` disagree (beyond rounding) on perturbations of
        ``state``, in every support, exact and relaxed."""
        from walkctl.control.wbc.controller import WbcRequest

        wbc, model = self.wbc, self.wbc.model
        rng = np.random.default_rng(seed)
        for k in range(2):
            q = state.q.copy()
            q[7:] += rng.normal(0.0, 0.1 * k, len(q) - 7)
            probe = model.update(q, state.v + rng.normal(0.0, 0.1 * k, model.nv)) if k else state
            for support in ((True, True), (True, False), (False, True)):
                contact = dict(zip(SIDES, support, strict=True))
                swing = {s: rng.normal(size=6) for s in SIDES if not contact[s]}
                request = WbcRequest(contact, rng.normal(size=3), rng.normal(size=3), swing)
                for relaxed in (False, True):
                    objective, constraint = wbc.build(probe, request, relaxed)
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
