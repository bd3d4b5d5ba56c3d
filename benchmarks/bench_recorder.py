"""Cost of the Rerun recorder per 1 kHz tick, file size per simulated second, and memory over a long run.

    python benchmarks/bench_recorder.py [--seconds 10] [--flush-every 100 1000 5000] [--memory-seconds 60]

Samples are built before timing, so the figures are the recorder's alone. "wall" is the time spent
in the calling thread (what the control loop pays); "thread" is that thread's CPU time (the same less
waiting for a core: steadier on a busy machine); "cpu" adds Rerun's encoder/writer threads.
The memory runs show RSS against simulated time with the file footer (the file sink keeps ~2 kB per
chunk until close) at the recorder's default flush_every and at 1000 and 100, and without the footer.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from walkctl.record.rerun import DEFAULT_FLUSH_EVERY, RerunRecorder
from walkctl.record.sample import TickSample
from walkctl.record.urdf_shapes import load_link_names, load_link_shapes

URDF = Path(__file__).resolve().parents[1] / "urdf" / "atlas_v3.urdf"
LEG_JOINTS = [f"{s}_leg_{j}" for s in "lr" for j in ("hpz", "hpx", "hpy", "kny", "aky", "akx")]
DT_S = 0.001


def synthetic_samples(n_ticks: int, n_links: int, seed: int = 0) -> list[TickSample]:
    """Walking-like samples: moving link poses, sine torques, a 5-step plan, a swing arc, one 0.5 s push."""
    rng = np.random.default_rng(seed)
    offsets_in_world = rng.uniform(-0.3, 0.3, (n_links, 3)) + [0.0, 0.0, 0.6]
    quaternions = rng.normal(size=(n_links, 4))
    quaternions /= np.linalg.norm(quaternions, axis=1, keepdims=True)
    arc = np.linspace(0.0, 1.0, 20)[:, None] * [0.3, 0.0, 0.0] + [0.0, 0.1, 0.0]
    samples = []
    for k in range(n_ticks):
        t = k * DT_S
        forward = np.array([0.3 * t, 0.0, 0.0])
        samples.append(
            TickSample(
                time=t,
                link_positions_in_world=offsets_in_world + forward,
                link_quaternions_xyzw_in_world=quaternions,
                com_position_in_world=forward + [0.0, 0.0, 1.0],
                com_velocity_in_world=np.array([0.3 + 0.05 * np.sin(t), 0.01 * np.cos(t), 0.0]),
                v_ref=np.array([0.3, 0.0]),
                leg_torques=50.0 * np.sin(t + np.arange(12)),
                mpc_ms=0.5 if k % 10 == 0 else 0.0,
                wbc_ms=0.4,
                planned_footsteps_in_world=forward + np.arange(5)[:, None] * [0.15, 0.0, 0.0],
                swing_arc_in_world=arc + forward if (t % 0.5) < 0.4 else None,
                push=(forward + [0, 0, 0.9], np.array([0.0, 40.0, 0.0])) if 3.0 <= t % 10.0 < 3.5 else None,
            )
        )
    return samples


def run(
    path: Path, samples: list[TickSample], n_ticks: int, flush_every: int, write_footer: bool = True
) -> tuple[float, float, float, list[float]]:
    """Record n_ticks (cycling through samples, times shifted): wall, thread CPU and process CPU [s], RSS [MB]
    every 10 sim s."""
    link_names = load_link_names(URDF)
    recorder = RerunRecorder(
        path,
        link_names=link_names,
        link_shapes=load_link_shapes(URDF),
        leg_joint_names=LEG_JOINTS,
        experiment_name="bench",
        flush_every=flush_every,
        recording_id="bench",
        write_footer=write_footer,
    )
    recorder.log_terrain(np.array([[-5, -5, 0], [50, -5, 0], [50, 5, 0], [-5, 5, 0]]), np.array([[0, 1, 2], [0, 2, 3]]))
    period_s = len(samples) * DT_S
    rss_mb = [current_rss_mb()]
    wall0, thread0, cpu0 = time.perf_counter(), time.thread_time(), time.process_time()
    for k in range(n_ticks):
        sample = samples[k % len(samples)]
        sample.time = (k // len(samples)) * period_s + (k % len(samples)) * DT_S
        recorder.log(sample)
        if k % 500 == 499:
            recorder.touchdown(sample.time, sample.com_position_in_world * [1, 1, 0], "left" if k % 1000 else "right")
        if k % 10_000 == 9_999:
            rss_mb.append(current_rss_mb())
    recorder.close()
    return time.perf_counter() - wall0, time.thread_time() - thread0, time.process_time() - cpu0, rss_mb


def current_rss_mb() -> float:
    """Resident memory now [MB] (Linux)."""
    return int(Path("/proc/self/statm").read_text().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per timing run")
    parser.add_argument("--flush-every", type=int, nargs="+", default=[100, 1000, DEFAULT_FLUSH_EVERY])
    parser.add_argument("--memory-seconds", type=float, default=60.0, help="0 to skip the memory run")
    args = parser.parse_args()

    n_ticks = int(round(args.seconds / DT_S))
    samples = synthetic_samples(n_ticks, len(load_link_names(URDF)))
    with tempfile.TemporaryDirectory() as tmp:
        print(f"{args.seconds:g} s of 1 kHz ticks, {len(load_link_names(URDF))} links, poses every 10 ticks")
        print(
            f"{'flush_every':>11} {'wall us/tick':>13} {'thread us/tick':>15} {'cpu us/tick':>12} {'MB per sim s':>13}"
        )
        for flush_every in args.flush_every:
            path = Path(tmp) / f"bench_{flush_every}.rrd"
            wall_s, thread_s, cpu_s, _ = run(path, samples, n_ticks, flush_every)
            mb_per_s = path.stat().st_size / 1e6 / args.seconds
            us = [f"{1e6 * t / n_ticks:>{w}.1f}" for t, w in ((wall_s, 13), (thread_s, 15), (cpu_s, 12))]
            print(f"{flush_every:>11} {' '.join(us)} {mb_per_s:>13.3f}")

        long_ticks = int(round(args.memory_seconds / DT_S))
        memory_runs = [(DEFAULT_FLUSH_EVERY, True), (1000, True), (100, True), (DEFAULT_FLUSH_EVERY, False)]
        for flush_every, write_footer in memory_runs if long_ticks else ():  # flat: RSS must not follow sim time
            *_, rss_mb = run(Path(tmp) / "memory.rrd", samples, long_ticks, flush_every, write_footer)
            trace = " ".join(f"{mb:.0f}" for mb in rss_mb)
            print(f"RSS [MB] every 10 sim s, flush_every={flush_every}, write_footer={write_footer}: {trace}")


if __name__ == "__main__":
    main()
