"""walkctl sweep: the scheduler and trials file on synthetic outcomes (no simulation), and the
command line on a tiny real experiment (Ctrl-C, --resume, a bad suite row)."""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from conftest import synthetic_summary, tiny_stand_experiment

from walkctl.config import ConfigError
from walkctl.sweep.bisect import Bisection
from walkctl.sweep.runner import TRIALS_FILE, SweepRunner, TrialLog
from walkctl.sweep.suite import load_suite, single_sweep

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = ROOT / "experiments"

# --- synthetic trials: the robot "falls" when the swept pelvis mass exceeds a limit that
# depends a little on the seed (so every seed must be run: the sweeps below have torque noise,
# without which every seed is the same run and only the first runs) ------------------------

LIMIT_KG = 7.3


def synthetic_trial(tree: dict, source: str) -> dict:
    kg = tree["robot"]["added_mass"]["pelvis"]
    limit = LIMIT_KG + 0.1 * tree["seed"]
    fell = kg > limit
    time.sleep(0.01)
    return synthetic_summary(fell, 3.0)


def _mass_sweep(seeds: int = 2, noisy: bool = True):
    sets = ["perturbations.noise.torque_nm=0.5"] if noisy else []
    return single_sweep(EXPERIMENTS / "stepping.yaml", "robot.added_mass.pelvis", 0.0, 20.0, 0.25, seeds, sets)


def test_where_the_seed_changes_nothing_one_run_stands_for_every_seed(tmp_path: Path) -> None:
    """Without noise (or an unseeded rough terrain) every seed is the same run: the first
    seed's trial runs, and the file has it once per seed, marked ``same_run_as_seed``; an
    interrupted copy is completed on resume."""
    (result,) = SweepRunner(_mass_sweep(seeds=3, noisy=False), tmp_path, jobs=1, run=synthetic_trial).run()
    assert LIMIT_KG - 0.25 <= result.limit <= LIMIT_KG
    records = TrialLog(tmp_path / TRIALS_FILE).load()
    runs = [r for r in records if "same_run_as_seed" not in r]
    assert {r["seed"] for r in runs} == {0}
    assert len(records) == 3 * len(runs)
    for run in runs:
        mine = [r for r in records if r["value"] == run["value"]]
        assert sorted(r["seed"] for r in mine) == [0, 1, 2]
        assert {r["survived"] for r in mine} == {run["survived"]}
        assert [r.get("same_run_as_seed") for r in mine if r["seed"] != 0] == [0, 0]
    # a file cut after a first seed's trial, before its copies: resume writes the copies, runs nothing
    cut = tmp_path / "cut"
    cut.mkdir()
    lines = (tmp_path / TRIALS_FILE).read_text().splitlines(keepends=True)
    (cut / TRIALS_FILE).write_text("".join(lines[:-2]))
    resumed = SweepRunner(_mass_sweep(seeds=3, noisy=False), cut, jobs=1, resume=True, run=synthetic_trial)
    (again,) = resumed.run()
    assert again.limit == result.limit
    after = TrialLog(cut / TRIALS_FILE).load()
    assert len([r for r in after if "same_run_as_seed" not in r]) == len(runs)  # nothing ran again
    assert len(after) == len(records)


@pytest.mark.parametrize("jobs", [1, 2])
def test_sweep_finds_the_limit_every_seed_survives(tmp_path: Path, jobs: int) -> None:
    runner = SweepRunner(_mass_sweep(seeds=2), tmp_path, jobs=jobs, run=synthetic_trial)
    (result,) = runner.run()
    # seeds 0 and 1 have limits 7.3 and 7.4: the sweep's limit is the smaller, to the tolerance
    assert result.status == "bracketed"
    assert LIMIT_KG - 0.25 <= result.limit <= LIMIT_KG
    records = TrialLog(tmp_path / TRIALS_FILE).load()
    assert len(records) == len(result.trials) >= 2
    keys = [(r["value"], r["seed"]) for r in records]
    assert len(set(keys)) == len(keys), "a trial ran twice"
    # a pass needs every seed: the limit was run with both (with 2 jobs a value below the limit
    # may have been started with one seed and left when the bracket closed; it is no pass)
    assert {r["seed"] for r in records if r["value"] == result.limit} == {0, 1}
    for r in records:
        if r["value"] > result.limit and r["value"] <= LIMIT_KG:
            assert not {s["seed"] for s in records if s["value"] == r["value"]} >= {0, 1}


