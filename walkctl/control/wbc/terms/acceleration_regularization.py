"""A small ||qdd||^2 on the base and leg accelerations: picks among equivalent answers."""

from __future__ import annotations

from walkctl.control.wbc.layout import Layout
from walkctl.control.wbc.request import WbcRequest
from walkctl.control.wbc.terms.base import ObjectiveSink
from walkctl.robot.model import RobotState


class AccelerationRegularization:
    def __init__(self, layout: Layout, weight: float) -> None:
        self.columns, self.weight = layout.qdd, weight

    def write(self, state: RobotState, request: WbcRequest, relaxed: bool, sink: ObjectiveSink) -> None:
        sink.diagonal_rows(self.columns, None, self.weight)
