"""The whole-body QP (paper Sec. II, Eq. 4) as two lists of terms, and its readable dense build.

``WbcProblem.tasks`` and ``WbcProblem.constraints`` are the only place that says which terms
the QP has, in which order; ``build`` sums and stacks them as dense matrices (the reference,
for the sparsity pattern, the tests and inspection) and ``assembly.Assembly`` writes the same
terms' numbers into OSQP's value arrays every tick.
"""

from __future__ import annotations

import numpy as np

from walkctl.constants import GRAVITY
from walkctl.control.params import WbcParams
from walkctl.control.wbc.layout import Layout
from walkctl.control.wbc.request import WbcRequest
from walkctl.control.wbc.terms.acceleration_regularization import AccelerationRegularization
from walkctl.control.wbc.terms.base import Constraint, ConstraintTerm, Objective, Task, TaskRows, weighted
from walkctl.control.wbc.terms.base_orientation import BaseOrientation
from walkctl.control.wbc.terms.com import ComAcceleration
from walkctl.control.wbc.terms.contact_acceleration import ContactAcceleration
from walkctl.control.wbc.terms.contact_wrench import ContactWrench
from walkctl.control.wbc.terms.floating_base_dynamics import FloatingBaseDynamics
from walkctl.control.wbc.terms.force_distribution import WrenchRegularization
from walkctl.control.wbc.terms.internal_wrench import InternalWrench
from walkctl.control.wbc.terms.joint_position_limits import JointPositionLimits
from walkctl.control.wbc.terms.joint_torque_limits import JointTorqueLimits
from walkctl.control.wbc.terms.range_slack import RangeSlack
from walkctl.control.wbc.terms.relaxed_contact import RelaxedContact
from walkctl.control.wbc.terms.swing_foot import SwingFoot
from walkctl.robot.model import SIDES, RobotModel, RobotState


class DenseObjective:
    """An ``ObjectiveSink`` that sums each block's dense H = 2 A^T W A, c = -2 A^T W b; ``blocks``
    keeps every (rows, weight) stated, for inspection."""

    def __init__(self, layout: Layout) -> None:
        self.layout = layout
        self.H = np.zeros((layout.n, layout.n))
        self.c = np.zeros(layout.n)
        self.blocks: list[tuple[TaskRows, float]] = []

    def jacobian_rows(self, jacobian: np.ndarray, target: np.ndarray, weight: float) -> None:
        A = np.zeros((len(target), self.layout.n))
        A[:, self.layout.qdd] = jacobian[:, self.layout.active_v]
        self._add(TaskRows(A, target), weight)

    def diagonal_rows(self, columns: slice, target: np.ndarray | None, weight: float) -> None:
        k = columns.stop - columns.start
        A = np.zeros((k, self.layout.n))
        A[:, columns] = np.eye(k)
        self._add(TaskRows(A, np.zeros(k) if target is None else target), weight)

    def quadratic(self, columns: slice, Q: np.ndarray) -> None:
        self.H[columns, columns] += 2.0 * Q

    def _add(self, rows: TaskRows, weight: float) -> None:
        self.blocks.append((rows, weight))
        objective = weighted(rows, weight)
        self.H += objective.H
        self.c += objective.c


