"""Eq. 3 for a stance foot, J qdd + Jdot v = -k J v (6D, sole frame), k =
``WbcRequest.contact_damping``: xdd = 0 when the measured foot is still (k = 0 is the paper's),
and any velocity the model sees at a foot that the ground holds (an error of the model or the
sensors) decays instead of drifting the posture. Free (infinite bounds, same pattern) in swing
and in the relaxed form (``relaxed_contact.py`` then makes it a task)."""

from __future__ import annotations

import numpy as np

from walkctl.control.wbc.layout import Layout
from walkctl.control.wbc.request import WbcRequest
from walkctl.robot.model import RobotState

INF = np.inf


class ContactAcceleration:
    n_rows = 6

    def __init__(self, layout: Layout, side: str) -> None:
        self.layout, self.side = layout, side

    def matrix(self, state: RobotState) -> np.ndarray:
        G = np.zeros((6, self.layout.n))
        G[:, self.layout.qdd] = state.jacobian_sole_local[self.side][:, self.layout.active_v]
        return G

    def constant_bounds(self, in_contact: dict[str, bool], relaxed: bool, lower: np.ndarray, upper: np.ndarray) -> None:
        if relaxed or not in_contact[self.side]:
            lower[:] = -INF
            upper[:] = INF

    def bounds(
        self, state: RobotState, request: WbcRequest, relaxed: bool, lower: np.ndarray, upper: np.ndarray
    ) -> None:
        if relaxed or not request.in_contact[self.side]:
            return
        np.negative(state.bias_sole_local[self.side], out=lower)
        damping = request.contact_damping
        if damping:  # no work when off
            lower -= damping * state.velocity_sole_local[self.side]
        upper[:] = lower
