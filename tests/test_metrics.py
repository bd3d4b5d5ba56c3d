"""The run indicators (walkctl/metrics.py), each on a case whose value is known: geometry on a
rectangle, arithmetic on synthetic data, and short standing runs in both engines."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from walkctl.constants import GRAVITY
from walkctl.metrics import (
    CONTACT_THRESHOLD_BW,
    MetricsCollector,
    SupportPolygon,
    convex_hull,
    cost_of_transport,
    force_ratios,
    signed_distance_to_polygon,
    step_geometry,
    write_indicators,
)
from walkctl.robot.model import RobotModel, state_from_observation
from walkctl.robot.state import Observation
from walkctl.sim.base import FOOT_LINKS, FootContact, sole_corners_in_foot

ROOT = Path(__file__).resolve().parents[1]
RECTANGLE = [(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (0.0, 1.0)]


# --- geometry -----------------------------------------------------------------------------------


def test_convex_hull_drops_inside_and_collinear_points() -> None:
    points = [(1.0, 0.0), (0.0, 0.0), (2.0, 1.0), (0.0, 1.0), (2.0, 0.0), (1.0, 0.5), (1.0, 1.0)]
    hull = convex_hull(points)
    assert hull == RECTANGLE  # counter-clockwise from the lowest-left point
    assert convex_hull([(0.0, 0.0), (0.0, 0.0)]) == [(0.0, 0.0)]


@pytest.mark.parametrize(
    ("point", "expected"),
    [
        ((1.0, 0.5), 0.5),  # the centre: half the width
        ((0.2, 0.5), 0.2),  # nearest the left edge
        ((1.9, 0.3), 0.1),  # nearest the right edge
        ((1.0, 0.0), 0.0),  # on an edge
        ((3.0, 0.5), -1.0),  # outside, beside the right edge
        ((3.0, 2.0), -math.sqrt(2.0)),  # outside, nearest a corner
        ((-0.5, -0.5), -math.sqrt(0.5)),
    ],
)
def test_signed_distance_on_a_rectangle(point: tuple[float, float], expected: float) -> None:
    assert signed_distance_to_polygon(*point, RECTANGLE) == pytest.approx(expected, abs=1e-12)
    # the hull's order is what the function expects: any order of the corners gives the same
    assert signed_distance_to_polygon(*point, convex_hull(RECTANGLE[::-1])) == pytest.approx(expected, abs=1e-12)


def test_signed_distance_to_a_segment_or_point_is_never_inside() -> None:
    segment = SupportPolygon([(0.0, 0.0), (1.0, 0.0)])
    assert segment.margin(0.5, 0.0) == pytest.approx(0.0)
    assert segment.margin(0.5, 0.3) == pytest.approx(-0.3)
    assert segment.margin(2.0, 0.0) == pytest.approx(-1.0)
    assert SupportPolygon([(1.0, 1.0)]).margin(1.0, 2.0) == pytest.approx(-1.0)
    assert math.isnan(SupportPolygon([]).margin(0.0, 0.0))


# --- arithmetic on synthetic data ---------------------------------------------------------------


def test_force_ratios() -> None:
    assert force_ratios((30.0, -40.0, 100.0)) == pytest.approx((0.3, 0.4))


def test_cost_of_transport_arithmetic() -> None:
    # 1962 J to carry 100 kg 2 m: 1962 / (100 * 9.81 * 2) = 1
    assert cost_of_transport(1962.0, 100.0, 2.0) == pytest.approx(1962.0 / (100.0 * GRAVITY * 2.0))
    assert cost_of_transport(1962.0, 100.0, 0.01) is None  # standing: undefined


def test_step_length_width_duration_from_touchdowns() -> None:
    initial = {"left": (0.0, 0.125, 0.0), "right": (0.0, -0.125, 0.0)}
    touchdowns = [
        (1.0, "left", (0.3, 0.125, 0.0), 0.0),
        (1.5, "right", (0.6, -0.12, 0.0), 0.0),
        (2.1, "left", (0.8, 0.13, 0.0), 0.0),
    ]
    lengths, widths, durations = step_geometry(touchdowns, initial)
    np.testing.assert_allclose(lengths, [0.3, 0.3, 0.2])
    np.testing.assert_allclose(widths, [0.25, 0.245, 0.25])
    np.testing.assert_allclose(durations, [0.5, 0.6])
    # the same walk along +y (heading 90 deg): the same lengths and widths
    turned = [(t, side, (-p[1], p[0], 0.0), math.pi / 2) for t, side, p, _ in touchdowns]
    initial_turned = {side: (-p[1], p[0], 0.0) for side, p in initial.items()}
    lengths_turned, widths_turned, _ = step_geometry(turned, initial_turned)
    np.testing.assert_allclose(lengths_turned, lengths, atol=1e-12)
    np.testing.assert_allclose(widths_turned, widths, atol=1e-12)


def _standing_observation(model: RobotModel, t: float) -> Observation:
    q = model.standing_configuration()
    n = len(model.joint_names)
    return Observation(t, q[7:].copy(), np.zeros(n), q[0:3].copy(), q[3:7].copy(), np.zeros(3), np.zeros(3))


def _sole_contacts(model: RobotModel, q: np.ndarray, force: tuple[float, float, float]) -> dict[str, FootContact]:
    """Both soles flat, their 4 corners carrying ``force`` per foot equally."""
    text = Path(model.urdf_path).read_text()
    pin.framesForwardKinematics(model.model, model.data, q)
    out = {}
    for link in FOOT_LINKS:
        placement = model.data.oMf[model.model.getFrameId(link)]
        corners = placement.translation + sole_corners_in_foot(text, link) @ placement.rotation.T
        out[link] = FootContact(np.array(force), corners, np.full(4, force[2] / 4))
    return out


def test_collector_on_synthetic_ticks(model: RobotModel, tmp_path: Path) -> None:
    """A still robot on flat soles with a constant force: the force ratios, the mechanical
    work of a constant power, no steps, the margins of the CoM, the YAML files."""
    dt, n = 0.001, 300
    collector = MetricsCollector(model, dt, model.joint_names, series=True)
    force = (30.0, -40.0, 725.0)
    obs0 = _standing_observation(model, 0.0)
    contacts = _sole_contacts(model, state_from_observation(obs0)[0], force)
    tau = np.zeros(len(model.joint_names))
    tau[model.joint_names.index("l_leg_kny")] = 10.0
    qd = np.zeros(len(model.joint_names))
    qd[model.joint_names.index("l_leg_kny")] = -2.0  # |tau qdot| = 20 W
    for k in range(n):
        obs = _standing_observation(model, (k + 1) * dt)
        obs = Observation(
            obs.time,
            obs.joint_positions,
            qd,
            obs.position_base_in_world,
            obs.quaternion_base_in_world_xyzw,
            obs.linear_velocity_base_in_world,
            obs.angular_velocity_base_in_world,
        )
        collector.update(obs, tau, contacts)
    summary = collector.summary()
    q, v = state_from_observation(obs)
    for foot in FOOT_LINKS:
        assert summary["force_ratio"][foot]["x_max"] == pytest.approx(30.0 / 725.0, abs=1e-4)
        assert summary["force_ratio"][foot]["y_mean"] == pytest.approx(40.0 / 725.0, abs=1e-4)
    assert summary["mechanical_work_j"] == pytest.approx(20.0 * n * dt, rel=1e-9)
    assert summary["cost_of_transport"] is None
    assert summary["step_count"] == 0
    assert summary["torque_rms_nm"]["l_leg_kny"] == pytest.approx(10.0)
    assert summary["torque_rms_nm"]["r_leg_kny"] == 0.0
    assert summary["double_support_s"] == pytest.approx((n - 1) * dt, abs=1e-9)
    # the capture point (the knee moves the CoM) and the CoP, to the soles' hull
    pin.centerOfMass(model.model, model.data, q, v)
    com, vcom = model.data.com[0].copy(), model.data.vcom[0].copy()
    points = np.vstack([c.points_in_world for c in contacts.values()])
    omega = math.sqrt(GRAVITY / (com[2] - points[:, 2].mean()))
    capture_point = com[:2] + vcom[:2] / omega
    polygon = convex_hull(points[:, :2])
    expected = signed_distance_to_polygon(*capture_point, polygon)
    assert summary["cp_margin_min_m"] == pytest.approx(expected, abs=2e-4)  # the 0.1 mm grid
    cop = points[:, :2].mean(axis=0)  # equal corner forces
    assert summary["cop_margin_mean_m"] == pytest.approx(signed_distance_to_polygon(*cop, polygon), abs=2e-4)

    written = collector.write(tmp_path)
    names = {p.stem for p in written}
    assert {"com_trajectory", "cp_margin", "cop_margin", "cost_of_transport", "torque_rms_nm", "touchdowns"} <= names
    trajectory = yaml.safe_load((tmp_path / "com_trajectory.yaml").read_text())
    assert trajectory["type"] == "matrix"
    assert trajectory["labels"] == ["t", "x", "y", "z"]
    rows = np.array(trajectory["value"])
    assert rows.shape == (n // 10, 4)  # 100 Hz
    np.testing.assert_allclose(rows[:, 1:], np.tile(com, (len(rows), 1)), atol=1e-6)  # q is constant
    work = yaml.safe_load((tmp_path / "mechanical_work_j.yaml").read_text())
    assert work == {"type": "scalar", "value": pytest.approx(20.0 * n * dt)}
    torque = yaml.safe_load((tmp_path / "torque_rms_nm.yaml").read_text())
    assert torque["type"] == "vector" and len(torque["labels"]) == len(torque["value"]) == 12
    assert yaml.safe_load((tmp_path / "cost_of_transport.yaml").read_text()) == {"type": "scalar", "value": None}


def test_heading_metrics_of_a_rigid_turn(model: RobotModel) -> None:
    """The robot, joints still, turning as a rigid body at omega about a point r to its left:
    the mean yaw rate is omega; the CoM's velocity in the heading frame is omega x (CoM - centre)
    (forward omega (r - o_y), lateral omega o_x, o the CoM in the pelvis frame); the yaw error
    against the commanded heading omega t is 0, against the default heading 0 it grows."""
    dt, n, omega, radius = 0.001, 4000, 0.4, 1.5
    standing = _standing_observation(model, 0.0)
    q0, v0 = state_from_observation(standing)
    pin.centerOfMass(model.model, model.data, q0, v0)
    offset = model.data.com[0] - standing.position_base_in_world  # pelvis frame = world at yaw 0
    empty = {link: FootContact(np.zeros(3), np.zeros((0, 3)), np.zeros(0)) for link in FOOT_LINKS}
    tau = np.zeros(len(model.joint_names))
    collectors = {
        "commanded": MetricsCollector(model, dt, model.joint_names),
        "zero": MetricsCollector(model, dt, model.joint_names),
    }
    for k in range(n):
        t = (k + 1) * dt
        yaw = omega * t
        c, s = math.cos(yaw), math.sin(yaw)
        base = standing.position_base_in_world + np.array([radius * s, radius * (1 - c), 0.0])
        obs = Observation(
            t,
            standing.joint_positions,
            np.zeros(len(model.joint_names)),
            base,
            np.array([0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)]),
            np.array([omega * radius * c, omega * radius * s, 0.0]),
            np.array([0.0, 0.0, omega]),
        )
        collectors["commanded"].heading_command = yaw
        for collector in collectors.values():
            collector.update(obs, tau, empty)
    commanded, zero = (collectors[k].summary() for k in ("commanded", "zero"))
    assert commanded["mean_yaw_rate_rad_s"] == pytest.approx(omega, abs=1e-4)
    assert commanded["mean_forward_velocity_m_s"] == pytest.approx(omega * (radius - offset[1]), abs=1e-3)
    assert commanded["mean_lateral_velocity_m_s"] == pytest.approx(omega * offset[0], abs=1e-3)
    assert commanded["yaw_error_max_deg"] == pytest.approx(0.0, abs=1e-6)
    assert zero["yaw_error_max_deg"] == pytest.approx(math.degrees(omega * n * dt), abs=0.5)


def test_yaml_files_format(tmp_path: Path) -> None:
    docs = {
        "a_scalar": {"type": "scalar", "value": 0.25},
        "a_vector": {"type": "vector", "value": [1.0, 2.5, float("nan"), 1e-05, -3e-06]},
        "a_matrix": {"type": "matrix", "labels": ["t", "x"], "value": [[0.0, 1.0], [0.01, 2.0]]},
        "empty": {"type": "matrix", "labels": ["t", "x"], "value": []},
    }
    write_indicators(docs, tmp_path)
    assert sorted(p.stem for p in tmp_path.iterdir()) == ["a_matrix", "a_scalar", "a_vector", "empty"]
    assert yaml.safe_load((tmp_path / "a_scalar.yaml").read_text()) == {"type": "scalar", "value": 0.25}
    vector = yaml.safe_load((tmp_path / "a_vector.yaml").read_text())
    assert vector["type"] == "vector" and vector["value"][:2] == [1.0, 2.5] and math.isnan(vector["value"][2])
    assert vector["value"][3:] == [1e-05, -3e-06]  # floats, not strings (YAML 1.1 needs the dot)
    matrix = yaml.safe_load((tmp_path / "a_matrix.yaml").read_text())
    assert matrix == {"type": "matrix", "labels": ["t", "x"], "value": [[0.0, 1.0], [0.01, 2.0]]}
    assert yaml.safe_load((tmp_path / "empty.yaml").read_text())["value"] == []


# --- standing runs --------------------------------------------------------------------------------


def _stand(engine: str, seconds: float, **kwargs):
    import walkctl

    exp = walkctl.load_experiment("stand", overrides=[f"world.engine={engine}", f"duration={seconds}"])
    session = walkctl.Session(exp, **kwargs)
    session.run()
    return session


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["pybullet", "mujoco"])
def test_contact_forces_carry_the_weight_when_standing(engine: str) -> None:
    with _stand(engine, 0.5) as session:
        contacts = session.world.foot_contacts()
        weight = session.model.total_mass * GRAVITY
        total = sum(c.force_in_world for c in contacts.values())
        assert total[2] == pytest.approx(weight, rel=0.03)
        assert np.hypot(total[0], total[1]) < 0.05 * weight
        for foot, contact in contacts.items():
            assert len(contact.points_in_world) >= 3, foot  # a flat sole: its corners
            assert contact.normal_forces.sum() == pytest.approx(contact.force_in_world[2], rel=0.02)
            assert contact.force_in_world[2] > CONTACT_THRESHOLD_BW * weight


@pytest.mark.slow
def test_standing_margins_are_the_com_projection_to_the_soles_edge(tmp_path: Path) -> None:
    """Standing still: the capture point is the CoM's ground projection, and its margin is its
    distance to the nearest edge of the soles' hull (from the URDF's sole boxes, not the
    simulator's contact points); the CoP is inside, near the CoM's projection."""
    with _stand("pybullet", 1.0, metrics_dir=tmp_path) as session:
        metrics, world, model = session.metrics, session.world, session.model
        q, v = state_from_observation(session.observation)
        com = model.com(q)
        pin.centerOfMass(model.model, model.data, q, v)
        assert np.linalg.norm(model.data.vcom[0][:2]) < 0.01  # still
        text = Path(model.urdf_path).read_text()
        corners = [
            world.link_world_position(link) + sole_corners_in_foot(text, link) @ world.link_world_rotation(link).T
            for link in FOOT_LINKS
        ]
        soles = convex_hull(np.vstack(corners)[:, :2])
        expected = signed_distance_to_polygon(com[0], com[1], soles)
        assert expected > 0.05
        assert metrics.cp_margin == pytest.approx(expected, abs=3e-3)
        assert 0.0 < metrics.cop_margin <= expected + 0.03
        summary = session.summary()["metrics"]
        assert summary["step_count"] == 0 and summary["flight_s"] == 0.0
        assert summary["cop_margin_min_m"] > -1e-3  # on the edge at worst, as the feet settle
        assert summary["cop_margin_mean_m"] > 0.05
        assert summary["cp_margin_min_m"] > 0.0
    # the indicator files, written when the session closed
    cop = np.array(yaml.safe_load((tmp_path / "cop_trajectory.yaml").read_text())["value"])
    assert np.all(np.linalg.norm(cop[-50:, 1:] - com[:2], axis=1) < 0.03)  # the CoP near the CoM's projection
    margins = yaml.safe_load((tmp_path / "cp_margin.yaml").read_text())
    assert margins["labels"] == ["t", "margin"] and margins["value"][-1][1] == pytest.approx(expected, abs=3e-3)


@pytest.mark.slow
def test_cli_writes_the_indicator_files(tmp_path: Path) -> None:
    out, summary_path = tmp_path / "metrics", tmp_path / "summary.json"
    args = ["run", "stand", "--duration", "0.2", "--no-recording", "--quiet", "--summary", str(summary_path)]
    result = subprocess.run(
        [sys.executable, "-m", "walkctl", *args, "--metrics", str(out)],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    summary = json.loads(summary_path.read_text())
    assert summary["metrics"]["step_count"] == 0
    assert set(summary["metrics"]["torque_rms_nm"]) == {f"{s}_leg_{j}" for s in "lr" for j in JOINTS}
    for name in ("com_trajectory", "cp_margin", "cop_margin", "cp_margin_min_m", "cost_of_transport", "support_phases"):
        doc = yaml.safe_load((out / f"{name}.yaml").read_text())
        assert doc["type"] in ("scalar", "vector", "matrix"), name
    assert yaml.safe_load((out / "cp_margin_min_m.yaml").read_text())["value"] == summary["metrics"]["cp_margin_min_m"]


@pytest.mark.slow
def test_metrics_off() -> None:
    import walkctl

    exp = walkctl.load_experiment("stand", overrides=["duration=0.05"])
    with walkctl.Session(exp, metrics=False) as session:
        session.run()
        assert session.metrics is None and session.summary()["metrics"] is None


JOINTS = ("hpz", "hpx", "hpy", "kny", "aky", "akx")
