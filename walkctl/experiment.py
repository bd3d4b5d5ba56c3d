"""The closed loop: step the world, hand the controller its (noisy, delayed) observation,
apply its torques, detect falls, collect the summary."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any, Protocol

import numpy as np

from walkctl import WalkctlError
from walkctl.config import Experiment, push_free_tree
from walkctl.control.types import ControlOutput
from walkctl.robot.model import LEG_JOINT_NAMES, RobotModel
from walkctl.robot.rotations import yaw_from_quat_xyzw
from walkctl.robot.state import Observation
from walkctl.sim.base import TerrainSpec, World, WorldSpec
from walkctl.sim.perturbations import DelayLine, Push, SensorNoise, delay_ticks
from walkctl.sim.servo import upper_body_servo_gains

#: The spec's fall criteria.
FALL_PELVIS_HEIGHT = 0.55  # [m] above the ground under it
FALL_TORSO_TILT = math.radians(45.0)


class Controller(Protocol):
    def compute(self, obs: Observation) -> ControlOutput: ...


class Metrics(Protocol):
    """What the loop hands a metrics collector (``walkctl.metrics.MetricsCollector``)."""

    heading_command: float  # [rad] set by the loop on a turning walk: the yaw error's reference

    def update(self, obs: Observation, applied_torques: np.ndarray, contacts: Any) -> None: ...
    def summary(self) -> dict[str, Any]: ...


class Recorder(Protocol):
    def log(self, sample: Any) -> None: ...
    def event(self, time: float, text: str, level: str = "INFO") -> None: ...
    def touchdown(self, time: float, position_in_world: np.ndarray, side: str, yaw: float = 0.0) -> None: ...
    def close(self) -> None: ...


class TimingStats:
    """Streaming mean / p50 / p99 of a duration [ms] in fixed memory (10 us bins up to 100 ms)."""

    BIN_MS = 0.01

    def __init__(self, max_ms: float = 100.0) -> None:
        self.counts = [0] * (int(max_ms / self.BIN_MS) + 1)  # a list: cheaper per add than an array
        self._last_bin = len(self.counts) - 1
        self.total = 0.0
        self.n = 0
        self.max = 0.0

    def add(self, ms: float) -> None:
        self.counts[min(int(ms / self.BIN_MS), self._last_bin)] += 1
        self.total += ms
        self.n += 1
        if ms > self.max:
            self.max = ms

    def percentile(self, pct: float) -> float:
        if self.n == 0:
            return 0.0
        index = int(np.searchsorted(np.cumsum(self.counts), math.ceil(pct / 100 * self.n)))
        return min((index + 0.5) * self.BIN_MS, self.max)  # bin centre, never above what was seen

    def summary(self, p50: bool = True) -> dict[str, float]:
        out = {"mean": round(self.total / self.n, 4) if self.n else 0.0}
        if p50:
            out["p50"] = round(self.percentile(50), 4)
        out["p99"] = round(self.percentile(99), 4)
        return out


def fixed_pushes(exp: Experiment) -> tuple[Push, ...]:
    """The experiment's pushes known before the run (a start and a world-frame force), as the
    world applies them; the others (placed in the gait or aimed in the heading frame) are
    resolved by the loop's PushSchedule when they begin."""
    return tuple(Push(p.start, p.duration, p.force, p.link) for p in exp.perturbations.pushes if p.fixed)


