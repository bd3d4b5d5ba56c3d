"""The controller's state filter: it averages sensor noise away without lagging the motion; its
predictor brings an old observation up to date with the commanded accelerations."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from walkctl.config import ConfigError, load_experiment
from walkctl.control.controller import build_controller
from walkctl.control.estimator import FilterConfig, FilteredController, StateFilter, StatePredictor
from walkctl.control.params import ControllerParams, GainParams, GaitTiming
from walkctl.control.types import ControlOutput
from walkctl.robot.model import rotation_from_quaternion_xyzw
from walkctl.robot.rotations import (
    quat_conjugate_xyzw,
    quat_from_rotation_vector,
    quat_mul_xyzw,
    rotation_vector_from_quat,
    yaw_of_rotation,
)
from walkctl.robot.state import Observation
from walkctl.sim.perturbations import DelayLine

DT = 0.001
EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"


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


def _tri(n: int) -> float:
    """sum_{k=1..n} k: semi-implicit Euler's weight of a constant acceleration after n steps."""
    return n * (n + 1) / 2


def test_the_predictor_integrates_the_commanded_accelerations_on_the_real_model(model) -> None:
    """An observation 20 ms old; joints and the base's linear velocity accelerating at constant
    rates (base frame, the base not turning): the prediction is semi-implicit Euler's exact
    discrete state 20 ticks later, q0 + N dt v0 + dt^2 a N (N + 1) / 2, the base's displacement
    rotated by its (constant) orientation into the world."""
    latency, n = 0.02, 20
    predictor = StatePredictor(model.model, latency, DT)
    assert predictor.enabled and predictor.ticks == n
    q0 = model.standing_configuration()
    q0[2] += 1.0
    q0[3:7] = quat_from_rotation_vector(np.array([0.2, -0.1, 0.7]))  # a tilted, turned base
    rotation0 = rotation_from_quaternion_xyzw(q0[3:7])
    nj = len(model.joint_names)
    v_joints, a_joints = np.linspace(-1.0, 1.0, nj), np.linspace(2.0, -2.0, nj)
    v_base, a_base = np.array([0.3, -0.2, 0.1]), np.array([1.5, 0.5, -2.0])  # base frame
    qdd = np.concatenate([a_base, np.zeros(3), a_joints])
    obs0 = _obs_of(model, q0, np.concatenate([v_base, np.zeros(3), v_joints]))
    for _ in range(n):
        predictor.record(qdd)
    predicted = predictor(obs0)

    expected_joints = q0[7:] + n * DT * v_joints + DT**2 * a_joints * _tri(n)
    assert np.allclose(predicted.joint_positions, expected_joints, rtol=0, atol=1e-12)
    assert np.allclose(predicted.joint_velocities, v_joints + n * DT * a_joints, rtol=0, atol=1e-12)
    displacement_base = n * DT * v_base + DT**2 * a_base * _tri(n)
    assert np.allclose(predicted.position_base_in_world, q0[:3] + rotation0 @ displacement_base, rtol=0, atol=1e-12)
    assert np.allclose(rotation_from_quaternion_xyzw(predicted.quaternion_base_in_world_xyzw), rotation0, atol=1e-12)
    expected_velocity = rotation0 @ (v_base + n * DT * a_base)  # world frame, as observed
    assert np.allclose(predicted.linear_velocity_base_in_world, expected_velocity, rtol=0, atol=1e-12)
    assert np.allclose(predicted.angular_velocity_base_in_world, 0.0, atol=1e-12)


def test_the_predictor_turns_the_base_with_its_angular_acceleration(model) -> None:
    """The base spinning up about one fixed body axis (angular velocity and acceleration along
    it): after N ticks it has turned by N dt w0 + dt^2 alpha N (N + 1) / 2 about that axis, and
    its world angular velocity is along the axis rotated into the world."""
    n = 15
    predictor = StatePredictor(model.model, n * DT, DT)
    q0 = model.standing_configuration()
    axis = np.array([0.3, -0.4, 0.866])
    axis /= np.linalg.norm(axis)
    w0, alpha = 0.8, -3.0  # [rad/s], [rad/s^2] about the axis
    obs0 = _obs_of(model, q0, np.concatenate([np.zeros(3), w0 * axis, np.zeros(model.nv - 6)]))
    for _ in range(n):
        predictor.record(np.concatenate([np.zeros(3), alpha * axis, np.zeros(model.nv - 6)]))
    predicted = predictor(obs0)
    angle = n * DT * w0 + DT**2 * alpha * _tri(n)
    expected = rotation_from_quaternion_xyzw(q0[3:7]) @ pin.exp3(angle * axis)
    assert np.allclose(rotation_from_quaternion_xyzw(predicted.quaternion_base_in_world_xyzw), expected, atol=1e-12)
    assert np.allclose(predicted.angular_velocity_base_in_world, expected @ ((w0 + n * DT * alpha) * axis), atol=1e-12)
    assert np.allclose(predicted.position_base_in_world, q0[:3], atol=1e-12)  # the base origin stays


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
    predictor.record(np.zeros(model.nv))  # an unanswered tick: the last answer's stands for it
    assert np.allclose(predictor(obs0).joint_velocities, 3 * DT * 1.0)
    assert not StatePredictor(model.model, 0.0, DT).enabled


