"""What the closed loop hands the recorder each tick (plain arrays, no simulator objects)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LinkShape:
    """One primitive of a link's visual geometry, in the link frame (from the URDF)."""

    link: str
    kind: str  # "box" | "cylinder" | "sphere"
    size: tuple[float, ...]  # box: (x, y, z) full sizes [m]; cylinder: (radius, length); sphere: (radius,)
    position_in_link: tuple[float, float, float]
    quaternion_xyzw_in_link: tuple[float, float, float, float]
    rgba: tuple[float, float, float, float]


@dataclass
class TickSample:
    """One control tick as the recorder sees it. Arrays are copied by the recorder."""

    time: float  # sim_time [s]
    link_positions_in_world: np.ndarray  # (L, 3) link frame origins [m], order = recorder's link_names
    link_quaternions_xyzw_in_world: np.ndarray  # (L, 4)
    com_position_in_world: np.ndarray  # (3,) [m]
    com_velocity_in_world: np.ndarray  # (3,) [m/s]
    v_ref: np.ndarray  # (2,) [m/s] the velocity the MPC tracks
    leg_torques: np.ndarray  # (12,) [N m], order = recorder's leg_joint_names
    mpc_ms: float  # time spent in the MPC this tick [ms] (0 when not run)
    wbc_ms: float  # time spent in the whole-body QP this tick [ms]
    planned_footsteps_in_world: np.ndarray | None = None  # (N, 3) P[1..N]
    planned_footstep_yaws: np.ndarray | None = None  # (N,) [rad] their headings (None: 0, a straight walk)
    swing_arc_in_world: np.ndarray | None = None  # (K, 3) the current swing-foot arc
    push: tuple[np.ndarray, np.ndarray] | None = None  # (application point [m], force [N]) while a push acts
    yaw_rate_command: float = 0.0  # [rad/s] the commanded heading rate
    yaw_rate_measured: float = 0.0  # [rad/s] the pelvis's angular velocity about world z
    cp_margin: float = float("nan")  # [m] capture point to the support polygon's edge, + inside (metrics)
    cop_margin: float = float("nan")  # [m] CoP to the support polygon's edge, + inside (metrics)
