"""Where a closed-loop walking tick goes: simulator, sensor model, controller parts, recorder, glue.

    python benchmarks/profile_tick.py [--seconds 10] [--engine pybullet|mujoco] [--no-record]
                                      [--set PATH=VALUE ...] [--cprofile [--cprofile-sort tottime]]

walk.yaml at controller.v_ref=[0.4,0] (recording on by default, to a temporary .rrd) runs closed
loop through :class:`walkctl.session.Session`, as ``walkctl run`` does. Before the loop starts,
the real methods on the loop's path are replaced on their instances (or, for module-level
functions, in the module that calls them) by ``time.perf_counter`` wrappers; nothing in walkctl/
is edited. Each wrapper records its call's *self* time (its wall time minus that of the wrapped
calls inside it), so the parts never overlap and their sum plus "loop glue" (the loop's wall time
not inside any wrapper: ClosedLoop.step's own code) is the measured loop wall time.

Per part: mean [us/tick] over all ticks, p50 / p99 / max of its per-tick total, share of the loop
[%], and calls per tick. The wrappers themselves cost time (calibrated on an empty function at
start-up and printed; spread over the parent parts and the glue); the real-time factor is given
as measured and with that overhead taken out. ``--cprofile`` runs the same loop under cProfile
instead (no wrappers) and prints the top 25 functions.

It imports the walkctl of the tree it is in (not an installed one), so it can time a worktree.
Figures are printed, never asserted.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this tree's walkctl, even where another is installed

import walkctl.control.walking.controller as walking_module  # noqa: E402
import walkctl.experiment as experiment_module  # noqa: E402
from walkctl import load_experiment  # noqa: E402
from walkctl.control.estimator import FilteredController  # noqa: E402
from walkctl.session import Session  # noqa: E402

# (label, group, which code): the table's rows, in order
PARTS = [
    ("sim step", "simulator", "World.step: servo PD + torque clip + pushes + stepSimulation / mj_step"),
    ("sim observe", "simulator", "World.observe: joint states, base pose and twist"),
    ("fall check", "simulator", "experiment.detect_fall: ground height, torso tilt, contact points"),
    ("noise", "sensor model", "SensorNoise.apply (only when perturbations.noise is set)"),
    ("delay", "sensor model", "DelayLine.push (only when perturbations.delay is set)"),
    ("state filter", "sensor model", "StateFilter.__call__ (complementary filter, controller side)"),
    ("obs -> q, v", "model update", "robot.model.state_from_observation"),
    ("pinocchio update", "model update", "RobotModel.update: crba, nle, Jacobians, frames"),
    ("plan glue", "MPC", "WalkController._plan_footsteps less mpc.plan: ramp, ground planes, arc target"),
    ("mpc build", "MPC", "FootstepMPC.plan less its OSQP calls: q, l, u, warm start, plan"),
    ("mpc qp", "MPC", "the MPC's OSQPProblem.update + solve + warm_start (OSQP)"),
    ("task refs", "controller", "WalkController._single_support / _standing: LIPM, swing arc, PDs"),
    ("ground sample", "controller", "GroundEstimator.sample"),
    ("controller other", "controller", "WalkController.compute / FilteredController.compute own code"),
    ("wbc fill", "WBC", "Assembly.fill (exact form)"),
    ("wbc fill relaxed", "WBC", "the soft QP's Assembly.fill: only after a failed exact solve"),
    ("wbc qp update", "WBC", "exact QP: OSQPProblem.update (new Px, Ax, q, l, u; OSQP refactors its KKT matrix here)"),
    ("wbc qp solve", "WBC", "exact QP: OSQPProblem.solve (warm-started ADMM iterations)"),
    ("wbc qp other", "WBC", "exact QP: QPWorkspace.solve_values less update/solve (status, isfinite)"),
    ("wbc qp relaxed", "WBC", "soft QP: QPWorkspace.solve_values (after a failed exact solve)"),
    ("wbc torques", "WBC", "WholeBodyController.torques_from_solution (Eq. 2)"),
    ("wbc other", "WBC", "WholeBodyController.solve own code: clip, qdd, wrenches, WbcResult"),
    ("wbc set-up", "WBC", "WholeBodyController._set_up (first tick only: patterns, Assembly.check)"),
    ("rec link poses", "recorder", "World.link_poses (every 10th tick, for the recorder)"),
    ("rec sample", "recorder", "session.Sampler and its batches less link poses, rec log: CoM, swing arc, TickSample"),
    ("rec log", "recorder", "RerunRecorder.log less flush: copy into buffers"),
    ("rec flush", "recorder", "RerunRecorder._flush: send_columns every 5000 ticks"),
    ("rec events", "recorder", "RerunRecorder.touchdown / event"),
    ("foot contacts", "metrics", "World.foot_contacts: per-foot contact forces and points, for the metrics"),
    ("metrics update", "metrics", "MetricsCollector.update: margins, steps, work, torques (walkctl/metrics.py)"),
]
LABELS = [p[0] for p in PARTS]


class Profiler:
    """perf_counter wrappers that record self time per tick; ``end_tick`` closes a tick."""

    def __init__(self, max_ticks: int) -> None:
        self.clock = time.perf_counter
        self.stack = [0.0]  # child time of each open wrapped call; [0] collects top-level calls
        self.tick = [0]
        self.acc = {label: [0.0] * (max_ticks + 2) for label in LABELS}
        self.calls = dict.fromkeys(LABELS, 0)
        self.tick_end: list[float] = []
        self.start = 0.0

    def wrap(self, label: str, fn):
        clock, stack, acc, tick, calls = self.clock, self.stack, self.acc[label], self.tick, self.calls

        def wrapped(*args, **kwargs):
            stack.append(0.0)
            t0 = clock()
            try:
                return fn(*args, **kwargs)
            finally:
                dt = clock() - t0
                acc[tick[0]] += dt - stack.pop()
                stack[-1] += dt
                calls[label] += 1

        wrapped.__wrapped__ = fn
        return wrapped

    def wrap_tick_end(self, label: str, fn):
        """As ``wrap``, and the tick ends when the call returns (detect_fall: the tick's last call)."""
        inner = self.wrap(label, fn)
        clock, tick, ends = self.clock, self.tick, self.tick_end

        def wrapped(*args, **kwargs):
            try:
                return inner(*args, **kwargs)
            finally:
                ends.append(clock())
                tick[0] += 1

        return wrapped


def wrapper_overhead_us(n: int = 200_000) -> float:
    """Extra wall time per call of a wrapped empty function [us] (best of 5 rounds)."""
    prof = Profiler(1)
    prof.acc = {label: [0.0] * 4 for label in LABELS}

    def empty():
        return None

    wrapped = prof.wrap(LABELS[0], empty)
    best = []
    for _ in range(5):
        prof.tick[0] = 0
        t0 = time.perf_counter()
        for _ in range(n):
            empty()
        t1 = time.perf_counter()
        for _ in range(n):
            wrapped()
        t2 = time.perf_counter()
        best.append(((t2 - t1) - (t1 - t0)) / n * 1e6)
    return min(best)


def instrument(session: Session, prof: Profiler) -> None:
    """Replace the loop's methods by timed ones (on the instances; detect_fall and
    state_from_observation in the modules that call them)."""
    w = prof.wrap
    world, loop, controller = session.world, session.loop, session.controller
    world.step = w("sim step", world.step)  # looked up on the instance every tick
    world.observe = w("sim observe", world.observe)
    world.link_poses = w("rec link poses", world.link_poses)  # only the recorder's sampler calls it
    experiment_module.detect_fall = prof.wrap_tick_end("fall check", experiment_module.detect_fall)
    # the loop binds these at the start of step(): patch before it runs
    if loop.metrics is not None:
        world.foot_contacts = w("foot contacts", world.foot_contacts)
        loop.metrics.update = w("metrics update", loop.metrics.update)
    loop.noise.apply = w("noise", loop.noise.apply)
    loop.delay.push = w("delay", loop.delay.push)
    if isinstance(controller, FilteredController):
        controller.filter = w("state filter", controller.filter)
        inner = controller.inner
        controller.compute = w("controller other", controller.compute)
    else:
        inner = controller
    inner.compute = w("controller other", inner.compute)
    walking_module.state_from_observation = w("obs -> q, v", walking_module.state_from_observation)
    inner.model.update = w("pinocchio update", inner.model.update)
    if hasattr(inner, "_plan_footsteps"):  # mode walk
        inner._plan_footsteps = w("plan glue", inner._plan_footsteps)
        inner._single_support = w("task refs", inner._single_support)
        inner._standing = w("task refs", inner._standing)
        inner.ground.sample = w("ground sample", inner.ground.sample)
        mpc = inner.mpc
        plan = w("mpc build", mpc.plan)

        def plan_then_patch(*args, **kwargs):  # the MPC's OSQP problem exists after its first plan
            out = plan(*args, **kwargs)
            solver = mpc._solver
            if solver is not None and not hasattr(solver, "_profiled"):
                solver._profiled = True
                for name in ("update", "solve", "warm_start"):
                    setattr(solver, name, w("mpc qp", getattr(solver, name)))
            return out

        mpc.plan = plan_then_patch
    wbc = inner.wbc
    wbc.solve = w("wbc other", wbc.solve)
    wbc.torques_from_solution = w("wbc torques", wbc.torques_from_solution)
    set_up = w("wbc set-up", wbc._set_up)

    def set_up_then_patch(state):  # assembly and workspaces exist after the first tick's set-up
        set_up(state)
        wbc.assembly.fill = w("wbc fill", wbc.assembly.fill)
        wbc.soft_assembly.fill = w("wbc fill relaxed", wbc.soft_assembly.fill)
        exact = wbc.workspace
        solve_values = w("wbc qp other", exact.solve_values)

        def solve_values_then_patch(*args):  # OSQP is set up by the first solve_values
            x = solve_values(*args)
            if not hasattr(exact.problem, "_profiled"):
                exact.problem._profiled = True
                exact.problem.update = w("wbc qp update", exact.problem.update)
                exact.problem.solve = w("wbc qp solve", exact.problem.solve)
            return x

        exact.solve_values = solve_values_then_patch
        wbc.relaxed_workspace.solve_values = w("wbc qp relaxed", wbc.relaxed_workspace.solve_values)

    wbc._set_up = set_up_then_patch
    if session.recorder is not None:
        rec = session.recorder
        loop.recorder_sample = w("rec sample", loop.recorder_sample)
        rec.log = w("rec log", rec.log)
        rec._flush = w("rec flush", rec._flush)
        rec.touchdown = w("rec events", rec.touchdown)
        rec.event = w("rec events", rec.event)


def build(args, recording: Path | None) -> Session:
    overrides = [
        f"controller.v_ref=[{args.v_ref},0]",
        f"world.engine={args.engine}",
        f"duration={args.seconds}",
        *args.overrides,
    ]
    exp = load_experiment(ROOT / "experiments" / "walk.yaml", overrides)
    return Session(exp, recording=recording)


def run_profiled(args, recording: Path | None) -> None:
    session = build(args, recording)
    with session:
        n = session.loop.n_ticks
        prof = Profiler(n)
        instrument(session, prof)
        cpu0, proc0 = time.thread_time(), time.process_time()
        prof.start = time.perf_counter()
        ran = session.run()
        cpu, proc = time.thread_time() - cpu0, time.process_time() - proc0
        wall = session.loop.wall
        summary = session.summary()
        t_close = time.perf_counter()
    close_s = time.perf_counter() - t_close
    overhead = wrapper_overhead_us()
    report(args, prof, ran, wall, cpu, proc, summary, overhead, close_s, recording)


def report(args, prof, ticks, wall, cpu, proc, summary, overhead_us, close_s, recording) -> None:
    per_tick = {label: np.array(prof.acc[label][:ticks]) * 1e6 for label in LABELS}  # us
    ends = np.array(prof.tick_end[:ticks])
    tick_wall = np.diff(np.concatenate([[prof.start], ends])) * 1e6
    named = sum(per_tick.values())
    glue = tick_wall - named
    loop_us = wall * 1e6 / ticks  # ClosedLoop.step's own clock: the reference
    glue_mean = loop_us - named.mean()  # the loop's time outside any wrapper (incl. after the last tick end)
    sim_s = summary["sim_time"]
    calls_total = sum(prof.calls.values())
    print(
        f"walk.yaml v_ref=[{args.v_ref},0], {args.engine}, {sim_s:g} s simulated ({ticks} ticks),"
        f" recording {'on' if recording else 'off'}{', fell' if summary['fell'] else ''}"
    )
    print(f"{'part':18s} {'mean':>7s} {'p50':>7s} {'p99':>7s} {'max':>8s} {'share':>6s} {'calls':>6s}  [us/tick, %]")
    groups: dict[str, float] = {}
    for label, group, _ in PARTS:
        v = per_tick[label]
        groups[group] = groups.get(group, 0.0) + v.mean()
        if prof.calls[label] == 0:
            continue
        print(
            f"{label:18s} {v.mean():7.1f} {np.percentile(v, 50):7.1f} {np.percentile(v, 99):7.1f} {v.max():8.1f}"
            f" {100 * v.mean() / loop_us:6.1f} {prof.calls[label] / ticks:6.2f}"
        )
    print(
        f"{'loop glue':18s} {glue_mean:7.1f} {np.percentile(glue, 50):7.1f} {np.percentile(glue, 99):7.1f}"
        f" {glue.max():8.1f} {100 * glue_mean / loop_us:6.1f}    -    (ClosedLoop.step's own code)"
    )
    print(
        f"{'loop total':18s} {loop_us:7.1f} {np.percentile(tick_wall, 50):7.1f}"
        f" {np.percentile(tick_wall, 99):7.1f} {tick_wall.max():8.1f} {100.0:6.1f}"
    )
    print("\nby group [us/tick, % of the loop]:")
    for group, us in groups.items():
        if us > 0:
            print(f"  {group:13s} {us:7.1f} {100 * us / loop_us:5.1f} %")
    print(f"  {'loop glue':13s} {glue_mean:7.1f} {100 * glue_mean / loop_us:5.1f} %")
    controller_us = sum(groups[g] for g in ("sensor model", "model update", "MPC", "controller", "WBC"))
    controller_us -= per_tick["noise"].mean() + per_tick["delay"].mean()
    print(f"  (controller.compute = state filter + model update + MPC + controller + WBC: {controller_us:.1f} us)")
    over_tick = overhead_us * calls_total / ticks
    rtf = sim_s / wall
    rtf_clean = sim_s / max(wall - overhead_us * 1e-6 * calls_total, 1e-9)
    print(
        f"\nwrapper overhead: {overhead_us:.2f} us per wrapped call (empty function, calibrated),"
        f" {calls_total / ticks:.1f} calls/tick = {over_tick:.1f} us/tick"
        f" ({100 * over_tick / loop_us:.1f} % of the loop, inside the parts' and glue's figures)"
    )
    print(
        f"real-time factor {rtf:.2f} (loop wall {wall:.2f} s), {rtf_clean:.2f} without the wrapper overhead;"
        f" main-thread CPU RTF {sim_s / cpu:.2f}, process CPU {proc / wall:.2f} cores during the loop"
    )
    if recording is not None:
        size = recording.stat().st_size / 1e6 if recording.exists() else float("nan")
        print(f"recorder close (after the loop, not in the table): {close_s * 1e3:.0f} ms, file {size:.1f} MB")
    off = [label for label in ("noise", "delay") if prof.calls[label] == 0]
    if off:
        print(f"not called in this experiment (off): {', '.join(off)}")
    print("\nparts (self time: each less the wrapped calls inside it):")
    for label, group, code in PARTS:
        if prof.calls[label]:
            print(f"  {label:18s} [{group}] {code}")


def run_cprofile(args, recording: Path | None) -> None:
    session = build(args, recording)
    with session:
        profiler = cProfile.Profile()
        t0 = time.perf_counter()
        profiler.enable()
        session.run()
        profiler.disable()
        wall = time.perf_counter() - t0
        sim_s = session.time
    out = io.StringIO()
    stats = pstats.Stats(profiler, stream=out).strip_dirs().sort_stats(args.cprofile_sort)
    stats.print_stats(25)
    print(
        f"cProfile, walk.yaml v_ref=[{args.v_ref},0], {args.engine}, {sim_s:g} s simulated, recording"
        f" {'on' if recording else 'off'}: wall {wall:.1f} s under the profiler (RTF {sim_s / wall:.2f}; cProfile"
        f" slows Python code several-fold, C calls less: compare shares, not absolute times)"
    )
    print(out.getvalue())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=10.0, help="simulated seconds (default 10)")
    parser.add_argument("--engine", choices=("pybullet", "mujoco"), default="pybullet")
    parser.add_argument("--no-record", action="store_true", help="no recording (default: record to a temp .rrd)")
    parser.add_argument("--v-ref", type=float, default=0.4, help="forward velocity [m/s] (default 0.4)")
    parser.add_argument("--set", dest="overrides", action="append", default=[], help="PATH=VALUE, repeatable")
    parser.add_argument("--cprofile", action="store_true", help="cProfile instead of the wrappers: top 25")
    parser.add_argument("--cprofile-sort", default="cumulative", help="pstats sort key (cumulative, tottime, ...)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        recording = None if args.no_record else Path(tmp) / "profile.rrd"
        (run_cprofile if args.cprofile else run_profiled)(args, recording)


if __name__ == "__main__":
    main()
