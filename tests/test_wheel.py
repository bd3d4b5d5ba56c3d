"""A regular (non-editable) install works from any folder: the wheel carries urdf/ and
experiments/. Builds the wheel, installs it into a fresh virtual environment (without its
dependencies: the running environment's site-packages are put on its path by a .pth file, whose
own .pth files, this checkout's editable finder among them, are not processed) and runs the
installed ``walkctl`` from a folder outside the repository."""

from __future__ import annotations

import os
import site
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _run(*args: str, cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    return subprocess.run(list(args), cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def _dependency_paths() -> list[str]:
    """The running environment's site-packages and the folders their .pth files add (cmeel's
    prefix for Pinocchio), without this checkout and its editable finder."""
    roots = {*site.getsitepackages(), sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"]}
    roots = {r for r in roots if not Path(r).resolve() == ROOT}
    # a path inside an environment's site-packages is a dependency even when the environment
    # lives in the checkout (.ci/run makes .venv there); the checkout itself is not
    paths = [p for p in sys.path if p and any(p.startswith(r) for r in roots)]
    return list(dict.fromkeys([*sorted(roots), *paths]))


@pytest.mark.slow
def test_the_wheel_installs_and_runs_from_any_folder(tmp_path: Path) -> None:
    dist, env_dir, work = tmp_path / "dist", tmp_path / "venv", tmp_path / "elsewhere"
    work.mkdir()
    built = _run(sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(dist), str(ROOT), cwd=tmp_path)
    assert built.returncode == 0, built.stdout + built.stderr
    (wheel,) = dist.glob("walkctl-*.whl")

    venv.EnvBuilder(with_pip=False).create(env_dir)
    python = env_dir / "bin" / "python"
    purelib = _run(str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])", cwd=work)
    site_packages = Path(purelib.stdout.strip())
    (site_packages / "_walkctl_test_deps.pth").write_text("\n".join(_dependency_paths()) + "\n")
    installed = _run(
        sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "-q", str(wheel), cwd=work
    )
    assert installed.returncode == 0, installed.stdout + installed.stderr

    where = _run(str(python), "-c", "import walkctl, pinocchio; print(walkctl.__file__)", cwd=work)
    assert where.returncode == 0, where.stderr
    assert Path(where.stdout.strip()).is_relative_to(site_packages), where.stdout  # the wheel's walkctl
    walkctl = str(env_dir / "bin" / "walkctl")

    validated = _run(walkctl, "validate", "push", cwd=work)
    assert validated.returncode == 0, validated.stderr
    assert "name: push" in validated.stdout and "model: atlas_v3" in validated.stdout

    listed = _run(walkctl, "list", cwd=work)
    assert listed.returncode == 0, listed.stderr
    assert any(line.startswith("push ") and "Fig. 4" in line for line in listed.stdout.splitlines())
    assert any(line.startswith("stand ") for line in listed.stdout.splitlines())

    unknown = _run(walkctl, "validate", "nope", cwd=work)
    assert unknown.returncode == 2 and "bundled: " in unknown.stderr and "Traceback" not in unknown.stderr

    ran = _run(walkctl, "run", "stand", "--duration", "1", "--no-recording", cwd=work)
    assert ran.returncode == 0, ran.stderr
    summary = ran.stdout.strip().splitlines()[-1]
    assert '"experiment": "stand"' in summary and '"fell": false' in summary and '"sim_time": 1.0' in summary
    assert not (work / "runs").exists()