def world_spec(exp: Experiment, model: RobotModel, gui: bool = False) -> WorldSpec:
    t = exp.world.terrain
    terrain = TerrainSpec(kind=t.kind, **{k: v for k, v in t.model_dump().items() if k != "kind"})
    if t.kind == "rough" and t.seed is None:
        terrain = TerrainSpec(kind="rough", amplitude=t.amplitude, wavelength=t.wavelength, seed=exp.seed)
    vx = abs(exp.controller.v_ref[0])
    reach = max(20.0, vx * exp.duration * 1.5 + 10.0)
    pushes = fixed_pushes(exp)  # (the world's from the start; PushSchedule places the others)
    return WorldSpec(
        urdf_path=model.urdf_path,
        engine=exp.world.engine,
        timestep=exp.world.timestep,
        friction=exp.world.friction,
        terrain=terrain,
        extent_x=(-min(reach, 20.0) if exp.controller.v_ref[0] < 0 else -5.0, reach),
        extent_y=(-6.0, 6.0),
        added_mass=dict(exp.robot.added_mass),
        link_length=dict(exp.robot.link_length),
        pushes=pushes,
        torque_noise_nm=exp.perturbations.noise.torque_nm,
        seed=exp.seed,
        servo_gains=upper_body_servo_gains(model.joint_names),
        gui=gui,
    )


def heading_yaw(obs: Observation) -> float:
    """The pelvis's heading [rad]: the yaw of its x axis projected on the ground."""
    return yaw_from_quat_xyzw(obs.quaternion_base_in_world_xyzw)


class PushSchedule:
    """The experiment's pushes as they begin: each push's start is found (its ``start``, or
    the tick the controller reports single-support phase ``at_step`` at ``phase`` or later),
    its world-frame force is fixed then (``force``, or ``magnitude`` along ``direction_deg``
    from the pelvis's heading at that tick), and what happened is kept for the summary (start,
    force, the foot swinging). Pushes known before the run are already in the world; the
    others are handed to it here, to act from this tick for their duration."""

    def __init__(self, configs) -> None:
        self.pending = list(enumerate(configs))
        self.applied: list[dict[str, Any]] = []

    def begin(self, world: World, obs: Observation, step_phase) -> list[str]:
        """Start the pushes due at this tick (before ``world.step``); their event texts."""
        texts = []
        for item in list(self.pending):
            i, cfg = item
            if cfg.start is not None:
                due = obs.time >= cfg.start - 1e-9
            else:
                due = step_phase is not None and (
                    step_phase.index > cfg.at_step
                    or (step_phase.index == cfg.at_step and step_phase.phase >= (cfg.phase or 0.0) - 1e-9)
                )
            if not due:
                continue
            self.pending.remove(item)
            if cfg.force is not None:
                force = tuple(float(f) for f in cfg.force)
            else:
                angle = heading_yaw(obs) + math.radians(cfg.direction_deg)
                force = (cfg.magnitude * math.cos(angle), cfg.magnitude * math.sin(angle), 0.0)
            if not cfg.fixed:
                world.add_push(Push(obs.time, cfg.duration, force, cfg.link))
            entry = {
                "index": i,
                "start": round(obs.time, 4),
                "duration": cfg.duration,
                "force": [round(f, 4) for f in force],
                "link": cfg.link,
                "step": step_phase.index if step_phase is not None else None,
                "phase": round(step_phase.phase, 4) if step_phase is not None else None,
                "swing": step_phase.swing if step_phase is not None else None,
            }
            self.applied.append(entry)
            where = (
                f", step {entry['step']} at phase {entry['phase']}, {entry['swing']} foot swinging"
                if (step_phase is not None)
                else ""
            )
            texts.append(f"push {i}: {entry['force']} N on {cfg.link} for {cfg.duration} s{where}")
        return texts


