"""Running a sweep: trials on an executor (local worker processes or Ray tasks, see
executors.py), one bisection per row, every finished trial appended to a JSON-lines file the
moment it lands (so an interrupted sweep resumes without repeating a finished trial).

The scheduler keeps every slot of the executor busy, in this order: the next seed of a value
already being tried (so a value's K seeds run side by side), else the row with the fewest
trials running is asked for its next value (``Bisection.next_value`` given the values in
flight: the middle of the widest gap the known results and the in-flight values leave), so
rows run side by side, and a row alone on several slots tries several values at once. The
cells of a map (a row with ``grid:``) are rows like any other, so they too run side by side;
their trials carry the map's name and the cell's coordinates (``map``, ``cell``). Which
executor runs a trial changes neither the trial (the same ``run_trial``) nor, for an outcome
monotone in the value, the limit (docs/sweep.md says why).
"""

from __future__ import annotations

import functools
import json
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from walkctl import WalkctlError
from walkctl.config import validate_tree
from walkctl.sweep.bisect import Bisection
from walkctl.sweep.executors import Executor, Finished, LocalExecutor
from walkctl.sweep.suite import Row, Sweep, canonical_cell

TRIALS_FILE = "trials.jsonl"


class SweepError(WalkctlError):
    """A trial could not run (not a fall: an error in the simulation or the setup)."""


# --- the trial (runs in a worker process or a Ray task) ------------------------------------


def run_trial(tree: dict, source: str, share_prefix: bool = True) -> dict:
    """One closed-loop run without recording; returns its summary. With ``share_prefix``, a
    trial with a push continues from this process's run of the ticks before the push, shared
    by the trials that differ from it only in the pushes' forces (prefix.py: the summary is
    the same; ``prefix_s`` says how much was shared)."""
    from walkctl.session import run_experiment  # the one place that wires a run
    from walkctl.sweep import prefix

    exp = validate_tree(tree, source)
    if share_prefix and prefix.shareable(exp):
        return prefix.run_shared(exp)
    return run_experiment(exp, recording=None, quiet=True)


#: The summary's scalar metrics a trial keeps (walkctl/metrics.py, docs/metrics.md), so a
#: limit or a map can be read with its margins, not only survive / fall. Per-joint torque
#: RMS (12 numbers a trial) stays out.
TRIAL_METRICS = (
    "cp_margin_min_m",
    "cp_margin_step_min_mean_m",
    "cop_margin_min_m",
    "step_count",
    "step_length_mean_m",
    "step_width_mean_m",
    "step_duration_std_s",
    "cost_of_transport",
    "impact_peak_max_bw",
    "foot_slip_max_m",
    "tilt_max_deg",
    "yaw_error_max_deg",
    "angular_momentum_max",
)


def trial_metrics(metrics: dict | None) -> dict | None:
    """The kept scalar metrics of a summary's ``metrics`` (None when the run had none)."""
    if not metrics:
        return None
    return {key: metrics.get(key) for key in TRIAL_METRICS}


# --- the trials file ----------------------------------------------------------------------


