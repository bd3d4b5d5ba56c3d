"""Physics step time and closed-loop real-time factor per engine, on the same run.

    python benchmarks/bench_engines.py [--experiment walk] [--duration 10] [--set PATH=VALUE ...]

For each engine (``world.engine`` = pybullet, then mujoco) the same experiment (by default
walk.yaml at v_ref 0.4 m/s for 10 s, no recording) runs closed loop through
:class:`walkctl.session.Session`, as ``walkctl run`` does. ``World.step`` (the engine's step,
the torque clip and the on-board servos) is timed with ``time.perf_counter`` around each call;
the real-time factor is simulated time / wall time of the whole loop (controller included).
The world's build time (MuJoCo compiles its model; rough ground adds the ground pieces) is
printed apart. Figures are printed, never asserted: they depend on the machine and its load.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from walkctl.config import load_experiment
from walkctl.session import Session

ENGINES = ("pybullet", "mujoco")


def run_one(experiment: str, engine: str, duration: float, overrides: list[str]) -> dict[str, float | str]:
    """One closed-loop run on ``engine``: step times [ms], RTF, the outcome."""
    exp = load_experiment(experiment, [*overrides, f"world.engine={engine}", f"duration={duration}"])
    t_build = time.perf_counter()
    with Session(exp) as session:
        build_s = time.perf_counter() - t_build
        world = session.world
        step_ms: list[float] = []
        inner_step, clock = world.step, time.perf_counter

        def timed_step(torques: np.ndarray) -> np.ndarray:
            t0 = clock()
            applied = inner_step(torques)
            step_ms.append((clock() - t0) * 1e3)
            return applied

        world.step = timed_step  # the loop looks the method up on the instance
        t0 = time.perf_counter()
        session.run()  # the experiment's duration, or until a fall
        wall = time.perf_counter() - t0
        summary = session.summary()
    v = np.array(step_ms)
    return {
        "engine": engine,
        "build_s": build_s,
        "sim_s": summary["sim_time"],
        "wall_s": wall,
        "rtf": summary["sim_time"] / wall,
        "step_mean": float(v.mean()),
        "step_p50": float(np.percentile(v, 50)),
        "step_p99": float(np.percentile(v, 99)),
        "tick_p50": float(summary["tick_ms"].get("p50", float("nan"))),
        "fell": "fell" if summary["fell"] else "walked",
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--experiment", default="walk")
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--set", dest="overrides", action="append", default=None, help="PATH=VALUE, repeatable")
    args = parser.parse_args()
    overrides = args.overrides if args.overrides is not None else ["controller.v_ref=[0.4, 0.0]"]
    print(f"{args.experiment} {' '.join(overrides)}, {args.duration} s, no recording")
    print(
        f"{'engine':9s} {'build [s]':>9s} {'step mean':>9s} {'p50':>7s} {'p99':>7s} [ms]"
        f" {'tick p50 [ms]':>13s} {'RTF':>6s} {'outcome':>8s}"
    )
    for engine in ENGINES:
        r = run_one(args.experiment, engine, args.duration, overrides)
        print(
            f"{r['engine']:9s} {r['build_s']:9.2f} {r['step_mean']:9.3f} {r['step_p50']:7.3f} {r['step_p99']:7.3f}"
            f"      {r['tick_p50']:13.3f} {r['rtf']:6.2f} {r['fell']:>8s}"
        )


if __name__ == "__main__":
    main()
