"""The controller's view of its sensors: a complementary filter on the joint and IMU readings.

Every tick the estimate is predicted with the measured rates and corrected towards the
measured angles:

    v_hat   <- v_hat + b (v_meas - v_hat),            b = dt / (tau_v + dt)
    q_pred   = q_hat + dt v_hat                       (the base orientation: exp(w_hat dt) R_hat)
    q_hat   <- q_pred + a (q_meas - q_pred),          a = max(dt / tau_q, 1 / k)

so angle noise is averaged over about ``tau_q`` without the lag a low-pass on the angles
would add (the rates carry the motion), and rate noise is low-passed over ``tau_v``. At
start-up ``1 / k`` makes the estimate the running mean of the first readings. The base
position and linear velocity pass through (the experiment's noise is on joint states and the
IMU, as the paper's). Not in the paper, which used the readings as they came; measured
without and with this filter in docs/controller.md. ``tau_q = tau_v = 0`` passes every
reading through unchanged.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from walkctl.control.params import FilterConfig
from walkctl.robot.rotations import (
    quat_conjugate_xyzw,
    quat_from_rotation_vector,
    quat_mul_xyzw,
    rotation_vector_from_quat,
)
from walkctl.robot.state import Observation


class StateFilter:
    """Observation in, filtered observation out (same fields, same frames)."""

    def __init__(self, config: FilterConfig, timestep: float) -> None:
        self.config, self.dt = config, timestep
        self.alpha = min(1.0, timestep / config.position_tau) if config.position_tau > 0 else 1.0
        self.beta = timestep / (config.velocity_tau + timestep)
        self.enabled = config.position_tau > 0 or config.velocity_tau > 0
        self._count = 0

    def __call__(self, obs: Observation) -> Observation:
        if not self.enabled:
            return obs
        self._count += 1
        if self._count == 1:
            self.q = np.array(obs.joint_positions, float)
            self.v = np.array(obs.joint_velocities, float)
            self.quat = np.array(obs.quaternion_base_in_world_xyzw, float)
            self.quat /= np.linalg.norm(self.quat)
            self.omega = np.array(obs.angular_velocity_base_in_world, float)
        else:
            b = self.beta
            self.v += b * (obs.joint_velocities - self.v)
            self.omega += b * (obs.angular_velocity_base_in_world - self.omega)
            a = max(self.alpha, 1.0 / self._count)
            predicted = self.q + self.dt * self.v
            self.q = predicted + a * (obs.joint_positions - predicted)
            quat = quat_mul_xyzw(quat_from_rotation_vector(self.omega * self.dt), self.quat)
            error = quat_mul_xyzw(obs.quaternion_base_in_world_xyzw, quat_conjugate_xyzw(quat))
            quat = quat_mul_xyzw(quat_from_rotation_vector(a * rotation_vector_from_quat(error)), quat)
            self.quat = quat / np.linalg.norm(quat)
        return replace(
            obs,
            joint_positions=self.q.copy(),
            joint_velocities=self.v.copy(),
            quaternion_base_in_world_xyzw=self.quat.copy(),
            angular_velocity_base_in_world=self.omega.copy(),
        )


class FilteredController:
    """A controller that reads its observations through a :class:`StateFilter`."""

    def __init__(self, inner, state_filter: StateFilter) -> None:
        self.inner, self.filter = inner, state_filter

    def compute(self, obs: Observation):
        return self.inner.compute(self.filter(obs))

    def __getattr__(self, name: str):  # gains, wbc, mpc, ... of the wrapped controller
        return getattr(self.inner, name)
