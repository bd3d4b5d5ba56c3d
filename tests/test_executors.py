"""Where trials run (walkctl/sweep/executors.py) and how the scheduler drives it: seeds and
candidate values in parallel on a fake executor that finishes trials in any order, Ctrl-C and
errors through the executor interface, the command line's choices, and a real sweep on a local
Ray compared trial by trial with the local worker processes."""

from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import synthetic_summary, tiny_stand_experiment

from walkctl import WalkctlError
from walkctl.sweep.bisect import Bisection
from walkctl.sweep.executors import ExecutorUnavailable, Finished, LocalExecutor, make_executor
from walkctl.sweep.runner import TRIALS_FILE, SweepError, SweepRunner, TrialLog
from walkctl.sweep.suite import single_sweep

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = ROOT / "experiments"


# --- a fake executor: trials run in-process when collected, in a random order ---------------


def outcome(tree: dict, source: str) -> dict:
    """Monotone in the pelvis mass, with a limit that depends on the seed (every seed counts)."""
    kg = tree["robot"]["added_mass"]["pelvis"]
    fell = kg > 7.3 + 0.15 * tree["seed"]
    return synthetic_summary(fell, 2.0)


def slow_outcome(tree: dict, source: str) -> dict:
    time.sleep(0.05)
    return outcome(tree, source)


class FakeExecutor:
    """The executor interface without processes: ``collect`` finishes a random non-empty subset
    of the trials in flight (any completion order a real cluster could produce). Records what
    was in flight at each submit, and whether it was closed or aborted."""

    def __init__(self, slots: int, seed: int = 0, interrupt_at: int | None = None, all_at_once: bool = False) -> None:
        self.slots = slots
        self.all_at_once = all_at_once  # collect finishes every trial in flight
        self.rng = random.Random(seed)
        self.pending: dict = {}
        self.in_flight: list[list[tuple[float, int]]] = []  # after each submit: (value, seed) running
        self.interrupt_at = interrupt_at  # the collect call that raises KeyboardInterrupt (Ctrl-C)
        self.collects = 0
        self.opened = self.closed = self.aborted = False

    def describe(self) -> str:
        return "fake"

    def open(self) -> None:
        self.opened = True

    def submit(self, key, fn, tree, source) -> None:
        assert len(self.pending) < self.slots, "the scheduler went past the executor's slots"
        self.pending[key] = (fn, tree, source)
        self.in_flight.append(
            sorted((t["robot"]["added_mass"]["pelvis"], t["seed"]) for _, t, _ in self.pending.values())
        )

    @property
    def running(self) -> int:
        return len(self.pending)

    def collect(self, timeout: float):
        self.collects += 1
        if self.collects == self.interrupt_at:
            raise KeyboardInterrupt
        if not self.pending:
            return []
        keys = list(self.pending)
        if (
            timeout > 0 and not self.all_at_once
        ):  # wait for "some": a random subset; timeout 0 after Ctrl-C: all that finished
            keys = self.rng.sample(keys, self.rng.randint(1, len(keys)))
        out = []
        for key in keys:
            fn, tree, source = self.pending.pop(key)
            try:
                out.append((key, Finished(summary=fn(tree, source))))
            except Exception as err:
                out.append((key, Finished(error=err)))
        return out

    def close(self) -> None:
        self.closed = True

    def abort(self) -> None:
        self.aborted = True
        self.pending.clear()


def _sweep(seeds: int, tolerance: float = 0.25, low: float = 0.0, high: float = 20.0):
    """A pelvis-mass sweep with torque noise: every seed is its own run (without noise one run
    would stand for every seed, ``Experiment.seed_matters``)."""
    noisy = ["perturbations.noise.torque_nm=0.5"]
    return single_sweep(EXPERIMENTS / "stepping.yaml", "robot.added_mass.pelvis", low, high, tolerance, seeds, noisy)


def _keys(records: list[dict]) -> list[tuple[float, int]]:
    return [(r["value"], r["seed"]) for r in records]


@pytest.mark.parametrize("seeds", [1, 2, 3])
def test_any_completion_order_on_any_number_of_slots_gives_the_sequential_limit(tmp_path: Path, seeds: int) -> None:
    sequential = SweepRunner(_sweep(seeds), tmp_path / "seq", run=outcome, executor=FakeExecutor(1)).run()[0]
    assert 7.3 - 0.25 <= sequential.limit <= 7.3 and sequential.status == "bracketed"
    for slots in (2, 3, 5, 8):
        for order in range(6):
            out = tmp_path / f"s{slots}-{order}"
            fake = FakeExecutor(slots, seed=order)
            (result,) = SweepRunner(_sweep(seeds), out, run=outcome, executor=fake).run()
            assert (result.limit, result.bracket) == (sequential.limit, sequential.bracket), (slots, order)
            assert fake.closed and not fake.aborted
            records = TrialLog(out / TRIALS_FILE).load()
            assert len(set(_keys(records))) == len(records) == len(result.trials), "a trial ran twice or was lost"
            assert max(len(f) for f in fake.in_flight) == slots  # every slot was used


