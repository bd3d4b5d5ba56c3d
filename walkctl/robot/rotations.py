"""Quaternion helpers in PyBullet's (x, y, z, w) order, for code that must not import
Pinocchio's or PyBullet's own (the sensor model, the controller's filter), and the heading
(yaw about world z) helpers the walking controller and the footstep MPC share.

They run a few times per control tick on float64 3- and 4-vectors, where NumPy's per-call cost
dominates: the element-wise arithmetic is done on Python floats (the same IEEE operations, so
the same bits), and only the reductions (dot products, whose rounding depends on NumPy's
kernel) stay NumPy calls.
"""

from __future__ import annotations

import math

import numpy as np


def _components(q):
    """The components of a float64 array (or a sequence of floats) as Python floats, exactly."""
    return q.tolist() if isinstance(q, np.ndarray) else q


def quat_mul_xyzw(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The Hamilton product a * b."""
    ax, ay, az, aw = _components(a)
    bx, by, bz, bw = _components(b)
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
    scale = math.sin(angle / 2) / angle
    x, y, z = _components(rotation_vector)
    return np.array([x * scale, y * scale, z * scale, math.cos(angle / 2)])


def rotation_vector_from_quat(quat_xyzw: np.ndarray) -> np.ndarray:
    """log: the rotation vector (angle in [0, pi]) of a unit quaternion."""
    q = quat_xyzw if quat_xyzw[3] >= 0 else -quat_xyzw
    s = math.sqrt(float(q[:3] @ q[:3]))
    if s < 1e-12:
        return np.zeros(3)
    scale = 2.0 * math.atan2(s, q[3]) / s
    x, y, z, _ = _components(q)
    return np.array([x * scale, y * scale, z * scale])


def yaw_from_quat_xyzw(quat_xyzw) -> float:
    """The heading [rad] of a unit quaternion (x, y, z, w): the yaw of its Z-Y-X Euler angles,
    the direction of the rotated x axis projected on the ground."""
    x, y, z, w = quat_xyzw
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def yaw_of_rotation(rotation: np.ndarray) -> float:
    """The heading [rad] of a rotation matrix: the direction of its x axis on the ground."""
    return float(np.arctan2(rotation[1, 0], rotation[0, 0]))


def yaw_matrix(yaw: float) -> np.ndarray:
    """The rotation about world z by ``yaw`` [rad]."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotate_xy(yaw, xy: np.ndarray) -> np.ndarray:
    """Planar vectors rotated about z: ``xy`` (2,) by a scalar ``yaw`` [rad], or (K, 2) by (K,)."""
    c, s = np.cos(yaw), np.sin(yaw)
    x, y = xy[..., 0], xy[..., 1]
    return np.stack([c * x - s * y, s * x + c * y], axis=-1)
