"""Rerun recording of a walking run: buffered per tick, sent in columns, streamed to one .rrd file.

Per-entity ``rr.log`` costs 30-60 us, so nothing here calls it per tick: ``log()`` copies the sample
into preallocated NumPy buffers and every ``flush_every`` ticks each entity gets one chunk (the scalars
as one Arrow record batch, the rest with ``send_columns``). Scalars are kept at the tick rate, link
poses (and the CoM, plan, swing arc, push) every ``pose_every`` ticks, the CoM trail every
``TRAIL_EVERY_POSES`` pose ticks; touchdowns and events are buffered too, so after the static
geometry every chunk in the file is one flush of one entity. ``rr.log`` is used for static data only.
Entity names follow the "Rerun recording" contract of the interface spec.

The file ends with Rerun's footer (its chunk manifest, for random access; without it Rerun 0.41 reads
the file as "legacy format"). The file sink keeps one manifest row per chunk in memory until close,
and the row is dense: one entry per component column of the whole recording (83 here); measured as
RSS, 2-5 kB per chunk. Memory therefore grows with the number of chunks, not with the data: at the
default ``flush_every`` (5 s of 1 kHz ticks) a walking run makes ~5 chunks per simulated second, and
600 s peak 10-15 MB above 60 s (docs/recording.md has the measurements).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from types import TracebackType
from typing import Protocol

import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import Chunk

from walkctl.record.sample import LinkShape, TickSample
from walkctl.robot.model import FOOT_LENGTH, FOOT_WIDTH

TIMELINE = "sim_time"
WORLD_FRAME = "tf#/"  # the implicit frame of the entity root; `world` is attached to it by identity

SOLE_DRAWN_THICKNESS_M = 0.01  # the sole boxes are drawn this thick (a drawing choice, not the model's)
FOOT_SIZE_M = np.array([FOOT_LENGTH, FOOT_WIDTH, SOLE_DRAWN_THICKNESS_M])  # sole box, full sizes [m]
# Footstep points (the MPC's P[i], touchdowns) are sole centres on the ground; the box lies on it.
SOLE_BOX_CENTER_FROM_POINT_M = np.array([0.0, 0.0, 0.5 * FOOT_SIZE_M[2]])
PUSH_ARROW_M_PER_N = 0.005
COM_TRAIL_S = 2.0
TRAIL_EVERY_POSES = 10  # one trail strip per 10 pose ticks (0.1 s at 1 kHz, pose_every=10)
DEFAULT_FLUSH_EVERY = 5000  # ticks per chunk: 5 s at 1 kHz, ~5 chunks per simulated second
_STRIP_TYPE = rr.components.LineStrip3DBatch._ARROW_DATATYPE  # list<fixed_size_list<float32, 3>>
MAX_TOUCHDOWNS = 512  # the newest ones are kept: a long run must not grow each touchdown log without bound
_TRAIL_CAPACITY_TICK_RATE_HZ = 1000.0  # the trail ring is sized for this tick rate (shorter trail above it)

SIDE_COLORS = {"left": (60, 120, 230, 255), "right": (230, 80, 60, 255)}
_SIDE_INDEX = {side: i for i, side in enumerate(SIDE_COLORS)}
_SIDE_COLOR_TABLE = np.array(list(SIDE_COLORS.values()), dtype=np.uint8)
PLAN_COLOR = (80, 200, 120, 140)
#: The commanded heading rate and the pelvis's measured one [rad/s] (about world z).
HEADING_RATE_PATHS = ("plots/heading_rate/command", "plots/heading_rate/measured")
#: The metrics' margins [m] (``margins=True``): capture point and CoP to the support polygon's edge.
MARGIN_PATHS = ("plots/margins/capture_point", "plots/margins/cop")
EVENT_LEVELS = ("TRACE", "DEBUG", "INFO", "WARN", "ERROR", "CRITICAL")


class Recorder(Protocol):
    """What the run loop needs from a recorder; `RerunRecorder` and `NullRecorder` provide it."""

    def log_terrain(self, vertices: np.ndarray, triangles: np.ndarray) -> None: ...
    def log(self, sample: TickSample) -> None: ...
    def touchdown(self, time: float, position_in_world: np.ndarray, side: str, yaw: float = 0.0) -> None: ...
    def event(self, time: float, text: str, level: str = "INFO") -> None: ...
    def close(self) -> None: ...


class NullRecorder:
    """A recorder that records nothing (``--no-recording``)."""

    def log_terrain(self, vertices: np.ndarray, triangles: np.ndarray) -> None:
        """Do nothing."""

    def log(self, sample: TickSample) -> None:
        """Do nothing."""

    def touchdown(self, time: float, position_in_world: np.ndarray, side: str, yaw: float = 0.0) -> None:
        """Do nothing."""

    def event(self, time: float, text: str, level: str = "INFO") -> None:
        """Do nothing."""

    def close(self) -> None:
        """Do nothing."""

    def __enter__(self) -> NullRecorder:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()


class _RaggedRows:
    """Rows of a variable number of float32 points, each with a time; reused across flushes.

    With ``update``, a row is kept on pose ticks while the item is present, and on every tick where it
    appears or disappears (an empty row then clears it in the viewer); ``append`` adds a row as is.
    The stores only grow to the largest flush seen, never with run length.
    """

    def __init__(self, max_rows: int, width: int, points_per_row: int) -> None:
        self.time_s = np.zeros(max_rows)
        self.lengths = np.zeros(max_rows, dtype=np.int64)
        self.points = np.zeros((max_rows * points_per_row, width), dtype=np.float32)
        self.n_rows = 0
        self.n_points = 0
        self.was_present = False

    def keeps(self, present: bool, on_pose_tick: bool) -> bool:
        """Whether ``update`` with an item present or not, on this tick, adds a row."""
        return (present and on_pose_tick) or present != self.was_present

    def update(self, time_s: float, points: np.ndarray | None, on_pose_tick: bool) -> None:
        present = points is not None
        if self.keeps(present, on_pose_tick):
            self.append(time_s, points)
        self.was_present = present

    def append(self, time_s: float, points: np.ndarray | None) -> None:
        """One row at ``time_s`` (rows and points grow past their initial sizes if needed)."""
        k = 0 if points is None else len(points)
        if self.n_rows == len(self.time_s):
            self.time_s = np.concatenate([self.time_s, np.zeros_like(self.time_s)])
            self.lengths = np.concatenate([self.lengths, np.zeros_like(self.lengths)])
        if self.n_points + k > len(self.points):
            grown = np.zeros((2 * (self.n_points + k), self.points.shape[1]), dtype=np.float32)
            grown[: self.n_points] = self.points[: self.n_points]
            self.points = grown
        if k:
            self.points[self.n_points : self.n_points + k] = points
        self.time_s[self.n_rows] = time_s
        self.lengths[self.n_rows] = k
        self.n_rows += 1
        self.n_points += k

    def clear(self) -> None:
        self.n_rows = 0
        self.n_points = 0


class RerunRecorder:
    """Records a run to ``path`` (.rrd) with the default layout stored in the file.

    Call ``log`` every tick; ``close`` (or the context manager) writes what is still buffered.
    ``link_names`` orders the rows of the samples' link arrays, ``leg_joint_names`` their torques.
    Every ``flush_every`` ticks each entity gets one chunk; the file sink holds 2-5 kB per chunk until
    close (the footer's manifest), so keep chunks few: with the default (5 s of ticks) RSS grows ~25 kB
    per simulated second, at ``flush_every=1000`` ~100 kB, at 100 ~0.5 MB. ``write_footer=False``
    (Rerun's legacy format, read with a warning) only for streams of unbounded length.
    """

    def __init__(
        self,
        path: Path,
        *,
        link_names: list[str],
        link_shapes: list[LinkShape],
        leg_joint_names: list[str],
        experiment_name: str,
        flush_every: int = DEFAULT_FLUSH_EVERY,
        pose_every: int = 10,
        recording_id: str | None = None,
        write_footer: bool = True,
        margins: bool = False,
    ) -> None:
        if not link_names:
            raise ValueError("link_names is empty: the recorder needs the robot's links")
        if flush_every < 1 or pose_every < 1:
            raise ValueError(f"flush_every and pose_every must be >= 1, got {flush_every} and {pose_every}")
        unknown = sorted({shape.link for shape in link_shapes} - set(link_names))
        if unknown:
            raise ValueError(f"link_shapes name links that are not in link_names: {unknown}")
        self._link_names = list(link_names)
        self._flush_every = flush_every
        self._pose_every = pose_every
        self._closed = False
        self._tick = 0  # ticks since the start; pose decimation follows it, not the flush boundaries

        self._rec = rr.RecordingStream("walkctl", recording_id=recording_id)
        self._rec.set_log_time_enabled(False)  # no wall clock: same seed, byte-comparable files
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        tracked_link = "pelvis" if "pelvis" in link_names else link_names[0]
        self._rec.save(path, default_blueprint=_default_blueprint(tracked_link), write_footer=write_footer)
        self._rec.send_recording_name(experiment_name)

        # Scalars, one column per plot entity, every tick.
        self._scalar_paths = [
            "plots/com_velocity/x",
            "plots/com_velocity/y",
            "plots/v_ref/x",
            "plots/v_ref/y",
            *(f"plots/torque/{joint}" for joint in leg_joint_names),
            "plots/timing/mpc",
            "plots/timing/wbc",
            *HEADING_RATE_PATHS,
            *(MARGIN_PATHS if margins else ()),
        ]
        self._margins = margins
        self._n_leg_joints = len(leg_joint_names)
        self._time_s = np.zeros(flush_every)
        self._scalars = np.zeros((len(self._scalar_paths), flush_every))  # one contiguous row per series
        self._n_buffered = 0
        self._scalar_schema = _scalar_batch_schema(self._scalar_paths)
        self._unit_list_offsets = pa.array(np.arange(flush_every + 1, dtype=np.int32))

        # Link poses and the CoM, every pose_every ticks.
        n_links = len(link_names)
        max_pose_rows = -(-flush_every // pose_every)
        self._pose_time_s = np.zeros(max_pose_rows)
        self._link_positions_in_world = np.zeros((max_pose_rows, n_links, 3), dtype=np.float32)
        self._link_quaternions_xyzw_in_world = np.zeros((max_pose_rows, n_links, 4), dtype=np.float32)
        self._com_positions_in_world = np.zeros((max_pose_rows, 3), dtype=np.float32)
        self._n_poses = 0
        # Frame ids as Arrow strings once (Rerun takes Arrow arrays of the right type without conversion).
        self._child_frames = pa.array([_frame_id(link) for link in link_names] * max_pose_rows, pa.string())
        self._parent_frames = pa.array([WORLD_FRAME] * (n_links * max_pose_rows), pa.string())

        trail_capacity = int(np.ceil(COM_TRAIL_S * _TRAIL_CAPACITY_TICK_RATE_HZ / pose_every)) + 1
        self._trail_time_s = np.full(trail_capacity, -np.inf)
        self._trail_positions_in_world = np.zeros((trail_capacity, 3), dtype=np.float32)
        self._trail_next = 0
        self._n_pose_ticks = 0  # pose ticks since the start; the trail's cadence follows it
        self._last_trail_time_s: float | None = None
        self._last_pose_time_s: float | None = None

        self._planned = _RaggedRows(flush_every, 4, 8)  # sole centres [m] and yaws [rad]
        self._swing = _RaggedRows(flush_every, 3, 32)  # arc points [m]
        self._push = _RaggedRows(flush_every, 6, 1)  # arrow origin [m], arrow vector [m]
        self._trail = _RaggedRows(max_pose_rows // TRAIL_EVERY_POSES + 2, 3, trail_capacity)  # CoM [m]
        # Every touchdown row holds all kept soles: centre [m], side index and yaw [rad], as float32
        # (x, y, z, side, yaw).
        self._touchdowns = _RaggedRows(8, 5, MAX_TOUCHDOWNS)
        self._ragged = {
            "world/footsteps/planned": (self._planned, _planned_footstep_columns),
            "world/swing": (self._swing, _strip_columns),
            "world/push": (self._push, _push_arrow_columns),
            "world/com/trail": (self._trail, _strip_columns),
            "world/footsteps/actual": (self._touchdowns, _touchdown_columns),
        }
        self._event_time_s: list[float] = []
        self._event_texts: list[str] = []
        self._event_levels: list[str] = []

        self._touchdown_soles = np.zeros((MAX_TOUCHDOWNS, 5), dtype=np.float32)  # the kept ones, oldest first
        self._n_touchdowns = 0

        self._log_static(link_shapes)

    # -- public API ------------------------------------------------------------------------------

    def log_terrain(self, vertices: np.ndarray, triangles: np.ndarray) -> None:
        """The ground as a static mesh: vertices (V, 3) [m] in world, triangles (T, 3) vertex indices."""
        self._check_open("log_terrain")
        vertices = np.array(vertices, dtype=np.float32)  # copies: Rerun reads them after this returns
        triangles = np.array(triangles, dtype=np.uint32)
        self._rec.log(
            "world/terrain",
            rr.Mesh3D(
                vertex_positions=vertices,
                triangle_indices=triangles,
                vertex_normals=_vertex_normals(vertices, triangles),
                albedo_factor=(150, 160, 150, 255),
            ),
            static=True,
        )

    def log(self, sample: TickSample) -> None:
        """Buffer one control tick (no Rerun call except every ``flush_every`` ticks)."""
        self._check_open("log")
        i = self._n_buffered
        self._time_s[i] = sample.time
        column = self._scalars[:, i]
        column[0:2] = sample.com_velocity_in_world[:2]
        column[2:4] = sample.v_ref
        column[4 : 4 + self._n_leg_joints] = sample.leg_torques
        n = 4 + self._n_leg_joints
        column[n] = sample.mpc_ms
        column[n + 1] = sample.wbc_ms
        column[n + 2] = sample.yaw_rate_command
        column[n + 3] = sample.yaw_rate_measured
        if self._margins:
            column[n + 4] = sample.cp_margin
            column[n + 5] = sample.cop_margin
        self._n_buffered += 1

        on_pose_tick = self._tick % self._pose_every == 0
        if on_pose_tick:
            p = self._n_poses
            self._pose_time_s[p] = sample.time
            self._link_positions_in_world[p] = sample.link_positions_in_world
            self._link_quaternions_xyzw_in_world[p] = sample.link_quaternions_xyzw_in_world
            self._com_positions_in_world[p] = sample.com_position_in_world
            self._n_poses += 1
            j = self._trail_next
            self._trail_time_s[j] = sample.time
            self._trail_positions_in_world[j] = sample.com_position_in_world
            self._trail_next = (j + 1) % len(self._trail_time_s)
            if self._n_pose_ticks % TRAIL_EVERY_POSES == 0:
                self._append_trail(sample.time)
            self._n_pose_ticks += 1
            self._last_pose_time_s = sample.time
        planned = sample.planned_footsteps_in_world
        if planned is not None and self._planned.keeps(True, on_pose_tick):  # rows of (x, y, z, yaw)
            yaws = sample.planned_footstep_yaws
            planned = np.column_stack([planned, np.zeros(len(planned)) if yaws is None else yaws])
        self._planned.update(sample.time, planned, on_pose_tick)
        self._swing.update(sample.time, sample.swing_arc_in_world, on_pose_tick)
        push = None
        if sample.push is not None:
            point_in_world, force_in_world = sample.push
            push = np.concatenate([point_in_world, PUSH_ARROW_M_PER_N * np.asarray(force_in_world)])[None]
        self._push.update(sample.time, push, on_pose_tick)

        self._tick += 1
        if self._n_buffered == self._flush_every:
            self._flush()

    def touchdown(self, time: float, position_in_world: np.ndarray, side: str, yaw: float = 0.0) -> None:
        """A foot landed: ``position_in_world`` is its sole centre [m], side "left"/"right", ``yaw``
        its heading [rad]."""
        self._check_open("touchdown")
        if side not in SIDE_COLORS:
            raise ValueError(f"touchdown side must be one of {sorted(SIDE_COLORS)}, got {side!r}")
        if self._n_touchdowns == MAX_TOUCHDOWNS:  # keep the newest
            self._touchdown_soles[:-1] = self._touchdown_soles[1:]
            self._n_touchdowns -= 1
        k = self._n_touchdowns
        self._touchdown_soles[k, :3] = np.asarray(position_in_world) + SOLE_BOX_CENTER_FROM_POINT_M
        self._touchdown_soles[k, 3] = _SIDE_INDEX[side]
        self._touchdown_soles[k, 4] = yaw
        self._n_touchdowns += 1
        self._touchdowns.append(time, self._touchdown_soles[: k + 1])  # copied into the row store
        x, y, _ = np.asarray(position_in_world, dtype=float)
        self.event(time, f"touchdown {side} at x={x:.3f} m, y={y:.3f} m", level="DEBUG")

    def event(self, time: float, text: str, level: str = "INFO") -> None:
        """A line in the ``events`` log at sim time ``time`` [s] (push, touchdown, fall, ...)."""
        self._check_open("event")
        if level not in EVENT_LEVELS:
            raise ValueError(f"event level must be one of {list(EVENT_LEVELS)}, got {level!r}")
        self._event_time_s.append(time)
        self._event_texts.append(text)
        self._event_levels.append(level)

    def close(self) -> None:
        """Send what is buffered and close the file; safe to call twice, and after a fall mid-chunk."""
        if self._closed:
            return
        self._closed = True
        try:
            if self._last_pose_time_s is not None and self._last_pose_time_s != self._last_trail_time_s:
                self._append_trail(self._last_pose_time_s)  # the trail up to the last pose (a fall, say)
            self._flush()
        finally:
            self._rec.flush()
            self._rec.disconnect()  # writes the footer (the chunk manifest) and closes the file

    def __enter__(self) -> RerunRecorder:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    # -- internals -------------------------------------------------------------------------------

    def _append_trail(self, time_s: float) -> None:
        """A trail row at ``time_s``: the last COM_TRAIL_S of decimated CoM positions, oldest first."""
        order = np.roll(np.arange(len(self._trail_time_s)), -self._trail_next)
        strip = self._trail_positions_in_world[order[self._trail_time_s[order] >= time_s - COM_TRAIL_S]]
        self._trail.append(time_s, strip)
        self._last_trail_time_s = time_s

    def _check_open(self, method: str) -> None:
        if self._closed:
            raise RuntimeError(f"RerunRecorder.{method}() after close(): the recording file is complete")

    def _log_static(self, link_shapes: Sequence[LinkShape]) -> None:
        log = self._rec.log
        log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for link in self._link_names:
            shapes = [shape for shape in link_shapes if shape.link == link]
            log(f"world/robot/{link}", rr.CoordinateFrame(_frame_id(link)), *_link_geometry(shapes), static=True)
        log("world/com", rr.Points3D.from_fields(radii=0.03, colors=(250, 220, 40, 255)), static=True)
        log("world/com/trail", rr.LineStrips3D.from_fields(radii=0.006, colors=(250, 220, 40, 255)), static=True)
        sole_half_sizes_m = 0.5 * FOOT_SIZE_M
        planned = rr.Boxes3D.from_fields(half_sizes=sole_half_sizes_m, colors=PLAN_COLOR, fill_mode="solid")
        log("world/footsteps/planned", planned, static=True)
        actual = rr.Boxes3D.from_fields(half_sizes=sole_half_sizes_m, fill_mode="solid")  # colors: per side
        log("world/footsteps/actual", actual, static=True)
        log("world/swing", rr.LineStrips3D.from_fields(radii=0.005, colors=(240, 240, 240, 255)), static=True)
        log("world/push", rr.Arrows3D.from_fields(radii=0.012, colors=(255, 40, 200, 255)), static=True)
        for path in self._scalar_paths:
            log(path, rr.SeriesLines(names=_series_name(path), colors=_series_color(path)), static=True)

    def _flush(self) -> None:
        # Rerun reads NumPy data zero-copy on its own thread after the send returns, so every array handed
        # over is a fresh copy (`.copy()`, fancy indexing, arithmetic), never a view of a reused buffer.
        if self._n_buffered:
            self._send_scalars(self._n_buffered)
        if self._n_poses:
            self._send_poses(self._n_poses)
        for path, (rows, to_columns) in self._ragged.items():
            if rows.n_rows:
                times = [rr.TimeColumn(TIMELINE, duration=_nanos(rows.time_s[: rows.n_rows]))]
                points = rows.points[: rows.n_points].copy()
                lengths = rows.lengths[: rows.n_rows].copy()
                self._rec.send_columns(path, indexes=times, columns=to_columns(points, lengths))
                rows.clear()
        if self._event_texts:
            self._rec.send_columns(
                "events",
                indexes=[rr.TimeColumn(TIMELINE, duration=_nanos(np.array(self._event_time_s)))],
                columns=rr.TextLog.columns(text=self._event_texts, level=self._event_levels),
            )
            self._event_time_s, self._event_texts, self._event_levels = [], [], []
        self._n_buffered = 0
        self._n_poses = 0

    def _send_scalars(self, n: int) -> None:
        """All series in one record batch: Rerun splits it into one chunk per entity, in one call."""
        offsets = self._unit_list_offsets[: n + 1]
        arrays = [pa.array(_nanos(self._time_s[:n]))]
        arrays += [pa.ListArray.from_arrays(offsets, pa.array(series)) for series in self._scalars[:, :n].copy()]
        batch = pa.RecordBatch.from_arrays(arrays, schema=self._scalar_schema)
        self._rec.send_chunks(Chunk.from_record_batch(batch))

    def _send_poses(self, m: int) -> None:
        """Every link frame's pose in one chunk on `world/robot` (a frame's relation may live on one entity only)."""
        n_links = len(self._link_names)
        rows = m * n_links
        self._rec.send_columns(
            "world/robot",
            indexes=[rr.TimeColumn(TIMELINE, duration=_nanos(np.repeat(self._pose_time_s[:m], n_links)))],
            columns=rr.Transform3D.columns(
                translation=self._link_positions_in_world[:m].reshape(rows, 3).copy(),
                quaternion=self._link_quaternions_xyzw_in_world[:m].reshape(rows, 4).copy(),
                child_frame=self._child_frames[:rows],
                parent_frame=self._parent_frames[:rows],
            ),
        )
        self._rec.send_columns(
            "world/com",
            indexes=[rr.TimeColumn(TIMELINE, duration=_nanos(self._pose_time_s[:m]))],
            columns=rr.Points3D.columns(positions=self._com_positions_in_world[:m].copy()),
        )


def _yaw_quaternions(yaw: np.ndarray) -> np.ndarray:
    """(K, 4) xyzw quaternions of rotations about z by ``yaw`` [rad]."""
    half = 0.5 * np.asarray(yaw, dtype=np.float64)
    zeros = np.zeros_like(half)
    return np.column_stack([zeros, zeros, np.sin(half), np.cos(half)]).astype(np.float32)


def _planned_footstep_columns(soles_in_world: np.ndarray, lengths: np.ndarray) -> rr.ComponentColumnList:
    """Each row: the plan's sole boxes, turned to their planned yaws (column 3)."""
    centers = soles_in_world[:, :3] + SOLE_BOX_CENTER_FROM_POINT_M.astype(np.float32)
    return rr.Boxes3D.columns(centers=centers, quaternions=_yaw_quaternions(soles_in_world[:, 3])).partition(lengths)


def _strip_columns(points_in_world: np.ndarray, lengths: np.ndarray) -> rr.ComponentColumnList:
    """One strip per row (swing arc, CoM trail); a row without points has no strip (clears it).

    The strips go to Rerun as one Arrow array of its LineStrip3D type (offsets into the points,
    which are the rows' points in order): Rerun takes that as is, where a list of per-strip
    arrays is converted and validated strip by strip in Python (~80 % of a flush's time)."""
    offsets = np.concatenate([[0], np.cumsum(lengths[lengths > 0])]).astype(np.int32)
    values = pa.FixedSizeListArray.from_arrays(pa.array(points_in_world.reshape(-1)), type=_STRIP_TYPE.value_type)
    strips = pa.ListArray.from_arrays(pa.array(offsets), values, type=_STRIP_TYPE)
    return rr.LineStrips3D.columns(strips=strips).partition((lengths > 0).astype(np.int64))


def _touchdown_columns(soles: np.ndarray, lengths: np.ndarray) -> rr.ComponentColumnList:
    """Each row: every kept sole box, coloured by side."""
    colors = _SIDE_COLOR_TABLE[soles[:, 3].astype(np.intp)]
    quaternions = _yaw_quaternions(soles[:, 4])
    return rr.Boxes3D.columns(centers=soles[:, :3], colors=colors, quaternions=quaternions).partition(lengths)


def _push_arrow_columns(origin_and_vector: np.ndarray, lengths: np.ndarray) -> rr.ComponentColumnList:
    origins, vectors = origin_and_vector[:, :3], origin_and_vector[:, 3:]
    return rr.Arrows3D.columns(origins=origins, vectors=vectors).partition(lengths)


def _nanos(time_s: np.ndarray | float) -> np.ndarray | np.timedelta64:
    """Seconds as rounded timedelta64[ns]; `rr.TimeColumn` truncates float seconds (1.025 s -> ...999 ns)."""
    return np.round(np.multiply(time_s, 1e9)).astype(np.int64).astype("timedelta64[ns]")


def _scalar_batch_schema(paths: Sequence[str]) -> pa.Schema:
    """Arrow schema of one flush of scalars: the sim_time index and one `Scalars:scalars` column per entity."""
    descriptor = rr.Scalars.descriptor_scalars()
    fields = [pa.field(TIMELINE, pa.duration("ns"), metadata={"rerun:kind": "index", "rerun:index_name": TIMELINE})]
    for path in paths:
        metadata = {
            "rerun:kind": "data",
            "rerun:entity_path": f"/{path}",
            "rerun:archetype": descriptor.archetype,
            "rerun:component": descriptor.component,
            "rerun:component_type": descriptor.component_type,
        }
        fields.append(pa.field(f"/{path}:{descriptor.component}", pa.list_(pa.float64()), metadata=metadata))
    return pa.schema(fields)


def _frame_id(link: str) -> str:
    """The Rerun transform frame of a link: the link's URDF name."""
    return link


def _link_geometry(shapes: Sequence[LinkShape]) -> list[rr.AsComponents]:
    """Boxes3D / Cylinders3D / Ellipsoids3D (as present) of one link, in the link frame."""
    archetypes: list[rr.AsComponents] = []
    for kind in ("box", "cylinder", "sphere"):
        of_kind = [shape for shape in shapes if shape.kind == kind]
        if not of_kind:
            continue
        common = {
            "centers": [shape.position_in_link for shape in of_kind],
            "quaternions": [rr.Quaternion(xyzw=shape.quaternion_xyzw_in_link) for shape in of_kind],
            "colors": [_rgba8(shape.rgba) for shape in of_kind],
            "fill_mode": "solid",
        }
        if kind == "box":
            archetypes.append(rr.Boxes3D(half_sizes=[np.multiply(0.5, s.size) for s in of_kind], **common))
        elif kind == "cylinder":
            archetypes.append(
                rr.Cylinders3D(radii=[s.size[0] for s in of_kind], lengths=[s.size[1] for s in of_kind], **common)
            )
        else:
            archetypes.append(rr.Ellipsoids3D(half_sizes=[[s.size[0]] * 3 for s in of_kind], **common))
    return archetypes


def _rgba8(rgba: tuple[float, float, float, float]) -> tuple[int, int, int, int]:
    r, g, b, a = (int(round(255 * min(max(c, 0.0), 1.0))) for c in rgba)
    return (r, g, b, a)


def _series_name(path: str) -> str:
    quantity, component = path.split("/")[1:]
    return {
        "com_velocity": f"CoM v_{component} [m/s]",
        "v_ref": f"v_ref {component} [m/s]",
        "torque": f"{component} [N m]",
        "timing": f"{component} [ms]",
        "margins": f"{component.replace('_', ' ')} margin [m]",
        "heading_rate": f"heading rate, {component} [rad/s]",
    }[quantity]


def _series_color(path: str) -> tuple[int, int, int, int] | None:
    """CoM velocity and v_ref share a hue per axis (v_ref lighter); others get Rerun's palette."""
    return {
        "plots/com_velocity/x": (220, 60, 50, 255),
        "plots/v_ref/x": (250, 160, 150, 255),
        "plots/com_velocity/y": (40, 110, 220, 255),
        "plots/v_ref/y": (150, 190, 250, 255),
        "plots/heading_rate/measured": (60, 170, 90, 255),
        "plots/heading_rate/command": (160, 220, 170, 255),
    }.get(path)


def _vertex_normals(vertices: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Area-weighted vertex normals, so that the terrain is shaded."""
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    face_normals = np.cross(b - a, c - a)
    normals = np.zeros_like(vertices)
    for k in range(3):
        np.add.at(normals, triangles[:, k], face_normals)
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.where(length > 0, normals / np.maximum(length, 1e-12), np.array([0.0, 0.0, 1.0], np.float32))


def _default_blueprint(tracked_link: str) -> rrb.Blueprint:
    """The 3D world beside a column of plots: CoM velocity vs v_ref, leg torques, heading rate
    (commanded and measured), timing, the metrics' margins (empty without metrics), events."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(
                name="world",
                origin="/world",
                contents="/world/**",
                # Follow the robot from behind-left: it walks tens of metres along +x.
                eye_controls=rrb.EyeControls3D(
                    position=(-2.5, 3.0, 1.8),
                    look_target=(0.0, 0.0, 0.7),
                    tracking_entity=f"/world/robot/{tracked_link}",
                ),
            ),
            rrb.Vertical(
                rrb.TimeSeriesView(
                    name="CoM velocity vs v_ref [m/s]",
                    origin="/plots",
                    contents=["$origin/com_velocity/**", "$origin/v_ref/**"],
                ),
                rrb.TimeSeriesView(name="leg torques [N m]", origin="/plots/torque"),
                rrb.TimeSeriesView(name="heading rate: command vs measured [rad/s]", origin="/plots/heading_rate"),
                rrb.TimeSeriesView(name="MPC / WBC time [ms]", origin="/plots/timing"),
                rrb.TimeSeriesView(name="capture point / CoP margin [m] (+ inside)", origin="/plots/margins"),
                rrb.TextLogView(name="events", origin="/events"),
                row_shares=[3, 3, 2, 2, 2, 2],
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=False,
    )
