"""Time per control tick (MPC, WBC, both), and the closed loop's real-time factor, simulator
share and recorder cost, beside the speed targets.

    python benchmarks/bench_controller.py [--seconds 10] [--set PATH=VALUE ...]

``--set`` applies to every run (the recorded ones, the replays' controllers and the closed loop),
e.g. ``--set controller.mpc.closed_form=true``.

The controller is fed the observations recorded from a real closed-loop walk at 0.4 m/s (and
a standing run), so its timings are those of a run without the simulator's cost. Then walk.yaml
at 0.4 m/s runs closed loop (``walkctl.session.Session``, as ``walkctl run``) with recording off
and on. ``World.step`` is timed around each call (the simulator's share = its time / the loop's
wall time); with recording on, the recorder's calls (``Sampler.__call__`` and its batches,
the last one at close included; ``RerunRecorder.log`` / ``touchdown`` / ``event``) are timed
around each call too, a call inside another counted once ("direct"),
beside the difference of the two loops' wall time per tick. Figures are printed, never asserted:
each target is reported as met or not. Beside the wall-clock real-time factor, the "CPU RTF"
divides simulated time by the main thread's CPU time: on a machine shared with other processes
it moves much less than the wall clock (time waiting for a core is not counted).
``benchmarks/profile_tick.py`` breaks a closed-loop tick down further.

It imports the walkctl of the tree it is in (not an installed one), so it can time a worktree.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this tree's walkctl, even where another is installed

from _replay import record_observations, replay, stats  # noqa: E402

from walkctl import load_experiment  # noqa: E402
from walkctl.session import Session  # noqa: E402

V_REF = "controller.v_ref=[0.4,0]"
# the speed targets (issue #13); printed beside the figures, never asserted
TICK_P50_MS, TICK_P99_MS = 0.25, 0.6
RECORDER_MS = 0.03
RTF_RECORDING = 2.0


def verdict(ok: bool) -> str:
    return "met" if ok else "NOT met"


def closed_loop(exp, recording: Path | None) -> dict[str, float]:
    """One closed-loop run: wall [s], CPU [s], ticks, sim time, time in World.step and in the recorder [s]."""
    clock = time.perf_counter
    spent = {"step": 0.0, "recorder": 0.0}

    nested = [False]  # inside a timed call (the sampler's batch calls the recorder's log): counted once

    def timed(key: str, fn):
        def wrapped(*args, **kwargs):
            if nested[0]:
                return fn(*args, **kwargs)
            nested[0] = True
            t0 = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[key] += clock() - t0
                nested[0] = False

        return wrapped

    with Session(exp, recording=recording) as session:
        session.world.step = timed("step", session.world.step)  # the loop looks it up on the instance
        if session.recorder is not None:
            loop, rec = session.loop, session.recorder
            sampler = loop.recorder_sample
            sampler.flush = timed("recorder", sampler.flush)  # its batches, and the last one at close
            loop.recorder_sample = timed("recorder", sampler)  # bound at the start of step()
            for name in ("log", "touchdown", "event"):
                setattr(rec, name, timed("recorder", getattr(rec, name)))
        cpu0 = time.thread_time()
        ticks = session.run()
        cpu = time.thread_time() - cpu0
        wall, sim_time = session.loop.wall, session.time
        t_close = clock()
    close = clock() - t_close  # after the loop: the last batch of samples, the file's last chunks and footer
    return {"wall": wall, "cpu": cpu, "ticks": ticks, "sim": sim_time, "close": close, **spent}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--set", action="append", default=[], metavar="PATH=VALUE", help="on every run")
    args = parser.parse_args()
    print(f"controller tick, {args.seconds:g} s of recorded states each [ms]" + "".join(f"; {o}" for o in args.set))
    print(f"{'run':22s} {'part':5s} {'mean':>7s} {'p50':>7s} {'p99':>7s}")
    walk_tick = None
    for name, experiment, overrides in (
        ("stand", "stand.yaml", ()),
        ("walk 0.4 m/s", "walk.yaml", (V_REF,)),
    ):
        observations, exp = record_observations(
            str(ROOT / "experiments" / experiment), args.seconds, *overrides, *args.set
        )
        times = replay(observations, exp)
        for part in ("mpc", "wbc", "tick"):
            print(f"{name:22s} {part:5s} {stats(times[part])}")
        walk_tick = times["tick"]

    print("\nclosed loop (simulator + controller), walk 0.4 m/s")
    exp = load_experiment(ROOT / "experiments" / "walk.yaml", [V_REF, *args.set, f"duration={args.seconds}"])
    runs = {}
    for label, recording in (("recording off", None), ("recording on", Path(tempfile.mkdtemp()) / "bench.rrd")):
        r = runs[label] = closed_loop(exp, recording)
        size = f", {recording.stat().st_size / 1e6 / r['sim']:.2f} MB per simulated s" if recording else ""
        print(
            f"{label:14s} real-time factor {r['sim'] / r['wall']:5.2f} (wall {r['wall']:5.1f} s{size}),"
            f" CPU RTF {r['sim'] / r['cpu']:5.2f}, simulator step {100 * r['step'] / r['wall']:4.1f} % of the loop"
            f" ({1e3 * r['step'] / r['ticks']:.3f} ms/tick)"
        )
    off, on = runs["recording off"], runs["recording on"]
    recorder_direct = 1e3 * on["recorder"] / on["ticks"]
    recorder_diff = 1e3 * (on["wall"] / on["ticks"] - off["wall"] / off["ticks"])
    print(
        f"recorder per tick: {recorder_direct:.4f} ms direct (sampler + log + events, in the loop),"
        f" {recorder_diff:+.4f} ms as loop on - off; close after the loop {1e3 * on['close']:.0f} ms"
    )

    p50, p99 = float(np.percentile(walk_tick, 50)), float(np.percentile(walk_tick, 99))
    rtf_on = on["sim"] / on["wall"]
    print("\ntargets (figures printed, never asserted)")
    for target, figure, ok in (
        (f"controller tick p50 <= {TICK_P50_MS} ms", f"{p50:.3f} ms", p50 <= TICK_P50_MS),
        (f"controller tick p99 <= {TICK_P99_MS} ms", f"{p99:.3f} ms", p99 <= TICK_P99_MS),
        (f"recorder <= {RECORDER_MS} ms/tick (direct)", f"{recorder_direct:.4f} ms", recorder_direct <= RECORDER_MS),
        (f"closed loop, recording on >= {RTF_RECORDING}x", f"{rtf_on:.2f}x", rtf_on >= RTF_RECORDING),
    ):
        print(f"  {target:38s} {figure:>10s}   {verdict(ok)}")


if __name__ == "__main__":
    main()
