"""The linear inverted pendulum (Sec. III-A, Eq. 5-9), one horizontal axis at a time.

Eq. 5  xdd = (g / z0) (x - x_base)
Eq. 6  x(t) = A e^{-t/tau} + B e^{t/tau} + C,   tau = sqrt(z0 / g), C = x_base      (Eq. 7)
Eq. 8-9 over a step of duration t, for the state s = [x, xd]:
       s(t) = A(t) s(0) + B(t) x_base,
       A(t) = [[cosh, tau sinh], [sinh / tau, cosh]],  B(t) = [1 - cosh, -sinh / tau]
(the paper's Eq. 8 writes the same with h = e^{T/tau}: cosh = (h + 1/h)/2, sinh = (h - 1/h)/2).
"""

from __future__ import annotations

import math

import numpy as np

from walkctl.constants import GRAVITY


def time_constant(com_height: float) -> float:
    """tau = sqrt(z0 / g) [s]."""
    return math.sqrt(com_height / GRAVITY)


def transition(duration: float, com_height: float) -> tuple[np.ndarray, np.ndarray]:
    """(A(t), B(t)) of Eq. 9 for one axis: s(t) = A s(0) + B x_base."""
    tau = time_constant(com_height)
    ch, sh = math.cosh(duration / tau), math.sinh(duration / tau)
    A = np.array([[ch, tau * sh], [sh / tau, ch]])
    B = np.array([1.0 - ch, -sh / tau])
    return A, B


def acceleration(position: np.ndarray, base: np.ndarray, com_height: float) -> np.ndarray:
    """Eq. 5 (any number of horizontal axes)."""
    return GRAVITY / com_height * (np.asarray(position) - np.asarray(base))
