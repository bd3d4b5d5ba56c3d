"""Rerun recording of a walking run: buffered per tick, sent in columns, streamed to one .rrd file.

Per-entity ``rr.log`` costs 30-60 us, so nothing here calls it per tick: ``log()`` copies the sample
into preallocated NumPy buffers and every ``flush_every`` ticks each entity gets one ``send_columns``.
Scalars are kept at the tick rate, link poses (and the CoM, plan, swing arc, push) every ``pose_every``
ticks. Entity names are the contract of docs ``interface.md`` ("Rerun recording").
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from types import TracebackType
from typing import Protocol

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from walkctl.record.sample import LinkShape, TickSample

TIMELINE = "sim_time"
WORLD_FRAME = "tf#/"  # the implicit frame of the entity root; `world` is attached to it by identity

FOOT_SIZE_M = np.array([0.26, 0.125, 0.01])  # sole box, full sizes [m]
# The given footstep point is the ankle's ground projection; the sole centre is ahead of it (world +x:
# walkctl walks without turning) and the box lies on the ground.
SOLE_CENTER_FROM_ANKLE_M = np.array([0.048, 0.0, 0.5 * FOOT_SIZE_M[2]])
PUSH_ARROW_M_PER_N = 0.005
COM_TRAIL_S = 2.0
MAX_TOUCHDOWNS = 512  # the newest ones are kept: a long run must not grow each touchdown log without bound
_TRAIL_CAPACITY_TICK_RATE_HZ = 1000.0  # the trail ring is sized for this tick rate (shorter trail above it)

SIDE_COLORS = {"left": (60, 120, 230, 255), "right": (230, 80, 60, 255)}
PLAN_COLOR = (80, 200, 120, 140)
EVENT_LEVELS = ("TRACE", "DEBUG", "INFO", "WARN", "ERROR", "CRITICAL")


class Recorder(Protocol):
    """What the run loop needs from a recorder; `RerunRecorder` and `NullRecorder` provide it."""

    def log_terrain(self, vertices: np.ndarray, triangles: np.ndarray) -> None: ...
    def log(self, sample: TickSample) -> None: ...
    def touchdown(self, time: float, position_in_world: np.ndarray, side: str) -> None: ...
    def event(self, time: float, text: str, level: str = "INFO") -> None: ...
    def close(self) -> None: ...


class NullRecorder:
    """A recorder that records nothing (``--no-recording``)."""

    def log_terrain(self, vertices: np.ndarray, triangles: np.ndarray) -> None:
        """Do nothing."""

    def log(self, sample: TickSample) -> None:
        """Do nothing."""

    def touchdown(self, time: float, position_in_world: np.ndarray, side: str) -> None:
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

    A row is kept on pose ticks while the item is present, and on every tick where it appears or
    disappears (an empty row then clears it in the viewer). The point store only grows to the largest
    plan/arc seen, never with run length.
    """

    def __init__(self, max_rows: int, width: int, points_per_row: int) -> None:
        self.time_s = np.zeros(max_rows)
        self.lengths = np.zeros(max_rows, dtype=np.int64)
        self.points = np.zeros((max_rows * points_per_row, width), dtype=np.float32)
        self.n_rows = 0
        self.n_points = 0
        self.was_present = False

    def update(self, time_s: float, points: np.ndarray | None, on_pose_tick: bool) -> None:
        present = points is not None
        if (present and on_pose_tick) or present != self.was_present:
            self._append(time_s, points)
        self.was_present = present

    def _append(self, time_s: float, points: np.ndarray | None) -> None:
        k = 0 if points is None else len(points)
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
    """

    def __init__(
        self,
        path: Path,
        *,
        link_names: list[str],
        link_shapes: list[LinkShape],
        leg_joint_names: list[str],
        experiment_name: str,
        flush_every: int = 100,
        pose_every: int = 10,
        recording_id: str | None = None,
    ) -> None:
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
        self._rec.save(path, default_blueprint=_default_blueprint())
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
        ]
        self._n_leg_joints = len(leg_joint_names)
        self._time_s = np.zeros(flush_every)
        self._scalars = np.zeros((flush_every, len(self._scalar_paths)))
        self._n_buffered = 0

        # Link poses and the CoM, every pose_every ticks.
        n_links = len(link_names)
        max_pose_rows = -(-flush_every // pose_every)
        self._pose_time_s = np.zeros(max_pose_rows)
        self._link_positions_in_world = np.zeros((max_pose_rows, n_links, 3), dtype=np.float32)
        self._link_quaternions_xyzw_in_world = np.zeros((max_pose_rows, n_links, 4), dtype=np.float32)
        self._com_positions_in_world = np.zeros((max_pose_rows, 3), dtype=np.float32)
        self._n_poses = 0
        self._child_frames = [_frame_id(link) for link in link_names] * max_pose_rows
        self._parent_frames = [WORLD_FRAME] * (n_links * max_pose_rows)

        trail_capacity = int(np.ceil(COM_TRAIL_S * _TRAIL_CAPACITY_TICK_RATE_HZ / pose_every)) + 1
        self._trail_time_s = np.full(trail_capacity, -np.inf)
        self._trail_positions_in_world = np.zeros((trail_capacity, 3), dtype=np.float32)
        self._trail_next = 0

        self._planned = _RaggedRows(flush_every, 3, 8)
        self._swing = _RaggedRows(flush_every, 3, 32)
        self._push = _RaggedRows(flush_every, 6, 1)  # origin [m], arrow vector [m]

        self._touchdown_centers = np.zeros((MAX_TOUCHDOWNS, 3), dtype=np.float32)
        self._touchdown_colors = np.zeros((MAX_TOUCHDOWNS, 4), dtype=np.uint8)
        self._n_touchdowns = 0

        self._log_static(link_shapes)

    # -- public API ------------------------------------------------------------------------------

    def log_terrain(self, vertices: np.ndarray, triangles: np.ndarray) -> None:
        """The ground as a static mesh: vertices (V, 3) [m] in world, triangles (T, 3) vertex indices."""
        vertices = np.asarray(vertices, dtype=np.float32)
        triangles = np.asarray(triangles, dtype=np.uint32)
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
        if self._closed:
            raise RuntimeError("RerunRecorder.log() after close()")
        i = self._n_buffered
        self._time_s[i] = sample.time
        row = self._scalars[i]
        row[0:2] = sample.com_velocity_in_world[:2]
        row[2:4] = sample.v_ref
        row[4 : 4 + self._n_leg_joints] = sample.leg_torques
        row[-2] = sample.mpc_ms
        row[-1] = sample.wbc_ms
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
        self._planned.update(sample.time, sample.planned_footsteps_in_world, on_pose_tick)
        self._swing.update(sample.time, sample.swing_arc_in_world, on_pose_tick)
        push = None
        if sample.push is not None:
            point_in_world, force_in_world = sample.push
            push = np.concatenate([point_in_world, PUSH_ARROW_M_PER_N * np.asarray(force_in_world)])[None]
        self._push.update(sample.time, push, on_pose_tick)

        self._tick += 1
        if self._n_buffered == self._flush_every:
            self._flush()

    def touchdown(self, time: float, position_in_world: np.ndarray, side: str) -> None:
        """A foot landed: ``position_in_world`` is the ankle's ground projection [m], side "left"/"right"."""
        if side not in SIDE_COLORS:
            raise ValueError(f"touchdown side must be one of {sorted(SIDE_COLORS)}, got {side!r}")
        if self._n_touchdowns == MAX_TOUCHDOWNS:  # keep the newest
            self._touchdown_centers[:-1] = self._touchdown_centers[1:]
            self._touchdown_colors[:-1] = self._touchdown_colors[1:]
            self._n_touchdowns -= 1
        k = self._n_touchdowns
        self._touchdown_centers[k] = np.asarray(position_in_world) + SOLE_CENTER_FROM_ANKLE_M
        self._touchdown_colors[k] = SIDE_COLORS[side]
        self._n_touchdowns += 1
        self._rec.set_time(TIMELINE, duration=time)
        self._rec.log(
            "world/footsteps/actual",
            rr.Boxes3D(
                centers=self._touchdown_centers[: k + 1],
                colors=self._touchdown_colors[: k + 1],
            ),
        )
        x, y, _ = np.asarray(position_in_world, dtype=float)
        self.event(time, f"touchdown {side} at x={x:.3f} m, y={y:.3f} m", level="DEBUG")

    def event(self, time: float, text: str, level: str = "INFO") -> None:
        """A line in the ``events`` log at sim time ``time`` [s] (push, touchdown, fall, ...)."""
        if level not in EVENT_LEVELS:
            raise ValueError(f"event level must be one of {list(EVENT_LEVELS)}, got {level!r}")
        self._rec.set_time(TIMELINE, duration=time)
        self._rec.log("events", rr.TextLog(text, level=level))

    def close(self) -> None:
        """Send what is buffered and close the file; safe to call twice, and after a fall mid-chunk."""
        if self._closed:
            return
        self._closed = True
        try:
            self._flush()
        finally:
            self._rec.flush()
            self._rec.disconnect()  # writes the file footer

    def __enter__(self) -> RerunRecorder:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        self.close()

    # -- internals -------------------------------------------------------------------------------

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
        log("world/footsteps/actual", rr.Boxes3D.from_fields(half_sizes=sole_half_sizes_m, fill_mode="solid"), static=True)
        log("world/swing", rr.LineStrips3D.from_fields(radii=0.005, colors=(240, 240, 240, 255)), static=True)
        log("world/push", rr.Arrows3D.from_fields(radii=0.012, colors=(255, 40, 200, 255)), static=True)
        for path in self._scalar_paths:
            log(path, rr.SeriesLines(names=_series_name(path), colors=_series_color(path)), static=True)

    def _flush(self) -> None:
        send = self._rec.send_columns
        n = self._n_buffered
        if n:
            times = [rr.TimeColumn(TIMELINE, duration=self._time_s[:n])]
            for j, path in enumerate(self._scalar_paths):
                send(path, indexes=times, columns=rr.Scalars.columns(scalars=self._scalars[:n, j]))
        m = self._n_poses
        if m:
            rows = m * len(self._link_names)
            send(
                "world/robot",  # one relation per link frame, on this entity only (a Rerun requirement)
                indexes=[rr.TimeColumn(TIMELINE, duration=np.repeat(self._pose_time_s[:m], len(self._link_names)))],
                columns=rr.Transform3D.columns(
                    translation=self._link_positions_in_world[:m].reshape(rows, 3),
                    quaternion=self._link_quaternions_xyzw_in_world[:m].reshape(rows, 4),
                    child_frame=self._child_frames[:rows],
                    parent_frame=self._parent_frames[:rows],
                ),
            )
            pose_times = [rr.TimeColumn(TIMELINE, duration=self._pose_time_s[:m])]
            send("world/com", indexes=pose_times, columns=rr.Points3D.columns(positions=self._com_positions_in_world[:m]))
            self._log_trail(self._pose_time_s[m - 1])
        self._send_ragged(self._planned, "world/footsteps/planned")
        self._send_ragged(self._swing, "world/swing")
        self._send_ragged(self._push, "world/push")
        self._n_buffered = 0
        self._n_poses = 0

    def _log_trail(self, time_s: float) -> None:
        order = np.roll(np.arange(len(self._trail_time_s)), -self._trail_next)  # oldest first
        recent = order[self._trail_time_s[order] >= time_s - COM_TRAIL_S]
        self._rec.set_time(TIMELINE, duration=time_s)
        self._rec.log("world/com/trail", rr.LineStrips3D.from_fields(strips=[self._trail_positions_in_world[recent]]))

    def _send_ragged(self, rows: _RaggedRows, path: str) -> None:
        n = rows.n_rows
        if n == 0:
            return
        times = [rr.TimeColumn(TIMELINE, duration=rows.time_s[:n])]
        lengths = rows.lengths[:n]
        points = rows.points[: rows.n_points]
        if path == "world/footsteps/planned":
            columns = rr.Boxes3D.columns(centers=points + SOLE_CENTER_FROM_ANKLE_M.astype(np.float32))
            columns = columns.partition(lengths)
        elif path == "world/push":
            columns = rr.Arrows3D.columns(origins=points[:, :3], vectors=points[:, 3:]).partition(lengths)
        else:
            ends = np.cumsum(lengths)
            strips = [points[end - k : end] for k, end in zip(lengths, ends, strict=True) if k]
            columns = rr.LineStrips3D.columns(strips=strips).partition((lengths > 0).astype(np.int64))
        self._rec.send_columns(path, indexes=times, columns=columns)
        rows.clear()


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
    }[quantity]


def _series_color(path: str) -> tuple[int, int, int, int] | None:
    """CoM velocity and v_ref share a hue per axis (v_ref lighter); others get Rerun's palette."""
    return {
        "plots/com_velocity/x": (220, 60, 50, 255),
        "plots/v_ref/x": (250, 160, 150, 255),
        "plots/com_velocity/y": (40, 110, 220, 255),
        "plots/v_ref/y": (150, 190, 250, 255),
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


def _default_blueprint() -> rrb.Blueprint:
    """The 3D world beside a column of plots: CoM velocity vs v_ref, leg torques, timing, events."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(name="world", origin="/world", contents="/world/**"),
            rrb.Vertical(
                rrb.TimeSeriesView(
                    name="CoM velocity vs v_ref [m/s]",
                    origin="/plots",
                    contents=["$origin/com_velocity/**", "$origin/v_ref/**"],
                ),
                rrb.TimeSeriesView(name="leg torques [N m]", origin="/plots/torque"),
                rrb.TimeSeriesView(name="MPC / WBC time [ms]", origin="/plots/timing"),
                rrb.TextLogView(name="events", origin="/events"),
                row_shares=[3, 3, 2, 2],
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=False,
    )
