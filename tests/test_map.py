"""Map sweeps (``grid:``): the cells a grid makes, the impulse and delta-v of a push limit, the
scheduler running cells side by side and resuming them (synthetic outcomes, no simulation),
and a real tiny map end to end on the command line (map.json, map.png, --resume)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from conftest import synthetic_summary, tiny_stand_experiment

from walkctl.config import ConfigError
from walkctl.sweep.executors import Finished
from walkctl.sweep.maps import (
    build_map,
    delta_v,
    direction_axis,
    model_mass,
    plot_map,
    push_impulse,
    pushes_sized_by,
    robot_mass,
)
from walkctl.sweep.report import write_reports
from walkctl.sweep.runner import TRIALS_FILE, SweepRunner, TrialLog
from walkctl.sweep.suite import axis_labels, cell_name, grid_cells, is_suite_file, load_suite, single_sweep

ROOT = Path(__file__).resolve().parents[1]
EXPERIMENTS = ROOT / "experiments"

# --- the cells --------------------------------------------------------------------------------


def test_cells_are_every_combination_the_first_axis_slowest() -> None:
    grid = {"a.phase": [0.0, 0.5], "a.direction_deg": [0, 90, 180]}
    cells = grid_cells(grid)
    assert len(cells) == 6
    assert cells[:3] == [{"a.phase": 0.0, "a.direction_deg": d} for d in (0, 90, 180)]
    assert cells[3] == {"a.phase": 0.5, "a.direction_deg": 0}
    assert grid_cells({"x": ["pelvis"]}) == [{"x": "pelvis"}]


def test_axis_labels_are_short_and_distinct() -> None:
    assert axis_labels(["perturbations.pushes.0.duration", "world.friction"]) == {
        "perturbations.pushes.0.duration": "duration",
        "world.friction": "friction",
    }
    assert axis_labels(["perturbations.pushes.0.force.1", "perturbations.pushes.1.force.1"]) == {
        "perturbations.pushes.0.force.1": "pushes.0.force.1",
        "perturbations.pushes.1.force.1": "pushes.1.force.1",
    }
    labels = axis_labels(["a.link", "b.duration"])
    assert cell_name("row", {"a.link": "pelvis", "b.duration": 0.25}, labels) == "row [link=pelvis, duration=0.25]"


def _suite(tmp_path: Path, row: dict, **top) -> Path:
    path = tmp_path / "suite.yaml"
    path.write_text(
        yaml.safe_dump({"name": "maps", "experiment": str(EXPERIMENTS / "stand.yaml"), **top, "rows": [row]})
    )
    return path


PUSH_ROW = {
    "name": "push",
    "set": {"duration": 1.0, "perturbations.pushes": [{"start": 0.1, "duration": 0.3, "force": [0, 0, 0]}]},
    "param": "perturbations.pushes.0.force.0",
    "low": 0,
    "high": 800,
    "tolerance": 100,
}


def test_a_suite_row_with_a_grid_is_one_row_per_cell_coordinates_over_the_set(tmp_path: Path) -> None:
    row = {**PUSH_ROW, "grid": {"perturbations.pushes.0.duration": [0.1, 0.2], "world.friction": [0.5, 0.8, 1.0]}}
    plan = load_suite(_suite(tmp_path, row))
    (spec,) = plan.maps
    assert len(plan.rows) == 6 and spec.cells == plan.rows and spec.name == "push"
    assert plan.rows[0].name == "push [duration=0.1, friction=0.5]"
    for cell, coords in zip(plan.rows, grid_cells(row["grid"]), strict=True):
        assert cell.map == "push" and cell.cell == coords
        exp = cell.experiment_at(400, 0)
        assert exp.perturbations.pushes[0].duration == coords["perturbations.pushes.0.duration"]  # over the set
        assert exp.world.friction == coords["world.friction"]
        assert exp.perturbations.pushes[0].force[0] == 400
    assert len({c.fingerprint for c in plan.rows}) == 6


def test_a_top_level_sweep_file_may_have_a_grid(tmp_path: Path) -> None:
    path = tmp_path / "one.yaml"
    one = {k: v for k, v in PUSH_ROW.items() if k != "name"}
    path.write_text(
        yaml.safe_dump({"experiment": "stand", **one, "grid": {"perturbations.pushes.0.link": ["pelvis", "utorso"]}})
    )
    assert is_suite_file(path)  # (the command line takes it as a sweep file, not an experiment)
    plan = load_suite(path)
    assert plan.name == "one" and [r.cell for r in plan.rows] == [
        {"perturbations.pushes.0.link": "pelvis"},
        {"perturbations.pushes.0.link": "utorso"},
    ]
    assert plan.rows[1].experiment_at(0, 0).perturbations.pushes[0].link == "utorso"
    del one["tolerance"]  # as on the command line: (high - low) / 32
    path.write_text(yaml.safe_dump({"experiment": "stand", **one}))
    (row,) = load_suite(path).rows
    assert row.tolerance == 25 and row.cell is None


@pytest.mark.parametrize(
    ("grid", "message"),
    [
        ({"world.friction": []}, "empty list"),
        ({"world.friction": [0.5, 0.5]}, "repeated"),
        ({"perturbations.pushes.0.force": [[1, 0, 0]]}, "overlaps the swept param"),
        ({"world.fricton": [0.5]}, "fricton"),  # a typo: the cell's experiment is invalid
        ({"world.friction": [0.5, -1]}, "friction=-1"),  # a value out of range names its cell
    ],
)
def test_bad_grids_fail_before_any_trial(tmp_path: Path, grid: dict, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        load_suite(_suite(tmp_path, {**PUSH_ROW, "grid": grid}))


def test_the_command_line_may_not_set_a_grid_axis(tmp_path: Path) -> None:
    path = _suite(tmp_path, {**PUSH_ROW, "grid": {"world.friction": [0.5, 1.0]}})
    with pytest.raises(ConfigError, match="axis of the grid"):
        load_suite(path, ["world.friction=0.7"])
    assert len(load_suite(path, ["world.engine=mujoco"]).rows) == 2


def test_a_single_sweep_takes_a_grid(tmp_path: Path) -> None:
    tiny = tiny_stand_experiment(tmp_path, 1.0)
    grid = {"perturbations.pushes.0.duration": [0.1, 0.3]}
    plan = single_sweep(tiny, "perturbations.pushes.0.force.0", 0, 100, 10, 1, [], grid)
    assert [r.cell for r in plan.rows] == grid_cells(grid) and plan.maps[0].axes == grid
    assert plan.name.endswith("-map")
    with pytest.raises(ConfigError, match="axis of the grid"):
        single_sweep(tiny, "perturbations.pushes.0.force.0", 0, 100, 10, 1, ["perturbations.pushes.0.duration=1"], grid)
    with pytest.raises(ConfigError, match="overlaps"):
        single_sweep(tiny, "perturbations.pushes.0.force.0", 0, 100, 10, 1, [], {"perturbations.pushes.0.force.0": [1]})


def test_grid_on_the_command_line_is_checked_before_any_trial(tmp_path: Path) -> None:
    def sweep(*args: str) -> subprocess.CompletedProcess:
        out = ["--output", str(tmp_path / "out")]
        return subprocess.run([sys.executable, "-m", "walkctl", "sweep", *args, *out], cwd=ROOT, capture_output=True,
                              text=True)  # fmt: skip

    suite = sweep("experiments/tolerance.yaml", "--grid", "world.friction=[0.5,1]")
    assert suite.returncode == 2 and "--grid belong in the file" in suite.stderr
    tiny = str(tiny_stand_experiment(tmp_path, 1.0))
    one = ["--param", "perturbations.pushes.0.force.0", "--low", "0", "--high", "10"]
    assert "non-empty list" in sweep(tiny, *one, "--grid", "world.friction=0.5").stderr
    bad = sweep(tiny, *one, "--grid", "world.friction=[0.5,-2]")
    assert bad.returncode == 2 and "friction=-2" in bad.stderr and "Traceback" not in bad.stderr
    assert not (tmp_path / "out").exists()


# --- impulse and delta-v ------------------------------------------------------------------------


def test_push_sizes_impulse_and_delta_v() -> None:
    assert pushes_sized_by({"perturbations.pushes.0.force.1": 1.0}) == {0: "force"}
    assert pushes_sized_by({"perturbations.pushes.2.magnitude": 1.0}) == {2: "magnitude"}
    assert pushes_sized_by({"perturbations.pushes.0.force.0": 1.0, "perturbations.pushes.0.force.1": -1.0}) == {
        0: "force"
    }
    assert pushes_sized_by({"perturbations.pushes.0.duration": 1.0}) is None
    assert pushes_sized_by({"perturbations.pushes.0.force.0": 1.0, "robot.added_mass.pelvis": 1.0}) is None
    tree = {
        "name": "t",
        "duration": 1.0,
        "robot": {"added_mass": {"pelvis": 2.0}},
        "perturbations": {"pushes": [{"start": 0.1, "duration": 0.5, "force": [30.0, -40.0, 0.0]}]},
    }
    assert push_impulse(tree, {0: "force"}) == pytest.approx(25.0)  # |(30, -40, 0)| N x 0.5 s
    assert push_impulse({"perturbations": {"pushes": [{"magnitude": -60.0, "duration": 0.25}]}}, {0: "magnitude"}) == 15
    mass = model_mass("atlas_v3")
    assert 140 < mass < 160
    assert robot_mass(tree) == pytest.approx(mass + 2.0)
    assert delta_v(25.0, 125.0) == pytest.approx(0.2)


# --- the scheduler on synthetic outcomes ------------------------------------------------------


def cell_outcome(tree: dict, source: str) -> dict:
    """Falls above a force limit set by the push's duration and the friction (every cell its own)."""
    push = tree["perturbations"]["pushes"][0]
    limit = 60.0 / push["duration"] * tree["world"]["friction"]
    return synthetic_summary(push["force"][0] > limit, 0.5)


