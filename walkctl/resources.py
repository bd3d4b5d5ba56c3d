"""The files walkctl ships: the robot models (``urdf/``) and the bundled experiments
(``experiments/``).

In the repository they are top-level folders; a wheel carries them inside the package as
``walkctl/urdf`` and ``walkctl/experiments`` (setup.py). Both are found with
:mod:`importlib.resources`: the folder inside the package when it is there (a regular install),
else the repository's folder beside the package (a checkout or an editable install).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path, PurePosixPath

from walkctl import WalkctlError

URDF_SUFFIX = ".urdf"
EXPERIMENT_SUFFIX = ".yaml"


def _folder(name: str) -> Path:
    inside = resources.files("walkctl") / name
    if inside.is_dir():
        return Path(str(inside))  # a regular install: the package is a folder on disk
    return Path(__file__).resolve().parent.parent / name


def urdf_dir() -> Path:
    """The folder of the robot models."""
    return _folder("urdf")


def experiments_dir() -> Path:
    """The folder of the bundled experiments (and sweep suites)."""
    return _folder("experiments")


def available_models() -> list[str]:
    """Names of the robot models (``robot.model``), sorted."""
    return sorted(p.stem for p in urdf_dir().glob(f"*{URDF_SUFFIX}"))


def urdf_path(model: str = "atlas_v3") -> Path:
    """The URDF of a robot model; a :class:`WalkctlError` naming the models if there is none."""
    path = urdf_dir() / f"{model}{URDF_SUFFIX}"
    if not path.is_file():
        raise WalkctlError(f"robot.model: no URDF for {model!r} (expected one of {available_models()})")
    return path


def bundled_experiments() -> list[str]:
    """Names of the bundled experiments (file stems), sorted."""
    return sorted(p.stem for p in experiments_dir().glob(f"*{EXPERIMENT_SUFFIX}"))


def bundled_experiment(name: str | Path) -> Path | None:
    """The bundled file for ``name``: a bare name (``push``), a file name (``push.yaml``) or the
    repository-relative path (``experiments/push.yaml``); None if there is no such one."""
    parts = PurePosixPath(str(name).replace("\\", "/")).parts
    if not parts or len(parts) > 2 or (len(parts) == 2 and parts[0] != "experiments"):
        return None
    stem = parts[-1].removesuffix(EXPERIMENT_SUFFIX)
    if not stem or stem.startswith("."):
        return None
    path = experiments_dir() / f"{stem}{EXPERIMENT_SUFFIX}"
    return path if path.is_file() else None


def resolve_experiment(name: str | Path) -> Path | None:
    """An existing file ``name`` itself, else the bundled experiment of that name, else None."""
    path = Path(name)
    if path.is_file():
        return path
    return bundled_experiment(name)


def header_line(path: str | Path) -> str:
    """The first line of a YAML file's header comment (without ``#``), or ``""``."""
    for line in Path(path).read_text().splitlines():
        text = line.strip()
        if not text:
            continue
        return text.lstrip("#").strip() if text.startswith("#") else ""
    return ""
