"""``controller.mode: stand``: double-support balance (the paper's Fig. 2 set-up).

Two PD regulators feed the whole-body QP: a stiff one on the CoM position (so that it stays
between the feet and the force distribution does not change) and a softer one on the torso
(floating base) orientation. Pushes are absorbed by the posture yielding: compliance comes
from the dynamics model, not from high gains.
"""

from __future__ import annotations

import time

import numpy as np

from walkctl.control.params import StandGains
from walkctl.control.regulators import orientation_pd, position_pd, yaw_rotation
from walkctl.control.types import ControlOutput
from walkctl.control.wbc.controller import WbcRequest, WholeBodyController
from walkctl.robot.model import SIDES, RobotModel, state_from_observation
from walkctl.robot.state import Observation


class StandController:
    def __init__(self, model: RobotModel, wbc: WholeBodyController, gains: StandGains = StandGains()) -> None:
        self.model = model
        self.wbc = wbc
        self.gains = gains
        self._com_target: np.ndarray | None = None
        self._torso_target: np.ndarray | None = None

    def compute(self, obs: Observation) -> ControlOutput:
        start = time.perf_counter()
        q, v = state_from_observation(obs)
        state = self.model.update(q, v)
        if self._com_target is None:  # hold the CoM above the middle of the feet at its height
            soles = [state.transform_sole_to_world[s].translation for s in SIDES]
            self._com_target = np.array([*(soles[0][:2] + soles[1][:2]) / 2, state.position_com_in_world[2]])
            self._torso_target = yaw_rotation(state.rotation_base_to_world)
        com_acc = position_pd(
            self.gains.com, state.position_com_in_world, state.velocity_com_in_world, self._com_target
        )
        torso_acc = orientation_pd(
            self.gains.torso, state.rotation_base_to_world, state.angular_velocity_base_in_world, self._torso_target
        )
        result = self.wbc.solve(state, WbcRequest(dict.fromkeys(SIDES, True), com_acc, torso_acc))
        ms = (time.perf_counter() - start) * 1e3
        return ControlOutput(
            torques=result.torques,
            wbc_ms=ms,
            qp_failed=not result.solved,
            qp_slack=result.slack if result.solved else None,
            qp_backup=result.backup,
            joint_accelerations=result.joint_accelerations,
        )
