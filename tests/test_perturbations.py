"""Each perturbation acts, and acts by the amount the experiment file says."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from walkctl.robot.model import RobotModel, state_from_observation
from walkctl.robot.state import Observation
from walkctl.sim._pybullet import pybullet as p
from walkctl.sim.base import TerrainSpec, WorldSpec
from walkctl.sim.perturbations import DelayLine, Push, SensorNoise, apply_model_errors, delay_ticks
from walkctl.sim.terrain import slope_profile
from walkctl.sim.world import World


def _world(model: RobotModel, **kwargs) -> World:
    world = World(WorldSpec(urdf_path=model.urdf_path, **kwargs), model.joint_names)
    q = model.standing_configuration()
    world.reset(q[7:], base_xy=(float(q[0]), float(q[1])))
    return world


def _linear_momentum(model: RobotModel, obs: Observation) -> np.ndarray:
    q, v = state_from_observation(obs)
    return pin.computeCentroidalMomentum(model.model, model.data, q, v).linear.copy()


def test_push_changes_a_free_body_momentum_by_force_times_duration(model: RobotModel) -> None:
    force, start, duration = np.array([60.0, -40.0, 0.0]), 0.01, 0.2
    world = _world(model, pushes=(Push(start, duration, tuple(force), "pelvis"),))
    try:
        # test set-up: lift the robot clear of the ground so that only gravity and the push act
        pos, orn = p.getBasePositionAndOrientation(world.robot, physicsClientId=world.client)
        p.resetBasePositionAndOrientation(world.robot, [pos[0], pos[1], pos[2] + 20], orn, physicsClientId=world.client)
        before = _linear_momentum(model, world.observe())
        for _ in range(300):
            world.step(np.zeros(len(model.joint_names)))
        change = _linear_momentum(model, world.observe()) - before
        elapsed = world.time
        expected = force * duration + np.array([0, 0, -9.81 * model.total_mass * elapsed])
        np.testing.assert_allclose(change, expected, rtol=2e-3, atol=0.05)
    finally:
        world.close()


def test_push_window_is_half_open() -> None:
    push = Push(1.0, 0.5, (1.0, 0.0, 0.0), "pelvis")
    assert not push.active(0.999) and push.active(1.0) and push.active(1.499) and not push.active(1.5)


def _obs(k: int) -> Observation:
    z = np.zeros(3)
    return Observation(k * 0.001, np.full(28, float(k)), np.zeros(28), z, np.array([0, 0, 0, 1.0]), z, z)


@pytest.mark.parametrize("ticks", [0, 1, 11])
def test_delay_shifts_what_the_controller_sees_by_k_ticks(ticks: int) -> None:
    line = DelayLine(ticks)
    seen = [line.push(_obs(k)).time for k in range(40)]
    for k in range(ticks, 40):
        assert seen[k] == pytest.approx((k - ticks) * 0.001)
    assert delay_ticks(0.0107, 0.001) == 11


def test_sensor_noise_has_the_requested_standard_deviation() -> None:
    noise = SensorNoise(1.8, 9.9, np.random.default_rng(0))
    errors_q, errors_v, angles = [], [], []
    for _ in range(4000):
        obs = _obs(0)
        noisy = noise.apply(obs)
        errors_q.append(noisy.joint_positions - obs.joint_positions)
        errors_v.append(noisy.joint_velocities - obs.joint_velocities)
        quat = noisy.quaternion_base_in_world_xyzw
        angles.append(2 * math.asin(min(1.0, float(np.linalg.norm(quat[:3])))))
    assert np.std(errors_q) == pytest.approx(math.radians(1.8), rel=0.03)
    assert np.std(errors_v) == pytest.approx(math.radians(9.9), rel=0.03)
    # angle of a 3D Gaussian rotation vector: rms = sigma * sqrt(3)
    assert math.sqrt(np.mean(np.square(angles))) == pytest.approx(math.radians(1.8) * math.sqrt(3), rel=0.05)
    quiet = SensorNoise(0, 0, np.random.default_rng(0))
    assert quiet.apply(_obs(3)) is not None and not quiet.enabled


def test_torque_noise_and_effort_limits_on_applied_torques(model: RobotModel) -> None:
    world = _world(model, torque_noise_nm=3.0)
    try:
        samples = [world.step(np.zeros(len(model.joint_names))) for _ in range(200)]
        assert np.std(samples) == pytest.approx(3.0, rel=0.05)
        applied = world.step(np.full(len(model.joint_names), 1e4))
        np.testing.assert_array_equal(applied, world.effort_limit)
        np.testing.assert_allclose(world.effort_limit, model.effort_limit)
    finally:
        world.close()


def test_added_mass_is_in_the_simulator_only(model: RobotModel) -> None:
    world = _world(model, added_mass={"pelvis": 3.0, "l_foot": 2.0})
    try:
        masses = [
            p.getDynamicsInfo(world.robot, i, physicsClientId=world.client)[0]
            for i in range(-1, p.getNumJoints(world.robot, physicsClientId=world.client))
        ]
        assert sum(masses) == pytest.approx(model.total_mass + 5.0)
        assert RobotModel().total_mass == pytest.approx(model.total_mass)
    finally:
        world.close()


def test_link_length_moves_the_child_joint(model: RobotModel) -> None:
    world = _world(model, link_length={"l_uleg": 0.1, "l_lleg": -0.1})
    try:
        hip, knee, ankle = (world.link_world_position(n) for n in ("l_uleg", "l_lleg", "l_talus"))
        assert np.linalg.norm(knee - hip) == pytest.approx(math.hypot(0.05, 0.374) + 0.1, abs=1e-6)
        assert np.linalg.norm(ankle - knee) == pytest.approx(0.422 - 0.1, abs=1e-6)
    finally:
        world.close()
    text = apply_model_errors(model.urdf_path.read_text(), {}, {"l_uleg": 0.1})
    assert 'name="l_leg_kny"' in text
    with pytest.raises(Exception, match="one child joint"):
        apply_model_errors(model.urdf_path.read_text(), {}, {"utorso": 0.1})


def _ray_height(world: World, x: float, y: float) -> float:
    hit = p.rayTest([x, y, 5.0], [x, y, -5.0], physicsClientId=world.client)[0]
    assert hit[0] == world.ground
    return hit[3][2]


def test_rough_terrain_amplitude_and_simulated_heights(model: RobotModel) -> None:
    world = _world(
        model,
        terrain=TerrainSpec(kind="rough", amplitude=0.09, wavelength=2.0, seed=3),
        extent_x=(-3.0, 6.0),
        extent_y=(-3.0, 3.0),
    )
    try:
        grid = world.height_grid
        assert grid.heights.max() - grid.heights.min() == pytest.approx(0.09)
        rng = np.random.default_rng(0)
        for x, y in rng.uniform([0.6, -2.5], [5.5, 2.5], size=(30, 2)):  # clear of the robot
            assert _ray_height(world, x, y) == pytest.approx(grid.height_at(x, y), abs=2e-3)
    finally:
        world.close()


def test_slope_grows_by_increment_every_distance(model: RobotModel) -> None:
    start, inc, every, top = 2.0, 0.02, 3.0, 0.0803
    x = np.linspace(-1, 30, 3101)
    h = slope_profile(x, start, inc, every, top)
    angle = np.degrees(np.arctan(np.gradient(h, x)))
    at = {d: angle[np.searchsorted(x, start + d)] for d in (1.5, 4.5, 7.5, 13.5, 25.0)}
    assert abs(angle[x < start - 0.1]).max() < 1e-9
    assert at[1.5] == pytest.approx(math.degrees(0.02), abs=0.01)
    assert at[4.5] == pytest.approx(math.degrees(0.04), abs=0.01)
    assert at[7.5] == pytest.approx(math.degrees(0.06), abs=0.01)
    assert at[13.5] == pytest.approx(4.6, abs=0.01) and at[25.0] == pytest.approx(4.6, abs=0.01)
    world = _world(
        model,
        terrain=TerrainSpec(kind="slope", start=start, increment=inc, every=every, max=top),
        extent_x=(-3.0, 30.0),
        extent_y=(-2.0, 2.0),
    )
    try:
        for xi in (0.0, 3.0, 8.0, 20.0):
            assert _ray_height(world, xi, 1.5) == pytest.approx(world.ground_height(xi, 1.5), abs=2e-3)
    finally:
        world.close()


def test_ground_friction_is_the_experiment_value(model: RobotModel) -> None:
    world = _world(model, friction=0.7)
    try:
        assert p.getDynamicsInfo(world.ground, -1, physicsClientId=world.client)[1] == pytest.approx(0.7)
        assert p.getDynamicsInfo(world.robot, world.link_index["l_foot"], physicsClientId=world.client)[1] == 1.0
    finally:
        world.close()


def test_robot_without_torques_falls(model: RobotModel) -> None:
    """Gravity acts: an unpowered robot collapses (physics is on, nothing holds it up)."""
    world = _world(model)
    try:
        for _ in range(1500):
            world.step(np.zeros(len(model.joint_names)))
        assert world.observe().position_base_in_world[2] < 0.6
    finally:
        world.close()


def test_gait_placed_push_begins_in_its_step_and_aims_in_the_heading_frame() -> None:
    """A push at_step K, phase P begins when the controller reports single-support phase K
    a fraction P in; magnitude + direction_deg are horizontal in the pelvis's heading frame at
    that tick (here a pelvis turned 30 deg: direction 90 points at 120 deg in the world)."""
    from walkctl.config import PushConfig
    from walkctl.control.types import StepPhase
    from walkctl.experiment import PushSchedule, heading_yaw

    yaw = math.radians(30.0)
    quat = (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))  # x, y, z, w
    added: list[Push] = []

    class FakeWorld:
        def add_push(self, push: Push) -> None:
            added.append(push)

    def obs(time: float) -> Observation:
        z3 = np.zeros(3)
        return Observation(time, np.zeros(1), np.zeros(1), z3, np.array(quat), z3, z3)

    assert math.isclose(heading_yaw(obs(0.0)), yaw)
    schedule = PushSchedule(
        [
            PushConfig(at_step=3, phase=0.4, duration=0.1, magnitude=50.0, direction_deg=90.0),
            PushConfig(start=0.5, duration=0.2, force=(1.0, 2.0, 3.0)),  # already in the world
        ]
    )
    assert schedule.begin(FakeWorld(), obs(0.1), None) == []
    assert schedule.begin(FakeWorld(), obs(2.0), StepPhase(3, "left", 0.39)) != []  # the fixed one
    assert added == []
    texts = schedule.begin(FakeWorld(), obs(2.01), StepPhase(3, "left", 0.41))
    assert len(texts) == 1 and "left foot swinging" in texts[0]
    (push,) = added
    assert push.start == 2.01 and push.duration == 0.1
    np.testing.assert_allclose(
        push.force_in_world, 50.0 * np.array([math.cos(math.radians(120.0)), math.sin(math.radians(120.0)), 0.0])
    )
    assert [e["index"] for e in schedule.applied] == [1, 0]
    assert schedule.applied[1]["step"] == 3 and schedule.applied[1]["swing"] == "left"
    assert schedule.pending == []


def test_walking_push_at_step_lands_at_its_gait_time() -> None:
    """End to end: step K = 3 begins at settle + shift + T/2 + 2 T (the fixed-period gait), the
    push a fraction 0.2 of T later, with the left foot swinging (right stance on odd steps)."""
    from walkctl import load_experiment, run_experiment

    exp = load_experiment(
        "walk",
        [
            "duration=3.0",
            "controller.v_ref=[0.2,0]",
            "perturbations.pushes=[{at_step: 3, phase: 0.2, duration: 0.1, magnitude: 40.0, direction_deg: 90.0}]",
        ],
    )
    summary = run_experiment(exp, quiet=True)
    (entry,) = summary["pushes"]
    gains = exp.controller.to_params().gains.gait
    T = exp.controller.step_period
    assert math.isclose(entry["start"], gains.settle + gains.shift + T / 2 + 2 * T + 0.2 * T, abs_tol=1e-9)
    assert entry["swing"] == "left" and entry["step"] == 3
    assert abs(entry["force"][1] - 40.0) < 0.1 and abs(entry["force"][0]) < 1.0  # heading ~ 0
