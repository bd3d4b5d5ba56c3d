"""The controller behind one call: observation -> joint torques (Pinocchio order).

Imports neither PyBullet nor Rerun. ``build_controller`` picks the controller for the
experiment's ``controller.mode``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from walkctl.config import ControllerConfig
from walkctl.robot.model import RobotModel

#: Upper-body joints are held still by the robot's on-board joint servo (the paper's Eq. 1
#: PID with fixed q_des); the controller adds gravity compensation. name prefix -> (kp, kd).
UPPER_BODY_SERVO_GAINS = {
    "back_": (3000.0, 60.0),
    "neck_": (20.0, 0.5),
    "_arm_sh": (400.0, 8.0),
    "_arm_el": (200.0, 4.0),
    "_arm_wr": (50.0, 1.0),
}


def upper_body_servo_gains(joint_names: list[str]) -> dict[str, tuple[float, float]]:
    out = {}
    for name in joint_names:
        for key, gains in UPPER_BODY_SERVO_GAINS.items():
            if key in name:
                out[name] = gains
    return out


@dataclass
class ControlOutput:
    """One tick's result. Torques are in the model's joint order [N m]."""

    torques: np.ndarray
    mpc_ms: float = 0.0
    wbc_ms: float = 0.0
    qp_failed: bool = False
    v_ref: np.ndarray = field(default_factory=lambda: np.zeros(2))
    planned_footsteps_in_world: np.ndarray | None = None
    swing_arc: object | None = None  # a SwingArc (points computed only when recorded)
    touchdown: tuple[str, np.ndarray] | None = None  # (side, sole position) when a foot lands this tick


def build_controller(model: RobotModel, config: ControllerConfig, friction: float, timestep: float = 0.001):
    """The controller for ``config.mode``: ``stand`` (double-support balance) or ``walk``,
    reading its observations through the state filter (``config.state_filter``)."""
    from walkctl.control.estimator import FilterConfig, FilteredController, StateFilter
    from walkctl.control.stand import StandController
    from walkctl.control.wbc.controller import WholeBodyController

    wbc = WholeBodyController(model, friction)
    if config.mode == "stand":
        inner = StandController(model, wbc)
    else:
        from walkctl.control.walk import WalkController

        inner = WalkController(model, wbc, config, timestep)
    state_filter = StateFilter(
        FilterConfig(config.state_filter.position_tau, config.state_filter.velocity_tau), timestep
    )
    return FilteredController(inner, state_filter) if state_filter.enabled else inner