@pytest.mark.parametrize("limit", [0.05, 3.3, 7.3, 12.501, 19.9])
def test_parallel_bisection_ends_in_the_sequential_bracket_for_any_limit(tmp_path: Path, limit: float) -> None:
    def survives_below_limit(tree: dict, source: str) -> dict:
        return {**outcome(tree, source), "fell": tree["robot"]["added_mass"]["pelvis"] > limit + 0.05 * tree["seed"]}

    def run(slots: int, order: int, folder: str):
        executor = FakeExecutor(slots, seed=order)
        return SweepRunner(_sweep(2), tmp_path / folder, run=survives_below_limit, executor=executor).run()[0]

    sequential = run(1, 0, "seq")
    passing, failing = sequential.bracket
    assert passing <= limit < failing and failing - passing <= 0.25
    for slots, order in [(2, 1), (3, 2), (4, 3), (6, 4), (2, 5), (3, 6)]:
        assert run(slots, order, f"{slots}-{order}").bracket == sequential.bracket, (slots, order)


def test_a_values_seeds_run_together_and_idle_slots_try_the_next_candidate(tmp_path: Path) -> None:
    fake = FakeExecutor(4)
    SweepRunner(_sweep(seeds=3), tmp_path, run=outcome, executor=fake).run()
    # the first three slots take the three seeds of the low end; the fourth starts the high end
    assert fake.in_flight[2] == [(0.0, 0), (0.0, 1), (0.0, 2)]
    assert fake.in_flight[3] == [(0.0, 0), (0.0, 1), (0.0, 2), (20.0, 0)]


def test_speculative_candidates_split_the_gaps_left_by_the_values_in_flight() -> None:
    # known: 0 passes, 8 fails; 4 in flight -> the other halves' midpoints, then nothing new
    search = Bisection(0.0, 8.0, 1.0)
    search.record(0.0, True)
    search.record(8.0, False)
    assert search.next_value(in_flight=[4.0]) in (2.0, 6.0)
    assert search.next_value(in_flight=[4.0, 2.0]) == 6.0
    assert search.next_value(in_flight=[4.0, 2.0, 6.0]) in (1.0, 3.0, 5.0, 7.0)
    # a speculative value outside the bracket once results land is still recorded: 4 fails, 6
    # (started before) survives -> the outcome is not monotone and the search says so
    search.record(4.0, False)
    search.record(6.0, True)
    assert not search.monotone and search.limit == 0.0


def test_ctrl_c_writes_what_the_executor_finished_aborts_it_and_resume_completes(tmp_path: Path) -> None:
    fake = FakeExecutor(3, seed=1, interrupt_at=4)
    with pytest.raises(KeyboardInterrupt):
        SweepRunner(_sweep(seeds=2), tmp_path, run=outcome, executor=fake).run()
    assert fake.aborted and not fake.closed and not fake.pending
    before = TrialLog(tmp_path / TRIALS_FILE).load()
    # the three trials in flight at the Ctrl-C had finished: they are in the file, not lost
    assert len(before) >= 3 and len(set(_keys(before))) == len(before)
    resumed = SweepRunner(_sweep(seeds=2), tmp_path, resume=True, run=outcome, executor=FakeExecutor(2, seed=5))
    assert resumed.resumed == len(before)
    (result,) = resumed.run()
    after = TrialLog(tmp_path / TRIALS_FILE).load()
    assert after[: len(before)] == before and len(set(_keys(after))) == len(after), "a finished trial was repeated"
    fresh = SweepRunner(_sweep(seeds=2), tmp_path / "fresh", run=outcome, executor=FakeExecutor(1)).run()[0]
    assert result.limit == fresh.limit


def test_ctrl_c_while_writing_a_batch_still_writes_the_rest_of_it(tmp_path: Path) -> None:
    calls = []

    def interrupt_once(record: dict, cached: bool) -> None:
        calls.append(record)
        if len(calls) == 4:  # the first of the second batch (three trials finished together)
            raise KeyboardInterrupt

    fake = FakeExecutor(3, all_at_once=True)
    with pytest.raises(KeyboardInterrupt):
        SweepRunner(_sweep(seeds=3), tmp_path, run=outcome, executor=fake, on_trial=interrupt_once).run()
    records = TrialLog(tmp_path / TRIALS_FILE).load()
    assert _keys(records) == [(0.0, 0), (0.0, 1), (0.0, 2), (20.0, 0), (20.0, 1), (20.0, 2)]
    assert fake.aborted