class WbcProblem:
    """The exact QP (``soft`` False) or the soft one (``soft`` True: the relaxed form, with the
    joint-range rows' slack as variables; feasible by construction, ``build``)."""

    def __init__(self, model: RobotModel, friction: float, params: WbcParams, soft: bool = False) -> None:
        self.model = model
        self.soft = soft
        self.layout = layout = Layout.for_model(model, range_slack=soft)
        w = params.weights
        self.tasks: list[Task] = [
            ComAcceleration(w.com, friction, params.com_acceleration_limits),
            BaseOrientation(w.base_orientation),
            AccelerationRegularization(layout, w.acceleration_regularization),
            WrenchRegularization(
                layout, w.wrench_regularization, w.force_distribution, params.force_distribution_min_distance
            ),
            InternalWrench(
                layout,
                w.internal_wrench,
                w.wrench_regularization,
                w.force_distribution,
                params.force_distribution_min_distance,
            ),
            SwingFoot(w.swing_foot),
            RelaxedContact(w.relaxed_contact),
            RangeSlack(layout, w.joint_range_slack),
        ]
        max_normal_force = params.max_normal_force_factor * model.total_mass * GRAVITY
        self.constraints: list[ConstraintTerm] = [
            FloatingBaseDynamics(layout),
            *[ContactAcceleration(layout, side) for side in SIDES],
            *[ContactWrench(layout, side, friction, max_normal_force, params.cop_margin) for side in SIDES],
            JointTorqueLimits(model, layout),
            JointPositionLimits(
                model,
                layout,
                params.joint_range_margin,
                params.min_knee_flexion,
                params.limit_horizon,
                params.limit_acceleration,
            ),
        ]
        starts = np.cumsum([0, *(term.n_rows for term in self.constraints)])
        self.constraint_rows = [slice(int(a), int(b)) for a, b in zip(starts[:-1], starts[1:], strict=True)]
        self.n_rows = int(starts[-1])

    def objective(self, state: RobotState, request: WbcRequest, relaxed: bool | None = None) -> DenseObjective:
        relaxed = self.soft if relaxed is None else relaxed
        sink = DenseObjective(self.layout)
        for task in self.tasks:
            task.write(state, request, relaxed, sink)
        return sink

    def constraint_matrix(self, state: RobotState) -> np.ndarray:
        return np.vstack([term.matrix(state) for term in self.constraints])

    def build(
        self, state: RobotState, request: WbcRequest, relaxed: bool | None = None
    ) -> tuple[Objective, Constraint]:
        """The QP for this tick, in the problem's form unless ``relaxed`` says otherwise.
        ``relaxed`` (the soft QP's form): the stance feet's no-acceleration (Eq. 3) becomes a
        heavily weighted task instead of an equality (its residual is the contacts' slack), and
        the joint-range rows take slack variables (soft problem) or are dropped (exact layout).
        With the slack the QP is feasible by construction: the free fall (zero wrenches,
        qdd = M^-1 (S tau - h) for any admissible tau) satisfies the dynamics, the contact
        wrench rows and the torque limits, and the slack takes up the joint ranges. Used only
        when the exact problem has no solution."""
        relaxed = self.soft if relaxed is None else relaxed
        objective = self.objective(state, request, relaxed)
        lower, upper = np.zeros(self.n_rows), np.zeros(self.n_rows)
        for term, rows in zip(self.constraints, self.constraint_rows, strict=True):
            term.constant_bounds(request.in_contact, relaxed, lower[rows], upper[rows])
            term.bounds(state, request, relaxed, lower[rows], upper[rows])
        return Objective(objective.H, objective.c), Constraint(self.constraint_matrix(state), lower, upper)

    def pattern(self, state: RobotState) -> tuple[np.ndarray, np.ndarray]:
        """Fixed sparsity: every entry that is nonzero in some state and support (structural
        zeros, e.g. the left foot's Jacobian on the right leg, stay out)."""
        rng = np.random.default_rng(0)
        p_mask = np.zeros((self.layout.n, self.layout.n), bool)
        a_mask = None
        for _ in range(3):
            q = state.q.copy()
            q[7:] += rng.normal(0.0, 0.3, len(q) - 7)
            probe = self.model.update(q, rng.normal(size=self.model.nv))
            for left, right in ((True, True), (True, False), (False, True)):
                swing = {s: np.ones(6) for s, c in zip(SIDES, (left, right), strict=True) if not c}
                obj, con = self.build(probe, WbcRequest({"left": left, "right": right}, np.ones(3), np.ones(3), swing))
                p_mask |= obj.H != 0
                a_mask = con.G != 0 if a_mask is None else a_mask | (con.G != 0)
        return p_mask, a_mask
