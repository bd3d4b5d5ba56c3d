"""The footstep MPC (Sec. III-B, Eq. 10-11), solved with OSQP (or DAQP) every control tick.

Decision variables: the next N footsteps P[1..N] (sole centres, x and y). With the CoM state
q[0] now, the stance foot P[0] for the remaining time t_r of this step, and T per step after:
    q[1] = A0 q[0] + B0 P[0],   q[i+1] = A q[i] + B P[i]   (Eq. 10)
Cost:   w_v sum_i || (c[i+1] - c[i]) / T - v_ref ||^2     (average CoM velocity of each step)
      + w_p sum_i || P[i] - P_des[i] ||^2                   (Eq. 11)
      + w_e || cdot[N+1] - v_ref ||^2                       (end-of-horizon velocity, small)
      + w_b sum_i || cdot[i+1] - cdot_b[i] ||^2             (touchdown velocity of the periodic
                                                             gait, per axis; ours: damps limps)
    P_des[i] = P[0] + i T v_ref + (i mod 2) [0, d k],  k = +1 in right support, -1 in left.
Constraints a real robot needs: each step within kinematic reach of the previous foot, and
the feet never crossing (the lateral gap keeps its sign and stays >= min_width).

The predicted states depend on P[1..N] through A and B only, so the Hessian is constant: per
tick only the linear term and the bounds change (update of q, l, u, warm-started).

Without the reach rows the QP's optimum is linear in the tick's data (``_ClosedForm``, solved
once); ``plan`` takes it whenever it keeps within the reach rows' bounds, where it is the QP's
optimum too, and runs the solver only on the ticks where a reach row binds
(``closed_form``; docs/controller.md).

Note on Eq. 11: the paper writes 2iT v_ref; with one footstep per single-support period T the
i-th step lies i T v_ref ahead, which is what is used here (see docs/controller.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from walkctl.control.lipm import time_constant, transition
from walkctl.control.params import FootstepLimits, FootstepWeights, MpcParams, QPSettings, QPSolver
from walkctl.control.qp import SOLVED, DAQPProblem, OSQPProblem, QPStatus, _Pattern, make_problem
from walkctl.control.types import PlanSource
from walkctl.robot.rotations import rotate_xy


@dataclass
class FootstepPlan:
    footsteps: np.ndarray  # (N, 2) P[1..N] in the world [m]
    predicted_com: np.ndarray  # (N + 1, 2) c[1..N+1]
    solved: bool
    # where the plan came from (``PlanSource``); "held": the solver gave no usable answer (a
    # spurious verdict of infeasibility, say), so the last plan, shifted at a touchdown
    source: PlanSource = "solved"


class FootstepMPC:
    """Sparse formulation (footsteps and predicted states are all variables, linked by Eq. 10
    as equalities): the LIPM's exponential growth makes the condensed Hessian ill-conditioned
    (entries ~ e^{2NT/tau}), which first-order solvers such as OSQP handle poorly.

    Per axis: z = [p_1..p_N, c_1..c_{N+1}, cdot_1..cdot_{N+1}]; the two axes are stacked.
    """

    def __init__(
        self,
        horizon: int,
        step_period: float,
        com_height: float,
        foot_separation: float,
        limits: FootstepLimits = FootstepLimits(),
        weights: FootstepWeights = FootstepWeights(),
        settings: QPSettings = MpcParams().qp,
        solver: QPSolver = MpcParams().solver,
        closed_form: bool = MpcParams().closed_form,
    ) -> None:
        self.N, self.T, self.z0, self.d = horizon, step_period, com_height, foot_separation
        self.limits, self.weights, self.settings, self.solver = limits, weights, settings, solver
        self.closed_form = closed_form
        N = horizon
        A, B = transition(step_period, com_height)
        n = N + 2 * (N + 1)  # per axis
        self._n_axis = n
        self._p = np.arange(N)  # indices of p_i in one axis block
        self._c = N + np.arange(N + 1)  # c_1..c_{N+1}
        self._cd = 2 * N + 1 + np.arange(N + 1)
        self._cd_next = slice(2 * N + 2, 3 * N + 2)  # cd_2..cd_{N+1}: self._cd[1:] as a slice (a view)
        # cost (one axis): w_v sum ((c_{i+1} - c_i)/T - v)^2 + w_p sum (p_i - pdes_i)^2 + w_e (cd_{N+1} - v)^2
        V = np.zeros((N, n))
        for i in range(N):
            V[i, self._c[i + 1]], V[i, self._c[i]] = 1.0 / step_period, -1.0 / step_period
        self._V = V
        Pp = np.zeros((N, n))
        Pp[np.arange(N), self._p] = 1.0
        E = np.zeros((1, n))
        E[0, self._cd[N]] = 1.0
        w = weights
        # the CoM velocity at the end of the steps on P[1..N] (cd_2..cd_{N+1}; cd_1 ends this step)
        Bd = np.zeros((N, n))
        Bd[np.arange(N), self._cd[1:]] = 1.0
        H_common = 2 * (w.velocity * V.T @ V + w.placement * Pp.T @ Pp + w.end_velocity * E.T @ E)
        H_axes = [H_common + 2 * w_b * Bd.T @ Bd + 1e-9 * np.eye(n) for w_b in w.boundary_velocity]
        # constraints (one axis): s_1 = given (2 rows); s_{i+1} - A s_i - B p_i = 0 (2N rows);
        # reach p_i - p_{i-1} in [lo, hi] (N rows; p_0 is the stance foot, moved into the bounds)
        rows = 2 + 2 * N + N
        C = np.zeros((rows, n))
        C[0, self._c[0]] = 1.0
        C[1, self._cd[0]] = 1.0
        for i in range(N):
            r = 2 + 2 * i
            C[r : r + 2, [self._c[i + 1], self._cd[i + 1]]] = np.eye(2)
            C[r : r + 2, [self._c[i], self._cd[i]]] -= A
            C[r : r + 2, self._p[i]] -= B
        for i in range(N):
            C[2 + 2 * N + i, self._p[i]] = 1.0
            if i > 0:
                C[2 + 2 * N + i, self._p[i - 1]] = -1.0
        self._rows_axis = rows
        self._H = sp.block_diag(H_axes, format="csc")
        self._C = sp.block_diag([C, C], format="csc")
        self._solver: OSQPProblem | DAQPProblem | None = None
        self._last: np.ndarray | None = None
        self._last_side: bool | None = None
        # per-tick buffers and constants
        self._i = np.arange(1, N + 1)
        self._odd = (self._i % 2).astype(float)
        self._alternate = np.where(self._i % 2 == 1, 1.0, -1.0)
        self._q_velocity = -2 * weights.velocity * V.sum(axis=0)  # times v_ref of the axis
        self._q_velocity[self._cd[N]] += -2 * weights.end_velocity
        # The periodic LIPM gait (steps vT + (i mod 2) d k, CoM symmetric about each foot) ends
        # each step with the velocity v T (1 + ch) / (2 tau sh) along v, plus laterally
        # k (-1)^i (d / 2) (ch - 1) / (tau sh). The average-velocity cost alone leaves a family of
        # limping gaits (step lengths alternating about vT, each step's average velocity exact)
        # nearly undamped: in the LIPM alone a limp decays by only ~10 % a step.
        tau = time_constant(com_height)
        ch, sh = float(np.cosh(step_period / tau)), float(np.sinh(step_period / tau))
        self._boundary_gain = -2 * np.asarray(weights.boundary_velocity, float)[:, None]  # (2, 1)
        self._boundary_on = bool(np.any(self._boundary_gain))
        self._boundary_per_velocity = step_period * (1 + ch) / (2 * tau * sh)
        self._boundary_lateral = {
            k: k * np.where(self._i % 2 == 0, 1.0, -1.0) * (foot_separation / 2) * (ch - 1) / (tau * sh)
            for k in (-1.0, 1.0)
        }
        self._q = np.zeros(2 * n)
        self._lower = np.zeros(2 * rows)
        self._upper = np.zeros(2 * rows)
        self._lower[2 + 2 * N : rows], self._upper[2 + 2 * N : rows] = -limits.backward, limits.forward
        # Per-tick constants, computed once with the operations ``plan`` used to repeat (so the
        # numbers are bitwise the same). ``k`` is -1 in left support and +1 in right support.
        self._step_times = self._i * step_period  # i T
        self._placement_gain = -2 * weights.placement
        self._lateral_offset = {k: self._odd * foot_separation * k for k in (-1.0, 1.0)}  # (i mod 2) d k
        self._lateral_bounds = {}  # k -> (y lower, y upper) of the reach rows
        for k in (-1.0, 1.0):
            side = k * self._alternate  # +1: step i lands left of the previous foot
            self._lateral_bounds[k] = (
                np.where(side > 0, limits.min_width, -limits.max_width),
                np.where(side > 0, limits.max_width, -limits.min_width),
            )
        # z indices of the plan's (N, 2) footsteps and (N + 1, 2) CoM positions: one gather each
        self._steps_index = np.stack([self._p, n + self._p], axis=1)
        self._com_index = np.stack([self._c, n + self._c], axis=1)
        self._closed = _ClosedForm(self._H, self._C, rows, 2 + 2 * N, self._steps_index)
        self._from_closed_form = False  # the last plan came from the closed form, not the solver
        self.closed_form_plans = 0  # plans the closed form answered (the rest: the QP solver)

    def _shifted(self, z: np.ndarray) -> np.ndarray:
        """The previous solution one step later: P[i] <- P[i+1], c[i] <- c[i+1] (the last ones
        repeated), a warm start for the first solve after a touchdown."""
        out = z.copy()
        n = self._n_axis
        for axis in range(2):
            base = axis * n
            for idx in (self._p, self._c, self._cd):
                block = z[base + idx]
                out[base + idx] = np.concatenate([block[1:], block[-1:]])
        return out

    def plan(
        self,
        com_position: np.ndarray,
        com_velocity: np.ndarray,
        stance: np.ndarray,
        remaining: float,
        stance_is_left: bool,
        v_ref: np.ndarray,
        fixed_next: np.ndarray | None = None,
    ) -> FootstepPlan:
        """Footsteps P[1..N] for the CoM state now (x, y and their rates, world), the stance
        sole centre P[0] and the time left in this step [s]. ``fixed_next`` pins P[1] (the swing
        foot is about to land there) while P[2..N] are still re-planned."""
        N, n, m = self.N, self._n_axis, self._rows_axis
        A0, B0 = transition(max(remaining, 0.0), self.z0)
        # Eq. 10, first row, both axes at once: columns are x and y
        # (np.outer(a, b) is a[:, None] * b[None, :]; written out, without its Python wrapper)
        stance_xy = np.asarray(stance)[:2]
        s1 = A0 @ np.array([com_position[:2], com_velocity[:2]]) + B0[:, None] * stance_xy
        k = -1.0 if stance_is_left else 1.0  # the next foot lands to the right of a left stance
        # Eq. 11 (see the module note on 2iT): P_des[i] = P[0] + i T v_ref + (i mod 2) [0, d k]
        p_des = stance_xy + self._step_times[:, None] * np.asarray(v_ref)[:2]
        p_des[:, 1] += self._lateral_offset[k]
        q, lower, upper = self._q, self._lower, self._upper
        # both axis blocks at once, as rows of (2, n) and (2, m) views
        q_axes = q.reshape(2, n)
        np.multiply(self._q_velocity, np.asarray(v_ref)[:2, None], out=q_axes)
        q_axes[:, :N] += self._placement_gain * p_des.T  # the p_i are the first N of each block
        if self._boundary_on:
            boundary = np.empty((2, N))
            boundary[:] = self._boundary_per_velocity * np.asarray(v_ref)[:2, None]
            boundary[1] += self._boundary_lateral[k]
            q_axes[:, self._cd_next] += self._boundary_gain * boundary
        lower.reshape(2, m)[:, :2] = s1.T
        upper.reshape(2, m)[:, :2] = s1.T
        lim = self.limits
        y_lo, y_hi = self._lateral_bounds[k]
        lower[m + 2 + 2 * N :] = y_lo
        upper[m + 2 + 2 * N :] = y_hi
        for axis in range(2):
            row = axis * m + 2 + 2 * N
            lower[row] += stance[axis]
            upper[row] += stance[axis]
            if fixed_next is not None:
                lower[row] = upper[row] = fixed_next[axis]
        moved_on = self._moved_on(stance_is_left)
        z = self._closed_form_optimum(s1, q, lower, upper, fixed_next) if self.closed_form else None
        if z is None:
            self._set_up_solver(q, lower, upper, moved_on)
        # reset the x reach rows for the next tick (they were offset by the stance in place)
        lower[2 + 2 * N : m], upper[2 + 2 * N : m] = -lim.backward, lim.forward
        return self._solve(p_des) if z is None else self._closed_form_plan(z)

    def _moved_on(self, stance_is_left: bool) -> bool:
        """Whether the stance switched since the last plan (a touchdown); records this one."""
        moved_on = self._last_side is not None and stance_is_left != self._last_side and self._last is not None
        self._last_side = stance_is_left
        return moved_on

    def _closed_form_optimum(self, s1, q, lower, upper, fixed_next) -> np.ndarray | None:
        """The QP's optimum z if no reach row binds there (``_ClosedForm``: the optimum of the
        QP without them, which is the QP's if it keeps within their bounds), else None (then
        the solver answers)."""
        z = self._closed.optimum(s1, q, None if fixed_next is None else np.asarray(fixed_next, float)[:2])
        return z if self._within_reach(z, lower, upper, fixed_next is not None) else None

    def _within_reach(self, z: np.ndarray, lower: np.ndarray, upper: np.ndarray, pinned: bool) -> bool:
        """Whether z keeps within the reach rows' bounds (of the QP's ``lower``, ``upper``).
        Pinned, P[1]'s rows are checked too: z holds the pin exactly, and their bounds are it."""
        return _within(self._closed.reach @ z, self._closed.reach_rows, lower, upper)

    def _closed_form_plan(self, z: np.ndarray) -> FootstepPlan:
        """The plan of the closed form's z (always solved), kept as the last plan."""
        self._last, self._from_closed_form = z, True
        self.closed_form_plans += 1
        return FootstepPlan(z.take(self._steps_index), z.take(self._com_index), True)

    def _set_up_solver(self, q, lower, upper, moved_on: bool, Ax: np.ndarray | None = None) -> None:
        """Hand the solver this tick's QP (``Ax``: the constraint matrix's values, if they
        change), warm-started where its own last iterate is not the best start."""
        from_closed_form, self._from_closed_form = self._from_closed_form, False
        if self._solver is None:
            A = self._C if Ax is None else self._pattern.matrix(Ax)
            self._solver = make_problem(self.solver, self._H, q, A, lower, upper, self.settings)
            return
        self._solver.update(q=q, l=lower, u=upper, **({} if Ax is None else {"Ax": Ax}))
        if moved_on:
            # the plan moved one step on: the last plan, shifted, is the warm start and, should
            # this step's solves fail, the plan (unshifted, its P[1] is the new stance foot)
            self._last = self._shifted(self._last)
            self._solver.warm_start(x=self._last)
        elif from_closed_form and self._last is not None:
            self._solver.warm_start(x=self._last)  # the solver's own last iterate is older

    def _solve(self, p_des: np.ndarray) -> FootstepPlan:
        """Solve the set-up QP; keep its answer as the last plan. If it gives none, the last plan
        (shifted at a touchdown, before the solve), else the footsteps at ``p_des``."""
        n = self._n_axis
        status, _, _, x = self._solver.solve()
        solved = status in SOLVED
        usable = x is not None and (solved or status is QPStatus.MAX_ITER_REACHED) and np.isfinite(x).all()
        if usable:  # an unconverged ADMM iterate (max_iter) is still a better plan than a stale one
            z = x  # a fresh array from the solver (OSQPProblem.solve, DAQPProblem.solve)
            self._last = z
            source = "solved" if solved else "unconverged"
        elif self._last is not None:
            z, source = self._last, "held"
        else:
            z, source = np.zeros(2 * n), "desired"
            z[self._p], z[n + self._p] = p_des[:, 0], p_des[:, 1]
        return FootstepPlan(z.take(self._steps_index), z.take(self._com_index), solved, source)


