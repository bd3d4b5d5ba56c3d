"""PD regulators that turn targets into the task accelerations the whole-body QP takes."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from walkctl.control.params import PDGains, SpeedGains
from walkctl.robot.rotations import yaw_matrix, yaw_of_rotation


def position_pd(
    gains: PDGains,
    position: np.ndarray,
    velocity: np.ndarray,
    target: np.ndarray,
    target_velocity: np.ndarray | None = None,
    feedforward: np.ndarray | None = None,
) -> np.ndarray:
    """xdd = xdd_ff + kp (x* - x) + kd (xd* - xd)."""
    acc = gains.kp * (target - position) - gains.kd * velocity
    if target_velocity is not None:
        acc += gains.kd * target_velocity
    if feedforward is not None:
        acc += feedforward
    return acc


def orientation_pd(
    gains: PDGains,
    rotation: np.ndarray,
    angular_velocity: np.ndarray,
    target: np.ndarray,
    target_angular_velocity: np.ndarray | None = None,
) -> np.ndarray:
    """omega-dot (world frame) from the rotation error log(R* R^T) and the angular velocity
    (against ``target_angular_velocity``, world, if given)."""
    error = pin.log3(target @ rotation.T)
    if target_angular_velocity is not None:
        return gains.kp * error - gains.kd * (angular_velocity - target_angular_velocity)
    return gains.kp * error - gains.kd * angular_velocity


def yaw_rotation(rotation: np.ndarray) -> np.ndarray:
    """The heading part of a rotation (rotation about world z only)."""
    return yaw_matrix(yaw_of_rotation(rotation))


@dataclass
class SpeedRegulator:
    """The regulator on the average velocity above the MPC (Sec. III-B): it corrects biased
    errors by offsetting the v_ref the MPC tracks. Updated once per step from the CoM
    displacement over that step. The paper's PD, plus an integral term (the measured robot
    walks systematically slower than the LIPM predicts, a bias a PD only reduces); with
    ``position_feedback`` (Fig. 6) also a P term on x(t) = x_0 + v_ref t.
    """

    v_ref: np.ndarray  # commanded average velocity [m/s]
    gains: SpeedGains = SpeedGains()
    position_feedback: bool = False

    def __post_init__(self) -> None:
        self.v_ref = np.asarray(self.v_ref, float)
        self._previous_error = np.zeros(2)
        self._offset = np.zeros(2)
        self._integral = np.zeros(2)
        self._start: tuple[float, np.ndarray] | None = None

    def reset(self, time: float, position_com_xy: np.ndarray) -> None:
        self._start = (time, np.asarray(position_com_xy, float).copy())

    def update(
        self, time: float, position_com_xy: np.ndarray, measured_average_velocity: np.ndarray, step_period: float
    ) -> None:
        g = self.gains
        error = self.v_ref - measured_average_velocity
        self._integral = np.clip(
            self._integral + error * step_period, -g.limit / max(g.ki, 1e-9), g.limit / max(g.ki, 1e-9)
        )
        offset = g.kp * error + g.kd * (error - self._previous_error) / step_period + g.ki * self._integral
        self._previous_error = error
        if self.position_feedback and self._start is not None:
            t0, x0 = self._start
            target = x0 + self.v_ref * (time - t0)
            offset = offset + g.position_gain * (target - position_com_xy)
        self._offset = np.clip(offset, -g.limit, g.limit)

    @property
    def command(self) -> np.ndarray:
        """The v_ref the MPC sees."""
        return self.v_ref + self._offset
