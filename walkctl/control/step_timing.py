"""Step timing adaptation (not in the paper): the current step's duration, chosen every tick
from the divergent component of motion (DCM), after Khadiv et al. 2020, "Walking control based
on step timing adaptation" (IEEE T-RO 36(3)).

With the LIPM about the stance foot u0 (omega = sqrt(g / z0)), the DCM xi = c + cdot / omega
runs away from u0 as xi(t) = u0 + (xi_now - u0) e^{omega (t - t_now)}. At the end T of this
step it has reached u0 + (xi_now - u0) e^{-omega t_now} tau, with tau = e^{omega T}; the next
footstep u_T is placed at an offset b = xi(T) - u_T. One small QP, in the heading frame,
variables x = [u_x, u_y, tau, b_x, b_y]:

    min  w_step ||u - u_nom||^2 + w_timing (tau - tau_nom)^2 + w_offset ||b - b_nom||^2
    s.t. u + b - (xi_now - u0) e^{-omega t_now} tau = u0             (the DCM at touchdown)
         u - u0 within the MPC's reach (forward, backward; the lateral gap in [min, max] width)
         tau in [e^{omega T_lo}, e^{omega T_hi}],  T_lo = max(min_fraction T_nom, t_now + min_remaining),
                                                    T_hi = max_fraction T_nom

with the nominal gait of the command: u_nom = u0 + [v_x T, v_y T + s d] (s = +1 when the next
foot lands to the left), tau_nom = e^{omega T_nom}, and the periodic gait's offsets
b_nom = [v_x T / (e^{omega T} - 1), v_y T / (e^{omega T} - 1) - s d / (1 + e^{omega T})].
Only the duration T = ln(tau) / omega is used: the footstep MPC plans the footsteps for it.
A push that moves the DCM makes the nominal step unable to hold the offset, and the QP trades
a shorter (or longer) step against a step farther from the nominal one.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from walkctl.constants import GRAVITY
from walkctl.control.params import FootstepLimits, QPSettings, StepTimingParams
from walkctl.control.qp import SOLVED, DAQPProblem
from walkctl.robot.rotations import rotate_xy


class StepTimer:
    """The step-duration QP of the module docstring, set up once (DAQP, dense, 5 variables)."""

    def __init__(
        self, params: StepTimingParams, limits: FootstepLimits, com_height: float, foot_separation: float
    ) -> None:
        self.params, self.limits, self.d = params, limits, foot_separation
        self.omega = math.sqrt(GRAVITY / com_height)
        w = params
        self._H = 2.0 * np.diag([w.step_weight, w.step_weight, w.timing_weight, w.offset_weight, w.offset_weight])
        # rows: the DCM at touchdown (x, y), then the bounds of u_x, u_y, tau
        A = np.zeros((5, 5))
        A[0, [0, 3]] = 1.0
        A[1, [1, 4]] = 1.0
        A[0, 2] = A[1, 2] = 1.0  # placeholders: the tau column changes every tick
        A[2, 0] = A[3, 1] = A[4, 2] = 1.0
        self._A = A
        pattern = sp.csc_matrix(A)  # every entry stays stored: the placeholders are nonzero here
        self._a_rows, self._a_cols = pattern.indices, np.repeat(np.arange(5), np.diff(pattern.indptr))
        self._problem: DAQPProblem | None = None
        self._settings = QPSettings()  # DAQP reads only warm_start: each solve starts from the last working set

    def duration(
        self,
        dcm: np.ndarray,
        stance: np.ndarray,
        heading: float,
        elapsed: float,
        nominal: float,
        next_is_left: bool,
        v_ref_heading: np.ndarray,
    ) -> float | None:
        """The step's duration [s] for the DCM ``dcm`` (x, y; world) and the stance sole centre
        ``stance`` (x, y; world), ``elapsed`` [s] into a step of nominal duration ``nominal``
        [s], the command ``v_ref_heading`` in the heading frame (yaw ``heading``). None when no
        duration is admissible any more (the step ends too soon to change) or the QP fails."""
        p, lim = self.params, self.limits
        lo = max(p.min_fraction * nominal, elapsed + p.min_remaining)
        hi = p.max_fraction * nominal
        if lo > hi:
            return None
        omega = self.omega
        rel = rotate_xy(-heading, np.asarray(dcm, float)[:2] - np.asarray(stance, float)[:2])  # xi_now - u0
        growth = rel * math.exp(-omega * elapsed)
        side = 1.0 if next_is_left else -1.0
        v = np.asarray(v_ref_heading, float)[:2]
        e_nom = math.exp(omega * nominal)
        step = np.array([v[0] * nominal, v[1] * nominal + side * self.d])  # u_nom - u0
        offset = np.array(
            [v[0] * nominal / (e_nom - 1.0), v[1] * nominal / (e_nom - 1.0) - side * self.d / (1.0 + e_nom)]
        )
        # in the frame of u0 (heading axes): u' = u - u0, so the DCM rows read u' + b - growth tau = 0
        q = -2.0 * np.array(
            [
                p.step_weight * step[0],
                p.step_weight * step[1],
                p.timing_weight * e_nom,
                p.offset_weight * offset[0],
                p.offset_weight * offset[1],
            ]
        )
        lower = np.array([0.0, 0.0, -lim.backward, 0.0, math.exp(omega * lo)])
        upper = np.array([0.0, 0.0, lim.forward, 0.0, math.exp(omega * hi)])
        if next_is_left:
            lower[3], upper[3] = lim.min_width, lim.max_width
        else:
            lower[3], upper[3] = -lim.max_width, -lim.min_width
        A = self._A
        A[0, 2], A[1, 2] = -growth[0], -growth[1]
        if self._problem is None:
            self._problem = DAQPProblem(self._H, q, sp.csc_matrix(A), lower, upper, self._settings)
        else:
            self._problem.update(q=q, l=lower, u=upper, Ax=A[self._a_rows, self._a_cols])
        status, _, _, x = self._problem.solve()
        if status not in SOLVED or x is None:
            return None
        return math.log(max(float(x[2]), 1.0)) / omega
