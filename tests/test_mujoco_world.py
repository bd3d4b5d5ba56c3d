"""The MuJoCo world: the same robot as Pinocchio's, the same interface and frames as PyBullet's."""

from __future__ import annotations

import math
from dataclasses import replace

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from conftest import random_joint_positions, random_quaternion_xyzw

from walkctl import WalkctlError
from walkctl.robot.model import SIDE_PREFIX, SIDES, SOLE_CENTER_IN_FOOT, RobotModel, state_from_observation
from walkctl.sim._pybullet import pybullet as p
from walkctl.sim.base import TerrainSpec, WorldSpec
from walkctl.sim.base import World as WorldProtocol
from walkctl.sim.engines import make_world
from walkctl.sim.mujoco_world import GROUND_GROUP, MujocoWorld
from walkctl.sim.perturbations import Push
from walkctl.sim.servo import upper_body_servo_gains
from walkctl.sim.world import World

RTOL = 1e-9


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-12))


@pytest.fixture(scope="module")
def mj(model: RobotModel) -> MujocoWorld:
    with MujocoWorld(WorldSpec(urdf_path=model.urdf_path), model.joint_names) as world:
        yield world


def _set_state(world: MujocoWorld, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Write a Pinocchio (q, v) into MuJoCo (test only: the world itself never does after
    reset) and return the map T with qvel_mujoco = T v_pinocchio."""
    m, d = world.model, world.data
    rotation = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
    d.qpos[0:3] = q[0:3]
    d.qpos[3:7] = (q[6], q[3], q[4], q[5])  # MuJoCo: w, x, y, z
    d.qpos[world._qpos_idx] = q[7:]
    d.qvel[0:3] = rotation @ v[0:3]  # free joint: linear velocity in the world frame
    d.qvel[3:6] = v[3:6]  # angular velocity in the body frame
    d.qvel[world._qvel_idx] = v[6:]
    mujoco.mj_forward(m, d)
    world._kinematics_step = world.step_count
    t = np.zeros((m.nv, len(v)))
    t[0:3, 0:3] = rotation
    t[3:6, 3:6] = np.eye(3)
    t[world._qvel_idx, np.arange(6, len(v))] = 1.0
    return t


@pytest.mark.parametrize("seed", range(4))
def test_dynamics_match_pinocchio(model: RobotModel, mj: MujocoWorld, seed: int) -> None:
    rng = np.random.default_rng(seed)
    q = model.configuration(rng.normal(size=3), random_quaternion_xyzw(rng), random_joint_positions(model, rng))
    v = rng.normal(size=model.nv)
    t = _set_state(mj, q, v)
    m, d = mj.model, mj.data
    assert m.body_subtreemass[1] == pytest.approx(model.total_mass, rel=RTOL)
    assert _rel(d.subtree_com[1], pin.centerOfMass(model.model, model.data, q)) < RTOL
    mass_mj = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, mass_mj)
    mass = pin.crba(model.model, model.data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    assert _rel(t.T @ mass_mj @ t, mass) < RTOL
    # C v + g: MuJoCo's coordinates move with the base rotation (qvel_lin = R v_lin), which adds
    # M (d/dt T) v = M [R (omega x v_lin); 0] to the bias.
    tdot_v = np.zeros(m.nv)
    tdot_v[0:3] = t[0:3, 0:3] @ np.cross(v[3:6], v[0:3])
    nle = pin.nonLinearEffects(model.model, model.data, q, v)
    assert _rel(t.T @ (d.qfrc_bias + mass_mj @ tdot_v), nle) < RTOL
    _set_state(mj, q, np.zeros(model.nv))
    gravity = pin.computeGeneralizedGravity(model.model, model.data, q)
    assert _rel(t.T @ d.qfrc_bias, gravity) < RTOL
    # link frames and soles
    pin.framesForwardKinematics(model.model, model.data, q)
    positions, quaternions = mj.link_poses()
    for i, name in enumerate(mj.link_names):
        placement = model.data.oMf[model.model.getFrameId(name)]
        np.testing.assert_allclose(positions[i], placement.translation, atol=1e-12)
        rotation = pin.Quaternion(quaternions[i][3], *quaternions[i][:3]).toRotationMatrix()
        np.testing.assert_allclose(rotation, placement.rotation, atol=1e-12)
        np.testing.assert_allclose(mj.link_world_rotation(name), placement.rotation, atol=1e-12)
        assert mj.link_z_axis_in_world_z(name) == pytest.approx(placement.rotation[2, 2], abs=1e-12)
    for side in SIDES:
        foot = f"{SIDE_PREFIX[side]}_foot"
        sole = mj.link_world_position(foot) + mj.link_world_rotation(foot) @ SOLE_CENTER_IN_FOOT
        np.testing.assert_allclose(sole, model.data.oMf[model.sole_frame_id[side]].translation, atol=1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_observation_is_pinocchio_state(model: RobotModel, mj: MujocoWorld, seed: int) -> None:
    """observe() carries PyBullet's frames: state_from_observation gives back (q, v); the free
    joint's velocities are world-frame linear (of the link frame origin) and body-frame angular."""
    rng = np.random.default_rng(100 + seed)
    q = model.configuration(rng.normal(size=3), random_quaternion_xyzw(rng), random_joint_positions(model, rng))
    v = rng.normal(size=model.nv)
    _set_state(mj, q, v)
    obs = mj.observe()
    q_back, v_back = state_from_observation(obs)
    if q_back[6] * q[6] < 0:  # q and -q are the same rotation
        q_back[3:7] *= -1
    np.testing.assert_allclose(q_back, q, atol=1e-12)
    np.testing.assert_allclose(v_back, v, atol=1e-12)
    np.testing.assert_allclose(mj.data.qpos[3:7], [q[6], q[3], q[4], q[5]])  # wxyz
    # MuJoCo's own velocity of the pelvis link frame (XBODY; BODY is its CoM), world-aligned: (angular, linear)
    twist = np.zeros(6)
    mujoco.mj_objectVelocity(mj.model, mj.data, mujoco.mjtObj.mjOBJ_XBODY, mj._pelvis, twist, 0)
    np.testing.assert_allclose(twist[3:6], obs.linear_velocity_base_in_world, atol=1e-12)
    np.testing.assert_allclose(twist[0:3], obs.angular_velocity_base_in_world, atol=1e-12)
    pin.forwardKinematics(model.model, model.data, q, v)
    np.testing.assert_allclose(
        model.data.oMi[1].rotation @ model.data.v[1].angular, obs.angular_velocity_base_in_world, atol=1e-12
    )


def test_same_robot_as_pybullet(model: RobotModel, mj: MujocoWorld) -> None:
    with World(WorldSpec(urdf_path=model.urdf_path), model.joint_names) as pb:
        assert mj.link_names == pb.link_names
        assert mj.joint_names == pb.joint_names
        np.testing.assert_array_equal(mj.effort_limit, pb.effort_limit)
        for name in model.joint_names:
            j = mujoco.mj_name2id(mj.model, mujoco.mjtObj.mjOBJ_JOINT, name)
            pb_info = next(
                p.getJointInfo(pb.robot, i, physicsClientId=pb.client)
                for i in range(p.getNumJoints(pb.robot, physicsClientId=pb.client))
                if p.getJointInfo(pb.robot, i, physicsClientId=pb.client)[1].decode() == name
            )
            assert mj.model.dof_damping[mj.model.jnt_dofadr[j]] == pytest.approx(pb_info[6])
            np.testing.assert_allclose(mj.model.jnt_range[j], pb_info[8:10])
            a = mujoco.mj_name2id(mj.model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
            np.testing.assert_allclose(mj.model.actuator_ctrlrange[a], [-pb_info[10], pb_info[10]])
    assert isinstance(mj, WorldProtocol)
    assert mj.model.neq == 0 and mj.model.nmocap == 0  # no welds, no mocap bodies
    assert mj.model.opt.timestep == 0.001


def test_factory_picks_engine(model: RobotModel) -> None:
    with make_world(WorldSpec(urdf_path=model.urdf_path, engine="mujoco"), model.joint_names) as world:
        assert isinstance(world, MujocoWorld)
    with make_world(WorldSpec(urdf_path=model.urdf_path), model.joint_names) as world:
        assert isinstance(world, World) and isinstance(world, WorldProtocol)
    with pytest.raises(WalkctlError, match="world.engine"):
        make_world(WorldSpec(urdf_path=model.urdf_path, engine="ode"), model.joint_names)
    with pytest.raises(WalkctlError, match="friction"):
        MujocoWorld(WorldSpec(urdf_path=model.urdf_path, friction=2.0), model.joint_names)


def test_pd_held_robot_stands(model: RobotModel) -> None:
    """The upper-body servo plus a PD on the legs hold the nominal stance for 2 s: the soles
    carry the weight, nothing else touches the ground, the effective friction is world.friction."""
    gains = upper_body_servo_gains(model.joint_names) | {n: (3000.0, 60.0) for n in model.joint_names if "_leg_" in n}
    spec = WorldSpec(urdf_path=model.urdf_path, servo_gains=gains, friction=0.8)
    q0 = model.standing_configuration()
    with MujocoWorld(spec, model.joint_names) as world:
        world.reset(q0[7:], base_xy=(float(q0[0]), float(q0[1])))
        forces = []
        for k in range(2000):
            world.step(np.zeros(len(model.joint_names)))
            if k >= 1000:
                forces.append(sum(world.foot_contact_forces().values()))
                assert world.non_foot_ground_contacts() == []
        assert np.mean(forces) / (model.total_mass * 9.81) == pytest.approx(1.0, abs=0.01)
        obs = world.observe()
        assert obs.position_base_in_world[2] > 0.85
        assert world.link_z_axis_in_world_z("utorso") > 0.99
        contacts = [world.data.contact[i] for i in range(world.data.ncon)]
        assert contacts and all(c.friction[0] == pytest.approx(0.8) for c in contacts)
        assert all(c.dist > -0.001 for c in contacts)  # < 1 mm penetration


def test_rough_ground_contacts_are_the_surface(model: RobotModel) -> None:
    """A PD-held robot dropped onto rough ground (fully rough at x = 3.5 m, the feet 5 mm
    apart in height): while it lands (0.2 s) every robot-ground contact's normal is within
    20 deg of vertical (the surface tilts ~2 deg there, a piece's bevel 11 deg more; the height
    field's prism walls gave horizontal normals) and only the feet touch. Known limit (docs/
    engines.md): landing on a sole edge without a controller the sole sinks ~9 mm, near the
    pieces' 10 mm thickness, and once the robot topples (0.2-0.4 s) wall normals come back."""
    gains = upper_body_servo_gains(model.joint_names) | {n: (3000.0, 60.0) for n in model.joint_names if "_leg_" in n}
    terrain = TerrainSpec(kind="rough", amplitude=0.088, wavelength=2.0, seed=0)
    spec = WorldSpec(
        urdf_path=model.urdf_path, servo_gains=gains, terrain=terrain, extent_x=(-3.0, 8.0), extent_y=(-2.0, 2.0)
    )
    q0 = model.standing_configuration()
    with MujocoWorld(spec, model.joint_names) as world:
        world.reset(q0[7:], base_xy=(3.5, 0.0))
        normal_z = []
        for _ in range(200):
            world.step(np.zeros(len(model.joint_names)))
            normal_z += [abs(world.data.contact[i].frame[2]) for i, _ in world._ground_contacts()]
            assert world.non_foot_ground_contacts() == []
        assert normal_z and min(normal_z) > math.cos(math.radians(20))


def _linear_momentum(model: RobotModel, world) -> np.ndarray:
    q, v = state_from_observation(world.observe())
    pin.centerOfMass(model.model, model.data, q, v)
    return model.total_mass * model.data.vcom[0].copy()


@pytest.mark.parametrize("engine", ["mujoco", "pybullet"])
def test_push_changes_momentum_by_impulse(model: RobotModel, engine: str) -> None:
    """A robot falling freely (20 m up): the push adds F d to its momentum, within its window
    only; gravity adds m g t. Tolerance 0.02 N s (0.1 % of the impulse): the momentum read from
    the state is m J_com(q) v, and semi-implicit Euler updates v with J at the old q (both
    measured residual: 5.6e-3 N s in MuJoCo, 4.2e-3 in PyBullet, halving with the timestep)."""
    push = Push(start=0.05, duration=0.1, force_in_world=(150.0, -80.0, 40.0), link="utorso")
    spec = WorldSpec(urdf_path=model.urdf_path, pushes=(push,), engine=engine)
    q0 = model.standing_configuration()
    with make_world(spec, model.joint_names) as world:
        world.reset(q0[7:])
        if engine == "mujoco":  # test-only lift before the first step
            world.data.qpos[2] += 20.0
            mujoco.mj_forward(world.model, world.data)
        else:
            pos, orn = p.getBasePositionAndOrientation(world.robot, physicsClientId=world.client)
            p.resetBasePositionAndOrientation(
                world.robot, [pos[0], pos[1], pos[2] + 20], orn, physicsClientId=world.client
            )
        start = _linear_momentum(model, world)
        gravity = np.array([0.0, 0.0, -9.81 * model.total_mass])
        for k in range(250):
            world.step(np.zeros(len(model.joint_names)))
            active = world.push_arrows()
            assert bool(active) == push.active(world.time)
            if engine == "mujoco":  # the step just taken had a force iff it was in the window
                assert world.data.xfrc_applied.any() == push.active(world.time - world.dt)
            if active:
                np.testing.assert_allclose(active[0][1], push.force_in_world)
                np.testing.assert_allclose(active[0][0], _link_com(world, "utorso"), atol=1e-9)
            if k in (30, 249):  # before the push; long after it
                impulse = np.array(push.force_in_world) * (push.duration if k == 249 else 0.0)
                expected = start + impulse + gravity * world.time
                np.testing.assert_allclose(_linear_momentum(model, world), expected, rtol=0, atol=0.02)
        assert world.non_foot_ground_contacts() == [] and world.foot_contact_forces() == {"l_foot": 0, "r_foot": 0}


def _link_com(world, link: str) -> np.ndarray:
    if isinstance(world, MujocoWorld):
        return world._kinematics().xipos[world._body_of_link[link]]
    return np.array(p.getLinkState(world.robot, world.link_index[link], physicsClientId=world.client)[0])


def test_torque_clip_and_servo_as_pybullet(model: RobotModel) -> None:
    """Torques beyond the effort limits are clipped; the servo and the torque noise (same seed,
    same stream) add the same as PyBullet's."""
    spec = WorldSpec(
        urdf_path=model.urdf_path, servo_gains=upper_body_servo_gains(model.joint_names), torque_noise_nm=3.0, seed=7
    )
    q0 = model.standing_configuration()
    command = np.random.default_rng(0).normal(0.0, 2000.0, len(model.joint_names))
    applied = {}
    for engine in ("mujoco", "pybullet"):
        with make_world(replace(spec, engine=engine), model.joint_names) as world:
            world.reset(q0[7:] + 0.01)
            applied[engine] = world.step(command)
            if engine == "mujoco":
                np.testing.assert_allclose(world.data.actuator_force[world._ctrl_idx], applied[engine])
    np.testing.assert_array_equal(applied["mujoco"], applied["pybullet"])
    assert np.all(np.abs(applied["mujoco"]) <= model.effort_limit)
    assert np.any(np.abs(applied["mujoco"]) == model.effort_limit)


@pytest.mark.parametrize(
    "terrain",
    [
        TerrainSpec(kind="rough", amplitude=0.05, wavelength=1.0, seed=3),
        TerrainSpec(kind="slope", start=1.0, increment=0.02, every=1.0, max=0.1),
    ],
)
def test_height_field_is_the_terrain(model: RobotModel, terrain: TerrainSpec) -> None:
    """The ground's vertices (a ray down on the ground geoms: the bevelled pieces, and the
    height field beyond them) are terrain.py's heights; between them the surface is PyBullet's
    (the same triangles, the same diagonal) and the bilinear height_at within 1 mm."""
    spec = WorldSpec(urdf_path=model.urdf_path, terrain=terrain, extent_x=(-3.0, 8.0), extent_y=(-2.0, 2.0))
    rng = np.random.default_rng(0)
    with MujocoWorld(spec, model.joint_names) as mj, World(spec, model.joint_names) as pb:
        p.resetBasePositionAndOrientation(pb.robot, [100, 100, 5], [0, 0, 0, 1], physicsClientId=pb.client)
        grid = mj.height_grid
        np.testing.assert_array_equal(grid.heights, pb.height_grid.heights)

        ground_only = np.zeros(6, np.uint8)
        ground_only[GROUND_GROUP] = 1
        hit_geom = np.zeros(1, np.int32)

        def mj_height(x: float, y: float) -> float:
            down = np.array([0.0, 0.0, -1.0])
            distance = mujoco.mj_ray(mj.model, mj.data, np.array([x, y, 10.0]), down, ground_only, 1, -1, hit_geom)
            assert mj.model.geom_bodyid[hit_geom[0]] == 0
            return 10.0 - distance

        nx, ny = grid.heights.shape
        for i, j in zip(rng.integers(1, nx - 1, 50), rng.integers(1, ny - 1, 50), strict=True):
            x, y = grid.x0 + i * grid.cell, grid.y0 + j * grid.cell
            assert mj_height(x, y) == pytest.approx(grid.heights[i, j], abs=1e-6)
        for x, y in zip(rng.uniform(-2.5, 7.5, 100), rng.uniform(-1.5, 1.5, 100), strict=True):
            hit = p.rayTest([x, y, 10.0], [x, y, -10.0], physicsClientId=pb.client)[0]
            assert hit[0] == pb.ground
            assert mj_height(x, y) == pytest.approx(hit[3][2], abs=1e-3)
            assert mj_height(x, y) == pytest.approx(mj.ground_height(x, y), abs=1e-3)


def test_model_errors_on_the_simulated_robot(model: RobotModel) -> None:
    spec = WorldSpec(urdf_path=model.urdf_path, added_mass={"utorso": 5.0}, link_length={"l_uleg": 0.03})
    with MujocoWorld(spec, model.joint_names) as world, World(spec, model.joint_names) as pb:
        m = world.model
        utorso = world._body_of_link["utorso"]
        assert m.body_mass[utorso] == pytest.approx(52.007 + 5.0)
        assert m.body_subtreemass[1] == pytest.approx(model.total_mass + 5.0)
        knee = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "l_lleg")
        nominal = model.model.jointPlacements[model.model.getJointId("l_leg_kny")].translation
        assert np.linalg.norm(m.body_pos[knee]) == pytest.approx(np.linalg.norm(nominal) + 0.03)
        q0 = model.standing_configuration()
        world.reset(q0[7:])
        pb.reset(q0[7:])
        np.testing.assert_allclose(world.link_poses()[0], pb.link_poses()[0], atol=1e-6)
    with pytest.raises(WalkctlError, match="step"):
        world = MujocoWorld(WorldSpec(urdf_path=model.urdf_path), model.joint_names)
        world.step(np.zeros(len(model.joint_names)))
        world.reset(q0[7:])
