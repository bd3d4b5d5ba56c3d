"""The robot's on-board joint servo on the upper body.

Upper-body joints are held still by the robot's own joint servo (the paper's Eq. 1 PID with
fixed q_des), which the simulator applies as a joint PD; the whole-body controller adds
gravity and coupling compensation on top. Leg joints have no servo: they are torque-controlled.
"""

from __future__ import annotations

import numpy as np

#: joint-name fragment -> (kp [N m/rad], kd [N m s/rad])
UPPER_BODY_SERVO_GAINS = {
    "back_": (3000.0, 60.0),
    "neck_": (20.0, 0.5),
    "_arm_sh": (400.0, 8.0),
    "_arm_el": (200.0, 4.0),
    "_arm_wr": (50.0, 1.0),
}


def upper_body_servo_gains(joint_names: list[str]) -> dict[str, tuple[float, float]]:
    """(kp, kd) for each upper-body joint in ``joint_names`` (legs: none)."""
    out = {}
    for name in joint_names:
        for key, gains in UPPER_BODY_SERVO_GAINS.items():
            if key in name:
                out[name] = gains
    return out


class JointDrive:
    """What reaches the joints each step, in either engine: the commanded torques, plus the
    on-board servo's PD on the upper body (holding the joint positions given to :meth:`hold`),
    plus the experiment's torque noise, clipped to the URDF effort limits. Preallocated
    buffers: it runs every tick."""

    def __init__(
        self,
        joint_names: list[str],
        effort_limit: np.ndarray,
        servo_gains: dict[str, tuple[float, float]] | None,
        torque_noise_nm: float,
        seed: int,
    ) -> None:
        servo = servo_gains or {}
        n = len(joint_names)
        self.effort_limit = effort_limit
        self._neg_effort_limit = -effort_limit
        self._mask = np.array([name in servo for name in joint_names])
        self._any_servo = bool(self._mask.any())
        self._kp = np.array([servo.get(name, (0.0, 0.0))[0] for name in joint_names])
        self._kd = np.array([servo.get(name, (0.0, 0.0))[1] for name in joint_names])
        self._target = np.zeros(n)
        self._buffers = (np.empty(n), np.empty(n))
        self._noise = torque_noise_nm
        self._rng = np.random.default_rng(np.random.SeedSequence([seed, 0x70]))

    @property
    def needs_joint_state(self) -> bool:
        """Whether :meth:`torques` reads the joint state (only the servo does)."""
        return self._any_servo

    def hold(self, joint_positions: np.ndarray) -> None:
        """The positions the servo holds (the robot's start posture)."""
        self._target = np.asarray(joint_positions, float).copy()

    def torques(self, commanded: np.ndarray, q: np.ndarray | None, v: np.ndarray | None) -> np.ndarray:
        """The torques applied this step [N m], from the commanded ones and the joint state now
        (``q``, ``v``: read only when :attr:`needs_joint_state`)."""
        tau = np.array(commanded, float)
        if self._any_servo:
            # tau += mask (kp (q* - q) - kd v), in preallocated buffers
            servo, damping = self._buffers
            np.subtract(self._target, q, out=servo)
            servo *= self._kp
            np.multiply(self._kd, v, out=damping)
            servo -= damping
            servo *= self._mask
            tau += servo
        if self._noise > 0:
            tau += self._rng.normal(0.0, self._noise, tau.shape)
        np.maximum(tau, self._neg_effort_limit, out=tau)  # = np.clip
        np.minimum(tau, self.effort_limit, out=tau)
        return tau
