"""``controller.mode: walk``: the paper's high level (Sec. III) over the whole-body QP.

Every tick: the state machine gives the support; the footstep MPC re-plans P[1..N] from the
measured CoM state; the swing foot follows an arc to P[1]; the CoM's horizontal acceleration
is the LIPM's about the stance foot (Eq. 5) and its height a PD; the torso and feet are held
upright by PDs. The whole-body QP turns these into torques.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from walkctl.config import ControllerConfig
from walkctl.constants import GRAVITY
from walkctl.control.controller import ControlOutput
from walkctl.control.footsteps import FootstepMPC
from walkctl.control.gait import Gait, Mode, other
from walkctl.control.lipm import acceleration as lipm_acceleration
from walkctl.control.regulators import PDGains, SpeedRegulator, orientation_pd, position_pd, yaw_rotation
from walkctl.control.swing import SwingArc, minimum_jerk
from walkctl.control.wbc.controller import WbcRequest, WholeBodyController
from walkctl.robot.model import SIDES, RobotModel, RobotState, state_from_observation
from walkctl.robot.state import Observation


@dataclass(frozen=True)
class WalkGains:
    com_height: PDGains = PDGains.critical(30.0)
    com_double_support: PDGains = PDGains.critical(60.0)  # standing and weight shift
    torso: PDGains = PDGains.critical(20.0)
    swing_position: PDGains = PDGains.critical(900.0)  # at touchdown
    swing_position_liftoff_kp: float = 400.0  # [1/s^2] at lift-off; critically damped in between
    swing_orientation: PDGains = PDGains.critical(400.0)
    swing_height: float = 0.07  # apex clearance [m]
    v_ref_rate: float = 0.25  # [m/s^2] how fast the commanded velocity ramps up from rest
    freeze_before_touchdown: float = 0.1  # [s] P[1] stops moving this long before touchdown
    landing_depth: float = 0.005  # the arc ends this far below the ground plane's height [m]
    early_contact: float = 0.002  # [m] late in the swing, a sole held this far above its arc has
    # touched down: it is a contact from then to the scheduled switch (0 turns this off)
    early_contact_speed: float = 0.03  # [m/s] ... and has stopped descending faster than this
    early_contact_after: float = 0.6  # fraction of the swing after which a touchdown is looked for
    follow_ground: bool = True  # land on the ground's sensed plane (slopes; see own_footprint), else
    # level at the stance sole's height
    ground_sample_time: float = 0.05  # [s] after touchdown the stance sole starts to give the ground's tilt
    ground_still_rate: float = 0.3  # [rad/s] ... while it turns slower than this
    ground_tau: float = 0.02  # [s] low-pass of the tilt estimate
    max_ground_tilt: float = 0.15  # [rad] a larger stance-sole tilt is taken as this much
    stand_contact_damping: float = 40.0  # [1/s] the feet's velocity damping in the QP while standing
    # and shifting the weight (docs/wbc.md: it holds the link-length error's stand phase, where
    # the model's left sole is centimetres from the real one); 0 is the paper's xdd = 0
    own_footprint: bool = True  # the swing foot lands on the plane of its own last footprint, else
    # on the plane of the stance sole


@dataclass
class _Step:
    index: int
    stance: str
    stance_sole_in_world: np.ndarray
    arc: SwingArc
    rotation_swing_at_liftoff: np.ndarray  # (3, 3) sole to world
    footprint: np.ndarray  # (3,) world: where the swing foot's sole last stood settled on the ground
    footprint_normal: np.ndarray  # (3,) world: the ground's normal there
    com_at_start: np.ndarray = field(default_factory=lambda: np.zeros(2))
    start_time: float = 0.0
    landed_early: bool = False
    # sums over the ticks the stance sole was sampled still (``_track_ground``): its centre and
    # its (bounded) normal; their means are the stance foot's footprint for its next swing
    settled_sole_sum: np.ndarray = field(default_factory=lambda: np.zeros(3))
    settled_normal_sum: np.ndarray = field(default_factory=lambda: np.zeros(3))
    settled_count: int = 0


class WalkController:
    def __init__(
        self,
        model: RobotModel,
        wbc: WholeBodyController,
        config: ControllerConfig,
        timestep: float,
        gains: WalkGains = WalkGains(),
    ) -> None:
        self.model, self.wbc, self.config, self.dt, self.gains = model, wbc, config, timestep, gains
        self.gait = Gait(config.step_period)
        self.mpc = FootstepMPC(config.horizon, config.step_period, config.com_height, config.foot_separation)
        self.speed = SpeedRegulator(np.array(config.v_ref), position_feedback=config.position_feedback)
        self.ticks = 0
        self._step: _Step | None = None
        self._stand_com: np.ndarray | None = None
        self._heading = np.eye(3)
        self._plan = None
        self._ground_z = 0.0
        self._v_command = np.zeros(2)
        self._ground_normal = np.array([0.0, 0.0, 1.0])  # world; from the last settled stance sole

    # --- helpers ------------------------------------------------------------------------------

    def _sole(self, state: RobotState, side: str) -> np.ndarray:
        return state.transform_sole_to_world[side].translation.copy()

    def _upright_torso(self, state: RobotState) -> np.ndarray:
        return orientation_pd(
            self.gains.torso, state.rotation_base_to_world, state.angular_velocity_base_in_world, self._heading
        )

    def _double_support(self, state: RobotState, com_target_xy: np.ndarray) -> WbcRequest:
        target = np.array([*com_target_xy, self._ground_z + self.config.com_height])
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
        tau = np.sqrt(self.config.com_height / GRAVITY)
        apex = self.config.foot_separation / 2 / np.cosh(self.config.step_period / (2 * tau))
        return np.array([self._stand_com[0], first[1] + inward * apex])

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
        # toe or an edge (on the rough terrain its centre was then 2-8 mm above the ground, 1-2
        # mm when settled, and on flat ground at 0.5 m/s its tilt up to 0.008 rad off)
        previous = self._step
        if previous is not None and previous.settled_count > 0:
            footprint = previous.settled_sole_sum / previous.settled_count
            footprint_normal = previous.settled_normal_sum / np.linalg.norm(previous.settled_normal_sum)
        else:  # the first step, or a stance sole never still: its lift-off pose and the estimate
            footprint, footprint_normal = start.copy(), self._ground_normal.copy()
        return _Step(
            index,
            stance,
            stance_sole,
            arc,
            rotation,
            footprint,
            footprint_normal,
            state.position_com_in_world[:2].copy(),
            now,
        )

    def _track_ground(self, state: RobotState, stance: str) -> np.ndarray | None:
        """The ground's tilt as the settled stance sole sees it: a sole held flat on the ground
        lies in its plane. Followed (low-passed over ``ground_tau``) only while the sole is
        still, from ``ground_sample_time`` after touchdown: a foot landing on its edge or
        tipping on it is not taken for the ground. Bounded by ``max_ground_tilt``; horizontal
        with ``follow_ground`` off. Returns the sampled (bounded) normal, None if not sampled."""
        g = self.gains
        if not g.follow_ground:
            return None
        omega = state.velocity_sole_local[stance][3:]
        if float(omega @ omega) > g.ground_still_rate**2:
            return None
        normal = state.transform_sole_to_world[stance].rotation[:, 2]
        tilt = float(np.arccos(min(normal[2], 1.0)))
        if tilt > g.max_ground_tilt:
            horizontal = normal[:2] / np.linalg.norm(normal[:2])
            normal = np.array([*(np.sin(g.max_ground_tilt) * horizontal), np.cos(g.max_ground_tilt)])
        estimate = self._ground_normal + min(1.0, self.dt / g.ground_tau) * (normal - self._ground_normal)
        self._ground_normal = estimate / np.linalg.norm(estimate)
        return normal

    def _ground_plane(self, state: RobotState, stance: str) -> tuple[np.ndarray, np.ndarray]:
        """The ground under the next footsteps: (a point, unit normal) in world, the plane of
        the last sampled tilt through the stance sole's centre."""
        return state.transform_sole_to_world[stance].translation, self._ground_normal

    def _landing_plane(self, state: RobotState, step: _Step) -> tuple[np.ndarray, np.ndarray]:
        """The ground the swing foot lands on at P[1]: (a point, unit normal) in world.

        With ``own_footprint`` (and ``follow_ground``), the plane of the swing foot's own last
        footprint: the mean pose of its sole while it last stood still. P[1] lies
        one stride ahead of it on the same foot's track, while the stance sole is a foot's
        width aside. On curved ground a plane misses by about half the curvature times the
        squared distance, and the stance plane's extrapolation across the width is the larger
        miss: on the 10 % rough terrain (``terrain.yaml``, 0.2 m/s) its height at P[1] was up
        to 17 mm above the ground (rms 7 mm; the swing foot still in the air at the switch,
        then landing tilted on an edge: the robot fell at 25.1 s), the own footprint's plane's
        up to 4.4 mm (rms 1.2-1.4 mm, seeds 0 and 1), and the own footprint's tilt predicts
        the tilt at P[1] about twice as well (diagnostic runs against the true ground,
        docs/results.md). On a plane both are the same plane. Else the
        stance sole's plane (``_ground_plane``), the code before this."""
        if self.gains.follow_ground and self.gains.own_footprint:
            return step.footprint, step.footprint_normal
        return self._ground_plane(state, step.stance)

    @staticmethod
    def _plane_heights(origin: np.ndarray, normal: np.ndarray, xy: np.ndarray) -> np.ndarray:
        """Heights [m] at the points ``xy`` (..., 2) of the plane through ``origin`` with ``normal``."""
        return origin[2] - (xy - origin[:2]) @ normal[:2] / normal[2]

    def _landing_rotation(self, normal: np.ndarray) -> np.ndarray:
        """Sole to world at touchdown: flat on the plane of ``normal``, along the heading."""
        x = self._heading[:, 0] - normal * float(self._heading[:, 0] @ normal)
        x /= np.linalg.norm(x)
        rotation = np.empty((3, 3))
        rotation[:, 0], rotation[:, 2] = x, normal
        # normal x x written out: np.cross costs ~20x more on 3-vectors (same products and
        # differences, bitwise equal)
        rotation[:, 1] = (
            normal[1] * x[2] - normal[2] * x[1],
            normal[2] * x[0] - normal[0] * x[2],
            normal[0] * x[1] - normal[1] * x[0],
        )
        return rotation

    # --- the tick -------------------------------------------------------------------------------

    def compute(self, obs: Observation) -> ControlOutput:
        start = time.perf_counter()
        now = self.ticks * self.dt
        self.ticks += 1
        q, v = state_from_observation(obs)
        state = self.model.update(q, v)
        phase = self.gait.phase(now)
        touchdown = None
        mpc_ms = 0.0
        planned = None
        if phase.mode is not Mode.WALK:
            if self._stand_com is None:
                soles = [self._sole(state, s) for s in SIDES]
                self._stand_com = (soles[0][:2] + soles[1][:2]) / 2
                self._ground_z = float((soles[0][2] + soles[1][2]) / 2)
                self._heading = yaw_rotation(state.rotation_base_to_world)
            target = self._stand_com
            if phase.mode is Mode.SHIFT:  # to the LIPM apex over the first stance foot
                s = min(phase.time_in_mode / self.gait.shift, 1.0)
                blend = minimum_jerk(s)
                target = self._stand_com + (self._apex_target(state) - self._stand_com) * blend
            request = self._double_support(state, target)
        else:
            if self._step is None or self._step.index != phase.step:
                if self._step is not None:  # the swing foot lands now: a touchdown
                    landed = other(self._step.stance)
                    touchdown = (landed, self._sole(state, landed))
                    elapsed = now - self._step.start_time
                    measured = (state.position_com_in_world[:2] - self._step.com_at_start) / max(elapsed, 1e-6)
                    self.speed.update(now, state.position_com_in_world[:2], measured, self.config.step_period)
                else:
                    self.speed.reset(now, state.position_com_in_world[:2])
                self._step = self._begin_step(state, phase.step, phase.stance, now)
            step = self._step
            if phase.time_in_mode >= self.gains.ground_sample_time:
                sampled = self._track_ground(state, step.stance)
                if sampled is not None:
                    step.settled_sole_sum += state.transform_sole_to_world[step.stance].translation
                    step.settled_normal_sum += sampled
                    step.settled_count += 1
            t_mpc = time.perf_counter()
            ramp = min(
                1.0,
                self.gains.v_ref_rate
                * (now - self.gait.walk_start)
                / max(float(np.max(np.abs(self.config.v_ref))), 1e-6),
            )
            self._v_command = self.speed.command * ramp
            # near touchdown the swing foot cannot follow a moving target: pin P[1] and keep
            # re-planning the steps after it
            frozen = step.arc.target_in_world[:2] if phase.remaining < self.gains.freeze_before_touchdown else None
            plan = self.mpc.plan(
                state.position_com_in_world[:2],
                state.velocity_com_in_world[:2],
                step.stance_sole_in_world[:2],
                phase.remaining,
                step.stance == "left",
                self._v_command,
                fixed_next=frozen,
            )
            mpc_ms = (time.perf_counter() - t_mpc) * 1e3
            self._plan = plan
            heights = self._plane_heights(*self._ground_plane(state, step.stance), plan.footsteps)
            heights[0] = self._plane_heights(*self._landing_plane(state, step), plan.footsteps[0])
            step.arc.target_in_world[:2] = plan.footsteps[0]
            step.arc.target_in_world[2] = heights[0] - self.gains.landing_depth
            planned = np.column_stack([plan.footsteps, heights])
            request = self._single_support(state, step, phase.time_in_mode)
        result = self.wbc.solve(state, request)
        total_ms = (time.perf_counter() - start) * 1e3
        return ControlOutput(
            torques=result.torques,
            mpc_ms=mpc_ms,
            wbc_ms=total_ms - mpc_ms,
            qp_failed=not result.solved,
            v_ref=self._v_command.copy(),
            planned_footsteps_in_world=planned,
            swing_arc=self._step.arc if self._step is not None else None,
            touchdown=touchdown,
        )

    def _single_support(self, state: RobotState, step: _Step, time_in_step: float) -> WbcRequest:
        g, cfg = self.gains, self.config
        swing = other(step.stance)
        # Eq. 5 about the stance foot in the plane; the height by PD to z0 above the stance sole
        com_xy = lipm_acceleration(state.position_com_in_world[:2], step.stance_sole_in_world[:2], cfg.com_height)
        z_target = step.stance_sole_in_world[2] + cfg.com_height
        com_z = position_pd(
            g.com_height, state.position_com_in_world[2:], state.velocity_com_in_world[2:], np.array([z_target])
        )
        com = np.array([com_xy[0], com_xy[1], com_z[0]])
        # swing foot: arc reference + PD, expressed in the sole frame for the QP
        position, velocity, feedforward = step.arc.reference(time_in_step)
        transform = state.transform_sole_to_world[swing]
        if (
            not step.landed_early
            and g.early_contact > 0
            and time_in_step > g.early_contact_after * step.arc.duration
            and transform.translation[2] - position[2] > g.early_contact
            and float(transform.rotation[2] @ state.velocity_sole_local[swing][:3]) > -g.early_contact_speed
        ):
            step.landed_early = True  # the ground holds the foot up: it has landed
        if step.landed_early:
            return WbcRequest(dict.fromkeys(SIDES, True), com, self._upright_torso(state))
        rotation = transform.rotation
        twist_local = state.velocity_sole_local[swing]
        velocity_world = rotation @ twist_local[:3]
        omega_world = rotation @ twist_local[3:]
        # the swing foot's stiffness grows over the swing (minimum-jerk blend): soft at lift-off,
        # when a stiff foot loop with a sensing delay shakes the stance foot loose (10.7 ms
        # delay: the stance foot slid at the first lift-off), stiff at touchdown, where the
        # landing place matters (a soft foot throughout fails the Fig. 4 pushes)
        s_swing = min(time_in_step / step.arc.duration, 1.0)
        kp = g.swing_position_liftoff_kp + (g.swing_position.kp - g.swing_position_liftoff_kp) * minimum_jerk(s_swing)
        gains = PDGains.critical(kp)
        linear = position_pd(gains, transform.translation, velocity_world, position, velocity, feedforward)
        # orientation: from the lift-off attitude to flat on the landing plane (of the own
        # footprint, ``_landing_plane``), over the planar part of the arc (a foot flat on a
        # slope is not turned level into the slope)
        _, normal = self._landing_plane(state, step)
        start, end = step.rotation_swing_at_liftoff, self._landing_rotation(normal)
        s = min(time_in_step / (step.arc.duration * step.arc.planar_share), 1.0)
        blend = minimum_jerk(s)
        target = start @ pin.exp3(blend * pin.log3(start.T @ end))
        angular = orientation_pd(g.swing_orientation, rotation, omega_world, target)
        swing_acc = np.concatenate([rotation.T @ linear, rotation.T @ angular])
        return WbcRequest({step.stance: True, swing: False}, com, self._upright_torso(state), {swing: swing_acc})
