"""What a sweep searches: one row per parameter, each resolved to a base experiment tree that
every trial of the row copies, sets the swept value into, and validates.

A sweep is either one parameter of one experiment (``walkctl sweep EXP --param ...``) or a
suite file (``rows:``). Everything is checked here, before any trial starts: each row's base
experiment is validated with the swept value at ``low`` and at ``high``, so an unknown
parameter path, a bad link name or an out-of-range end is a :class:`ConfigError` (exit 2).
"""

from __future__ import annotations

import copy
import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from walkctl.config import ConfigError, Experiment, parse_override, read_tree, set_path, validate_tree
from walkctl.resources import resolve_experiment


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


#: ``param`` is one dotted path, a list of paths set to the same value, or a mapping of path to
#: coefficient (the value times the coefficient goes to each path: a thigh made longer by as
#: much as the shank is made shorter is ``{robot.link_length.l_uleg: 1, robot.link_length.l_lleg: -1}``).
ParamSpec = str | list[str] | dict[str, float]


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

    @property
    def param_label(self) -> str:
        return ", ".join(p if c == 1 else f"{c:g} x {p}" for p, c in self.param.items())

    @property
    def fingerprint(self) -> str:
        text = json.dumps([self.base_tree, self.param, self.low, self.high, self.tolerance], sort_keys=True)
        return hashlib.sha1(text.encode()).hexdigest()[:12]

    def tree_at(self, value: float, seed: int) -> dict:
        tree = copy.deepcopy(self.base_tree)
        for path, coefficient in self.param.items():
            set_path(tree, path, _plain(coefficient * value))
        tree["seed"] = seed
        return tree

    def experiment_at(self, value: float, seed: int) -> Experiment:
        return validate_tree(self.tree_at(value, seed), f"{self.source} [row {self.name!r}, value {value:g}]")


@dataclass(frozen=True)
class Sweep:
    name: str
    rows: tuple[Row, ...]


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
) -> Row:
    tree = read_tree(experiment)
    for path, value in sets.items():
        set_path(tree, path, value, origin=f"{where}: set: ")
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
    )
    for end in (row.low, row.high):  # the whole range must be a valid experiment
        try:
            row.experiment_at(end, row.seeds[0])
        except ConfigError as err:
            raise ConfigError(f"{where}: param {row.param_label} = {end:g} is not valid:\n{err}") from None
    return row


def is_suite_file(path: Path) -> bool:
    """A suite file has ``rows:``; anything else is an experiment."""
    try:
        tree = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return False  # let the experiment loader report it
    return isinstance(tree, dict) and "rows" in tree


def _base_experiment(name: str, suite_path: Path) -> Path:
    """A suite's ``experiment:``: relative to the suite file's folder, else to the working
    folder, else a bundled experiment (``experiments/stepping.yaml`` or ``stepping``, so a
    suite runs from any folder); read_tree reports one that is none of these."""
    base = Path(name)
    if not base.is_absolute() and (suite_path.parent / base).is_file():
        return suite_path.parent / base
    return resolve_experiment(base) or base


def load_suite(path: Path, overrides: Sequence[str] = ()) -> Sweep:
    """The suite file's rows, each bisected on its base experiment with the suite's ``set``,
    the row's ``set`` and then ``overrides`` (``--set PATH=VALUE`` from the command line, for
    every row: ``--set world.engine=mujoco`` runs the whole suite in MuJoCo) applied."""
    command_line = dict(parse_override(assignment) for assignment in overrides)
    try:
        tree = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from None
    try:
        suite = SuiteConfig.model_validate(tree)
    except ValidationError as err:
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
        raise ConfigError("\n".join(lines)) from None
    rows = []
    for i, row in enumerate(suite.rows):
        where = f"{path}: rows.{i} ({row.name})"
        base = _base_experiment(row.experiment or suite.experiment, path)  # type: ignore[arg-type]
        rows.append(
            _resolve_row(
                row.name,
                base,
                {**suite.set, **row.set, **command_line},
                row.param,
                row.low,
                row.high,
                row.tolerance,
                row.seeds or suite.seeds,
                row.paper,
                where,
            )
        )
    return Sweep(suite.name, tuple(rows))


def single_sweep(
    experiment: Path,
    param: str,
    low: float,
    high: float,
    tolerance: float | None,
    seeds: int,
    overrides: list[str],
) -> Sweep:
    """``walkctl sweep EXP --param PATH --low L --high H``: a one-row sweep. ``--set``
    overrides apply to the base experiment."""
    if not high > low:
        raise ConfigError(f"--high ({high:g}) must be greater than --low ({low:g})")
    if tolerance is not None and not tolerance > 0:
        raise ConfigError(f"--tolerance must be > 0 (given: {tolerance:g})")
    if seeds < 1:
        raise ConfigError(f"--seeds must be at least 1 (given: {seeds})")
    sets = dict(parse_override(assignment) for assignment in overrides)
    tol = tolerance if tolerance is not None else (high - low) / 32
    name = read_tree(experiment)["name"] if resolve_experiment(experiment) else experiment.stem
    row = _resolve_row(param, experiment, sets, param, low, high, tol, seeds, None, "--param")
    return Sweep(f"{name}-{param}", (row,))
