"""Soft tasks of the whole-body QP: each is a least-squares row block ||A x - b||^2 with a
weight, turned into an Objective (1/2 x^T H x + c^T x)."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from walkctl.control.wbc.layout import Layout
from walkctl.robot.model import RobotState


class TaskRows(NamedTuple):
    A: np.ndarray  # (k, n)
    b: np.ndarray  # (k,)


class Objective(NamedTuple):
    H: np.ndarray  # (n, n), symmetric positive semi-definite
    c: np.ndarray  # (n,)


def weighted(rows: TaskRows, weight: float | np.ndarray) -> Objective:
    """w ||A x - b||^2 -> H = 2 A^T W A, c = -2 A^T W b (the 1/2 of OSQP's form folded in)."""
    wa = rows.A.T * weight
    return Objective(2.0 * wa @ rows.A, -2.0 * wa @ rows.b)


def com_acceleration(state: RobotState, layout: Layout, acceleration_com_in_world: np.ndarray) -> TaskRows:
    """J_com qdd + Jdot_com v = xdd_com (world frame) [m/s^2]."""
    A = np.zeros((3, layout.n))
    A[:, layout.qdd] = state.jacobian_com[:, layout.active_v]
    return TaskRows(A, acceleration_com_in_world - state.bias_com)


def base_angular_acceleration(state: RobotState, layout: Layout, angular_acceleration_in_world: np.ndarray) -> TaskRows:
    """The torso (floating base) angular acceleration, the paper's q_o-ddot. In Pinocchio's
    base frame it is qdd[3:6] = R^T omega-dot (no bias term for the base's own frame)."""
    A = np.zeros((3, layout.n))
    A[:, 3:6] = np.eye(3)
    return TaskRows(A, state.rotation_base_to_world.T @ angular_acceleration_in_world)


def foot_acceleration(state: RobotState, layout: Layout, side: str, acceleration_sole_local: np.ndarray) -> TaskRows:
    """J_foot qdd + Jdot_foot v = xdd_foot: 6D classical acceleration in the sole frame."""
    A = np.zeros((6, layout.n))
    A[:, layout.qdd] = state.jacobian_sole_local[side][:, layout.active_v]
    return TaskRows(A, acceleration_sole_local - state.bias_sole_local[side])


def wrench_regularization(layout: Layout, side: str) -> TaskRows:
    """||lambda_side||^2: with a per-foot weight this is the paper's force distribution."""
    A = np.zeros((6, layout.n))
    A[:, layout.wrench(side)] = np.eye(6)
    return TaskRows(A, np.zeros(6))


def acceleration_regularization(layout: Layout) -> TaskRows:
    A = np.zeros((layout.n_qdd, layout.n))
    A[:, layout.qdd] = np.eye(layout.n_qdd)
    return TaskRows(A, np.zeros(layout.n_qdd))


def force_distribution_weights(
    position_com_in_world: np.ndarray,
    sole_positions_in_world: dict[str, np.ndarray],
) -> dict[str, float]:
    """The paper's double-support weighting (after Whitman): each foot's wrench is penalised in
    proportion to the CoM's horizontal distance from it, so the nearer foot carries more."""
    com = position_com_in_world[:2]
    distance = {}
    for side, p in sole_positions_in_world.items():
        d = com - p[:2]
        distance[side] = math.sqrt(d.dot(d))  # as np.linalg.norm
    total = sum(distance.values())
    if total < 1e-9:
        return dict.fromkeys(distance, 0.5)
    return {s: d / total for s, d in distance.items()}
