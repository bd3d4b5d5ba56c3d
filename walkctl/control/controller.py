"""The controller behind one call: observation -> joint torques (Pinocchio order).

Imports neither PyBullet nor Rerun. ``build_controller`` picks the controller for the
experiment's ``controller.mode``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from walkctl.config import ControllerConfig
from walkctl.robot.model import LEG_JOINT_NAMES, SIDES, RobotModel, state_from_observation
from walkctl.robot.state import Observation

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


class StandPlaceholder:
    """PLACEHOLDER until the whole-body QP lands (issue 3): joint-space PD on the legs towards
    the nominal stance plus gravity compensation computed with Pinocchio.

    Gravity compensation in double support: the contact wrenches that hold the floating base
    (the six unactuated rows of M qdd + h = S tau + J^T lambda with qdd = 0) are taken as the
    least-norm solution; the joint torques follow from the actuated rows. No CoP, friction or
    torque-limit handling: that is the QP's job.
    """

    def __init__(self, model: RobotModel, config: ControllerConfig, nominal_q: np.ndarray) -> None:
        self.model = model
        self.config = config
        self.nominal_joint_positions = nominal_q[7:].copy()
        self.leg_mask = np.array([n in LEG_JOINT_NAMES for n in model.joint_names])
        self.kp = np.where(self.leg_mask, 600.0, 0.0)
        self.kd = np.where(self.leg_mask, 30.0, 0.0)
        self._jacobian = np.zeros((12, model.nv))

    def compute(self, obs: Observation) -> ControlOutput:
        start = time.perf_counter()
        m, d = self.model.model, self.model.data
        q, v = state_from_observation(obs)
        pin.computeJointJacobians(m, d, q)
        pin.framesForwardKinematics(m, d, q)
        gravity = pin.computeGeneralizedGravity(m, d, q)
        for i, side in enumerate(SIDES):
            self._jacobian[6 * i : 6 * i + 6] = pin.getFrameJacobian(
                m, d, self.model.sole_frame_id[side], pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
            )
        jc = self._jacobian
        wrenches = np.linalg.lstsq(jc[:, :6].T, gravity[:6], rcond=None)[0]
        tau = gravity[6:] - jc[:, 6:].T @ wrenches
        tau += self.kp * (self.nominal_joint_positions - obs.joint_positions) - self.kd * obs.joint_velocities
        np.clip(tau, -self.model.effort_limit, self.model.effort_limit, out=tau)
        ms = (time.perf_counter() - start) * 1e3
        return ControlOutput(torques=tau, wbc_ms=ms)


def build_controller(model: RobotModel, config: ControllerConfig, friction: float, timestep: float = 0.001):
    """The controller for ``config.mode``: ``stand`` (double-support balance) or ``walk``."""
    from walkctl.control.stand import StandController
    from walkctl.control.wbc.controller import WholeBodyController

    wbc = WholeBodyController(model, friction)
    if config.mode == "stand":
        return StandController(model, wbc)
    from walkctl.control.walk import WalkController

    return WalkController(model, wbc, config, timestep)
