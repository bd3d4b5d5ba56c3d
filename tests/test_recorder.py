"""The Rerun recorder writes the contract's entities at the right rates, and the URDF shapes parse."""

from __future__ import annotations

import inspect
import warnings
import xml.etree.ElementTree as ET
from collections import Counter
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
import rerun as rr
from rerun.chunk import RrdReader

from walkctl.record.rerun import NullRecorder, RerunRecorder
from walkctl.record.sample import TickSample
from walkctl.record.urdf_shapes import load_link_names, load_link_shapes, quaternion_xyzw_from_rpy

URDF = Path(__file__).resolve().parents[1] / "urdf" / "atlas_v3.urdf"
LEG_JOINTS = [f"{s}_leg_{j}" for s in "lr" for j in ("hpz", "hpx", "hpy", "kny", "aky", "akx")]
DT_S = 0.001
N_TICKS = 2050  # not a multiple of flush_every: close() must send the partial chunk
POSE_EVERY = 10
PUSH_S = (1.0, 1.3)
STEP_PERIOD_S = 0.5


@pytest.fixture(autouse=True)
def strict_rerun() -> Iterator[None]:
    """Bad arguments to Rerun raise instead of warning."""
    previous = rr.strict_mode()
    rr.set_strict_mode(True)
    yield
    rr.set_strict_mode(previous)