class InProcess:
    """The executor interface, trials run when collected (all of them); records which cells were
    in flight together."""

    def __init__(self, slots: int) -> None:
        self.slots, self.pending, self.together = slots, {}, []

    def describe(self) -> str:
        return "in process"

    def open(self) -> None: ...

    def submit(self, key, fn, tree, source) -> None:
        self.pending[key] = (fn, tree, source)
        cells = {
            (t["perturbations"]["pushes"][0]["duration"], t["world"]["friction"]) for _, t, _ in self.pending.values()
        }
        self.together.append(len(cells))

    @property
    def running(self) -> int:
        return len(self.pending)

    def collect(self, timeout: float):
        out = [(k, Finished(summary=fn(t, s))) for k, (fn, t, s) in self.pending.items()]
        self.pending.clear()
        return out

    def close(self) -> None: ...

    def abort(self) -> None:
        self.pending.clear()


def _synthetic_map(tmp_path: Path):
    row = {
        **PUSH_ROW,
        "tolerance": 10,
        "grid": {"perturbations.pushes.0.duration": [0.2, 0.4], "world.friction": [0.5, 1.0]},
    }
    return load_suite(_suite(tmp_path, row))


def test_cells_run_side_by_side_and_each_finds_its_limit(tmp_path: Path) -> None:
    plan = _synthetic_map(tmp_path)
    pool = InProcess(slots=3)
    results = SweepRunner(plan, tmp_path / "out", run=cell_outcome, executor=pool).run()
    assert max(pool.together) == 3, "trials of different cells were not in flight together"
    data = build_map(plan.maps[0], results)
    assert list(data) == ["name", "param", "axes", "low", "high", "tolerance", "seeds", "robot_mass", "cells"]
    assert [c["coords"] for c in data["cells"]] == grid_cells(data["axes"])
    records = TrialLog(tmp_path / "out" / TRIALS_FILE).load()
    for cell in data["cells"]:
        coords = cell["coords"]
        true = 60.0 / coords["perturbations.pushes.0.duration"] * coords["world.friction"]
        assert cell["status"] == "bracketed" and true - 10 <= cell["limit"] <= true
        assert cell["fell"] - cell["survived"] <= 10 and cell["survived"] == cell["limit"]
        mine = [r for r in records if r["cell"] == coords]
        assert cell["trials"] == len(mine) and all(r["map"] == "push" for r in mine)
        assert cell["limit"] == max(r["value"] for r in mine if r["survived"])
        assert cell["impulse"] == pytest.approx(cell["limit"] * coords["perturbations.pushes.0.duration"])
        assert cell["delta_v"] == pytest.approx(cell["impulse"] / data["robot_mass"], rel=1e-5)


