"""Turning and command schedules: the schedule's ramps, the heading-first footstep MPC's
geometry, the experiment file's checks, and a turn in place closed-loop."""

from __future__ import annotations

import math

import numpy as np
import pytest

import walkctl
from walkctl.control.commands import CommandSchedule
from walkctl.control.footsteps import FootstepMPC, TurningFootstepMPC
from walkctl.control.params import Command, FootstepLimits, MpcParams
from walkctl.robot.model import FOOT_LENGTH

T, Z0, D = 0.5, 1.05, 0.25


def _rotation(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


# --- the schedule -------------------------------------------------------------------------------


def test_schedule_ramps_each_change_and_keeps_omitted_fields() -> None:
    commands = (Command(0.0, v_ref=(0.3, 0.0)), Command(10.0, yaw_rate=0.4), Command(20.0, v_ref=(0.0, 0.1)))
    schedule = CommandSchedule((0.0, 0.0), 0.0, commands, walk_start=1.5, v_rate=0.25, yaw_rate_rate=0.5)
    assert schedule.turns
    assert schedule.at(1.0) == (pytest.approx([0.0, 0.0]), 0.0)  # standing: no command
    v, w = schedule.at(1.5 + 0.6)  # 0.6 s into the ramp from rest: 0.15 m/s
    np.testing.assert_allclose(v, [0.15, 0.0])
    assert w == 0.0
    v, w = schedule.at(10.4)  # the yaw rate ramps at 0.5 rad/s^2, the velocity kept
    np.testing.assert_allclose(v, [0.3, 0.0])
    assert w == pytest.approx(0.2)
    v, w = schedule.at(19.9)
    assert w == pytest.approx(0.4)
    v, w = schedule.at(20.4)  # the largest change (0.3 on x) over 1.2 s: both axes 1/3 of the way
    np.testing.assert_allclose(v, [0.3 - 0.1, 0.1 / 3])
    assert w == pytest.approx(0.4)  # omitted: kept
    v, _ = schedule.at(30.0)
    np.testing.assert_allclose(v, [0.0, 0.1])


def test_schedule_entries_before_the_walk_take_effect_when_it_starts() -> None:
    schedule = CommandSchedule((0.2, 0.0), 0.0, (Command(0.0, v_ref=(0.4, 0.0)),), 1.5, 0.25, 0.5)
    assert not schedule.turns
    np.testing.assert_allclose(schedule.at(1.5 + 0.8)[0], [0.2, 0.0])  # ramping to 0.4 from rest
    np.testing.assert_allclose(schedule.at(5.0)[0], [0.4, 0.0])


# --- the heading-first footstep MPC ------------------------------------------------------------


def _state(yaw: float, left: bool = True):
    """A walking state (straight, along +x) rotated by ``yaw`` about the origin."""
    R = _rotation(yaw)
    com, vel = np.array([0.05, 0.04]), np.array([0.32, -0.05])
    stance = np.array([0.0, 0.09 if left else -0.09])
    return R @ com, R @ vel, R @ stance


def test_turning_mpc_without_a_turn_plans_the_straight_walk() -> None:
    straight, turning = FootstepMPC(5, T, Z0, D), TurningFootstepMPC(5, T, Z0, D, foot_length=FOOT_LENGTH)
    settings = MpcParams().qp
    straight.settings = turning.settings = type(settings)(eps_abs=1e-9, eps_rel=1e-9, max_iter=20000)
    com, vel, stance = _state(0.0)
    a = straight.plan(com, vel, stance, 0.3, True, np.array([0.3, 0.0]))
    b, yaws = turning.plan_turning(com, vel, stance, 0.0, 0.3, True, np.array([0.3, 0.0]), 0.0, 0.0)
    np.testing.assert_allclose(b.footsteps, a.footsteps, atol=1e-5)
    np.testing.assert_allclose(yaws, 0.0)


@pytest.mark.parametrize("yaw", [0.7, -2.0, math.pi])
def test_turning_mpc_is_the_same_plan_in_a_rotated_frame(yaw: float) -> None:
    """The LIPM and the cost are isotropic: a rotated state with the heading rotated alike gives
    the rotated plan (reach rows in the feet's own frames)."""
    settings = type(MpcParams().qp)(eps_abs=1e-9, eps_rel=1e-9, max_iter=20000)
    plans = []
    for heading in (0.0, yaw):
        mpc = TurningFootstepMPC(5, T, Z0, D, settings=settings, foot_length=FOOT_LENGTH)
        com, vel, stance = _state(heading)
        plan, yaws = mpc.plan_turning(com, vel, stance, heading, 0.3, True, np.array([0.3, 0.1]), heading, 0.2)
        plans.append((plan.footsteps, yaws))
    (p0, y0), (p1, y1) = plans
    np.testing.assert_allclose(p1, p0 @ _rotation(yaw).T, atol=1e-5)
    np.testing.assert_allclose(y1 - y0, yaw)


def test_turning_in_place_turns_the_feet_about_the_point_between_them() -> None:
    """Zero velocity, 0.5 rad/s: the footsteps' yaws advance omega T a step and, in the previous
    foot's frame, every step keeps the (widened) lateral gap and stays within reach."""
    limits = FootstepLimits()
    mpc = TurningFootstepMPC(5, T, Z0, D, limits=limits, foot_length=FOOT_LENGTH)
    apex = D / 2 / math.cosh(T / 2 / math.sqrt(Z0 / 9.81))
    com, vel, stance = np.array([0.0, 0.125 - apex]), np.zeros(2), np.array([0.0, 0.125])
    omega, remaining = 0.5, T / 2
    plan, yaws = mpc.plan_turning(com, vel, stance, 0.0, remaining, True, np.zeros(2), 0.0, omega)
    expected = omega * (remaining + T * np.arange(5))
    np.testing.assert_allclose(yaws, expected)
    previous_xy, previous_yaw = stance, 0.0
    for i, (xy, yaw) in enumerate(zip(plan.footsteps, yaws, strict=True)):
        local = _rotation(previous_yaw).T @ (xy - previous_xy)
        side = -1.0 if i % 2 == 0 else 1.0  # right, left, right, ... after a left stance
        gap = side * local[1]
        assert gap >= limits.min_width + FOOT_LENGTH / 2 * abs(math.sin(yaw - previous_yaw)) - 1e-4
        assert -limits.backward - 1e-4 <= local[0] <= limits.forward + 1e-4
        previous_xy, previous_yaw = xy, yaw
    # the pairs' centres stay near the start's: the feet circle the point between them (within
    # 5 cm: the widened gaps and the LIPM's sway move them a little)
    centres = (plan.footsteps[:-1] + plan.footsteps[1:]) / 2
    assert np.max(np.linalg.norm(centres - (stance + [0.0, -D / 2]), axis=1)) < 0.05


def test_turning_mpc_clips_the_turn_per_step() -> None:
    mpc = TurningFootstepMPC(5, T, Z0, D, foot_length=FOOT_LENGTH)
    com, vel, stance = _state(0.0)
    _, yaws = mpc.plan_turning(com, vel, stance, 0.0, 0.2, True, np.zeros(2), 0.0, 3.0)
    np.testing.assert_allclose(np.diff(yaws), FootstepLimits().max_turn)


# --- the experiment file -----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("override", "message"),
    [
        ("controller.commands=[{at: 10, v_ref: [0.3, 0]}, {at: 5, yaw_rate: 0.3}]", "controller.commands.1.at"),
        ("controller.commands=[{at: 200, v_ref: [0.3, 0]}]", "controller.commands.0.at"),
        ("controller.yaw_rate=3", "controller.yaw_rate"),
        ("controller.commands=[{at: 1, yaw: 0.2}]", "controller.commands.0.yaw: unknown field"),
    ],
)
def test_bad_commands_are_refused_at_their_field(override: str, message: str) -> None:
    with pytest.raises(walkctl.ConfigError, match=message.replace(".", r"\.")):
        walkctl.load_experiment("walk", overrides=[override])


