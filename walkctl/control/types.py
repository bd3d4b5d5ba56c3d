"""What a controller hands the loop each tick, and the protocol every controller meets."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np

from walkctl.robot.state import Observation

#: where a footstep plan came from: the footstep QP's solution (or the closed form's optimum),
#: the solver's last iterate after its iteration limit, the last plan held (the solver gave no
#: usable answer), or the footsteps at P_des (no plan yet either)
PlanSource = Literal["solved", "unconverged", "held", "desired"]


@dataclass(frozen=True)
class StepPhase:
    """Where the walk is: single-support phase ``index`` (0 = the first), the swinging foot,
    and the fraction of the phase's duration elapsed, in [0, 1)."""

    index: int
    swing: str
    phase: float


@dataclass
class ControlOutput:
    """One tick's result. Torques are in the model's joint order [N m]."""

    torques: np.ndarray
    mpc_ms: float = 0.0
    wbc_ms: float = 0.0
    qp_failed: bool = False
    # the whole-body QP answered with slack (its exact form infeasible): the largest slack,
    # (stance feet's acceleration rows [m/s^2 or rad/s^2], joint-range rows [rad/s^2])
    qp_slack: tuple[float, float] | None = None
    qp_backup: bool = False  # the whole-body QP's answer came from its backup solver
    mpc_plan: PlanSource | None = None  # walking ticks: the footstep plan's source; else None
    # the whole-body QP's qdd (Pinocchio v order, the base's in its own frame, the upper body
    # at 0) [m/s^2, rad/s^2]: what the controller expects its torques to do this tick
    joint_accelerations: np.ndarray | None = None
    v_ref: np.ndarray = field(default_factory=lambda: np.zeros(2))
    planned_footsteps_in_world: np.ndarray | None = None
    planned_footstep_yaws: np.ndarray | None = None  # (N,) [rad] turning walks: the plan's headings
    swing_arc: object | None = None  # a SwingArc (points computed only when recorded)
    # (side, sole position [m], sole yaw [rad]) when a foot lands this tick
    touchdown: tuple[str, np.ndarray, float] | None = None
    step_phase: StepPhase | None = None  # walking: the single-support phase this tick is in
    heading_command: float | None = None  # [rad] turning walks: the commanded heading (world yaw)
    yaw_rate_command: float = 0.0  # [rad/s] the commanded heading rate


class Controller(Protocol):
    """Observation in, joint torques (and what the recorder shows) out, once per tick."""

    def compute(self, obs: Observation) -> ControlOutput: ...
