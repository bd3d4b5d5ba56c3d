"""Quaternion helpers in PyBullet's (x, y, z, w) order, for code that must not import
Pinocchio's or PyBullet's own (the sensor model, the controller's filter)."""

from __future__ import annotations

import math

import numpy as np


def quat_mul_xyzw(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The Hamilton product a * b."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ]
    )


def quat_conjugate_xyzw(q: np.ndarray) -> np.ndarray:
    return np.array([-q[0], -q[1], -q[2], q[3]])


def quat_from_rotation_vector(rotation_vector: np.ndarray) -> np.ndarray:
    """exp: the unit quaternion of a rotation by |r| about r / |r|."""
    angle = math.sqrt(float(rotation_vector @ rotation_vector))
    if angle < 1e-12:
        return np.array([0.0, 0.0, 0.0, 1.0])
    return np.concatenate([rotation_vector * (math.sin(angle / 2) / angle), [math.cos(angle / 2)]])


def rotation_vector_from_quat(quat_xyzw: np.ndarray) -> np.ndarray:
    """log: the rotation vector (angle in [0, pi]) of a unit quaternion."""
    q = quat_xyzw if quat_xyzw[3] >= 0 else -quat_xyzw
    s = math.sqrt(float(q[:3] @ q[:3]))
    if s < 1e-12:
        return np.zeros(3)
    return q[:3] * (2.0 * math.atan2(s, q[3]) / s)
