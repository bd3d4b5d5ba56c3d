"""Eq. 2, the 12 leg rows: tau_legs = M_l qdd + h_l - J_l^T lambda, affine in x, within the
URDF effort limits: -tau_max <= M_l qdd + h_l - J_l^T lambda <= tau_max."""

from __future__ import annotations

import numpy as np

from walkctl.control.wbc.layout import Layout
from walkctl.control.wbc.request import WbcRequest
from walkctl.control.wbc.terms.floating_base_dynamics import eom_rows
from walkctl.robot.model import RobotModel, RobotState


class JointTorqueLimits:
    def __init__(self, model: RobotModel, layout: Layout) -> None:
        self.layout = layout
        self._leg_v = model.leg_v_indices
        self.n_rows = len(self._leg_v)
        self.effort = model.effort_limit[model.leg_v_indices - 6]  # [N m]
        self._neg_effort = -self.effort

    def matrix(self, state: RobotState) -> np.ndarray:
        return eom_rows(state, self.layout, self._leg_v)

    def constant_bounds(self, in_contact: dict[str, bool], relaxed: bool, lower: np.ndarray, upper: np.ndarray) -> None:
        pass

    def bounds(
        self, state: RobotState, request: WbcRequest, relaxed: bool, lower: np.ndarray, upper: np.ndarray
    ) -> None:
        h_leg = state.nonlinear_effects.take(self._leg_v)
        np.subtract(self._neg_effort, h_leg, out=lower)
        np.subtract(self.effort, h_leg, out=upper)
