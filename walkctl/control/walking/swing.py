"""The swing foot: its arc reference and PD, its stiffness schedule, its landing attitude, and
the early touchdown.

Expressed as the 6D acceleration of the sole (in the sole frame) the whole-body QP tracks.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from walkctl.control.params import PDGains, WalkGains
from walkctl.control.regulators import orientation_pd, position_pd
from walkctl.control.swing import SwingArc, minimum_jerk
from walkctl.robot.model import RobotState


def landing_rotation(heading: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Sole to world at touchdown: flat on the plane of ``normal``, along ``heading``'s x."""
    x = heading[:, 0] - normal * float(heading[:, 0] @ normal)
    x /= math.sqrt(x.dot(x))  # np.linalg.norm's own sum, without its checks
    rotation = np.empty((3, 3))
    rotation[:, 0], rotation[:, 2] = x, normal
    # normal x x written out: np.cross costs ~20x more on 3-vectors (same products and
    # differences, bitwise equal)
    rotation[:, 1] = (
        normal[1] * x[2] - normal[2] * x[1],
        normal[2] * x[0] - normal[0] * x[2],
        normal[0] * x[1] - normal[1] * x[0],
    )
    return rotation


class SwingFootControl:
    """One swing foot's task acceleration, and whether it has already landed."""

    def __init__(self, gains: WalkGains) -> None:
        self.gains = gains

    def has_landed(self, state: RobotState, side: str, arc: SwingArc, time_in_step: float, height: float) -> bool:
        """An early touchdown: late in the swing (after ``early_contact_after`` of it), the sole
        is held ``early_contact`` above its arc's ``height`` and no longer descends faster than
        ``early_contact_speed``: the ground holds it up."""
        g = self.gains
        transform = state.transform_sole_to_world[side]
        return (
            g.early_contact > 0
            and time_in_step > g.early_contact_after * arc.duration
            and transform.translation[2] - height > g.early_contact
            and float(transform.rotation[2] @ state.velocity_sole_local[side][:3]) > -g.early_contact_speed
        )

    def position_gains(self, fraction: float) -> PDGains:
        """Critically damped position gains at ``fraction`` (0-1) of the swing: the stiffness
        grows by a minimum-jerk blend from ``swing_position_liftoff_kp`` to
        ``swing_position.kp``. Soft at lift-off, where a stiff foot loop with a sensing delay
        shakes the stance foot loose; stiff at touchdown, where the landing place matters
        (docs/controller.md, "Swing")."""
        g = self.gains
        kp = g.swing_position_liftoff_kp + (g.swing_position.kp - g.swing_position_liftoff_kp) * minimum_jerk(fraction)
        return PDGains.critical(kp)

    def acceleration(
        self,
        state: RobotState,
        side: str,
        arc: SwingArc,
        time_in_step: float,
        reference: tuple[np.ndarray, np.ndarray, np.ndarray],
        rotation_at_liftoff: np.ndarray,
        rotation_at_touchdown: np.ndarray,
    ) -> np.ndarray:
        """The sole's 6D acceleration (linear, angular; sole frame): a PD on the arc's
        ``reference`` (position, velocity, feed-forward acceleration; world), and on an attitude
        turning from the lift-off one to the touchdown one over the arc's planar part (a foot
        flat on a slope is not turned level into the slope)."""
        position, velocity, feedforward = reference
        transform = state.transform_sole_to_world[side]
        rotation = transform.rotation
        twist_local = state.velocity_sole_local[side]
        velocity_world = rotation @ twist_local[:3]
        omega_world = rotation @ twist_local[3:]
        fraction = min(time_in_step / arc.duration, 1.0)
        linear = position_pd(
            self.position_gains(fraction), transform.translation, velocity_world, position, velocity, feedforward
        )
        start, end = rotation_at_liftoff, rotation_at_touchdown
        s = min(time_in_step / (arc.duration * arc.planar_share), 1.0)
        target = start @ pin.exp3(minimum_jerk(s) * pin.log3(start.T @ end))
        angular = orientation_pd(self.gains.swing_orientation, rotation, omega_world, target)
        out = np.empty(6)  # [linear, angular] in the sole frame, as np.concatenate of the two
        out[:3] = rotation.T @ linear
        out[3:] = rotation.T @ angular
        return out
