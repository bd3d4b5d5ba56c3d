"""The QP solvers on the QPs of a real walking run with a push: OSQP (the project's settings and
variants) and DAQP, each against an exact reference.

    python benchmarks/bench_qp.py [--seconds 6.5] [--push-start 4.0] [--push 40] [--set PATH=VALUE ...]
    python benchmarks/bench_qp.py --kn-tail   # the whole-body QP in kN: where its time tail lies

1. Capture: one closed-loop run (experiments/push.yaml, 0.4 m/s, its pushes replaced by one
   lateral push at ``--push-start`` on the pelvis, ``--seconds`` long), with the default
   controller (OSQP, today's settings) and the footstep MPC's closed form off whatever
   ``--set`` says (``controller.mpc.closed_form=false``, the default), so that every plan is a
   QP of the capture. Wrappers
   around ``make_problem`` of walkctl/control/qp.py and walkctl/control/footsteps.py record
   every call the controller makes to its QP problems
   (set-up data, ``update(q, l, u, Px, Ax)``, ``warm_start``, ``solve``), and a wrapper on
   ``WholeBodyController.solve`` each tick's RobotState and support. The whole-body QPs are
   those of the exact workspace, one a tick (~6500 at 6.5 s; the relaxed re-solves, on failures
   only, are counted, not benchmarked); the footstep-MPC QPs are one a tick in single support
   (~5000; H and C fixed, q, l, u per tick, a shifted warm start at each touchdown).
2. Replay: per solver, a fresh problem is set up with the first QP's data and then driven
   through the captured sequence as the controller drives it (updates, warm starts after a
   touchdown from that solver's own previous plan shifted one step, solves). The time of each
   QP is update + warm start + solve [us] (not the QP's assembly, which all solvers share);
   the set-up QP is left out of the times.
3. Reference: Clarabel (interior point, tolerances 1e-10; the ``bench`` extra: ``pip install -e
   '.[bench]'``), each QP solved on its own, cold, then made exact (``_refine``): the rows its
   answer holds active (multiplier above slack) are solved as equalities in one dense KKT
   system (a row that answer violates is added and it is solved again), kept if the result is
   feasible, multipliers >= 0 exist for it and its cost is no higher than Clarabel's (else
   Clarabel's answer is kept; the count is printed). Clarabel is independent of both candidates (neither ADMM
   nor an active set of theirs), so it favours neither. Clarabel alone is not exact enough:
   with the wrenches' 1e-7 regularization the QP is flat in some directions, and its 1e-10
   tolerances left joint torques up to ~0.5 N m off (a higher cost than DAQP's and a 1e-12
   OSQP's answer, which agreed). DAQP's own active set, checked by its KKT residual, would be
   as exact but would make DAQP's difference zero by construction.

Rows: OSQP with the captured run's settings ("project": the defaults, or what ``--set`` made
them, a column scale included; the replay is that run's own sequence; "osqp, MPC closed
form" the same but the footstep QPs as ``controller.mpc.closed_form=true`` answers them: the
closed form first and OSQP on the QPs where a reach row binds, ``ClosedFormFirst``), then with
one setting changed (the whole-body QP's eps alone; its wrench unit alone: kN and kN m for a run
in N and N m, the default, or N and N m for a run with ``--set controller.wbc.wrench_unit=1000``;
kN and kN m with OSQP's adaptive_rho_tolerance 2; polishing / the rho adaptation on both QPs),
then DAQP. The QPs are captured in N and N m whatever the run's ``wrench_unit`` (the scaling is
inside the problem). Printed per solver: time p50/p99 [us]; WBC joint-torque difference to the
reference (max, p99, median over ticks of the largest |delta tau| over the joints) [N m], from
``WholeBodyController.torques_from_solution`` with the tick's state (before the effort-limit
clipping); the MPC's footstep difference (max over ticks and the N planned steps) [m];
failures (status not SOLVED / SOLVED_INACCURATE; a failed whole-body QP has no torque
difference, a footstep QP stopped at OSQP's iteration limit is compared, as the MPC uses it). A second table
splits the WBC's max difference by support (double: standing, the weight shift and the switch
between steps; single) and flags a solver whose two maxima differ more than tenfold (the larger
above 1e-3 N m).
``--kn-tail`` replaces both tables by a study of the whole-body QP alone, in N and N m (the run's
settings) and in kN and kN m with OSQP settings changed one at a time (the rho adaptation's
tolerance, interval and initial rho; polishing, also with looser eps): per row the time p50 /
p90 / p99 / max [us], the ADMM iterations p50 / p90 / p99 / max, the torque difference to the
reference (max; by support), and where the slowest 1 % of the kN QPs lie (support, ticks since
the last change of support).
Figures, never asserted; on a loaded machine the times are only indicative.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # this tree's walkctl

import walkctl.control.footsteps as footsteps_module  # noqa: E402
import walkctl.control.qp as qp_module  # noqa: E402
from walkctl.config import load_experiment  # noqa: E402
from walkctl.control.params import QPSettings  # noqa: E402
from walkctl.control.qp import OSQP_INFINITY, SOLVED, DAQPProblem, OSQPProblem, ScaledProblem  # noqa: E402
from walkctl.control.wbc.controller import wrench_column_scale  # noqa: E402
from walkctl.session import Session  # noqa: E402


class _Recorder:
    """A QP problem's proxy that records the controller's calls, in order, and forwards them."""

    def __init__(self, problem, setup: tuple) -> None:
        self.problem = problem
        P, q, A, lower, upper = setup
        self.setup = (
            sp.csc_matrix(P, copy=True),
            np.array(q),
            sp.csc_matrix(A, copy=True),
            np.array(lower),
            np.array(upper),
        )
        self.ticks: list[dict] = []  # one per solve: the update's arrays (copies), warm start, x
        self._pending: dict = {}

    def update(self, **data) -> None:
        self._pending.update({k: np.array(v) for k, v in data.items() if v is not None})
        self.problem.update(**data)

    def warm_start(self, x) -> None:
        self._pending["warm_start"] = np.array(x)
        self.problem.warm_start(x)

    def update_settings(self, **settings) -> None:
        self.problem.update_settings(**settings)

    def solve(self):
        result = self.problem.solve()
        self.ticks.append({**self._pending, "x": None if result.x is None else np.array(result.x)})
        self._pending = {}
        return result


class ClosedFormFirst:
    """The footstep MPC as ``controller.mpc.closed_form=true`` runs it (``FootstepMPC._closed_form_optimum``):
    from the captured data (q, l, u), the closed form where no reach row binds, else ``inner``
    (brought up to date and, after closed-form ticks, warm-started from the last of them)."""

    def __init__(self, mpc, make_inner, P, q, A, lower, upper) -> None:
        self.closed, self.within, self.m, self.first = mpc._closed, mpc._within_reach, mpc._rows_axis, 2 + 2 * mpc.N
        self.inner = make_inner(P, q, A, lower, upper)
        self.q, self.lower, self.upper = q, lower, upper
        self.inner_current, self.last, self.warm = True, None, None

    def update(self, q=None, l=None, u=None, **_) -> None:  # noqa: E741 (OSQP's names)
        self.q, self.lower, self.upper = (
            (self.q if q is None else q),
            (self.lower if l is None else l),
            (self.upper if u is None else u),
        )
        self.inner_current = False

    def warm_start(self, x) -> None:
        self.warm = x

    def solve(self):
        lower, upper, m, row = self.lower, self.upper, self.m, self.first
        s1 = np.array([[lower[0], lower[m]], [lower[1], lower[m + 1]]])
        pin = lower[row] == upper[row] and lower[m + row] == upper[m + row]
        z = self.closed.optimum(s1, self.q, np.array([lower[row], lower[m + row]]) if pin else None)
        if self.within(z, lower, upper, pin):
            self.last, self.warm = z, None
            return qp_module.QPResult(qp_module.QPStatus.SOLVED, "closed form", 0, z.copy())
        if not self.inner_current:
            self.inner.update(q=self.q, l=lower, u=upper)
        warm = self.warm if self.warm is not None else self.last
        if warm is not None:
            self.inner.warm_start(warm)
        self.last, self.warm, self.inner_current = None, None, True
        return self.inner.solve()


def capture(seconds: float, push_start: float, push: float, extra: list[str] | None = None) -> dict:
    """The QPs of one closed-loop run (step 1 of the module docstring)."""
    overrides = [
        f"duration={seconds}",
        "controller.v_ref=[0.4,0.0]",
        f"perturbations.pushes=[{{start: {push_start}, duration: 0.5, force: [0.0, {push}, 0.0], link: pelvis}}]",
    ]
    exp = load_experiment(
        ROOT / "experiments" / "push.yaml", [*overrides, *(extra or []), "controller.mpc.closed_form=false"]
    )
    recorders: list[_Recorder] = []
    mpc_recorders: list[_Recorder] = []
    make_wbc, make_mpc = qp_module.make_problem, footsteps_module.make_problem

    # the data recorded are the controller's own (in N and N m: a column scale, if the run has
    # one, is applied inside the problem it makes)
    def wbc_problem(solver, P, q, A, lower, upper, settings, column_scale=None):
        problem = make_wbc(solver, P, q, A, lower, upper, settings, column_scale)
        recorders.append(_Recorder(problem, (P, q, A, lower, upper)))
        return recorders[-1]

    def mpc_problem(solver, P, q, A, lower, upper, settings, column_scale=None):
        problem = make_mpc(solver, P, q, A, lower, upper, settings, column_scale)
        mpc_recorders.append(_Recorder(problem, (P, q, A, lower, upper)))
        return mpc_recorders[-1]

    ticks: list[tuple] = []  # (state, double support) of every whole-body solve
    holder: dict = {}

    def wrap(controller):
        wbc = controller.wbc
        solve = wbc.solve

        def recording(state, request):
            ticks.append((state, all(request.in_contact.values())))
            return solve(state, request)

        wbc.solve = recording
        holder["controller"] = controller
        return controller

    qp_module.make_problem, footsteps_module.make_problem = wbc_problem, mpc_problem
    try:
        start = time.perf_counter()
        with Session(exp, wrap_controller=wrap) as session:
            session.run()
            fell = session.fell
        wall = time.perf_counter() - start
    finally:
        qp_module.make_problem, footsteps_module.make_problem = make_wbc, make_mpc
    controller = holder["controller"]
    exact = controller.wbc.workspace.problem
    relaxed = controller.wbc.relaxed_workspace.problem
    assert exact in recorders and len(exact.ticks) == len(ticks), "one exact whole-body QP a tick"
    return {
        "wbc": exact,
        "mpc": mpc_recorders[0],
        "ticks": ticks,
        "relaxed": 0 if relaxed is None else len(relaxed.ticks),
        "controller": controller,
        "fell": fell,
        "wall": wall,
    }


def replay(recorder: _Recorder, factory, shift=None) -> tuple[np.ndarray, list]:
    """Times [us] (update + warm start + solve; the set-up QP left out) and results of a fresh
    problem driven through the captured sequence (step 2)."""
    problem = factory(*recorder.setup)
    times, results, last = [], [], None
    for i, tick in enumerate(recorder.ticks):
        start = time.perf_counter()
        if i > 0:
            problem.update(q=tick.get("q"), l=tick.get("l"), u=tick.get("u"), Px=tick.get("Px"), Ax=tick.get("Ax"))
            if "warm_start" in tick and last is not None:
                problem.warm_start(shift(last))
        result = problem.solve()
        times.append(time.perf_counter() - start)
        results.append(result)
        if result.x is not None and (result.status in SOLVED or result.status.name == "MAX_ITER_REACHED"):
            last = result.x  # the MPC keeps an unconverged ADMM iterate too (footsteps.py)
    return np.array(times[1:]) * 1e6, results


def _data_sequence(recorder: _Recorder):
    """The (P, q, A, l, u) of every captured QP, as CSC matrices and arrays."""
    P, q, A, lower, upper = recorder.setup
    for i, tick in enumerate(recorder.ticks):
        if i > 0:
            if "Px" in tick:
                P = sp.csc_matrix((tick["Px"], P.indices, P.indptr), P.shape)
            if "Ax" in tick:
                A = sp.csc_matrix((tick["Ax"], A.indices, A.indptr), A.shape)
            q = tick.get("q", q)
            lower, upper = tick.get("l", lower), tick.get("u", upper)
        yield P, q, A, lower, upper


def _refine(P, q, G, h, n_eq: int, z: np.ndarray, s: np.ndarray) -> np.ndarray | None:
    """The exact solution on the active set of an interior-point answer (G x + s = h, s >= 0 past
    the first ``n_eq`` rows, z its multipliers): the rows it holds active (multiplier above slack;
    failing that, slack below 1e-9, or multiplier above 1e-9 of the largest) as equalities, the
    KKT system solved directly (least squares: a swing foot's zero wrench holds more rows active
    than it has variables); a row that answer violates is added and the system solved again
    (up to 10 times: a weakly active row, multiplier and slack both ~1e-5, is the usual case).
    Kept only if it is the optimum: the held rows solved, primal feasible, and multipliers >= 0
    of the held inequalities exist (non-negative least squares), each to 1e-9 relative
    (``reference`` also wants its cost no higher than the interior point's); else None."""
    from scipy.optimize import nnls

    Pd = P.toarray()
    Pd = Pd + np.triu(Pd, 1).T
    Gd = G.toarray()
    n = Pd.shape[0]
    scale = 1.0 + np.abs(h)
    for held in (z > s, s <= 1e-9 * scale, z > 1e-9 * max(z[n_eq:].max(initial=0.0), 1e-30)):
        active = np.arange(len(h)) < n_eq
        active[n_eq:] = held[n_eq:]
        for _ in range(10):
            Ga, k = Gd[active], int(active.sum())
            kkt = np.block([[Pd, Ga.T], [Ga, np.zeros((k, k))]])
            x = np.linalg.lstsq(kkt, np.concatenate([-q, h[active]]), rcond=None)[0][:n]
            violation = (Gd @ x - h) / scale
            if np.any(np.abs(violation[active]) > 1e-9):
                break
            if violation.max() > 1e-9:
                active[int(np.argmax(violation))] = True  # a row it needs: hold it too
                continue
            gradient = Pd @ x + q  # = -G_a^T z for some z with z >= 0 past the equalities
            equalities, inequalities = Gd[:n_eq].T, Gd[n_eq:][active[n_eq:]].T
            _, residual = nnls(np.hstack([inequalities, equalities, -equalities]), -gradient, maxiter=50 * n)
            if residual <= 1e-9 * (1.0 + np.abs(q).max() + np.abs(Pd @ x).max()):
                return x
            break
    return None


def _cost(P, q, x) -> float:
    """1/2 x^T P x + q^T x with P's upper triangle."""
    Pd = P.toarray()
    return float(0.5 * x @ (Pd + np.triu(Pd, 1).T) @ x + q @ x)


def reference(recorder: _Recorder) -> tuple[list[np.ndarray | None], int]:
    """Each captured QP solved by Clarabel at tight tolerances, cold, then made exact on the
    active set of its answer (``_refine``); (solutions, how many could not be refined and are
    Clarabel's own). Step 3 of the module docstring."""
    import clarabel

    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = 1e-10
    settings.tol_ktratio = 1e-8
    settings.max_iter = 500
    out, unrefined = [], 0
    for P, q, A, lower, upper in _data_sequence(recorder):
        P, A = sp.triu(P, format="csc"), A.tocsr()  # the footstep MPC gives OSQP its full, symmetric H
        equal = lower == upper
        has_upper = ~equal & (upper < OSQP_INFINITY)
        has_lower = ~equal & (lower > -OSQP_INFINITY)
        rows = sp.vstack([A[equal], A[has_upper], -A[has_lower]]).tocsc()
        b = np.concatenate([upper[equal], upper[has_upper], -lower[has_lower]])
        n_eq = int(equal.sum())
        cones = [clarabel.ZeroConeT(n_eq), clarabel.NonnegativeConeT(int(has_upper.sum() + has_lower.sum()))]
        q = np.asarray(q, float)
        solution = clarabel.DefaultSolver(P, q, rows, b, cones, settings).solve()
        if solution.status not in (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved):
            out.append(None)
            continue
        exact = _refine(P, q, rows, b, n_eq, np.array(solution.z), np.array(solution.s))
        if exact is not None and _cost(P, q, exact) > _cost(P, q, np.array(solution.x)) + 1e-12 * (
            1 + abs(solution.obj_val)
        ):
            exact = None  # a check passed at its tolerance, but no better than Clarabel's answer
        unrefined += exact is None
        out.append(np.array(solution.x) if exact is None else exact)
    return out, unrefined


def solvers(wbc_qp: QPSettings, mpc_qp: QPSettings, run_scale, kn_scale, mpc) -> dict[str, tuple]:
    """name -> (WBC factory, MPC factory). ``run_scale``: the captured run's whole-body column
    scale (None: none); ``kn_scale``: the wrenches in kN, kN m (``controller.wbc.wrench_unit=1000``);
    ``mpc``: the run's footstep MPC (its closed form)."""

    def wbc_osqp(settings: QPSettings, scale):
        if scale is None:
            return lambda *d: OSQPProblem(*d, settings)
        return lambda *d: ScaledProblem(lambda *scaled: OSQPProblem(*scaled, settings), *d, scale)

    def osqp(wbc_only: bool = False, scale=run_scale, **changes):
        wbc = dataclasses.replace(wbc_qp, **changes)
        mpc = mpc_qp if wbc_only else dataclasses.replace(mpc_qp, **changes)
        return (wbc_osqp(wbc, scale), lambda *d: OSQPProblem(*d, mpc))

    unit_name, unit_scale = ("osqp WBC in N", None) if run_scale is not None else ("osqp WBC kN", kn_scale)
    return {
        "osqp (project)": (wbc_osqp(wbc_qp, run_scale), lambda *d: OSQPProblem(*d, mpc_qp)),
        "osqp, MPC closed form": (
            wbc_osqp(wbc_qp, run_scale),
            lambda *d: ClosedFormFirst(mpc, lambda *e: OSQPProblem(*e, mpc_qp), *d),
        ),
        # the whole-body QP's tolerance alone (the footstep QP is polished: exact already)
        "osqp WBC eps 1e-6": osqp(wbc_only=True, eps_abs=1e-6, eps_rel=1e-6),
        "osqp WBC eps 1e-7": osqp(wbc_only=True, eps_abs=1e-7, eps_rel=1e-7),
        # the whole-body QP's wrench unit alone (its settings otherwise the run's): kN and kN m
        # for a run in N and N m (the default), N and N m for a run with a scale (wrench_unit)
        unit_name: osqp(wbc_only=True, scale=unit_scale),
        "osqp WBC kN rho tol 2": osqp(wbc_only=True, scale=kn_scale, adaptive_rho_tolerance=2.0),
        "osqp polish": osqp(polish=True),
        "osqp rho every 10": osqp(adaptive_rho_interval=10),
        "osqp rho every 100": osqp(adaptive_rho_interval=100),
        "osqp rho auto": osqp(adaptive_rho_interval=0),
        "daqp": (lambda *d: DAQPProblem(*d), lambda *d: DAQPProblem(*d)),
        "daqp, MPC closed form": (
            lambda *d: DAQPProblem(*d),
            lambda *d: ClosedFormFirst(mpc, lambda *e: DAQPProblem(*e), *d),
        ),
        "daqp eq_reduction auto": (
            lambda *d: DAQPProblem(*d, eq_reduction=0),
            lambda *d: DAQPProblem(*d, eq_reduction=0),
        ),
    }


def _torques(wbc, ticks, xs) -> list[np.ndarray | None]:
    return [None if x is None else wbc.torques_from_solution(state, x) for (state, _), x in zip(ticks, xs, strict=True)]


def _failures(results) -> int:
    return sum(r.status not in SOLVED for r in results)


def kn_tail(run: dict, ref_wbc: list, tau_ref: list) -> None:
    """``--kn-tail``: the whole-body QP in N (the run's settings) and in kN with OSQP settings
    changed one at a time; times, iterations, torque differences, and where kN's tail lies."""
    wbc_rec, ticks, wbc = run["wbc"], run["ticks"], run["controller"].wbc
    double = np.array([d for _, d in ticks])
    since = np.zeros(len(double), int)  # ticks since the support last changed
    for i in range(1, len(double)):
        since[i] = 0 if double[i] != double[i - 1] else since[i - 1] + 1
    kn = wrench_column_scale(wbc.layout, 1e3)
    base = wbc.params.qp
    variants = {
        "N (the run's)": (None, {}),
        "kN": (kn, {}),
        "kN rho tol 2": (kn, {"adaptive_rho_tolerance": 2.0}),
        "kN rho auto": (kn, {"adaptive_rho_interval": 0}),
        "kN rho every 10": (kn, {"adaptive_rho_interval": 10}),
        "kN rho every 50": (kn, {"adaptive_rho_interval": 50}),
        "kN rho 1": (kn, {"rho": 1.0}),
        "kN rho 0.01": (kn, {"rho": 0.01}),
        "kN polish": (kn, {"polish": True}),
        "kN polish eps 1e-4": (kn, {"polish": True, "eps_abs": 1e-4, "eps_rel": 1e-4}),
        "kN eps 1e-4": (kn, {"eps_abs": 1e-4, "eps_rel": 1e-4}),
    }
    print("\nwhole-body QP only; times [us] incl. updates; it: ADMM iterations; dtau [N m] to the reference")
    print(
        f"{'row':20s} {'p50':>5s} {'p90':>5s} {'p99':>5s} {'max':>6s}  {'it p50':>6s} {'p90':>5s} {'p99':>5s}"
        f" {'max':>5s}  {'dtau max':>9s} {'double':>9s} {'single':>9s}  fail"
    )
    kn_times = kn_iters = n_iters = None
    for name, (scale, changes) in variants.items():
        settings = dataclasses.replace(base, **changes)
        if scale is None:
            make = lambda *d, st=settings: OSQPProblem(*d, st)  # noqa: E731
        else:
            make = lambda *d, st=settings, sc=scale: ScaledProblem(lambda *e: OSQPProblem(*e, st), *d, sc)  # noqa: E731
        times, results = replay(wbc_rec, make)
        iters = np.array([r.iterations for r in results[1:]])
        tau = _torques(wbc, ticks, [r.x if r.status in SOLVED else None for r in results])
        dtau = np.array(
            [np.nan if a is None or b is None else np.abs(a - b).max() for a, b in zip(tau, tau_ref, strict=True)]
        )
        ds, ss = np.nanmax(np.where(double, dtau, np.nan)), np.nanmax(np.where(~double, dtau, np.nan))
        t50, t90, t99 = np.percentile(times, [50, 90, 99])
        i50, i90, i99 = np.percentile(iters, [50, 90, 99])
        print(
            f"{name:20s} {t50:5.0f} {t90:5.0f} {t99:5.0f} {times.max():6.0f}  {i50:6.0f} {i90:5.0f} {i99:5.0f}"
            f" {iters.max():5d}  {np.nanmax(dtau):9.2e} {ds:9.2e} {ss:9.2e}  {_failures(results)}"
        )
        if name == "kN":
            kn_times, kn_iters = times, iters
        elif scale is None:
            n_iters = iters
    slow = np.argsort(kn_times)[-max(1, len(kn_times) // 100) :]  # the slowest 1 % (times start at QP 1)
    at = slow + 1  # their ticks
    bins = [0, 5, 20, 50, 100, 200, 10**6]
    counts = np.histogram(since[at], bins=bins)[0]
    where = ", ".join(f"{lo}-{hi - 1}: {c}" for lo, hi, c in zip(bins[:-1], bins[1:], counts, strict=True) if c)
    print(
        f"\nkN's slowest 1 % ({len(slow)} QPs): {int(double[at].sum())} in double support; ticks since the support"
        f" changed {where}; their iterations median {np.median(kn_iters[slow]):.0f} in kN against"
        f" {np.median(n_iters[slow]):.0f} in N"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=6.5)
    parser.add_argument("--push-start", type=float, default=4.0, help="[s]")
    parser.add_argument("--push", type=float, default=40.0, help="lateral force on the pelvis for 0.5 s [N]")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="PATH=VALUE",
        help="on the captured run, e.g. controller.wbc.weights.internal_wrench=1e-4 (the QPs then have that term)",
    )
    parser.add_argument(
        "--kn-tail",
        action="store_true",
        help="instead of the tables: the whole-body QP in kN with OSQP settings varied, and where its tail lies",
    )
    args = parser.parse_args()

    run = capture(args.seconds, args.push_start, args.push, args.set)
    wbc_rec, mpc_rec, ticks = run["wbc"], run["mpc"], run["ticks"]
    wbc = run["controller"].wbc
    double = np.array([d for _, d in ticks])
    print(
        f"captured {len(wbc_rec.ticks)} whole-body QPs ({double.sum()} double support),"
        f" {len(mpc_rec.ticks)} footstep-MPC QPs in {args.seconds:g} s (push {args.push:g} N at"
        f" {args.push_start:g} s, 0.4 m/s; fell: {run['fell']}; relaxed re-solves: {run['relaxed']};"
        f" run {run['wall']:.0f} s)"
    )
    start = time.perf_counter()
    (ref_wbc, raw_wbc), (ref_mpc, raw_mpc) = reference(wbc_rec), reference(mpc_rec)
    tau_ref = _torques(wbc, ticks, ref_wbc)
    print(
        f"reference: Clarabel + KKT solve on its active set, {time.perf_counter() - start:.0f} s; Clarabel failed on"
        f" {sum(x is None for x in ref_wbc)} WBC and {sum(x is None for x in ref_mpc)} MPC QPs; not refined (Clarabel's"
        f" own answer kept): {raw_wbc} WBC, {raw_mpc} MPC"
    )
    if args.kn_tail:
        kn_tail(run, ref_wbc, tau_ref)
        return
    mpc = run["controller"].mpc  # the run's MPC: its shift of a plan (the warm start) and footstep indices
    steps_index = mpc._steps_index

    header = (
        f"{'solver':24s} {'WBC p50':>8s} {'p99':>7s} {'MPC p50':>8s} {'p99':>7s}"
        f"  {'dtau max':>9s} {'p99':>8s} {'median':>8s}  {'dP max':>8s}  {'fail WBC':>8s} {'MPC':>4s}"
    )
    print("\ntimes [us] incl. updates; dtau: WBC joint torques to the reference [N m]; dP: MPC footsteps [m]")
    print(header)
    by_support = []
    identical = None
    # the captured run's own settings (the defaults, or what --set made them): "osqp (project)"
    # replays the run itself, the other rows change one setting of it
    kn_scale = wrench_column_scale(wbc.layout, 1e3)
    rows = solvers(wbc.params.qp, mpc.settings, wbc.workspace.column_scale, kn_scale, mpc)
    for name, (make_wbc, make_mpc) in rows.items():
        t_wbc, r_wbc = replay(wbc_rec, make_wbc)
        t_mpc, r_mpc = replay(mpc_rec, make_mpc, mpc._shifted)
        if name == "osqp (project)":  # the replay is the run's own sequence: the same answers, bitwise
            identical = all(
                (r.x is None and c["x"] is None)
                or (r.x is not None and c["x"] is not None and np.array_equal(r.x, c["x"]))
                for r, c in zip(r_wbc + r_mpc, wbc_rec.ticks + mpc_rec.ticks, strict=True)
            )
        tau = _torques(wbc, ticks, [r.x if r.status in SOLVED else None for r in r_wbc])
        dtau = np.array(
            [np.nan if a is None or b is None else np.abs(a - b).max() for a, b in zip(tau, tau_ref, strict=True)]
        )
        dp = [
            np.abs(r.x.take(steps_index) - x.take(steps_index)).max()
            for r, x in zip(r_mpc, ref_mpc, strict=True)
            if r.x is not None and x is not None
        ]
        ok = dtau[np.isfinite(dtau)]
        print(
            f"{name:24s} {np.percentile(t_wbc, 50):8.0f} {np.percentile(t_wbc, 99):7.0f}"
            f" {np.percentile(t_mpc, 50):8.0f} {np.percentile(t_mpc, 99):7.0f}"
            f"  {ok.max():9.2e} {np.percentile(ok, 99):8.1e} {np.median(ok):8.1e}"
            f"  {max(dp):8.1e}  {_failures(r_wbc):8d} {_failures(r_mpc):4d}"
        )
        ds, ss = np.nanmax(np.where(double, dtau, np.nan)), np.nanmax(np.where(~double, dtau, np.nan))
        by_support.append((name, ds, ss))
    print(f"\nthe OSQP (project) replay gives the run's own solutions bitwise: {identical}")
    print("\nWBC dtau max by support [N m] (! where they differ more than tenfold, above 1e-3 N m)")
    print(f"{'solver':24s} {'double':>9s} {'single':>9s}")
    for name, ds, ss in by_support:
        flag = " !" if max(ds, ss) > 10 * min(ds, ss) and max(ds, ss) > 1e-3 else ""
        print(f"{name:24s} {ds:9.2e} {ss:9.2e}{flag}")


if __name__ == "__main__":
    main()