def test_stand_mode_refuses_a_turn() -> None:
    with pytest.raises(walkctl.ConfigError, match="does not walk"):
        walkctl.load_experiment("stand", overrides=["controller.yaw_rate=0.2"])


def test_commands_reach_the_controller_parameters() -> None:
    exp = walkctl.load_experiment(
        "walk", overrides=["controller.commands=[{at: 0, v_ref: [0.2, 0]}, {at: 20, yaw_rate: 0.3}]"]
    )
    params = exp.controller.to_params()
    assert params.commands == (Command(0.0, (0.2, 0.0), None), Command(20.0, None, 0.3))


# --- closed loop -------------------------------------------------------------------------------


def test_turns_in_place_at_the_commanded_rate() -> None:
    """Stepping in place at 0.5 rad/s for 8 s: no fall, the pelvis turns at the command (the
    last half's mean within 0.05 rad/s) and stays where it was (within 0.15 m)."""
    exp = walkctl.load_experiment(
        "stepping", overrides=["duration=8", "controller.yaw_rate=0.5", "output.recording=none.rrd"]
    )
    summary = walkctl.run_experiment(exp, recording=None)
    assert not summary["fell"]
    metrics = summary["metrics"]
    assert metrics["mean_yaw_rate_rad_s"] == pytest.approx(0.5, abs=0.05)
    assert abs(metrics["mean_forward_velocity_m_s"]) < 0.05
    assert np.hypot(*summary["distance"]) < 0.15
    assert metrics["yaw_error_max_deg"] < 15.0