def test_interrupted_sweep_resumes_without_repeating_a_trial(tmp_path: Path) -> None:
    landed = []

    def interrupt_after_four(record: dict, cached: bool) -> None:
        landed.append(record)
        if len(landed) == 4:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        SweepRunner(_mass_sweep(), tmp_path, jobs=2, run=synthetic_trial, on_trial=interrupt_after_four).run()
    before = TrialLog(tmp_path / TRIALS_FILE).load()
    assert 4 <= len(before) < 12
    with pytest.raises(FileExistsError, match="--resume"):
        SweepRunner(_mass_sweep(), tmp_path, jobs=2, run=synthetic_trial)
    resumed = SweepRunner(_mass_sweep(), tmp_path, jobs=1, resume=True, run=synthetic_trial)
    assert resumed.resumed == len(before)
    (result,) = resumed.run()
    after = TrialLog(tmp_path / TRIALS_FILE).load()
    keys = [(r["value"], r["seed"]) for r in after]
    assert len(set(keys)) == len(keys), "a finished trial was repeated"  # every trial run is appended
    assert after[: len(before)] == before
    assert LIMIT_KG - 0.25 <= result.limit <= LIMIT_KG
    uninterrupted = SweepRunner(_mass_sweep(), tmp_path / "again", jobs=1, run=synthetic_trial).run()[0]
    assert result.limit == uninterrupted.limit


def test_a_partial_last_line_is_dropped_on_load(tmp_path: Path) -> None:
    log = TrialLog(tmp_path / TRIALS_FILE)
    log.append({"row": "a", "value": 1.0, "seed": 0})
    with log.path.open("ab") as f:
        f.write(b'{"row": "a", "val')  # a write cut short
    assert log.load() == [{"row": "a", "value": 1.0, "seed": 0}]
    log.append({"row": "a", "value": 2.0, "seed": 0})
    assert [r["value"] for r in log.load()] == [1.0, 2.0]


def test_in_flight_values_are_not_proposed_again() -> None:
    search = Bisection(0.0, 8.0, 0.5)
    assert search.next_value() == 0.0
    assert search.next_value(in_flight=[0.0]) == 8.0
    assert search.next_value(in_flight=[0.0, 8.0]) == 4.0  # a third worker splits the range
    search.record(0.0, True)
    search.record(8.0, False)
    assert search.next_value(in_flight=[4.0]) in (2.0, 6.0)
    search.record(4.0, True)
    search.record(6.0, False)
    assert search.bracket == (4.0, 6.0) and search.next_value() == 5.0


def test_suite_rows_apply_lists_and_coefficients() -> None:
    suite = load_suite(EXPERIMENTS / "tolerance.yaml")
    rows = {r.name: r for r in suite.rows}
    both = rows["both feet mass [kg each]"].experiment_at(2.5, 0)
    assert both.robot.added_mass == {"l_foot": 2.5, "r_foot": 2.5}
    legs = rows["left thigh +L, shank -L [m]"].experiment_at(0.1, 0)
    assert legs.robot.link_length == {"l_uleg": 0.1, "l_lleg": -0.1}
    back = rows["static push back [N]"].experiment_at(80, 0)
    assert back.perturbations.pushes[0].force[0] == -80 and back.duration == 7.0
    assert rows["pelvis mass [kg]"].experiment_at(1, 0).duration == 30.0  # the suite's set
    assert all(r.paper is not None for r in suite.rows)


def test_the_options_suite_sets_each_row_s_option() -> None:
    """experiments/tolerance_options.yaml: each row its option, the rest as in tolerance.yaml."""
    rows = {r.name: r for r in load_suite(EXPERIMENTS / "tolerance_options.yaml").rows}
    rates = rows["velocity noise, predicted rates [deg/s]"].experiment_at(20.0, 2)
    assert rates.controller.state_filter.rate_prediction and rates.controller.state_filter.velocity_tau == 0.02
    assert rates.perturbations.noise.velocity_deg_s == 20.0 and rates.seed == 2 and rates.duration == 30.0
    known = rows["delay, latency known [s]"].experiment_at(0.04, 0)
    assert known.perturbations.delay == 0.04 and known.controller.state_filter.latency == 0.04
    assumed = rows["delay, latency assumed 20 ms [s]"].experiment_at(0.04, 0)
    assert assumed.perturbations.delay == 0.04 and assumed.controller.state_filter.latency == 0.02
    push = rows["walking push left, step timing [N]"].experiment_at(80.0, 0)
    assert push.controller.mpc.step_timing.enabled and push.perturbations.pushes[0].force[1] == 80.0
    plain = {r.name: r for r in load_suite(EXPERIMENTS / "tolerance.yaml").rows}
    assert plain["delay [s]"].experiment_at(0.04, 0).controller.state_filter.latency == 0.0
    assert not plain["velocity noise [deg/s]"].experiment_at(20.0, 2).controller.state_filter.rate_prediction
    assert plain["position noise [deg]"].experiment_at(3.0, 1).controller.gains.gait.references == "settle_mean"
    assert "position noise, settle-mean references [deg]" not in rows  # its option is the default