def failing_trial(tree: dict, source: str) -> dict:
    if tree["robot"]["added_mass"]["pelvis"] > 10:
        raise WalkctlError("the simulation blew up")
    return outcome(tree, source)


def test_an_error_in_a_trial_aborts_the_executor_and_keeps_the_finished_trials(tmp_path: Path) -> None:
    fake = FakeExecutor(1)
    with pytest.raises(SweepError, match="value 20, seed 0: the simulation blew up"):
        SweepRunner(_sweep(seeds=1), tmp_path, run=failing_trial, executor=fake).run()
    assert fake.aborted and not fake.closed
    assert _keys(TrialLog(tmp_path / TRIALS_FILE).load()) == [(0.0, 0)]


def failing_at_low(tree: dict, source: str) -> dict:
    if tree["robot"]["added_mass"]["pelvis"] == 0:
        raise WalkctlError("the simulation blew up")
    return outcome(tree, source)


def test_an_error_keeps_the_trials_that_finished_in_the_same_batch(tmp_path: Path) -> None:
    fake = FakeExecutor(2, all_at_once=True)  # low (raises) and high finish together
    with pytest.raises(SweepError, match="value 0, seed 0"):
        SweepRunner(_sweep(seeds=1), tmp_path, run=failing_at_low, executor=fake).run()
    assert _keys(TrialLog(tmp_path / TRIALS_FILE).load()) == [(20.0, 0)] and fake.aborted


def test_local_executor_runs_trials_in_worker_processes_and_abort_stops_them(tmp_path: Path) -> None:
    sweep = _sweep(seeds=2, tolerance=2.0)
    (result,) = SweepRunner(sweep, tmp_path / "a", run=slow_outcome, executor=LocalExecutor(2)).run()
    assert 7.3 - 2 <= result.limit <= 7.3
    executor = LocalExecutor(2)
    executor.open()
    tree = sweep.rows[0].tree_at(1.0, 0)
    executor.submit("a", slow_outcome, tree, "x")
    executor.submit("b", slow_outcome, tree, "x")
    finished = []
    deadline = time.monotonic() + 60
    while len(finished) < 2 and time.monotonic() < deadline:
        finished += executor.collect(timeout=0.5)
    assert sorted(k for k, _ in finished) == ["a", "b"] and all(f.summary["fell"] is False for _, f in finished)
    processes = list(executor._pool._processes.values())
    assert processes and all(p.is_alive() for p in processes)
    executor.abort()
    assert not any(p.is_alive() for p in processes) and executor.running == 0


def test_make_executor_checks_its_arguments() -> None:
    assert isinstance(make_executor("local", 3), LocalExecutor) and make_executor("local", 3).slots == 3
    with pytest.raises(ExecutorUnavailable, match="--executor ray"):
        make_executor("local", 1, "auto")
    with pytest.raises(ExecutorUnavailable, match="local, ray"):
        make_executor("dask", 1)


# --- the command line ---------------------------------------------------------------------


def _cli(*args: str, without_ray: bool = False) -> subprocess.CompletedProcess:
    """``walkctl ARGS`` in a subprocess; ``without_ray`` makes ``import ray`` fail there, as
    on a machine without the extra."""
    code = "import sys\n"
    if without_ray:
        code += "sys.modules['ray'] = None\n"
    code += f"sys.argv = ['walkctl', *{list(args)!r}]\nfrom walkctl.cli import app\napp()\n"
    return subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120)


SWEEP = ["sweep", "stepping", "--param", "robot.added_mass.pelvis", "--low", "0", "--high", "5"]


def test_executor_ray_without_ray_installed_exits_2_saying_how_to_install(tmp_path: Path) -> None:
    result = _cli(*SWEEP, "--executor", "ray", "--output", str(tmp_path / "out"), without_ray=True)
    assert result.returncode == 2, result.stderr[-2000:]
    assert "pip install" in result.stderr and "[ray]" in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "out").exists()


def test_bad_executor_choices_exit_2(tmp_path: Path) -> None:
    result = _cli(*SWEEP, "--address", "auto", "--output", str(tmp_path / "out"))
    assert result.returncode == 2 and "--executor ray" in result.stderr
    result = _cli(*SWEEP, "--executor", "dask", "--output", str(tmp_path / "out"))
    assert result.returncode == 2 and "local, ray" in result.stderr
    assert not (tmp_path / "out").exists()


# --- a real sweep on a local Ray ----------------------------------------------------------


def _tiny(tmp_path: Path) -> Path:
    return tiny_stand_experiment(tmp_path, 1.0)


def _tiny_sweep(tmp_path: Path):
    # 0 and 1600 first, then 800, 400: four trials
    return single_sweep(_tiny(tmp_path), "perturbations.pushes.0.force.0", 0.0, 1600.0, 500.0, 1, [])


