"""PyBullet step time for the standing robot (torques applied, the on-board servos on), and
the cost of reading its state.

    python benchmarks/bench_sim.py [--steps 5000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from walkctl.config import load_experiment
from walkctl.control.controller import build_controller
from walkctl.experiment import world_spec
from walkctl.robot.model import RobotModel
from walkctl.sim.world import World


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000)
    args = parser.parse_args()
    exp = load_experiment("experiments/stand.yaml")
    model = RobotModel()
    q0 = model.standing_configuration()
    world = World(world_spec(exp, model), model.joint_names)
    world.reset(q0[7:], base_xy=(float(q0[0]), float(q0[1])))
    controller = build_controller(model, exp.controller.to_params(), exp.world.friction)
    step_ms, observe_ms = [], []
    for _ in range(args.steps):
        t0 = time.perf_counter()
        obs = world.observe()
        t1 = time.perf_counter()
        torques = controller.compute(obs).torques
        t2 = time.perf_counter()
        world.step(torques)
        t3 = time.perf_counter()
        observe_ms.append((t1 - t0) * 1e3)
        step_ms.append((t3 - t2) * 1e3)
    world.close()
    for name, values in (
        ("World.step (PyBullet step + torques + servos)", step_ms),
        ("World.observe (joint states + base pose/twist)", observe_ms),
    ):
        v = np.array(values)
        print(f"{name:48s} mean {v.mean():.3f} ms  p50 {np.percentile(v, 50):.3f}  p99 {np.percentile(v, 99):.3f}")


if __name__ == "__main__":
    main()
