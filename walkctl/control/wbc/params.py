"""Every parameter of the whole-body QP, as plain frozen dataclasses with today's defaults.

``WholeBodyController(model, friction, params)`` reads nothing else: the weights of the tasks,
the margins and limits of the constraints, the acceleration regulator, the fallback and the
solver settings. The experiment file's ``controller.wbc`` group maps onto ``WbcParams`` at one
boundary, outside ``control/``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from walkctl.control.qp import QPSettings


@dataclass(frozen=True)
class WbcWeights:
    """Task weights: ordered so that the CoM and the swing foot dominate, the torso follows,
    and regularisation only picks among equivalent answers."""

    com: float = 100.0  # CoM acceleration task [1/(m/s^2)^2]
    base_orientation: float = 10.0  # torso (floating-base) angular acceleration task [1/(rad/s^2)^2]
    swing_foot: float = 100.0  # swing foot's 6D sole acceleration task [1/(m/s^2)^2, 1/(rad/s^2)^2]
    force_distribution: float = 1e-5  # stance wrench, scaled per foot by its share of the CoM distance [1/N^2]
    wrench_regularization: float = 1e-7  # every foot's wrench [1/N^2, 1/(N m)^2]
    acceleration_regularization: float = 1e-3  # base and leg accelerations [1/(m/s^2)^2, 1/(rad/s^2)^2]
    relaxed_contact: float = 1e4  # stance feet's no-acceleration as a task, in the relaxed re-solve [as swing_foot]


@dataclass(frozen=True)
class ComAccelerationLimits:
    """The paper's acceleration regulator: the CoM accelerations a contact can deliver."""

    horizontal_friction_fraction: float = 0.9  # horizontal norm <= this x (mu / sqrt 2) g [-]
    downward_gravity_fraction: float = 0.9  # vertical >= -this x g: short of free fall [-]
    upward_gravity_fraction: float = 1.0  # vertical <= this x g [-]


@dataclass(frozen=True)
class WbcParams:
    weights: WbcWeights = field(default_factory=WbcWeights)
    com_acceleration_limits: ComAccelerationLimits = field(default_factory=ComAccelerationLimits)
    qp: QPSettings = field(default_factory=QPSettings)  # OSQP settings of the exact and the relaxed QP
    joint_range_margin: float = 0.05  # leg joints kept this far inside the URDF range [rad]
    min_knee_flexion: float = 0.2  # knee lower bound, away from the stretched-leg singularity [rad]
    limit_horizon: float = 0.05  # look-ahead of the joint-range rows: q + v h + qdd h^2 / 2 in range [s]
    limit_acceleration: float = 400.0  # joint-range rows' bounds clipped to +- this [rad/s^2]
    max_normal_force_factor: float = 4.0  # each foot's normal force <= this x the robot's weight m g [-]
    force_distribution_min_distance: float = 1e-9  # CoM-to-feet distances summing below: half each [m]
    fallback_decay: float = 0.95  # last good torques x this per consecutive failed tick [-]