def rotation_from_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF convention R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def rotation_from_quaternion_xyzw(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def quaternion_xyzw_from_rotation(r: np.ndarray) -> np.ndarray:
    w = np.sqrt(max(1.0 + np.trace(r), 1e-12)) / 2
    return np.array([(r[2, 1] - r[1, 2]) / (4 * w), (r[0, 2] - r[2, 0]) / (4 * w), (r[1, 0] - r[0, 1]) / (4 * w), w])


def zero_posture_link_poses(link_names: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """Link origins (L, 3) [m] and quaternions (L, 4) at q = 0 with the pelvis at 0.9 m: a fake but readable pose."""
    root = ET.parse(URDF).getroot()
    joints = {j.find("child").attrib["link"]: j for j in root.findall("joint")}
    poses: dict[str, tuple[np.ndarray, np.ndarray]] = {}

    def pose(link: str) -> tuple[np.ndarray, np.ndarray]:
        if link not in poses:
            joint = joints.get(link)
            if joint is None:
                poses[link] = (np.array([0.0, 0.0, 0.9]), np.eye(3))
            else:
                parent_position, parent_rotation = pose(joint.find("parent").attrib["link"])
                origin = joint.find("origin")
                xyz = np.array([float(v) for v in origin.attrib.get("xyz", "0 0 0").split()])
                rpy = [float(v) for v in origin.attrib.get("rpy", "0 0 0").split()]
                poses[link] = (parent_position + parent_rotation @ xyz, parent_rotation @ rotation_from_rpy(*rpy))
        return poses[link]

    positions = np.array([pose(link)[0] for link in link_names])
    quaternions = np.array([quaternion_xyzw_from_rotation(pose(link)[1]) for link in link_names])
    return positions, quaternions


def synthetic_run(recorder: RerunRecorder | NullRecorder, link_names: list[str], n_ticks: int) -> dict[str, int]:
    """Walk the zero posture forward at 0.3 m/s with sine torques, a plan, swing arcs, a push, touchdowns."""
    positions0, quaternions = zero_posture_link_poses(link_names)
    counts = Counter[str]()
    recorder.log_terrain(
        np.array([[-5.0, -5.0, 0.0], [50.0, -5.0, 0.0], [50.0, 5.0, 0.0], [-5.0, 5.0, 0.0]]),
        np.array([[0, 1, 2], [0, 2, 3]]),
    )
    pushing = False
    for k in range(n_ticks):
        t = k * DT_S
        forward = np.array([0.3 * t, 0.02 * np.sin(2 * np.pi * t), 0.0])
        phase = (t % STEP_PERIOD_S) / STEP_PERIOD_S
        step = int(t // STEP_PERIOD_S)
        side_y = 0.125 if step % 2 == 0 else -0.125
        swing = None
        if phase < 0.8:  # single support, then a short double support without swing arc
            s = np.linspace(0.0, 1.0, 12)[:, None]
            swing = np.hstack([0.3 * t - 0.15 + 0.3 * s, np.full_like(s, side_y), 0.1 * np.sin(np.pi * s)])
        plan = np.array([[0.3 * t + 0.15 * (i + 1), 0.125 * (-1) ** (step + i), 0.0] for i in range(5)])
        push_on = PUSH_S[0] <= t < PUSH_S[1]
        if push_on != pushing:
            recorder.event(t, "push start" if push_on else "push end")
            counts["events"] += 1
            pushing = push_on
        recorder.log(
            TickSample(
                time=t,
                link_positions_in_world=positions0 + forward,
                link_quaternions_xyzw_in_world=quaternions,
                com_position_in_world=np.array([0.3 * t, 0.0, 1.0]),
                com_velocity_in_world=np.array([0.3 + 0.05 * np.sin(4 * np.pi * t), 0.02, 0.0]),
                v_ref=np.array([0.3, 0.0]),
                leg_torques=np.sin(2 * np.pi * t + np.arange(12)) * 50.0,
                mpc_ms=0.4 if k % 10 == 0 else 0.0,
                wbc_ms=0.3,
                planned_footsteps_in_world=plan,
                swing_arc_in_world=swing,
                push=(forward + [0.0, 0.0, 0.9], np.array([0.0, 60.0, 0.0])) if push_on else None,
            )
        )
        if k > 0 and k % int(STEP_PERIOD_S / DT_S) == 0:
            recorder.touchdown(t, np.array([0.3 * t, side_y, 0.0]), "left" if side_y > 0 else "right")
            counts["touchdowns"] += 1
    return counts


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Path, list[str], dict[str, int]]]:
    """~2 s of synthetic walking recorded once for the module (strict: set here, before the autouse fixture)."""
    previous = rr.strict_mode()
    rr.set_strict_mode(True)
    path = tmp_path_factory.mktemp("rec") / "run.rrd"
    link_names = load_link_names(URDF)
    recorder = RerunRecorder(
        path,
        link_names=link_names,
        link_shapes=load_link_shapes(URDF),
        leg_joint_names=LEG_JOINTS,
        experiment_name="test",
        pose_every=POSE_EVERY,
        recording_id="test",
    )
    with recorder:
        counts = synthetic_run(recorder, link_names, N_TICKS)
        recorder.event(N_TICKS * DT_S, "fall: torso tilt 50 deg", level="ERROR")  # closing mid-chunk, as on a fall
    recorder.close()  # a second close is a no-op
    rr.set_strict_mode(previous)
    yield path, link_names, counts


def temporal_rows(path: Path) -> Counter[str]:
    rows = Counter[str]()
    for chunk in RrdReader(path).stream():
        if not chunk.is_static:
            rows[chunk.entity_path] += chunk.num_rows
    return rows


def column_values(path: Path, entity: str, column: str) -> list:
    values: list = []
    for chunk in RrdReader(path).stream():
        if chunk.entity_path == entity and not chunk.is_static:
            batch = chunk.to_record_batch()
            values += batch.column(column).to_pylist()
    return values


def test_contract_entities_present(recording: tuple[Path, list[str], dict[str, int]]) -> None:
    path, link_names, _ = recording
    entities = {chunk.entity_path for chunk in RrdReader(path).stream()}
    expected = {
        "/world/terrain",
        "/world/robot",
        "/world/com",
        "/world/com/trail",
        "/world/footsteps/planned",
        "/world/footsteps/actual",
        "/world/swing",
        "/world/push",
        "/events",
        "/plots/com_velocity/x",
        "/plots/com_velocity/y",
        "/plots/v_ref/x",
        "/plots/v_ref/y",
        "/plots/timing/mpc",
        "/plots/timing/wbc",
        "/plots/heading_rate/command",
        "/plots/heading_rate/measured",
        *(f"/plots/torque/{joint}" for joint in LEG_JOINTS),
        *(f"/world/robot/{link}" for link in link_names),
    }
    assert expected - entities == set()


def test_row_counts(recording: tuple[Path, list[str], dict[str, int]]) -> None:
    path, link_names, counts = recording
    rows = temporal_rows(path)
    for entity in ["/plots/com_velocity/x", "/plots/v_ref/y", "/plots/timing/wbc"]:
        assert rows[entity] == N_TICKS, entity
    for joint in LEG_JOINTS:
        assert rows[f"/plots/torque/{joint}"] == N_TICKS, joint
    n_poses = N_TICKS // POSE_EVERY + (N_TICKS % POSE_EVERY > 0)
    assert rows["/world/robot"] == n_poses * len(link_names)  # one row per link frame per pose tick
    assert rows["/world/com"] == n_poses
    assert rows["/world/footsteps/planned"] == n_poses
    assert rows["/world/footsteps/actual"] == counts["touchdowns"]
    assert rows["/events"] == counts["events"] + counts["touchdowns"] + 1


def test_values_round_trip(recording: tuple[Path, list[str], dict[str, int]]) -> None:
    """Every tick's value at its exact tick time (Rerun reads the buffers later: a reused view would corrupt them)."""
    path, link_names, _ = recording
    t_ns = np.array(column_values(path, "/plots/torque/l_leg_kny", "sim_time"), dtype="timedelta64[ns]").astype(int)
    torques = np.array(column_values(path, "/plots/torque/l_leg_kny", "Scalars:scalars")).ravel()
    order = np.argsort(t_ns)
    k = np.arange(N_TICKS)
    np.testing.assert_array_equal(t_ns[order], k * 1_000_000)
    np.testing.assert_allclose(torques[order], np.sin(2 * np.pi * k * DT_S + 3) * 50.0)

    pose_t_ns = np.array(column_values(path, "/world/robot", "sim_time"), dtype="timedelta64[ns]").astype(int)
    translations = np.array([row[0] for row in column_values(path, "/world/robot", "Transform3D:translation")])
    pelvis = np.array([f[0] == "pelvis" for f in column_values(path, "/world/robot", "Transform3D:child_frame")])
    positions0, _ = zero_posture_link_poses(link_names)
    expected_x = positions0[link_names.index("pelvis"), 0] + 0.3 * pose_t_ns[pelvis] * 1e-9
    np.testing.assert_allclose(translations[pelvis, 0], expected_x, atol=1e-6)
    child_frames = [f[0] for f in column_values(path, "/world/robot", "Transform3D:child_frame")]
    assert Counter(child_frames) == Counter(link_names * (len(child_frames) // len(link_names)))
    parent_frames = {f[0] for f in column_values(path, "/world/robot", "Transform3D:parent_frame")}
    assert parent_frames == {"tf#/"}


def test_push_arrow_is_cleared(recording: tuple[Path, list[str], dict[str, int]]) -> None:
    path, _, _ = recording
    vectors = column_values(path, "/world/push", "Arrows3D:vectors")
    assert vectors[-1] == []  # the last row, at the end of the push, has no arrow
    assert all(len(v) == 1 for v in vectors[:-1])
    np.testing.assert_allclose(vectors[0][0], [0.0, 60.0 * 0.005, 0.0], rtol=1e-6)


def test_swing_arc_appears_and_clears(recording: tuple[Path, list[str], dict[str, int]]) -> None:
    path, _, _ = recording
    strips = column_values(path, "/world/swing", "LineStrips3D:strips")
    assert any(len(s) == 1 and len(s[0]) == 12 for s in strips)
    assert any(len(s) == 0 for s in strips)  # double support: cleared


def read_all(path: Path) -> list[warnings.WarningMessage]:
    """Read every chunk of ``path`` and open it as a LazyStore (needs the footer); the warnings raised."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        reader = RrdReader(path)
        assert sum(1 for _ in reader.stream()) > 0
        reader.blueprints()
        try:
            reader.store()  # raises on a legacy file (no footer/manifest)
        except RuntimeError as error:
            warnings.warn(f"store(): {error}", RuntimeWarning, stacklevel=1)
    return caught


def test_file_has_footer_and_reads_without_warning(recording: tuple[Path, list[str], dict[str, int]]) -> None:
    """Rerun 0.41 warns "RRD file has no footer/manifest ... legacy format" (a RerunWarning) on a file
    without the footer; the recorder writes it by default, so reading gives no warning at all."""
    path, _, _ = recording
    caught = read_all(path)
    assert [f"{w.category.__name__}: {w.message}" for w in caught] == []
    assert len(RrdReader(path).store()) > 0  # the manifest lists the chunks


def test_no_footer_file_warns(tmp_path: Path) -> None:
    """The check above sees the legacy-format warning when there is one (write_footer=False)."""
    path = tmp_path / "legacy.rrd"
    link_names = load_link_names(URDF)
    with RerunRecorder(
        path,
        link_names=link_names,
        link_shapes=[],
        leg_joint_names=LEG_JOINTS,
        experiment_name="legacy",
        write_footer=False,
    ) as recorder:
        synthetic_run(recorder, link_names, 20)
    messages = [str(w.message) for w in read_all(path)]
    assert any("no footer" in m and "legacy format" in m for m in messages), messages


def test_one_chunk_per_entity_per_flush(tmp_path: Path) -> None:
    """The footer's manifest holds ~2 kB per chunk until close: after the static data, each flush makes
    one chunk per entity (touchdowns, events and the trail included), however many rows it holds."""
    path = tmp_path / "chunks.rrd"
    link_names = load_link_names(URDF)
    flush_every, n_ticks = 1000, 2500  # three flushes, the last one partial
    with RerunRecorder(
        path,
        link_names=link_names,
        link_shapes=[],
        leg_joint_names=LEG_JOINTS,
        experiment_name="chunks",
        flush_every=flush_every,
    ) as recorder:
        synthetic_run(recorder, link_names, n_ticks)
    temporal = Counter(chunk.entity_path for chunk in RrdReader(path).stream() if not chunk.is_static)
    n_flushes = -(-n_ticks // flush_every)
    assert max(temporal.values()) <= n_flushes, temporal
    assert temporal["/plots/com_velocity/x"] == temporal["/world/robot"] == n_flushes
    assert temporal["/events"] <= n_flushes and temporal["/world/footsteps/actual"] <= n_flushes
    assert temporal["/world/com/trail"] == n_flushes


def test_com_trail_every_tenth_pose(recording: tuple[Path, list[str], dict[str, int]]) -> None:
    """A trail strip every 10 pose ticks (0.1 s) and one at the last pose; each covers the last 2 s."""
    path, _, _ = recording
    t_ns = np.array(column_values(path, "/world/com/trail", "sim_time"), dtype="timedelta64[ns]").astype(int)
    strips = column_values(path, "/world/com/trail", "LineStrips3D:strips")
    last_pose_ns = (N_TICKS - 1) // POSE_EVERY * POSE_EVERY * 1_000_000
    expected = sorted({*range(0, N_TICKS * 1_000_000, POSE_EVERY * 10 * 1_000_000), last_pose_ns})
    assert sorted(t_ns) == expected
    last = np.array(strips[int(np.argmax(t_ns))][0])
    np.testing.assert_allclose(last[-1], [0.3 * last_pose_ns * 1e-9, 0.0, 1.0], atol=1e-6)
    first_s = last[0, 0] / 0.3  # the synthetic CoM moves at 0.3 m/s: x gives the time of the oldest point
    assert 2.0 - 2 * POSE_EVERY * DT_S < last_pose_ns * 1e-9 - first_s <= 2.0 + 1e-6  # ~2 s of trail


def test_touchdown_boxes_keep_every_sole(recording: tuple[Path, list[str], dict[str, int]]) -> None:
    """Each touchdown row holds all soles so far, coloured by side; the sole box has the model's foot size."""
    path, _, counts = recording
    centers = column_values(path, "/world/footsteps/actual", "Boxes3D:centers")
    colors = column_values(path, "/world/footsteps/actual", "Boxes3D:colors")
    assert [len(c) for c in centers] == list(range(1, counts["touchdowns"] + 1))
    np.testing.assert_allclose(centers[-1][-1], [0.3 * 2.0, 0.125, 0.005], atol=1e-6)  # the 4th, at 2.0 s (left)
    assert len(set(colors[-1])) == 2  # both sides
    static = [c for c in RrdReader(path).stream() if c.is_static and c.entity_path == "/world/footsteps/actual"]
    half_sizes = static[0].to_record_batch().column("Boxes3D:half_sizes").to_pylist()[0][0]
    np.testing.assert_allclose(half_sizes, [0.13, 0.0624435, 0.005], rtol=1e-6)


def test_blueprint_stored(recording: tuple[Path, list[str], dict[str, int]]) -> None:
    path, _, _ = recording
    assert len(RrdReader(path).blueprints()) == 1


def test_close_after_partial_chunk_and_twice(tmp_path: Path) -> None:
    link_names = load_link_names(URDF)
    path = tmp_path / "fall.rrd"
    recorder = RerunRecorder(
        path, link_names=link_names, link_shapes=[], leg_joint_names=LEG_JOINTS, experiment_name="fall"
    )
    synthetic_run(recorder, link_names, 37)
    recorder.close()
    recorder.close()
    assert temporal_rows(path)["/plots/com_velocity/x"] == 37
    with pytest.raises(RuntimeError, match="after close"):
        synthetic_run(recorder, link_names, 1)


def test_null_recorder_mirrors_public_api() -> None:
    def public(cls: type) -> dict[str, inspect.Signature]:
        return {
            name: inspect.signature(member)
            for name, member in inspect.getmembers(cls, inspect.isfunction)
            if not name.startswith("_") or name in ("__enter__", "__exit__")
        }

    rerun_api, null_api = public(RerunRecorder), public(NullRecorder)
    assert rerun_api.keys() == null_api.keys()
    for name in rerun_api:
        assert list(rerun_api[name].parameters) == list(null_api[name].parameters), name
    synthetic_run(NullRecorder(), load_link_names(URDF), 20)


def test_bad_touchdown_side_is_reported(tmp_path: Path) -> None:
    recorder = RerunRecorder(
        tmp_path / "x.rrd", link_names=["pelvis"], link_shapes=[], leg_joint_names=[], experiment_name="x"
    )
    with recorder, pytest.raises(ValueError, match=r"one of \['left', 'right'\], got 'l'"):
        recorder.touchdown(0.0, np.zeros(3), "l")


def test_urdf_shapes() -> None:
    shapes = load_link_shapes(URDF)
    link_names = load_link_names(URDF)
    assert len(link_names) == 32
    assert {s.link for s in shapes} <= set(link_names)
    assert {s.kind for s in shapes} == {"box", "cylinder", "sphere"}
    pelvis = next(s for s in shapes if s.link == "pelvis")
    assert pelvis.kind == "box" and pelvis.size == (0.2, 0.3, 0.14)
    assert pelvis.position_in_link == (0.0, 0.0, 0.03) and pelvis.rgba == (0.25, 0.27, 0.3, 1.0)
    for s in shapes:
        assert len(s.size) == {"box": 3, "cylinder": 2, "sphere": 1}[s.kind] and min(s.size) > 0
        assert np.linalg.norm(s.quaternion_xyzw_in_link) == pytest.approx(1.0)


@pytest.mark.parametrize("rpy", [(0.3, 0.0, 0.0), (0.0, -0.7, 0.0), (0.0, 0.0, 2.0), (3.14159, 0.785398, 3.14159)])
def test_rpy_quaternion_matches_fixed_axis_rotation(rpy: tuple[float, float, float]) -> None:
    q = np.array(quaternion_xyzw_from_rpy(*rpy))
    np.testing.assert_allclose(rotation_from_quaternion_xyzw(q), rotation_from_rpy(*rpy), atol=1e-12)


def test_margins_are_plotted_when_asked(tmp_path: Path) -> None:
    """``margins=True`` (metrics on): the capture-point and CoP margins as two more series."""
    path = tmp_path / "margins.rrd"
    link_names = load_link_names(URDF)
    positions, quaternions = zero_posture_link_poses(link_names)
    with RerunRecorder(
        path,
        link_names=link_names,
        link_shapes=[],
        leg_joint_names=LEG_JOINTS,
        experiment_name="margins",
        margins=True,
    ) as recorder:
        for k in range(20):
            recorder.log(
                TickSample(
                    time=k * DT_S,
                    link_positions_in_world=positions,
                    link_quaternions_xyzw_in_world=quaternions,
                    com_position_in_world=np.zeros(3),
                    com_velocity_in_world=np.zeros(3),
                    v_ref=np.zeros(2),
                    leg_torques=np.zeros(12),
                    mpc_ms=0.0,
                    wbc_ms=0.0,
                    cp_margin=0.1 - 0.001 * k,
                    cop_margin=0.05,
                )
            )
    cp = np.array(column_values(path, "/plots/margins/capture_point", "Scalars:scalars")).ravel()
    cop = np.array(column_values(path, "/plots/margins/cop", "Scalars:scalars")).ravel()
    np.testing.assert_allclose(np.sort(cp), np.sort(0.1 - 0.001 * np.arange(20)))
    np.testing.assert_allclose(cop, 0.05)
    assert temporal_rows(path)["/plots/timing/wbc"] == 20  # the other series keep their place
