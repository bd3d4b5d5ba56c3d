"""PyBullet step time for the standing robot (torques applied, the on-board servos on), and
the cost of reading its state.

    python benchmarks/bench_sim.py [--steps 5000]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from walkctl.config import load_experiment
from walkctl.session import Session


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=5000)
    args = parser.parse_args()
    exp = load_experiment("stand")
    step_ms, observe_ms = [], []
    with Session(exp) as session:  # world and controller as a run builds them; stepped by hand here
        world, controller = session.world, session.controller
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
    for name, values in (
        ("World.step (PyBullet step + torques + servos)", step_ms),
        ("World.observe (joint states + base pose/twist)", observe_ms),
    ):
        v = np.array(values)
        print(f"{name:48s} mean {v.mean():.3f} ms  p50 {np.percentile(v, 50):.3f}  p99 {np.percentile(v, 99):.3f}")


if __name__ == "__main__":
    main()
