"""The simulated world: PyBullet, the robot, the ground, and the on-board joint servos.

The only module that talks to PyBullet. It knows nothing of the controller: it takes joint
torques by name order, applies them within the URDF effort limits, steps at the experiment's
timestep and reports what a robot's sensors would (joint states, base pose and twist).
"""

from __future__ import annotations

import math
import tempfile
from collections.abc import Sequence
from itertools import chain
from pathlib import Path

import numpy as np

from walkctl import WalkctlError
from walkctl.constants import GRAVITY
from walkctl.robot.state import Observation
from walkctl.sim._pybullet import pybullet as p
from walkctl.sim._pybullet import quiet_stdout
from walkctl.sim.base import (
    FOOT_LINKS,
    NO_CONTACT_FORCES,
    NO_CONTACT_POINTS,
    FootContact,
    WorldSpec,
    sole_corners_in_foot,
)
from walkctl.sim.perturbations import Push, active_pushes, apply_model_errors, replacement_pushes
from walkctl.sim.servo import JointDrive
from walkctl.sim.terrain import HeightGrid, rough_heights, slope_heights

_ORIGIN = (0.0, 0.0, 0.0)


def _quat_to_matrix(quat_xyzw: Sequence[float]) -> np.ndarray:
    return np.array(p.getMatrixFromQuaternion(quat_xyzw)).reshape(3, 3)


