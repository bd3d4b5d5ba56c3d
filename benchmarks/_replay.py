"""Record the observations of a closed-loop run, then replay them into a fresh controller:
the controller sees exactly the states of a real run, and only the controller is timed."""

from __future__ import annotations

import time

import numpy as np

from walkctl.config import load_experiment
from walkctl.control.controller import build_controller
from walkctl.experiment import world_spec
from walkctl.robot.model import RobotModel
from walkctl.sim.world import World


def record_observations(experiment: str, seconds: float, *overrides: str) -> tuple[list, object]:
    exp = load_experiment(experiment, [*overrides, f"duration={seconds}"])
    model = RobotModel()
    q0 = model.standing_configuration()
    world = World(world_spec(exp, model), model.joint_names)
    world.reset(q0[7:], base_xy=(float(q0[0]), float(q0[1])))
    controller = build_controller(model, exp.controller.to_params(), exp.world.friction, exp.world.timestep)
    observations = []
    for _ in range(int(round(seconds / exp.world.timestep))):
        obs = world.observe()
        observations.append(obs)
        world.step(controller.compute(obs).torques)
    world.close()
    return observations, exp


def replay(observations: list, exp) -> dict[str, np.ndarray]:
    """Per-tick times [ms] of a fresh controller fed the recorded observations."""
    model = RobotModel()
    controller = build_controller(model, exp.controller.to_params(), exp.world.friction, exp.world.timestep)
    tick, mpc, wbc = [], [], []
    for obs in observations:
        t0 = time.perf_counter()
        out = controller.compute(obs)
        tick.append((time.perf_counter() - t0) * 1e3)
        mpc.append(out.mpc_ms)
        wbc.append(out.wbc_ms)
    return {"tick": np.array(tick), "mpc": np.array(mpc), "wbc": np.array(wbc)}


def stats(values: np.ndarray) -> str:
    return f"{values.mean():7.3f} {np.percentile(values, 50):7.3f} {np.percentile(values, 99):7.3f}"
