"""The experiment file: typed, validated, every problem named with its field path."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from walkctl.config import ConfigError, apply_override, load_experiment

ROOT = Path(__file__).resolve().parents[1]


def _is_sweep_file(path: Path) -> bool:
    """Sweep files (a suite's rows:, a single sweep's param:), validated in tests/test_sweep.py
    and tests/test_map.py."""
    tree = yaml.safe_load(path.read_text())
    return isinstance(tree, dict) and ("rows" in tree or "param" in tree)


EXPERIMENTS = sorted(p for p in (ROOT / "experiments").glob("*.yaml") if not _is_sweep_file(p))
STAND = ROOT / "experiments" / "stand.yaml"


def walkctl(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "walkctl", *args], capture_output=True, text=True, cwd=cwd, timeout=120
    )


@pytest.mark.parametrize("path", EXPERIMENTS, ids=lambda p: p.stem)
def test_every_experiment_file_validates(path: Path) -> None:
    exp = load_experiment(path)
    assert exp.name == path.stem
    assert path.read_text().startswith("#"), "each experiment names the figure/table it reproduces"


def test_spec_scenarios_exist() -> None:
    names = {p.stem for p in EXPERIMENTS}
    assert {
        "stand",
        "stand_push",
        "walk",
        "stepping",
        "push",
        "delay",
        "noise",
        "model_error",
        "terrain",
        "slope",
    } <= names


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "exp.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("name: x\nduration: 1\ncontroller: {v_reff: [0, 0]}\n", "controller.v_reff: unknown field"),
        (
            "name: x\nduration: 1\ncontroller: {step_period: -0.5}\n",
            "controller.step_period: Input should be greater than 0 (given: -0.5)",
        ),
        ("name: x\nduration: ten\n", "duration: Input should be a valid number"),
        ("name: x\nduration: 1\nworld: {friction: 3}\n", "world.friction: Input should be less than or equal to 1.5"),
        ("name: x\nduration: 1\nworld: {timestep: 0.002}\n", "world.timestep: expected 0.001"),
        ("name: x\nduration: 1\nworld: {terrain: {kind: hills}}\n", "world.terrain"),
        ("name: x\nduration: 1\nrobot: {added_mass: {pelvs: 3}}\n", "robot.added_mass.pelvs: no such link"),
        (
            "name: x\nduration: 1\nperturbations: {pushes: [{start: 0, duration: 1, force: [1, 0, 0], link: nose}]}\n",
            "perturbations.pushes.0.link: no link 'nose'",
        ),
        ("name: x\nduration: 1\ncontroller: {mode: run}\n", "controller.mode: Input should be 'walk' or 'stand'"),
        (
            "name: x\nduration: 1\nperturbations: {pushes: [{start: 0, at_step: 2, duration: 1, force: [1, 0, 0]}]}\n",
            "either start (s) or at_step (+ phase), not both or neither",
        ),
        (
            "name: x\nduration: 1\nperturbations: {pushes: [{duration: 1, force: [1, 0, 0]}]}\n",
            "either start (s) or at_step (+ phase), not both or neither",
        ),
        (
            "name: x\nduration: 1\nperturbations: {pushes: [{start: 0, phase: 0.5, duration: 1, force: [1, 0, 0]}]}\n",
            "phase places a push in a step: it needs at_step",
        ),
        (
            "name: x\nduration: 1\nperturbations: {pushes: [{start: 0, duration: 1, force: [1, 0, 0], magnitude: 5,"
            " direction_deg: 0}]}\n",
            "either force [fx, fy, fz] or magnitude + direction_deg",
        ),
        (
            "name: x\nduration: 1\nperturbations: {pushes: [{start: 0, duration: 1}]}\n",
            "either force [fx, fy, fz] or magnitude + direction_deg",
        ),
        (
            "name: x\nduration: 1\nperturbations: {pushes: [{start: 0, duration: 1, magnitude: 5}]}\n",
            "magnitude and direction_deg go together",
        ),
        (
            "name: x\nduration: 1\nperturbations: {pushes: [{at_step: 1, phase: 1.0, duration: 1, force: [1, 0, 0]}]}"
            "\n",
            "perturbations.pushes.0.phase: Input should be less than 1",
        ),
        (
            "name: x\nduration: 1\ncontroller: {mode: stand}\n"
            "perturbations: {pushes: [{at_step: 1, duration: 1, force: [1, 0, 0]}]}\n",
            "there are no steps in controller.mode stand",
        ),
        ("- a\n- b\n", "expected a mapping"),
        ("name: x\nduration: [1,\n", "not valid YAML at line"),
    ],
)
def test_invalid_files_name_the_field(tmp_path: Path, text: str, expected: str) -> None:
    with pytest.raises(ConfigError) as err:
        load_experiment(_write(tmp_path, text))
    assert expected in str(err.value)


def test_set_overrides_with_list_indices() -> None:
    exp = load_experiment(
        ROOT / "experiments" / "push.yaml",
        ["controller.v_ref=[0.3,0]", "perturbations.pushes.0.force.1=60", "robot.added_mass.pelvis=3"],
    )
    assert exp.controller.v_ref == (0.3, 0.0)
    assert exp.perturbations.pushes[0].force == (0.0, 60.0, 0.0)
    assert exp.robot.added_mass == {"pelvis": 3.0}


@pytest.mark.parametrize(
    ("assignment", "expected"),
    [
        ("controller.v_ref", "expected PATH=VALUE"),
        ("perturbations.pushes.9.start=1", "index 9 out of range"),
        ("perturbations.pushes.x.start=1", "expected an integer index"),
        ("duration.x=1", "duration is a value"),
    ],
)
def test_bad_overrides(assignment: str, expected: str) -> None:
    tree = {"duration": 1.0, "perturbations": {"pushes": [{"start": 0}]}}
    with pytest.raises(ConfigError, match=expected):
        apply_override(tree, assignment)


def test_override_of_unknown_field_is_an_error() -> None:
    with pytest.raises(ConfigError, match="controller.v_reff: unknown field"):
        load_experiment(STAND, ["controller.v_reff=1"])


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (
            ["run", "experiments/stand.yaml", "--set", "controller.stepperiod=0.4"],
            "controller.stepperiod: unknown field",
        ),
        (["run", "experiments/stand.yaml", "--set", "controller.step_period=-0.5"], "controller.step_period"),
        (["run", "experiments/nope.yaml"], "no such experiment file"),
        (["validate", "BROKEN"], "not valid YAML"),
    ],
)
def test_cli_invalid_input_exits_2_without_traceback(tmp_path: Path, args: list[str], expected: str) -> None:
    if args[-1] == "BROKEN":
        args = [*args[:-1], str(_write(tmp_path, "name: x\n  duration: 1\n bad"))]
    out_dir = tmp_path / "runs"
    result = walkctl(*args, "--output", str(out_dir / "x.rrd")) if args[0] == "run" else walkctl(*args)
    assert result.returncode == 2, result.stderr
    assert expected in result.stderr
    assert "Traceback" not in result.stderr + result.stdout
    assert not out_dir.exists(), "nothing half-written on invalid input"


def test_cli_validate_prints_the_resolved_experiment() -> None:
    result = walkctl("validate", "experiments/push.yaml", "--set", "controller.v_ref=[0.2,0.1]")
    assert result.returncode == 0, result.stderr
    assert "v_ref:\n  - 0.2\n  - 0.1" in result.stdout


def test_cli_validate_checks_a_sweep_file_as_sweep_would() -> None:
    result = walkctl("validate", "experiments/push_map.yaml", "--set", "controller.mpc.step_timing.enabled=true")
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0] == "sweep push_map: 32 row(s), 1 map(s)"
    assert len(lines) == 33
    first = "push_map [direction_deg=0, at_step=10, phase=0.2]: perturbations.pushes.0.magnitude over [0, 400]"
    assert lines[1].startswith(f"  {first}")
    bad = walkctl("validate", "experiments/tolerance.yaml", "--set", "controller.mpc.step_timing.enabld=true")
    assert bad.returncode == 2
    assert "rows.0 (position noise [deg])" in bad.stderr and "enabld: unknown field" in bad.stderr
    assert "Traceback" not in bad.stderr + bad.stdout


def test_cli_validate_shows_each_seed_s_state() -> None:
    result = walkctl("validate", "experiments/walking_push_states.yaml")
    assert result.returncode == 0, result.stderr
    right = next(line for line in result.stdout.splitlines() if "0.5 s right" in line)
    steps = " / ".join(f"perturbations.pushes.0.at_step={k}" for k in (10, 12, 14))
    assert f"3 seed(s) (per seed: {steps}), 14 s runs" in right
