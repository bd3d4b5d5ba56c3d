"""The simulator (PyBullet) and the controller's model (Pinocchio) load the same robot."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_joint_positions, random_quaternion_xyzw

from walkctl.robot.model import (
    SIDE_PREFIX,
    SIDES,
    SOLE_CENTER_IN_FOOT,
    RobotModel,
    state_from_observation,
    states_from_observations,
)
from walkctl.robot.state import Observation
from walkctl.sim._pybullet import pybullet as p
from walkctl.sim._pybullet import quiet_stdout
from walkctl.sim.base import WorldSpec
from walkctl.sim.world import World

RTOL = 1e-6


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-12))


@pytest.fixture(scope="module")
def fixed_base(model: RobotModel):
    """PyBullet client with the robot's base fixed, joints indexed by name."""
    with quiet_stdout():
        cid = p.connect(p.DIRECT)
    p.setGravity(0, 0, -9.81, physicsClientId=cid)
    body = p.loadURDF(str(model.urdf_path), useFixedBase=True, flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid)
    index = {}
    for i in range(p.getNumJoints(body, physicsClientId=cid)):
        info = p.getJointInfo(body, i, physicsClientId=cid)
        if info[2] == p.JOINT_REVOLUTE:
            index[info[1].decode()] = (i, info[3] - 7)  # (joint index, dof index in PyBullet's order)
    # PyBullet reports a fixed base's mass as 0: read link masses from a free copy
    free = p.loadURDF(
        str(model.urdf_path), basePosition=[0, 0, 50], flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid
    )
    masses = [
        p.getDynamicsInfo(free, i, physicsClientId=cid)[0] for i in range(-1, p.getNumJoints(free, physicsClientId=cid))
    ]
    yield cid, body, index, np.array(masses)
    p.disconnect(cid)


def test_total_mass(model: RobotModel, fixed_base) -> None:
    *_, masses = fixed_base
    assert sum(masses) == pytest.approx(model.total_mass, rel=1e-9)
    assert 147.0 < model.total_mass < 149.0  # ~148 kg with the head (reference README)


def _pybullet_dofs(index: dict, model: RobotModel) -> np.ndarray:
    """For each Pinocchio joint (model order), its dof index in PyBullet's mass matrix."""
    order = sorted(index.values(), key=lambda x: x[0])
    dof_of_joint = {j: k for k, (j, _) in enumerate(order)}
    return np.array([dof_of_joint[index[name][0]] for name in model.joint_names])


@pytest.mark.parametrize("seed", range(5))
def test_mass_matrix_gravity_com_and_soles(model: RobotModel, fixed_base, seed: int) -> None:
    cid, body, index, masses = fixed_base
    rng = np.random.default_rng(seed)
    qj = random_joint_positions(model, rng)
    base_pos, base_quat = rng.normal(size=3), random_quaternion_xyzw(rng)
    # PyBullet's base pose is the inertial frame's: convert from the URDF link frame
    dyn = p.getDynamicsInfo(body, -1, physicsClientId=cid)
    pos_in, quat_in = p.multiplyTransforms(base_pos, base_quat, dyn[3], dyn[4])
    p.resetBasePositionAndOrientation(body, pos_in, quat_in, physicsClientId=cid)
    for name, value in zip(model.joint_names, qj, strict=True):
        p.resetJointState(body, index[name][0], value, 0.0, physicsClientId=cid)
    order = sorted(index.values(), key=lambda x: x[0])
    qj_bullet = [qj[model.joint_names.index(next(n for n, v in index.items() if v == jv))] for jv in order]
    dofs = _pybullet_dofs(index, model)

    q = model.configuration(base_pos, base_quat, qj)
    mass = pin.crba(model.model, model.data, q)
    mass = np.triu(mass) + np.triu(mass, 1).T
    mass_bullet = np.array(p.calculateMassMatrix(body, qj_bullet, physicsClientId=cid))
    assert _rel(mass_bullet[np.ix_(dofs, dofs)], mass[6:, 6:]) < RTOL

    # PyBullet's inverse dynamics takes the fixed base as upright: compare there
    q_upright = model.configuration(base_pos, np.array([0.0, 0.0, 0.0, 1.0]), qj)
    gravity = pin.computeGeneralizedGravity(model.model, model.data, q_upright)
    zeros = [0.0] * len(qj_bullet)
    gravity_bullet = np.array(p.calculateInverseDynamics(body, qj_bullet, zeros, zeros, physicsClientId=cid))
    assert _rel(gravity_bullet[dofs], gravity[6:]) < RTOL

    com = model.com(q)
    links = range(-1, p.getNumJoints(body, physicsClientId=cid))
    weighted = np.zeros(3)
    for i, m in zip(links, masses, strict=True):
        pos = (
            p.getBasePositionAndOrientation(body, physicsClientId=cid)[0]
            if i == -1
            else p.getLinkState(body, i, computeForwardKinematics=True, physicsClientId=cid)[0]
        )
        weighted += m * np.array(pos)
    assert _rel(weighted / model.total_mass, com) < RTOL

    soles = model.sole_positions(q)
    for side in SIDES:
        link = next(
            i
            for i in range(p.getNumJoints(body, physicsClientId=cid))
            if p.getJointInfo(body, i, physicsClientId=cid)[12].decode() == f"{SIDE_PREFIX[side]}_foot"
        )
        state = p.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=cid)
        sole = np.array(state[4]) + np.array(p.getMatrixFromQuaternion(state[5])).reshape(3, 3) @ SOLE_CENTER_IN_FOOT
        assert _rel(sole, soles[side]) < RTOL


