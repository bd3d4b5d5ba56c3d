"""Leg joint accelerations that keep q within the joint range over a horizon h:
q + v h + qdd h^2 / 2 in [lower, upper], the bounds clipped to +-max_acceleration and always
containing the braking acceleration -v/h (so the rows never conflict with each other).
Identity rows on the leg accelerations. In the soft QP (``layout.n_range_slack``) each row
has its slack: lower <= qdd_j + s_j <= upper, s priced by ``range_slack.RangeSlack``, so a
range the noise or the model puts out of reach no longer conflicts with the contacts or the
torque limits; a layout without slack in the relaxed form frees the rows instead.

The range is the URDF's with a margin, and the knees kept bent enough to stay away from the
stretched-leg singularity."""

from __future__ import annotations

import numpy as np

from walkctl.control.wbc.layout import Layout
from walkctl.control.wbc.request import WbcRequest
from walkctl.robot.model import LEG_JOINT_NAMES, RobotModel, RobotState

INF = np.inf


class JointPositionLimits:
    def __init__(
        self,
        model: RobotModel,
        layout: Layout,
        margin: float,
        min_knee_flexion: float,
        horizon: float,
        max_acceleration: float,
    ) -> None:
        self.layout = layout
        self._leg_v = model.leg_v_indices
        self._leg_q = model.leg_v_indices + 1
        self.n_rows = len(self._leg_v)
        joints = [model.joints[n] for n in LEG_JOINT_NAMES]
        lower = np.array([j.lower + margin for j in joints])
        upper = np.array([j.upper - margin for j in joints])
        knees = [i for i, n in enumerate(LEG_JOINT_NAMES) if n.endswith("_kny")]
        lower[knees] = np.maximum(lower[knees], min_knee_flexion)
        self.limits = np.stack([lower, upper])  # [rad], (lower, upper) x leg joints
        self.horizon, self.max_acceleration = horizon, max_acceleration  # [s], [rad/s^2]
        self._range = np.empty_like(self.limits)

    def matrix(self, state: RobotState) -> np.ndarray:
        G = np.zeros((self.n_rows, self.layout.n))
        rows = np.arange(self.n_rows)
        G[rows, 6 + rows] = 1.0
        if self.layout.n_range_slack:
            G[rows, self.layout.range_slack.start + rows] = 1.0
        return G

    def _freed(self, relaxed: bool) -> bool:
        return relaxed and not self.layout.n_range_slack

    def constant_bounds(self, in_contact: dict[str, bool], relaxed: bool, lower: np.ndarray, upper: np.ndarray) -> None:
        if self._freed(relaxed):
            lower[:] = -INF
            upper[:] = INF

    def bounds(
        self, state: RobotState, request: WbcRequest, relaxed: bool, lower: np.ndarray, upper: np.ndarray
    ) -> None:
        if self._freed(relaxed):
            return
        q, v = state.q.take(self._leg_q), state.v.take(self._leg_v)
        h, a_max, r = self.horizon, self.max_acceleration, self._range
        np.subtract(self.limits, q, out=r)  # both sides of the range at once
        r -= v * h
        r *= 2.0
        r /= h**2
        brake = -v / h
        np.minimum(r[0], brake, out=r[0])
        np.maximum(r[1], brake, out=r[1])
        np.maximum(r, -a_max, out=r)  # = np.clip
        np.minimum(r, a_max, out=r)
        np.minimum(r[0], r[1], out=lower)
        np.maximum(r[0], r[1], out=upper)
