"""The experiment file as typed, frozen, validated configuration (pydantic v2).

``load_experiment`` is the one entry point: it reads YAML, applies ``--set`` overrides and
validates; every problem becomes a :class:`ConfigError` whose message names the field path,
what was expected and what was given.
"""

from __future__ import annotations

import dataclasses
import math
import re
import typing
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Sequence
from functools import cache
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, create_model, field_validator, model_validator

from walkctl import WalkctlError, resources
from walkctl.control import params as control_params

MAX_YAW_RATE = 1.0  # [rad/s] commanded heading rates beyond this are refused


class ConfigError(WalkctlError):
    """Invalid experiment input (exit code 2)."""


class _Frozen(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


@cache
def _urdf_links(model: str) -> frozenset[str]:
    path = resources.urdf_path(model)
    return frozenset(lk.get("name") for lk in ET.parse(path).getroot().findall("link"))


def available_models() -> list[str]:
    return resources.available_models()


class RobotConfig(_Frozen):
    model: str = "atlas_v3"
    added_mass: dict[str, float] = Field(default_factory=dict, description="link -> kg (simulator only)")
    link_length: dict[str, float] = Field(default_factory=dict, description="link -> m (simulator only)")

    @field_validator("model")
    @classmethod
    def _model_exists(cls, value: str) -> str:
        if value not in available_models():
            raise ValueError(f"a robot model under urdf/, one of {available_models()}")
        return value

    @model_validator(mode="after")
    def _links_exist(self) -> RobotConfig:
        links = _urdf_links(self.model)
        for field in ("added_mass", "link_length"):
            for link in getattr(self, field):
                if link not in links:
                    raise ValueError(f"{field}.{link}: no such link in {self.model}; links are {sorted(links)}")
        return self


class FlatTerrain(_Frozen):
    kind: Literal["flat"] = "flat"


class RoughTerrain(_Frozen):
    kind: Literal["rough"]
    amplitude: float = Field(ge=0.0, le=0.5, description="max - min height [m]")
    wavelength: float = Field(gt=0.1, le=50.0, description="dominant wavelength [m]")
    seed: int | None = Field(default=None, ge=0, description="defaults to the experiment's seed")


class SlopeTerrain(_Frozen):
    kind: Literal["slope"]
    start: float = Field(ge=0.0, description="flat distance ahead of the robot [m]")
    increment: float = Field(gt=0.0, le=0.2, description="incline added every `every` m [rad]")
    every: float = Field(gt=0.0, description="[m]")
    max: float = Field(gt=0.0, le=0.5, description="largest incline [rad]")


Terrain = Annotated[FlatTerrain | RoughTerrain | SlopeTerrain, Field(discriminator="kind")]


class WorldConfig(_Frozen):
    engine: Literal["pybullet", "mujoco"] = "pybullet"
    timestep: float = 0.001
    friction: float = Field(default=1.0, gt=0.0, le=1.5, description="ground friction coefficient")
    terrain: Terrain = FlatTerrain()

    @field_validator("timestep")
    @classmethod
    def _one_khz(cls, value: float) -> float:
        if not math.isclose(value, 0.001, rel_tol=1e-9):
            raise ValueError("0.001 (controller and simulator both run at 1 kHz)")
        return value


# --- the controller's parameter groups, derived from the dataclasses of walkctl.control.params ---


def _merged(default: dict, given: dict) -> dict:
    """``given`` over ``default``, nested mappings merged key by key."""
    out = dict(default)
    for key, value in given.items():
        out[key] = _merged(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


class _ParamGroup(_Frozen):
    """A group of controller parameters. A nested group given in part keeps the field's
    default for the rest (``--set controller.gains.walk.torso.damping_ratio=2`` keeps that
    PD's kp), not the nested class's own defaults."""

    @model_validator(mode="before")
    @classmethod
    def _defaults_under_partial_groups(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            return data
        for name, info in cls.model_fields.items():
            given = data.get(name)
            if isinstance(given, dict) and isinstance(info.default, BaseModel):
                data = {**data, name: _merged(info.default.model_dump(), given)}
        return data


@cache
def _schema_of(cls: type) -> type[_Frozen]:
    """The frozen, range-checked pydantic model of a parameter dataclass: one field per init
    field, with its type, default, bounds and description (unit and meaning) taken from the
    field's :func:`~walkctl.control.fields.param` metadata; nested dataclasses nest."""
    hints = typing.get_type_hints(cls)
    fields: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        kind = hints[f.name]
        meta = f.metadata
        unit = meta.get("unit", "")
        description = meta.get("doc", "") + (f" [{unit}]" if unit else "")
        default = f.default if f.default is not dataclasses.MISSING else ...
        if dataclasses.is_dataclass(kind):
            kind = _schema_of(kind)
            if default is not ...:
                default = kind.model_validate(_init_values(default))
        fields[f.name] = (kind, Field(default=default, description=description, **meta.get("bounds", {})))
    model = create_model(cls.__name__ + "Config", __base__=_ParamGroup, **fields)
    model.__doc__ = cls.__doc__
    return model


def _init_values(obj: Any) -> dict[str, Any]:
    """A parameter dataclass as a plain tree of its init fields (derived fields left out)."""
    return {
        f.name: _init_values(getattr(obj, f.name))
        if dataclasses.is_dataclass(getattr(obj, f.name))
        else getattr(obj, f.name)
        for f in dataclasses.fields(obj)
        if f.init
    }


def _to_params(cls: type, model: BaseModel) -> Any:
    """The parameter dataclass ``cls`` with the values of a validated ``model`` (same field names)."""
    hints = typing.get_type_hints(cls)
    values = {}
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        value = getattr(model, f.name)
        values[f.name] = _to_params(hints[f.name], value) if dataclasses.is_dataclass(hints[f.name]) else value
    return cls(**values)


def parameter_rows(cls: type = control_params.ControllerParams, prefix: str = "controller") -> Iterator[tuple]:
    """(dotted path, default, unit, meaning, bounds) of every leaf parameter in the groups of
    ``cls`` (for the controller: ``state_filter``, ``gains``, ``mpc``, ``wbc``), in declaration
    order. docs/experiment-file.md lists them (scripts/document_params.py writes the table)."""
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if f.init and dataclasses.is_dataclass(hints[f.name]):
            yield from _leaf_rows(hints[f.name], f"{prefix}.{f.name}", f.default)


def _leaf_rows(cls: type, prefix: str, default: Any) -> Iterator[tuple]:
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        path, value = f"{prefix}.{f.name}", getattr(default, f.name)
        if dataclasses.is_dataclass(hints[f.name]):
            yield from _leaf_rows(hints[f.name], path, value)
        else:
            yield path, value, f.metadata.get("unit", ""), f.metadata.get("doc", ""), f.metadata.get("bounds", {})


class StateFilterConfig(_schema_of(control_params.FilterConfig)):
    __doc__ = control_params.FilterConfig.__doc__

    @model_validator(mode="after")
    def _rates_predicted_where_they_are_filtered(self) -> StateFilterConfig:
        if self.rate_prediction and self.velocity_tau == 0.0:
            raise ValueError(
                "rate_prediction: the predicted rates are what the velocity_tau low-pass corrects; "
                "with velocity_tau 0 the readings replace them (set velocity_tau > 0, e.g. 0.02)"
            )
        return self


GainsConfig = _schema_of(control_params.GainParams)


class MpcConfig(_schema_of(control_params.MpcParams)):
    __doc__ = control_params.MpcParams.__doc__

    @field_validator("solver", mode="before")
    @classmethod
    def _solver_is_a_name(cls, value: Any) -> Any:
        if isinstance(value, dict):  # the OSQP settings' old place
            raise ValueError(
                "'osqp' or 'daqp' (the footstep QP's OSQP settings moved to controller.mpc.qp, as controller.wbc.qp)"
            )
        return value


WbcConfig = _schema_of(control_params.WbcParams)


class CommandConfig(_Frozen):
    """One entry of ``controller.commands``: from ``at`` [s] on, track this ``v_ref`` [m/s,
    heading frame] and ``yaw_rate`` [rad/s, + left]; an omitted field keeps its value."""

    at: float = Field(ge=0.0, description="time the command takes effect [s]")
    v_ref: tuple[float, float] | None = None
    yaw_rate: float | None = Field(default=None, ge=-MAX_YAW_RATE, le=MAX_YAW_RATE)


class ControllerConfig(_Frozen):
    v_ref: tuple[float, float] = (0.0, 0.0)
    yaw_rate: float = Field(
        default=0.0, ge=-MAX_YAW_RATE, le=MAX_YAW_RATE, description="heading rate [rad/s], + turns left"
    )
    commands: list[CommandConfig] = Field(default_factory=list, description="(v_ref, yaw_rate) over time")
    step_period: float = Field(default=0.5, gt=0.0, le=2.0, description="T, single support [s]")
    horizon: int = Field(default=5, ge=1, le=20, description="N future steps")
    foot_separation: float = Field(default=0.25, gt=0.0, le=0.6, description="d in Eq. 11 [m]")
    com_height: float = Field(default=1.05, gt=0.5, le=1.3, description="z0 of the LIPM [m]")
    position_feedback: bool = False
    mode: Literal["walk", "stand"] = "walk"
    state_filter: StateFilterConfig = StateFilterConfig()
    gains: GainsConfig = GainsConfig()
    mpc: MpcConfig = MpcConfig()
    wbc: WbcConfig = WbcConfig()

    @model_validator(mode="after")
    def _commands_in_order(self) -> ControllerConfig:
        times = [c.at for c in self.commands]
        for i in range(1, len(times)):
            if times[i] <= times[i - 1]:
                raise ValueError(
                    f"commands.{i}.at: the commands' times must increase (given {times[i]} after {times[i - 1]})"
                )
        turns = self.yaw_rate != 0.0 or any(c.yaw_rate not in (None, 0.0) for c in self.commands)
        if self.position_feedback and turns:
            raise ValueError("position_feedback regulates x(t) = x0 + v_ref t on a straight line: not with a turn")
        if self.mode == "stand" and (self.commands or self.yaw_rate != 0.0):
            raise ValueError("yaw_rate and commands steer the walk: controller.mode stand does not walk")
        return self

    def to_params(self) -> control_params.ControllerParams:
        """The plain frozen parameters the controllers are built from (``control/`` does not
        see this schema)."""
        params = _to_params(control_params.ControllerParams, self)
        commands = tuple(
            control_params.Command(c.at, None if c.v_ref is None else tuple(c.v_ref), c.yaw_rate) for c in self.commands
        )
        return dataclasses.replace(params, commands=commands)


class PushConfig(_Frozen):
    """A constant external force on a link for ``duration`` seconds.

    When: ``start`` [s], or ``at_step: K`` with ``phase: P`` (the K-th single-support phase of
    the walk, K = 0 the first, which lasts T/2; P in [0, 1) of that phase; P defaults to 0).
    What: ``force`` [N, world frame], or ``magnitude`` [N] and ``direction_deg`` (horizontal,
    in the robot's heading frame when the push starts: 0 forward, 90 left)."""

    start: float | None = Field(default=None, ge=0.0)
    at_step: int | None = Field(default=None, ge=0)
    phase: float | None = Field(default=None, ge=0.0, lt=1.0)
    duration: float = Field(gt=0.0)
    force: tuple[float, float, float] | None = None
    magnitude: float | None = Field(default=None, ge=0.0, le=1e5)
    direction_deg: float | None = Field(default=None, ge=-360.0, le=360.0)
    link: str = "pelvis"

    @model_validator(mode="after")
    def _one_form_each(self) -> PushConfig:
        if (self.start is None) == (self.at_step is None):
            raise ValueError("a push has either start (s) or at_step (+ phase), not both or neither")
        if self.phase is not None and self.at_step is None:
            raise ValueError("phase places a push in a step: it needs at_step")
        if (self.force is None) == (self.magnitude is None and self.direction_deg is None):
            raise ValueError("a push has either force [fx, fy, fz] or magnitude + direction_deg, not both or neither")
        if self.force is None and (self.magnitude is None or self.direction_deg is None):
            raise ValueError("magnitude and direction_deg go together")
        return self

    @property
    def fixed(self) -> bool:
        """Known before the run: an absolute start and a world-frame force."""
        return self.start is not None and self.force is not None


#: The fields of a push that set what it does, not when: a run's ticks before its first push
#: do not depend on them (``push_free_tree``).
PUSH_FORCE_FIELDS = ("force", "magnitude", "direction_deg")


def push_free_tree(exp: Experiment) -> dict[str, Any]:
    """The experiment as a tree with each push's force fields replaced by whether they are
    set: two experiments with the same tree run the same ticks up to their first push, which
    begins at the same tick in both (its start, or its step and phase, and everything the gait
    depends on are in the tree). A sweep's shared prefix (walkctl/sweep/prefix.py) keys on it."""
    tree = exp.model_dump(mode="json")
    for push in tree["perturbations"]["pushes"]:
        for name in PUSH_FORCE_FIELDS:
            push[name] = push[name] is not None
    return tree


class NoiseConfig(_Frozen):
    position_deg: float = Field(default=0.0, ge=0.0, le=45.0)
    velocity_deg_s: float = Field(default=0.0, ge=0.0, le=1000.0)
    torque_nm: float = Field(default=0.0, ge=0.0, le=200.0)


class PerturbationsConfig(_Frozen):
    pushes: list[PushConfig] = Field(default_factory=list)
    noise: NoiseConfig = NoiseConfig()
    delay: float = Field(default=0.0, ge=0.0, le=0.2, description="total delay [s]")


class OutputConfig(_Frozen):
    recording: str = "runs/{name}.rrd"


class Experiment(_Frozen):
    name: str = Field(pattern=r"^[A-Za-z0-9_.-]+$")
    duration: float = Field(gt=0.0, le=3600.0)
    seed: int = Field(default=0, ge=0)
    robot: RobotConfig = RobotConfig()
    world: WorldConfig = WorldConfig()
    controller: ControllerConfig = ControllerConfig()
    perturbations: PerturbationsConfig = PerturbationsConfig()
    output: OutputConfig = OutputConfig()

    @model_validator(mode="after")
    def _push_links(self) -> Experiment:
        links = _urdf_links(self.robot.model)
        for i, push in enumerate(self.perturbations.pushes):
            if push.link not in links:
                raise ValueError(f"perturbations.pushes.{i}.link: no link {push.link!r}; links are {sorted(links)}")
            if push.at_step is not None and self.controller.mode != "walk":
                raise ValueError(f"perturbations.pushes.{i}.at_step: there are no steps in controller.mode stand")
        for i, command in enumerate(self.controller.commands):
            if command.at >= self.duration:
                raise ValueError(
                    f"controller.commands.{i}.at: {command.at} s is not within the duration ({self.duration} s)"
                )
        return self

    @property
    def recording_path(self) -> Path:
        return Path(self.output.recording.format(name=self.name))

    @property
    def seed_matters(self) -> bool:
        """Whether the run depends on ``seed``: the seed draws only the sensor noise, the torque
        noise and a rough terrain that has no seed of its own; without those every seed gives
        the same run (the simulation is deterministic; tests/test_experiment.py checks it)."""
        noise, terrain = self.perturbations.noise, self.world.terrain
        noisy = noise.position_deg > 0.0 or noise.velocity_deg_s > 0.0 or noise.torque_nm > 0.0
        return noisy or (terrain.kind == "rough" and terrain.seed is None)


# --- loading --------------------------------------------------------------------------------


def _describe(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def format_validation_error(err: ValidationError, source: str) -> str:
    lines = []
    for e in err.errors():
        loc = [str(x) for x in e["loc"] if not (isinstance(x, str) and x in ("flat", "rough", "slope"))]
        path = ".".join(loc) or "(top level)"
        msg = e["msg"]
        if msg.startswith("Value error, "):
            msg = "expected " + msg.removeprefix("Value error, ")
        if e["type"] == "extra_forbidden":
            msg = "unknown field (check the spelling; see docs/experiment-file.md)"
        elif e["type"] == "missing":
            msg = "required field is missing"
        given = "" if e["type"] == "missing" else f" (given: {_describe(e.get('input'))})"
        named = re.match(r"expected ((?:controller|perturbations|commands)\.[\w.]+): ", msg)
        if ": no such link" in msg or "no link" in msg or named:
            # a validator that names the field it rejects: report it at that field
            path, _, msg = msg.removeprefix("expected ").partition(": ")
            path = ".".join([*loc, path]) if loc and not path.startswith(("perturbations", "controller")) else path
            given = ""
        lines.append(f"{source}: {path}: {msg}{given}")
    return "\n".join(lines)


def parse_override(assignment: str) -> tuple[str, Any]:
    """``--set PATH=VALUE`` -> (PATH, VALUE parsed as YAML)."""
    if "=" not in assignment:
        raise ConfigError(f"--set {assignment!r}: expected PATH=VALUE, e.g. controller.v_ref=[0.3,0]")
    path, _, text = assignment.partition("=")
    try:
        return path.strip(), yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ConfigError(f"--set {path}: value {text!r} is not valid YAML ({exc.__class__.__name__})") from None


def apply_override(tree: dict, assignment: str) -> None:
    """Apply one ``--set PATH=VALUE`` (VALUE parsed as YAML) to the raw experiment tree."""
    path, value = parse_override(assignment)
    set_path(tree, path, value, origin="--set ")


def set_path(tree: dict, path: str, value: Any, origin: str = "") -> None:
    """Set the field at dotted ``path`` (list items by index) of a raw experiment tree to
    ``value``. Missing mappings are created (an unknown field is caught by validation);
    a bad list index or a path through a plain value is a :class:`ConfigError`."""
    keys = path.split(".")
    if not all(keys):
        raise ConfigError(f"{origin}{path}: empty component in path {path!r}")
    node: Any = tree
    for depth, key in enumerate(keys):
        last = depth == len(keys) - 1
        where = ".".join(keys[: depth + 1])
        if isinstance(node, list):
            if not key.lstrip("-").isdigit():
                raise ConfigError(f"{origin}{path}: {where} indexes a list; expected an integer index, got {key!r}")
            index = int(key)
            if not -len(node) <= index < len(node):
                raise ConfigError(
                    f"{origin}{path}: {where}: index {index} out of range (the list has {len(node)} items)"
                )
            if last:
                node[index] = value
            else:
                node = node[index]
        elif isinstance(node, dict):
            if last:
                node[key] = value
            else:
                if node.get(key) is None:
                    node[key] = {}
                node = node[key]
        else:
            parent = ".".join(keys[:depth])
            raise ConfigError(f"{origin}{path}: {parent} is a value ({_describe(node)}), not a mapping or list")


def read_tree(path: str | Path) -> dict:
    """The raw (unvalidated) experiment tree of a YAML file, ``name`` defaulting to its stem.
    ``path`` that is not a file names a bundled experiment (``push``, ``experiments/push.yaml``)."""
    found = resources.resolve_experiment(path)
    if found is None:
        raise ConfigError(
            f"{path}: no such experiment file, nor a bundled experiment of that name "
            f"(bundled: {', '.join(resources.bundled_experiments())})"
        )
    path = found
    try:
        tree = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{path}: not valid YAML{where}: {problem}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{path}: cannot read ({exc})") from None
    if tree is None:
        tree = {}
    if not isinstance(tree, dict):
        raise ConfigError(f"{path}: expected a mapping of fields at the top level, got {type(tree).__name__}")
    tree.setdefault("name", path.stem)
    return tree


def load_experiment(path: str | Path, overrides: Sequence[str] = ()) -> Experiment:
    """Read, override (``--set`` assignments) and validate an experiment: a YAML file, or the
    name of a bundled one (``push``, ``walk``, ...) when no such file exists."""
    tree = read_tree(path)
    for assignment in overrides:
        apply_override(tree, assignment)
    return validate_tree(tree, str(path))


def validate_tree(tree: dict, source: str) -> Experiment:
    try:
        return Experiment.model_validate(tree)
    except ValidationError as err:
        raise ConfigError(format_validation_error(err, source)) from None


def experiment_to_yaml(exp: Experiment) -> str:
    return yaml.safe_dump(exp.model_dump(mode="json"), sort_keys=False)
