"""The shipped files: robot models and bundled experiments, found by name from any folder."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from walkctl import resources
from walkctl.config import ConfigError, load_experiment
from walkctl.sweep.suite import load_suite

ROOT = Path(__file__).resolve().parents[1]


def walkctl(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = {"PYTHONPATH": str(ROOT)}  # this tree's walkctl, run from another folder
    import os

    return subprocess.run(
        [sys.executable, "-m", "walkctl", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=120,
        env={**os.environ, **env},
    )


def test_models_and_experiments_are_found() -> None:
    assert "atlas_v3" in resources.available_models()
    assert resources.urdf_path("atlas_v3").is_file()
    names = resources.bundled_experiments()
    assert {"push", "walk", "stand", "tolerance"} <= set(names)
    for given in ("push", "push.yaml", "experiments/push.yaml"):
        assert resources.bundled_experiment(given) == resources.experiments_dir() / "push.yaml"
    for given in ("nope", "other/push.yaml", "", "/abs/push.yaml"):
        assert resources.bundled_experiment(given) is None
    assert resources.header_line(resources.bundled_experiment("push")).startswith("Fig. 4")


def test_a_name_loads_the_bundled_experiment_and_a_file_comes_first(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert load_experiment("push").name == "push"
    (tmp_path / "push").write_text("name: mine\nduration: 2.0\n")  # a file of that name wins
    assert load_experiment("push").name == "mine"
    with pytest.raises(ConfigError, match=r"no such experiment file.*bundled: .*push.*walk"):
        load_experiment("pushh")


def test_cli_list_validate_and_unknown_name_from_another_folder(tmp_path: Path) -> None:
    listed = walkctl("list", cwd=tmp_path)
    assert listed.returncode == 0, listed.stderr
    lines = dict(line.split(None, 1) for line in listed.stdout.splitlines())
    assert set(lines) == set(resources.bundled_experiments())
    assert lines["push"].startswith("Fig. 4 (push recovery while walking)")
    valid = walkctl("validate", "walk", "--set", "controller.v_ref=[0.3,0]", cwd=tmp_path)
    assert valid.returncode == 0, valid.stderr
    assert "name: walk" in valid.stdout and "  - 0.3" in valid.stdout
    bad = walkctl("run", "pushh", cwd=tmp_path)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert bad.stderr.count("error:") == 1 and "stand_push" in bad.stderr and "walk" in bad.stderr


def test_a_suite_outside_the_repository_finds_its_experiments(tmp_path: Path, monkeypatch) -> None:
    """experiment: experiments/stepping.yaml resolves beside the suite file, else as bundled."""
    monkeypatch.chdir(tmp_path)
    suite = tmp_path / "elsewhere" / "suite.yaml"
    suite.parent.mkdir()
    suite.write_text(
        "name: s\nexperiment: experiments/stepping.yaml\n"
        "rows:\n  - {name: delay, param: perturbations.delay, low: 0, high: 0.01, tolerance: 0.001}\n"
        "  - {name: mine, experiment: mine.yaml, param: perturbations.delay, low: 0, high: 0.01, tolerance: 0.001}\n"
    )
    (suite.parent / "mine.yaml").write_text("name: mine\nduration: 2.0\n")
    plan = load_suite(suite)
    assert [r.base_tree["name"] for r in plan.rows] == ["stepping", "mine"]
    assert plan.rows[0].source == str(resources.experiments_dir() / "stepping.yaml")
    assert load_suite(resources.bundled_experiment("tolerance")).rows  # the bundled suite itself
