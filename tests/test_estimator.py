"""The controller's state filter: it averages sensor noise away without lagging the motion."""

from __future__ import annotations

import numpy as np

from walkctl.control.estimator import FilterConfig, StateFilter
from walkctl.robot.rotations import (
    quat_conjugate_xyzw,
    quat_from_rotation_vector,
    quat_mul_xyzw,
    rotation_vector_from_quat,
)
from walkctl.robot.state import Observation

DT = 0.001


def _motion(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Joints swinging like a walking leg (1 Hz, 0.3 rad) and a base rolling/pitching."""
    phase = 2 * np.pi * t * np.array([1.0, 1.3, 0.7])
    q = 0.3 * np.sin(phase)
    v = 0.3 * 2 * np.pi * np.array([1.0, 1.3, 0.7]) * np.cos(phase)
    omega = np.array([0.2, -0.1, 0.05])  # [rad/s] constant, world frame
    quat = quat_from_rotation_vector(omega * t)
    return q, v, quat, omega


def _obs(t: float, q, v, quat, omega) -> Observation:
    return Observation(t, q, v, np.zeros(3), quat, np.zeros(3), omega)


def _angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return rotation_vector_from_quat(quat_mul_xyzw(a, quat_conjugate_xyzw(b)))


def _run(sigma_q: float, sigma_v: float, config: FilterConfig = FilterConfig(), seconds: float = 3.0):
    rng = np.random.default_rng(1)
    f = StateFilter(config, DT)
    errors = {"q_raw": [], "q": [], "v_raw": [], "v": [], "att_raw": [], "att": []}
    for k in range(int(seconds / DT)):
        t = k * DT
        q, v, quat, omega = _motion(t)
        noisy_q = q + rng.normal(0, sigma_q, 3)
        noisy_v = v + rng.normal(0, sigma_v, 3)
        noisy_quat = quat_mul_xyzw(quat_from_rotation_vector(rng.normal(0, sigma_q, 3)), quat)
        noisy_omega = omega + rng.normal(0, sigma_v, 3)
        out = f(_obs(t, noisy_q, noisy_v, noisy_quat, noisy_omega))
        if t > 0.5:  # after start-up
            errors["q_raw"].append(noisy_q - q)
            errors["q"].append(out.joint_positions - q)
            errors["v_raw"].append(noisy_v - v)
            errors["v"].append(out.joint_velocities - v)
            errors["att_raw"].append(_angle_between(noisy_quat, quat))
            errors["att"].append(_angle_between(out.quaternion_base_in_world_xyzw, quat))
    return {k: float(np.sqrt(np.mean(np.square(e)))) for k, e in errors.items()}


def test_without_noise_the_filter_follows_the_motion() -> None:
    rms = _run(0.0, 0.0)
    assert rms["q"] < 2e-3  # [rad] at 1.9 rad/s peak joint speed
    assert rms["v"] < 0.05  # [rad/s] the 2 ms rate low-pass at up to 12 rad/s^2
    assert rms["att"] < 1e-6


def test_the_paper_noise_levels_are_averaged_down() -> None:
    sigma_q, sigma_v = np.radians(1.8), np.radians(9.9)  # Table I
    rms = _run(sigma_q, sigma_v)
    assert rms["q"] < rms["q_raw"] / 3
    assert rms["att"] < rms["att_raw"] / 3
    assert rms["v"] < rms["v_raw"] / 1.5


def test_zero_time_constants_pass_readings_through() -> None:
    f = StateFilter(FilterConfig(0.0, 0.0), DT)
    q, v, quat, omega = _motion(0.3)
    obs = _obs(0.3, q, v, quat, omega)
    assert not f.enabled and f(obs) is obs


def test_start_up_is_the_running_mean() -> None:
    f = StateFilter(FilterConfig(), DT)
    readings = [np.array([0.1, 0.0, 0.0]), np.array([0.3, 0.0, 0.0]), np.array([0.2, 0.0, 0.0])]
    for q in readings:
        out = f(_obs(0.0, q, np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]), np.zeros(3)))
    assert np.allclose(out.joint_positions, np.mean(readings, axis=0))
