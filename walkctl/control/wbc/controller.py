"""The paper's low level (Sec. II): desired Cartesian accelerations of the CoM, the feet and
the torso + the support state -> joint accelerations and contact wrenches (one QP, Eq. 4)
-> joint torques from the equations of motion (Eq. 2).

The QP's terms are listed in ``problem.py`` (one module each in ``terms/``), its parameters in
``params.py``; this module sets up the solver workspaces (OSQP or DAQP, ``params.solver``),
solves, and answers with the soft QP (slack on the stance feet's acceleration rows and the
joint-range rows; feasible by construction) when the exact QP does not solve. When the solver
gives up without a verdict (OSQP's iterations run out), a backup solver (``params.backup_solver``,
DAQP) solves the same QP cold, or certifies it infeasible (``WbcResult.backup``). An exact QP
certified infeasible and answered by the soft QP is a solved tick with slack
(``WbcResult.slack``); any other outcome is a failure (``solved`` False), whose answer is
the soft QP's, or the last good torques decayed when that fails too. ``WbcRequest``,
``WbcResult``, ``WbcParams``, ``WbcWeights`` and ``regulate_com_acceleration`` are importable
from here.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from walkctl.control.params import ComAccelerationLimits, WbcParams, WbcWeights
from walkctl.control.qp import INFEASIBLE, QPWorkspace
from walkctl.control.wbc.assembly import Assembly
from walkctl.control.wbc.problem import WbcProblem
from walkctl.control.wbc.request import WbcRequest, WbcResult
from walkctl.control.wbc.terms.base import Constraint, Objective
from walkctl.control.wbc.terms.com import regulate_com_acceleration
from walkctl.control.wbc.terms.joint_position_limits import JointPositionLimits
from walkctl.robot.model import SIDES, RobotModel, RobotState

__all__ = [
    "ComAccelerationLimits",
    "WbcParams",
    "WbcRequest",
    "WbcResult",
    "WbcWeights",
    "WholeBodyController",
    "regulate_com_acceleration",
    "wrench_column_scale",
]


def wrench_column_scale(layout, unit: float) -> np.ndarray | None:
    """A QP's variables' scale for wrenches in ``unit`` N (and N m): ``unit`` on the wrench
    columns of ``layout``, 1 on the accelerations and the slack; None (no scaling) at 1 N."""
    if unit == 1.0:
        return None
    scale = np.ones(layout.n)
    for side in SIDES:
        scale[layout.wrench(side)] = unit
    return scale


class WholeBodyController:
    def __init__(self, model: RobotModel, friction: float, params: WbcParams = WbcParams()) -> None:
        self.model = model
        self.friction = friction
        self.params = params
        self.problem = WbcProblem(model, friction, params)
        self.soft_problem = WbcProblem(model, friction, params, soft=True)
        self.layout = self.problem.layout
        self._last_good: np.ndarray | None = None
        self._failures_in_a_row = 0
        self.workspace: QPWorkspace | None = None
        self.relaxed_workspace: QPWorkspace | None = None
        self.free_range_workspace: QPWorkspace | None = None
        # the backup solver's workspaces, exact and soft (None without one)
        self.backup_workspace: QPWorkspace | None = None
        self.soft_backup_workspace: QPWorkspace | None = None
        # the joint-range rows, freed in the free-range re-solve
        (self._range_rows,) = (
            rows
            for term, rows in zip(self.problem.constraints, self.problem.constraint_rows, strict=True)
            if isinstance(term, JointPositionLimits)
        )
        self.assembly: Assembly | None = None
        self.soft_assembly: Assembly | None = None
        self._range_slack = self.soft_problem.layout.range_slack
        self._actuated_rows = np.arange(6, model.nv)
        self._neg_effort_limit = -model.effort_limit
        self._qdd_slice = self.layout.qdd
        self._wrench_slices = tuple((side, self.layout.wrench(side)) for side in SIDES)

    def build(self, state: RobotState, request: WbcRequest, relaxed: bool = False) -> tuple[Objective, Constraint]:
        """The dense QP for this tick (``WbcProblem.build``): the exact one, or (``relaxed``) the
        soft one, whose x has the joint-range slack after the wrenches."""
        return (self.soft_problem if relaxed else self.problem).build(state, request)

    def _set_up(self, state: RobotState) -> None:
        """The workspaces' fixed patterns, and the fast assembly of their values (checked against
        ``build`` on probe states, every support, exact and soft)."""
        p_mask, a_mask = self.problem.pattern(state)
        scale, soft_scale = self._column_scale(self.problem.layout), self._column_scale(self.soft_problem.layout)
        self.workspace = QPWorkspace(p_mask, a_mask, self.params.qp, self.params.solver, scale)
        if self.params.free_range_resolve:
            self.free_range_workspace = QPWorkspace(p_mask, a_mask, self.params.qp, self.params.solver, scale)
        self.assembly = Assembly(self.problem, state, *self.workspace.pattern)
        self.assembly.check(state)
        soft_p, soft_a = self.soft_problem.pattern(state)
        self.relaxed_workspace = QPWorkspace(soft_p, soft_a, self.params.qp, self.params.solver, soft_scale)
        self.soft_assembly = Assembly(self.soft_problem, state, *self.relaxed_workspace.pattern)
        self.soft_assembly.check(state)
        backup = self.params.backup_solver
        if backup != "none" and backup != self.params.solver:
            # cold solves: the backup runs on rare, scattered ticks, whose working sets are unrelated
            cold = replace(self.params.qp, warm_start=False)
            self.backup_workspace = QPWorkspace(p_mask, a_mask, cold, backup, scale)
            self.soft_backup_workspace = QPWorkspace(soft_p, soft_a, cold, backup, soft_scale)

    def _column_scale(self, layout) -> np.ndarray | None:
        return wrench_column_scale(layout, self.params.wrench_unit)

    def solve(self, state: RobotState, request: WbcRequest) -> WbcResult:
        if self.workspace is None:
            self._set_up(state)
        assembly = self.assembly
        assembly.fill(state, request)
        x = self.workspace.solve_values(assembly.Px, assembly.q, assembly.Ax, assembly.lower, assembly.upper)
        status, iterations = self.workspace.last_status, self.workspace.last_iterations
        code = self.workspace.last_code
        backup = False
        if x is None and code not in INFEASIBLE and self.backup_workspace is not None:
            # the solver gave up without a verdict: the backup solves the same QP, or certifies it
            # infeasible (then the soft QP answers, a slack tick)
            x = self._backup(self.backup_workspace, assembly)
            backup = x is not None
            code = self.backup_workspace.last_code
        solved = x is not None
        slack = None
        if x is None and self.free_range_workspace is not None:
            # first fallback (opt-in): the exact contacts, the joint-range rows dropped
            assembly.lower[self._range_rows] = -np.inf
            assembly.upper[self._range_rows] = np.inf
            x = self.free_range_workspace.solve_values(
                assembly.Px, assembly.q, assembly.Ax, assembly.lower, assembly.upper
            )
        if x is None:  # the soft QP: the same physics, slack on the contacts and the joint ranges
            soft = self.soft_assembly
            soft.fill(state, request)
            x = self.relaxed_workspace.solve_values(soft.Px, soft.q, soft.Ax, soft.lower, soft.upper)
            if x is None and self.soft_backup_workspace is not None:
                x = self._backup(self.soft_backup_workspace, soft)
                backup = x is not None
            if x is not None:
                slack = self.slack(state, request, x)
                # an infeasible exact QP is what the slack is for; a solver error stays a failure
                solved = code in INFEASIBLE
        if x is not None:
            torques = self.torques_from_solution(state, x)
            if np.isfinite(torques).all():
                np.maximum(torques, self._neg_effort_limit, out=torques)  # = np.clip
                np.minimum(torques, self.model.effort_limit, out=torques)
                self._last_good, self._failures_in_a_row = torques, 0
                qdd = np.zeros(self.model.nv)
                qdd[self.layout.active_v] = x[self._qdd_slice]
                wrenches = {side: x[part].copy() for side, part in self._wrench_slices}
                return WbcResult(torques, qdd, wrenches, solved, status, iterations, slack, backup)
        # Last fallback: the last good torques, decayed, so that a transient failure is bridged and a
        # persistent one fades out instead of holding stale torques.
        self._failures_in_a_row += 1
        if self._last_good is None:
            torques = np.zeros(len(self.model.joint_names))
        else:
            torques = self._last_good * self.params.fallback_decay**self._failures_in_a_row
        return WbcResult(torques, np.zeros(self.model.nv), {s: np.zeros(6) for s in SIDES}, False, status, iterations)

    @staticmethod
    def _backup(workspace: QPWorkspace, assembly: Assembly) -> np.ndarray | None:
        """The backup solver's answer to the QP in ``assembly`` (None if it has none)."""
        return workspace.solve_values(assembly.Px, assembly.q, assembly.Ax, assembly.lower, assembly.upper)

    def slack(self, state: RobotState, request: WbcRequest, x: np.ndarray) -> tuple[float, float]:
        """The soft QP's largest slack at its solution x: (the stance feet's acceleration rows,
        |J qdd + Jdot v + k J v| [m/s^2 or rad/s^2]; the joint-range rows, |s| [rad/s^2])."""
        contact = 0.0
        qdd = x[self._qdd_slice]
        for side in SIDES:
            if request.in_contact[side]:
                residual = state.jacobian_sole_local[side][:, self.layout.active_v] @ qdd
                residual += state.bias_sole_local[side]
                if request.contact_damping:
                    residual += request.contact_damping * state.velocity_sole_local[side]
                contact = max(contact, float(np.abs(residual).max()))
        return contact, float(np.abs(x[self._range_slack]).max(initial=0.0))

    def torques_from_solution(self, state: RobotState, x: np.ndarray) -> np.ndarray:
        """Eq. 2, actuated rows: tau = M_a qdd + h_a - J_a^T lambda (upper body: gravity and
        coupling compensation with its accelerations at zero)."""
        rows = self._actuated_rows
        tau = state.mass_matrix[6:].take(self.layout.active_v, axis=1) @ x[self._qdd_slice]
        tau += state.nonlinear_effects[6:]
        jacobians = state.jacobian_sole_local
        for side, part in self._wrench_slices:
            # J[:, rows].T as a C-ordered array, as fancy indexing gives it (BLAS rounds by layout)
            tau -= jacobians[side].T.take(rows, axis=0) @ x[part]
        return tau
