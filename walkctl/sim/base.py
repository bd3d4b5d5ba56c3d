"""The World protocol the closed loop and the recorder talk to, and the engine factory.

Two implementations: :class:`walkctl.sim.world.World` (PyBullet, the default) and
:class:`walkctl.sim.mujoco_world.MujocoWorld`. Both take joint torques in the order they were
built with, clip them to the URDF effort limits, hold the upper body with the same servo PD,
apply the scheduled pushes for their windows only, and report the same
:class:`~walkctl.robot.state.Observation` (pelvis link frame; velocities in the world frame).
MuJoCo is imported only when it is asked for. ``WorldSpec`` (what a world is built from)
lives here, so neither engine loads the other; ``walkctl.sim.engines.make_world`` picks one.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np

from walkctl.robot.state import Observation
from walkctl.sim.perturbations import Push
from walkctl.sim.terrain import HeightGrid

#: ``world.engine`` values, the default first.
ENGINES = ("pybullet", "mujoco")

#: Links whose ground contact is normal; any other link touching the ground is a fall.
FOOT_LINKS = ("l_foot", "r_foot")


class FootContact(NamedTuple):
    """One foot's ground contact over the last step, from the simulator's contact solve.

    ``force_in_world`` is the sum of the contact forces the ground exerts on the foot (normal
    and friction) [N, world frame]; ``points_in_world`` (k, 3) the contact points on the
    ground [m]; ``normal_forces`` (k,) each point's force along its contact normal [N]. A foot
    off the ground has k = 0 and a zero force."""

    force_in_world: np.ndarray
    points_in_world: np.ndarray
    normal_forces: np.ndarray


NO_CONTACT_POINTS = np.zeros((0, 3))
NO_CONTACT_FORCES = np.zeros(0)


@dataclass(frozen=True)
class TerrainSpec:
    kind: str = "flat"  # flat | rough | slope
    amplitude: float = 0.0
    wavelength: float = 1.0
    seed: int = 0
    start: float = 0.0
    increment: float = 0.0
    every: float = 1.0
    max: float = 0.0


@dataclass(frozen=True)
class WorldSpec:
    """Everything the world needs, already validated (built from the experiment file)."""

    urdf_path: Path
    timestep: float = 0.001
    friction: float = 1.0
    terrain: TerrainSpec = TerrainSpec()
    extent_x: tuple[float, float] = (-5.0, 40.0)  # terrain area [m] for rough / slope ground
    extent_y: tuple[float, float] = (-5.0, 5.0)
    added_mass: Mapping[str, float] | None = None
    link_length: Mapping[str, float] | None = None
    pushes: Sequence[Push] = ()
    torque_noise_nm: float = 0.0
    seed: int = 0
    #: Joints held by the on-board PD servo (upper body, as the paper): name -> (kp, kd).
    servo_gains: Mapping[str, tuple[float, float]] | None = None
    gui: bool = False
    #: The physics engine (``walkctl.sim.engines.make_world``): "pybullet" (this module) or "mujoco".
    engine: str = "pybullet"


def sole_corners_in_foot(urdf_text: str, link: str) -> np.ndarray:
    """The 4 bottom corners (4, 3) of a foot's collision box, in the foot link frame, from the
    simulated robot's URDF."""
    import xml.etree.ElementTree as ET

    root = ET.fromstring(urdf_text)
    col = root.find(f"link[@name='{link}']/collision")
    center = np.array([float(x) for x in col.find("origin").get("xyz").split()])
    half = np.array([float(x) for x in col.find("geometry/box").get("size").split()]) / 2
    return np.array([center + [sx * half[0], sy * half[1], -half[2]] for sx in (-1, 1) for sy in (-1, 1)])


@runtime_checkable
class World(Protocol):
    """What the loop (``experiment.ClosedLoop``, ``detect_fall``), the run builder and the
    recorder's sampler use of a simulated world."""

    spec: WorldSpec
    dt: float  # [s] physics timestep
    time: float  # [s] simulated time, step_count * dt
    step_count: int
    joint_names: list[str]  # the joint order of observe() and step()
    link_names: list[str]  # the order of link_poses(): the pelvis first, then PyBullet's link order
    effort_limit: np.ndarray  # [N m] URDF effort limits in joint_names order
    height_grid: HeightGrid | None  # the ground's heights for rough / slope terrain, else None

    def reset(
        self, joint_positions: np.ndarray, base_xy: tuple[float, float] = (0.0, 0.0), clearance: float = 0.0005
    ) -> None:
        """Place the robot standing, at rest (before the first step only)."""
        ...

    def observe(self) -> Observation:
        """The true state now (joint states, pelvis link frame pose, twist in world)."""
        ...

    def step(self, commanded_torques: np.ndarray) -> np.ndarray:
        """One timestep with these torques (+ servo, noise, clipped); returns what was applied."""
        ...

    def ground_height(self, x: float, y: float) -> float: ...

    def push_arrows(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """(application point, force) of the pushes acting now."""
        ...

    def replace_pushes(self, pushes: Sequence[Push]) -> None:
        """Replace every scheduled push, before any old or new one has acted (else raise)."""
        ...

    def non_foot_ground_contacts(self) -> list[str]:
        """Links other than the feet touching the ground (the fall rule)."""
        ...

    def foot_contact_forces(self) -> dict[str, float]:
        """Normal force [N] of each foot on the ground."""
        ...

    def foot_contacts(self) -> dict[str, FootContact]:
        """Each foot's (``FOOT_LINKS``) contact with the ground over the last step: the total
        force on it in the world frame, its contact points and their normal forces (the
        metrics' ground truth: CoP, support polygon, force ratios, impacts)."""
        ...

    def link_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """URDF link frame positions (L, 3) and quaternions xyzw (L, 4), ``link_names`` order."""
        ...

    def link_world_position(self, link: str) -> np.ndarray: ...

    def link_z_axis_in_world_z(self, link: str) -> float: ...

    def link_world_rotation(self, link: str) -> np.ndarray: ...

    def close(self) -> None: ...

    def __enter__(self) -> World: ...

    def __exit__(self, *exc: object) -> None: ...