class _ClosedForm:
    """The footstep QP without its reach rows (straight or turning: they share the rest),
    solved once for every tick.

    Without the reach rows the QP is min 1/2 z' H z + q' z subject to Eq. 10 (C_eq z = b, b =
    [s_1, 0, ..] per axis: the state at this step's end, then the LIPM's transitions), whose
    optimum is linear in the tick's data: z = Z [s_1 (x, y); q], from the KKT system
    [[H, C_eq'], [C_eq, 0]] solved once for those right-hand sides (better conditioned than
    the footsteps' condensed Hessian, whose entries grow as e^{2NT/tau}). With P[1] pinned to
    f (x, y) two more equality rows: z = Y [s_1; q; f]. ``reach`` gives the reach rows' values
    (P[1], P[i] - P[i-1], both axes), whose bounds the QP would hold.
    """

    def __init__(self, H: sp.csc_matrix, C: sp.csc_matrix, rows_axis: int, n_eq: int, steps: np.ndarray) -> None:
        H, C = H.toarray(), C.toarray()
        n, N = len(H), steps.shape[0]  # both axes; ``steps`` (N, 2): z indices of P[1..N]
        eq_rows = np.concatenate([np.arange(n_eq), rows_axis + np.arange(n_eq)])
        given = [0, 1, rows_axis, rows_axis + 1]  # s_1 of x, then of y, among C's rows
        select = np.eye(n)
        difference = np.eye(N) - np.eye(N, k=-1)
        self.reach = np.vstack([difference @ select[steps[:, axis]] for axis in range(2)])  # (2N, n)
        self.reach_rows = np.concatenate([axis * rows_axis + n_eq + np.arange(N) for axis in range(2)])
        self.first = steps[0].copy()  # z indices of P[1] (x, y)
        for pinned in (False, True):
            eq = np.vstack([C[eq_rows], select[self.first]]) if pinned else C[eq_rows]
            k = len(eq)
            kkt = np.block([[H, eq.T], [eq, np.zeros((k, k))]])
            # right-hand sides: s_1 (x, y: 4), q (n, as -q), then f (x, y: 2) when pinned
            rhs = np.zeros((n + k, 4 + n + 2 * pinned))
            rhs[n + np.searchsorted(eq_rows, given), np.arange(4)] = 1.0
            rhs[:n, 4 : 4 + n] = -np.eye(n)
            if pinned:
                rhs[n + k - 2 :, 4 + n :] = np.eye(2)
            sol = np.linalg.solve(kkt, rhs)[:n]
            if pinned:
                self.Y = sol
            else:
                self.Z = sol
        self._data = np.empty(4 + n + 2)  # [s_1 x (c, cdot), s_1 y, q, f]

    def optimum(self, s1: np.ndarray, q: np.ndarray, pinned: np.ndarray | None) -> np.ndarray:
        """z at the optimum without the reach rows; ``s1`` (2, 2): rows c and cdot, columns x
        and y; P[1] = ``pinned`` (x, y) if given."""
        data = self._data
        data[:4] = s1.T.reshape(-1)
        data[4 : 4 + len(q)] = q
        if pinned is None:
            return self.Z @ data[: 4 + len(q)]
        data[4 + len(q) :] = pinned
        z = self.Y @ data
        z[self.first] = pinned  # the pin exactly, not to rounding: its rows' bounds are equal
        return z