@dataclass
class Summary:
    experiment: str
    engine: str = "pybullet"
    fell: bool = False
    fall_time: float | None = None
    fall_reason: str | None = None
    sim_time: float = 0.0
    wall_time: float = 0.0
    real_time_factor: float = 0.0
    distance: list[float] = field(default_factory=lambda: [0.0, 0.0])
    mean_velocity: list[float] = field(default_factory=lambda: [0.0, 0.0])
    steps_taken: int = 0
    max_torque_ratio: float = 0.0
    max_torque_joint: str | None = None  # the joint where max_torque_ratio was reached
    tick_ms: dict[str, float] = field(default_factory=dict)
    mpc_ms: dict[str, float] = field(default_factory=dict)
    wbc_ms: dict[str, float] = field(default_factory=dict)
    qp_failures: int = 0  # ticks the whole-body QP's solver failed on (the fallback answered)
    qp_slack_ticks: int = 0  # ticks whose exact QP was infeasible and the soft QP answered
    # ticks the QP's solver gave up on without a verdict and the backup solver answered
    qp_backup_ticks: int = 0
    # the largest slack over those ticks: stance feet's acceleration rows [m/s^2 or rad/s^2],
    # joint-range rows [rad/s^2]
    qp_max_slack: dict[str, float] = field(default_factory=lambda: {"contact_acceleration": 0.0, "joint_range": 0.0})
    # walking ticks whose footstep plan is not the footstep QP's solution: the solver's last
    # iterate (it ran out of iterations), or the last plan held (it gave no usable answer)
    mpc_unconverged_ticks: int = 0
    mpc_held_ticks: int = 0
    pushes: list[dict[str, Any]] = field(default_factory=list)  # as they began: PushSchedule
    recording: str | None = None
    metrics: dict[str, Any] | None = None  # the scalar indicators (walkctl/metrics.py), None when off

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def detect_fall(world: World, obs: Observation) -> str | None:
    """The spec's fall: pelvis below 0.55 m above the ground under it, torso tilt > 45 deg, or
    any body but the feet touching the ground."""
    x, y, z = obs.position_base_in_world.tolist()  # Python floats: unpacking an array makes NumPy scalars
    height = z - world.ground_height(x, y)
    if height < FALL_PELVIS_HEIGHT:
        return f"pelvis {height:.2f} m above the ground (< {FALL_PELVIS_HEIGHT} m)"
    up_z = world.link_z_axis_in_world_z("utorso")
    tilt = math.acos(max(-1.0, min(1.0, up_z)))
    if tilt > FALL_TORSO_TILT:
        return f"torso tilt {math.degrees(tilt):.0f} deg (> 45 deg)"
    touching = world.non_foot_ground_contacts()
    if touching:
        return f"{', '.join(touching)} touched the ground"
    return None