def test_turning_mpc_plans_the_same_steps_with_daqp() -> None:
    """The per-tick matrix update reaches DAQP as it reaches OSQP (three ticks, moving heading)."""
    settings = type(MpcParams().qp)(eps_abs=1e-9, eps_rel=1e-9, max_iter=20000)
    plans = []
    for solver in ("osqp", "daqp"):
        mpc = TurningFootstepMPC(
            5, T, Z0, D, settings=settings, solver=solver, closed_form=False, foot_length=FOOT_LENGTH
        )
        com, vel, stance = _state(0.1)
        for k in range(3):
            plan, _ = mpc.plan_turning(
                com, vel, stance, 0.1, 0.3 - 0.01 * k, True, np.array([0.3, 0.1]), 0.2 + 0.005 * k, 0.3
            )
        plans.append(plan.footsteps)
    np.testing.assert_allclose(plans[1], plans[0], atol=1e-7)


@pytest.mark.parametrize("pin", [False, True])
def test_turning_mpc_in_closed_form_plans_the_qps_optimum(pin: bool) -> None:
    """On random turning states (some with a reach row binding in the turned feet's frames) the
    closed form, with the solver where a row binds, plans what the exact QP solver plans."""
    exact = TurningFootstepMPC(5, T, Z0, D, solver="daqp", closed_form=False, foot_length=FOOT_LENGTH)
    closed = TurningFootstepMPC(5, T, Z0, D, solver="daqp", closed_form=True, foot_length=FOOT_LENGTH)
    rng = np.random.default_rng(5)
    worst, binding, trials = {True: 0.0, False: 0.0}, 0, 300
    for i in range(trials):
        heading, left = rng.uniform(-math.pi, math.pi), bool(i % 2)
        com, vel, stance = _state(heading)
        vel = vel + rng.normal(0.0, 0.3, 2)
        args = (com, vel, stance, heading, rng.uniform(0.0, 0.5), left, np.array([rng.uniform(-0.2, 0.5), 0.0]))
        turn = (heading, rng.uniform(-0.6, 0.6))
        fixed = exact.plan_turning(*args, *turn)[0].footsteps[0] + rng.normal(0.0, 0.02, 2) if pin else None
        before = closed.closed_form_plans
        (a, yaws_a), (b, yaws_b) = (
            closed.plan_turning(*args, *turn, fixed_next=fixed),
            exact.plan_turning(*args, *turn, fixed_next=fixed),
        )
        assert a.solved and b.solved and np.array_equal(yaws_a, yaws_b)
        from_closed_form = closed.closed_form_plans > before
        binding += not from_closed_form
        difference = max(np.abs(a.footsteps - b.footsteps).max(), np.abs(a.predicted_com - b.predicted_com).max())
        worst[from_closed_form] = max(worst[from_closed_form], difference)
    # the closed form to rounding; where a row binds, DAQP from two warm starts (its path differs)
    assert worst[True] < 1e-12 and worst[False] < 1e-8, worst
    assert 0.05 * trials < binding < 0.95 * trials, binding  # both paths taken
