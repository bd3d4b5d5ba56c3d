"""The ground under the feet, as the walking controller senses it.

The robot has no map of the terrain: a stance sole held flat on the ground lies in the
ground's plane, so the sole's attitude, sampled while the sole is still, is the ground's tilt
there. :class:`GroundEstimator` low-passes that tilt into the ground normal the next footsteps
are planned on; :class:`Footprint` averages a stance sole's settled poses into the footprint
the same foot's next swing lands relative to (docs/controller.md, "Uneven ground").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from walkctl.control.params import WalkGains
from walkctl.robot.model import RobotState


def plane_heights(origin: np.ndarray, normal: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Heights [m] at the points ``xy`` (..., 2) of the plane through ``origin`` with ``normal``."""
    return origin[2] - (xy - origin[:2]) @ normal[:2] / normal[2]


@dataclass
class Footprint:
    """Where a stance sole stood: the sums of its settled centres and (bounded) normals, in
    world, over the ticks it was sampled still. Their means are the foot's footprint."""

    sole_sum: np.ndarray = field(default_factory=lambda: np.zeros(3))
    normal_sum: np.ndarray = field(default_factory=lambda: np.zeros(3))
    count: int = 0

    def add(self, sole_in_world: np.ndarray, normal_in_world: np.ndarray) -> None:
        self.sole_sum += sole_in_world
        self.normal_sum += normal_in_world
        self.count += 1

    def mean(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(centre, unit normal) in world, or None if the sole was never sampled still."""
        if self.count == 0:
            return None
        return self.sole_sum / self.count, self.normal_sum / np.linalg.norm(self.normal_sum)


class GroundEstimator:
    """The ground's normal (world) from the settled stance sole, and the planes the swing foot
    lands on. Horizontal, and never updated, with ``follow_ground`` off."""

    def __init__(self, gains: WalkGains, timestep: float) -> None:
        self.gains, self.dt = gains, timestep
        self.normal = np.array([0.0, 0.0, 1.0])  # world; from the last settled stance sole

    def sample(self, state: RobotState, stance: str) -> np.ndarray | None:
        """Follow the ground's tilt as the stance sole sees it, while the sole turns slower than
        ``ground_still_rate`` (a foot landing on its edge or tipping on it is not taken for the
        ground); low-passed over ``ground_tau`` and bounded by ``max_ground_tilt``. Returns the
        sampled (bounded) normal, None if the sole was not still or following is off."""
        g = self.gains
        if not g.follow_ground:
            return None
        omega = state.velocity_sole_local[stance][3:]
        if float(omega @ omega) > g.ground_still_rate**2:
            return None
        normal = state.transform_sole_to_world[stance].rotation[:, 2]
        tilt = float(np.arccos(min(normal[2], 1.0)))
        if tilt > g.max_ground_tilt:
            horizontal = normal[:2] / np.linalg.norm(normal[:2])
            normal = np.array([*(np.sin(g.max_ground_tilt) * horizontal), np.cos(g.max_ground_tilt)])
        estimate = self.normal + min(1.0, self.dt / g.ground_tau) * (normal - self.normal)
        self.normal = estimate / math.sqrt(estimate.dot(estimate))  # np.linalg.norm's own sum
        return normal

    def stance_plane(self, state: RobotState, stance: str) -> tuple[np.ndarray, np.ndarray]:
        """The ground under the next footsteps: (a point, unit normal) in world, the plane of
        the estimated normal through the stance sole's centre."""
        return state.transform_sole_to_world[stance].translation, self.normal

    def landing_plane(
        self, state: RobotState, stance: str, footprint: tuple[np.ndarray, np.ndarray]
    ) -> tuple[np.ndarray, np.ndarray]:
        """The ground the swing foot lands on at P[1]: (a point, unit normal) in world.

        With ``own_footprint`` (and ``follow_ground``), the plane of the swing foot's own last
        ``footprint``: P[1] lies one stride ahead of it on the same foot's track, while the
        stance sole is a foot's width aside, and on curved ground a plane's miss grows with the
        square of the distance (measured in docs/results.md, rough terrain). On a plane both
        are the same plane. Otherwise the stance plane."""
        if self.gains.follow_ground and self.gains.own_footprint:
            return footprint
        return self.stance_plane(state, stance)
