"""In the soft QP only: w ||s||^2 on the joint-range rows' slack s [rad/s^2]
(``joint_position_limits.py``), so the rows give way only as far as the other rows force them."""

from __future__ import annotations

from walkctl.control.wbc.layout import Layout
from walkctl.control.wbc.request import WbcRequest
from walkctl.control.wbc.terms.base import ObjectiveSink
from walkctl.robot.model import RobotState


class RangeSlack:
    def __init__(self, layout: Layout, weight: float) -> None:
        self.columns, self.weight = layout.range_slack, weight

    def write(self, state: RobotState, request: WbcRequest, relaxed: bool, sink: ObjectiveSink) -> None:
        if self.columns.stop > self.columns.start:
            sink.diagonal_rows(self.columns, None, self.weight)