def test_base_pose_and_twist_conversion(model: RobotModel) -> None:
    """World.observe (PyBullet: inertial frame, world twist) -> Pinocchio (link frame, local
    twist) gives every link frame's pose and velocity as PyBullet computes them."""
    rng = np.random.default_rng(7)
    world = World(WorldSpec(urdf_path=model.urdf_path), model.joint_names)
    try:
        world.reset(random_joint_positions(model, rng))
        cid, body = world.client, world.robot
        # a random twist of the base CoM and random joint velocities (test set-up, not a run)
        p.resetBaseVelocity(body, rng.normal(size=3).tolist(), rng.normal(size=3).tolist(), physicsClientId=cid)
        qd = rng.normal(size=len(model.joint_names))
        for idx, qdi, qi in zip(world.joint_indices, qd, world.observe().joint_positions, strict=True):
            p.resetJointState(body, idx, qi, qdi, physicsClientId=cid)
        obs = world.observe()
        q, v = state_from_observation(obs)
        pin.forwardKinematics(model.model, model.data, q, v)
        pin.updateFramePlacements(model.model, model.data)
        for name, link in world.link_index.items():
            if link == -1:
                continue
            state = p.getLinkState(
                body, link, computeLinkVelocity=True, computeForwardKinematics=True, physicsClientId=cid
            )
            fid = model.model.getFrameId(name)
            placement = model.data.oMf[fid]
            np.testing.assert_allclose(placement.translation, state[4], atol=1e-6)
            rot_bullet = np.array(p.getMatrixFromQuaternion(state[5])).reshape(3, 3)
            np.testing.assert_allclose(placement.rotation, rot_bullet, atol=1e-6)
            twist = pin.getFrameVelocity(model.model, model.data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            omega = np.array(state[7])
            # PyBullet reports the velocity of the link's CoM; move it to the link frame origin
            v_origin = np.array(state[6]) + np.cross(omega, placement.translation - np.array(state[0]))
            np.testing.assert_allclose(twist.angular, omega, atol=1e-6)
            np.testing.assert_allclose(twist.linear, v_origin, atol=1e-6)
    finally:
        world.close()


def test_the_batched_state_conversion_is_the_single_one_bitwise(model: RobotModel) -> None:
    """states_from_observations (the recorder's batches) gives bitwise the rows of
    state_from_observation, on quaternions a little off unit norm as a simulator hands them."""
    rng = np.random.default_rng(11)
    n_joints = len(model.joint_names)
    observations = [
        Observation(
            0.001 * k,
            random_joint_positions(model, rng),
            rng.normal(size=n_joints),
            rng.normal(size=3),
            random_quaternion_xyzw(rng) * (1.0 + rng.normal(scale=1e-9)),
            rng.normal(size=3),
            rng.normal(size=3),
        )
        for k in range(300)
    ]
    q_rows, v_rows = states_from_observations(observations)
    for obs, q_row, v_row in zip(observations, q_rows, v_rows, strict=True):
        q, v = state_from_observation(obs)
        assert np.array_equal(q_row, q) and np.array_equal(v_row, v)
