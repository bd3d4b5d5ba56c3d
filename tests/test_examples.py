"""The scripts in examples/ run (a few simulated seconds each) and print what they claim."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _example(name: str, *args: str, cwd: Path) -> str:
    env = {**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "Agg"}
    result = subprocess.run(
        [sys.executable, str(ROOT / "examples" / name), *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stdout + result.stderr
    return result.stdout


def test_run_and_plot_writes_the_com_velocity_plot(tmp_path: Path) -> None:
    png = tmp_path / "v.png"
    out = _example("run_and_plot.py", "--seconds", "3", "--out", str(png), cwd=tmp_path).splitlines()
    summary = json.loads(out[0])
    assert summary["experiment"] == "walk" and not summary["fell"] and summary["sim_time"] == 3.0
    assert out[1] == f"wrote {png} (300 samples)"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000


def test_custom_pushes_pushes_and_the_robot_stays_up(tmp_path: Path) -> None:
    out = _example("custom_pushes.py", "--seconds", "3.5", "--force", "80", cwd=tmp_path).splitlines()
    pushes = [line for line in out if line.startswith("push ")]
    assert [line.split()[1] for line in pushes] == ["forward", "left"]
    for line in pushes:  # an 80 N push moves the pelvis, by centimetres
        moved_cm = float(line.split("moved ")[1].split()[0])
        assert 0.3 < moved_cm < 20
    assert out[-1] == "fell: False (None) after 3.5 s"


def test_sweep_from_python_brackets_the_limit(tmp_path: Path) -> None:
    out = _example("sweep_from_python.py", "--seconds", "1.5", "--tolerance", "150", cwd=tmp_path).splitlines()
    trials = [line for line in out if line.startswith("trial")]
    assert trials[0].startswith("trial     0.0 N: survived") and trials[1].startswith("trial   600.0 N: fell")
    limit = out[-1]
    assert limit.startswith("limit: ") and f"{len(trials)} trials" in limit
    assert 0 < float(limit.split()[1]) < 600
