"""The controller's model of Atlas v3: Pinocchio, free-flyer base, joint maps by name.

Conventions (Pinocchio's):
  q = [position_base_in_world (3), quaternion_base_xyzw (4), joint positions (28)]
  v = [linear_velocity_base_in_base (3), angular_velocity_base_in_base (3), joint velocities (28)]
The base frame is the URDF ``pelvis`` link frame (not its centre of mass).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from walkctl import WalkctlError, resources
from walkctl.robot.state import Observation

SIDES = ("left", "right")
SIDE_PREFIX = {"left": "l", "right": "r"}
LEG_JOINTS = ("hpz", "hpx", "hpy", "kny", "aky", "akx")
#: Leg joint names in the order used by the controller and the recording.
LEG_JOINT_NAMES = tuple(f"{SIDE_PREFIX[s]}_leg_{j}" for s in SIDES for j in LEG_JOINTS)
#: Foot geometry [m] (reference collision box): sole centre in the foot (ankle) frame and size.
SOLE_CENTER_IN_FOOT = np.array([0.048, 0.0, -0.081119])
FOOT_LENGTH = 0.26
FOOT_WIDTH = 0.124887
_LOCAL = pin.ReferenceFrame.LOCAL


def urdf_path(model_name: str = "atlas_v3") -> Path:
    """The URDF of a robot model (shipped with the package: walkctl/resources.py)."""
    return resources.urdf_path(model_name)


def nominal_joint_positions(knee_rad: float = 0.5) -> dict[str, float]:
    """The standing posture: knees bent ``knee_rad``, hip and ankle pitch share it, arms down."""
    q = {f"{p}_leg_hpy": -knee_rad / 2 for p in "lr"}
    q |= {f"{p}_leg_kny": knee_rad for p in "lr"}
    q |= {f"{p}_leg_aky": -knee_rad / 2 for p in "lr"}
    q |= {"l_arm_shx": -1.3, "r_arm_shx": 1.3}
    return q


@dataclass(frozen=True)
class JointInfo:
    name: str
    idx_q: int  # index in Pinocchio's q
    idx_v: int  # index in Pinocchio's v
    effort_limit: float  # [N m]
    lower: float  # [rad]
    upper: float  # [rad]


class RobotModel:
    """Pinocchio model of the URDF with a free-flyer base and sole frames ``{l,r}_sole``."""

    def __init__(self, path: Path | None = None) -> None:
        self.urdf_path = Path(path) if path is not None else urdf_path()
        self.model = pin.buildModelFromUrdf(str(self.urdf_path), pin.JointModelFreeFlyer())
        self.data = self.model.createData()
        m = self.model
        self.joints: dict[str, JointInfo] = {}
        for jid in range(2, m.njoints):  # 0 = universe, 1 = free flyer
            jm = m.joints[jid]
            self.joints[m.names[jid]] = JointInfo(
                m.names[jid],
                jm.idx_q,
                jm.idx_v,
                float(m.effortLimit[jm.idx_v]),
                float(m.lowerPositionLimit[jm.idx_q]),
                float(m.upperPositionLimit[jm.idx_q]),
            )
        #: Actuated joint names in Pinocchio's order (v[6:]).
        self.joint_names: list[str] = list(self.joints)
        self.nq, self.nv = m.nq, m.nv
        self.effort_limit = np.array([self.joints[n].effort_limit for n in self.joint_names])
        for side in SIDES:
            foot = f"{SIDE_PREFIX[side]}_foot"
            fid = m.getFrameId(foot)
            frame = m.frames[fid]
            placement = frame.placement * pin.SE3(np.eye(3), SOLE_CENTER_IN_FOOT)
            m.addFrame(
                pin.Frame(f"{SIDE_PREFIX[side]}_sole", frame.parentJoint, fid, placement, pin.FrameType.OP_FRAME)
            )
        self.data = m.createData()
        self.sole_frame_id = {s: m.getFrameId(f"{SIDE_PREFIX[s]}_sole") for s in SIDES}
        self.total_mass = float(pin.computeTotalMass(m))
        self._zero_v = np.zeros(self.nv)
        # flat indices of the strict lower triangle and of its mirror in the upper one
        lower = np.tril_indices(self.nv, -1)
        self._lower_flat = np.ravel_multi_index(lower, (self.nv, self.nv))
        self._upper_flat = np.ravel_multi_index((lower[1], lower[0]), (self.nv, self.nv))
        self._sole_ids = tuple((s, self.sole_frame_id[s]) for s in SIDES)
        #: v-indices of the 12 leg joints (LEG_JOINT_NAMES order).
        self.leg_v_indices = np.array([self.joints[n].idx_v for n in LEG_JOINT_NAMES])
        #: v-indices of the 16 upper-body joints, in model order.
        self.upper_v_indices = np.array([self.joints[n].idx_v for n in self.joint_names if n not in LEG_JOINT_NAMES])

    def joint_vector(self, values: dict[str, float]) -> np.ndarray:
        """Joint positions by name -> array in Pinocchio order (missing names are 0)."""
        out = np.zeros(len(self.joint_names))
        for name, value in values.items():
            if name not in self.joints:
                raise WalkctlError(f"unknown joint {name!r}; joints are {self.joint_names}")
            out[self.joint_names.index(name)] = value
        return out

    def configuration(self, position_base_in_world, quaternion_base_xyzw, joint_positions: np.ndarray) -> np.ndarray:
        return np.concatenate([position_base_in_world, quaternion_base_xyzw, joint_positions])

    def standing_configuration(self, knee_rad: float = 0.5) -> np.ndarray:
        """Nominal stance with both soles flat on z = 0 (pelvis above the sole midpoint)."""
        q = self.configuration(
            np.zeros(3), np.array([0, 0, 0, 1.0]), self.joint_vector(nominal_joint_positions(knee_rad))
        )
        pin.framesForwardKinematics(self.model, self.data, q)
        soles = [self.data.oMf[self.sole_frame_id[s]].translation for s in SIDES]
        q[0:3] -= (soles[0] + soles[1]) / 2
        return q

    def update(self, q: np.ndarray, v: np.ndarray) -> RobotState:
        """All the kinematics and dynamics a control tick needs, computed once."""
        return _compute_state(self, q, v)

    def com(self, q: np.ndarray) -> np.ndarray:
        return pin.centerOfMass(self.model, self.data, q).copy()

    def sole_positions(self, q: np.ndarray) -> dict[str, np.ndarray]:
        pin.framesForwardKinematics(self.model, self.data, q)
        return {s: self.data.oMf[self.sole_frame_id[s]].translation.copy() for s in SIDES}


def _rotation_entries(x, y, z, w) -> tuple:
    """The nine entries of a unit quaternion's rotation matrix, row by row: of Python floats
    (one quaternion) or of arrays (many, element by element), by the same IEEE operations."""
    return (
        *(1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
        *(2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
        *(2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)),
    )


def rotation_from_quaternion_xyzw(quat: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion (x, y, z, w)."""
    x, y, z, w = quat.tolist() if isinstance(quat, np.ndarray) else quat  # Python floats: faster, same IEEE ops
    # rows of the matrix, built flat (one conversion instead of a nested one)
    return np.array(_rotation_entries(x, y, z, w)).reshape(3, 3)


