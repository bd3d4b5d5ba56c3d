"""The high level's pieces, without simulation: LIPM, MPC, swing arcs, gait."""

from __future__ import annotations

import math

import numpy as np
import pytest

from walkctl.control.footsteps import FootstepMPC, FootstepWeights
from walkctl.control.gait import Gait, Mode, StepClock
from walkctl.control.lipm import GRAVITY, acceleration, transition
from walkctl.control.params import FootstepLimits, QPSettings, StepTimingParams
from walkctl.control.regulators import SpeedRegulator
from walkctl.control.step_timing import StepTimer
from walkctl.control.swing import SwingArc
from walkctl.robot.rotations import rotate_xy


@pytest.mark.parametrize("duration", [0.05, 0.25, 0.5])
def test_lipm_closed_form_matches_numerical_integration(duration: float) -> None:
    z0, base = 1.05, 0.1
    state = np.array([0.02, -0.3])
    A, B = transition(duration, z0)
    closed = A @ state + B * base
    x, xd, dt = state[0], state[1], 1e-5
    for _ in range(int(round(duration / dt))):  # RK2 on Eq. 5
        xd_mid = xd + 0.5 * dt * GRAVITY / z0 * (x - base)
        x_mid = x + 0.5 * dt * xd
        x, xd = x + dt * xd_mid, xd + dt * GRAVITY / z0 * (x_mid - base)
    np.testing.assert_allclose(closed, [x, xd], atol=1e-7)
    # Eq. 8 as printed in the paper, with h = e^{T/tau}
    tau = math.sqrt(z0 / GRAVITY)
    h = math.exp(duration / tau)
    eq8 = state[0] * (1 / (2 * h) + h / 2) + state[1] * tau * (-1 / (2 * h) + h / 2) + base * (1 - 1 / (2 * h) - h / 2)
    assert closed[0] == pytest.approx(eq8)


def _simulate(
    v_ref: tuple[float, float],
    seconds: float = 12.0,
    d: float = 0.25,
    replan_every: int = 10,
    com=(0.0, 0.0),
    vel=(0.0, 0.0),
    stance=(0.0, 0.09),
    left: bool = True,
    in_step: float = 0.25,
    weights: FootstepWeights = FootstepWeights(),
):
    """The MPC closing the loop on an ideal LIPM (footsteps land where planned), re-planning
    every ``replan_every`` ms to keep the test fast. Returns (t, x, y) history, footsteps and
    the final CoM velocity."""
    T, z0, dt = 0.5, 1.05, 1e-3
    mpc = FootstepMPC(5, T, z0, d, weights=weights)
    com, vel, stance = np.array(com, float), np.array(vel, float), np.array(stance, float)
    steps, history = [stance.copy()], []
    plan = None
    for k in range(int(seconds / dt)):
        if plan is None or k % replan_every == 0 or in_step >= T - dt - 1e-9:
            plan = mpc.plan(com, vel, stance, T - in_step, left, np.array(v_ref))
        vel = vel + acceleration(com, stance, z0) * dt
        com = com + vel * dt
        in_step += dt
        if in_step >= T - 1e-9:
            stance, left, in_step = plan.footsteps[0].copy(), not left, 0.0
            steps.append(stance.copy())
        history.append((k * dt, *com))
    return np.array(history), np.array(steps), vel