def _ray_or_skip(jobs: int):
    pytest.importorskip("ray", reason="Ray is not installed (pip install -e '.[ray]'): the Ray executor is untested")
    from walkctl.sweep.executors import RayExecutor

    return RayExecutor(jobs)


def _outcomes(records: list[dict]) -> dict:
    """Each trial without what depends on the machine's load (wall time, when it finished)."""
    drop = {"wall_time", "real_time_factor", "finished_at", "prefix_s"}
    return {(r["value"], r["seed"]): {k: v for k, v in r.items() if k not in drop} for r in records}


@pytest.mark.slow
def test_a_real_sweep_on_a_local_ray_matches_the_local_workers(tmp_path: Path) -> None:
    executor = _ray_or_skip(jobs=2)
    try:
        (on_ray,) = SweepRunner(_tiny_sweep(tmp_path), tmp_path / "ray", executor=executor).run()
    except ExecutorUnavailable as err:
        pytest.skip(f"Ray is installed but cannot start here: {err}")
    assert not executor._ray.is_initialized(), "the local Ray walkctl started is shut down"
    (local,) = SweepRunner(_tiny_sweep(tmp_path), tmp_path / "local", executor=LocalExecutor(1)).run()
    assert (on_ray.limit, on_ray.bracket, on_ray.status) == (local.limit, local.bracket, local.status)
    ray_trials = _outcomes(TrialLog(tmp_path / "ray" / TRIALS_FILE).load())
    local_trials = _outcomes(TrialLog(tmp_path / "local" / TRIALS_FILE).load())
    assert len(ray_trials) == len(on_ray.trials) >= 3, "every trial the search used is in the file"
    # two slots may try one speculative value more; the trials both ran are the same trials
    common = set(ray_trials) & set(local_trials)
    assert common == set(local_trials) and {k: ray_trials[k] for k in common} == local_trials


def _ray_processes() -> set[int]:
    found = subprocess.run(["pgrep", "-f", "raylet|gcs_server|ray::|default_worker"], capture_output=True, text=True)
    return {int(pid) for pid in found.stdout.split()}


@pytest.mark.slow
def test_ctrl_c_on_ray_stops_every_task_and_the_local_ray_and_resume_repeats_nothing(tmp_path: Path) -> None:
    _ray_or_skip(jobs=2)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "walkctl", "sweep", str(_tiny(tmp_path)), "--param", "perturbations.pushes.0.force.0"]
    cmd += ["--low", "0", "--high", "1600", "--tolerance", "100", "--executor", "ray", "--jobs", "2"]
    cmd += ["--output", str(out)]
    before_start = _ray_processes()
    proc = subprocess.Popen(
        cmd,
        cwd=ROOT,
        start_new_session=True,  # stands in for the terminal: Ctrl-C signals its whole group
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    trials = out / TRIALS_FILE
    deadline = time.monotonic() + 180
    while not (trials.exists() and len(trials.read_bytes().splitlines()) >= 2):
        if proc.poll() is not None or time.monotonic() > deadline:
            proc.kill()
            err = proc.communicate()[1].decode()
            if "could not start a local Ray" in err:
                pytest.skip(f"Ray cannot start here: {err[-500:]}")
            pytest.fail(err[-2000:])
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err.decode()[-2000:]
    records = [json.loads(line) for line in trials.read_text().splitlines()]  # every line whole
    assert len(records) >= 2
    time.sleep(1.0)
    assert not _ray_processes() - before_start, "Ray processes or tasks left running"

    resumed = subprocess.run([*cmd, "--resume"], cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert resumed.returncode == 0, resumed.stderr[-2000:]
    after = [json.loads(line) for line in trials.read_text().splitlines()]
    assert after[: len(records)] == records and len(set(_keys(after))) == len(after), "a trial was repeated"
    assert json.loads((out / "limits.json").read_text())["rows"][0]["status"] in ("bracketed", "not monotone")
    time.sleep(1.0)
    assert not _ray_processes() - before_start, "the local Ray was not shut down"


def test_a_ray_task_refuses_other_walkctl_code_than_the_drivers() -> None:
    from walkctl import __version__
    from walkctl.sweep.executors import WorkerMismatch, _ray_trial, code_fingerprint

    tree = _sweep(seeds=1).rows[0].tree_at(1.0, 0)
    handler = signal.getsignal(signal.SIGINT)  # (the task ignores SIGINT: give pytest its own back)
    try:
        assert _ray_trial(outcome, tree, "x", __version__, code_fingerprint())["fell"] is False
        with pytest.raises(WorkerMismatch, match="install the same walkctl on every node"):
            _ray_trial(outcome, tree, "x", __version__, "0" * 16)
        with pytest.raises(WorkerMismatch):
            _ray_trial(outcome, tree, "x", "0.0.0", code_fingerprint())
    finally:
        signal.signal(signal.SIGINT, handler)
