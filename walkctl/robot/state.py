"""What the robot's sensors report: the controller's only view of the simulated robot."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Observation:
    """What the controller reads, as the paper's did: joint states and the base pose/twist.

    The base is the pelvis *link frame* (not its centre of mass). Joint arrays follow the
    order the world was built with.
    """

    time: float  # [s]
    joint_positions: np.ndarray  # [rad]
    joint_velocities: np.ndarray  # [rad/s]
    position_base_in_world: np.ndarray  # [m]
    quaternion_base_in_world_xyzw: np.ndarray
    linear_velocity_base_in_world: np.ndarray  # [m/s] of the link frame origin
    angular_velocity_base_in_world: np.ndarray  # [rad/s]
