"""The torso (floating base) angular acceleration task, the paper's q_o-ddot. In Pinocchio's
base frame it is qdd[3:6] = R^T omega-dot (no bias term for the base's own frame)."""

from __future__ import annotations

from walkctl.control.wbc.request import WbcRequest
from walkctl.control.wbc.terms.base import ObjectiveSink
from walkctl.robot.model import RobotState

_BASE_ANGULAR = slice(3, 6)  # the base's angular accelerations in x


class BaseOrientation:
    def __init__(self, weight: float) -> None:
        self.weight = weight

    def write(self, state: RobotState, request: WbcRequest, relaxed: bool, sink: ObjectiveSink) -> None:
        target = state.rotation_base_to_world.T @ request.angular_acceleration_base_in_world
        sink.diagonal_rows(_BASE_ANGULAR, target, self.weight)
