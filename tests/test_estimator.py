"""The controller's state filter: it averages sensor noise away without lagging the motion; its
predictor brings an old observation up to date with the commanded accelerations."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from walkctl.control.controller import build_controller
from walkctl.control.estimator import FilterConfig, StateFilter, StatePredictor
from walkctl.control.params import ControllerParams, GainParams, GaitTiming
from walkctl.robot.model import rotation_from_quaternion_xyzw
from walkctl.robot.rotations import (
    quat_conjugate_xyzw,
    quat_from_rotation_vector,
    quat_mul_xyzw,
    rotation_vector_from_quat,
    yaw_of_rotation,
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


def test_the_predictor_integrates_the_commanded_accelerations_on_the_real_model(model) -> None:
    """An observation 20 ms old, joints accelerating at a constant rate and the base turning at a
    constant body twist: the prediction is the closed-form state 20 ms later (to Euler's O(dt))."""
    latency, ticks = 0.02, 20
    predictor = StatePredictor(model.model, latency, DT)
    assert predictor.enabled and predictor.ticks == ticks
    q0 = model.standing_configuration()
    q0[2] += 1.0
    nj = len(model.joint_names)
    v_joints, a_joints = np.linspace(-1.0, 1.0, nj), np.linspace(2.0, -2.0, nj)
    twist_base = np.array([0.3, -0.2, 0.1, 0.4, -0.5, 0.6])  # [m/s, rad/s] in the base frame
    qdd = np.concatenate([np.zeros(6), a_joints])
    obs0 = _obs_of(model, q0, np.concatenate([twist_base, v_joints]))
    for _ in range(ticks):
        predictor.record(qdd)
    predicted = predictor(obs0)

    expected_joints = q0[7:] + v_joints * latency + 0.5 * a_joints * latency**2
    assert np.allclose(predicted.joint_positions, expected_joints, atol=ticks * DT * DT * 2.0)
    assert np.allclose(predicted.joint_velocities, v_joints + a_joints * latency, atol=1e-12)
    pose = pin.XYZQUATToSE3(q0[:7]) * pin.exp6(pin.Motion(twist_base * latency))
    assert np.allclose(predicted.position_base_in_world, pose.translation, atol=1e-9)
    rotation = rotation_from_quaternion_xyzw(np.asarray(predicted.quaternion_base_in_world_xyzw))
    assert np.allclose(rotation, pose.rotation, atol=1e-9)
    assert np.allclose(predicted.angular_velocity_base_in_world, pose.rotation @ twist_base[3:], atol=1e-9)
    assert np.allclose(predicted.linear_velocity_base_in_world, pose.rotation @ twist_base[:3], atol=1e-9)


def test_the_predictor_uses_only_the_last_latency_of_accelerations(model) -> None:
    predictor = StatePredictor(model.model, 0.003, DT)
    q0 = model.standing_configuration()
    obs0 = _obs_of(model, q0, np.zeros(model.nv))
    assert predictor(obs0) is obs0  # nothing commanded yet: the observation as it came
    nj = len(model.joint_names)
    for a in (100.0, 1.0, 1.0, 1.0):  # the first is older than the latency
        predictor.record(np.concatenate([np.zeros(6), np.full(nj, a)]))
    predicted = predictor(obs0)
    assert np.allclose(predicted.joint_velocities, 3 * DT * 1.0)
    assert not StatePredictor(model.model, 0.0, DT).enabled


def _obs_of(model, q: np.ndarray, v: np.ndarray) -> Observation:
    rotation = rotation_from_quaternion_xyzw(q[3:7])
    return Observation(
        0.0, q[7:].copy(), v[6:].copy(), q[:3].copy(), q[3:7].copy(), rotation @ v[:3], rotation @ v[3:6]
    )


@pytest.mark.parametrize("references", ["first", "settle_mean"])
def test_standing_references_from_noisy_readings(model, references: str) -> None:
    """2.9 deg of position noise on the IMU attitude, the robot standing still: with ``first``
    the walk's heading is the first raw reading's yaw; with ``settle_mean`` it is the mean
    over the settle phase, within 4 sigma / sqrt(ticks) of the true heading (0)."""
    sigma, ticks = np.radians(2.875), 400  # within the 0.5 s settle phase
    params = ControllerParams(
        yaw_rate=0.1,  # a turning walk reports its heading command (still 0 before walking)
        state_filter=FilterConfig(0.0, 0.0),  # the raw readings reach the controller
        gains=GainParams(gait=GaitTiming(references=references)),
    )
    controller = build_controller(model, params, friction=1.0, timestep=DT)
    q0 = model.standing_configuration()
    rng = np.random.default_rng(3)
    yaws = []
    for _ in range(ticks):
        noisy = quat_mul_xyzw(quat_from_rotation_vector(rng.normal(0.0, sigma, 3)), q0[3:7])
        out = controller.compute(_obs_of(model, np.concatenate([q0[:3], noisy, q0[7:]]), np.zeros(model.nv)))
        yaws.append(yaw_of_rotation(rotation_from_quaternion_xyzw(noisy)))
        assert out.heading_command is not None
    if references == "first":
        assert out.heading_command == pytest.approx(yaws[0], abs=1e-12)
        assert abs(yaws[0]) > sigma / 4  # this seed's first reading is off: the test shows a difference
    else:
        assert abs(out.heading_command - np.mean(yaws)) < 1e-9
        assert abs(out.heading_command) < 4 * sigma / np.sqrt(ticks)
