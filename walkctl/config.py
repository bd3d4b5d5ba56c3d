"""The experiment file as typed, frozen, validated configuration (pydantic v2).

``load_experiment`` is the one entry point: it reads YAML, applies ``--set`` overrides and
validates; every problem becomes a :class:`ConfigError` whose message names the field path,
what was expected and what was given.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from functools import cache
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from walkctl import WalkctlError, resources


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
    timestep: float = 0.001
    friction: float = Field(default=1.0, gt=0.0, le=1.5, description="ground friction coefficient")
    terrain: Terrain = FlatTerrain()

    @field_validator("timestep")
    @classmethod
    def _one_khz(cls, value: float) -> float:
        if not math.isclose(value, 0.001, rel_tol=1e-9):
            raise ValueError("0.001 (controller and simulator both run at 1 kHz)")
        return value


class StateFilterConfig(_Frozen):
    """The controller's complementary filter on joint and IMU readings (0 and 0: off)."""

    position_tau: float = Field(default=0.05, ge=0.0, le=1.0, description="angle averaging [s]")
    velocity_tau: float = Field(default=0.002, ge=0.0, le=0.1, description="rate low-pass [s]")


class ControllerConfig(_Frozen):
    v_ref: tuple[float, float] = (0.0, 0.0)
    step_period: float = Field(default=0.5, gt=0.0, le=2.0, description="T, single support [s]")
    horizon: int = Field(default=5, ge=1, le=20, description="N future steps")
    foot_separation: float = Field(default=0.25, gt=0.0, le=0.6, description="d in Eq. 11 [m]")
    com_height: float = Field(default=1.05, gt=0.5, le=1.3, description="z0 of the LIPM [m]")
    position_feedback: bool = False
    mode: Literal["walk", "stand"] = "walk"
    state_filter: StateFilterConfig = StateFilterConfig()


class PushConfig(_Frozen):
    start: float = Field(ge=0.0)
    duration: float = Field(gt=0.0)
    force: tuple[float, float, float]
    link: str = "pelvis"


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
        return self

    @property
    def recording_path(self) -> Path:
        return Path(self.output.recording.format(name=self.name))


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
        if ": no such link" in msg or "no link" in msg:
            path, _, msg = msg.removeprefix("expected ").partition(": ")
            path = ".".join([*loc, path]) if loc and not path.startswith("perturbations") else path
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
