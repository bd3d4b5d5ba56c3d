"""The Python API: walkctl.Session (built, stepped, summarised) and run_experiment."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import walkctl
from walkctl.experiment import ClosedLoop

ROOT = Path(__file__).resolve().parents[1]
WALL_CLOCK = ("wall_time", "real_time_factor", "tick_ms", "mpc_ms", "wbc_ms")


def _outcome(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in WALL_CLOCK}


def test_a_session_stepped_in_pieces_is_the_run_of_run_experiment() -> None:
    """The loop state carries over between step() calls: pieces of 123 ticks give bitwise the
    summary of one run over the whole duration."""
    exp = walkctl.load_experiment("stand", overrides=["duration=0.6"])
    whole = walkctl.run_experiment(exp, recording=None)
    with walkctl.Session(exp) as session:
        assert session.time == 0.0 and session.ticks == 0 and not session.fell
        done = 0
        while done < 600:
            done += session.step(min(123, 600 - done))
        assert session.time == pytest.approx(0.6) and session.ticks == 600
        pieces = session.summary()
    assert _outcome(pieces) == _outcome(whole)
    assert set(pieces) == set(whole) and pieces["recording"] is None


def test_a_session_push_topples_the_robot_and_stepping_stops_at_the_fall() -> None:
    exp = walkctl.load_experiment("stand", overrides=["duration=3"])
    with walkctl.Session(exp) as session:
        session.step(100)
        session.push([0.0, 600.0, 0.0], duration=1.0, link="utorso")  # from now (0.1 s)
        ran = session.step(3000)
        assert session.fell and ran < 3000
        assert session.step(10) == 0  # nothing more once fallen
        summary = session.summary()
    assert summary["fell"] and 0.1 < summary["fall_time"] < 3.0 and summary["fall_reason"]
    with pytest.raises(walkctl.WalkctlError, match="closed"):
        session.step(1)


def test_a_push_on_an_unknown_link_is_refused() -> None:
    exp = walkctl.load_experiment("stand", overrides=["duration=1"])
    with walkctl.Session(exp) as session, pytest.raises(walkctl.WalkctlError, match="no link 'nose'"):
        session.push([10.0, 0.0, 0.0], duration=0.1, link="nose")


def test_the_recorder_gets_every_tick_with_its_own_true_state(tmp_path: Path) -> None:
    """The sampler hands the recorder its samples in batches (session.Sampler): every tick still
    gets one, in tick order, the last partial batch included, with the CoM and CoM velocity of
    the true state that tick began from (bitwise, from a Pinocchio data of its own here)."""
    import pinocchio as pin

    from walkctl.robot.model import state_from_observation

    ticks = 250  # not a whole number of batches
    exp = walkctl.load_experiment("walk", overrides=[f"duration={ticks / 1000}"])
    samples: list = []
    expected: list = []
    with walkctl.Session(exp, recording=tmp_path / "walk.rrd", on_sample=samples.append) as session:
        model = session.model.model
        data = model.createData()
        for _ in range(ticks):
            q, v = state_from_observation(session.observation)
            pin.centerOfMass(model, data, q, v)
            expected.append((data.com[0].copy(), data.vcom[0].copy()))
            session.step(1)
        handed_before_close = len(samples)
    assert handed_before_close < ticks == len(samples)
    assert [s.time for s in samples] == sorted({s.time for s in samples})
    for sample, (com, vcom) in zip(samples, expected, strict=True):
        assert np.array_equal(sample.com_position_in_world, com)
        assert np.array_equal(sample.com_velocity_in_world, vcom)


def test_closed_loop_run_is_start_step_summary() -> None:
    assert {"start", "step", "summary", "run"} <= set(vars(ClosedLoop))


def test_import_walkctl_is_light_and_the_api_is_lazy() -> None:
    code = (
        "import sys, walkctl; assert 'pybullet' not in sys.modules and 'pydantic' not in sys.modules;"
        "walkctl.Session; walkctl.run_experiment; walkctl.load_experiment; walkctl.ConfigError;"
        "assert 'pybullet' not in sys.modules; print('ok')"
    )
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0 and result.stdout.strip() == "ok", result.stderr
    assert issubclass(walkctl.ConfigError, walkctl.WalkctlError)


def test_nothing_imports_the_cli() -> None:
    """cli -> session, never the other way: no module of walkctl/ or tests/ imports walkctl.cli."""
    offenders = []
    for folder in ("walkctl", "tests", "benchmarks", "examples"):
        for path in (ROOT / folder).rglob("*.py"):
            if path.name == "__main__.py":
                continue  # `python -m walkctl` runs the CLI
            for node in ast.walk(ast.parse(path.read_text())):
                names = []
                if isinstance(node, ast.Import):
                    names = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom):
                    names = [node.module or ""] + [f"{node.module}.{a.name}" for a in node.names]
                if any(n == "walkctl.cli" for n in names):
                    offenders.append(str(path.relative_to(ROOT)))
    assert offenders == []