def test_an_interrupted_map_resumes_cell_by_cell(tmp_path: Path) -> None:
    plan = _synthetic_map(tmp_path)
    landed = []

    def stop_after_seven(record: dict, cached: bool) -> None:
        landed.append(record)
        if len(landed) == 7:
            raise KeyboardInterrupt

    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt):
        SweepRunner(plan, out, run=cell_outcome, executor=InProcess(2), on_trial=stop_after_seven).run()
    before = TrialLog(out / TRIALS_FILE).load()
    assert len(before) >= 7 and len({json.dumps(r["cell"], sort_keys=True) for r in before}) >= 2
    resumed = SweepRunner(plan, out, resume=True, run=cell_outcome, executor=InProcess(2))
    assert resumed.resumed == len(before) and resumed.ignored == 0
    results = resumed.run()
    after = TrialLog(out / TRIALS_FILE).load()
    keys = [(r["row"], r["value"], r["seed"]) for r in after]
    assert len(set(keys)) == len(keys), "a finished trial was repeated"
    fresh = SweepRunner(plan, tmp_path / "fresh", run=cell_outcome, executor=InProcess(1)).run()
    assert [c["limit"] for c in build_map(plan.maps[0], results)["cells"]] == [
        c["limit"] for c in build_map(plan.maps[0], fresh)["cells"]
    ]
    # a trial whose cell coordinates are not the row's is not taken for it
    bad = dict(after[0], cell={"perturbations.pushes.0.duration": 9.0, "world.friction": 9.0})
    TrialLog(out / TRIALS_FILE).append(bad)
    assert SweepRunner(plan, out, resume=True, run=cell_outcome, executor=InProcess(1)).ignored == 1


