"""Time per control tick (MPC, WBC, both), and the closed loop's real-time factor.

    python benchmarks/bench_controller.py [--seconds 10]

The controller is fed the observations recorded from a real closed-loop walk at 0.3 m/s (and
a standing run), so its timings are those of a run without the simulator's cost. Figures are
printed, never asserted. Beside the wall-clock real-time factor, the closed loop's "CPU RTF"
divides simulated time by the main thread's CPU time: on a machine shared with other processes
it moves much less than the wall clock (time waiting for a core is not counted).

It imports the walkctl of the tree it is in (not an installed one), so it can time a worktree.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this tree's walkctl, even where another is installed

from _replay import record_observations, replay, stats  # noqa: E402

from walkctl import load_experiment, run_experiment  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    args = parser.parse_args()
    print(f"controller tick, {args.seconds:g} s of recorded states each [ms]")
    print(f"{'run':22s} {'part':5s} {'mean':>7s} {'p50':>7s} {'p99':>7s}")
    for name, experiment, overrides in (
        ("stand", "stand.yaml", ()),
        ("walk 0.3 m/s", "walk.yaml", ("controller.v_ref=[0.3,0]",)),
    ):
        observations, exp = record_observations(str(ROOT / "experiments" / experiment), args.seconds, *overrides)
        times = replay(observations, exp)
        for part in ("mpc", "wbc", "tick"):
            print(f"{name:22s} {part:5s} {stats(times[part])}")
    print("\nclosed loop (simulator + controller), walk 0.3 m/s")
    exp = load_experiment(ROOT / "experiments" / "walk.yaml", ["controller.v_ref=[0.3,0]", f"duration={args.seconds}"])
    for label, recording in (("recording off", None), ("recording on", Path(tempfile.mkdtemp()) / "bench.rrd")):
        start, start_cpu = time.perf_counter(), time.thread_time()
        summary = run_experiment(exp, recording=recording)
        wall, cpu = time.perf_counter() - start, time.thread_time() - start_cpu
        size = f", {recording.stat().st_size / 1e6 / summary['sim_time']:.2f} MB per simulated s" if recording else ""
        print(
            f"{label:14s} real-time factor {summary['sim_time'] / wall:5.2f} (wall {wall:5.1f} s{size}),"
            f" CPU RTF {summary['sim_time'] / cpu:5.2f}"
        )


if __name__ == "__main__":
    main()