class ClosedLoop:
    """Runs one experiment: world + controller (+ recorder) at 1 kHz.

    ``recorder`` gets the touchdowns, pushes and a fall as they happen; ``recorder_sample(world,
    obs, out, leg_index)``, called after each tick's step with the true state the tick began
    from and the controller's output, hands it the tick samples (:class:`walkctl.session.Sampler`).
    """

    def __init__(
        self,
        exp: Experiment,
        model: RobotModel,
        world: World,
        controller: Controller,
        recorder: Recorder | None = None,
        recorder_sample: Callable[..., Any] | None = None,
        metrics: Metrics | None = None,
    ) -> None:
        self.exp, self.model, self.world, self.controller = exp, model, world, controller
        self.metrics = metrics
        self.recorder = recorder
        self.recorder_sample = recorder_sample
        noise = exp.perturbations.noise
        self.noise = SensorNoise(
            noise.position_deg, noise.velocity_deg_s, np.random.default_rng(np.random.SeedSequence([exp.seed, 0x5E]))
        )
        self.delay = DelayLine(delay_ticks(exp.perturbations.delay, exp.world.timestep))
        self.effort_limit = model.effort_limit
        self._torque_ratio = np.empty(len(model.effort_limit))  # |tau| / limit, per tick
        self.leg_index = np.array([model.joint_names.index(n) for n in LEG_JOINT_NAMES])

    def start(self, duration: float) -> None:
        """Prepare the loop state for a run of ``duration`` (the summary's velocity is over its
        last half); then :meth:`step` advances it."""
        exp, world = self.exp, self.world
        self.n_ticks = int(round(duration / world.dt))
        self._summary = Summary(experiment=exp.name, engine=exp.world.engine)
        self._tick, self._mpc, self._wbc = TimingStats(), TimingStats(), TimingStats()
        self._max_ratio = 0.0
        self._max_joint = -1  # index of the joint that reached it (model order)
        self._start_xy = world.observe().position_base_in_world[:2].copy()
        self._half_tick = self.n_ticks // 2
        self._half_xy, self._half_time = self._start_xy.copy(), 0.0
        self._push_schedule = PushSchedule(exp.perturbations.pushes)
        self._k = 0  # ticks done
        self._step_phase = None  # the last tick's ControlOutput.step_phase
        self._wall = 0.0  # wall-clock seconds spent in step()
        self._obs_true = world.observe()

    @property
    def wall(self) -> float:
        """Wall-clock seconds spent in :meth:`step`."""
        return self._wall

    @property
    def ticks(self) -> int:
        """Ticks run since :meth:`start`."""
        return self._k

    @property
    def time(self) -> float:
        """Simulated time [s] of the current (true) state."""
        return self._obs_true.time

    @property
    def fell(self) -> bool:
        return self._summary.fell

    @property
    def observation(self) -> Observation:
        """The current true state (before noise and delay)."""
        return self._obs_true

    @property
    def step_phase(self):
        """The single-support phase the last tick was in (``ControlOutput.step_phase``: None
        before the first tick, while standing, and in double support)."""
        return self._step_phase

    @property
    def pushes_begun(self) -> int:
        """How many of the experiment's pushes have begun."""
        return len(self._push_schedule.applied)

    def continue_as(self, exp: Experiment) -> None:
        """Go on as the run of ``exp``: an experiment whose ``push_free_tree`` is this one's
        (it differs at most in its pushes' forces), before any push has begun (else
        ``WalkctlError``, and nothing changed). The ticks run so far are then exactly those
        ``exp``'s run would have run; from here its pushes act. A sweep's shared prefix
        (walkctl/sweep/prefix.py) runs them once for all the values of a push's force."""
        if push_free_tree(exp) != push_free_tree(self.exp):
            raise WalkctlError(
                f"continue_as: {exp.name!r} differs from the running experiment in more than its pushes' forces"
            )
        if self.pushes_begun:
            raise WalkctlError(f"continue_as: {self.pushes_begun} push(es) have already begun")
        self.world.replace_pushes(fixed_pushes(exp))
        self.exp = exp
        self._push_schedule = PushSchedule(exp.perturbations.pushes)

    def step(self, n: int, progress: Callable[[float, float], None] | None = None) -> int:
        """Run up to ``n`` ticks; stop after a tick that ends in a fall (and do nothing once
        fallen). Returns the number of ticks run. ``progress(sim_time, wall)`` every 100 ticks."""
        if self._summary.fell or n <= 0:
            return 0
        world, summary = self.world, self._summary
        half_tick, half_xy, half_time = self._half_tick, self._half_xy, self._half_time
        schedule = self._push_schedule if self._push_schedule.pending else None
        tick, mpc, wbc = self._tick, self._mpc, self._wbc
        max_ratio = self._max_ratio
        # loop invariants, looked up once (a tick is ~1 ms: attribute lookups show)
        recorder, sample = self.recorder, self.recorder_sample
        sensed = self.delay.push if self.delay.ticks else None
        noisy = self.noise.apply if self.noise.enabled else None
        compute, clock = self.controller.compute, time.perf_counter
        effort_limit, ratio_buffer = self.effort_limit, self._torque_ratio
        metrics = self.metrics.update if self.metrics is not None else None
        collector = self.metrics
        foot_contacts = world.foot_contacts if metrics is not None else None
        first = self._k
        k = first - 1
        out = None
        wall_before = self._wall
        wall_start = clock() - wall_before
        obs_true = self._obs_true
        try:
            for k in range(first, first + n):
                if k == half_tick:
                    half_xy, half_time = obs_true.position_base_in_world[:2].copy(), obs_true.time
                seen = obs_true if noisy is None else noisy(obs_true)
                if sensed is not None:
                    seen = sensed(seen)
                t0 = clock()
                out = compute(seen)
                tick.add((clock() - t0) * 1e3)
                mpc.add(out.mpc_ms)
                wbc.add(out.wbc_ms)
                if out.qp_backup:
                    summary.qp_backup_ticks += 1
                plan_source = out.mpc_plan
                if plan_source is not None and plan_source != "solved":
                    if plan_source == "unconverged":
                        summary.mpc_unconverged_ticks += 1
                    else:  # "held", or "desired" (no plan yet)
                        summary.mpc_held_ticks += 1
                if out.qp_failed:
                    summary.qp_failures += 1
                elif out.qp_slack is not None:
                    summary.qp_slack_ticks += 1
                    largest = summary.qp_max_slack
                    largest["contact_acceleration"] = max(largest["contact_acceleration"], out.qp_slack[0])
                    largest["joint_range"] = max(largest["joint_range"], out.qp_slack[1])
                if out.heading_command is not None and collector is not None:
                    collector.heading_command = out.heading_command
                np.abs(out.torques, out=ratio_buffer)
                ratio_buffer /= effort_limit
                ratio = float(ratio_buffer.max())
                if ratio > max_ratio:
                    max_ratio = ratio
                    self._max_joint = int(ratio_buffer.argmax())
                if out.touchdown is not None:
                    summary.steps_taken += 1
                    if recorder is not None:
                        recorder.touchdown(obs_true.time, out.touchdown[1], out.touchdown[0], out.touchdown[2])
                if schedule is not None:
                    for text in schedule.begin(world, obs_true, out.step_phase):
                        if recorder is not None:
                            recorder.event(obs_true.time, text)
                    if not schedule.pending:
                        schedule = None
                # the world works in the model's joint order (it was built with model.joint_names)
                applied = world.step(out.torques)
                obs_before, obs_true = obs_true, world.observe()
                if metrics is not None:
                    metrics(obs_true, applied, foot_contacts())  # the truth after the step
                if sample is not None:  # the sampler hands the recorder its samples
                    sample(world, obs_before, out, self.leg_index)
                reason = detect_fall(world, obs_true)
                if reason is not None:
                    summary.fell, summary.fall_time, summary.fall_reason = True, round(obs_true.time, 4), reason
                    if self.recorder is not None:
                        self.recorder.event(obs_true.time, f"fall: {reason}", "ERROR")
                    break
                if progress is not None and (k + 1) % 100 == 0:
                    progress(obs_true.time, clock() - wall_start)
        finally:
            self._wall = clock() - wall_start
            self._k = k + 1
            if out is not None:
                self._step_phase = out.step_phase
            self._obs_true, self._half_xy, self._half_time, self._max_ratio = obs_true, half_xy, half_time, max_ratio
        return self._k - first

    def summary(self) -> Summary:
        """The summary of the ticks run so far (a new object; the loop can go on)."""
        obs_true, wall = self._obs_true, self._wall
        summary = replace(self._summary)
        end_xy = obs_true.position_base_in_world[:2]
        summary.sim_time = round(obs_true.time, 4)
        summary.wall_time = round(wall, 3)
        summary.real_time_factor = round(obs_true.time / wall, 3) if wall > 0 else 0.0
        summary.distance = [round(float(x), 4) for x in end_xy - self._start_xy]
        if obs_true.time > self._half_time:
            mean_v = (end_xy - self._half_xy) / (obs_true.time - self._half_time)
            summary.mean_velocity = [round(float(x), 4) for x in mean_v]
        summary.max_torque_ratio = round(self._max_ratio, 4)
        summary.max_torque_joint = self.model.joint_names[self._max_joint] if self._max_joint >= 0 else None
        summary.tick_ms = self._tick.summary()
        summary.mpc_ms, summary.wbc_ms = self._mpc.summary(False), self._wbc.summary(False)
        summary.pushes = [dict(entry) for entry in self._push_schedule.applied]
        summary.qp_max_slack = dict(summary.qp_max_slack)
        summary.metrics = self.metrics.summary() if self.metrics is not None else None
        return summary

    def run(self, duration: float, progress: Callable[[float, float], None] | None = None) -> Summary:
        """Run ``duration`` seconds (or up to a fall) from the start; return the summary."""
        self.start(duration)
        self.step(self.n_ticks, progress)
        if progress is not None:
            progress(self._obs_true.time, self._wall)
        return self.summary()
