"""Record the observations of a closed-loop run, then replay them into a fresh controller:
the controller sees exactly the states of a real run, and only the controller is timed."""

from __future__ import annotations

import time

import numpy as np

from walkctl.config import load_experiment
from walkctl.control.controller import build_controller
from walkctl.robot.model import RobotModel
from walkctl.session import Session


def record_observations(experiment: str, seconds: float, *overrides: str) -> tuple[list, object]:
    """The observations the controller is handed in ``seconds`` of a closed-loop run."""
    exp = load_experiment(experiment, [*overrides, f"duration={seconds}"])
    observations = []

    class Recording:
        def __init__(self, inner) -> None:
            self.compute_inner = inner.compute

        def compute(self, obs):
            observations.append(obs)
            return self.compute_inner(obs)

    with Session(exp, wrap_controller=Recording) as session:
        session.run()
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