class World:
    """PyBullet world with the robot standing at the origin (``reset``) and a torque interface."""

    def __init__(self, spec: WorldSpec, joint_names: Sequence[str]) -> None:
        self.spec = spec
        self.dt = spec.timestep
        self.time = 0.0
        self.step_count = 0
        with quiet_stdout():
            self.client = p.connect(p.GUI if spec.gui else p.DIRECT)
        if self.client < 0:
            raise WalkctlError("could not start PyBullet (with --gui, is a display available?)")
        cid = self.client
        p.resetSimulation(physicsClientId=cid)
        p.setGravity(0, 0, -GRAVITY, physicsClientId=cid)
        p.setTimeStep(self.dt, physicsClientId=cid)
        self.height_grid: HeightGrid | None = None
        self.ground = self._build_ground()
        self.robot = self._load_robot()
        self._index_joints(joint_names)
        self._pushes = tuple(spec.pushes)
        for push in self._pushes:
            if push.link not in self.link_index:
                raise WalkctlError(f"perturbations.pushes: no link {push.link!r}; links are {sorted(self.link_index)}")

    # --- building ------------------------------------------------------------------------------

    def _build_ground(self) -> int:
        cid, t = self.client, self.spec.terrain
        if t.kind == "flat":
            shape = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
            ground = p.createMultiBody(0, shape, physicsClientId=cid)
        else:
            cell = 0.05
            if t.kind == "rough":
                grid = rough_heights(self.spec.extent_x, self.spec.extent_y, cell, t.amplitude, t.wavelength, t.seed)
            elif t.kind == "slope":
                grid = slope_heights(self.spec.extent_x, self.spec.extent_y, cell, t.start, t.increment, t.every, t.max)
            else:
                raise WalkctlError(f"world.terrain.kind: expected flat, rough or slope, got {t.kind!r}")
            self.height_grid = grid
            nx, ny = grid.heights.shape
            # PyBullet's heightfield: data[i + j*rows] at column-major (x fastest), centred on the
            # body origin in x, y and on (min + max) / 2 in z.
            shape = p.createCollisionShape(
                p.GEOM_HEIGHTFIELD,
                meshScale=[cell, cell, 1.0],
                heightfieldData=grid.heights.T.ravel().tolist(),
                numHeightfieldRows=nx,
                numHeightfieldColumns=ny,
                physicsClientId=cid,
            )
            center = [
                grid.x0 + cell * (nx - 1) / 2,
                grid.y0 + cell * (ny - 1) / 2,
                (grid.heights.max() + grid.heights.min()) / 2,
            ]
            ground = p.createMultiBody(0, shape, basePosition=center, physicsClientId=cid)
        p.changeDynamics(ground, -1, lateralFriction=self.spec.friction, physicsClientId=cid)
        return ground

    def _load_robot(self) -> int:
        text = Path(self.spec.urdf_path).read_text()
        if self.spec.added_mass or self.spec.link_length:
            text = apply_model_errors(text, self.spec.added_mass or {}, self.spec.link_length or {})
        self._urdf_text = text
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "robot.urdf"
            path.write_text(text)
            return p.loadURDF(str(path), flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=self.client)

    def _index_joints(self, joint_names: Sequence[str]) -> None:
        cid, body = self.client, self.robot
        by_name: dict[str, int] = {}
        self.link_index: dict[str, int] = {p.getBodyInfo(body, physicsClientId=cid)[0].decode(): -1}
        self.effort_limit_by_name: dict[str, float] = {}
        for i in range(p.getNumJoints(body, physicsClientId=cid)):
            info = p.getJointInfo(body, i, physicsClientId=cid)
            self.link_index[info[12].decode()] = i
            if info[2] == p.JOINT_REVOLUTE:
                by_name[info[1].decode()] = i
                self.effort_limit_by_name[info[1].decode()] = info[10]
        missing = sorted(set(joint_names) - set(by_name))
        if missing:
            raise WalkctlError(f"the simulated robot lacks joints {missing}")
        self.joint_names = list(joint_names)
        self.joint_indices = [by_name[n] for n in self.joint_names]
        self.effort_limit = np.array([self.effort_limit_by_name[n] for n in self.joint_names])
        self.link_names = list(self.link_index)
        self._link_state_indices = [self.link_index[n] for n in self.link_names[1:]]
        self.foot_link_indices = {self.link_index[n] for n in FOOT_LINKS}
        self._foot_links = tuple((n, self.link_index[n]) for n in FOOT_LINKS)
        self._contacts_step, self._contacts = -1, ()
        dyn = p.getDynamicsInfo(body, -1, physicsClientId=cid)
        self._base_inertial_position_in_link = np.array(dyn[3])
        self._base_inertial_quaternion_in_link = np.array(dyn[4])
        self._quat_link_in_inertial = p.invertTransform([0, 0, 0], self._base_inertial_quaternion_in_link)[1]
        # No hidden forces: PyBullet's default 0.04 velocity damping (a property of the whole
        # multibody, set through the base) off.
        p.changeDynamics(body, -1, linearDamping=0.0, angularDamping=0.0, physicsClientId=cid)
        for link in range(-1, p.getNumJoints(body, physicsClientId=cid)):
            # PyBullet multiplies the two bodies' coefficients: robot 1.0 x ground = world.friction.
            p.changeDynamics(body, link, lateralFriction=1.0, physicsClientId=cid)
        # PyBullet starts every joint with a velocity motor: switch them off for torque control.
        p.setJointMotorControlArray(
            body, self.joint_indices, p.VELOCITY_CONTROL, forces=[0.0] * len(self.joint_indices), physicsClientId=cid
        )
        self.drive = JointDrive(
            self.joint_names,
            self.effort_limit,
            dict(self.spec.servo_gains or {}),
            self.spec.torque_noise_nm,
            self.spec.seed,
        )
        self._joint_cache: tuple[int, np.ndarray, np.ndarray] | None = None
        self._base_cache: tuple[int, tuple[np.ndarray, np.ndarray, tuple]] | None = None

    def reset(
        self, joint_positions: np.ndarray, base_xy: tuple[float, float] = (0.0, 0.0), clearance: float = 0.0005
    ) -> None:
        """Place the robot (before the first step only): joints at ``joint_positions``, the
        pelvis link frame upright above ``base_xy``, the lowest sole corner ``clearance``
        above the ground under it. Zero velocity."""
        if self.step_count:
            raise WalkctlError("World.reset is only allowed before the first step (honest physics)")
        cid, body = self.client, self.robot
        for idx, q in zip(self.joint_indices, joint_positions, strict=True):
            p.resetJointState(body, idx, q, 0.0, physicsClientId=cid)
        # PyBullet's base pose is its inertial frame, offset *and rotated* from the link frame.
        pos_inertial, quat_inertial = p.multiplyTransforms(
            [base_xy[0], base_xy[1], 2.0],
            [0, 0, 0, 1],
            self._base_inertial_position_in_link,
            self._base_inertial_quaternion_in_link,
        )
        p.resetBasePositionAndOrientation(body, pos_inertial, quat_inertial, physicsClientId=cid)
        lift = -math.inf
        for link in FOOT_LINKS:
            state = p.getLinkState(body, self.link_index[link], computeForwardKinematics=True, physicsClientId=cid)
            corners = np.array(state[4]) + sole_corners_in_foot(self._urdf_text, link) @ _quat_to_matrix(state[5]).T
            lift = max(lift, max(self.ground_height(c[0], c[1]) - c[2] for c in corners))
        pos, orn = p.getBasePositionAndOrientation(body, physicsClientId=cid)
        p.resetBasePositionAndOrientation(body, [pos[0], pos[1], pos[2] + lift + clearance], orn, physicsClientId=cid)
        p.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=cid)
        self.drive.hold(joint_positions)
        self._joint_cache = self._base_cache = None
        self._contacts_step = -1

    # --- the loop ------------------------------------------------------------------------------

    def ground_height(self, x: float, y: float) -> float:
        return 0.0 if self.height_grid is None else self.height_grid.height_at(x, y)

    def _joint_states(self, fresh: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Joint positions and velocities now. ``fresh=False`` reuses what ``observe`` read at
        this same step (the servo in ``step`` runs right after the loop's ``observe``)."""
        if fresh or self._joint_cache is None or self._joint_cache[0] != self.step_count:
            states = p.getJointStates(self.robot, self.joint_indices, physicsClientId=self.client)
            positions = np.array([state[0] for state in states])
            velocities = np.array([state[1] for state in states])
            self._joint_cache = (self.step_count, positions, velocities)
        return self._joint_cache[1], self._joint_cache[2]

    def _base_link_pose(self, fresh: bool = True) -> tuple[np.ndarray, np.ndarray, tuple]:
        """The pelvis link frame: position, quaternion xyzw, and PyBullet's base (inertial) position.
        ``fresh=False`` reuses what ``observe`` read at this same step (``link_poses``, for the
        recorder, runs after the loop's ``observe``); the arrays are read, never written."""
        if not fresh and self._base_cache is not None and self._base_cache[0] == self.step_count:
            return self._base_cache[1]
        com_pos, quat = p.getBasePositionAndOrientation(self.robot, physicsClientId=self.client)
        # The base pose PyBullet reports is the inertial frame (CoM); the URDF link frame is offset.
        _, quat_link = p.multiplyTransforms(_ORIGIN, quat, _ORIGIN, self._quat_link_in_inertial)
        rot_link = _quat_to_matrix(quat_link)
        position_link = np.array(com_pos) - rot_link @ self._base_inertial_position_in_link
        pose = position_link, np.array(quat_link), com_pos
        self._base_cache = (self.step_count, pose)
        return pose

    def observe(self) -> Observation:
        """True state (sensor noise and delay are added by the caller)."""
        q, v = self._joint_states()
        position_link, quat_link, com_pos = self._base_link_pose()
        lin, ang = p.getBaseVelocity(self.robot, physicsClientId=self.client)
        # omega x r with r from the base's CoM to the link frame, in Python floats (the same IEEE
        # operations as NumPy's, element by element, without its per-call cost on 3-vectors)
        px, py, pz = position_link.tolist()
        rx, ry, rz = px - com_pos[0], py - com_pos[1], pz - com_pos[2]
        wx, wy, wz = ang
        linear_link = np.array(
            (lin[0] + (wy * rz - wz * ry), lin[1] + (wz * rx - wx * rz), lin[2] + (wx * ry - wy * rx))
        )
        return Observation(self.time, q, v, position_link, quat_link, linear_link, np.array(ang))

    def step(self, commanded_torques: np.ndarray) -> np.ndarray:
        """Apply torques (joint order of the world) for one timestep and step. The on-board
        servos add their PD on the upper body; noise is added; the sum is clipped to the URDF
        effort limits. Returns the torques applied [N m]."""
        cid, body = self.client, self.robot
        q, v = self._joint_states(fresh=False) if self.drive.needs_joint_state else (None, None)
        tau = self.drive.torques(commanded_torques, q, v)
        p.setJointMotorControlArray(
            body, self.joint_indices, p.TORQUE_CONTROL, forces=tau.tolist(), physicsClientId=cid
        )
        for push in active_pushes(self._pushes, self.time) if self._pushes else ():
            link = self.link_index[push.link]
            point = (
                p.getBasePositionAndOrientation(body, physicsClientId=cid)[0]
                if link == -1
                else p.getLinkState(body, link, physicsClientId=cid)[0]
            )
            p.applyExternalForce(body, link, push.force_in_world, point, p.WORLD_FRAME, physicsClientId=cid)
        p.stepSimulation(physicsClientId=cid)
        self.step_count += 1
        self.time = self.step_count * self.dt
        return tau

    def add_push(self, push: Push) -> None:
        """Schedule one more push, applied by :meth:`step` like the spec's pushes (an external
        force on the link's origin while it is active)."""
        if push.link not in self.link_index:
            raise WalkctlError(f"push: no link {push.link!r}; links are {sorted(self.link_index)}")
        self._pushes = (*self._pushes, push)

    def replace_pushes(self, pushes: Sequence[Push]) -> None:
        """Replace every scheduled push by ``pushes``, before any old or new one has acted (a
        sweep's shared prefix, walkctl/sweep/prefix.py: a run continued with other push forces
        from a state no push has touched yet)."""
        self._pushes = replacement_pushes(self._pushes, pushes, self.step_count, self.dt, self.link_index)

    def push_arrows(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """(application point, force) of the pushes acting now (for the recording)."""
        out = []
        for push in active_pushes(self._pushes, self.time) if self._pushes else ():
            link = self.link_index[push.link]
            point = (
                p.getBasePositionAndOrientation(self.robot, physicsClientId=self.client)[0]
                if link == -1
                else p.getLinkState(self.robot, link, physicsClientId=self.client)[0]
            )
            out.append((np.array(point), np.array(push.force_in_world, float)))
        return out

    def _ground_contacts(self) -> tuple:
        """``getContactPoints(robot, ground)`` of the last step, read once per step (the fall
        rule and the metrics both ask every tick)."""
        if self._contacts_step != self.step_count:
            self._contacts = p.getContactPoints(self.robot, self.ground, physicsClientId=self.client)
            self._contacts_step = self.step_count
        return self._contacts

    def non_foot_ground_contacts(self) -> list[str]:
        """Names of robot links other than the feet touching the ground now."""
        names = {c[3] for c in self._ground_contacts() if c[3] not in self.foot_link_indices}
        return sorted(self.link_names[[*self.link_index.values()].index(i)] for i in names)

    def foot_contact_forces(self) -> dict[str, float]:
        """Total normal force [N] of each foot on the ground."""
        out = dict.fromkeys(FOOT_LINKS, 0.0)
        for c in self._ground_contacts():
            for name in FOOT_LINKS:
                if c[3] == self.link_index[name]:
                    out[name] += c[9]
        return out

    def foot_contacts(self) -> dict[str, FootContact]:
        """Each foot's contact over the last step (``getContactPoints``, robot as body A): the
        force on the foot is, per point, ``normalForce`` along ``contactNormalOnB`` (from the
        ground to the robot) plus the two lateral friction forces along their directions; the
        points are on the ground (``positionOnB``)."""
        contacts = self._ground_contacts()
        out = {}
        for name, link in self._foot_links:
            rows = [c for c in contacts if c[3] == link]
            if not rows:
                out[name] = FootContact(np.zeros(3), NO_CONTACT_POINTS, NO_CONTACT_FORCES)
                continue
            fx = fy = fz = 0.0
            for c in rows:  # Python floats: a handful of points, NumPy's per-call cost would dominate
                fn, f1, f2, n, d1, d2 = c[9], c[10], c[12], c[7], c[11], c[13]
                fx += fn * n[0] + f1 * d1[0] + f2 * d2[0]
                fy += fn * n[1] + f1 * d1[1] + f2 * d2[1]
                fz += fn * n[2] + f1 * d1[2] + f2 * d2[2]
            out[name] = FootContact(
                np.array((fx, fy, fz)), np.array([c[6] for c in rows]), np.array([c[9] for c in rows])
            )
        return out

    def link_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """URDF link frame positions (L, 3) and quaternions xyzw (L, 4), in ``link_names`` order."""
        position_base, quat_base, _ = self._base_link_pose(fresh=False)
        states = p.getLinkStates(self.robot, self._link_state_indices, physicsClientId=self.client)
        n = len(states) + 1
        # one flat pass over PyBullet's tuples (np.array on a list of tuples costs ~1.5x this)
        positions = np.fromiter(chain(position_base, *(s[4] for s in states)), float, 3 * n).reshape(n, 3)
        quaternions = np.fromiter(chain(quat_base, *(s[5] for s in states)), float, 4 * n).reshape(n, 4)
        return positions, quaternions

    def link_world_position(self, link: str) -> np.ndarray:
        idx = self.link_index[link]
        if idx == -1:
            return self._base_link_pose()[0]
        return np.array(p.getLinkState(self.robot, idx, physicsClientId=self.client)[4])

    def link_z_axis_in_world_z(self, link: str) -> float:
        """The world z component of the link frame's z axis (the cosine of its tilt):
        ``link_world_rotation(link)[2, 2]`` without building the matrix."""
        idx = self.link_index[link]
        quat = (
            self._base_link_pose()[1] if idx == -1 else p.getLinkState(self.robot, idx, physicsClientId=self.client)[5]
        )
        return p.getMatrixFromQuaternion(quat)[8]  # row-major: [8] is (2, 2)

    def link_world_rotation(self, link: str) -> np.ndarray:
        idx = self.link_index[link]
        if idx == -1:
            return _quat_to_matrix(self._base_link_pose()[1])
        return _quat_to_matrix(p.getLinkState(self.robot, idx, physicsClientId=self.client)[5])

    def close(self) -> None:
        if self.client >= 0 and p.isConnected(self.client):
            p.disconnect(self.client)
        self.client = -1

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