def test_command_line_sets_apply_to_every_suite_row_and_win() -> None:
    suite = load_suite(EXPERIMENTS / "tolerance.yaml", ["world.engine=mujoco", "duration=3"])
    for row in suite.rows:
        exp = row.experiment_at(row.low, 0)
        assert exp.world.engine == "mujoco" and exp.duration == 3.0, row.name
    plain = load_suite(EXPERIMENTS / "tolerance.yaml")
    assert plain.rows[0].experiment_at(0, 0).world.engine == "pybullet"
    # another setting is another row definition: a resumed sweep does not mix their trials
    assert {r.fingerprint for r in suite.rows}.isdisjoint({r.fingerprint for r in plain.rows})


# --- the command line --------------------------------------------------------------------


def _tiny(tmp_path: Path) -> Path:
    return tiny_stand_experiment(tmp_path, 1.5)


def _spawned_workers() -> set[int]:
    found = subprocess.run(["pgrep", "-f", "multiprocessing.spawn"], capture_output=True, text=True).stdout
    return {int(pid) for pid in found.split()}


def test_ctrl_c_leaves_a_consistent_file_and_resume_repeats_nothing(tmp_path: Path) -> None:
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "walkctl", "sweep", str(_tiny(tmp_path)), "--param", "perturbations.pushes.0.force.0"]
    cmd += ["--low", "0", "--high", "4000", "--tolerance", "2", "--jobs", "2", "--output", str(out)]
    # a new session stands in for the terminal: Ctrl-C signals its whole foreground group
    workers_before = _spawned_workers()
    # (as in a terminal, SIGINT at its default even if this test runs where it is ignored, e.g.
    # under nohup or as a background job: an ignored SIGINT at start-up means no KeyboardInterrupt)
    proc = subprocess.Popen(
        cmd,
        cwd=ROOT,
        start_new_session=True,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    trials = out / TRIALS_FILE
    deadline = time.monotonic() + 120
    while not (trials.exists() and len(trials.read_bytes().splitlines()) >= 2):
        assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read().decode()[-2000:]
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err.decode()[-2000:]
    assert b"--resume" in err
    before = [json.loads(line) for line in trials.read_text().splitlines()]  # every line whole
    assert 2 <= len(before)
    time.sleep(0.5)
    assert not _spawned_workers() - workers_before, "workers left running"

    again = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    assert again.returncode == 2 and "--resume" in again.stderr  # never silently overwritten
    resumed = subprocess.run([*cmd, "--resume"], cwd=ROOT, capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    after = [json.loads(line) for line in trials.read_text().splitlines()]
    keys = [(r["value"], r["seed"]) for r in after]
    assert len(set(keys)) == len(keys), "a finished trial was repeated"
    assert after[: len(before)] == before
    limits = json.loads((out / "limits.json").read_text())["rows"][0]
    # (real physics need not be monotone in the push; the search must still finish)
    assert limits["status"] in ("bracketed", "not monotone") and 0 < limits["limit"] < 4000
    assert (out / "trials.png").stat().st_size > 1000 and "limit" in resumed.stdout


def _children_workers(pid: int) -> set[int]:
    found = subprocess.run(["pgrep", "-P", str(pid), "-f", "multiprocessing.spawn"], capture_output=True, text=True)
    return {int(p) for p in found.stdout.split()}


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie (ended, not yet reaped by init) counts as ended
    stat = Path(f"/proc/{pid}/stat")
    return not (stat.exists() and stat.read_text().split(") ")[-1].startswith("Z"))


def _sweep_with_workers(tmp_path: Path) -> tuple[subprocess.Popen, set[int], Path]:
    """A 2-job sweep started, once its workers exist and a first trial has landed."""
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "walkctl", "sweep", str(_tiny(tmp_path)), "--param", "perturbations.pushes.0.force.0"]
    cmd += ["--low", "0", "--high", "4000", "--tolerance", "2", "--jobs", "2", "--output", str(out)]
    proc = subprocess.Popen(cmd, cwd=ROOT, start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    trials = out / TRIALS_FILE
    deadline = time.monotonic() + 120
    workers: set[int] = set()
    while not (trials.exists() and trials.read_bytes().count(b"\n") >= 1 and len(workers) == 2):
        assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read().decode()[-2000:]
        workers |= _children_workers(proc.pid)
        time.sleep(0.05)
    return proc, workers, trials


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="pgrep -P and /proc")
def test_sigterm_stops_the_sweep_and_its_workers_as_ctrl_c_does(tmp_path: Path) -> None:
    """kill PID (a batch system's time limit, a supervisor): the sweep stops as on Ctrl-C,
    its file whole, and no worker is left (they left the sweep's process group, so a signal
    to the sweep alone does not reach them)."""
    proc, workers, trials = _sweep_with_workers(tmp_path)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err.decode()[-2000:]
    assert b"--resume" in err
    assert all(json.loads(line) for line in trials.read_text().splitlines())  # every line whole
    deadline = time.monotonic() + 10
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [pid for pid in workers if _alive(pid)], "workers left running"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="prctl(PR_SET_PDEATHSIG)")
def test_workers_end_when_the_sweep_is_killed_outright(tmp_path: Path) -> None:
    """SIGKILL cannot be caught: the workers end by the parent-death signal they asked for."""
    proc, workers, _ = _sweep_with_workers(tmp_path)
    proc.kill()
    proc.communicate(timeout=30)
    deadline = time.monotonic() + 10
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [pid for pid in workers if _alive(pid)], "workers outlived a killed sweep"