class _Recorder:
    """A controller that keeps what it is handed and commands constant joint accelerations."""

    def __init__(self, model, a_joints: float) -> None:
        self.seen: list[Observation] = []
        self.qdd = np.concatenate([np.zeros(6), np.full(len(model.joint_names), a_joints)])
        self.n_joints = len(model.joint_names)

    def compute(self, obs: Observation) -> ControlOutput:
        self.seen.append(obs)
        return ControlOutput(torques=np.zeros(self.n_joints), joint_accelerations=self.qdd)


def test_the_filtered_controller_predicts_over_the_delay_line_with_its_own_commands(model) -> None:
    """The loop's wiring: observations through a 5-tick DelayLine, the controller's own
    commands (2 rad/s^2 on every joint) recorded after each tick: once the line is full, what
    the inner controller reads is the delayed reading brought up to now, i.e. the joints'
    velocity 5 ticks of commands later (and nothing earlier than the line's start)."""
    ticks, a = 5, 2.0
    inner = _Recorder(model, a)
    predictor = StatePredictor(model.model, ticks * DT, DT)
    controller = FilteredController(inner, StateFilter(FilterConfig(0.0, 0.0), DT), predictor)
    line = DelayLine(ticks)
    q0 = model.standing_configuration()
    for k in range(12):  # the true joints accelerate as commanded: v = a k dt
        v = np.concatenate([np.zeros(6), np.full(len(model.joint_names), a * k * DT)])
        controller.compute(line.push(_obs_of(model, q0, v)))
    for k, seen in enumerate(inner.seen):
        delayed = max(k - ticks, 0)  # the line repeats its first reading until it fills
        commands = min(k, ticks)  # the commands recorded so far, at most the latency's
        assert np.allclose(seen.joint_velocities, a * (delayed + commands) * DT, atol=1e-12), k
    assert np.allclose(inner.seen[-1].joint_velocities, a * 11 * DT, atol=1e-12)  # = the truth now


def test_rate_prediction_follows_the_commanded_motion_without_the_low_pass_lag() -> None:
    """Joints accelerating as commanded (3 rad/s^2), readings noise-free, both filters handed
    the commands: with ``rate_prediction`` a 20 ms rate low-pass tracks them exactly; without,
    it ignores them and lags by about ``a tau_v``. The base rate's prediction turns the
    commanded angular acceleration (base frame) into the world frame."""
    a, tau_v, n = 3.0, 0.02, 200
    qdd = np.concatenate([np.zeros(6), np.full(3, a)])
    quat0 = quat_from_rotation_vector(np.array([0.3, -0.2, 1.0]))
    predicted, plain = (StateFilter(FilterConfig(0.05, tau_v, rate_prediction=p), DT) for p in (True, False))
    for k in range(n):
        v = np.full(3, a * k * DT)
        obs = _obs(k * DT, v * 0.0, v, quat0, np.zeros(3))
        out_predicted = predicted(obs, qdd if k else None)
        out_plain = plain(obs, qdd if k else None)
    assert np.allclose(out_predicted.joint_velocities, a * (n - 1) * DT, atol=1e-12)
    assert np.all(a * (n - 1) * DT - out_plain.joint_velocities > 0.5 * a * tau_v)  # the lag

    alpha_base = np.array([2.0, -1.0, 0.5])  # [rad/s^2] in the base frame
    f = StateFilter(FilterConfig(0.05, tau_v, rate_prediction=True), DT)
    f(_obs(0.0, np.zeros(3), np.zeros(3), quat0, np.zeros(3)))
    omega1 = DT * (rotation_from_quaternion_xyzw(quat0) @ alpha_base)
    out = f(_obs(DT, np.zeros(3), np.zeros(3), quat0, omega1), np.concatenate([np.zeros(3), alpha_base, np.zeros(3)]))
    assert np.allclose(out.angular_velocity_base_in_world, omega1, atol=1e-15)


class _SpyFilter(StateFilter):
    """A pass-through filter that keeps the accelerations it is handed."""

    def __init__(self) -> None:
        super().__init__(FilterConfig(0.0, 0.0), DT)
        self.handed: list[np.ndarray | None] = []

    def __call__(self, obs: Observation, qdd: np.ndarray | None = None) -> Observation:
        self.handed.append(qdd)
        return obs