def test_a_suite_with_two_maps_and_a_plain_row_writes_a_map_file_each(tmp_path: Path) -> None:
    grid = {"perturbations.pushes.0.duration": [0.2, 0.4]}
    rows = [
        {**PUSH_ROW, "name": "by duration", "tolerance": 50, "grid": grid},
        {**PUSH_ROW, "name": "by friction", "tolerance": 50, "grid": {"world.friction": [0.5, 1.0]}},
        {**PUSH_ROW, "name": "plain", "tolerance": 50},
    ]
    path = tmp_path / "suite.yaml"
    path.write_text(yaml.safe_dump({"name": "two", "experiment": str(EXPERIMENTS / "stand.yaml"), "rows": rows}))
    plan = load_suite(path)
    assert [m.name for m in plan.maps] == ["by duration", "by friction"] and len(plan.rows) == 5
    results = SweepRunner(plan, tmp_path / "out", run=cell_outcome, executor=InProcess(2)).run()
    written = write_reports(tmp_path / "out", plan.name, results, "walkctl sweep suite.yaml", 1.0, plan.maps)
    names = sorted(p.name for p in written)
    assert "map-by_duration.json" in names and "map-by_friction.png" in names and "map.json" not in names
    data = json.loads((tmp_path / "out" / "map-by_friction.json").read_text())
    assert [c["coords"] for c in data["cells"]] == [{"world.friction": 0.5}, {"world.friction": 1.0}]
    assert "plain" in (tmp_path / "out" / "results.md").read_text()


def test_direction_axes_make_a_polar_map(tmp_path: Path) -> None:
    axes = {"p.phase": [0.1, 0.5], "p.direction_deg": [0, 90, 180, 270]}
    assert direction_axis(axes) == "p.direction_deg"
    assert direction_axis({"p.phase": [0.1]}) is None

    def cell(coords: dict, limit: float | None) -> dict:
        status = "below low" if limit is None else "bracketed"
        return {"coords": coords, "limit": limit, "survived": limit, "fell": 200.0, "trials": 4, "status": status}

    cells = [cell(c, None if c["p.direction_deg"] == 180 else 100 + 50 * c["p.phase"]) for c in grid_cells(axes)]
    data = {"name": "m", "param": "p.magnitude", "axes": axes, "low": 0.0, "high": 300.0, "cells": cells}
    assert plot_map(tmp_path / "polar.png", data).stat().st_size > 1000
    one = [cell({"p.phase": 0.1}, 120), cell({"p.phase": 0.5}, 150)]
    line = {**data, "axes": {"p.phase": [0.1, 0.5]}, "cells": one}
    assert plot_map(tmp_path / "line.png", line).stat().st_size > 1000


# --- the command line, real physics -----------------------------------------------------------


