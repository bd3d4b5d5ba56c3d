"""What a sweep searches: one row per parameter, each resolved to a base experiment tree that
every trial of the row copies, sets the swept value into, and validates.

A sweep is one parameter of one experiment (``walkctl sweep EXP --param ...``, or a sweep file
with ``param:`` at its top level) or a suite file (``rows:``). A row (or the single sweep) may
add ``grid:``, parameter path -> list of values: it becomes a *map*, one row per combination of
the values (a *cell*, the coordinates set on top of the row's ``set``), each bisected like any
row. Everything is checked here, before any trial starts: each row's (each cell's) base
experiment is validated with the swept value at ``low`` and at ``high``, so an unknown
parameter path, a bad link name or an out-of-range end is a :class:`ConfigError` (exit 2).
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from walkctl.config import (
    PUSH_FORCE_FIELDS,
    ConfigError,
    Experiment,
    parse_override,
    read_tree,
    set_path,
    validate_tree,
)
from walkctl.resources import resolve_experiment


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


#: ``param`` is one dotted path, a list of paths set to the same value, or a mapping of path to
#: coefficient (the value times the coefficient goes to each path: a thigh made longer by as
#: much as the shank is made shorter is ``{robot.link_length.l_uleg: 1, robot.link_length.l_lleg: -1}``).
ParamSpec = str | list[str] | dict[str, float]

#: ``grid`` maps a parameter path to the values it takes across the map (any YAML values: numbers,
#: link names, vectors); the cells are every combination.
GridSpec = dict[str, list[Any]]


def _check_grid(grid: GridSpec | None, param: ParamSpec) -> None:
    if grid is None:
        return
    if not grid:
        raise ValueError("grid: at least one parameter path -> list of values")
    for path, values in grid.items():
        if not path or not all(path.split(".")):
            raise ValueError(f"grid: {path!r} is not a dotted parameter path")
        if not values:
            raise ValueError(f"grid: {path}: an empty list of values")
        seen = [json.dumps(v, sort_keys=True) for v in values]
        if len(set(seen)) != len(seen):
            raise ValueError(f"grid: {path}: a value is repeated ({values})")
    swept = set(_param_map(param))
    for path in grid:
        if any(path == p or p.startswith(path + ".") or path.startswith(p + ".") for p in swept):
            raise ValueError(f"grid: {path} overlaps the swept param ({', '.join(sorted(swept))})")


#: ``per_seed`` lists one mapping of parameter path -> value per seed: seed k's trials set the
#: k-th mapping on top of everything else (a walking push at step 10 for seed 0, 12 for seed 1,
#: ...), so a value passes only if the robot survives in every one of those states.
PerSeedSpec = list[dict[str, Any]]


def _check_per_seed(per_seed: PerSeedSpec | None, seeds: int | None, param: ParamSpec, grid: GridSpec | None) -> None:
    if per_seed is None:
        return
    if not per_seed or not all(per_seed):
        raise ValueError("per_seed: one non-empty mapping of parameter path -> value per seed")
    if seeds is not None and seeds != len(per_seed):
        raise ValueError(f"per_seed has {len(per_seed)} entries but seeds is {seeds}: give one entry per seed")
    fixed = set(_param_map(param)) | set(grid or {})
    for entry in per_seed:
        for path in entry:
            if not path or not all(path.split(".")):
                raise ValueError(f"per_seed: {path!r} is not a dotted parameter path")
            if any(path == p or p.startswith(path + ".") or path.startswith(p + ".") for p in fixed):
                raise ValueError(f"per_seed: {path} overlaps the swept param or a grid axis")


class RowConfig(_Strict):
    name: str
    param: ParamSpec
    low: float
    high: float
    tolerance: float = Field(gt=0)
    paper: float | None = None
    experiment: str | None = None  # relative to the suite file's folder, or to the working folder
    set: dict[str, Any] = Field(default_factory=dict)
    seeds: int | None = Field(default=None, ge=1)
    grid: GridSpec | None = None  # a map: bisect in every combination of these values
    per_seed: PerSeedSpec | None = None  # one mapping path -> value per seed, set on that seed's trials

    @field_validator("param")
    @classmethod
    def _non_empty(cls, value: ParamSpec) -> ParamSpec:
        if not value:
            raise ValueError("a dotted parameter path, a list of them, or a mapping path -> coefficient")
        return value

    @model_validator(mode="after")
    def _range(self) -> RowConfig:
        if not self.high > self.low:
            raise ValueError(f"high ({self.high}) must be greater than low ({self.low})")
        _check_grid(self.grid, self.param)
        _check_per_seed(self.per_seed, self.seeds, self.param, self.grid)
        return self


class SweepFileConfig(_Strict):
    """A sweep file without ``rows:``: one parameter of one experiment, the fields of a row at
    the top level (``tolerance`` defaults to (high - low) / 32 as on the command line)."""

    name: str | None = None  # default: the file's stem
    experiment: str
    param: ParamSpec
    low: float
    high: float
    tolerance: float | None = Field(default=None, gt=0)
    paper: float | None = None
    set: dict[str, Any] = Field(default_factory=dict)
    seeds: int | None = Field(default=None, ge=1)  # default 1, or one per ``per_seed`` entry
    grid: GridSpec | None = None
    per_seed: PerSeedSpec | None = None

    @model_validator(mode="after")
    def _range(self) -> SweepFileConfig:
        if not self.high > self.low:
            raise ValueError(f"high ({self.high}) must be greater than low ({self.low})")
        if not self.param:
            raise ValueError("param: a dotted parameter path, a list of them, or a mapping path -> coefficient")
        _check_grid(self.grid, self.param)
        _check_per_seed(self.per_seed, self.seeds, self.param, self.grid)
        return self


class SuiteConfig(_Strict):
    name: str
    experiment: str | None = None
    seeds: int = Field(default=1, ge=1)
    set: dict[str, Any] = Field(default_factory=dict)  # applied to every row's experiment first
    rows: list[RowConfig] = Field(min_length=1)

    @model_validator(mode="after")
    def _unique_and_based(self) -> SuiteConfig:
        names = [r.name for r in self.rows]
        dupes = sorted({n for n in names if names.count(n) > 1})
        if dupes:
            raise ValueError(f"row names must be unique; repeated: {dupes}")
        for row in self.rows:
            if row.experiment is None and self.experiment is None:
                raise ValueError(f"row {row.name!r}: no experiment (set one for the suite or for the row)")
        return self


#: A path to a push's force field (``config.PUSH_FORCE_FIELDS``, a force by component too), as a
#: row's param names it.
_PUSH_FORCE_PATH = re.compile(rf"perturbations\.pushes\.\d+\.({'|'.join(PUSH_FORCE_FIELDS)})(\.[0-2])?")


@dataclass(frozen=True)
class Row:
    """One resolved search: the base tree (row's ``set`` applied), the parameter's paths and
    coefficients, the range, seeds, and a fingerprint of all that (for ``--resume``)."""

    name: str
    base_tree: dict
    source: str
    param: dict[str, float]
    low: float
    high: float
    tolerance: float
    seeds: tuple[int, ...]
    paper: float | None
    duration: float
    map: str | None = None  # the map (the gridded row's name) this row is a cell of
    cell: dict[str, Any] | None = None  # the cell's coordinates: grid path -> value
    per_seed: tuple[dict[str, Any], ...] = ()  # the k-th seed's own settings (``per_seed:``), if any

    @property
    def param_label(self) -> str:
        return ", ".join(p if c == 1 else f"{c:g} x {p}" for p, c in self.param.items())

    @property
    def sweeps_push_forces(self) -> bool:
        """Whether the swept paths are all pushes' force fields (``PUSH_FORCE_FIELDS``): the
        row's values then run the same ticks up to the first push, and its trials can share them
        (prefix.py)."""
        return all(_PUSH_FORCE_PATH.fullmatch(path) for path in self.param)

    @property
    def fingerprint(self) -> str:
        fields = [self.base_tree, self.param, self.low, self.high, self.tolerance]
        if self.per_seed:  # (rows without it keep the fingerprints of their trials files)
            fields.append(list(self.per_seed))
        text = json.dumps(fields, sort_keys=True)
        return hashlib.sha1(text.encode()).hexdigest()[:12]

    def seed_settings(self, seed: int) -> dict[str, Any]:
        """The settings ``per_seed`` gives this seed's trials (empty without ``per_seed``)."""
        return self.per_seed[self.seeds.index(seed)] if self.per_seed else {}

    def seed_matters(self, value: float) -> bool:
        """Whether the seeds at ``value`` are different runs: always with ``per_seed``, else
        where the experiment draws from its seed (``Experiment.seed_matters``)."""
        return bool(self.per_seed) or self.experiment_at(value, self.seeds[0]).seed_matters

    def tree_at(self, value: float, seed: int) -> dict:
        tree = copy.deepcopy(self.base_tree)
        for path, coefficient in self.param.items():
            set_path(tree, path, _plain(coefficient * value))
        for path, setting in self.seed_settings(seed).items():
            set_path(tree, path, copy.deepcopy(setting), origin=f"row {self.name!r}: per_seed: ")
        tree["seed"] = seed
        return tree

    def experiment_at(self, value: float, seed: int) -> Experiment:
        return validate_tree(self.tree_at(value, seed), f"{self.source} [row {self.name!r}, value {value:g}]")


@dataclass(frozen=True)
class MapSpec:
    """A gridded row: its cells (rows, in the order of :func:`grid_cells`) and the axes."""

    name: str
    axes: dict[str, list[Any]]
    cells: tuple[Row, ...]

    @property
    def param(self) -> dict[str, float]:
        return self.cells[0].param

    @property
    def param_label(self) -> str:
        return self.cells[0].param_label


@dataclass(frozen=True)
class Sweep:
    name: str
    rows: tuple[Row, ...]
    maps: tuple[MapSpec, ...] = ()


def grid_cells(grid: Mapping[str, Sequence[Any]]) -> list[dict[str, Any]]:
    """Every combination of the grid's values, the first axis varying slowest."""
    paths = list(grid)
    return [dict(zip(paths, combo, strict=True)) for combo in itertools.product(*(grid[p] for p in paths))]


def axis_labels(paths: Sequence[str]) -> dict[str, str]:
    """A short name per axis: the shortest tail of its path that is not only list indices and
    that no other axis shares (``perturbations.pushes.0.duration`` -> ``duration``,
    ``perturbations.pushes.0.force.1`` -> ``force.1``, or ``pushes.0.force.1`` beside
    ``perturbations.pushes.1.force.1``)."""
    out = {}
    for path in paths:
        keys = path.split(".")
        for n in range(1, len(keys) + 1):
            tail = ".".join(keys[-n:])
            if keys[-n].lstrip("-").isdigit():
                continue  # (a tail that starts with a list index says too little)
            if not any(o != path and (o == tail or o.endswith("." + tail)) for o in paths):
                break
        out[path] = tail
    return out


def format_value(value: Any) -> str:
    return value if isinstance(value, str) else json.dumps(value)


def cell_name(name: str, coords: Mapping[str, Any], labels: Mapping[str, str]) -> str:
    return f"{name} [" + ", ".join(f"{labels[p]}={format_value(v)}" for p, v in coords.items()) + "]"


def canonical_cell(coords: Mapping[str, Any] | None) -> str | None:
    """The cell's coordinates as a string, for matching the trials of a file (JSON turns tuples
    into lists and keeps the rest)."""
    return None if coords is None else json.dumps(coords, sort_keys=True)


def _plain(value: float) -> float | int:
    return int(value) if float(value).is_integer() and abs(value) < 2**53 else float(value)


def _param_map(spec: ParamSpec) -> dict[str, float]:
    if isinstance(spec, str):
        return {spec: 1.0}
    if isinstance(spec, list):
        return dict.fromkeys(spec, 1.0)
    return {k: float(v) for k, v in spec.items()}


def _resolve_row(
    name: str,
    experiment: Path,
    sets: dict[str, Any],
    param: ParamSpec,
    low: float,
    high: float,
    tolerance: float,
    seeds: int,
    paper: float | None,
    where: str,
    cell: Mapping[str, Any] | None = None,
    per_seed: Sequence[Mapping[str, Any]] = (),
) -> Row:
    tree = read_tree(experiment)
    for path, value in sets.items():  # (copies: the cells of a map must not share a pushes list)
        set_path(tree, path, copy.deepcopy(value), origin=f"{where}: set: ")
    for path, value in (cell or {}).items():  # the cell's coordinates, on top of every set
        set_path(tree, path, copy.deepcopy(value), origin=f"{where}: grid: ")
    base = validate_tree(copy.deepcopy(tree), f"{where} (experiment {experiment} with the row's set)")
    row = Row(
        name=name,
        base_tree=tree,
        source=str(experiment),
        param=_param_map(param),
        low=float(low),
        high=float(high),
        tolerance=float(tolerance),
        seeds=tuple(base.seed + i for i in range(seeds)),
        paper=paper,
        duration=base.duration,
        cell=None if cell is None else dict(cell),
        per_seed=tuple(dict(entry) for entry in per_seed),
    )
    for seed in row.seeds if row.per_seed else row.seeds[:1]:  # the whole range, every seed's settings
        for end in (row.low, row.high):
            try:
                exp = row.experiment_at(end, seed)
            except ConfigError as err:
                which = f" with seed {seed}'s per_seed {row.seed_settings(seed)}" if row.per_seed else ""
                raise ConfigError(f"{where}: param {row.param_label} = {end:g}{which} is not valid:\n{err}") from None
            if row.per_seed and exp.duration != row.duration:
                raise ConfigError(f"{where}: per_seed may not change the duration (seed {seed}: {exp.duration:g} s)")
    return row


def _expand(
    name: str,
    experiment: Path,
    sets: dict[str, Any],
    param: ParamSpec,
    low: float,
    high: float,
    tolerance: float,
    seeds: int,
    paper: float | None,
    where: str,
    grid: GridSpec | None,
    command_line: Mapping[str, Any] = {},  # noqa: B006 (read only)
    per_seed: Sequence[Mapping[str, Any]] = (),
) -> tuple[list[Row], MapSpec | None]:
    """A row, or with ``grid`` its cells (one row each, named ``NAME [axis=value, ...]``) and
    the map they make."""
    if per_seed:
        clash = sorted({path for entry in per_seed for path in entry} & set(command_line))
        if clash:
            raise ConfigError(f"{where}: --set {', '.join(clash)}: per_seed sets that path for each seed")
    if not grid:
        return [_resolve_row(name, experiment, sets, param, low, high, tolerance, seeds, paper, where,
                             per_seed=per_seed)], None  # fmt: skip
    clash = sorted(set(grid) & set(command_line))
    if clash:
        raise ConfigError(f"{where}: --set {', '.join(clash)}: that is an axis of the grid (its values are the grid's)")
    labels = axis_labels(list(grid))
    cells = []
    for coords in grid_cells(grid):
        cname = cell_name(name, coords, labels)
        row = _resolve_row(cname, experiment, sets, param, low, high, tolerance, seeds, paper, f"{where}: cell {cname}",
                           cell=coords, per_seed=per_seed)  # fmt: skip
        cells.append(replace(row, map=name))
    return cells, MapSpec(name, {p: list(v) for p, v in grid.items()}, tuple(cells))


def is_suite_file(path: Path) -> bool:
    """A sweep file has ``rows:`` (a suite) or ``param:`` (one sweep); anything else is an
    experiment."""
    try:
        tree = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return False  # let the experiment loader report it
    return isinstance(tree, dict) and ("rows" in tree or "param" in tree)


def _config_error(path: Path, tree: Any, err: ValidationError) -> ConfigError:
    lines = []
    for e in err.errors():
        loc = list(e["loc"])
        if len(loc) >= 2 and loc[0] == "rows" and isinstance(loc[1], int) and isinstance(tree, dict):
            try:
                loc[1] = f"{loc[1]} ({tree['rows'][loc[1]].get('name', '?')})"
            except (KeyError, IndexError, TypeError, AttributeError):
                pass
        field = ".".join(str(x) for x in loc) or "(top level)"
        msg = "unknown field" if e["type"] == "extra_forbidden" else e["msg"].removeprefix("Value error, ")
        lines.append(f"{path}: {field}: {msg} (given: {e.get('input')!r:.80})")
    return ConfigError("\n".join(lines))


def _as_suite(path: Path, tree: Any) -> SuiteConfig:
    """A suite file as it is; a single sweep file (``param:`` at the top) as a one-row suite."""
    if isinstance(tree, dict) and "rows" not in tree and "param" in tree:
        try:
            one = SweepFileConfig.model_validate(tree)
        except ValidationError as err:
            raise _config_error(path, tree, err) from None
        name = one.name or path.stem
        tolerance = one.tolerance if one.tolerance is not None else (one.high - one.low) / 32
        row = RowConfig(name=name, param=one.param, low=one.low, high=one.high, tolerance=tolerance,
                        paper=one.paper, set=one.set, grid=one.grid, per_seed=one.per_seed)  # fmt: skip
        seeds = one.seeds or (len(one.per_seed) if one.per_seed else 1)
        return SuiteConfig(name=name, experiment=one.experiment, seeds=seeds, rows=[row])
    try:
        return SuiteConfig.model_validate(tree)
    except ValidationError as err:
        raise _config_error(path, tree, err) from None


def _base_experiment(name: str, suite_path: Path) -> Path:
    """A suite's ``experiment:``: relative to the suite file's folder, else to the working
    folder, else a bundled experiment (``experiments/stepping.yaml`` or ``stepping``, so a
    suite runs from any folder); read_tree reports one that is none of these."""
    base = Path(name)
    if not base.is_absolute() and (suite_path.parent / base).is_file():
        return suite_path.parent / base
    return resolve_experiment(base) or base


def load_suite(path: Path, overrides: Sequence[str] = (), seeds: int | None = None) -> Sweep:
    """The sweep file's rows (a suite's ``rows:``, or the one sweep of a file with ``param:``),
    each bisected on its base experiment with the suite's ``set``, the row's ``set`` and then
    ``overrides`` (``--set PATH=VALUE`` from the command line, for every row: ``--set
    world.engine=mujoco`` runs the whole suite in MuJoCo) applied; a row with ``grid:`` becomes
    one row per cell, the cell's coordinates applied last. Seeds per value: ``seeds``
    (``--seeds``) if given, else the row's ``seeds``, else the file's; a row with ``per_seed``
    has one seed per entry (``--seeds`` must then be that number or absent)."""
    if seeds is not None and seeds < 1:
        raise ConfigError(f"--seeds must be at least 1 (given: {seeds})")
    command_line = dict(parse_override(assignment) for assignment in overrides)
    try:
        tree = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from None
    suite = _as_suite(path, tree)
    single = "rows" not in tree
    rows: list[Row] = []
    maps: list[MapSpec] = []
    for i, row in enumerate(suite.rows):
        where = str(path) if single else f"{path}: rows.{i} ({row.name})"
        base = _base_experiment(row.experiment or suite.experiment, path)  # type: ignore[arg-type]
        row_seeds = seeds or row.seeds or suite.seeds
        if row.per_seed:  # its seeds are its entries
            if seeds is not None and seeds != len(row.per_seed):
                raise ConfigError(f"{where}: --seeds {seeds}: the row's per_seed gives its {len(row.per_seed)} seeds")
            row_seeds = len(row.per_seed)
        expanded, grid_map = _expand(
            row.name,
            base,
            {**suite.set, **row.set, **command_line},
            row.param,
            row.low,
            row.high,
            row.tolerance,
            row_seeds,
            row.paper,
            where,
            row.grid,
            command_line,
            row.per_seed or (),
        )
        rows += expanded
        if grid_map is not None:
            maps.append(grid_map)
    names = [r.name for r in rows]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise ConfigError(f"{path}: a map's cell has the name of another row: {dupes}")
    return Sweep(suite.name, tuple(rows), tuple(maps))


def single_sweep(
    experiment: Path,
    param: str,
    low: float,
    high: float,
    tolerance: float | None,
    seeds: int,
    overrides: list[str],
    grid: GridSpec | None = None,
) -> Sweep:
    """``walkctl sweep EXP --param PATH --low L --high H``: a one-row sweep. ``--set``
    overrides apply to the base experiment; ``grid`` (``--grid PATH=[v, ...]``) makes it a map."""
    if not high > low:
        raise ConfigError(f"--high ({high:g}) must be greater than --low ({low:g})")
    if tolerance is not None and not tolerance > 0:
        raise ConfigError(f"--tolerance must be > 0 (given: {tolerance:g})")
    if seeds < 1:
        raise ConfigError(f"--seeds must be at least 1 (given: {seeds})")
    sets = dict(parse_override(assignment) for assignment in overrides)
    tol = tolerance if tolerance is not None else (high - low) / 32
    if grid is not None:
        try:
            _check_grid(grid, param)
        except ValueError as err:
            raise ConfigError(f"--{err}") from None
    name = read_tree(experiment)["name"] if resolve_experiment(experiment) else experiment.stem
    rows, grid_map = _expand(param, experiment, sets, param, low, high, tol, seeds, None, "--param", grid, sets)
    return Sweep(f"{name}-{param}" + ("-map" if grid_map else ""), tuple(rows), (grid_map,) if grid_map else ())
