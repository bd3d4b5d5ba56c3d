"""The robot's on-board joint servo on the upper body.

Upper-body joints are held still by the robot's own joint servo (the paper's Eq. 1 PID with
fixed q_des), which the simulator applies as a joint PD; the whole-body controller adds
gravity and coupling compensation on top. Leg joints have no servo: they are torque-controlled.
"""

from __future__ import annotations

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