def test_a_tiny_map_end_to_end_and_resumed(tmp_path: Path) -> None:
    """stand, 1 s, a 0.1 s or 0.3 s push on the pelvis or the torso: 4 cells of 3 trials (0,
    1600, 800 N), 2 workers."""
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "walkctl", "sweep", str(tiny_stand_experiment(tmp_path, 1.0))]
    cmd += ["--param", "perturbations.pushes.0.force.0", "--low", "0", "--high", "1600", "--tolerance", "800"]
    cmd += [
        "--grid",
        "perturbations.pushes.0.duration=[0.1,0.3]",
        "--grid",
        "perturbations.pushes.0.link=[pelvis,utorso]",
    ]
    cmd += ["--jobs", "2", "--output", str(out)]
    start = time.monotonic()
    first = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=240)
    assert first.returncode == 0, first.stderr[-3000:]
    wall = time.monotonic() - start
    data = json.loads((out / "map.json").read_text())
    assert data["param"] == "perturbations.pushes.0.force.0"
    assert data["axes"] == {
        "perturbations.pushes.0.duration": [0.1, 0.3],
        "perturbations.pushes.0.link": ["pelvis", "utorso"],
    }
    assert [c["coords"] for c in data["cells"]] == grid_cells(data["axes"])
    records = TrialLog(out / TRIALS_FILE).load()
    assert sum(c["trials"] for c in data["cells"]) == len(records)
    for cell in data["cells"]:
        mine = [r for r in records if r["cell"] == cell["coords"]]
        assert len(mine) == cell["trials"] >= 2
        passed = [r["value"] for r in mine if r["survived"]]
        failed = [r["value"] for r in mine if not r["survived"]]
        assert cell["survived"] == (max(passed) if passed else None)
        assert cell["fell"] == (min(failed) if failed else None)
        assert cell["limit"] in (*passed, None)
        if cell["limit"] is not None:
            duration = cell["coords"]["perturbations.pushes.0.duration"]
            assert cell["impulse"] == pytest.approx(cell["limit"] * duration)
            assert cell["delta_v"] == pytest.approx(cell["impulse"] / data["robot_mass"], rel=1e-4)
            assert math.isclose(data["robot_mass"], model_mass("atlas_v3"), rel_tol=1e-4)
    assert (out / "map.png").stat().st_size > 1000
    assert "impulse [N s]" in first.stdout and "utorso" in first.stdout  # the per-cell table

    (out / "map.json").unlink()
    (out / "map.png").unlink()
    again = subprocess.run([*cmd, "--resume"], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert again.returncode == 0, again.stderr[-3000:]
    assert TrialLog(out / TRIALS_FILE).load() == records, "resume ran new trials"
    assert json.loads((out / "map.json").read_text()) == data
    assert (out / "map.png").exists()
    print(f"map sweep: {len(records)} trials in {wall:.1f} s")


MAP_FILES = ("push_map", "push_map_quick", "push_map_stepping", "push_map_stepping_quick")


@pytest.mark.parametrize("name", MAP_FILES)
def test_bundled_push_maps_cover_8_directions_and_both_swings(name: str) -> None:
    """Issue #15: 8 directions x 4 places in the gait, the right and the left foot swinging."""
    from walkctl.sweep.maps import push_placement

    plan = load_suite(ROOT / "experiments" / f"{name}.yaml", [])
    (spec,) = plan.maps
    assert len(spec.cells) == 32 and len(spec.axes["perturbations.pushes.0.direction_deg"]) == 8
    swings = {push_placement(row.tree_at(row.low, 0), 0)[1] for row in spec.cells}
    assert swings == {"left", "right"}
    durations = {push_placement(row.tree_at(row.low, 0), 0)[0] for row in spec.cells}
    assert durations == ({0.1} if name.endswith("quick") else {0.5})


def test_direction_summary_takes_the_weakest_phase_beside_the_paper_and_ihmc() -> None:
    from walkctl.sweep.maps import direction_summary, direction_text

    def cell(direction: float, step: int, limit: float, swing: str) -> dict:
        return {
            "coords": {"d.direction_deg": direction, "d.at_step": step},
            "limit": limit,
            "survived": limit,
            "fell": limit + 5,
            "trials": 8,
            "status": "bracketed",
            "impulse": limit * 0.1,
            "delta_v": limit * 0.1 / 148.0,
            "push_duration": 0.1,
            "swing": swing,
        }

    data = {
        "name": "m",
        "param": "d.magnitude",
        "axes": {"d.direction_deg": [0, 90], "d.at_step": [10, 11]},
        "robot_mass": 148.0,
        "paper": 40.0,
        "cells": [
            cell(0, 10, 900, "right"),
            cell(0, 11, 700, "left"),
            cell(90, 10, 300, "right"),
            cell(90, 11, 500, "left"),
        ],
    }
    forward, left = direction_summary(data)
    assert forward["limit"] == 700 and forward["weakest"] == {"d.at_step": 11}
    assert forward["ihmc"] == "quick forward" and forward["ihmc_delta_v"] == 0.8
    assert math.isclose(forward["paper_delta_v"], 40 * 0.1 / 148, abs_tol=1e-4)
    # pushed left with the right foot swinging: towards the stance foot, IHMC's inward case
    assert left["limit"] == 300 and left["swing"] == "right" and left["ihmc"] == "quick inward"
    assert left["ihmc_delta_v"] == 0.3
    text = direction_text(data)
    assert "weakest" in text and "0.3 m/s (quick inward)" in text