@pytest.mark.parametrize("v_ref", [(0.0, 0.0), (0.3, 0.0), (-0.2, 0.0), (0.0, 0.1)])
def test_mpc_reaches_v_ref_and_keeps_the_feet_apart(v_ref: tuple[float, float]) -> None:
    history, steps, _ = _simulate(v_ref)
    half = history[len(history) // 2 :]
    mean_velocity = (half[-1, 1:] - half[0, 1:]) / (half[-1, 0] - half[0, 0])
    np.testing.assert_allclose(mean_velocity, v_ref, atol=0.01)
    gaps = np.diff(steps[:, 1])
    assert np.all(np.abs(gaps[1:]) >= 0.15 - 1e-6), "feet closer than the minimum width"
    assert np.all(np.sign(gaps[1:]) != np.sign(gaps[:-1])), "feet crossed (the gap must alternate sides)"


def test_mpc_recovers_from_a_lateral_velocity_kick() -> None:
    """A sideways velocity away from the stance foot (a push): a wide step catches it, then the
    gait returns to its normal width. (A kick whose divergent component would land beyond the
    widest step plus the no-crossing rule is not capturable by any footstep plan.)"""
    _, steps, vel = _simulate(
        (0.0, 0.0), seconds=6.0, com=(0.0, 0.05), vel=(0.0, -0.15), stance=(0.0, 0.1), in_step=0.0
    )
    gaps = np.abs(np.diff(np.array(steps)[:, 1]))
    assert gaps[0] > 0.35, "the first step is a wide, catching step"
    assert np.all(np.abs(gaps[-4:] - gaps[-1]) < 0.02) and gaps[-1] < 0.3, "back to a regular gait"
    assert abs(vel[1]) < 0.5


def _limp(weights: FootstepWeights) -> np.ndarray:
    """|L[k+1] - L[k]| of the step lengths after the periodic 0.3 m/s gait is kicked forward at
    a touchdown (0.05 m/s): the limp that follows, step by step."""
    T, z0, v = 0.5, 1.05, 0.3
    tau = math.sqrt(z0 / GRAVITY)
    ch, sh = math.cosh(T / tau), math.sinh(T / tau)
    boundary_x = v * T * (1 + ch) / (2 * tau * sh)  # the periodic gait's velocity at touchdown
    boundary_y = 0.125 * (ch - 1) / (tau * sh)
    _, steps, _ = _simulate(
        (v, 0.0),
        seconds=10.0,
        com=(-v * T / 2, 0.0),
        vel=(boundary_x + 0.05, -boundary_y),
        stance=(0.0, -0.125),
        left=False,
        in_step=0.0,
        weights=weights,
    )
    return np.abs(np.diff(np.diff(steps[:, 0])))


def test_mpc_damps_a_limp() -> None:
    """The average-velocity cost alone leaves limping gaits (step lengths alternating about
    vT, each step's average velocity exact) nearly undamped; the touchdown-velocity term
    (``boundary_velocity``) removes a limp within a few strides. The 0.055 rad slope run limped
    from the start without it and fell at 20.9 s (docs/controller.md)."""
    damped, paper = _limp(FootstepWeights()), _limp(FootstepWeights(boundary_velocity=(0.0, 0.0)))
    assert damped[0] > 0.05 and paper[0] > 0.05, "the kick starts a limp"
    assert damped[8:].max() < 0.005, damped.round(3)
    assert paper[8:12].max() > 0.03, paper.round(3)  # without it, still limping 4 strides on


def test_mpc_pins_the_next_step_when_asked() -> None:
    mpc = FootstepMPC(5, 0.5, 1.05, 0.25)
    pinned = np.array([0.12, -0.17])
    plan = mpc.plan(
        np.array([0.0, 0.0]),
        np.array([0.2, 0.1]),
        np.array([0.0, 0.1]),
        0.05,
        True,
        np.array([0.3, 0.0]),
        fixed_next=pinned,
    )
    np.testing.assert_allclose(plan.footsteps[0], pinned, atol=1e-4)


def test_mpc_that_fails_after_a_touchdown_plans_the_last_plan_one_step_on() -> None:
    """A solve that fails right after the stance switched falls back to the last plan shifted
    by one step (its P[2] becomes P[1]), never to a P[1] on the new stance foot (at 0.6 m/s
    OSQP's false infeasibility did that for a whole step and the swing foot stepped onto the
    stance foot)."""
    from walkctl.control.qp import QPResult, QPStatus

    mpc = FootstepMPC(5, 0.5, 1.05, 0.25, closed_form=False)  # every plan from the solver
    before = mpc.plan(
        np.array([0.0, 0.0]), np.array([0.3, -0.1]), np.array([0.0, 0.1]), 0.01, True, np.array([0.3, 0.0])
    )
    mpc._solver.solve = lambda: QPResult(QPStatus.PRIMAL_INFEASIBLE, "primal infeasible", 400, None)
    new_stance = before.footsteps[0]
    after = mpc.plan(np.array([0.003, 0.0]), np.array([0.3, 0.1]), new_stance, 0.5, False, np.array([0.3, 0.0]))
    assert not after.solved
    np.testing.assert_allclose(after.footsteps[:-1], before.footsteps[1:])
    assert np.linalg.norm(after.footsteps[0] - new_stance) > 0.1


@pytest.mark.parametrize("pin", [False, True])
def test_the_closed_form_plans_the_qps_optimum_and_leaves_binding_ticks_to_the_solver(pin: bool) -> None:
    """On random states (some far enough off the gait that a reach or width row binds) the
    closed-form MPC plans what the exact QP solver (DAQP) plans, to rounding: from its closed
    form where no reach row binds, from the solver where one does."""
    exact = FootstepMPC(5, 0.5, 1.05, 0.25, solver="daqp", closed_form=False)
    closed = FootstepMPC(5, 0.5, 1.05, 0.25, solver="daqp", closed_form=True)
    rng = np.random.default_rng(3)
    worst, binding, trials = {True: 0.0, False: 0.0}, 0, 300
    for i in range(trials):
        left = bool(i % 2)
        stance = np.array([rng.normal(0.0, 0.05), 0.1 if left else -0.1])
        com, velocity = rng.normal(0.0, 0.05, 2), rng.normal([0.3, 0.0], [0.4, 0.3])
        args = (com, velocity, stance, rng.uniform(0.0, 0.5), left, np.array([rng.uniform(-0.3, 0.6), 0.0]))
        fixed = exact.plan(*args).footsteps[0] + rng.normal(0.0, 0.02, 2) if pin else None  # near the plan
        before = closed.closed_form_plans
        a, b = closed.plan(*args, fixed_next=fixed), exact.plan(*args, fixed_next=fixed)
        assert a.solved and b.solved
        from_closed_form = closed.closed_form_plans > before
        binding += not from_closed_form
        difference = max(np.abs(a.footsteps - b.footsteps).max(), np.abs(a.predicted_com - b.predicted_com).max())
        worst[from_closed_form] = max(worst[from_closed_form], difference)
        if pin and from_closed_form:
            assert np.array_equal(a.footsteps[0], fixed)  # the pin itself, not to rounding
    # the closed form to rounding; where a row binds, DAQP from two warm starts (its path differs)
    assert worst[True] < 1e-12 and worst[False] < 1e-8, worst
    assert 0.05 * trials < binding < 0.95 * trials, binding  # both paths taken


def test_a_plan_says_where_it_came_from_and_osqp_gives_up_on_a_catching_step() -> None:
    """``FootstepPlan.source``. The state is a catching step's first tick, logged from a walk
    pushed sideways (59.38 N for 0.5 s, the suite's row to the right): the default OSQP
    footstep QP (400 iterations) ends there with a spurious verdict, primal infeasible
    (inaccurate), though the QP is feasible (DAQP solves it). The MPC then holds its last
    plan (bitwise) or, with none yet, plans the footsteps at P_des; out of iterations it plans
    the solver's last iterate."""
    com = np.array([2.23767139041236, -0.10646419710543298])
    velocity = np.array([0.5713803254215547, -0.07364720627776108])
    stance = np.array([2.398010233690436, -0.004284734073487481])
    v_command = np.array([0.4736109486504685, 0.14259107464472254])  # the speed regulator's
    catching = (com, velocity, stance, 0.5, True, v_command)
    calm = (np.zeros(2), np.array([0.3, -0.1]), np.array([0.0, 0.1]), 0.3, True, np.array([0.4, 0.0]))
    mpc = FootstepMPC(5, 0.5, 1.05, 0.25)
    first = mpc.plan(*calm)
    assert first.source == "solved" and first.solved
    held = mpc.plan(*catching)  # the same stance: no shift
    assert held.source == "held" and not held.solved and np.array_equal(held.footsteps, first.footsteps)
    fresh = FootstepMPC(5, 0.5, 1.05, 0.25).plan(*catching)
    p_des = stance + np.outer(0.5 * np.arange(1, 6), v_command) + np.outer(np.arange(1, 6) % 2, [0.0, -0.25])
    assert fresh.source == "desired" and np.allclose(fresh.footsteps, p_des, atol=1e-12)
    exact = FootstepMPC(5, 0.5, 1.05, 0.25, solver="daqp").plan(*catching)
    assert exact.source == "solved" and exact.solved
    assert np.linalg.norm(exact.footsteps[0] - stance) > 0.1  # a real step, not the stance foot
    short = FootstepMPC(5, 0.5, 1.05, 0.25, settings=QPSettings(max_iter=10, polish=False)).plan(*catching)
    assert short.source == "unconverged" and not short.solved and np.isfinite(short.footsteps).all()


def test_swing_arc_starts_and_ends_at_rest_at_the_right_places() -> None:
    start, target = np.array([0.0, -0.1, 0.0]), np.array([0.3, -0.12, -0.005])
    arc = SwingArc(start.copy(), target.copy(), 0.5, 0.07)
    p0, v0, _ = arc.reference(0.0)
    p1, v1, _ = arc.reference(0.5)
    np.testing.assert_allclose(p0, start, atol=1e-12)
    np.testing.assert_allclose(p1, target, atol=1e-12)
    np.testing.assert_allclose(v0, 0.0, atol=1e-12)
    np.testing.assert_allclose(v1, 0.0, atol=1e-12)
    apex = max(arc.reference(t)[0][2] for t in np.linspace(0, 0.5, 101))
    assert apex == pytest.approx(0.07, abs=0.01)
    # velocity and acceleration are the derivatives of the position
    h = 1e-5
    for t in (0.1, 0.25, 0.37):
        pm, pp = arc.reference(t - h)[0], arc.reference(t + h)[0]
        np.testing.assert_allclose(arc.reference(t)[1], (pp - pm) / (2 * h), atol=1e-5)
        vm, vp = arc.reference(t - h)[1], arc.reference(t + h)[1]
        np.testing.assert_allclose(arc.reference(t)[2], (vp - vm) / (2 * h), atol=1e-3)


def test_the_displayed_arc_is_the_reference_s_positions_bitwise() -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        arc = SwingArc(rng.normal(size=3), rng.normal(size=3), rng.uniform(0.3, 1.0), rng.uniform(0.02, 0.2))
        arc.planar_share = rng.uniform(0.5, 1.0)
        reference = np.array([arc.reference(t)[0] for t in np.linspace(0.0, arc.duration, 24)])
        assert np.array_equal(arc.points(), reference)


def test_retargeting_moves_the_reference_continuously() -> None:
    arc = SwingArc(np.zeros(3), np.array([0.3, 0.0, 0.0]), 0.5, 0.07)
    before = arc.reference(0.2)[0]
    arc.target_in_world[:2] += [0.01, 0.01]
    after = arc.reference(0.2)[0]
    assert np.linalg.norm(after - before) < 0.02
    np.testing.assert_allclose(arc.reference(0.0)[0], 0.0, atol=1e-12)  # lift-off point unchanged


def test_gait_is_fixed_period_alternating_with_a_half_first_step() -> None:
    gait = Gait(0.5)
    assert gait.phase(0.1).mode is Mode.STAND and gait.phase(1.0).mode is Mode.SHIFT
    first = gait.phase(gait.walk_start + 0.1)
    assert first.stance == "left" and first.step == 0 and first.remaining == pytest.approx(0.15)
    stances = [gait.phase(gait.walk_start + 0.25 + 0.5 * k + 0.01).stance for k in range(6)]
    assert stances == ["right", "left"] * 3


def test_speed_regulator_removes_a_steady_bias() -> None:
    reg = SpeedRegulator(np.array([0.4, 0.0]))
    measured = np.zeros(2)
    for _ in range(60):  # a plant that walks at 80 % of its command
        measured = 0.8 * reg.command
        reg.update(0.0, np.zeros(2), measured, 0.5)
    np.testing.assert_allclose(0.8 * reg.command, [0.4, 0.0], atol=0.01)


def test_step_clock_is_the_fixed_gait_until_a_step_is_retimed() -> None:
    """Step timing adaptation's clock: the fixed-period gait's phases while no duration is
    changed; a shortened step ends at its new duration and the next one starts then, nominal."""
    gait = Gait(0.5, 0.5, 1.0, "left")
    clock = StepClock(gait)
    for t in np.arange(0.0, 3.0, 0.001):
        fixed, clocked = gait.phase(t), clock.phase(t)
        assert (fixed.mode, fixed.step, fixed.stance) == (clocked.mode, clocked.step, clocked.stance)
        assert clocked.time_in_mode == pytest.approx(fixed.time_in_mode, abs=1e-9)
        assert clocked.remaining == pytest.approx(fixed.remaining, abs=1e-9)
    step, start = clock.index, clock.start
    clock.set_duration(0.3)
    assert clock.phase(start + 0.299).step == step
    after = clock.phase(start + 0.3005)
    assert after.step == step + 1 and after.time_in_mode == pytest.approx(0.0005, abs=1e-9)
    assert after.remaining == pytest.approx(0.5 - 0.0005, abs=1e-9)


def _periodic_dcm(T: float, d: float, v: float, elapsed: float) -> np.ndarray:
    """The DCM of the periodic LIPM gait (step v T forward, width d) ``elapsed`` into a left
    stance at the origin, heading +x."""
    omega = math.sqrt(GRAVITY / 1.05)
    e = math.exp(omega * T)
    # at touchdown the DCM is b = [vT/(e-1), +d/(1+e)] from the new (right) foot at [vT, -d],
    # and xi(T) = xi(0) e^{omega T} about the stance foot at the origin
    end = np.array([v * T, -d]) + np.array([v * T / (e - 1.0), d / (1.0 + e)])
    start = end / e
    return start * math.exp(omega * elapsed)


def test_step_timer_keeps_the_period_on_the_orbit_and_steps_sooner_after_a_push() -> None:
    """On the periodic gait's DCM the step keeps its nominal duration; with the DCM pushed
    outward past the widest step, or far forward, the step ends sooner; pushed back towards
    the stance foot it lasts longer. Never outside [min, max] x nominal."""
    params = StepTimingParams(enabled=True)
    timer = StepTimer(params, FootstepLimits(), 1.05, 0.25)
    T, d, v = 0.5, 0.25, 0.3
    for elapsed in (0.1, 0.2, 0.3):
        dcm = _periodic_dcm(T, d, v, elapsed)
        duration = timer.duration(dcm, np.zeros(2), 0.0, elapsed, T, False, np.array([v, 0.0]))
        assert duration == pytest.approx(T, abs=1e-3)
    dcm = _periodic_dcm(T, d, v, 0.1)
    outward = timer.duration(dcm + [0.0, -0.15], np.zeros(2), 0.0, 0.1, T, False, np.array([v, 0.0]))
    forward = timer.duration(dcm + [0.2, 0.0], np.zeros(2), 0.0, 0.1, T, False, np.array([v, 0.0]))
    inward = timer.duration(dcm + [0.0, 0.05], np.zeros(2), 0.0, 0.1, T, False, np.array([v, 0.0]))
    assert params.min_fraction * T - 1e-9 <= outward < 0.45 and forward < 0.45, (outward, forward)
    assert 0.5 < inward <= params.max_fraction * T + 1e-9, inward
    # turning the frame turns the answer with it
    yaw = 0.7
    turned = timer.duration(rotate_xy(yaw, dcm + [0.2, 0.0]), np.zeros(2), yaw, 0.1, T, False, np.array([v, 0.0]))
    assert turned == pytest.approx(forward, abs=1e-9)
    # too late to change: no answer
    assert timer.duration(dcm, np.zeros(2), 0.0, params.max_fraction * T, T, False, np.array([v, 0.0])) is None
