"""Per foot, on its sole-frame wrench: a foot in contact pushes (0 <= f_z <= max) with its CoP
inside the sole rectangle, inside a linearised friction pyramid and with a bounded yaw torque;
a foot not in contact carries no wrench (f_z <= 0 with the other rows forces every component
to 0)."""

from __future__ import annotations

import math

import numpy as np

from walkctl.control.wbc.layout import Layout
from walkctl.control.wbc.request import WbcRequest
from walkctl.robot.model import FOOT_LENGTH, FOOT_WIDTH, RobotState

INF = np.inf


def contact_wrench_matrix(friction: float, cop_margin: float = 0.0) -> np.ndarray:
    """The 11 rows  C lambda >= 0 (and f_z bounds in row 0) on a sole-frame wrench
    [fx, fy, fz, tx, ty, tz]: f_z; friction pyramid |fx|, |fy| <= mu' fz with mu' = mu/sqrt(2)
    (inscribed in the cone); CoP |tx| <= (W/2 - m) fz, |ty| <= (L/2 - m) fz; |tz| <= mu' (W/2) fz,
    m = ``cop_margin`` (the CoP kept that far inside the sole's edges; 0: the sole itself)."""
    mu = friction / math.sqrt(2.0)
    half_l, half_w = FOOT_LENGTH / 2 - cop_margin, FOOT_WIDTH / 2 - cop_margin
    if half_w <= 0.0:
        raise ValueError(f"CoP margin {cop_margin} m leaves no sole")
    half_w_yaw = FOOT_WIDTH / 2
    return np.array(
        [
            [0, 0, 1, 0, 0, 0],
            [-1, 0, mu, 0, 0, 0],
            [1, 0, mu, 0, 0, 0],
            [0, -1, mu, 0, 0, 0],
            [0, 1, mu, 0, 0, 0],
            [0, 0, half_w, -1, 0, 0],
            [0, 0, half_w, 1, 0, 0],
            [0, 0, half_l, 0, -1, 0],
            [0, 0, half_l, 0, 1, 0],
            [0, 0, mu * half_w_yaw, 0, 0, -1],
            [0, 0, mu * half_w_yaw, 0, 0, 1],
        ],
        dtype=float,
    )


class ContactWrench:
    def __init__(
        self, layout: Layout, side: str, friction: float, max_normal_force: float, cop_margin: float = 0.0
    ) -> None:
        self.layout, self.side = layout, side
        self.cone = contact_wrench_matrix(friction, cop_margin)
        self.n_rows = self.cone.shape[0]
        self.max_normal_force = max_normal_force  # [N]

    def matrix(self, state: RobotState) -> np.ndarray:
        G = np.zeros((self.n_rows, self.layout.n))
        G[:, self.layout.wrench(self.side)] = self.cone
        return G

    def constant_bounds(self, in_contact: dict[str, bool], relaxed: bool, lower: np.ndarray, upper: np.ndarray) -> None:
        upper[:] = INF
        upper[0] = self.max_normal_force if in_contact[self.side] else 0.0

    def bounds(
        self, state: RobotState, request: WbcRequest, relaxed: bool, lower: np.ndarray, upper: np.ndarray
    ) -> None:
        pass
