"""What the high level asks of the whole-body QP each tick, and what it answers."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class WbcRequest:
    """What the high level asks for this tick."""

    in_contact: dict[str, bool]
    acceleration_com_in_world: np.ndarray  # [m/s^2]
    angular_acceleration_base_in_world: np.ndarray  # [rad/s^2]
    acceleration_sole_local: dict[str, np.ndarray] = field(default_factory=dict)  # swing feet, 6D
    # [1/s] the stance feet's contact rows become J qdd + Jdot v = -k J v: a velocity the model
    # sees at a foot the ground holds decays (docs/wbc.md); 0 is the paper's xdd = 0
    contact_damping: float = 0.0


@dataclass
class WbcResult:
    torques: np.ndarray  # (28,) model joint order [N m]
    joint_accelerations: np.ndarray  # (nv,) qdd with the upper body at 0
    wrench_sole_local: dict[str, np.ndarray]  # (6,) [N, N m] per foot
    solved: bool  # the exact QP solved, or it is infeasible and the soft QP answered
    status: str  # the solver's wording of the exact QP's status
    iterations: int
    # the answer came from the soft QP: its largest slack, (stance feet's acceleration rows
    # [m/s^2 or rad/s^2], joint-range rows [rad/s^2]); None for the exact QP's answer
    slack: tuple[float, float] | None = None
    # the answer came from the backup solver (``WbcParams.backup_solver``), the solver having
    # neither solved the QP nor certified it infeasible
    backup: bool = False