def test_the_filter_is_handed_the_accelerations_of_the_tick_its_reading_comes_from(model) -> None:
    """With a latency of 2 ticks the reading at tick k is tick k-2's state, reached by the
    commands of tick k-3: the filter is handed those (nothing until 3 ticks were commanded),
    and an unanswered tick's zeros are replaced by the last answer."""
    n_joints = len(model.joint_names)

    class Counting:
        def __init__(self) -> None:
            self.k = 0

        def compute(self, obs: Observation) -> ControlOutput:
            self.k += 1
            qdd = np.full(6 + n_joints, float(self.k)) if self.k != 5 else np.zeros(6 + n_joints)
            return ControlOutput(torques=np.zeros(n_joints), joint_accelerations=qdd)

    spy = _SpyFilter()
    lag = 2
    controller = FilteredController(Counting(), spy, rate_prediction=True, lag=lag)
    obs = _obs_of(model, model.standing_configuration(), np.zeros(model.nv))
    for _ in range(9):
        controller.compute(obs)
    assert spy.handed[:3] == [None, None, None]
    answered = [1, 2, 3, 4, 4, 6]  # tick 5 unanswered: tick 4's stands for it
    for k in range(3, 9):
        assert np.all(spy.handed[k] == answered[k - lag - 1]), k


def test_build_controller_hands_the_filter_the_reading_s_tick_and_rejects_an_unfiltered_rate(model) -> None:
    """The option reaches the loop: the history is one tick longer than the known latency (5 ms
    here), and ``rate_prediction`` without a rate low-pass to correct (``velocity_tau`` 0) is
    an error in the experiment file, not a silent no-op."""
    params = ControllerParams(state_filter=FilterConfig(0.05, 0.02, latency=0.005, rate_prediction=True))
    controller = build_controller(model, params, friction=1.0)
    assert isinstance(controller, FilteredController) and controller._history is not None
    assert controller._history._qdd.maxlen == 6 and controller.predictor.ticks == 5
    assert build_controller(model, ControllerParams(), friction=1.0)._history is None
    with pytest.raises(ConfigError, match="rate_prediction"):
        load_experiment(
            EXPERIMENTS / "stepping.yaml",
            ["controller.state_filter.rate_prediction=true", "controller.state_filter.velocity_tau=0"],
        )


def _obs_of(model, q: np.ndarray, v: np.ndarray) -> Observation:
    rotation = rotation_from_quaternion_xyzw(q[3:7])
    return Observation(
        0.0, q[7:].copy(), v[6:].copy(), q[:3].copy(), q[3:7].copy(), rotation @ v[:3], rotation @ v[3:6]
    )


@pytest.mark.parametrize("references", ["first", "settle_mean"])
def test_standing_references_from_noisy_readings(model, references: str) -> None:
    """2.875 deg of position noise on the IMU attitude, the robot standing still and turned to
    3.1 rad (the noisy yaws straddle +-pi): with ``first`` the walk's heading is the first raw
    reading's yaw; with ``settle_mean`` it is their mean over the settle phase (taken across
    the wrap), within 4 sigma / sqrt(ticks) of the true heading."""
    sigma, ticks = np.radians(2.875), 400  # within the 0.5 s settle phase
    params = ControllerParams(
        yaw_rate=0.1,  # a turning walk reports its heading command (still 0 before walking)
        state_filter=FilterConfig(0.0, 0.0),  # the raw readings reach the controller
        gains=GainParams(gait=GaitTiming(references=references)),
    )
    controller = build_controller(model, params, friction=1.0, timestep=DT)
    q0 = model.standing_configuration()
    true_yaw = 3.1
    q0[3:7] = quat_from_rotation_vector(np.array([0.0, 0.0, true_yaw]))
    rng = np.random.default_rng(3)
    yaws = []
    for _ in range(ticks):
        noisy = quat_mul_xyzw(quat_from_rotation_vector(rng.normal(0.0, sigma, 3)), q0[3:7])
        out = controller.compute(_obs_of(model, np.concatenate([q0[:3], noisy, q0[7:]]), np.zeros(model.nv)))
        yaws.append(yaw_of_rotation(rotation_from_quaternion_xyzw(noisy)))
        assert out.heading_command is not None
    assert min(yaws) < 0 < max(yaws)  # the readings wrap at +-pi
    error = math.remainder(out.heading_command - true_yaw, math.tau)
    if references == "first":
        assert out.heading_command == pytest.approx(yaws[0], abs=1e-12)
        assert abs(error) > sigma / 4  # this seed's first reading is off: the test shows a difference
    else:
        mean = yaws[0] + np.mean([math.remainder(y - yaws[0], math.tau) for y in yaws])
        assert abs(math.remainder(out.heading_command - mean, math.tau)) < 1e-9
        assert abs(error) < 4 * sigma / np.sqrt(ticks)
