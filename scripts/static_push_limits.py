"""The largest constant pelvis push the standing robot withstands, per direction (issue 3).

    python scripts/static_push_limits.py [--hold 4] [--tolerance 5]

Each trial: `experiments/stand_push.yaml` with one push of F newtons on the pelvis, from
t = 1 s for --hold seconds, then 2 s to recover; survived = no fall. Bisection over F in
[0, 600] N (walkctl.sweep.bisect), the four directions in parallel pairs.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
from pathlib import Path

from walkctl.cli import run_experiment
from walkctl.config import load_experiment
from walkctl.sweep.bisect import Bisection

ROOT = Path(__file__).resolve().parents[1]
DIRECTIONS = {"front": (1, 0), "back": (-1, 0), "left": (0, 1), "right": (0, -1)}


def survives(direction: str, force: float, hold: float) -> bool:
    dx, dy = DIRECTIONS[direction]
    push = (
        f"perturbations.pushes=[{{start: 1.0, duration: {hold}, force: [{dx * force}, {dy * force}, 0], link: pelvis}}]"
    )
    exp = load_experiment(ROOT / "experiments" / "stand_push.yaml", [push, f"duration={1.0 + hold + 2.0}"])
    summary = run_experiment(exp, recording=None)
    return not summary["fell"]


def limit(direction: str, hold: float, tolerance: float) -> tuple[str, float | None, list]:
    search = Bisection(0.0, 600.0, tolerance)
    while (force := search.next_value()) is not None:
        search.record(force, survives(direction, force, hold))
    return direction, search.limit, search.history


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hold", type=float, default=4.0)
    parser.add_argument("--tolerance", type=float, default=5.0)
    args = parser.parse_args()
    with cf.ProcessPoolExecutor(2) as pool:
        jobs = [pool.submit(limit, d, args.hold, args.tolerance) for d in DIRECTIONS]
        for job in jobs:
            direction, force, history = job.result()
            trials = ", ".join(f"{f:.0f}{'+' if ok else 'x'}" for f, ok in history)
            print(f"{direction:6s} limit {force} N   trials: {trials}")


if __name__ == "__main__":
    main()
