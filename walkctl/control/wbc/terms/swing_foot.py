"""The swing foot task, J_foot qdd + Jdot_foot v = xdd_foot*: the 6D classical acceleration of
each foot not in contact that has a target, in its sole frame."""

from __future__ import annotations

from walkctl.control.wbc.request import WbcRequest
from walkctl.control.wbc.terms.base import ObjectiveSink
from walkctl.robot.model import SIDES, RobotState


class SwingFoot:
    def __init__(self, weight: float) -> None:
        self.weight = weight

    def write(self, state: RobotState, request: WbcRequest, relaxed: bool, sink: ObjectiveSink) -> None:
        for side in SIDES:
            if request.in_contact[side]:
                continue
            target = request.acceleration_sole_local.get(side)
            if target is not None:
                sink.jacobian_rows(state.jacobian_sole_local[side], target - state.bias_sole_local[side], self.weight)
