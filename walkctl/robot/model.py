"""The controller's model of Atlas v3: Pinocchio, free-flyer base, joint maps by name.

Conventions (Pinocchio's):
  q = [position_base_in_world (3), quaternion_base_xyzw (4), joint positions (28)]
  v = [linear_velocity_base_in_base (3), angular_velocity_base_in_base (3), joint velocities (28)]
The base frame is the URDF ``pelvis`` link frame (not its centre of mass).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from walkctl import URDF_DIR, WalkctlError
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


def urdf_path(model_name: str = "atlas_v3") -> Path:
    path = URDF_DIR / f"{model_name}.urdf"
    if not path.is_file():
        raise WalkctlError(f"robot.model: no URDF {path} (expected one of {sorted(p.stem for p in URDF_DIR.glob('*.urdf'))})")
    return path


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
                m.names[jid], jm.idx_q, jm.idx_v,
                float(m.effortLimit[jm.idx_v]),
                float(m.lowerPositionLimit[jm.idx_q]), float(m.upperPositionLimit[jm.idx_q]),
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
            m.addFrame(pin.Frame(f"{SIDE_PREFIX[side]}_sole", frame.parentJoint, fid, placement, pin.FrameType.OP_FRAME))
        self.data = m.createData()
        self.sole_frame_id = {s: m.getFrameId(f"{SIDE_PREFIX[s]}_sole") for s in SIDES}
        self.total_mass = float(pin.computeTotalMass(m))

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
        q = self.configuration(np.zeros(3), np.array([0, 0, 0, 1.0]), self.joint_vector(nominal_joint_positions(knee_rad)))
        pin.framesForwardKinematics(self.model, self.data, q)
        soles = [self.data.oMf[self.sole_frame_id[s]].translation for s in SIDES]
        q[0:3] -= (soles[0] + soles[1]) / 2
        return q

    def com(self, q: np.ndarray) -> np.ndarray:
        return pin.centerOfMass(self.model, self.data, q).copy()

    def sole_positions(self, q: np.ndarray) -> dict[str, np.ndarray]:
        pin.framesForwardKinematics(self.model, self.data, q)
        return {s: self.data.oMf[self.sole_frame_id[s]].translation.copy() for s in SIDES}


def state_from_observation(obs: Observation) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio (q, v) from an :class:`~walkctl.robot.state.Observation` whose joint arrays
    are in Pinocchio order. The twist goes from world (PyBullet) to the base frame (Pinocchio)."""
    quat = np.asarray(obs.quaternion_base_in_world_xyzw, float)
    quat = quat / np.linalg.norm(quat)
    rotation_base_to_world = pin.Quaternion(quat[3], quat[0], quat[1], quat[2]).toRotationMatrix()
    q = np.concatenate([obs.position_base_in_world, quat, obs.joint_positions])
    v = np.concatenate([
        rotation_base_to_world.T @ obs.linear_velocity_base_in_world,
        rotation_base_to_world.T @ obs.angular_velocity_base_in_world,
        obs.joint_velocities,
    ])
    return q, v