class TrialLog:
    """Append-only JSON lines. Each record is written with one ``write`` on an O_APPEND file,
    so a line is either all there or (after a crash mid-write) a partial last line, which
    ``load`` drops."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def load(self) -> list[dict]:
        if not self.path.exists():
            return []
        data = self.path.read_bytes()
        records, good = [], 0
        for line in data.splitlines(keepends=True):
            if not line.endswith(b"\n"):
                break  # a partial last line: the write it came from did not finish
            try:
                records.append(json.loads(line))
            except json.JSONDecodeError:
                break
            good += len(line)
        if good < len(data):
            with self.path.open("r+b") as f:
                f.truncate(good)
        return records

    def append(self, record: dict) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        line = (json.dumps(record, separators=(",", ":")) + "\n").encode()
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        try:
            os.write(fd, line)
            os.fsync(fd)
        finally:
            os.close(fd)


# --- one row's search ---------------------------------------------------------------------


@dataclass
class RowSearch:
    row: Row
    search: Bisection = field(init=False)
    # values being tried: value -> seed -> survived (a seed absent = not finished)
    open: dict[float, dict[int, bool]] = field(default_factory=dict)
    # value -> whether its run depends on the seed (``Row.seed_matters``)
    _seed_matters: dict[float, bool] = field(default_factory=dict)
    running: set[tuple[float, int]] = field(default_factory=set)
    trials: list[dict] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.search = Bisection(self.row.low, self.row.high, self.row.tolerance)

    @property
    def done(self) -> bool:
        return self.search.done

    def settle(self, value: float) -> bool:
        """Resolve ``value`` if its outcome is known: any seed fell, or all survived."""
        seeds = self.open.get(value)
        if seeds is None:
            return True
        if not all(seeds.values()):
            self.search.record(value, False)
        elif len(seeds) == len(self.row.seeds):
            self.search.record(value, True)
        else:
            return False
        del self.open[value]
        return True

    def seed_matters(self, value: float) -> bool:
        """Whether the seeds at ``value`` are different runs; if not, the first seed's trial
        stands for every seed (``SweepRunner`` writes it once per seed, ``same_run_as_seed``)."""
        matters = self._seed_matters.get(value)
        if matters is None:
            matters = self._seed_matters[value] = self.row.seed_matters(value)
        return matters

    def seeds_to_run(self, value: float) -> tuple[int, ...]:
        return self.row.seeds if self.seed_matters(value) else self.row.seeds[:1]

    def next_seed(self, value: float) -> int | None:
        for seed in self.seeds_to_run(value):
            if seed not in self.open[value] and (value, seed) not in self.running:
                return seed
        return None

    def estimated_trials(self) -> int:
        halvings = max(0, math.ceil(math.log2((self.row.high - self.row.low) / self.row.tolerance)))
        # (at ``high``: a swept noise is zero at ``low``, where one run stands for every seed)
        return len(self.seeds_to_run(self.row.high)) * (2 + halvings)


@dataclass(frozen=True)
class RowResult:
    row: Row
    limit: float | None
    bracket: tuple[float | None, float | None]
    status: str  # "bracketed" | "at or above high" | "below low" | "not monotone" | "unfinished"
    trials: list[dict]

    @property
    def ratio(self) -> float | None:
        if self.limit is None or not self.row.paper:
            return None
        return self.limit / self.row.paper

    def as_dict(self) -> dict[str, Any]:
        where = {} if self.row.map is None else {"map": self.row.map, "cell": self.row.cell}
        return {
            "row": self.row.name,
            **where,
            "param": self.row.param_label,
            "limit": self.limit,
            "bracket": list(self.bracket),
            "status": self.status,
            "paper": self.row.paper,
            "ratio": self.ratio,
            "low": self.row.low,
            "high": self.row.high,
            "tolerance": self.row.tolerance,
            "seeds": list(self.row.seeds),
            **({"per_seed": list(self.row.per_seed)} if self.row.per_seed else {}),
            "trials": len(self.trials),
        }


def _result(rs: RowSearch) -> RowResult:
    s = rs.search
    passing, failing = s.bracket
    if not s.done:
        status = "unfinished"
    elif not s.monotone:
        status = "not monotone"
    elif passing is not None and passing >= rs.row.high:
        status = "at or above high"
    elif failing is not None and failing <= rs.row.low:
        status = "below low"
    else:
        status = "bracketed"
    return RowResult(rs.row, s.limit, (passing, failing), status, sorted(rs.trials, key=lambda t: t["value"]))


# --- the scheduler ------------------------------------------------------------------------

TrialCallback = Callable[[dict, bool], None]  # (record, from_resume)


class SweepRunner:
    def __init__(
        self,
        sweep: Sweep,
        directory: Path,
        jobs: int = 1,
        resume: bool = False,
        on_trial: TrialCallback | None = None,
        run: Callable[[dict, str], dict] = run_trial,
        executor: Executor | None = None,
        share_prefix: bool = True,
    ) -> None:
        """``executor`` defaults to ``jobs`` local worker processes; with one given, ``jobs``
        is unused (the executor's ``slots`` say how many trials run at once). ``share_prefix``:
        the trials of a row that sweeps only pushes' forces (``Row.sweeps_push_forces``) share
        the ticks before the push (``run_trial``'s ``share_prefix``; prefix.py); the other
        rows' trials, and every trial with ``share_prefix=False``, run from the start. A
        ``run`` of the caller's own is called as given."""
        self.sweep, self.jobs = sweep, max(1, jobs)
        self.executor = executor if executor is not None else LocalExecutor(self.jobs)
        self.log = TrialLog(directory / TRIALS_FILE)
        self.on_trial = on_trial or (lambda record, cached: None)
        self._run = run
        self._share_prefix = share_prefix
        self.rows = [RowSearch(row) for row in sweep.rows]
        self.ignored = 0  # records in the file from a different definition of a row
        existing = self.log.load()
        if existing and not resume:
            raise FileExistsError(
                f"{self.log.path} already holds {len(existing)} trials of an earlier sweep: "
                "pass --resume to continue it, or choose another --output"
            )
        self._cache: dict[tuple[str, float, int], dict] = {}
        by_row = {rs.row.name: rs for rs in self.rows}
        for record in existing:
            rs = by_row.get(record.get("row"))
            if (
                rs is None
                or record.get("fingerprint") != rs.row.fingerprint
                or canonical_cell(record.get("cell")) != canonical_cell(rs.row.cell)
            ):
                self.ignored += 1
                continue
            self._cache[(rs.row.name, float(record["value"]), int(record["seed"]))] = record
        self.resumed = len(self._cache)
        self._replayed = False

    def _replay(self) -> None:
        """Feed the trials of the file into each row's search: resolved values are recorded,
        values with some seeds missing are reopened (only the missing seeds run)."""
        for rs in self.rows:
            values = sorted({v for (name, v, _) in self._cache if name == rs.row.name})
            for value in values:
                rs.open[value] = {}
                for seed in rs.row.seeds:
                    record = self._cache.get((rs.row.name, value, seed))
                    if record is not None:
                        self._take(rs, value, seed, record, cached=True)  # settles the value if it can
                first = self._cache.get((rs.row.name, value, rs.row.seeds[0]))
                if first is not None:  # (copies cut off by an interruption are written now)
                    self._same_run(rs, value, first, cached=False)
        self._replayed = True

    @property
    def trials_done(self) -> int:
        return sum(len(rs.trials) for rs in self.rows)

    @property
    def trials_estimated(self) -> int:
        return max(self.trials_done, sum(rs.estimated_trials() for rs in self.rows))

    def _take(self, rs: RowSearch, value: float, seed: int, record: dict, cached: bool) -> None:
        rs.trials.append(record)
        self.on_trial(record, cached)
        if value in rs.open:
            rs.open[value][seed] = bool(record["survived"])
            rs.settle(value)

    def _next(self) -> tuple[RowSearch, float, int] | None:
        order = sorted(range(len(self.rows)), key=lambda i: (len(self.rows[i].running), i))
        for i in order:
            rs = self.rows[i]
            while not rs.done:
                for value in list(rs.open):
                    seed = rs.next_seed(value)
                    if seed is not None:
                        return rs, value, seed
                value = rs.search.next_value(in_flight=list(rs.open))
                if value is None:
                    break
                rs.open[value] = {}  # (every value of the trials file was reopened by _replay)
        return None

    def _record(self, rs: RowSearch, value: float, seed: int, summary: dict, wall: float) -> dict:
        where = {} if rs.row.map is None else {"map": rs.row.map, "cell": rs.row.cell}
        return {
            "sweep": self.sweep.name,
            "row": rs.row.name,
            **where,
            "fingerprint": rs.row.fingerprint,
            "param": rs.row.param_label,
            "value": value,
            "seed": seed,
            **({"per_seed": rs.row.seed_settings(seed)} if rs.row.per_seed else {}),
            "survived": not summary["fell"],
            "fall_time": summary["fall_time"],
            "fall_reason": summary["fall_reason"],
            "sim_time": summary["sim_time"],
            "duration": rs.row.duration,
            "wall_time": round(wall, 2),
            "real_time_factor": summary["real_time_factor"],
            "mean_velocity": summary["mean_velocity"],
            "distance": summary["distance"],
            "steps_taken": summary["steps_taken"],
            "max_torque_ratio": summary["max_torque_ratio"],
            "qp_failures": summary["qp_failures"],
            "qp_slack_ticks": summary.get("qp_slack_ticks", 0),
            "qp_backup_ticks": summary.get("qp_backup_ticks", 0),
            "mpc_unconverged_ticks": summary.get("mpc_unconverged_ticks", 0),
            "mpc_held_ticks": summary.get("mpc_held_ticks", 0),
            "prefix_s": summary.get("prefix_s", 0.0),
            "metrics": trial_metrics(summary.get("metrics")),
            "finished_at": time.strftime("%Y-%m-%dT%H:%M:%S"),
        }

    def run(self) -> list[RowResult]:
        """Run to the end. On Ctrl-C: the trials that had finished (also those the executor
        holds but had not yet handed over) are written to the file, the executor stops every
        trial still running (and a local Ray that walkctl started), and KeyboardInterrupt is
        raised again. On an error in a trial: the same, then :class:`SweepError`. (A second
        Ctrl-C while finished trials are being written interrupts that, not the stopping.)"""
        executor = self.executor
        running: dict[int, tuple[RowSearch, float, int, float]] = {}
        landing: list[tuple[int, Finished]] = []  # collected from the executor, not yet written
        if not self._replayed:
            self._replay()
        try:
            executor.open()
            ticket = 0
            while True:
                while len(running) < executor.slots and (item := self._next()) is not None:
                    rs, value, seed = item
                    tree = rs.row.tree_at(value, seed)
                    source = f"{rs.row.source} [row {rs.row.name!r}, value {value:g}, seed {seed}]"
                    ticket += 1
                    executor.submit(ticket, self._trial_fn(rs.row), tree, source)
                    running[ticket] = (rs, value, seed, time.monotonic())
                    rs.running.add((value, seed))
                if not running:
                    break
                landing += executor.collect(timeout=0.5)
                while landing:
                    key, finished = landing.pop(0)
                    self._land(finished, running.pop(key))
        except BaseException:  # Ctrl-C, an error in a trial, anything: keep what finished, stop the rest
            try:
                self._salvage(landing, running)
            finally:
                executor.abort()
            raise
        executor.close()
        return [_result(rs) for rs in self.rows]

    def _trial_fn(self, row: Row) -> Callable[[dict, str], dict]:
        if self._run is not run_trial:
            return self._run
        return functools.partial(run_trial, share_prefix=self._share_prefix and row.sweeps_push_forces)

    def _salvage(self, landing: list[tuple[int, Finished]], running: dict) -> None:
        """Write the trials that finished but were not yet written when the sweep was stopped:
        those collected before (the rest of a batch) and those the executor still holds. One
        that ended in an error is skipped (the sweep is stopping anyway)."""
        try:
            held = self.executor.collect(timeout=0)
        except Exception:  # (the workers or the cluster are gone: nothing more to get)
            held = []
        for key, finished in [*landing, *held]:
            if key in running:
                try:
                    self._land(finished, running.pop(key))
                except SweepError:
                    pass

    def _land(self, finished: Finished, item: tuple[RowSearch, float, int, float]) -> None:
        rs, value, seed, started = item
        rs.running.discard((value, seed))
        err = finished.error
        if isinstance(err, WalkctlError):
            raise SweepError(f"row {rs.row.name!r}, value {value:g}, seed {seed}: {err}") from None
        if err is not None:  # a crashed worker or an unexpected error in the simulation
            raise SweepError(f"row {rs.row.name!r}, value {value:g}, seed {seed}: {type(err).__name__}: {err}") from err
        record = self._record(rs, value, seed, finished.summary, time.monotonic() - started)
        self.log.append(record)
        self._take(rs, value, seed, record, cached=False)
        if seed == rs.row.seeds[0]:
            self._same_run(rs, value, record, cached=False)

    def _same_run(self, rs: RowSearch, value: float, record: dict, cached: bool) -> None:
        """Where the seed changes nothing, the first seed's trial written for the other seeds
        (``same_run_as_seed``), so that the file and the report have every seed's outcome."""
        if rs.seed_matters(value):
            return
        written = {int(t["seed"]) for t in rs.trials if float(t["value"]) == value}
        for other in rs.row.seeds[1:]:
            if other not in written:
                copy = {**record, "seed": other, "same_run_as_seed": record["seed"]}
                self.log.append(copy)
                self._take(rs, value, other, copy, cached)
