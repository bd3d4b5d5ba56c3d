"""``controller.mode: walk``: the paper's high level (Sec. III) over the whole-body QP.

Every tick the state machine (``control.gait``) gives the phase:

- stand, then weight shift: both feet held, the CoM by a PD to the middle of the feet, then
  along a minimum-jerk blend to the LIPM apex over the first stance foot;
- single support: the footstep MPC re-plans P[1..N] from the measured CoM state, the swing
  foot follows an arc to P[1] (``walking.swing``) on the sensed ground (``walking.ground``),
  the CoM's horizontal acceleration is the LIPM's about the stance foot (Eq. 5) and its
  height a PD; the torso is held upright along the heading.

The whole-body QP turns these task accelerations into torques.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from walkctl.constants import GRAVITY
from walkctl.control.commands import CommandSchedule
from walkctl.control.footsteps import FootstepMPC, TurningFootstepMPC
from walkctl.control.gait import Gait, Mode, StepClock, other
from walkctl.control.lipm import acceleration as lipm_acceleration
from walkctl.control.params import ControllerParams
from walkctl.control.regulators import SpeedRegulator, orientation_pd, position_pd, yaw_rotation
from walkctl.control.step_timing import StepTimer
from walkctl.control.swing import SwingArc, minimum_jerk
from walkctl.control.types import ControlOutput, StepPhase
from walkctl.control.walking.ground import Footprint, GroundEstimator, plane_heights
from walkctl.control.walking.swing import SwingFootControl, landing_rotation
from walkctl.control.wbc.controller import WbcRequest, WholeBodyController
from walkctl.robot.model import FOOT_LENGTH, SIDES, RobotModel, RobotState, state_from_observation
from walkctl.robot.rotations import rotate_xy, yaw_matrix, yaw_of_rotation
from walkctl.robot.state import Observation


@dataclass
class _Step:
    """One single-support step: its stance, the swing arc and what the swing lands relative to."""

    index: int
    stance: str
    stance_sole_in_world: np.ndarray
    arc: SwingArc
    rotation_swing_at_liftoff: np.ndarray  # (3, 3) sole to world
    # (centre, unit normal) in world: where the swing foot's sole last stood settled
    swing_footprint: tuple[np.ndarray, np.ndarray]
    com_at_start: np.ndarray = field(default_factory=lambda: np.zeros(2))
    start_time: float = 0.0
    landed_early: bool = False
    # step timing adaptation: the swing's own clock, (t0, tau0, rate) with tau = tau0 + rate (t - t0)
    # [s] on the arc's nominal duration, so the arc ends when the re-timed step does; None: the
    # step keeps its nominal duration and tau is the time in the step
    swing_clock: tuple[float, float, float] | None = None
    # the stance sole's settled poses during this step: the stance foot's footprint for its
    # next swing
    stance_footprint: Footprint = field(default_factory=Footprint)

    def swing_time(self, time_in_step: float) -> tuple[float, float]:
        """(tau, d tau / dt): where the swing is on its arc, and how fast the arc is run."""
        if self.swing_clock is None:
            return time_in_step, 1.0
        t0, tau0, rate = self.swing_clock
        return min(tau0 + rate * (time_in_step - t0), self.arc.duration), rate

    def retime(self, time_in_step: float, duration: float) -> None:
        """The step now lasts ``duration`` [s]: the rest of the arc is run so that it ends then."""
        tau, _ = self.swing_time(time_in_step)
        rate = (self.arc.duration - tau) / max(duration - time_in_step, 1e-6)
        self.swing_clock = (time_in_step, tau, rate)


class WalkController:
    def __init__(self, model: RobotModel, wbc: WholeBodyController, params: ControllerParams, timestep: float) -> None:
        self.model, self.wbc, self.params, self.dt = model, wbc, params, timestep
        # the constant command's ramp: the speed it divides by (params are frozen)
        self._ramp_speed = max(float(np.max(np.abs(params.v_ref))), 1e-6)
        self.gains = params.gains.walk
        timing = params.gains.gait
        self.gait = Gait(params.step_period, timing.settle, timing.shift, timing.first_stance)
        self._average_settle = timing.references == "settle_mean"
        # step timing adaptation (off: the paper's fixed period, ``Gait.phase`` alone)
        self.timing = params.mpc.step_timing
        self.clock = StepClock(self.gait) if self.timing.enabled else None
        # the command: constant (the paper: v_ref from the start, in the world frame, the old
        # arithmetic kept bit for bit), or a schedule, which may turn (v_ref in the heading frame)
        self.schedule = (
            CommandSchedule(
                params.v_ref,
                params.yaw_rate,
                params.commands,
                self.gait.walk_start,
                self.gains.v_ref_rate,
                self.gains.yaw_rate_rate,
            )
            if params.commands or params.yaw_rate != 0.0
            else None
        )
        self.turning = self.schedule is not None and self.schedule.turns
        mpc_type = TurningFootstepMPC if self.turning else FootstepMPC
        extra = {"foot_length": FOOT_LENGTH} if self.turning else {}
        self.mpc = mpc_type(
            params.horizon,
            params.step_period,
            params.com_height,
            params.foot_separation,
            params.mpc.limits,
            params.mpc.weights,
            params.mpc.qp,
            params.mpc.solver,
            params.mpc.closed_form,
            **extra,
        )
        self.timer = (
            StepTimer(self.timing, params.mpc.limits, params.com_height, params.foot_separation)
            if self.timing.enabled
            else None
        )
        self.speed = SpeedRegulator(
            np.array(params.v_ref), params.gains.speed, position_feedback=params.position_feedback
        )
        self.ground = GroundEstimator(self.gains, timestep)
        self.swing = SwingFootControl(self.gains)
        self.ticks = 0
        self._step: _Step | None = None
        self._stand_com: np.ndarray | None = None
        self._heading = np.eye(3)
        self._plan = None
        self._ground_z = 0.0
        self._v_command = np.zeros(2)  # [m/s] the velocity the MPC tracks, world frame
        # turning: the commanded heading [rad] (world yaw; integrated from the start's heading)
        # and rate [rad/s]; the footsteps' planned yaws
        self._heading_yaw = 0.0
        self._yaw_rate = 0.0
        self._scheduled_v_ref = np.zeros(2)  # [m/s] the schedule's v_ref this tick (heading frame)
        self._footstep_yaws: np.ndarray | None = None

    # --- helpers ------------------------------------------------------------------------------

    def _sole(self, state: RobotState, side: str) -> np.ndarray:
        return state.transform_sole_to_world[side].translation.copy()

    def _upright_torso(self, state: RobotState) -> np.ndarray:
        if self.turning:  # along the commanded heading, turning with it
            return orientation_pd(
                self.gains.torso,
                state.rotation_base_to_world,
                state.angular_velocity_base_in_world,
                yaw_matrix(self._heading_yaw),
                np.array([0.0, 0.0, self._yaw_rate]),
            )
        return orientation_pd(
            self.gains.torso, state.rotation_base_to_world, state.angular_velocity_base_in_world, self._heading
        )

    # --- stand and weight shift -----------------------------------------------------------------

    def _double_support(self, state: RobotState, com_target_xy: np.ndarray) -> WbcRequest:
        target = np.array([*com_target_xy, self._ground_z + self.params.com_height])
        com = position_pd(
            self.gains.com_double_support, state.position_com_in_world, state.velocity_com_in_world, target
        )
        return WbcRequest(
            dict.fromkeys(SIDES, True),
            com,
            self._upright_torso(state),
            contact_damping=self.gains.stand_contact_damping,
        )

    def _apex_target(self, state: RobotState) -> np.ndarray:
        """Where the CoM is at rest mid-step in the periodic gait of width d: (d/2)/cosh(T/2tau)
        inside the stance foot (Eq. 6 with a symmetric orbit)."""
        first = self._sole(state, self.gait.first_stance)[:2]
        inward = 1.0 if self.gait.first_stance == "right" else -1.0
        tau = np.sqrt(self.params.com_height / GRAVITY)
        apex = self.params.foot_separation / 2 / np.cosh(self.params.step_period / (2 * tau))
        return np.array([self._stand_com[0], first[1] + inward * apex])

    def _reference_sample(self, state: RobotState, yaw_from_first: float) -> np.ndarray:
        """This tick's estimate of the standing references: the soles' midpoint (x, y) and mean
        height [m], and the heading's yaw from the first tick's [rad]."""
        soles = [self._sole(state, s) for s in SIDES]
        return np.array([*(soles[0][:2] + soles[1][:2]) / 2, (soles[0][2] + soles[1][2]) / 2, yaw_from_first])

    def _average_references(self, state: RobotState) -> None:
        """``references: settle_mean``: the rest point, the ground height and the heading as the
        means of their estimates over the settle phase so far, so that the sensor noise of one
        reading does not set them for the whole walk (at the first tick the state filter's
        estimate is one raw reading; docs/controller.md). The heading is averaged as the yaw
        difference from the first tick's."""
        yaw = math.remainder(yaw_of_rotation(yaw_rotation(state.rotation_base_to_world)) - self._first_yaw, math.tau)
        self._reference_sum += self._reference_sample(state, yaw)
        self._reference_count += 1
        mean = self._reference_sum / self._reference_count
        self._stand_com = mean[:2]
        self._ground_z = float(mean[2])
        self._heading_yaw = float(self._first_yaw + mean[3])
        self._heading = yaw_matrix(self._heading_yaw)

    def _standing(self, state: RobotState, mode: Mode, time_in_mode: float) -> WbcRequest:
        if self._stand_com is None:
            self._reference_sum, self._reference_count = self._reference_sample(state, 0.0), 1
            self._stand_com = self._reference_sum[:2].copy()
            self._ground_z = float(self._reference_sum[2])
            self._heading = yaw_rotation(state.rotation_base_to_world)
            self._heading_yaw = yaw_of_rotation(self._heading)
            self._first_yaw = self._heading_yaw
        elif mode is Mode.STAND and self._average_settle:
            self._average_references(state)
        target = self._stand_com
        if mode is Mode.SHIFT:  # to the LIPM apex over the first stance foot
            s = min(time_in_mode / self.gait.shift, 1.0)
            blend = minimum_jerk(s)
            target = self._stand_com + (self._apex_target(state) - self._stand_com) * blend
        return self._double_support(state, target)

    # --- single support -------------------------------------------------------------------------

    def _begin_step(self, state: RobotState, index: int, stance: str, now: float) -> _Step:
        swing = other(stance)
        stance_sole = self._sole(state, stance)
        self._ground_z = float(stance_sole[2])
        start = self._sole(state, swing)
        target = start.copy()
        duration = self.gait.step_duration(index)
        arc = SwingArc(start, target, duration, self.gains.swing_height)
        rotation = state.transform_sole_to_world[swing].rotation.copy()
        # this swing foot was the last stance foot: its footprint is the mean pose of its sole
        # while it stood still, not its pose at lift-off, when it is already tipping over its
        # toe or an edge; the first step (or a sole never still): its lift-off pose and the
        # ground estimate
        settled = self._step.stance_footprint.mean() if self._step is not None else None
        footprint = settled if settled is not None else (start.copy(), self.ground.normal.copy())
        return _Step(index, stance, stance_sole, arc, rotation, footprint, state.position_com_in_world[:2].copy(), now)

    def _next_step(self, state: RobotState, index: int, stance: str, now: float):
        """At a step switch: the touchdown of the foot that swung (and the speed regulator's
        update from the step's average velocity), then the new step."""
        touchdown = None
        if self._step is not None:  # the swing foot lands now: a touchdown
            landed = other(self._step.stance)
            yaw = yaw_of_rotation(state.transform_sole_to_world[landed].rotation)
            touchdown = (landed, self._sole(state, landed), yaw)
            elapsed = now - self._step.start_time
            measured = (state.position_com_in_world[:2] - self._step.com_at_start) / max(elapsed, 1e-6)
            if self.turning:  # the regulator works in the heading frame (mid-step heading)
                measured = rotate_xy(-(self._heading_yaw - self._yaw_rate * elapsed / 2), measured)
            self.speed.update(now, state.position_com_in_world[:2], measured, self.params.step_period)
        else:
            self.speed.reset(now, state.position_com_in_world[:2])
        self._step = self._begin_step(state, index, stance, now)
        return touchdown

    def _plan_footsteps(self, state: RobotState, step: _Step, now: float, remaining: float) -> tuple[np.ndarray, float]:
        """Re-plan P[1..N] (Eq. 10-11), aim the swing arc at P[1] on its landing plane; return
        the plan with heights, (N, 3) in world, and the MPC's time [ms]."""
        g = self.gains
        t_mpc = time.perf_counter()
        # near touchdown the swing foot cannot follow a moving target: pin P[1] and keep
        # re-planning the steps after it
        frozen = step.arc.target_in_world[:2] if remaining < g.freeze_before_touchdown else None
        if self.schedule is None:  # the paper's constant command, ramped from rest
            ramp = min(
                1.0,
                g.v_ref_rate * (now - self.gait.walk_start) / self._ramp_speed,
            )
            self._v_command = self.speed.command * ramp
        else:  # the schedule ramps its own changes; the regulator offsets what it gives
            self.speed.v_ref = self._scheduled_v_ref
        if not self.turning:
            if self.schedule is not None:
                self._v_command = self.speed.command
        else:
            self._v_command = rotate_xy(self._heading_yaw, self.speed.command)
        if self.clock is not None and frozen is None and not step.landed_early:
            remaining = self._adapt_timing(state, step, now, remaining)
        plan, yaws = self._mpc_plan(state, step, remaining, frozen)
        if yaws is not None:
            self._footstep_yaws = yaws
        mpc_ms = (time.perf_counter() - t_mpc) * 1e3
        self._plan = plan
        heights = plane_heights(*self.ground.stance_plane(state, step.stance), plan.footsteps)
        heights[0] = plane_heights(
            *self.ground.landing_plane(state, step.stance, step.swing_footprint), plan.footsteps[0]
        )
        step.arc.target_in_world[:2] = plan.footsteps[0]
        step.arc.target_in_world[2] = heights[0] - g.landing_depth
        planned = np.empty((len(heights), 3))  # [footsteps | heights], as np.column_stack
        planned[:, :2] = plan.footsteps
        planned[:, 2] = heights
        return planned, mpc_ms

    def _mpc_plan(self, state: RobotState, step: _Step, remaining: float, frozen):
        """The footstep plan for this state with ``remaining`` [s] left in the step: (plan, the
        footsteps' yaws when turning, else None)."""
        if not self.turning:
            plan = self.mpc.plan(
                state.position_com_in_world[:2],
                state.velocity_com_in_world[:2],
                step.stance_sole_in_world[:2],
                remaining,
                step.stance == "left",
                self._v_command,
                fixed_next=frozen,
            )
            return plan, None
        return self.mpc.plan_turning(
            state.position_com_in_world[:2],
            state.velocity_com_in_world[:2],
            step.stance_sole_in_world[:2],
            yaw_of_rotation(state.transform_sole_to_world[step.stance].rotation),
            remaining,
            step.stance == "left",
            self.speed.command,  # heading frame
            self._heading_yaw,
            self._yaw_rate,
            fixed_next=frozen,
        )

    def _adapt_timing(self, state: RobotState, step: _Step, now: float, remaining: float) -> float:
        """Step timing adaptation (``controller.mpc.step_timing``, ``control.step_timing``): this
        step's duration from the DCM now; the swing arc is re-timed to end with it. Returns the
        time left in the step [s]."""
        if remaining < self.timing.min_remaining:  # too close to touchdown: the timing is kept
            return remaining
        clock = self.clock
        elapsed = now - clock.start
        heading = self._heading_yaw  # the commanded heading (constant on a straight walk)
        command = self.speed.command if self.turning else rotate_xy(-heading, self._v_command)
        com, com_velocity = state.position_com_in_world[:2], state.velocity_com_in_world[:2]
        duration = self.timer.duration(
            com + com_velocity / self.timer.omega,
            step.stance_sole_in_world[:2],
            heading,
            elapsed,
            self.gait.step_duration(clock.index),
            step.stance == "right",
            command,
        )
        if duration is None or duration == clock.duration:
            return remaining
        clock.set_duration(duration)
        step.retime(elapsed, duration)
        return duration - elapsed

    def _stance_on_edge(self, state: RobotState, step: _Step) -> bool:
        """The stance sole is tilted more than ``end_at_touchdown_tilt`` from its footprint's
        plane (the ground estimate's before it was sampled still): rolled onto an edge, it is
        no flat contact to hold beside the landed foot."""
        footprint = step.stance_footprint.mean()
        normal = footprint[1] if footprint is not None else self.ground.normal
        z_sole = state.transform_sole_to_world[step.stance].rotation[:, 2]
        return float(z_sole @ normal) < math.cos(self.timing.end_at_touchdown_tilt)

    def _single_support(self, state: RobotState, step: _Step, time_in_step: float) -> WbcRequest:
        g, p = self.gains, self.params
        swing = other(step.stance)
        # Eq. 5 about the stance foot in the plane; the height by PD to z0 above the stance sole
        com_xy = lipm_acceleration(state.position_com_in_world[:2], step.stance_sole_in_world[:2], p.com_height)
        z_target = step.stance_sole_in_world[2] + p.com_height
        com_z = position_pd(
            g.com_height, state.position_com_in_world[2:], state.velocity_com_in_world[2:], np.array([z_target])
        )
        com = np.array([com_xy[0], com_xy[1], com_z[0]])
        # the swing's place on its arc (re-timed steps run the arc faster or slower)
        tau, rate = step.swing_time(time_in_step)
        reference = step.arc.reference(tau)
        if rate != 1.0:
            position, velocity, acceleration = reference
            reference = (position, velocity * rate, acceleration * rate**2)
        if not step.landed_early and self.swing.has_landed(state, swing, step.arc, tau, reference[0][2]):
            step.landed_early = True  # a contact from now to the end of the step
            if self.clock is not None and self._stance_on_edge(state, step):
                # the switch is now: the next tick begins the next step (StepClock.phase)
                self.clock.set_duration(time_in_step + self.dt)
        if step.landed_early:
            return WbcRequest(dict.fromkeys(SIDES, True), com, self._upright_torso(state))
        _, normal = self.ground.landing_plane(state, step.stance, step.swing_footprint)
        swing_acc = self.swing.acceleration(
            state,
            swing,
            step.arc,
            tau,
            reference,
            step.rotation_swing_at_liftoff,
            landing_rotation(yaw_matrix(float(self._footstep_yaws[0])) if self.turning else self._heading, normal),
        )
        return WbcRequest({step.stance: True, swing: False}, com, self._upright_torso(state), {swing: swing_acc})

    # --- the tick -------------------------------------------------------------------------------

    def compute(self, obs: Observation) -> ControlOutput:
        start = time.perf_counter()
        now = self.ticks * self.dt
        self.ticks += 1
        q, v = state_from_observation(obs)
        state = self.model.update(q, v)
        phase = self.gait.phase(now) if self.clock is None else self.clock.phase(now)
        if self.schedule is not None and phase.mode is Mode.WALK:  # this tick's command, once
            self._scheduled_v_ref, rate = self.schedule.at(now)
            if self.turning:  # the commanded heading turns at the scheduled rate
                self._yaw_rate = rate
                self._heading_yaw += rate * self.dt
        touchdown = None
        mpc_ms = 0.0
        planned = None
        step_phase = None
        if phase.mode is not Mode.WALK:
            request = self._standing(state, phase.mode, phase.time_in_mode)
        else:
            if self._step is None or self._step.index != phase.step:
                touchdown = self._next_step(state, phase.step, phase.stance, now)
            step = self._step
            if phase.time_in_mode >= self.gains.ground_sample_time:
                sampled = self.ground.sample(state, step.stance)
                if sampled is not None:
                    step.stance_footprint.add(state.transform_sole_to_world[step.stance].translation, sampled)
            planned, mpc_ms = self._plan_footsteps(state, step, now, phase.remaining)
            request = self._single_support(state, step, phase.time_in_mode)
            duration = phase.time_in_mode + phase.remaining
            step_phase = StepPhase(phase.step, other(phase.stance), min(phase.time_in_mode / duration, 1.0 - 1e-12))
        result = self.wbc.solve(state, request)
        total_ms = (time.perf_counter() - start) * 1e3
        return ControlOutput(
            torques=result.torques,
            mpc_ms=mpc_ms,
            wbc_ms=total_ms - mpc_ms,
            qp_failed=not result.solved,
            qp_slack=result.slack if result.solved else None,
            qp_backup=result.backup,
            mpc_plan=self._plan.source if planned is not None else None,
            joint_accelerations=result.joint_accelerations,
            v_ref=self._v_command.copy(),
            planned_footsteps_in_world=planned,
            swing_arc=self._step.arc if self._step is not None else None,
            touchdown=touchdown,
            step_phase=step_phase,
            planned_footstep_yaws=self._footstep_yaws if self.turning and planned is not None else None,
            heading_command=self._heading_yaw if self.turning else None,
            yaw_rate_command=self._yaw_rate,
        )