def test_a_bad_suite_row_fails_before_any_trial(tmp_path: Path) -> None:
    suite = tmp_path / "bad.yaml"
    out = tmp_path / "out"
    suite.write_text(
        yaml.safe_dump(
            {
                "name": "bad",
                "experiment": str(EXPERIMENTS / "stepping.yaml"),
                "rows": [
                    {"name": "ok", "param": "robot.added_mass.pelvis", "low": 0, "high": 5, "tolerance": 1},
                    {"name": "typo", "param": "perturbations.noise.positon_deg", "low": 0, "high": 5, "tolerance": 1},
                ],
            }
        )
    )
    result = subprocess.run(
        [sys.executable, "-m", "walkctl", "sweep", str(suite), "--output", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2
    assert "typo" in result.stderr and "positon_deg" in result.stderr and "unknown field" in result.stderr
    assert "Traceback" not in result.stderr
    assert not out.exists(), "nothing may run or be written"


def test_single_sweep_needs_its_range(tmp_path: Path) -> None:
    result = subprocess.run(
        [sys.executable, "-m", "walkctl", "sweep", "experiments/stepping.yaml", "--param", "perturbations.delay"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2 and "--low" in result.stderr and "--high" in result.stderr


def test_several_seeds_report_survival_by_value_and_the_first_seed_s_limit() -> None:
    """Issue #17: the report shows how much of a K-seed limit is luck: each value's survival
    (seeds that survived / tried) and the limit the first seed alone gives from the same trials."""
    from walkctl.sweep.report import (
        markdown_table,
        seed_bracket,
        single_seed_limit,
        survival_by_value,
        text_table,
        weakest_seeds,
    )
    from walkctl.sweep.runner import RowResult
    from walkctl.sweep.suite import load_suite

    plan = load_suite(EXPERIMENTS / "tolerance.yaml", [])
    row = plan.rows[0]
    assert row.seeds == (0, 1, 2)  # the file's default: 3 seeds
    outcomes = {(1.0, 0): True, (1.0, 1): True, (1.0, 2): True, (2.0, 0): True, (2.0, 1): False, (2.0, 2): True}
    outcomes |= {(3.0, 0): False}
    trials = [{"value": v, "seed": k, "survived": ok} for (v, k), ok in outcomes.items()]
    result = RowResult(row, 1.0, (1.0, 2.0), "bracketed", trials)
    assert survival_by_value(result) == [(1.0, 3, 3), (2.0, 2, 3), (3.0, 0, 1)]
    assert single_seed_limit(result) == 2.0  # seed 0 alone survived 2 and fell at 3
    assert [seed_bracket(result, k) for k in (0, 1, 2)] == [(2.0, 3.0), (1.0, 2.0), (2.0, None)]
    assert weakest_seeds(result) == [1]  # the one that fell at the failing value, 2
    assert "weakest" not in text_table([result])  # named only where seeds are states (per_seed)
    assert "1-seed limit" in text_table([result]) and "2: 2/3" in markdown_table([result])
    # one seed: the table keeps its old columns
    one = load_suite(EXPERIMENTS / "tolerance.yaml", [], seeds=1).rows[0]
    assert "1-seed limit" not in text_table([RowResult(one, 1.0, (1.0, 2.0), "bracketed", [])])


def test_the_report_flags_a_limit_held_with_unsolved_footstep_plans() -> None:
    """A limit whose passing trials had footstep plans that were not the footstep QP's solution
    (the summary's ``mpc_unconverged_ticks``, ``mpc_held_ticks``) says so in the table's note and
    in limits.json, with the most of each over the trials at that value; trials without the
    counts (an older walkctl's) and clean limits add nothing."""
    from walkctl.sweep.report import _row_dict, markdown_table, text_table, unsolved_plans_at_limit
    from walkctl.sweep.runner import RowResult
    from walkctl.sweep.suite import load_suite

    row = load_suite(EXPERIMENTS / "tolerance.yaml", []).rows[0]
    counts = {(1.0, 0): (0, 0), (2.0, 0): (660, 494), (2.0, 1): (12, 900), (3.0, 0): (5, 7000)}
    trials = [
        {"value": v, "seed": k, "survived": v < 3, "mpc_unconverged_ticks": u, "mpc_held_ticks": h}
        for (v, k), (u, h) in counts.items()
    ]
    flagged = RowResult(row, 2.0, (2.0, 3.0), "bracketed", trials)
    assert unsolved_plans_at_limit(flagged) == (660, 900)  # the failing value's 7000 is not the limit's
    note = "footstep plans not solved at the limit: 660 unconverged, 900 held ticks"
    assert note in text_table([flagged]) and note in markdown_table([flagged])
    assert _row_dict(flagged)["mpc_plans_at_limit"] == {"unconverged_ticks": 660, "held_ticks": 900}
    clean = RowResult(row, 1.0, (1.0, 2.0), "bracketed", trials)
    assert unsolved_plans_at_limit(clean) == (0, 0) and "not solved" not in text_table([clean])
    old = RowResult(row, 1.0, (1.0, 2.0), "bracketed", [{"value": 1.0, "seed": 0, "survived": True}])
    assert unsolved_plans_at_limit(old) is None and _row_dict(old)["mpc_plans_at_limit"] is None
    below = RowResult(row, None, (None, 1.0), "below low", trials)
    assert unsolved_plans_at_limit(below) is None


def test_a_trial_keeps_the_run_s_scalar_margins() -> None:
    """Issue #16: a limit or a map can be read with margins: each trial keeps the summary's
    scalar metrics (not the per-joint torque RMS); a run without metrics keeps null."""
    from walkctl.sweep.runner import TRIAL_METRICS, trial_metrics

    metrics = {key: float(i) for i, key in enumerate(TRIAL_METRICS)} | {"torque_rms_nm": {"l_leg_kny": 1.0}}
    kept = trial_metrics(metrics)
    assert list(kept) == list(TRIAL_METRICS) and kept["cp_margin_min_m"] == 0.0
    assert "torque_rms_nm" not in kept
    assert trial_metrics(None) is None


# --- per_seed: each seed its own state ------------------------------------------------------


def _per_seed_suite(tmp_path: Path, row: dict, seeds: int = 3) -> Path:
    suite = tmp_path / "states.yaml"
    base = {"name": "states", "experiment": str(EXPERIMENTS / "stepping.yaml"), "seeds": seeds}
    suite.write_text(yaml.safe_dump({**base, "rows": [row]}))
    return suite


def _foot_mass_row(**extra) -> dict:
    row = {"name": "pelvis, three feet", "param": "robot.added_mass.pelvis", "low": 0, "high": 20, "tolerance": 0.25}
    return {**row, "per_seed": [{"robot.added_mass.l_foot": kg} for kg in (0.0, 1.0, 2.0)], **extra}


def test_per_seed_gives_each_seed_its_own_settings(tmp_path: Path) -> None:
    (row,) = load_suite(_per_seed_suite(tmp_path, _foot_mass_row(), seeds=1)).rows
    assert row.seeds == (0, 1, 2)  # one seed per entry, whatever the file's seeds
    for seed, kg in zip(row.seeds, (0.0, 1.0, 2.0), strict=True):
        exp = row.experiment_at(4.0, seed)
        assert exp.robot.added_mass == {"pelvis": 4.0, "l_foot": kg} and exp.seed == seed
    assert row.seed_matters(4.0)  # noise-free, yet every seed is its own run
    # a row without per_seed keeps the fingerprint its trials files were written with
    (plain,) = load_suite(_per_seed_suite(tmp_path, {**_foot_mass_row(), "per_seed": None})).rows
    old = json.dumps([plain.base_tree, plain.param, plain.low, plain.high, plain.tolerance], sort_keys=True)
    assert plain.fingerprint == hashlib.sha1(old.encode()).hexdigest()[:12]
    assert plain.fingerprint != row.fingerprint and not plain.seed_matters(4.0)


@pytest.mark.parametrize(
    ("row", "seeds", "message"),
    [
        (_foot_mass_row(seeds=2), None, "per_seed has 3 entries but seeds is 2"),
        (_foot_mass_row(per_seed=[{"robot.added_mass.pelvis": 1.0}]), None, "overlaps the swept param"),
        (_foot_mass_row(per_seed=[{"robot.added_mass.l_fot": 1.0}]), None, "l_fot"),
        (_foot_mass_row(per_seed=[{"duration": 5.0}, {"duration": 6.0}]), None, "may not change the duration"),
        (_foot_mass_row(), 2, "--seeds 2"),
    ],
)
def test_a_bad_per_seed_fails_on_load(tmp_path: Path, row: dict, seeds: int | None, message: str) -> None:
    with pytest.raises(ConfigError, match=message.replace("-", r"\-")):
        load_suite(_per_seed_suite(tmp_path, row), seeds=seeds)


def _foot_mass_trial(tree: dict, source: str) -> dict:
    masses = tree["robot"]["added_mass"]
    time.sleep(0.01)
    return synthetic_summary(masses["pelvis"] > LIMIT_KG - masses["l_foot"], 3.0)


def test_per_seed_runs_every_seed_and_passes_a_value_only_in_every_state(tmp_path: Path) -> None:
    """A noise-free row with per_seed: no seed stands for another; the limit is that of the
    weakest state (the synthetic robot falls above 7.3 kg less 1 kg per kg on the left foot)."""

    sweep = load_suite(_per_seed_suite(tmp_path, _foot_mass_row()))
    (result,) = SweepRunner(sweep, tmp_path / "out", jobs=2, run=_foot_mass_trial).run()
    assert LIMIT_KG - 2.0 - 0.25 <= result.limit <= LIMIT_KG - 2.0
    records = TrialLog(tmp_path / "out" / TRIALS_FILE).load()
    assert not any("same_run_as_seed" in r for r in records)
    assert {r["seed"]: r["per_seed"]["robot.added_mass.l_foot"] for r in records} == {0: 0.0, 1: 1.0, 2: 2.0}
    assert {r["seed"] for r in records if r["value"] == result.limit} == {0, 1, 2}
    # the report names the state that sets the limit, and each state's own bracket
    from walkctl.sweep.report import markdown_table, seed_bracket, text_table, weakest_seeds, write_reports

    assert weakest_seeds(result) == [2]  # 2 kg on the left foot: the others survive the failing value
    assert "weakest: seed 2 (robot.added_mass.l_foot=2)" in text_table([result])
    for seed, kg in ((0, 0.0), (1, 1.0), (2, 2.0)):
        passing, failing = seed_bracket(result, seed)
        assert passing is not None and passing <= LIMIT_KG - kg and (failing is None or failing > LIMIT_KG - kg)
    assert "seed 2 (robot.added_mass.l_foot=2): " in markdown_table([result])
    write_reports(tmp_path / "out", sweep.name, [result], "test", 1.0)
    (entry,) = json.loads((tmp_path / "out" / "limits.json").read_text())["rows"]
    assert entry["weakest_seeds"] == [2]
    assert [(e["seed"], e["per_seed"]) for e in entry["by_seed"]] == [
        (k, {"robot.added_mass.l_foot": kg}) for k, kg in ((0, 0.0), (1, 1.0), (2, 2.0))
    ]
