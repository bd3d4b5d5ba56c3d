"""The controller's parameters: plain frozen dataclasses, one per concern.

The defaults are the values every result in docs/results.md was measured with. Each field is
declared with :func:`~walkctl.control.fields.param` (unit, range, meaning), from which
``walkctl.config`` builds the experiment file's ``controller.gains`` and ``controller.mpc``
groups; ``ControllerConfig.to_params`` turns a validated experiment into a
:class:`ControllerParams`, the one object the controllers are built from. Nothing here imports
the schema, a simulator or a solver.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Literal

from walkctl.control.fields import param


@dataclass(frozen=True)
class PDGains:
    """A PD regulator's gains: stiffness ``kp`` and damping ratio; ``kd = 2 zeta sqrt(kp)``."""

    kp: float = param(dataclasses.MISSING, "1/s^2", "stiffness", gt=0.0, le=1e5)
    damping_ratio: float = param(1.0, "", "damping ratio zeta (1: critical)", ge=0.0, le=10.0)
    kd: float = dataclasses.field(init=False, repr=False)  # [1/s], derived

    def __post_init__(self) -> None:
        # math.sqrt and np.sqrt are both the correctly rounded square root
        object.__setattr__(self, "kd", 2.0 * self.damping_ratio * math.sqrt(self.kp))

    @classmethod
    def critical(cls, kp: float, damping_ratio: float = 1.0) -> PDGains:
        return cls(kp, damping_ratio)


def _pd(kp: float) -> PDGains:
    return PDGains(kp)


@dataclass(frozen=True)
class StandGains:
    """``mode: stand``: the double-support balance regulators."""

    com: PDGains = param(_pd(100.0), "", "CoM position PD (stiff: the CoM stays between the feet)")
    torso: PDGains = param(_pd(40.0), "", "torso (floating base) orientation PD")


@dataclass(frozen=True)
class WalkGains:
    """``mode: walk``: task gains, the swing, the ground tracking and the early touchdown."""

    com_height: PDGains = param(_pd(60.0), "", "CoM height PD in single support")
    com_double_support: PDGains = param(_pd(60.0), "", "CoM position PD while standing and shifting the weight")
    torso: PDGains = param(_pd(20.0), "", "torso orientation PD (upright, along the heading)")
    swing_position: PDGains = param(_pd(900.0), "", "swing-foot position PD at touchdown")
    swing_position_liftoff_kp: float = param(
        400.0, "1/s^2", "swing-foot position stiffness at lift-off (minimum-jerk blend to the touchdown kp)", gt=0.0
    )
    swing_orientation: PDGains = param(_pd(400.0), "", "swing-foot orientation PD")
    swing_height: float = param(0.07, "m", "apex clearance of the swing arc", ge=0.0, le=0.3)
    v_ref_rate: float = param(0.25, "m/s^2", "ramp of the commanded velocity from rest", gt=0.0, le=10.0)
    yaw_rate_rate: float = param(
        0.5, "rad/s^2", "ramp of the commanded yaw rate (and of v_ref between commands)", gt=0.0, le=10.0
    )
    freeze_before_touchdown: float = param(
        0.1, "s", "P[1] stops moving this long before touchdown (P[2..N] still re-planned)", ge=0.0, le=1.0
    )
    landing_depth: float = param(0.005, "m", "the arc ends this far below the landing plane", ge=0.0, le=0.05)
    early_contact: float = param(
        0.002, "m", "a sole held this far above its arc late in the swing has landed (0: off)", ge=0.0, le=0.05
    )
    early_contact_speed: float = param(0.03, "m/s", "... and has stopped descending faster than this", ge=0.0, le=1.0)
    early_contact_after: float = param(
        0.6, "", "fraction of the swing after which an early touchdown is looked for", ge=0.0, le=1.0
    )
    follow_ground: bool = param(True, "", "land on the sensed ground plane (slopes); false: level at the stance sole")
    ground_sample_time: float = param(
        0.05, "s", "after touchdown, the stance sole gives the ground's tilt from then on", ge=0.0, le=1.0
    )
    ground_still_rate: float = param(0.3, "rad/s", "... while it turns slower than this", gt=0.0, le=10.0)
    ground_tau: float = param(0.02, "s", "low-pass of the ground-tilt estimate", gt=0.0, le=1.0)
    max_ground_tilt: float = param(0.15, "rad", "a larger stance-sole tilt is taken as this much", ge=0.0, le=0.5)
    stand_contact_damping: float = param(
        40.0,
        "1/s",
        "stance-foot velocity damping in the QP, standing and shifting (0: xdd = 0)",
        ge=0.0,
        le=1000.0,
    )
    own_footprint: bool = param(
        True, "", "the swing foot lands on the plane of its own last footprint; false: the stance sole's plane"
    )


