"""Whole-body QP time per tick (build + OSQP solve + torques), on the states and requests of
real closed-loop runs (standing, and walking at 0.3 m/s).

    python benchmarks/bench_wbc.py [--seconds 10]

Printed, never asserted.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
from _replay import record_observations, stats

from walkctl.control.controller import build_controller
from walkctl.control.wbc.controller import WholeBodyController
from walkctl.robot.model import RobotModel

ROOT = Path(__file__).resolve().parents[1]


def captured_problems(experiment: str, seconds: float, *overrides: str) -> tuple[list, object]:
    """(state, request) of every tick of a replayed run."""
    observations, exp = record_observations(str(ROOT / "experiments" / experiment), seconds, *overrides)
    controller = build_controller(RobotModel(), exp.controller.to_params(), exp.world.friction, exp.world.timestep)
    problems = []
    solve = controller.wbc.solve

    def capture(state, request):
        problems.append((state, request))
        return solve(state, request)

    controller.wbc.solve = capture
    for obs in observations:
        controller.compute(obs)
    return problems, exp


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    args = parser.parse_args()
    print(f"whole-body QP per tick [ms], {args.seconds:g} s of recorded states")
    print(f"{'run':16s} {'mean':>7s} {'p50':>7s} {'p99':>7s}  failures  OSQP iterations (mean)")
    assembly = []
    for name, experiment, overrides in (
        ("stand", "stand.yaml", ()),
        ("walk 0.3 m/s", "walk.yaml", ("controller.v_ref=[0.3,0]",)),
    ):
        problems, exp = captured_problems(experiment, args.seconds, *overrides)
        wbc = WholeBodyController(RobotModel(), exp.world.friction)
        times, iterations, failures = [], [], 0
        for state, request in problems:
            start = time.perf_counter()
            result = wbc.solve(state, request)
            times.append((time.perf_counter() - start) * 1e3)
            iterations.append(result.iterations)
            failures += not result.solved
        print(f"{name:16s} {stats(np.array(times))}  {failures:8d}  {np.mean(iterations):.1f}")
        assembly.append((name, wbc, problems))
    print("\nthe QP's values per tick [ms]: build() (dense reference, gathered) vs Assembly.fill (the solve path)")
    for name, wbc, problems in assembly:
        ws = wbc.workspace
        build_ms, fill_ms = [], []
        for state, request in problems:
            start = time.perf_counter()
            objective, constraint = wbc.build(state, request)
            ws._p.values(objective.H, ws._px)
            ws._a.values(constraint.G, ws._ax)
            mid = time.perf_counter()
            wbc.assembly.fill(state, request)
            fill_ms.append((time.perf_counter() - mid) * 1e3)
            build_ms.append((mid - start) * 1e3)
        print(f"{name:16s} build {stats(np.array(build_ms))}   fill {stats(np.array(fill_ms))}")


if __name__ == "__main__":
    main()
