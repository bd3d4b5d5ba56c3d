"""Eq. 2, the 6 unactuated (floating-base) rows, as equalities: M_b qdd + h_b = J_b^T lambda.

Eq. 2 is M(q) qdd + h(q, v) = S tau + J_c^T lambda with qdd_upper = 0 (upper-body accelerations
are not variables); ``eom_rows`` gives any of its rows as G x + h_r (= S tau for that row)."""

from __future__ import annotations

import numpy as np

from walkctl.control.wbc.layout import Layout
from walkctl.control.wbc.request import WbcRequest
from walkctl.robot.model import SIDES, RobotState


def eom_rows(state: RobotState, layout: Layout, rows: np.ndarray) -> np.ndarray:
    """G of rows r of  M qdd + h - J_c^T lambda  (its value is G x + h_r)."""
    G = np.empty((len(rows), layout.n))
    G[:, layout.qdd] = state.mass_matrix.take(rows, axis=0).take(layout.active_v, axis=1)
    for side in SIDES:
        G[:, layout.wrench(side)] = -state.jacobian_sole_local[side].take(rows, axis=1).T
    G[:, layout.range_slack] = 0.0  # the soft QP's slack is not in the dynamics
    return G


class FloatingBaseDynamics:
    n_rows = 6

    def __init__(self, layout: Layout) -> None:
        self.layout = layout
        self._rows = np.arange(6)

    def matrix(self, state: RobotState) -> np.ndarray:
        return eom_rows(state, self.layout, self._rows)

    def constant_bounds(self, in_contact: dict[str, bool], relaxed: bool, lower: np.ndarray, upper: np.ndarray) -> None:
        pass

    def bounds(
        self, state: RobotState, request: WbcRequest, relaxed: bool, lower: np.ndarray, upper: np.ndarray
    ) -> None:
        np.negative(state.nonlinear_effects[:6], out=lower)
        upper[:] = lower
