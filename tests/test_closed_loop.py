"""Short closed-loop runs that assert real outcomes (the robot on its own torques in PyBullet)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

from walkctl import Session, load_experiment, run_experiment

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = ROOT / "experiments"


def walkctl_joint_names() -> list[str]:
    from walkctl.robot.model import RobotModel, urdf_path

    return list(RobotModel(urdf_path()).joint_names)


def test_run_stand_writes_the_summary_and_the_recording(tmp_path: Path) -> None:
    rrd, summary = tmp_path / "stand.rrd", tmp_path / "stand.json"
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "walkctl",
            "run",
            "experiments/stand.yaml",
            "--duration",
            "2",
            "--output",
            str(rrd),
            "--summary",
            str(summary),
            "--quiet",
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    data = json.loads(summary.read_text())
    for key in (
        "experiment",
        "fell",
        "fall_time",
        "fall_reason",
        "sim_time",
        "wall_time",
        "real_time_factor",
        "distance",
        "mean_velocity",
        "steps_taken",
        "max_torque_ratio",
        "tick_ms",
        "mpc_ms",
        "wbc_ms",
        "qp_failures",
        "recording",
    ):
        assert key in data
    assert data["fell"] is False and data["sim_time"] == pytest.approx(2.0)
    assert set(data["tick_ms"]) == {"mean", "p50", "p99"} and data["qp_failures"] == 0
    assert 0 < data["max_torque_ratio"] <= 1.0
    assert data["max_torque_joint"] in walkctl_joint_names()  # where the largest ratio was reached
    rows: dict[str, int] = {}
    for chunk in RrdReader(str(rrd)).stream():
        if not chunk.is_static:
            rows[chunk.entity_path] = rows.get(chunk.entity_path, 0) + chunk.num_rows
    assert rows["/plots/com_velocity/x"] == 2000
    assert rows["/plots/torque/l_leg_kny"] == 2000
    assert "/world/com" in rows and any(p.startswith("/world/robot") for p in rows)


def _run(name: str, *overrides: str, duration: float | None = None) -> dict:
    exp = load_experiment(EXPERIMENTS / f"{name}.yaml", [*overrides, *([f"duration={duration}"] if duration else [])])
    return run_experiment(exp, recording=None)


def test_stand_yields_to_a_50n_push_and_recovers() -> None:
    """Fig. 2: a constant 50 N push on the pelvis; the robot stays up (no fall, no QP failure)."""
    summary = _run(
        "stand_push",
        "perturbations.pushes=[{start: 0.5, duration: 2.0, force: [50, 0, 0], link: pelvis}]",
        duration=3.5,
    )
    assert not summary["fell"] and summary["qp_failures"] == 0


def test_a_large_push_topples_the_robot_and_the_fall_is_reported() -> None:
    summary = _run(
        "stand", "perturbations.pushes=[{start: 0.2, duration: 1.0, force: [0, 600, 0], link: utorso}]", duration=3.0
    )
    assert summary["fell"] and 0.2 < summary["fall_time"] < 3.0 and summary["fall_reason"]


@pytest.mark.slow
def test_walks_forward_at_0_3_m_s() -> None:
    summary = _run("walk", "controller.v_ref=[0.3,0]", duration=10.0)
    assert not summary["fell"], summary["fall_reason"]
    assert summary["steps_taken"] >= 15
    assert summary["distance"][0] > 1.5  # 1.5 s of start-up, then ~0.3 m/s
    assert abs(summary["distance"][1]) < 0.3
    assert summary["max_torque_ratio"] <= 1.0
    assert np.isfinite(summary["tick_ms"]["mean"])
    # on a calm walk every footstep plan is the footstep QP's solution
    assert summary["mpc_unconverged_ticks"] == 0 and summary["mpc_held_ticks"] == 0


def test_the_experiment_chooses_the_robot_model(tmp_path: Path, monkeypatch) -> None:
    """robot.model selects the URDF that the simulator and the controller load."""
    import shutil

    import walkctl.resources as resources
    import walkctl.robot.model as model_module

    shutil.copy(ROOT / "urdf" / "atlas_v3.urdf", tmp_path / "atlas_copy.urdf")
    monkeypatch.setattr(resources, "urdf_dir", lambda: tmp_path)
    loaded = []
    original = model_module.RobotModel.__init__

    def spy(self, path=None):
        loaded.append(Path(path).name if path is not None else None)
        original(self, path)

    monkeypatch.setattr(model_module.RobotModel, "__init__", spy)
    _run("stand", "robot.model=atlas_copy", duration=0.05)
    assert loaded[0] == "atlas_copy.urdf"


@pytest.mark.slow
def test_steps_in_place_with_the_paper_s_link_length_error() -> None:
    """Table II: the simulated left thigh 10 cm longer and shank 10 cm shorter than the model.
    With both feet held rigidly while standing (``stand_contact_damping`` 0) the model's left
    sole, centimetres from the real one, makes the two contacts fight and the robot fell at
    0.53 s; here it stands, shifts its weight and steps in place."""
    summary = _run("model_error", "robot.added_mass={}", "robot.link_length={l_uleg: 0.1, l_lleg: -0.1}", duration=8.0)
    assert not summary["fell"], summary["fall_reason"]
    assert summary["steps_taken"] >= 12
    assert np.linalg.norm(summary["distance"]) < 0.3
    assert summary["max_torque_ratio"] <= 1.0


@pytest.mark.slow
def test_walks_up_a_constant_slope_with_the_feet_flat_on_it() -> None:
    """The swing foot lands on the ground's plane (its own last footprint's), not level: 0.06 rad
    (3.4 deg) up.
    With the feet held level (the code before ground-following) the robot fell on 0.02 rad.
    This run sits near an edge that the CoM height gain and the QP's conditioning move (on
    2026-12-17's AMD EPYC: with the CoM height kp 30 it fell at 3.85 s, OSQP out of iterations,
    and walked with the internal-wrench term 1e-4; with today's kp 60 it walks with the defaults,
    31 QP failures, 3.32 m, and falls with the term; with kp 45 it falls; docs/results.md)."""
    summary = _run(
        "walk",
        "controller.v_ref=[0.3,0]",
        "world.terrain={kind: slope, start: 0.3, increment: 0.06, every: 100.0, max: 0.06}",
        duration=12.0,
    )
    assert not summary["fell"], summary["fall_reason"]
    assert summary["distance"][0] > 2.3
    assert summary["max_torque_ratio"] <= 1.0


@pytest.mark.slow
def test_walks_over_unperceived_rough_terrain() -> None:
    """Fig. 5's ground (0.088 m max - min; runs up to 33 s share one terrain): the swing foot
    lands on the plane of its own last footprint. On the stance sole's plane (``own_footprint``
    off, the code before) the robot fell at 18.7 s here; with it, it walks 33 s."""
    summary = _run("terrain", duration=21.0)
    assert not summary["fell"], summary["fall_reason"]
    assert summary["distance"][0] > 3.5
    assert summary["max_torque_ratio"] <= 1.0


@pytest.mark.slow
def test_step_timing_adaptation_steps_sooner_and_survives_a_push_the_fixed_period_does_not() -> None:
    """An 80 N, 0.5 s push to the right at 0.7 of the 4th step, walking at 0.4 m/s: with the
    paper's fixed period the robot falls; with step timing adaptation it steps sooner (a step
    well short of T) and walks on. (docs/controller.md, "Step timing adaptation".)"""
    push = (
        "perturbations.pushes=[{at_step: 4, phase: 0.7, duration: 0.5, magnitude: 80,"
        " direction_deg: 270, link: pelvis}]"
    )
    fixed = _run("walk", "controller.v_ref=[0.4,0]", push, duration=7.0)
    assert fixed["fell"], "the fixed period survives this push: the test no longer shows the adaptation"
    exp = load_experiment(
        EXPERIMENTS / "walk.yaml",
        ["controller.v_ref=[0.4,0]", "controller.mpc.step_timing.enabled=true", push, "duration=7.0"],
    )
    durations: dict[int, float] = {}
    with Session(exp, metrics=False) as session:
        clock = getattr(session.controller, "inner", session.controller).clock  # inside the state filter
        while session.ticks < 7000 and session.step(10):
            if clock.index >= 1:
                durations[clock.index] = clock.duration
        assert not session.fell, session.summary()["fall_reason"]
    done = [durations[i] for i in sorted(durations)[:-1]]  # the last step is unfinished
    assert min(done) < 0.45 and all(0.3 - 1e-9 <= d <= 0.7 + 1e-9 for d in done), done


def _early_touchdowns(
    experiment: str, *overrides: str, seconds: float
) -> tuple[list[tuple[int, float]], dict[int, float], dict]:
    """Walk with step timing on: the early touchdowns, as (step, time of the tick after the
    one that saw it) [s], when each step began [s], and the summary."""
    exp = load_experiment(EXPERIMENTS / f"{experiment}.yaml", ["controller.mpc.step_timing.enabled=true", *overrides])
    landed: list[tuple[int, float]] = []
    starts: dict[int, float] = {}
    with Session(exp, metrics=False) as session:
        walker = getattr(session.controller, "inner", session.controller)
        while session.ticks < int(seconds * 1000) and session.step(1):
            starts.setdefault(walker.clock.index, walker.clock.start)
            step = walker._step
            if step is not None and step.landed_early and (not landed or landed[-1][0] != step.index):
                landed.append((step.index, session.time))
        summary = session.summary()
    return landed, starts, summary


@pytest.mark.slow
def test_an_early_touchdown_ends_an_adapted_step_when_the_stance_sole_is_on_an_edge() -> None:
    """Step timing adaptation, early touchdowns (the swing sole held up by the ground late in
    the swing). With ``end_at_touchdown_tilt`` 0 every one begins the next step on the next
    tick, the landed foot its stance foot (rough terrain). With the default, on flat ground,
    where the stance sole stays flat, each step runs to its timed end. And the case the rule
    is for: 80 N at 45 deg from 0.7 of step 10 rolls the stance sole 8.8 deg onto its edge
    before the other foot lands; held as a second contact it slaps back and the robot falls,
    lifted at once it walks on (docs/controller.md, "Step timing adaptation")."""
    landed, starts, summary = _early_touchdowns(
        "terrain", "controller.mpc.step_timing.end_at_touchdown_tilt=0", seconds=6.0
    )
    assert not summary["fell"], summary["fall_reason"]
    assert len(landed) >= 2, "no early touchdowns: the test no longer checks the switch"
    for index, time_after in landed:
        assert abs(starts[index + 1] - time_after) < 1e-6, (index, time_after, starts.get(index + 1))
    landed, starts, summary = _early_touchdowns("walk", "controller.v_ref=[0.4,0]", seconds=5.0)
    assert landed and all(starts[i + 1] - t > 0.005 for i, t in landed if i + 1 in starts), landed
    push = (
        "perturbations.pushes=[{at_step: 10, phase: 0.7, duration: 0.5, magnitude: 80,"
        " direction_deg: 45, link: pelvis}]"
    )
    args = ("controller.v_ref=[0.4,0]", push)
    *_, held = _early_touchdowns("walk", *args, "controller.mpc.step_timing.end_at_touchdown_tilt=3.14", seconds=9.0)
    assert held["fell"], "holding the edge-rolled sole no longer topples the robot: the test shows nothing"
    landed, starts, lifted = _early_touchdowns("walk", *args, seconds=9.0)
    assert not lifted["fell"], lifted["fall_reason"]
    assert any(abs(starts[i + 1] - t) < 1e-6 for i, t in landed if i + 1 in starts), landed


@pytest.mark.slow
def test_a_known_latency_predicted_over_is_tolerated_where_the_paper_s_controller_falls() -> None:
    """Stepping in place with 20 ms of delay (twice the paper's 10.7 ms): the controller reading
    its observations as they come falls within 3 s; predicting them over the 20 ms with its own
    commanded accelerations (``controller.state_filter.latency``), it steps on."""
    delayed = ("perturbations.delay=0.02",)
    plain = _run("delay", *delayed, duration=4.0)
    assert plain["fell"] and plain["fall_time"] < 3.0, "the delay no longer topples the plain controller"
    predicted = _run("delay", *delayed, "controller.state_filter.latency=0.02", duration=4.0)
    assert not predicted["fell"], predicted["fall_reason"]
    assert predicted["steps_taken"] >= 4 and predicted["qp_failures"] == 0
    assert predicted["max_torque_ratio"] <= 1.0


@pytest.mark.slow
def test_settle_mean_references_survive_a_start_that_one_noisy_reading_topples() -> None:
    """Stepping in place with 2.875 deg of position noise (seed 2): with the standing references
    of the first tick (one raw reading) the legs chatter from the start and the robot falls in
    the weight shift; with their mean over the settle phase it steps on."""
    noisy = ("perturbations.noise.position_deg=2.875", "seed=2")
    first = _run("stepping", *noisy, "controller.gains.gait.references=first", duration=3.0)
    assert first["fell"] and first["fall_time"] < 2.0, "the first reading no longer topples the robot"
    averaged = _run("stepping", *noisy, "controller.gains.gait.references=settle_mean", duration=4.0)
    assert not averaged["fell"], averaged["fall_reason"]
    assert averaged["steps_taken"] >= 4 and averaged["qp_failures"] == 0
