"""What a controller hands the loop each tick, and the protocol every controller meets."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from walkctl.robot.state import Observation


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
    v_ref: np.ndarray = field(default_factory=lambda: np.zeros(2))
    planned_footsteps_in_world: np.ndarray | None = None
    swing_arc: object | None = None  # a SwingArc (points computed only when recorded)
    touchdown: tuple[str, np.ndarray] | None = None  # (side, sole position) when a foot lands this tick
    step_phase: StepPhase | None = None  # walking: the single-support phase this tick is in


class Controller(Protocol):
    """Observation in, joint torques (and what the recorder shows) out, once per tick."""

    def compute(self, obs: Observation) -> ControlOutput: ...
