"""The walking controller's ground estimator and footprints, on their own."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest

from walkctl.control.params import WalkGains
from walkctl.control.walking.ground import Footprint, GroundEstimator, plane_heights

DT = 0.001


def _state(rotation: np.ndarray, omega: np.ndarray = np.zeros(3), side: str = "left", xyz=(0.0, 0.1, 0.0)):
    """The two fields the estimator reads: the sole's pose and its local twist."""
    return SimpleNamespace(
        transform_sole_to_world={side: pin.SE3(rotation, np.array(xyz, float))},
        velocity_sole_local={side: np.concatenate([np.zeros(3), omega])},
    )


def _tilt_about_y(angle: float) -> np.ndarray:
    return pin.exp3(np.array([0.0, angle, 0.0]))


def test_a_still_sole_gives_the_ground_tilt_after_the_filter_settles() -> None:
    ground = GroundEstimator(WalkGains(), DT)
    rotation = _tilt_about_y(0.08)
    for _ in range(200):  # 10 time constants of ground_tau = 0.02 s
        sampled = ground.sample(_state(rotation), "left")
    np.testing.assert_allclose(sampled, rotation[:, 2])
    np.testing.assert_allclose(ground.normal, rotation[:, 2], atol=1e-4)
    assert np.linalg.norm(ground.normal) == pytest.approx(1.0)
    # one sample moves the estimate by dt / tau of the way
    fresh = GroundEstimator(WalkGains(), DT)
    fresh.sample(_state(rotation), "left")
    moved = np.arccos(fresh.normal[2])
    assert moved == pytest.approx(0.08 * DT / 0.02, rel=0.02)


def test_a_turning_sole_is_not_taken_for_the_ground() -> None:
    ground = GroundEstimator(WalkGains(), DT)
    assert ground.sample(_state(_tilt_about_y(0.1), omega=np.array([0.0, 0.5, 0.0])), "left") is None
    np.testing.assert_array_equal(ground.normal, [0.0, 0.0, 1.0])
    # just below the still rate it is sampled
    assert ground.sample(_state(_tilt_about_y(0.1), omega=np.array([0.0, 0.29, 0.0])), "left") is not None


def test_a_steep_sole_is_bounded_by_max_ground_tilt() -> None:
    gains = WalkGains()
    ground = GroundEstimator(gains, DT)
    sampled = ground.sample(_state(_tilt_about_y(0.4)), "left")
    assert np.arccos(sampled[2]) == pytest.approx(gains.max_ground_tilt)
    assert np.sign(sampled[0]) == np.sign(_tilt_about_y(0.4)[0, 2])  # same downhill direction


def test_follow_ground_off_keeps_the_ground_level() -> None:
    ground = GroundEstimator(WalkGains(follow_ground=False), DT)
    assert ground.sample(_state(_tilt_about_y(0.1)), "left") is None
    np.testing.assert_array_equal(ground.normal, [0.0, 0.0, 1.0])


def test_footprint_is_the_mean_settled_pose() -> None:
    footprint = Footprint()
    assert footprint.mean() is None
    footprint.add(np.array([1.0, 0.0, 0.01]), np.array([0.0, 0.0, 1.0]))
    footprint.add(np.array([1.2, 0.2, 0.03]), np.array([0.2, 0.0, 1.0]))
    centre, normal = footprint.mean()
    np.testing.assert_allclose(centre, [1.1, 0.1, 0.02])
    np.testing.assert_allclose(normal, np.array([0.1, 0.0, 1.0]) / np.hypot(0.1, 1.0))


def test_landing_plane_is_the_own_footprint_or_the_stance_plane() -> None:
    footprint = (np.array([0.5, -0.1, 0.02]), np.array([0.0, 0.0, 1.0]))
    state = _state(np.eye(3), xyz=(0.7, 0.1, 0.05))
    assert GroundEstimator(WalkGains(), DT).landing_plane(state, "left", footprint) is footprint
    origin, normal = GroundEstimator(WalkGains(own_footprint=False), DT).landing_plane(state, "left", footprint)
    np.testing.assert_array_equal(origin, [0.7, 0.1, 0.05])
    np.testing.assert_array_equal(normal, [0.0, 0.0, 1.0])


def test_plane_heights_on_an_incline() -> None:
    angle = 0.1  # rising along +x
    normal = np.array([-np.sin(angle), 0.0, np.cos(angle)])
    heights = plane_heights(np.array([1.0, 0.0, 0.2]), normal, np.array([[2.0, 5.0], [0.0, -1.0]]))
    np.testing.assert_allclose(heights, [0.2 + np.tan(angle), 0.2 - np.tan(angle)])
