"""The two feet's internal wrench in double support: a penalty on how far the feet's wrenches
are from the force distribution's own split of their net wrench.

In double support the tasks fix (at most) the net wrench W = G lambda that the two feet exert
about the CoM, with lambda = [lambda_left, lambda_right] (sole frames) and G = [X_left, X_right]
the maps of each sole wrench to a world-frame wrench about the CoM. The other 6 directions of
lambda (squeezing the feet together, opposite yaw torques, weight moved from one foot to the
other with foot torques that cancel its moment) are internal: they change no motion, only the
torques and the contact margins. ``force_distribution.WrenchRegularization`` prices them with
the per-foot weights D (1e-7 to 1e-5 per N^2): enough to make the optimum unique, far too
little for OSQP, whose iterations barely move along so flat a direction (the commanded torques
stopped up to ~100 N m from the exact optimum of the same QP, issue #13).

This term adds the deviation from the distribution's own split, scaled up:

    w_int / d_mean * ( lambda^T D lambda - (G lambda)^T (G D^-1 G^T)^-1 (G lambda) )

The bracket is >= 0 and is zero exactly when lambda is the D-weighted least-norm split of its
own net wrench G lambda (the split the distribution cost already picks when no constraint binds);
it does not depend on the net wrench, so it takes nothing from the tasks. Its Hessian,
2 w_int/d_mean (D - G^T (G D^-1 G^T)^-1 G), has the distribution's shape on the internal
directions and is 0 on the net ones. Forces [N] and torques [N m] are summed as D sums them.
"""

from __future__ import annotations

import numpy as np

from walkctl.control.wbc.layout import Layout
from walkctl.control.wbc.request import WbcRequest
from walkctl.control.wbc.terms.base import ObjectiveSink
from walkctl.control.wbc.terms.force_distribution import force_distribution_weights
from walkctl.robot.model import SIDES, RobotState


def wrench_to_com_map(
    rotation_sole_to_world: np.ndarray, sole_from_com_in_world: np.ndarray, out: np.ndarray | None = None
) -> np.ndarray:
    """X (6, 6): a sole-frame wrench [f, tau] at the sole centre -> the world-frame wrench
    [f, tau] about the CoM: f_w = R f, tau_w = R tau + r x (R f), r = sole - CoM. Written into
    ``out`` (6, 6; its upper-right block must be zero) if given."""
    rx, ry, rz = sole_from_com_in_world.tolist()
    cross = np.array([[0.0, -rz, ry], [rz, 0.0, -rx], [-ry, rx, 0.0]])
    X = np.zeros((6, 6)) if out is None else out
    X[:3, :3] = rotation_sole_to_world
    X[3:, 3:] = rotation_sole_to_world
    X[3:, :3] = cross @ rotation_sole_to_world
    return X


def internal_wrench_hessian(grasp: np.ndarray, diagonal: np.ndarray) -> np.ndarray:
    """D - G^T (G D^-1 G^T)^-1 G for a (6, 12) G and the positive diagonal of D (12,): the
    quadratic form of lambda's distance (in D's metric) from the D-least-norm split of G lambda."""
    g_scaled = grasp / diagonal  # G D^-1
    inner = g_scaled @ grasp.T  # G D^-1 G^T, 6 x 6, positive definite for two separate feet
    Q = -grasp.T @ np.linalg.solve(inner, grasp)
    Q.reshape(-1)[:: len(Q) + 1] += diagonal  # a view of the diagonal
    return 0.5 * (Q + Q.T)  # symmetric to rounding


class InternalWrench:
    def __init__(
        self, layout: Layout, weight: float, regularization: float, distribution: float, min_distance: float
    ) -> None:
        start, stop = layout.wrench(SIDES[0]).start, layout.wrench(SIDES[-1]).stop
        if stop - start != 6 * len(SIDES):
            raise ValueError("the internal-wrench term needs the feet's wrenches side by side in x")
        self.columns = slice(start, stop)
        self.weight = weight  # [1/N^2]
        self.regularization, self.distribution, self.min_distance = regularization, distribution, min_distance
        self._grasp = np.zeros((6, 6 * len(SIDES)))  # G, rewritten in place each double-support tick

    def write(self, state: RobotState, request: WbcRequest, relaxed: bool, sink: ObjectiveSink) -> None:
        if self.weight == 0.0 or not all(request.in_contact[side] for side in SIDES):
            return  # one foot's wrench alone has no internal part
        soles = {s: state.transform_sole_to_world[s] for s in SIDES}
        share = force_distribution_weights(
            state.position_com_in_world, {s: t.translation for s, t in soles.items()}, self.min_distance
        )
        per_foot = np.array([self.regularization + self.distribution * share[s] for s in SIDES])
        diagonal = np.repeat(per_foot, 6)  # D, as WrenchRegularization weighs each foot
        com = state.position_com_in_world
        grasp = self._grasp
        for i, s in enumerate(SIDES):
            wrench_to_com_map(soles[s].rotation, soles[s].translation - com, grasp[:, 6 * i : 6 * i + 6])
        Q = internal_wrench_hessian(grasp, diagonal) * (self.weight / per_foot.mean())
        sink.quadratic(self.columns, Q)