@dataclass(frozen=True)
class GaitTiming:
    """The state machine's start: stand still, shift the weight, then step (``control.gait``)."""

    settle: float = param(0.5, "s", "double support before the weight shift", ge=0.0, le=60.0)
    shift: float = param(1.0, "s", "weight shift onto the first stance foot", gt=0.0, le=10.0)
    first_stance: Literal["left", "right"] = param("left", "", "the first stance foot")
    references: Literal["first", "settle_mean"] = param(
        "settle_mean", "", "standing references (rest point, ground height, heading): mean over settle, or first tick's"
    )


@dataclass(frozen=True)
class SpeedGains:
    """The average-velocity regulator above the MPC (Sec. III-B), updated once per step."""

    kp: float = param(0.3, "", "proportional gain on the step's average-velocity error", ge=0.0, le=10.0)
    kd: float = param(0.05, "s", "derivative gain", ge=0.0, le=10.0)
    ki: float = param(0.5, "1/s", "integral gain (removes the bias a PD leaves)", ge=0.0, le=10.0)
    position_gain: float = param(0.3, "1/s", "P gain on x(t) = x0 + v_ref t (position_feedback only)", ge=0.0, le=10.0)
    limit: float = param(0.3, "m/s", "largest offset from v_ref", ge=0.0, le=2.0)


@dataclass(frozen=True)
class GainParams:
    """``controller.gains``."""

    stand: StandGains = param(StandGains(), "", "stand controller")
    walk: WalkGains = param(WalkGains(), "", "walking controller")
    gait: GaitTiming = param(GaitTiming(), "", "state-machine timings")
    speed: SpeedGains = param(SpeedGains(), "", "average-velocity regulator")


QPSolver = Literal["osqp", "daqp"]  # the QP solvers of ``walkctl.control.qp``


@dataclass(frozen=True)
class QPSettings:
    """OSQP settings of one QP; ``null`` (None) leaves OSQP's own default."""

    eps_abs: float = param(1e-5, "", "absolute tolerance on the primal and dual residuals", gt=0.0, le=1.0)
    eps_rel: float = param(1e-5, "", "relative tolerance on the primal and dual residuals", ge=0.0, le=1.0)
    # the whole-body QP's: a few ticks (the link-length error: 0.05 %) need 2000-5000 from cold
    max_iter: int = param(10000, "", "ADMM iterations before giving up (status max_iter_reached)", ge=1, le=10**6)
    polish: bool = param(False, "", "refine the solution with an active-set step after ADMM")
    rho: float | None = param(0.1, "", "initial ADMM step size (null: OSQP's default)", gt=0.0)
    adaptive_rho_interval: int | None = param(
        25, "", "iterations between step-size updates (null: OSQP's default)", ge=0, le=10**6
    )
    warm_start: bool = param(True, "", "start each solve from the previous solution")
    adaptive_rho_tolerance: float | None = param(
        None, "", "step size updated only when its new value is this many times off (null: OSQP's default, 5)", ge=1.0
    )

    def osqp_kwargs(self) -> dict[str, float | int | bool]:
        """The settings as ``osqp.OSQP.setup`` keywords (``None`` fields left out)."""
        names = {"polish": "polishing", "warm_start": "warm_starting"}
        values = {names.get(f.name, f.name): getattr(self, f.name) for f in dataclasses.fields(self)}
        return {k: v for k, v in values.items() if v is not None}


