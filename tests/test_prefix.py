"""Shared prefixes (walkctl/sweep/prefix.py): a trial continued in a process forked from a run of
the ticks before its push gives the summary of the same trial run from the start, the fork point
comes before every push, and a session refuses to go on as an experiment that differs in more
than its pushes' forces or after a push has begun."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import tiny_stand_experiment

from walkctl import WalkctlError
from walkctl.config import load_experiment
from walkctl.session import Session
from walkctl.sweep import prefix
from walkctl.sweep.runner import TRIALS_FILE, TrialLog, run_trial

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.skipif(not prefix.available(), reason="shared prefixes need os.fork (Linux)")

#: what depends on the machine's load, or says how the trial was run
COST = {"wall_time", "real_time_factor", "tick_ms", "mpc_ms", "wbc_ms", "prefix_s"}


@pytest.fixture(autouse=True)
def _no_parked_sessions():
    yield
    while prefix._PARKED:
        prefix._PARKED.popitem()[1].close()


def _outcome(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in COST}


def _walk_push(magnitude: float) -> dict:
    """4.5 s of walking at 0.4 m/s, a 0.3 s push to the left in single-support phase 3."""
    exp = load_experiment(
        "walk",
        [
            "duration=4.5",
            "controller.v_ref=[0.4, 0.0]",
            "perturbations.pushes=[{at_step: 3, phase: 0.5, duration: 0.3, magnitude: 0.0, direction_deg: 90.0}]",
            f"perturbations.pushes.0.magnitude={magnitude}",
        ],
    )
    return exp.model_dump(mode="json")


@pytest.mark.slow
def test_a_walking_trial_continued_from_a_shared_prefix_is_its_run_from_the_start() -> None:
    first = run_trial(_walk_push(40.0), "walk 40 N")  # builds the prefix, then runs in a child
    (parked,) = prefix._PARKED.values()
    phase = parked.loop.step_phase
    assert phase is not None and phase.index == 2, "parked in the single-support phase before the push's"
    assert parked.loop.pushes_begun == 0
    shared = run_trial(_walk_push(400.0), "walk 400 N")
    assert first["prefix_s"] == 0.0 and shared["prefix_s"] == pytest.approx(parked.time) and parked.time > 2.0
    assert len(prefix._PARKED) == 1, "both values share one prefix"
    alone = run_trial(_walk_push(400.0), "walk 400 N", share_prefix=False)
    assert "prefix_s" not in alone
    assert _outcome(shared) == _outcome(alone)
    assert shared["pushes"][0]["force"][1] == pytest.approx(400.0, abs=1.0), "the trial's push, not the prefix's"
    assert _outcome(first) == _outcome(run_trial(_walk_push(40.0), "walk 40 N", share_prefix=False))


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["pybullet", "mujoco"])
def test_a_push_at_a_fixed_start_is_forked_before_it_and_a_fall_matches(tmp_path: Path, engine: str) -> None:
    tiny = tiny_stand_experiment(tmp_path, 1.0)

    def tree(force: float) -> dict:
        sets = [f"perturbations.pushes.0.force.0={force}", f"world.engine={engine}"]
        return load_experiment(tiny, sets).model_dump(mode="json")

    run_trial(tree(0.0), "tiny 0 N")
    (parked,) = prefix._PARKED.values()
    assert parked.time < 0.1 and parked.world.step_count == 98, "two ticks before the push at 0.1 s"
    shared = run_trial(tree(1600.0), "tiny 1600 N")
    assert shared["fell"] and shared["prefix_s"] > 0
    assert _outcome(shared) == _outcome(run_trial(tree(1600.0), "tiny 1600 N", share_prefix=False))


@pytest.mark.slow
def test_a_session_goes_on_as_another_experiment_only_before_a_push_and_only_for_its_forces(tmp_path: Path) -> None:
    path = tiny_stand_experiment(tmp_path, 1.0)
    tiny = load_experiment(path)
    harder = load_experiment(path, ["perturbations.pushes.0.force.0=300"])
    later = load_experiment(path, ["perturbations.pushes.0.start=0.5"])
    with Session(tiny) as session:
        session.step(50)
        with pytest.raises(WalkctlError, match="more than its pushes' forces"):
            session.continue_as(later)
        session.continue_as(harder)  # before the push: allowed
        assert session.world._pushes[0].force_in_world == (300.0, 0.0, 0.0)
        session.step(100)  # the push began at 0.1 s
        with pytest.raises(WalkctlError, match="already begun"):
            session.continue_as(tiny)
        with pytest.raises(WalkctlError, match="before they begin"):
            session.world.replace_pushes(())


@pytest.mark.slow
def test_a_sweep_shares_prefixes_unless_told_not_to_and_its_trials_are_the_same(tmp_path: Path) -> None:
    tiny = tiny_stand_experiment(tmp_path, 1.0)
    trials = {}
    for flag in ("--share-prefix", "--no-share-prefix"):
        out = tmp_path / flag
        cmd = [sys.executable, "-m", "walkctl", "sweep", str(tiny), "--param", "perturbations.pushes.0.force.0"]
        cmd += ["--low", "0", "--high", "1600", "--tolerance", "500", "--quiet", "--output", str(out), flag]
        done = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr[-2000:]
        trials[flag] = TrialLog(out / TRIALS_FILE).load()
    shared, alone = trials["--share-prefix"], trials["--no-share-prefix"]
    assert [t["prefix_s"] for t in alone] == [0.0] * len(alone)
    assert sum(t["prefix_s"] > 0 for t in shared) == len(shared) - 1, "every trial but the first took the prefix"
    drop = {"wall_time", "real_time_factor", "finished_at", "prefix_s"}
    assert [{k: v for k, v in t.items() if k not in drop} for t in shared] == [
        {k: v for k, v in t.items() if k not in drop} for t in alone
    ]
    assert json.loads((tmp_path / "--share-prefix" / "limits.json").read_text())["rows"][0]["limit"] is not None


def test_only_rows_that_sweep_push_forces_share_a_prefix(tmp_path: Path) -> None:
    from walkctl.sweep.runner import SweepRunner
    from walkctl.sweep.suite import load_suite

    sweep = load_suite(ROOT / "experiments" / "tolerance.yaml")
    rows = {row.name: row for row in sweep.rows}
    sharing = {name for name, row in rows.items() if row.sweeps_push_forces}
    assert sharing == {name for name in rows if "push" in name}  # 13 rows: static, Fig. 4, walking
    assert len(sharing) == 13
    runner = SweepRunner(sweep, tmp_path)
    assert runner._trial_fn(rows["walking push 0.5 s right [N]"]).keywords == {"share_prefix": True}
    assert runner._trial_fn(rows["static push back [N]"]).keywords == {"share_prefix": True}  # (-1 x force.0)
    assert runner._trial_fn(rows["position noise [deg]"]).keywords == {"share_prefix": False}
    alone = SweepRunner(sweep, tmp_path / "alone", share_prefix=False)
    assert alone._trial_fn(rows["walking push 0.5 s right [N]"]).keywords == {"share_prefix": False}
