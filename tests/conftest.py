from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from walkctl.robot.model import RobotModel


@pytest.fixture(scope="session")
def model() -> RobotModel:
    return RobotModel()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)


def random_joint_positions(model: RobotModel, rng: np.random.Generator) -> np.ndarray:
    info = [model.joints[n] for n in model.joint_names]
    lower = np.array([j.lower for j in info])
    upper = np.array([j.upper for j in info])
    return rng.uniform(lower, upper)


def random_quaternion_xyzw(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def tiny_stand_experiment(tmp_path: Path, duration: float) -> Path:
    """A standing robot pushed forward from 0.1 s for 0.3 s (force 0: swept), ``duration``
    simulated seconds: a sweep trial of a few seconds."""
    path = tmp_path / "tiny.yaml"
    path.write_text(
        yaml.safe_dump(
            {
                "name": "tiny",
                "duration": duration,
                "controller": {"mode": "stand"},
                "perturbations": {
                    "pushes": [{"start": 0.1, "duration": 0.3, "force": [0.0, 0.0, 0.0], "link": "pelvis"}]
                },
            }
        )
    )
    return path


def synthetic_summary(fell: bool, fall_time: float, run_time: float = 10.0) -> dict:
    """A run's summary, as a sweep trial returns it, without a simulation: fell at
    ``fall_time`` or survived ``run_time`` seconds."""
    return {
        "fell": fell,
        "fall_time": fall_time if fell else None,
        "fall_reason": "synthetic" if fell else None,
        "sim_time": fall_time if fell else run_time,
        "real_time_factor": 1.0,
        "mean_velocity": [0.0, 0.0],
        "distance": [0.0, 0.0],
        "steps_taken": 0,
        "max_torque_ratio": 0.5,
        "qp_failures": 0,
    }
