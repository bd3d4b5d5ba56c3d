"""Swing-foot arcs (Sec. III-B): a sinusoidal arc in height and a smooth transition in the
plane from the previous footstep to the current target P[1], at rest at both ends.

    s = t / T in [0, 1]
    xy(s) = xy_0 + (P1 - xy_0) sigma(s / s_p), sigma = 10 u^3 - 15 u^4 + 6 u^5 (zero rate and
            acceleration at both ends: the paper's "soft transitions"); the planar motion is
            done at s_p = ``planar_share`` < 1 so the foot is above P1 before it sets down
    z(s)  = z_0 + (z_1 - z_0) sigma(s) + h sin^2(pi s)                    (zero rate at both ends)

Re-targeting is smooth: the target P1 enters only through (P1 - xy_0) sigma(s), so a moving
target moves the reference continuously, and not at all at s = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def minimum_jerk(s: float) -> float:
    """The minimum-jerk step sigma(s) on [0, 1]: 0 -> 1 with zero rate and acceleration at both
    ends (the arcs' transitions, and the controller's other smooth blends)."""
    return 10 * s**3 - 15 * s**4 + 6 * s**5


def _sigma(s: float) -> tuple[float, float, float]:
    """Minimum-jerk step and its first two derivatives in s."""
    return (minimum_jerk(s), 30 * s**2 - 60 * s**3 + 30 * s**4, 60 * s - 180 * s**2 + 120 * s**3)


@dataclass
class SwingArc:
    start_in_world: np.ndarray  # (3,) sole centre at lift-off [m]
    target_in_world: np.ndarray  # (3,) sole centre at touchdown [m] (moves as the MPC re-plans)
    duration: float  # [s]
    height: float  # apex clearance [m]
    planar_share: float = 0.8  # fraction of the swing over which the foot moves in the plane

    def reference(self, time: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(position, velocity, acceleration) of the sole centre at ``time`` since lift-off."""
        # Python floats on the three axes: the same IEEE operations, in the same order, as NumPy's
        # element-wise ones, without NumPy's per-call cost on 3-vectors (every control tick).
        T = self.duration
        s = min(max(time / T, 0.0), 1.0)
        Tp = T * self.planar_share
        sig, dsig, ddsig = _sigma(min(s / self.planar_share, 1.0))
        sx, sy, sz = self.start_in_world.tolist()
        tx, ty, tz = self.target_in_world.tolist()
        dx, dy, dz = tx - sx, ty - sy, tz - sz
        # height: its own transition over the whole swing, plus the bump
        zsig, zdsig, zddsig = _sigma(s)
        h = self.height
        bump = math.sin(math.pi * s)
        position = np.array([sx + dx * sig, sy + dy * sig, sz + dz * zsig + h * bump**2])
        velocity = np.array(
            [dx * dsig / Tp, dy * dsig / Tp, dz * zdsig / T + h * math.pi * math.sin(2 * math.pi * s) / T]
        )
        acceleration = np.array(
            [
                dx * ddsig / Tp**2,
                dy * ddsig / Tp**2,
                dz * zddsig / T**2 + h * 2 * math.pi**2 * math.cos(2 * math.pi * s) / T**2,
            ]
        )
        return position, velocity, acceleration

    def points(self, count: int = 24) -> np.ndarray:
        """The whole arc for display (count, 3): :meth:`reference`'s positions at ``count``
        evenly spaced times, by the same operations (so the same bits), without its velocity
        and acceleration."""
        T, share, h = self.duration, self.planar_share, self.height
        sx, sy, sz = self.start_in_world.tolist()
        tx, ty, tz = self.target_in_world.tolist()
        dx, dy, dz = tx - sx, ty - sy, tz - sz
        rows = []
        for time in np.linspace(0.0, T, count).tolist():
            s = min(max(time / T, 0.0), 1.0)
            sig, zsig = minimum_jerk(min(s / share, 1.0)), minimum_jerk(s)
            bump = math.sin(math.pi * s)
            rows.append((sx + dx * sig, sy + dy * sig, sz + dz * zsig + h * bump**2))
        return np.array(rows)
