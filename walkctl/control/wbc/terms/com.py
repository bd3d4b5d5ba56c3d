"""The CoM acceleration task, J_com qdd + Jdot_com v = xdd_com* (world frame) [m/s^2], and the
paper's acceleration regulator on its target."""

from __future__ import annotations

import math

import numpy as np

from walkctl.constants import GRAVITY
from walkctl.control.params import ComAccelerationLimits
from walkctl.control.wbc.request import WbcRequest
from walkctl.control.wbc.terms.base import ObjectiveSink
from walkctl.robot.model import RobotState


def regulate_com_acceleration(
    acceleration: np.ndarray, friction: float, limits: ComAccelerationLimits = ComAccelerationLimits()
) -> np.ndarray:
    """The paper's acceleration regulator: threshold requests that no contact could deliver
    (horizontal beyond the friction pyramid, vertical beyond free fall or a 1 g push)."""
    out = np.array(acceleration, dtype=float)
    limit = limits.horizontal_friction_fraction * friction / math.sqrt(2.0) * GRAVITY
    horizontal = out[:2]
    norm = math.sqrt(horizontal.dot(horizontal))  # as np.linalg.norm
    if norm > limit:
        horizontal *= limit / norm
    out[2] = min(
        max(float(out[2]), -limits.downward_gravity_fraction * GRAVITY), limits.upward_gravity_fraction * GRAVITY
    )
    return out


class ComAcceleration:
    def __init__(self, weight: float, friction: float, limits: ComAccelerationLimits) -> None:
        self.weight, self.friction, self.limits = weight, friction, limits

    def write(self, state: RobotState, request: WbcRequest, relaxed: bool, sink: ObjectiveSink) -> None:
        target = regulate_com_acceleration(request.acceleration_com_in_world, self.friction, self.limits)
        sink.jacobian_rows(state.jacobian_com, target - state.bias_com, self.weight)
