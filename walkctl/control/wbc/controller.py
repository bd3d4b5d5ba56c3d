"""The paper's low level (Sec. II): desired Cartesian accelerations of the CoM, the feet and
the torso + the support state -> joint accelerations and contact wrenches (one QP, Eq. 4)
-> joint torques from the equations of motion (Eq. 2)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from walkctl.constants import GRAVITY
from walkctl.control.wbc import constraints as cons
from walkctl.control.wbc import tasks
from walkctl.control.wbc.assembly import Assembly
from walkctl.control.wbc.layout import Layout
from walkctl.control.wbc.qp import QPSettings, QPWorkspace
from walkctl.robot.model import LEG_JOINT_NAMES, SIDES, RobotModel, RobotState


@dataclass(frozen=True)
class WbcWeights:
    """Task weights: ordered so that the CoM and the swing foot dominate, the torso follows,
    and regularisation only picks among equivalent answers."""

    com: float = 100.0
    base_orientation: float = 10.0
    swing_foot: float = 100.0
    force_distribution: float = 1e-5  # per N^2, scaled per foot by the CoM's distance to it
    wrench_regularization: float = 1e-7
    acceleration_regularization: float = 1e-3
    relaxed_contact: float = 1e4  # the stance feet's no-acceleration as a task, in the relaxed re-solve


@dataclass
class WbcRequest:
    """What the high level asks for this tick."""

    in_contact: dict[str, bool]
    acceleration_com_in_world: np.ndarray  # [m/s^2]
    angular_acceleration_base_in_world: np.ndarray  # [rad/s^2]
    acceleration_sole_local: dict[str, np.ndarray] = field(default_factory=dict)  # swing feet, 6D
    # [1/s] the stance feet's contact rows become J qdd + Jdot v = -k J v: a velocity the model
    # sees at a foot the ground holds decays (docs/wbc.md); 0 is the paper's xdd = 0
    contact_damping: float = 0.0


@dataclass
class WbcResult:
    torques: np.ndarray  # (28,) model joint order [N m]
    joint_accelerations: np.ndarray  # (nv,) qdd with the upper body at 0
    wrench_sole_local: dict[str, np.ndarray]  # (6,) [N, N m] per foot
    solved: bool
    status: str
    iterations: int


def regulate_com_acceleration(acceleration: np.ndarray, friction: float) -> np.ndarray:
    """The paper's acceleration regulator: threshold requests that no contact could deliver
    (horizontal beyond the friction pyramid, vertical beyond free fall or a 1 g push)."""
    out = np.array(acceleration, dtype=float)
    limit = 0.9 * friction / math.sqrt(2.0) * GRAVITY
    horizontal = out[:2]
    norm = math.sqrt(horizontal.dot(horizontal))  # as np.linalg.norm
    if norm > limit:
        horizontal *= limit / norm
    out[2] = min(max(float(out[2]), -0.9 * GRAVITY), GRAVITY)
    return out


class WholeBodyController:
    def __init__(
        self,
        model: RobotModel,
        friction: float,
        weights: WbcWeights = WbcWeights(),
        settings: QPSettings = QPSettings(),
        fallback_decay: float = 0.95,
        min_knee_flexion: float = 0.2,
    ) -> None:
        self.model = model
        self.layout = Layout.for_model(model)
        self.friction = friction
        self.weights = weights
        self.cone = cons.contact_wrench_matrix(friction)
        self.max_normal_force = 4.0 * model.total_mass * GRAVITY
        self.leg_effort = model.effort_limit[model.leg_v_indices - 6]
        # joint range kept by the QP: the URDF's, with a margin, and the knee kept bent enough to
        # stay away from the stretched-leg singularity
        margin = 0.05
        joints = [model.joints[n] for n in LEG_JOINT_NAMES]
        self.leg_lower = np.array([j.lower + margin for j in joints])
        self.leg_upper = np.array([j.upper - margin for j in joints])
        knees = [i for i, n in enumerate(LEG_JOINT_NAMES) if n.endswith("_kny")]
        self.leg_lower[knees] = np.maximum(self.leg_lower[knees], min_knee_flexion)
        self.limit_horizon = 0.05  # [s]
        self.limit_acceleration = 400.0  # [rad/s^2]
        self.fallback_decay = fallback_decay
        self._reg_qdd = tasks.weighted(
            tasks.acceleration_regularization(self.layout), weights.acceleration_regularization
        )
        self._wrench_unit = {s: tasks.weighted(tasks.wrench_regularization(self.layout, s), 1.0) for s in SIDES}
        self._last_good: np.ndarray | None = None
        self._failures_in_a_row = 0
        self.workspace: QPWorkspace | None = None
        self.relaxed_workspace: QPWorkspace | None = None
        self._assembly: Assembly | None = None
        self._actuated_rows = np.arange(6, model.nv)
        self._neg_effort_limit = -model.effort_limit
        self._qdd_slice = self.layout.qdd
        self._wrench_slices = tuple((side, self.layout.wrench(side)) for side in SIDES)
        self._settings = settings

    # --- build (inspectable) ----------------------------------------------------------------

    def build(
        self,
        state: RobotState,
        request: WbcRequest,
        relaxed: bool = False,
    ) -> tuple[tasks.Objective, cons.Constraint]:
        """The QP for this tick. ``relaxed``: the stance feet's no-acceleration (Eq. 3) becomes a
        heavily weighted task instead of an equality; the QP is then always feasible (zero
        wrenches and any admissible torques satisfy it), at the price of a foot that may slip or
        tilt, and the joint-range rows are dropped. Used only when the exact problem has no
        solution."""
        L, w = self.layout, self.weights
        com = regulate_com_acceleration(request.acceleration_com_in_world, self.friction)
        terms = [
            tasks.weighted(tasks.com_acceleration(state, L, com), w.com),
            tasks.weighted(
                tasks.base_angular_acceleration(state, L, request.angular_acceleration_base_in_world),
                w.base_orientation,
            ),
            self._reg_qdd,
        ]
        soles = {s: state.transform_sole_to_world[s].translation for s in SIDES}
        share = tasks.force_distribution_weights(state.position_com_in_world, soles)
        for side in SIDES:
            if request.in_contact[side]:
                weight = w.wrench_regularization + w.force_distribution * share[side]
                terms.append(tasks.Objective(self._wrench_unit[side].H * weight, self._wrench_unit[side].c))
            else:
                terms.append(
                    tasks.Objective(self._wrench_unit[side].H * w.wrench_regularization, self._wrench_unit[side].c)
                )
                target = request.acceleration_sole_local.get(side)
                if target is not None:
                    terms.append(tasks.weighted(tasks.foot_acceleration(state, L, side, target), w.swing_foot))
        if relaxed:
            for side in SIDES:
                if request.in_contact[side]:
                    terms.append(
                        tasks.weighted(tasks.foot_acceleration(state, L, side, np.zeros(6)), w.relaxed_contact)
                    )
        H = terms[0].H.copy()
        c = terms[0].c.copy()
        for term in terms[1:]:
            H += term.H
            c += term.c
        constraint = cons.stack(
            [
                cons.floating_base_dynamics(state, L),
                *[
                    cons.contact_acceleration(
                        state, L, s, request.in_contact[s] and not relaxed, request.contact_damping
                    )
                    for s in SIDES
                ],
                *[cons.contact_wrench(L, s, self.cone, request.in_contact[s], self.max_normal_force) for s in SIDES],
                cons.joint_torque_limits(state, L, self.model.leg_v_indices, self.leg_effort),
                cons.joint_position_limits(
                    state,
                    L,
                    self.model.leg_v_indices,
                    self.model.leg_v_indices + 1,
                    self.leg_lower,
                    self.leg_upper,
                    self.limit_horizon,
                    self.limit_acceleration,
                ),
            ]
        )
        if relaxed:  # joint-range rows could conflict with the torque limits: free them too
            n_range = len(self.model.leg_v_indices)
            constraint.lower[-n_range:] = -np.inf
            constraint.upper[-n_range:] = np.inf
        return tasks.Objective(H, c), constraint

    def _pattern(self, state: RobotState) -> tuple[np.ndarray, np.ndarray]:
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

    def _set_up(self, state: RobotState) -> None:
        """The workspaces' fixed pattern, and the fast assembly of their values (checked against
        ``build`` on probe states, every support, exact and relaxed)."""
        p_mask, a_mask = self._pattern(state)
        self.workspace = QPWorkspace(p_mask, a_mask, self._settings)
        self.relaxed_workspace = QPWorkspace(p_mask, a_mask, self._settings)
        self._assembly = Assembly(self, state, *self.workspace.pattern)
        self._assembly.check(state)

    # --- solve ------------------------------------------------------------------------------

    def solve(self, state: RobotState, request: WbcRequest) -> WbcResult:
        if self.workspace is None:
            self._set_up(state)
        assembly = self._assembly
        assembly.fill(state, request)
        x = self.workspace.solve_values(assembly.Px, assembly.q, assembly.Ax, assembly.lower, assembly.upper)
        status, iterations = self.workspace.last_status, self.workspace.last_iterations
        solved = x is not None
        if x is None:  # first fallback: the same physics with the contacts as a heavy task
            assembly.fill(state, request, relaxed=True)
            x = self.relaxed_workspace.solve_values(
                assembly.Px, assembly.q, assembly.Ax, assembly.lower, assembly.upper
            )
        if x is not None:
            torques = self.torques_from_solution(state, x)
            if np.isfinite(torques).all():
                np.maximum(torques, self._neg_effort_limit, out=torques)  # = np.clip
                np.minimum(torques, self.model.effort_limit, out=torques)
                self._last_good, self._failures_in_a_row = torques, 0
                qdd = np.zeros(self.model.nv)
                qdd[self.layout.active_v] = x[self._qdd_slice]
                wrenches = {side: x[part].copy() for side, part in self._wrench_slices}
                return WbcResult(torques, qdd, wrenches, solved, status, iterations)
        # Last fallback: the last good torques, decayed, so that a transient failure is bridged and a
        # persistent one fades out instead of holding stale torques.
        self._failures_in_a_row += 1
        if self._last_good is None:
            torques = np.zeros(len(self.model.joint_names))
        else:
            torques = self._last_good * self.fallback_decay**self._failures_in_a_row
        return WbcResult(torques, np.zeros(self.model.nv), {s: np.zeros(6) for s in SIDES}, False, status, iterations)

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
