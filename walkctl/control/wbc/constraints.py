"""Hard constraints of the whole-body QP, each as rows  lower <= G x <= upper.

Eq. 2  M(q) qdd + h(q, v) = S tau + J_c^T lambda, with qdd_upper = 0:
  - the 6 unactuated (floating-base) rows are equalities;
  - the 12 leg rows give tau_legs, affine in x: bounded by the URDF effort limits;
Eq. 3  a foot in contact does not accelerate: J qdd + Jdot v = 0;
and per foot, on its sole-frame wrench: normal force >= 0 (= 0 when not in contact), CoP
inside the sole rectangle, linearised friction pyramid, bounded yaw torque.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from walkctl.control.wbc.layout import Layout
from walkctl.robot.model import FOOT_LENGTH, FOOT_WIDTH, SIDES, RobotState

INF = np.inf


class Constraint(NamedTuple):
    G: np.ndarray  # (k, n)
    lower: np.ndarray  # (k,)
    upper: np.ndarray  # (k,)


def _eom_rows(state: RobotState, layout: Layout, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows r of  M qdd + h - J_c^T lambda  as (G, h_r): value = G x + h_r (equals S tau)."""
    G = np.empty((len(rows), layout.n))
    G[:, layout.qdd] = state.mass_matrix.take(rows, axis=0).take(layout.active_v, axis=1)
    for side in SIDES:
        G[:, layout.wrench(side)] = -state.jacobian_sole_local[side].take(rows, axis=1).T
    return G, state.nonlinear_effects.take(rows)


def floating_base_dynamics(state: RobotState, layout: Layout) -> Constraint:
    """The 6 unactuated rows of Eq. 2: M_b qdd + h_b = J_b^T lambda."""
    G, h = _eom_rows(state, layout, np.arange(6))
    return Constraint(G, -h, -h)


def joint_torque_limits(state: RobotState, layout: Layout, leg_v: np.ndarray, effort_limit: np.ndarray) -> Constraint:
    """-tau_max <= M_l qdd + h_l - J_l^T lambda <= tau_max (leg rows of Eq. 2)."""
    G, h = _eom_rows(state, layout, leg_v)
    return Constraint(G, -effort_limit - h, effort_limit - h)


def contact_acceleration(
    state: RobotState, layout: Layout, side: str, in_contact: bool, damping: float = 0.0
) -> Constraint:
    """Eq. 3 for a stance foot, J qdd + Jdot v = -damping J v: xdd = 0 when the measured foot
    is still, and any velocity the model sees at a foot that the ground holds (an error of
    the model or the sensors) decays instead of drifting the posture. Free (infinite bounds,
    same pattern) in swing."""
    G = np.zeros((6, layout.n))
    G[:, layout.qdd] = state.jacobian_sole_local[side][:, layout.active_v]
    if in_contact:
        target = -state.bias_sole_local[side] - damping * state.velocity_sole_local[side]
        return Constraint(G, target, target)
    return Constraint(G, np.full(6, -INF), np.full(6, INF))


def contact_wrench_matrix(friction: float) -> np.ndarray:
    """The 11 rows  C lambda >= 0 (and f_z bounds in row 0) on a sole-frame wrench
    [fx, fy, fz, tx, ty, tz]: f_z; friction pyramid |fx|, |fy| <= mu' fz with mu' = mu/sqrt(2)
    (inscribed in the cone); CoP |tx| <= (W/2) fz, |ty| <= (L/2) fz; |tz| <= mu' (W/2) fz."""
    mu = friction / math.sqrt(2.0)
    half_l, half_w = FOOT_LENGTH / 2, FOOT_WIDTH / 2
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
            [0, 0, mu * half_w, 0, 0, -1],
            [0, 0, mu * half_w, 0, 0, 1],
        ],
        dtype=float,
    )


def contact_wrench(
    layout: Layout,
    side: str,
    cone: np.ndarray,
    in_contact: bool,
    max_normal_force: float,
) -> Constraint:
    """A foot in contact pushes (0 <= f_z <= max) inside its CoP and friction limits; a foot
    not in contact carries no wrench: f_z <= 0 with the other rows forces every component to 0."""
    G = np.zeros((cone.shape[0], layout.n))
    G[:, layout.wrench(side)] = cone
    lower = np.zeros(cone.shape[0])
    upper = np.full(cone.shape[0], INF)
    upper[0] = max_normal_force if in_contact else 0.0
    return Constraint(G, lower, upper)


def joint_position_limits(
    state: RobotState,
    layout: Layout,
    leg_v: np.ndarray,
    leg_q: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    horizon: float,
    max_acceleration: float,
) -> Constraint:
    """Leg joint accelerations that keep q within [lower, upper] over ``horizon``:
    q + v h + qdd h^2 / 2 in [lower, upper], the bounds clipped to +-max_acceleration and
    always containing the braking acceleration -v/h (so the rows never conflict with each
    other). Identity rows on the leg accelerations."""
    G = np.zeros((len(leg_v), layout.n))
    G[np.arange(len(leg_v)), 6 + np.arange(len(leg_v))] = 1.0
    q, v = state.q[leg_q], state.v[leg_v]
    h = horizon
    lo = 2.0 * (lower - q - v * h) / h**2
    hi = 2.0 * (upper - q - v * h) / h**2
    brake = -v / h
    lo = np.clip(np.minimum(lo, brake), -max_acceleration, max_acceleration)
    hi = np.clip(np.maximum(hi, brake), -max_acceleration, max_acceleration)
    return Constraint(G, np.minimum(lo, hi), np.maximum(lo, hi))


def stack(constraints: list[Constraint]) -> Constraint:
    return Constraint(
        np.vstack([c.G for c in constraints]),
        np.concatenate([c.lower for c in constraints]),
        np.concatenate([c.upper for c in constraints]),
    )
