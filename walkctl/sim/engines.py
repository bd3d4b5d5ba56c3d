"""``make_world``: the world of the experiment's engine (``world.engine``)."""

from __future__ import annotations

from collections.abc import Sequence

from walkctl import WalkctlError
from walkctl.sim.base import ENGINES, World, WorldSpec


def make_world(spec: WorldSpec, joint_names: Sequence[str]) -> World:
    """The world of ``spec.engine``: ``"pybullet"`` (default) or ``"mujoco"``."""
    engine = getattr(spec, "engine", "pybullet")
    if engine == "pybullet":
        from walkctl.sim.world import World as PybulletWorld

        return PybulletWorld(spec, joint_names)
    if engine == "mujoco":
        from walkctl.sim.mujoco_world import MujocoWorld

        return MujocoWorld(spec, joint_names)
    raise WalkctlError(f"world.engine: expected one of {', '.join(ENGINES)}, got {engine!r}")