def _within(values: np.ndarray, rows: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> bool:
    """Whether the constraint rows ``rows`` of a point, ``values``, keep within their bounds."""
    return not ((values < lower.take(rows)).any() or (values > upper.take(rows)).any())


class TurningFootstepMPC(FootstepMPC):
    """The footstep MPC of a walk that turns (``controller.yaw_rate``, ``controller.commands``).

    Heading first, then positions (Herdt et al. 2010): the footsteps' yaws are fixed before the
    QP from the commanded heading psi and rate omega, theta_i = psi + omega (t_r + (i - 1) T)
    (the heading when P[i] lands), which keeps the QP in the positions only. In the rotated
    frames:

    - each step's average velocity targets R(phi_i) v_ref, phi_i the heading in the middle of
      the step on P[i]; v_ref is in the heading frame;
    - P_des[i] = m_0 + T sum_{j<i} R(phi_j) v_ref + R(theta_i) [0, +-d/2]: the feet straddle a
      path that starts at the stance foot's pair centre m_0 (turning in place: the feet turn
      about the point between them);
    - the periodic gait's touchdown velocity (``boundary_velocity``) is rotated with the heading;
    - reach: each step within ``limits`` in the frame of the previous foot (its yaw: the stance
      sole's measured one, then the planned theta_i), so these rows couple x and y and change
      every tick (OSQP's matrix update on a fixed pattern); the lateral gap is widened by
      half the foot's length times |sin(theta_i - theta_{i-1})|, which keeps the turned foot's
      inner corner clear of the other foot.

    With omega = 0 and psi = 0 it plans the straight walk of ``FootstepMPC`` (up to rounding).
    The closed form (``closed_form``) is the straight MPC's: the equality rows and the Hessian are
    the same, only the reach rows checked are this tick's.
    """

    def __init__(self, *args, foot_length: float = 0.26, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        N, n, m = self.N, self._n_axis, self._rows_axis
        self.foot_length = foot_length
        C = self._C.toarray()
        mask = C != 0.0
        along = 2 + 2 * N + np.arange(N)  # the x block's reach rows: along the previous foot
        lateral = m + along  # the y block's: across it
        self._along_rows, self._lateral_rows = along, lateral
        for i in range(N):
            for row in (along[i], lateral[i]):
                mask[row, self._p[i]] = mask[row, n + self._p[i]] = True
                if i > 0:
                    mask[row, self._p[i - 1]] = mask[row, n + self._p[i - 1]] = True
        self._pattern = _Pattern(mask)
        self._dense = C
        self._ax = np.zeros(len(self._pattern.rows))
        self._C = self._pattern.matrix(self._pattern.values(C, self._ax.copy()))
        self._check_rows = {False: np.concatenate([along, lateral]), True: np.concatenate([along[1:], lateral[1:]])}
        self._mid_offsets = (np.arange(N + 1) - 0.5) * self.T  # phi_j: j = 0..N
        self._touchdown_offsets = np.arange(N + 1) * self.T  # theta_i, i = 1..N+1: + t_r

    def _within_reach(self, z: np.ndarray, lower: np.ndarray, upper: np.ndarray, pinned: bool) -> bool:
        """As the straight MPC's, with this tick's reach rows. Pinned, P[1] is the pin exactly:
        its two rows hold by construction (their bounds are its rotated coordinates, which the
        rows' product would give only to rounding), so they are left out."""
        rows = self._check_rows[pinned]
        return _within(self._dense[rows] @ z, rows, lower, upper)

    def plan_turning(
        self,
        com_position: np.ndarray,
        com_velocity: np.ndarray,
        stance: np.ndarray,
        stance_yaw: float,
        remaining: float,
        stance_is_left: bool,
        v_ref_heading: np.ndarray,
        heading: float,
        yaw_rate: float,
        fixed_next: np.ndarray | None = None,
    ) -> tuple[FootstepPlan, np.ndarray]:
        """As ``FootstepMPC.plan``, with ``v_ref_heading`` in the heading frame, the commanded
        ``heading`` [rad] now and ``yaw_rate`` [rad/s] (clipped to ``limits.max_turn`` per
        step), and the stance sole's measured yaw. Returns the plan and the footsteps' yaws
        theta_1..theta_N [rad]."""
        N, n, m, T, w, lim = self.N, self._n_axis, self._rows_axis, self.T, self.weights, self.limits
        omega = float(np.clip(yaw_rate, -lim.max_turn / T, lim.max_turn / T))
        remaining = max(remaining, 0.0)
        theta = heading + omega * (remaining + self._touchdown_offsets)  # theta_1..theta_{N+1}
        phi = heading + omega * (remaining + self._mid_offsets)  # phi_0..phi_N
        v = np.asarray(v_ref_heading, float)[:2]
        v_steps = rotate_xy(phi, np.broadcast_to(v, (N + 1, 2)))  # (N + 1, 2) world
        A0, B0 = transition(remaining, self.z0)
        stance_xy = np.asarray(stance, float)[:2]
        s1 = A0 @ np.array([com_position[:2], com_velocity[:2]]) + B0[:, None] * stance_xy
        k = -1.0 if stance_is_left else 1.0
        side0 = -k  # +1: the stance is the left foot, at +d/2 in its frame
        sides = side0 * np.where(self._i % 2 == 0, 1.0, -1.0)  # of P[1..N]
        c0, s0 = np.cos(stance_yaw), np.sin(stance_yaw)
        centre = stance_xy - side0 * (self.d / 2) * np.array([-s0, c0])
        path = centre + T * np.cumsum(v_steps[:N], axis=0)  # m_1..m_N
        p_des = path + rotate_xy(theta[:N], np.column_stack([np.zeros(N), sides * self.d / 2]))
        q, lower, upper = self._q, self._lower, self._upper
        q_axes = q.reshape(2, n)
        q_axes[:] = -2 * w.velocity * (self._V.T @ v_steps[1:]).T
        q_axes[:, self._cd[N]] += -2 * w.end_velocity * v_steps[N]
        q_axes[:, :N] += self._placement_gain * p_des.T
        if self._boundary_on:
            local = np.empty((N, 2))
            local[:] = self._boundary_per_velocity * v
            local[:, 1] += self._boundary_lateral[k]
            boundary = rotate_xy(theta[1:], local)  # at the touchdown after the step on P[i]
            q_axes[:, self._cd_next] += self._boundary_gain * boundary.T
        lower.reshape(2, m)[:, :2] = s1.T
        upper.reshape(2, m)[:, :2] = s1.T
        # reach rows in the previous foot's frame: yaw of P[i-1] (P[0]: the measured stance)
        previous = np.concatenate([[stance_yaw], theta[: N - 1]])
        c, s = np.cos(previous), np.sin(previous)
        dense = self._dense
        along, lateral = self._along_rows, self._lateral_rows
        for i in range(N):
            a_row, l_row = along[i], lateral[i]
            dense[a_row, self._p[i]], dense[a_row, n + self._p[i]] = c[i], s[i]
            dense[l_row, self._p[i]], dense[l_row, n + self._p[i]] = -s[i], c[i]
            if i > 0:
                dense[a_row, self._p[i - 1]], dense[a_row, n + self._p[i - 1]] = -c[i], -s[i]
                dense[l_row, self._p[i - 1]], dense[l_row, n + self._p[i - 1]] = s[i], -c[i]
        turn = np.abs(np.sin(theta[:N] - previous))
        widen = (self.foot_length / 2) * turn
        y_lo, y_hi = self._lateral_bounds[k]
        step_left = k * self._alternate > 0  # P[i] lands left of P[i-1]
        lower[along], upper[along] = -lim.backward, lim.forward
        lower[lateral] = np.where(step_left, y_lo + widen, y_lo)
        upper[lateral] = np.where(step_left, y_hi, y_hi - widen)
        # P[0] is known: its terms move into the first step's bounds
        offset_along = c[0] * stance_xy[0] + s[0] * stance_xy[1]
        offset_lateral = -s[0] * stance_xy[0] + c[0] * stance_xy[1]
        lower[along[0]] += offset_along
        upper[along[0]] += offset_along
        lower[lateral[0]] += offset_lateral
        upper[lateral[0]] += offset_lateral
        if fixed_next is not None:  # pin P[1]: both rotated coordinates
            fx, fy = float(fixed_next[0]), float(fixed_next[1])
            lower[along[0]] = upper[along[0]] = c[0] * fx + s[0] * fy
            lower[lateral[0]] = upper[lateral[0]] = -s[0] * fx + c[0] * fy
        self._pattern.values(dense, self._ax)
        moved_on = self._moved_on(stance_is_left)
        z = self._closed_form_optimum(s1, q, lower, upper, fixed_next) if self.closed_form else None
        if z is None:
            self._set_up_solver(q, lower, upper, moved_on, Ax=self._ax)
            return self._solve(p_des), theta[:N].copy()
        return self._closed_form_plan(z), theta[:N].copy()
