"""One run, built and stepped from Python: the one place that builds and wires
config -> model -> world -> controller -> recorder -> closed loop. The CLI, the sweep workers,
the tests and the benchmarks all go through it.

    exp = load_experiment("push")
    with Session(exp) as session:          # built, not yet stepped
        session.push([0.0, 60.0, 0.0], duration=0.3)   # from now, on the pelvis, world frame
        while session.step(500) and session.time < 10.0:
            print(session.time, session.observation.position_base_in_world)
        print(session.summary())

    summary = run_experiment(exp, recording=Path("runs/push.rrd"))   # the whole duration

The heavy modules (PyBullet, Pinocchio, Rerun) are imported when a session is built, not when
this module is imported.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from walkctl import WalkctlError
from walkctl.config import Experiment

#: ``progress(sim_time, wall_seconds)``, called every 100 ticks and at the end
Progress = Callable[[float, float], None]


class Session:
    """World, controller, recorder and closed loop of one experiment, ready to step.

    ``recording``: a ``.rrd`` file to record to (None: no recording). ``gui``: PyBullet's GUI.
    ``metrics``: collect the run's indicators (walkctl/metrics.py; the summary's ``metrics``
    object); ``metrics_dir``: also keep their time series and write one Eurobench-style YAML
    file per indicator there when the session closes (implies ``metrics``).
    Hooks for tools that fingerprint or inspect a run (benchmarks/identity.py):
    ``wrap_controller(controller) -> controller`` replaces the controller the loop calls (e.g. a
    wrapper that sees every output), ``on_sample(sample)`` is called with every TickSample the
    recorder receives, in tick order, 100 ticks at a time (only when recording).

    Attributes: ``exp``, ``model`` (the controller's RobotModel), ``world`` (the simulator),
    ``controller``, ``recorder`` (or None), ``loop`` (the :class:`~walkctl.experiment.ClosedLoop`).
    """

    def __init__(
        self,
        exp: Experiment,
        recording: Path | str | None = None,
        gui: bool = False,
        *,
        metrics: bool = True,
        metrics_dir: Path | str | None = None,
        wrap_controller: Callable[[Any], Any] | None = None,
        on_sample: Callable[[Any], None] | None = None,
    ) -> None:
        from walkctl.control.controller import build_controller
        from walkctl.experiment import ClosedLoop, world_spec
        from walkctl.robot.model import LEG_JOINT_NAMES, RobotModel, urdf_path
        from walkctl.sim.engines import make_world

        self.exp = exp
        self.recording = Path(recording) if recording is not None else None
        self.recorder = None
        self._sampler = None
        self.world = None
        self.metrics = None
        self.metrics_dir = Path(metrics_dir) if metrics_dir is not None else None
        self._closed = False
        self.model = model = RobotModel(urdf_path(exp.robot.model))
        nominal_q = model.standing_configuration()
        self.world = world = make_world(world_spec(exp, model, gui=gui), model.joint_names)
        try:
            world.reset(nominal_q[7:], base_xy=(float(nominal_q[0]), float(nominal_q[1])))
            controller = build_controller(model, exp.controller.to_params(), exp.world.friction, exp.world.timestep)
            if wrap_controller is not None:
                controller = wrap_controller(controller)
            self.controller = controller
            if metrics or self.metrics_dir is not None:
                from walkctl.metrics import MetricsCollector

                self.metrics = MetricsCollector(model, world.dt, world.joint_names, series=self.metrics_dir is not None)
            sampler = None
            if self.recording is not None:
                from walkctl.record.rerun import RerunRecorder
                from walkctl.record.urdf_shapes import load_link_shapes

                self.recording.parent.mkdir(parents=True, exist_ok=True)
                self.recorder = RerunRecorder(
                    self.recording,
                    link_names=world.link_names,
                    link_shapes=load_link_shapes(model.urdf_path),
                    leg_joint_names=list(LEG_JOINT_NAMES),
                    experiment_name=exp.name,
                    margins=self.metrics is not None,
                )
                if world.height_grid is not None:
                    self.recorder.log_terrain(*world.height_grid.mesh())
                else:
                    s = 50.0
                    self.recorder.log_terrain(
                        np.array([[-s, -s, 0], [s, -s, 0], [s, s, 0], [-s, s, 0]], float),
                        np.array([[0, 1, 2], [0, 2, 3]]),
                    )
                sampler = self._sampler = Sampler(model, self.recorder, on_sample, self.metrics)
            self.loop = ClosedLoop(exp, model, world, controller, self.recorder, sampler, self.metrics)
            self.loop.start(exp.duration)
        except BaseException:
            self.close()
            raise

    # --- stepping -------------------------------------------------------------------------------

    def step(self, n: int = 1, progress: Progress | None = None) -> int:
        """Run ``n`` ticks of the world's timestep (1 ms), stopping early after a tick that ends
        in a fall; returns the ticks run (0 once fallen). Not capped at the experiment's
        duration: step as long as you like."""
        if self._closed:
            raise WalkctlError("the session is closed")
        return self.loop.step(n, progress)

    def run(self, seconds: float | None = None, progress: Progress | None = None) -> int:
        """Step ``seconds`` more (default: what remains of the experiment's duration)."""
        if seconds is None:
            n = self.loop.n_ticks - self.loop.ticks
        else:
            n = int(round(seconds / self.world.dt))
        return self.step(n, progress)

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return self.loop.time

    @property
    def fell(self) -> bool:
        return self.loop.fell

    @property
    def ticks(self) -> int:
        return self.loop.ticks

    @property
    def observation(self):
        """The robot's current true state (an :class:`~walkctl.robot.state.Observation`: joint
        positions and velocities, base pose and twist in the world), before noise and delay."""
        return self.loop.observation

    def summary(self) -> dict[str, Any]:
        """The summary dict of the ticks run so far: the same keys as ``walkctl run`` prints.
        ``mean_velocity`` is from half the experiment's duration on (from the start while the
        session has not got there)."""
        out = self.loop.summary().as_dict()
        out["recording"] = str(self.recording) if self.recording is not None else None
        return out

    def continue_as(self, exp: Experiment) -> None:
        """Go on as the run of ``exp``, which differs from this session's experiment at most in
        its pushes' forces, before any push has begun (:meth:`ClosedLoop.continue_as
        <walkctl.experiment.ClosedLoop.continue_as>`; raises ``WalkctlError`` otherwise)."""
        if self._closed:
            raise WalkctlError("the session is closed")
        self.loop.continue_as(exp)
        self.exp = exp

    # --- your own perturbations -----------------------------------------------------------------

    def push(
        self,
        force: Sequence[float],
        duration: float,
        start: float | None = None,
        link: str = "pelvis",
    ) -> None:
        """Schedule a push: the constant external ``force`` [N, world frame] on ``link``'s origin
        for ``duration`` s from ``start`` (default: now), applied by the simulator like the
        experiment file's ``perturbations.pushes`` (and drawn in the recording)."""
        from walkctl.sim.perturbations import Push

        if self._closed:
            raise WalkctlError("the session is closed")
        force = tuple(float(f) for f in force)
        if len(force) != 3 or not all(np.isfinite(force)):
            raise WalkctlError(f"push: force is three finite numbers [N], got {force}")
        if not duration > 0:
            raise WalkctlError(f"push: duration must be > 0 s, got {duration}")
        when = self.time if start is None else float(start)
        push = Push(when, float(duration), force, link)  # type: ignore[arg-type]
        self.world.add_push(push)
        if self.recorder is not None:
            self.recorder.event(when, f"push (session): {list(force)} N on {link} for {duration} s")

    # --- metrics --------------------------------------------------------------------------------

    def write_metrics(self, directory: Path | str | None = None) -> list[Path]:
        """Write the indicators so far, one YAML file each, to ``directory`` (default: the
        session's ``metrics_dir``); the files written. Time series only with ``metrics_dir``."""
        directory = directory if directory is not None else self.metrics_dir
        if self.metrics is None or directory is None:
            raise WalkctlError("no metrics to write: build the session with metrics=True or a metrics_dir")
        return self.metrics.write(directory)

    # --- closing --------------------------------------------------------------------------------

    def close(self) -> None:
        """Close the recorder (the file is complete), write the metrics files (with a
        ``metrics_dir``) and close the simulator. Idempotent."""
        if self._closed:
            return
        self._closed = True
        try:
            if self.recorder is not None:
                try:
                    if self._sampler is not None:
                        self._sampler.flush()  # the last ticks' samples
                finally:
                    self.recorder.close()
            if self.metrics is not None and self.metrics_dir is not None and self.metrics.ticks:
                self.metrics.write(self.metrics_dir)
        finally:
            if self.world is not None:
                self.world.close()

    def __enter__(self) -> Session:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def run_experiment(
    exp: Experiment,
    recording: Path | str | None = None,
    quiet: bool = True,
    gui: bool = False,
    progress: Progress | None = None,
    *,
    metrics: bool = True,
    metrics_dir: Path | str | None = None,
) -> dict[str, Any]:
    """Run ``exp`` for its whole duration (or up to a fall); return the summary dict of
    ``walkctl run``. ``progress(sim_time, wall)`` is called every 100 ticks; without one and
    with ``quiet=False``, a progress bar is drawn on stderr. ``metrics``/``metrics_dir``: as
    :class:`Session` (the indicator files are written when the run ends)."""
    bar = ProgressBar(exp.duration) if progress is None and not quiet else None
    report = bar.update if bar is not None else progress
    try:
        with Session(exp, recording=recording, gui=gui, metrics=metrics, metrics_dir=metrics_dir) as session:
            session.loop.step(session.loop.n_ticks, report)
            if report is not None:
                report(session.time, session.loop.wall)
            return session.summary()
    finally:
        if bar is not None:
            bar.close()


class Sampler:
    """Hands the recorder one TickSample per tick (link poses every 10th tick, the swing arc
    every 50th; the capture-point and CoP margins from ``metrics``, if any), ``batch`` ticks at a
    time. ``on_sample(sample)``, if given, sees every sample, in tick order, when its batch is
    handed over.

    On the loop's path (:meth:`__call__`) it keeps references to the tick's observation and
    controller output and reads only what changes after the tick: the simulator's link poses and
    push arrows, the swing arc's points (the arc's target moves in place as the MPC re-plans)
    and the metrics' margins. The rest runs once per batch, in :meth:`flush`: the true states'
    (q, v) in one array pass (``states_from_observations``, bitwise those of one at a time),
    then per tick the CoM and its velocity (Pinocchio), the TickSample and the recorder's copy
    into its buffers, in one tight loop instead of one at a time between the simulator's and
    the controller's work. The loop's observations and outputs are never written after they
    are made (both engines build fresh arrays each tick), so the samples are those of their
    ticks. :meth:`flush` before the recorder is closed (the session does).
    """

    def __init__(
        self, model, recorder, on_sample: Callable[[Any], None] | None = None, metrics=None, batch: int = 100
    ) -> None:
        import pinocchio

        from walkctl.record.sample import TickSample
        from walkctl.robot.model import states_from_observations

        self.model = model
        self.recorder = recorder
        self.on_sample = on_sample
        self.metrics = metrics
        self.batch = batch
        self.count = 0
        self._poses = None
        self._arc = None
        self._pending: list[tuple] = []
        self._leg_index = None  # the loop's leg joints in its torque vector (the same every tick)
        self._pin, self._states_from_observations, self._sample = pinocchio, states_from_observations, TickSample

    def __call__(self, world, obs, out, leg_index) -> None:
        if self._poses is None or self.count % 10 == 0:
            self._poses = world.link_poses()
        if self.count % 50 == 0:  # the swing arc at 20 Hz: it moves slowly, its points cost
            self._arc = out.swing_arc.points() if out.swing_arc is not None else None
        self.count += 1
        self._leg_index = leg_index
        pushes = world.push_arrows()
        metrics = self.metrics
        margins = (metrics.cp_margin, metrics.cop_margin) if metrics is not None else None
        self._pending.append((world.time, obs, out, self._poses, self._arc, pushes[0] if pushes else None, margins))
        if len(self._pending) >= self.batch:
            self.flush()

    def flush(self) -> None:
        """Hand the pending ticks' samples to ``on_sample`` and the recorder."""
        pending, self._pending = self._pending, []
        if not pending:
            return
        model, data, center_of_mass, make = self.model.model, self.model.data, self._pin.centerOfMass, self._sample
        log, on_sample = self.recorder.log, self.on_sample
        legs = self._leg_index
        q_rows, v_rows = self._states_from_observations([entry[1] for entry in pending])
        for (time, obs, out, poses, arc, push, margins), q, v in zip(pending, q_rows, v_rows, strict=True):
            com = center_of_mass(model, data, q, v)  # a copy of data.com[0]
            sample = make(
                time=time,
                link_positions_in_world=poses[0],
                link_quaternions_xyzw_in_world=poses[1],
                com_position_in_world=com,
                com_velocity_in_world=data.vcom[0].copy(),
                v_ref=out.v_ref,
                leg_torques=out.torques[legs],
                mpc_ms=out.mpc_ms,
                wbc_ms=out.wbc_ms,
                planned_footsteps_in_world=out.planned_footsteps_in_world,
                planned_footstep_yaws=out.planned_footstep_yaws,
                yaw_rate_command=out.yaw_rate_command,
                yaw_rate_measured=float(obs.angular_velocity_base_in_world[2]),
                swing_arc_in_world=arc,
                push=push,
            )
            if margins is not None:
                sample.cp_margin, sample.cop_margin = margins
            if on_sample is not None:
                on_sample(sample)
            log(sample)


class ProgressBar:
    """A Rich progress bar on stderr: simulated time and real-time factor."""

    def __init__(self, total: float) -> None:
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        self.progress = Progress(
            TextColumn("[bold]sim"),
            BarColumn(),
            TextColumn("{task.completed:.1f}/{task.total:.1f} s"),
            TextColumn("RTF {task.fields[rtf]:.2f}"),
            TimeElapsedColumn(),
            console=Console(stderr=True),
            transient=True,
        )
        self.task = self.progress.add_task("sim", total=total, rtf=0.0)
        self.progress.start()

    def update(self, sim_time: float, wall: float) -> None:
        self.progress.update(self.task, completed=sim_time, rtf=sim_time / wall if wall > 0 else 0.0)

    def close(self) -> None:
        self.progress.stop()
