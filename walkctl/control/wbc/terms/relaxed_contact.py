"""In the soft QP only (the relaxed form): each stance foot's no-acceleration (Eq. 3) as a heavily
weighted task, J qdd + Jdot v = 0, instead of an equality (``contact_acceleration.py`` frees
its rows in that form)."""

from __future__ import annotations

import numpy as np

from walkctl.control.wbc.request import WbcRequest
from walkctl.control.wbc.terms.base import ObjectiveSink
from walkctl.robot.model import SIDES, RobotState


class RelaxedContact:
    def __init__(self, weight: float) -> None:
        self.weight = weight

    def write(self, state: RobotState, request: WbcRequest, relaxed: bool, sink: ObjectiveSink) -> None:
        if not relaxed:
            return
        for side in SIDES:
            if request.in_contact[side]:
                sink.jacobian_rows(
                    state.jacobian_sole_local[side], np.zeros(6) - state.bias_sole_local[side], self.weight
                )
