"""Perturbations of the experiment: pushes, sensor and torque noise, delay, model errors.

Everything here acts on the simulated robot or on what the controller reads; the
controller's own model is never touched.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections import deque
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from walkctl import WalkctlError
from walkctl.robot.rotations import quat_from_rotation_vector, quat_mul_xyzw
from walkctl.robot.state import Observation

# --- pushes -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Push:
    start: float  # [s]
    duration: float  # [s]
    force_in_world: tuple[float, float, float]  # [N]
    link: str

    def active(self, time: float) -> bool:
        """True on [start, start + duration); half a tick of slack absorbs float time."""
        return self.start - 1e-9 <= time < self.start + self.duration - 1e-9


def active_pushes(pushes: Sequence[Push], time: float) -> list[Push]:
    return [p for p in pushes if p.active(time)]


def replacement_pushes(
    old: Sequence[Push], new: Sequence[Push], step_count: int, dt: float, links: Collection[str]
) -> tuple[Push, ...]:
    """``new`` as a world's pushes in place of ``old`` (``World.replace_pushes``). Raises unless
    no push of either has acted on the ``step_count`` steps of ``dt`` run so far (at times 0,
    dt, ..., (step_count - 1) dt) and every new push's link is one of the world's ``links``."""
    last = (step_count - 1) * dt
    begun = [p for p in (*old, *new) if step_count > 0 and p.start - 1e-9 <= last]
    if begun:
        raise WalkctlError(
            f"pushes can be replaced only before they begin: {len(begun)} began at or before "
            f"t = {last:.3f} s (the first at {min(p.start for p in begun):.3f} s)"
        )
    for push in new:
        if push.link not in links:
            raise WalkctlError(f"push: no link {push.link!r}; links are {sorted(links)}")
    return tuple(new)


# --- sensing ----------------------------------------------------------------------------------


class SensorNoise:
    """Zero-mean Gaussian noise on joint positions/velocities and IMU angles/rates.

    ``position_deg`` applies to joint positions and to the base orientation (a random
    rotation vector with that standard deviation per axis); ``velocity_deg_s`` to joint
    velocities and the base angular velocity. Base position and linear velocity are left
    exact (the paper's noise was on joint states and the IMU).
    """

    def __init__(self, position_deg: float, velocity_deg_s: float, rng: np.random.Generator) -> None:
        self.sigma_position = math.radians(position_deg)
        self.sigma_velocity = math.radians(velocity_deg_s)
        self.rng = rng

    @property
    def enabled(self) -> bool:
        return self.sigma_position > 0 or self.sigma_velocity > 0

    def apply(self, obs: Observation) -> Observation:
        if not self.enabled:
            return obs
        n = obs.joint_positions.shape[0]
        q = (
            obs.joint_positions + self.rng.normal(0.0, self.sigma_position, n)
            if self.sigma_position
            else obs.joint_positions
        )
        v = (
            obs.joint_velocities + self.rng.normal(0.0, self.sigma_velocity, n)
            if self.sigma_velocity
            else obs.joint_velocities
        )
        quat, omega = obs.quaternion_base_in_world_xyzw, obs.angular_velocity_base_in_world
        if self.sigma_position:
            quat = quat_mul_xyzw(quat_from_rotation_vector(self.rng.normal(0.0, self.sigma_position, 3)), quat)
        if self.sigma_velocity:
            omega = omega + self.rng.normal(0.0, self.sigma_velocity, 3)
        return replace(
            obs,
            joint_positions=q,
            joint_velocities=v,
            quaternion_base_in_world_xyzw=quat,
            angular_velocity_base_in_world=omega,
        )


class DelayLine:
    """A ring buffer of ``ticks`` observations: the controller sees the state ``ticks`` steps late.

    The experiment's total delay (sensing + actuation) is applied here, on the sensing side;
    for a controller whose output goes straight to the actuators the two are equivalent up to
    the tick the delay is split on. Until the buffer fills, the oldest observation is repeated.
    """

    def __init__(self, ticks: int) -> None:
        if ticks < 0:
            raise ValueError("delay ticks must be >= 0")
        self.ticks = ticks
        self._buffer: deque[Observation] = deque(maxlen=ticks + 1)

    def push(self, obs: Observation) -> Observation:
        self._buffer.append(obs)
        return self._buffer[0]


def delay_ticks(delay_s: float, timestep_s: float) -> int:
    return int(round(delay_s / timestep_s))


# --- model errors (simulated robot only) --------------------------------------------------------


def _floats(text: str | None) -> np.ndarray:
    return np.array([float(x) for x in (text or "0 0 0").split()])


def _fmt(values: np.ndarray) -> str:
    return " ".join(f"{v:.9g}" for v in values)


def apply_model_errors(urdf_text: str, added_mass: Mapping[str, float], link_length: Mapping[str, float]) -> str:
    """Return the URDF with model errors for the *simulator*.

    ``added_mass``: kg added to a link at its centre of mass, inertia unchanged (as the paper).
    ``link_length``: metres added to a link along the segment from its joint to its (single)
    child joint: the child joint moves, the link's geometry and centre of mass stretch with it.
    """
    root = ET.fromstring(urdf_text)
    links = {lk.get("name"): lk for lk in root.findall("link")}
    for name, kg in added_mass.items():
        if name not in links:
            raise WalkctlError(f"robot.added_mass.{name}: no such link; links are {sorted(links)}")
        mass = links[name].find("inertial/mass")
        new = float(mass.get("value")) + kg
        if new <= 0:
            raise WalkctlError(f"robot.added_mass.{name}: {kg} kg leaves the link with mass {new:g} kg (must stay > 0)")
        mass.set("value", f"{new:.9g}")
    for name, delta in link_length.items():
        if name not in links:
            raise WalkctlError(f"robot.link_length.{name}: no such link; links are {sorted(links)}")
        child_joints = [
            j for j in root.findall("joint") if j.find("parent").get("link") == name and j.get("type") == "revolute"
        ]
        if len(child_joints) != 1:
            raise WalkctlError(
                f"robot.link_length.{name}: a link length is defined by one child joint; {name} has "
                f"{len(child_joints)} (use a limb segment such as l_uleg or l_lleg)"
            )
        origin = child_joints[0].find("origin")
        segment = _floats(origin.get("xyz"))
        length = float(np.linalg.norm(segment))
        if length + delta <= 0.02:
            raise WalkctlError(f"robot.link_length.{name}: {delta} m leaves a segment of {length + delta:.3f} m")
        scale = (length + delta) / length
        direction = segment / length
        origin.set("xyz", _fmt(segment * scale))

        def stretch(point: np.ndarray, direction: np.ndarray = direction, scale: float = scale) -> np.ndarray:
            """Scale the component along the segment."""
            return point + direction * float(point @ direction) * (scale - 1.0)

        inertial_origin = links[name].find("inertial/origin")
        inertial_origin.set("xyz", _fmt(stretch(_floats(inertial_origin.get("xyz")))))
        for tag in ("visual", "collision"):
            for el in links[name].findall(tag):
                o = el.find("origin")
                o.set("xyz", _fmt(stretch(_floats(o.get("xyz")))))
                cyl = el.find("geometry/cylinder")
                if cyl is not None:
                    cyl.set("length", f"{float(cyl.get('length')) * scale:.9g}")
                box = el.find("geometry/box")
                if box is not None:  # scale the box along the segment's dominant axis
                    size = _floats(box.get("size"))
                    size[int(np.argmax(np.abs(direction)))] *= scale
                    box.set("size", _fmt(size))
    return ET.tostring(root, encoding="unicode")
