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

``rate_prediction`` predicts the rates with the whole-body QP's commanded accelerations
before each correction (``v_pred = v_hat + dt qdd_cmd``, the base rate's part turned to the
world frame), so a longer ``tau_v`` averages rate noise without lagging the motion the
controller commands; only the gap between commanded and real accelerations (impacts, model
error) is low-passed. The accelerations used are those of the tick the reading comes from
(``latency`` ticks before the last, when a latency is set).

``latency`` > 0 adds a prediction after the filter (:class:`StatePredictor`): the estimate,
``latency`` old, is integrated forward over it with the whole-body QP's accelerations of the
last ``latency`` ticks, the motion the controller's own torques were computed to produce. A
latency the controller knows (a robot's timestamps give it) is then mostly undone; the error
left is the gap between the commanded and the real accelerations over that time.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import replace

import numpy as np
import pinocchio as pin

from walkctl.control.params import FilterConfig
from walkctl.robot.model import rotation_from_quaternion_xyzw, state_from_observation
from walkctl.robot.rotations import (
    quat_conjugate_xyzw,
    quat_from_rotation_vector,
    quat_mul_xyzw,
    rotation_vector_from_quat,
)
from walkctl.robot.state import Observation


class AccelerationHistory:
    """The last ``length`` ticks' commanded accelerations (Pinocchio v order), oldest first. A
    tick the QP did not answer (all zeros from the whole-body controller's last fallback)
    repeats the last answered tick's, a better guess of the motion than none."""

    def __init__(self, length: int) -> None:
        self._qdd: deque[np.ndarray] = deque(maxlen=max(length, 1))

    def record(self, qdd: np.ndarray | None) -> None:
        if qdd is None:
            return
        if self._qdd and not qdd.any():
            qdd = self._qdd[-1]
        self._qdd.append(qdd)

    @property
    def full(self) -> bool:
        return len(self._qdd) == self._qdd.maxlen

    def oldest(self) -> np.ndarray:
        return self._qdd[0]

    def __iter__(self):
        return iter(self._qdd)

    def __len__(self) -> int:
        return len(self._qdd)


class StateFilter:
    """Observation in, filtered observation out (same fields, same frames). ``qdd``: the
    commanded accelerations over the step to this reading, used with ``rate_prediction``."""

    def __init__(self, config: FilterConfig, timestep: float) -> None:
        self.config, self.dt = config, timestep
        self.alpha = min(1.0, timestep / config.position_tau) if config.position_tau > 0 else 1.0
        self.beta = timestep / (config.velocity_tau + timestep)
        self.enabled = config.position_tau > 0 or config.velocity_tau > 0
        self._count = 0

    def __call__(self, obs: Observation, qdd: np.ndarray | None = None) -> Observation:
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
            if qdd is not None and self.config.rate_prediction:  # the commanded motion, then the correction
                self.v += self.dt * qdd[6:]
                self.omega += self.dt * (rotation_from_quaternion_xyzw(self.quat) @ qdd[3:6])
            self.v += b * (obs.joint_velocities - self.v)
            self.omega += b * (obs.angular_velocity_base_in_world - self.omega)
            a = max(self.alpha, 1.0 / self._count)
            predicted = self.q + self.dt * self.v
            self.q = predicted + a * (obs.joint_positions - predicted)
            quat = quat_mul_xyzw(quat_from_rotation_vector(self.omega * self.dt), self.quat)
            error = quat_mul_xyzw(obs.quaternion_base_in_world_xyzw, quat_conjugate_xyzw(quat))
            quat = quat_mul_xyzw(quat_from_rotation_vector(a * rotation_vector_from_quat(error)), quat)
            self.quat = quat / math.sqrt(quat.dot(quat))  # np.linalg.norm's own sum, without its checks
        # ``dataclasses.replace`` of the four fields, without its per-call introspection
        return Observation(
            obs.time,
            self.q.copy(),
            self.v.copy(),
            obs.position_base_in_world,
            self.quat.copy(),
            obs.linear_velocity_base_in_world,
            self.omega.copy(),
        )


class StatePredictor:
    """An observation ``latency`` old, predicted to now with the QP accelerations commanded since.

    :meth:`record` takes each tick's commanded ``qdd`` (Pinocchio v order; a tick the QP did not
    answer, all zeros from the whole-body controller's last fallback, repeats the last answered
    tick's, a better guess of the motion than none); :meth:`__call__`
    integrates the observation's (q, v) over the last ``round(latency / timestep)`` of them,
    oldest first (semi-implicit Euler on the configuration manifold, ``pinocchio.integrate``),
    and returns it as an observation again (same fields, same frames).
    """

    def __init__(self, model: pin.Model, latency: float, timestep: float) -> None:
        self.model, self.dt = model, timestep
        self.ticks = int(round(latency / timestep))
        self._qdd = AccelerationHistory(self.ticks)
        self.enabled = self.ticks > 0

    def record(self, qdd: np.ndarray | None) -> None:
        self._qdd.record(qdd)

    def __call__(self, obs: Observation) -> Observation:
        if not self.enabled or not self._qdd:
            return obs
        q, v = state_from_observation(obs)
        dt = self.dt
        for qdd in self._qdd:
            v = v + dt * qdd
            q = pin.integrate(self.model, q, dt * v)
        rotation_base_to_world = rotation_from_quaternion_xyzw(q[3:7])
        return replace(
            obs,
            joint_positions=q[7:],
            joint_velocities=v[6:],
            position_base_in_world=q[:3],
            quaternion_base_in_world_xyzw=q[3:7],
            linear_velocity_base_in_world=rotation_base_to_world @ v[:3],
            angular_velocity_base_in_world=rotation_base_to_world @ v[3:6],
        )


class FilteredController:
    """A controller that reads its observations through a :class:`StateFilter` and, when it has
    one, a :class:`StatePredictor`, both fed with the controller's own commanded accelerations
    (the filter with ``rate_prediction``: those of the tick its reading comes from, ``lag``
    ticks before the last)."""

    def __init__(
        self,
        inner,
        state_filter: StateFilter,
        predictor: StatePredictor | None = None,
        rate_prediction: bool = False,
        lag: int = 0,
    ) -> None:
        self.inner, self.filter, self.predictor = inner, state_filter, predictor
        self._history = AccelerationHistory(lag + 1) if rate_prediction else None

    def compute(self, obs: Observation):
        history = self._history
        observed = self.filter(obs, history.oldest() if history is not None and history.full else None)
        if self.predictor is not None:
            observed = self.predictor(observed)
        output = self.inner.compute(observed)
        if self.predictor is not None:
            self.predictor.record(output.joint_accelerations)
        if history is not None:
            history.record(output.joint_accelerations)
        return output

    def __getattr__(self, name: str):  # gains, wbc, mpc, ... of the wrapped controller
        return getattr(self.inner, name)