def state_from_observation(obs: Observation) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio (q, v) from an :class:`~walkctl.robot.state.Observation` whose joint arrays
    are in Pinocchio order. The twist goes from world (PyBullet) to the base frame (Pinocchio)."""
    quat = np.asarray(obs.quaternion_base_in_world_xyzw, float)
    quat = quat / math.sqrt(quat.dot(quat))  # what np.linalg.norm computes for a vector
    rotation_base_to_world = rotation_from_quaternion_xyzw(quat)
    q = np.concatenate([obs.position_base_in_world, quat, obs.joint_positions])
    v = np.concatenate(
        [
            rotation_base_to_world.T @ obs.linear_velocity_base_in_world,
            rotation_base_to_world.T @ obs.angular_velocity_base_in_world,
            obs.joint_velocities,
        ]
    )
    return q, v


def states_from_observations(observations: Sequence[Observation]) -> tuple[np.ndarray, np.ndarray]:
    """:func:`state_from_observation` of many observations at once: rows of q (n, nq) and v
    (n, nv). The same operations, element by element, as one observation at a time (the
    norm's dot product per row, the rotation's entries and its transpose's products as NumPy
    does them for one), so the same bits; ~4x faster per observation in batches of 100."""
    quat = np.array([o.quaternion_base_in_world_xyzw for o in observations], float)
    quat /= np.sqrt(np.array([row.dot(row) for row in quat]))[:, None]
    rotation_base_to_world = np.stack(_rotation_entries(*quat.T), axis=1).reshape(-1, 3, 3)
    to_base = rotation_base_to_world.transpose(0, 2, 1)
    linear = np.array([o.linear_velocity_base_in_world for o in observations], float)[:, :, None]
    angular = np.array([o.angular_velocity_base_in_world for o in observations], float)[:, :, None]
    q = np.concatenate(
        [
            np.array([o.position_base_in_world for o in observations], float),
            quat,
            np.array([o.joint_positions for o in observations], float),
        ],
        axis=1,
    )
    v = np.concatenate(
        [
            (to_base @ linear)[:, :, 0],
            (to_base @ angular)[:, :, 0],
            np.array([o.joint_velocities for o in observations], float),
        ],
        axis=1,
    )
    return q, v


@dataclass
class RobotState:
    """One tick's kinematics and dynamics, computed once (``RobotModel.update``) and read by
    every task and constraint. Arrays belong to the snapshot; treat them as read-only.

    Frames: ``*_local`` quantities are in the sole frame (6D: linear then angular);
    Jacobians map v (34) to spatial velocity; ``*_bias`` are J-dot v (classical accelerations
    at qdd = 0).
    """

    q: np.ndarray
    v: np.ndarray
    mass_matrix: np.ndarray  # M (nv, nv)
    nonlinear_effects: np.ndarray  # h = C v + g (nv,)
    position_com_in_world: np.ndarray
    velocity_com_in_world: np.ndarray
    jacobian_com: np.ndarray  # (3, nv), world
    bias_com: np.ndarray  # (3,) J_com-dot v, world
    rotation_base_to_world: np.ndarray
    angular_velocity_base_in_world: np.ndarray
    transform_sole_to_world: dict[str, pin.SE3]
    jacobian_sole_local: dict[str, np.ndarray]  # (6, nv)
    bias_sole_local: dict[str, np.ndarray]  # (6,) classical acceleration at qdd = 0
    velocity_sole_local: dict[str, np.ndarray]  # (6,) spatial velocity in the sole frame


def _compute_state(self: RobotModel, q: np.ndarray, v: np.ndarray) -> RobotState:
    m, d = self.model, self.data
    mass = pin.crba(m, d, q).copy()  # Pinocchio fills the upper triangle: mirror it
    flat = mass.reshape(-1)
    flat.put(self._lower_flat, flat.take(self._upper_flat))
    nle = pin.nonLinearEffects(m, d, q, v).copy()  # h = C v + g
    pin.computeJointJacobians(m, d, q)
    jcom = pin.jacobianCenterOfMass(m, d, False).copy()  # from the placements just computed
    # last: kinematics with qdd = 0, so that data's accelerations are the biases (J-dot v)
    pin.centerOfMass(m, d, q, v, self._zero_v)
    pin.updateFramePlacements(m, d)
    local = _LOCAL
    transforms, jac, bias, vel = {}, {}, {}, {}
    placements = d.oMf
    for side, fid in self._sole_ids:
        transforms[side] = placements[fid].copy()
        jac[side] = pin.getFrameJacobian(m, d, fid, local)
        bias[side] = pin.getFrameClassicalAcceleration(m, d, fid, local).vector.copy()
        vel[side] = pin.getFrameVelocity(m, d, fid, local).vector.copy()
    rotation = d.oMi[1].rotation.copy()
    return RobotState(
        q=q,
        v=v,
        mass_matrix=mass,
        nonlinear_effects=nle,
        position_com_in_world=d.com[0].copy(),
        velocity_com_in_world=d.vcom[0].copy(),
        jacobian_com=jcom,
        bias_com=d.acom[0].copy(),
        rotation_base_to_world=rotation,
        angular_velocity_base_in_world=rotation @ v[3:6],
        transform_sole_to_world=transforms,
        jacobian_sole_local=jac,
        bias_sole_local=bias,
        velocity_sole_local=vel,
    )