@dataclass(frozen=True)
class FootstepLimits:
    """Reach of one step relative to the previous footstep (sole centres)."""

    forward: float = param(0.45, "m", "largest step forward", ge=0.0, le=2.0)
    backward: float = param(0.30, "m", "largest step backward", ge=0.0, le=2.0)
    min_width: float = param(0.15, "m", "smallest lateral gap between the feet (never crossing)", ge=0.0, le=1.0)
    max_width: float = param(0.50, "m", "largest lateral gap between the feet", gt=0.0, le=2.0)
    max_turn: float = param(0.3, "rad", "turning: largest yaw change from one footstep to the next", gt=0.0, le=1.0)


@dataclass(frozen=True)
class FootstepWeights:
    """The footstep MPC's cost weights (module docstring of ``control.footsteps``)."""

    velocity: float = param(1.0, "", "each step's average CoM velocity to v_ref", ge=0.0)
    placement: float = param(0.1, "1/s^2", "footsteps to P_des (Eq. 11)", ge=0.0)
    end_velocity: float = param(0.0, "", "CoM velocity at the horizon's end to v_ref", ge=0.0)
    # the CoM velocity at each planned touchdown, to the periodic gait's: damps the limping gaits
    # the average-velocity cost leaves (docs/controller.md, Limping); (0, 0) is the paper's cost
    boundary_velocity: tuple[float, float] = param(
        (0.3, 0.3), "", "touchdown CoM velocity to the periodic gait's, per world axis (x, y); 0: the paper"
    )


@dataclass(frozen=True)
class StepTimingParams:
    """``controller.mpc.step_timing``: the current step's duration chosen every tick from the
    DCM (``control.step_timing``, after Khadiv et al. 2020; not in the paper). Off: the paper's
    fixed period T."""

    enabled: bool = param(False, "", "adapt the current step's duration; false: the paper's fixed period T")
    min_fraction: float = param(0.6, "", "shortest step, as a fraction of its nominal duration", gt=0.0, le=1.0)
    max_fraction: float = param(
        1.4,
        "",
        "longest step, as a fraction of its nominal duration (1: steps only shorten, a faster swing)",
        ge=1.0,
        le=3.0,
    )
    step_weight: float = param(1.0, "1/m^2", "next footstep to the nominal one", ge=0.0)
    timing_weight: float = param(5.0, "", "tau = exp(omega T) to its nominal value", gt=0.0)
    offset_weight: float = param(1000.0, "1/m^2", "DCM offset at touchdown to the periodic gait's", ge=0.0)
    min_remaining: float = param(
        0.12, "s", "a step is never made to end sooner than this from now (the swing must land)", ge=0.0, le=1.0
    )
    # an early touchdown (``controller.gains.walk.early_contact``) with the stance sole rolled
    # onto an edge ends the step at once: the landed foot becomes the stance foot and the old
    # one lifts off, instead of being held as a second, flat, contact (docs/controller.md)
    end_at_touchdown_tilt: float = param(
        0.05,
        "rad",
        "an early touchdown ends the step if the stance sole is tilted more than this from its footprint (0: always)",
        ge=0.0,
        le=math.pi,
    )


