"""PD regulators that turn targets into the task accelerations the whole-body QP takes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin


@dataclass(frozen=True)
class PDGains:
    kp: float  # [1/s^2]
    kd: float  # [1/s]

    @classmethod
    def critical(cls, kp: float, damping_ratio: float = 1.0) -> PDGains:
        return cls(kp, 2.0 * damping_ratio * float(np.sqrt(kp)))


def position_pd(gains: PDGains, position: np.ndarray, velocity: np.ndarray, target: np.ndarray,
                target_velocity: np.ndarray | None = None, feedforward: np.ndarray | None = None) -> np.ndarray:
    """xdd = xdd_ff + kp (x* - x) + kd (xd* - xd)."""
    acc = gains.kp * (target - position) - gains.kd * velocity
    if target_velocity is not None:
        acc += gains.kd * target_velocity
    if feedforward is not None:
        acc += feedforward
    return acc


def orientation_pd(gains: PDGains, rotation: np.ndarray, angular_velocity: np.ndarray, target: np.ndarray,
                   ) -> np.ndarray:
    """omega-dot (world frame) from the rotation error log(R* R^T) and the angular velocity."""
    error = pin.log3(target @ rotation.T)
    return gains.kp * error - gains.kd * angular_velocity


def yaw_rotation(rotation: np.ndarray) -> np.ndarray:
    """The heading part of a rotation (rotation about world z only)."""
    yaw = float(np.arctan2(rotation[1, 0], rotation[0, 0]))
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
