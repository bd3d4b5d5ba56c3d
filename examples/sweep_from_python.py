"""Sweep a parameter from Python: the largest constant lateral push on the torso the standing
robot survives, by bisection with run_experiment (the search of `walkctl sweep`).

    python examples/sweep_from_python.py [--seconds 3] [--high 600] [--tolerance 50]

Prints every trial and the limit found.
"""

from __future__ import annotations

import argparse

import walkctl
from walkctl.sweep.bisect import bisect


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0, help="simulated seconds per trial")
    parser.add_argument("--low", type=float, default=0.0)
    parser.add_argument("--high", type=float, default=600.0)
    parser.add_argument("--tolerance", type=float, default=50.0)
    args = parser.parse_args()
    push_length = min(1.0, args.seconds - 0.3)

    def survives(force: float) -> bool:
        exp = walkctl.load_experiment(
            "stand",
            overrides=[
                f"duration={args.seconds}",
                f"perturbations.pushes=[{{start: 0.3, duration: {push_length}, force: [0, {force}, 0], link: utorso}}]",
            ],
        )
        summary = walkctl.run_experiment(exp, recording=None)
        outcome = "survived" if not summary["fell"] else f"fell at {summary['fall_time']} s"
        print(f"trial {force:7.1f} N: {outcome}", flush=True)
        return not summary["fell"]

    search = bisect(survives, args.low, args.high, args.tolerance)
    passing, failing = search.bracket
    print(f"limit: {search.limit} N (survived {passing}, fell {failing}; {len(search.history)} trials)")


if __name__ == "__main__":
    main()
