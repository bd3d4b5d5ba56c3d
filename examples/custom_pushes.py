"""Step a Session and push the standing robot from Python, on a schedule of your own.

    python examples/custom_pushes.py [--seconds 6] [--force 80]

Each push is an external force the simulator applies to the pelvis (as the experiment file's
``perturbations.pushes``), here scheduled while the run goes. Prints, per push, how far the
pelvis moved while it acted, then whether the robot stayed up.
"""

from __future__ import annotations

import argparse

import numpy as np

import walkctl


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=6.0, help="simulated seconds")
    parser.add_argument("--force", type=float, default=80.0, help="push magnitude [N]")
    args = parser.parse_args()

    exp = walkctl.load_experiment("stand", overrides=[f"duration={args.seconds}"])
    # one push every 1.5 s (0.5 s of push, 1 s to recover) after a 0.5 s settle, while the run lasts
    schedule = [("forward", (1.0, 0.0)), ("left", (0.0, 1.0)), ("backward", (-1.0, 0.0)), ("right", (0.0, -1.0))]
    duration = 0.5
    with walkctl.Session(exp) as session:
        session.step(500)
        for name, (dx, dy) in schedule:
            if session.fell or session.time + 1.5 > exp.duration + 1e-9:
                break
            start, before = session.time, session.observation.position_base_in_world.copy()
            session.push([args.force * dx, args.force * dy, 0.0], duration=duration)  # from now
            peak = 0.0
            for _ in range(int(duration * 100)):  # watch the pelvis while the push acts
                session.step(10)
                moved = session.observation.position_base_in_world[:2] - before[:2]
                peak = max(peak, float(np.linalg.norm(moved)))
            session.step(1000)  # then let it recover for 1 s
            print(f"push {name:8s} {args.force:5.1f} N at {start:.2f} s: pelvis moved {peak * 100:.1f} cm")
        summary = session.summary()
    print(f"fell: {summary['fell']} ({summary['fall_reason']}) after {summary['sim_time']} s")


if __name__ == "__main__":
    main()