@dataclass(frozen=True)
class MpcParams:
    """``controller.mpc``."""

    weights: FootstepWeights = param(FootstepWeights(), "", "cost weights")
    limits: FootstepLimits = param(FootstepLimits(), "", "kinematic reach")
    step_timing: StepTimingParams = param(StepTimingParams(), "", "step timing adaptation (off: the paper)")
    solver: QPSolver = param("osqp", "", "the footstep QP's solver: osqp (ADMM) or daqp (dual active set)")
    # the same optimum as the QP's when no reach row binds (docs/controller.md), for a fraction
    # of a solve; the solver answers the ticks where one does. Off by default: not shown "no
    # worse" on the suite (docs/results.md)
    closed_form: bool = param(
        False, "", "the footsteps in closed form (the QP without its reach rows) on ticks where no reach row binds"
    )
    # rho and its adaptation left at OSQP's defaults; polished, so the footsteps are the exact
    # optimum (benchmarks/bench_qp.py: within 1e-13 m of an exact reference) and not ADMM's
    # 1e-5 approximation, which at 0.6 m/s let the robot fall (docs/results.md)
    qp: QPSettings = param(
        QPSettings(max_iter=400, rho=None, adaptive_rho_interval=None, polish=True),
        "",
        "the footstep QP's OSQP settings",
    )


@dataclass(frozen=True)
class WbcWeights:
    """The whole-body QP's task weights: the CoM and the swing foot dominate, the torso follows,
    and regularisation only picks among equivalent answers."""

    com: float = param(100.0, "1/(m/s^2)^2", "CoM acceleration task", ge=0.0)
    base_orientation: float = param(10.0, "1/(rad/s^2)^2", "torso (floating-base) angular acceleration task", ge=0.0)
    swing_foot: float = param(100.0, "1/(m/s^2)^2", "swing foot's 6D sole acceleration task", ge=0.0)
    force_distribution: float = param(
        1e-5, "1/N^2", "stance wrench, scaled per foot by its share of the CoM distance", ge=0.0
    )
    wrench_regularization: float = param(1e-7, "1/N^2", "every foot's wrench", ge=0.0)
    # 1e-5: enough for OSQP to converge along the internal directions (under position noise the
    # QP ran out of iterations on 2 % of the ticks without it), not so stiff that it moves the
    # feet's split where a contact row binds (1e-4 fell with the link-length error; docs/wbc.md)
    internal_wrench: float = param(
        1e-5, "1/N^2", "double support: feet's wrenches off the distribution's split of their net wrench", ge=0.0
    )
    acceleration_regularization: float = param(1e-3, "1/(m/s^2)^2", "base and leg accelerations", ge=0.0)
    relaxed_contact: float = param(
        1e4, "1/(m/s^2)^2", "soft QP: stance feet's no-acceleration as a task (residual: the contact slack)", ge=0.0
    )
    # below the tasks' weights: in a soft tick the joint range (a margin inside the URDF's
    # stops, read through noisy sensors) gives way before the CoM, the torso or the swing foot
    joint_range_slack: float = param(10.0, "1/(rad/s^2)^2", "soft QP: slack on the leg joints' range rows", gt=0.0)


@dataclass(frozen=True)
class ComAccelerationLimits:
    """The paper's acceleration regulator: the CoM accelerations a contact can deliver."""

    horizontal_friction_fraction: float = param(
        0.9, "", "horizontal CoM acceleration <= this x (mu / sqrt 2) g", gt=0.0, le=1.0
    )
    downward_gravity_fraction: float = param(0.9, "", "vertical CoM acceleration >= -this x g", ge=0.0, le=1.0)
    upward_gravity_fraction: float = param(1.0, "", "vertical CoM acceleration <= this x g", ge=0.0, le=5.0)


