from __future__ import annotations

import numpy as np
import pytest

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
