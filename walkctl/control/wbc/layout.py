"""The whole-body QP's decision variables (Sec. II, step 3 of the paper):

    x = [qdd_base (6), qdd_legs (12), lambda_left (6), lambda_right (6)]

and, in the soft QP only (``problem.WbcProblem(soft=True)``), the joint-range rows' slack
s (12, one per leg joint) [rad/s^2] after them.

Upper-body accelerations are fixed at zero (step 2) and so are not variables. Each foot's
contact wrench lambda = [force (3), torque (3)] is expressed in its sole frame, at the sole
centre, so that the CoP and friction constraints are plain bounds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from walkctl.robot.model import SIDES, RobotModel


@dataclass(frozen=True)
class Layout:
    active_v: np.ndarray  # v-indices that are variables: base (0..5) then the legs
    n_qdd: int
    n: int
    wrench_start: dict[str, int]
    n_range_slack: int = 0  # joint-range slack variables (the soft QP: one per leg joint)

    @classmethod
    def for_model(cls, model: RobotModel, range_slack: bool = False) -> Layout:
        active = np.concatenate([np.arange(6), model.leg_v_indices])
        n_qdd = len(active)
        starts = {side: n_qdd + 6 * i for i, side in enumerate(SIDES)}
        n_slack = len(model.leg_v_indices) if range_slack else 0
        n = n_qdd + 6 * len(SIDES) + n_slack
        return cls(active_v=active, n_qdd=n_qdd, n=n, wrench_start=starts, n_range_slack=n_slack)

    def wrench(self, side: str) -> slice:
        s = self.wrench_start[side]
        return slice(s, s + 6)

    @property
    def qdd(self) -> slice:
        return slice(0, self.n_qdd)

    @property
    def range_slack(self) -> slice:
        """The joint-range slack's columns (empty without slack)."""
        return slice(self.n - self.n_range_slack, self.n)