@dataclass(frozen=True)
class WbcParams:
    """``controller.wbc``: every parameter of the whole-body QP (``control.wbc``)."""

    weights: WbcWeights = param(WbcWeights(), "", "task weights")
    com_acceleration_limits: ComAccelerationLimits = param(ComAccelerationLimits(), "", "acceleration regulator")
    solver: QPSolver = param("osqp", "", "solver of the exact and the soft QP: osqp (ADMM) or daqp (dual active set)")
    qp: QPSettings = param(QPSettings(), "", "OSQP settings of the exact and the soft QP")
    wrench_unit: float = param(
        1.0,
        "N, N m",
        "the QP's contact-wrench variables in units of this many N and N m (1000: kN, kN m); the same optimum, "
        "conditioned for ADMM: 1000 brings OSQP within 1 N m of the exact torques (docs/wbc.md, Solvers)",
        gt=0.0,
        le=1e6,
    )
    backup_solver: Literal["daqp", "osqp", "none"] = param(
        "daqp",
        "",
        "when the solver neither solves a QP nor certifies it infeasible (iterations run out), this one "
        "solves the same QP cold (unused when it is the solver itself); none: no second opinion",
    )
    joint_range_margin: float = param(0.05, "rad", "leg joints kept this far inside the URDF range", ge=0.0, le=0.5)
    min_knee_flexion: float = param(
        0.2, "rad", "knee lower bound, away from the stretched-leg singularity", ge=0.0, le=1.5
    )
    limit_horizon: float = param(
        0.05, "s", "look-ahead of the joint-range rows: q + v h + qdd h^2 / 2 in range", gt=0.0, le=1.0
    )
    limit_acceleration: float = param(400.0, "rad/s^2", "joint-range rows' bounds clipped to +- this", gt=0.0)
    max_normal_force_factor: float = param(
        4.0, "", "each foot's normal force <= this x the robot's weight m g", gt=0.0, le=100.0
    )
    cop_margin: float = param(
        0.0, "m", "each stance foot's CoP kept this far inside the sole's edges (0: the sole itself)", ge=0.0, le=0.05
    )
    force_distribution_min_distance: float = param(
        1e-9, "m", "CoM-to-feet distances summing below this: half the weight each", gt=0.0, le=1.0
    )
    free_range_resolve: bool = param(
        False, "", "when the exact QP fails, re-solve it with the joint-range rows dropped before the soft QP"
    )
    fallback_decay: float = param(0.95, "", "last good torques x this per consecutive failed tick", ge=0.0, le=1.0)


@dataclass(frozen=True)
class FilterConfig:
    """``controller.state_filter``: the complementary filter's time constants (0 and 0: off),
    whether its rates are predicted with the commanded accelerations, and the latency the
    estimate is predicted over (0: no prediction)."""

    position_tau: float = param(0.05, "s", "averaging of joint angles and IMU attitude", ge=0.0, le=1.0)
    velocity_tau: float = param(0.002, "s", "low-pass of joint velocities and IMU rates", ge=0.0, le=0.1)
    latency: float = param(
        0.0, "s", "known sensing delay: the estimate is predicted over it with the commanded qdd", ge=0.0, le=0.1
    )
    rate_prediction: bool = param(
        False, "", "predict the rates with the commanded qdd before the velocity_tau correction"
    )


@dataclass(frozen=True)
class Command:
    """One entry of ``controller.commands``: from time ``at`` [s] on, the walk tracks these;
    a field left None keeps the value it had."""

    at: float
    v_ref: tuple[float, float] | None = None  # [m/s] average velocity, heading frame
    yaw_rate: float | None = None  # [rad/s], + turns left


@dataclass(frozen=True)
class ControllerParams:
    """Everything a controller is built from (the experiment's ``controller`` section)."""

    mode: Literal["walk", "stand"] = "walk"
    v_ref: tuple[float, float] = (0.0, 0.0)  # [m/s] average velocity, heading frame (x forward, y left)
    yaw_rate: float = 0.0  # [rad/s] commanded heading rate, + turns left
    commands: tuple[Command, ...] = ()  # a schedule of (v_ref, yaw_rate) changes
    step_period: float = 0.5  # T [s]
    horizon: int = 5  # N footsteps
    foot_separation: float = 0.25  # d [m]
    com_height: float = 1.05  # z0 [m]
    position_feedback: bool = False
    state_filter: FilterConfig = FilterConfig()
    gains: GainParams = GainParams()
    mpc: MpcParams = MpcParams()
    wbc: WbcParams = WbcParams()
