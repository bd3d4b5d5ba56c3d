"""Run indicators from the simulator's truth, Eurobench-style (eb_hum_bench): capture point
and CoP margins, angular momentum, orientation, steps, impacts, support phases, torques, cost of
transport, foot slip. Definitions, units and sources: docs/metrics.md.

:class:`MetricsCollector` is fed by the closed loop once per tick with the *true* state (not
the controller's estimate), the torques the simulator applied and the simulator's foot contacts
(``World.foot_contacts``). It keeps sums, extrema and per-step lists (fixed memory per tick);
time series (decimated to ``SERIES_RATE_HZ``) only when asked (``series=True``: ``--metrics
DIR``). :meth:`MetricsCollector.summary` gives the scalars of the run summary's ``metrics``
object; :func:`write_indicators` writes one YAML file per indicator. The controller never
imports this module; it sees what the loop hands it, nothing else.
"""

from __future__ import annotations

import math
from array import array
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from walkctl.constants import GRAVITY
from walkctl.robot.model import LEG_JOINT_NAMES, SIDE_PREFIX, SIDES, RobotModel, state_from_observation
from walkctl.robot.rotations import yaw_from_quat_xyzw
from walkctl.robot.state import Observation

#: A foot is in contact while the vertical ground force on it exceeds this fraction of m g.
CONTACT_THRESHOLD_BW = 0.05
#: [s] after a touchdown, the window in which the impact's peak vertical force is looked for.
IMPACT_WINDOW_S = 0.1
#: [Hz] the state's indicators' rate (CoM, capture point, CoP, margins, angular momentum,
#: orientation, slip; also at every touchdown); the force bookkeeping runs every tick.
STATE_RATE_HZ = 200.0
#: [Hz] the time series' rate (``series=True``).
SERIES_RATE_HZ = 100.0
#: [m] below this net CoM displacement the cost of transport is undefined (None).
MIN_COT_DISTANCE_M = 0.05
#: [s] contacts made this soon after the first tick are the initial stance (the robot starts
#: a fraction of a millimetre above the ground), not touchdowns.
SETTLE_S = 0.05
#: [s] a stance foot must stay off the ground this long for a lift-off (shorter: a bounce).
MIN_SWING_S = 0.03
#: The feet, by the simulator's link names, in SIDES order.
FOOT_OF_SIDE = {side: f"{SIDE_PREFIX[side]}_foot" for side in SIDES}


# --- geometry ---------------------------------------------------------------------------------


def convex_hull(points_xy: Sequence[Sequence[float]]) -> list[tuple[float, float]]:
    """The convex hull of 2D points, counter-clockwise, without collinear vertices (Andrew's
    monotone chain). Fewer than 3 distinct points come back as they are (a point, a segment)."""
    pts = sorted({(float(p[0]), float(p[1])) for p in points_xy})
    if len(pts) < 3:
        return pts
    chains = []
    for ordered in (pts, pts[::-1]):  # the lower chain, then the upper one
        chain: list[tuple[float, float]] = []
        for p in ordered:
            while len(chain) >= 2:
                (ox, oy), (ax, ay) = chain[-2], chain[-1]
                if (ax - ox) * (p[1] - oy) - (ay - oy) * (p[0] - ox) > 0:  # a left turn: keep
                    break
                chain.pop()
            chain.append(p)
        chains.append(chain[:-1])
    return chains[0] + chains[1]


class SupportPolygon:
    """A convex counter-clockwise polygon (:func:`convex_hull`) with its edges precomputed,
    for the signed distance of many points (:meth:`margin`)."""

    __slots__ = ("vertices", "_edges")

    def __init__(self, vertices: Sequence[tuple[float, float]]) -> None:
        self.vertices = [(float(x), float(y)) for x, y in vertices]
        n = len(self.vertices)
        edges = []
        for i in range(n if n >= 3 else min(n, 1) if n == 2 else 0):
            ax, ay = self.vertices[i]
            bx, by = self.vertices[(i + 1) % n]
            ex, ey = bx - ax, by - ay
            length2 = ex * ex + ey * ey
            if length2 > 0.0:
                edges.append((ax, ay, ex, ey, 1.0 / length2, 1.0 / math.sqrt(length2)))
        self._edges = edges

    def margin(self, x: float, y: float) -> float:
        """Distance [m] from (x, y) to the boundary: positive inside, negative outside. A
        point or a segment (one foot on an edge) has no inside: minus the distance to it. An
        empty polygon: NaN."""
        n = len(self.vertices)
        if n == 0:
            return math.nan
        if n == 1:
            return -math.hypot(x - self.vertices[0][0], y - self.vertices[0][1])
        edges = self._edges
        if n >= 3:
            # inside a convex polygon the nearest boundary point is the foot of the perpendicular
            # on the nearest edge's line: the smallest signed distance to the lines
            inside = min((ex * (y - ay) - ey * (x - ax)) * inv for ax, ay, ex, ey, _, inv in edges)
            if inside >= 0.0:
                return inside
        best = math.inf
        for ax, ay, ex, ey, inv2, _ in edges:
            px, py = x - ax, y - ay
            s = (px * ex + py * ey) * inv2
            s = 0.0 if s < 0.0 else 1.0 if s > 1.0 else s
            d = math.hypot(px - s * ex, py - s * ey)
            if d < best:
                best = d
        return -best


def signed_distance_to_polygon(x: float, y: float, polygon: Sequence[tuple[float, float]]) -> float:
    """Distance [m] from (x, y) to the boundary of a convex counter-clockwise polygon
    (:func:`convex_hull`): positive inside, negative outside (:meth:`SupportPolygon.margin`)."""
    return SupportPolygon(polygon).margin(x, y)


# --- statistics on short lists ------------------------------------------------------------------


def _mean(values: Sequence[float]) -> float | None:
    return float(np.mean(values)) if len(values) else None


def _std(values: Sequence[float]) -> float | None:
    return float(np.std(values)) if len(values) else None


def _max(values: Sequence[float]) -> float | None:
    return float(np.max(values)) if len(values) else None


def _wrap(angle: float) -> float:
    """``angle`` [rad] wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


def _round(value: float | None, digits: int = 5) -> float | None:
    if value is None or not math.isfinite(value):
        return None
    return round(float(value), digits) + 0.0  # + 0.0: no "-0.0"


def cost_of_transport(mechanical_work_j: float, mass_kg: float, distance_m: float) -> float | None:
    """Mechanical cost of transport: work / (m g distance), dimensionless; None when the
    robot moved less than ``MIN_COT_DISTANCE_M`` (standing: undefined)."""
    if distance_m < MIN_COT_DISTANCE_M:
        return None
    return mechanical_work_j / (mass_kg * GRAVITY * distance_m)


def step_geometry(
    touchdowns: Sequence[tuple[float, str, Sequence[float], float]],
    initial_footholds: Mapping[str, Sequence[float]],
) -> tuple[list[float], list[float], list[float]]:
    """Step lengths, widths [m] and durations [s] from touchdowns ``(time, side, sole position,
    heading yaw)``: each step is the vector from the other foot's last foothold to the landed
    sole, in the heading frame at touchdown (length along the heading, width the lateral
    distance, unsigned). Its duration is the time since the previous touchdown (the first
    step has none). ``initial_footholds``: side -> sole position at the start."""
    footholds = {side: np.asarray(p, float) for side, p in initial_footholds.items()}
    lengths, widths, durations = [], [], []
    last_time = None
    for time, side, position, yaw in touchdowns:
        other = "right" if side == "left" else "left"
        position = np.asarray(position, float)
        if other in footholds:
            dx, dy = (position - footholds[other])[:2]
            c, s = math.cos(yaw), math.sin(yaw)
            lengths.append(c * dx + s * dy)
            widths.append(abs(-s * dx + c * dy))
        if last_time is not None:
            durations.append(time - last_time)
        last_time = time
        footholds[side] = position
    return lengths, widths, durations


def force_ratios(force_in_world: Sequence[float]) -> tuple[float, float]:
    """|Fx| / Fz and |Fy| / Fz of a ground force (world frame; Fz > 0)."""
    fx, fy, fz = force_in_world
    return abs(fx) / fz, abs(fy) / fz


def _roll_pitch_yaw(quat_xyzw: Sequence[float]) -> tuple[float, float, float, float]:
    """Roll, pitch, yaw (Z-Y-X Euler) and tilt (angle between the base's z axis and the
    vertical) [rad] of a unit quaternion."""
    x, y, z, w = quat_xyzw
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = yaw_from_quat_xyzw(quat_xyzw)
    tilt = math.acos(max(-1.0, min(1.0, 1 - 2 * (x * x + y * y))))
    return roll, pitch, yaw, tilt


#: Rows of the per-tick statistics block (min / max / mean / rms over the ticks where defined).
_STATS = (
    "cp_margin",
    "cop_margin",
    "momentum",
    "roll",
    "pitch",
    "yaw",
    "tilt",
    "ratio_x_left",
    "ratio_y_left",
    "ratio_x_right",
    "ratio_y_right",
)
_ROW = {name: i for i, name in enumerate(_STATS)}
#: ticks per block: per-tick values are written into preallocated blocks, reduced with NumPy
#: when a block is full (fixed memory; one column write per tick instead of a dozen updates)
_BLOCK = 1000


# --- the collector ------------------------------------------------------------------------------


class MetricsCollector:
    """The run's indicators, accumulated tick by tick (fixed memory per tick; per-step lists).

    ``model``: the controller's RobotModel (the collector uses its own Pinocchio data).
    ``joint_names``: the order of the observation's joints and of the applied torques.
    ``series``: keep the decimated time series too (for :func:`write_indicators`).
    Commanded heading: ``heading_command`` [rad], which the loop sets from the controller on a
    turning walk; 0 otherwise (walkctl's experiments start facing +x).
    """

    def __init__(
        self,
        model: RobotModel,
        dt: float,
        joint_names: Sequence[str],
        series: bool = False,
        state_rate_hz: float = STATE_RATE_HZ,
    ) -> None:
        self.model = model
        self._pin_model = model.model
        self._data = model.model.createData()
        self.dt = dt
        self.mass = model.total_mass
        self.threshold_n = CONTACT_THRESHOLD_BW * self.mass * GRAVITY
        self.joint_names = list(joint_names)
        self._leg_index = np.array([self.joint_names.index(n) for n in LEG_JOINT_NAMES])
        self._sole_ids = tuple((side, FOOT_OF_SIDE[side], model.sole_frame_id[side]) for side in SIDES)
        self.series = series
        self._state_every = max(1, int(round(1.0 / (state_rate_hz * dt))))
        # the series' samples are state samples: a multiple of state_every
        self._series_every = self._state_every * max(1, int(round(1.0 / (SERIES_RATE_HZ * dt * self._state_every))))
        self._raw_contact = dict.fromkeys(SIDES, False)
        self._rows: dict[str, list] = {
            "com_trajectory": [],
            "cop_trajectory": [],
            "capture_point": [],
            "cp_margin": [],
            "cop_margin": [],
            "angular_momentum": [],
            "base_orientation": [],
            "vertical_ground_force": [],
        }
        self.ticks = 0
        #: the last tick's margins [m] (NaN without support): the recorder plots them
        self.cp_margin = math.nan
        self.cop_margin = math.nan
        self._block = np.full((len(_STATS), _BLOCK), np.nan)
        self._tau_block = np.zeros((_BLOCK, len(self.joint_names)))
        self._qd_block = np.zeros((_BLOCK, len(self.joint_names)))
        self._in_block = 0
        self._stats_n = np.zeros(len(_STATS))
        self._stats_sum = np.zeros(len(_STATS))
        self._stats_sum2 = np.zeros(len(_STATS))
        self._stats_min = np.full(len(_STATS), np.inf)
        self._stats_max = np.full(len(_STATS), -np.inf)
        self._torque2 = np.zeros(len(self.joint_names))
        self._work = 0.0
        self._contact_events: list[tuple[float, int]] = []  # (time, +1 touchdown / -1 lift-off)
        self._off_since: dict[str, float] = {}  # side -> when a stance foot lost contact
        self._touchdowns: list[dict[str, Any]] = []  # time, side, position, yaw, foot speed, impact
        self._impact_open: dict[str, dict[str, Any]] = {}
        self._stance: dict[str, tuple[float, float, float, float]] = {}  # side -> (start, x0, y0, slip max)
        self._stances: list[tuple[float, float, str, float]] = []  # (start, end, side, slip max)
        self._step_cp_min = math.inf
        self._cp_per_step: list[float] = []
        self._initial_footholds: dict[str, np.ndarray] = {}
        self._start_com: np.ndarray | None = None
        self._last_com_xy: tuple[float, float] | None = None
        self._path = 0.0
        self._end_com = np.zeros(3)
        self._z0: float | None = None
        self._momentum_scale = 1.0
        self._ground_z = 0.0
        self._support_key: tuple = ()
        self._polygon: SupportPolygon | None = None
        self._time = self._first_time = 0.0
        #: [rad] the commanded heading the yaw error is measured against (the loop sets it)
        self.heading_command = 0.0
        # the measured heading, unwrapped, and the CoM's path in the heading frame, per state
        # tick: (time, yaw, forward, lateral) for the last half's means, packed as doubles (32 B
        # a state tick: 3.8 MB for 600 s, where a list of tuples takes ~5x that)
        self._yaw_unwrapped: float | None = None
        self._heading_com: tuple[float, float] | None = None
        self._heading_path = [0.0, 0.0]
        self._heading_track = array("d")

    # -- per tick ----------------------------------------------------------------------------

    def update(self, obs: Observation, applied_torques: np.ndarray, contacts: Mapping[str, Any]) -> None:
        """One tick: ``obs`` the true state after the step, ``applied_torques`` [N m] what the
        simulator applied during it, ``contacts`` its ``World.foot_contacts()``.

        The force bookkeeping (contact states, touchdowns, impacts, force ratios, torques)
        runs every tick; the state's indicators (CoM, capture point, CoP, margins, angular
        momentum, orientation, slip) every ``state_every`` ticks and at every touchdown."""
        t = obs.time
        self._time = t
        k = self.ticks
        i = self._in_block
        block = self._block
        # feet: the vertical force against the threshold, force ratios, impact peaks
        threshold = self.threshold_n
        touchdown = False
        in_contact = self._raw_contact
        for n, (side, foot, _) in enumerate(self._sole_ids):
            fx, fy, fz = contacts[foot].force_in_world.tolist()
            on = fz > threshold
            in_contact[side] = on
            if on:
                block[7 + 2 * n, i] = abs(fx) / fz
                block[8 + 2 * n, i] = abs(fy) / fz
                if side not in self._stance:
                    touchdown = True
            window = self._impact_open.get(side)
            if window is not None:
                if t - window["time"] <= IMPACT_WINDOW_S:
                    if fz > window["peak_n"]:
                        window["peak_n"] = fz
                else:
                    del self._impact_open[side]
        # torques and mechanical work (every joint: the legs and the servoed upper body)
        self._tau_block[i] = applied_torques
        self._qd_block[i] = obs.joint_velocities
        state_tick = touchdown or k % self._state_every == 0
        if state_tick:
            self._state(obs, contacts, i)
        # stances (debounced: a contact lost for less than MIN_SWING_S is a bounce, the stance
        # goes on): lift-offs here; touchdowns and slip in _state
        for side, _, _ in self._sole_ids:
            stance = self._stance.get(side)
            if stance is None:
                continue
            if in_contact[side]:
                self._off_since.pop(side, None)
                continue
            off = self._off_since.setdefault(side, t)
            if t - off >= MIN_SWING_S:  # lift-off, at the tick the contact was lost
                del self._stance[side], self._off_since[side]
                self._stances.append((stance[0], off, side, stance[3]))
                self._contact_events.append((off, -1))
        self._in_block = i + 1
        if i + 1 == _BLOCK:
            self._fold()
        self.ticks = k + 1

    def _state(self, obs: Observation, contacts: Mapping[str, Any], i: int) -> None:
        """The state's indicators at this tick (block column ``i``)."""
        m, d = self._pin_model, self._data
        t = obs.time
        q, v = state_from_observation(obs)
        pin.computeCentroidalMomentum(m, d, q, v)  # forward kinematics (q, v), com, vcom, h_G
        cx, cy, cz = d.com[0].tolist()
        vx, vy, _ = d.vcom[0].tolist()
        lx, ly, lz = d.hg.angular.tolist()
        in_contact = self._raw_contact

        # support: the contact points of the feet in contact; CoP: of the whole ground reaction
        support: list[tuple[float, float]] = []
        support_z = 0.0
        sum_fn = sum_px = sum_py = 0.0
        for side, foot, _ in self._sole_ids:
            contact = contacts[foot]
            if len(contact.normal_forces):
                on = in_contact[side]
                points, forces = contact.points_in_world.tolist(), contact.normal_forces.tolist()
                for (px, py, pz), fn in zip(points, forces, strict=True):
                    sum_fn += fn
                    sum_px += fn * px
                    sum_py += fn * py
                    if on:  # every point of a foot in contact, loaded or not: where the CoP could be
                        support.append((px, py))
                        support_z += pz
        # the polygon, rebuilt only when its points move by 0.1 mm or more (a foot flat on the
        # ground keeps its corners)
        key = tuple((round(px, 4), round(py, 4)) for px, py in support)
        if key != self._support_key:
            self._support_key = key
            self._polygon = SupportPolygon(convex_hull(support)) if support else None
        polygon = self._polygon
        if support:
            ground_z = self._ground_z = support_z / len(support)
        else:
            ground_z = self._ground_z
        height = max(cz - ground_z, 1e-3)
        if self._z0 is None:
            self._first_time = t
            self._z0 = height
            self._momentum_scale = self.mass * height * math.sqrt(GRAVITY * height)
            self._start_com = np.array((cx, cy, cz))
        omega = math.sqrt(GRAVITY / height)
        cpx, cpy = cx + vx / omega, cy + vy / omega
        cp_margin = polygon.margin(cpx, cpy) if polygon is not None else math.nan
        if sum_fn > 0.0:
            copx, copy = sum_px / sum_fn, sum_py / sum_fn
            cop_margin = polygon.margin(copx, copy) if polygon is not None else math.nan
        else:
            copx = copy = cop_margin = math.nan
        self.cp_margin, self.cop_margin = cp_margin, cop_margin
        if cp_margin < self._step_cp_min:
            self._step_cp_min = cp_margin

        # angular momentum about the CoM, normalised by m z0^2 omega0 = m z0 sqrt(g z0)
        momentum = math.sqrt(lx * lx + ly * ly + lz * lz) / self._momentum_scale
        roll, pitch, yaw, tilt = _roll_pitch_yaw(obs.quaternion_base_in_world_xyzw.tolist())
        yaw_error = _wrap(yaw - self.heading_command)
        self._block[:7, i] = (cp_margin, cop_margin, momentum, abs(roll), abs(pitch), abs(yaw_error), tilt)
        # heading: unwrapped yaw, and the CoM's displacement in the heading frame (mid-interval yaw)
        if self._yaw_unwrapped is None:
            self._yaw_unwrapped = yaw
        else:
            previous = self._yaw_unwrapped
            self._yaw_unwrapped = previous + _wrap(yaw - previous)
            mid = (previous + self._yaw_unwrapped) / 2
            dx, dy = cx - self._heading_com[0], cy - self._heading_com[1]
            cm, sm = math.cos(mid), math.sin(mid)
            self._heading_path[0] += cm * dx + sm * dy
            self._heading_path[1] += -sm * dx + cm * dy
        self._heading_com = (cx, cy)
        self._heading_track.extend((t, self._yaw_unwrapped, *self._heading_path))

        # touchdowns (a foot in contact without a stance), slip (the stance sole's horizontal
        # displacement since its touchdown)
        for side, foot, fid in self._sole_ids:
            if not in_contact[side]:
                continue
            pin.updateFramePlacement(m, d, fid)
            sx, sy, sz = d.oMf[fid].translation.tolist()
            stance = self._stance.get(side)
            if stance is not None:
                start, x0, y0, slip = stance
                d_xy = math.hypot(sx - x0, sy - y0)
                if d_xy > slip:
                    self._stance[side] = (start, x0, y0, d_xy)
                continue
            if t - self._first_time <= SETTLE_S:  # standing at the start: a foothold, not a touchdown
                self._initial_footholds[side] = np.array((sx, sy, sz))
            else:
                speed = float(np.linalg.norm(pin.getFrameVelocity(m, d, fid, pin.LOCAL_WORLD_ALIGNED).linear))
                record = {"time": t, "side": side, "position": (sx, sy, sz), "yaw": yaw, "speed_m_s": speed}
                record["peak_n"] = float(contacts[foot].force_in_world[2])
                self._touchdowns.append(record)
                self._impact_open[side] = record
                self._cp_per_step.append(self._step_cp_min)
                self._step_cp_min = math.inf
            self._stance[side] = (t, sx, sy, 0.0)
            self._contact_events.append((t, 1))

        # distance, time series
        if self.ticks % self._series_every == 0:
            if self._last_com_xy is not None:
                self._path += math.hypot(cx - self._last_com_xy[0], cy - self._last_com_xy[1])
            self._last_com_xy = (cx, cy)
            if self.series:
                rows = self._rows
                rows["com_trajectory"].append((t, cx, cy, cz))
                rows["cop_trajectory"].append((t, copx, copy))
                rows["capture_point"].append((t, cpx, cpy))
                rows["cp_margin"].append((t, cp_margin))
                rows["cop_margin"].append((t, cop_margin))
                rows["angular_momentum"].append((t, lx, ly, lz, momentum))
                rows["base_orientation"].append((t, roll, pitch, yaw))
                rows["vertical_ground_force"].append(
                    (t, *(float(contacts[foot].force_in_world[2]) for _, foot, _ in self._sole_ids))
                )
        self._end_com = (cx, cy, cz)

    def _fold(self) -> None:
        """Reduce the ticks in the block into the running statistics; empty the block."""
        n = self._in_block
        if not n:
            return
        block = self._block[:, :n]
        defined = ~np.isnan(block)
        count = defined.sum(axis=1)
        self._stats_n += count
        values = np.where(defined, block, 0.0)
        self._stats_sum += values.sum(axis=1)
        self._stats_sum2 += (values * values).sum(axis=1)
        has = count > 0
        self._stats_min[has] = np.minimum(self._stats_min[has], np.nanmin(block[has], axis=1))
        self._stats_max[has] = np.maximum(self._stats_max[has], np.nanmax(block[has], axis=1))
        tau = self._tau_block[:n]
        self._torque2 += (tau * tau).sum(axis=0)
        self._work += float(np.abs(tau * self._qd_block[:n]).sum()) * self.dt
        self._block[:, :n] = np.nan
        self._in_block = 0

    def _stat(self, name: str, kind: str) -> float | None:
        """min / max / mean / rms of a per-tick statistic over the ticks where it is defined."""
        self._fold()
        k = _ROW[name]
        n = self._stats_n[k]
        if n == 0:
            return None
        if kind == "min":
            return float(self._stats_min[k])
        if kind == "max":
            return float(self._stats_max[k])
        if kind == "mean":
            return float(self._stats_sum[k] / n)
        return float(math.sqrt(self._stats_sum2[k] / n))

    # -- results -----------------------------------------------------------------------------

    def _distance(self) -> float:
        if self._start_com is None:
            return 0.0
        return math.hypot(self._end_com[0] - self._start_com[0], self._end_com[1] - self._start_com[1])

    def support_phases(self) -> list[tuple[float, float, int]]:
        """Flight / single / double support segments ``(start, duration, feet in contact)``
        from the (debounced) stances, from the first contact to the last tick."""
        if not self._contact_events:
            return []
        events = sorted(self._contact_events)
        segments = []
        count, start = 0, events[0][0]
        for time, change in events:
            if time > start and (not segments or segments[-1][2] != count):
                segments.append((start, time - start, count))
            elif time > start:  # the same count again (events at one time): extend
                s0, _, c = segments.pop()
                segments.append((s0, time - s0, c))
            start = time if time > start else start
            count += change
        if self._time > start:
            segments.append((start, self._time - start, count))
        return [(round(a, 6), round(b, 6), c) for a, b, c in segments]

    def step_lists(self) -> dict[str, list[float]]:
        """Per step: length, width, duration, the minimum capture-point margin."""
        touchdowns = [(r["time"], r["side"], r["position"], r["yaw"]) for r in self._touchdowns]
        lengths, widths, durations = step_geometry(touchdowns, self._initial_footholds)
        cp_steps = [c for c in self._cp_per_step if math.isfinite(c)]
        return {"length": lengths, "width": widths, "duration": durations, "cp_margin_min": cp_steps}

    def _heading_means(self) -> dict[str, float | None]:
        """Over the run's last half: the mean heading rate [rad/s] and the CoM's mean velocity in
        the heading frame [m/s] (forward, lateral): a turning walk's speeds."""
        track = np.array(self._heading_track, dtype=float).reshape(-1, 4)  # a copy: the run goes on
        keys = ("mean_yaw_rate_rad_s", "mean_forward_velocity_m_s", "mean_lateral_velocity_m_s")
        if len(track) < 2:
            return dict.fromkeys(keys)
        end = track[-1].tolist()
        half = track[int(np.searchsorted(track[:, 0], end[0] / 2, side="left"))].tolist()
        span = end[0] - half[0]
        if span <= 0.0:
            return dict.fromkeys(keys)
        return {key: _round((end[j] - half[j]) / span, 4) for j, key in enumerate(keys, start=1)}

    def summary(self) -> dict[str, Any]:
        """The scalar indicators (names carry their units; None where undefined)."""
        self._fold()
        stat = self._stat
        bw = self.mass * GRAVITY
        n = max(self.ticks, 1)
        distance = self._distance()
        steps = self.step_lists()
        speeds = [r["speed_m_s"] for r in self._touchdowns]
        impacts = [r["peak_n"] / bw for r in self._touchdowns]
        stances = list(self._stances) + [(s[0], self._time, side, s[3]) for side, s in self._stance.items()]
        slips = [s[3] for s in stances]
        segments = self.support_phases()
        phase_time = [sum(seg[1] for seg in segments if seg[2] == k) for k in range(3)]
        completed = segments[1:-1]  # the first began with the run, the last ends with it
        single = [seg[1] for seg in completed if seg[2] == 1]
        double = [seg[1] for seg in completed if seg[2] == 2]
        torque_rms = np.sqrt(self._torque2 / n)
        r = _round
        out: dict[str, Any] = {
            "contact_threshold_n": r(self.threshold_n, 3),
            "distance_m": r(distance),
            "path_length_m": r(self._path),
            "step_count": len(self._touchdowns),
            "distance_per_step_m": r(distance / len(self._touchdowns)) if self._touchdowns else None,
            "step_length_mean_m": r(_mean(steps["length"])),
            "step_length_std_m": r(_std(steps["length"])),
            "step_width_mean_m": r(_mean(steps["width"])),
            "step_width_std_m": r(_std(steps["width"])),
            "step_duration_mean_s": r(_mean(steps["duration"])),
            "step_duration_std_s": r(_std(steps["duration"])),
            "cp_margin_min_m": r(stat("cp_margin", "min")),
            "cp_margin_mean_m": r(stat("cp_margin", "mean")),
            "cp_margin_step_min_mean_m": r(_mean(steps["cp_margin_min"])),
            "cop_margin_min_m": r(stat("cop_margin", "min")),
            "cop_margin_mean_m": r(stat("cop_margin", "mean")),
            "angular_momentum_max": r(stat("momentum", "max")),
            "angular_momentum_rms": r(stat("momentum", "rms")),
            "tilt_max_deg": r(_deg(stat("tilt", "max")), 3),
            "tilt_rms_deg": r(_deg(stat("tilt", "rms")), 3),
            "roll_max_deg": r(_deg(stat("roll", "max")), 3),
            "pitch_max_deg": r(_deg(stat("pitch", "max")), 3),
            "yaw_error_max_deg": r(_deg(stat("yaw", "max")), 3),
            "yaw_error_rms_deg": r(_deg(stat("yaw", "rms")), 3),
            **self._heading_means(),
            "touchdown_foot_speed_mean_m_s": r(_mean(speeds)),
            "touchdown_foot_speed_max_m_s": r(_max(speeds)),
            "impact_peak_mean_bw": r(_mean(impacts), 4),
            "impact_peak_max_bw": r(_max(impacts), 4),
            "force_ratio": {
                FOOT_OF_SIDE[side]: {
                    f"{axis}_{kind}": r(stat(f"ratio_{axis}_{side}", kind), 4)
                    for axis in ("x", "y")
                    for kind in ("max", "mean")
                }
                for side in SIDES
            },
            "flight_s": r(phase_time[0], 4),
            "single_support_s": r(phase_time[1], 4),
            "double_support_s": r(phase_time[2], 4),
            "single_support_mean_s": r(_mean(single), 4),
            "double_support_mean_s": r(_mean(double), 4),
            "foot_slip_max_m": r(_max(slips), 6),
            "foot_slip_mean_m": r(_mean(slips), 6),
            "torque_rms_nm": {
                name: r(float(torque_rms[i]), 3) for name, i in zip(LEG_JOINT_NAMES, self._leg_index, strict=True)
            },
            "mechanical_work_j": r(self._work, 3),
            "cost_of_transport": r(cost_of_transport(self._work, self.mass, distance), 4),
        }
        return out

    def indicators(self) -> dict[str, dict[str, Any]]:
        """Every indicator as a Eurobench-style document: ``{"type": "scalar" | "vector" |
        "matrix", "value": ..., "label"/"labels": ...}``, by file name (without .yaml)."""
        summary = self.summary()
        docs: dict[str, dict[str, Any]] = {}
        for key, value in summary.items():
            if isinstance(value, dict):
                continue
            docs[key] = {"type": "scalar", "value": value}
        docs["torque_rms_nm"] = {
            "type": "vector",
            "labels": list(summary["torque_rms_nm"]),
            "value": list(summary["torque_rms_nm"].values()),
        }
        columns = ["x_max", "x_mean", "y_max", "y_mean"]
        docs["force_ratio"] = {
            "type": "matrix",
            "labels": columns,
            "row_labels": list(summary["force_ratio"]),
            "value": [[ratios[c] for c in columns] for ratios in summary["force_ratio"].values()],
        }
        steps = self.step_lists()
        for name, key in (
            ("step_length", "length"),
            ("step_width", "width"),
            ("step_duration", "duration"),
            ("cp_margin_per_step", "cp_margin_min"),
        ):
            docs[name] = {"type": "vector", "value": [_round(x, 6) for x in steps[key]]}
        bw = self.mass * GRAVITY
        docs["touchdowns"] = {
            "type": "matrix",
            "labels": ["t", "side", "x", "y", "z", "foot_speed", "impact_peak_bw"],
            "value": [
                [r["time"], 0 if r["side"] == "left" else 1, *r["position"], r["speed_m_s"], r["peak_n"] / bw]
                for r in self._touchdowns
            ],
        }
        stances = list(self._stances) + [(s[0], self._time, side, s[3]) for side, s in self._stance.items()]
        docs["foot_slip"] = {
            "type": "matrix",
            "labels": ["t_start", "t_end", "side", "slip"],
            "value": [[a, b, 0 if side == "left" else 1, slip] for a, b, side, slip in stances],
        }
        docs["support_phases"] = {
            "type": "matrix",
            "labels": ["t_start", "duration", "feet_in_contact"],
            "value": [list(seg) for seg in self.support_phases()],
        }
        if self.series:
            labels = {
                "com_trajectory": ["t", "x", "y", "z"],
                "cop_trajectory": ["t", "x", "y"],
                "capture_point": ["t", "x", "y"],
                "cp_margin": ["t", "margin"],
                "cop_margin": ["t", "margin"],
                "angular_momentum": ["t", "Lx", "Ly", "Lz", "normalised"],
                "base_orientation": ["t", "roll", "pitch", "yaw"],
                "vertical_ground_force": ["t", *(FOOT_OF_SIDE[s] for s in SIDES)],
            }
            for name, rows in self._rows.items():
                docs[name] = {"type": "matrix", "labels": labels[name], "value": rows}
        return docs

    def write(self, directory: Path | str) -> list[Path]:
        """Write :meth:`indicators` to ``directory``, one YAML file each; the paths written."""
        return write_indicators(self.indicators(), directory)


def _deg(value: float | None) -> float | None:
    return None if value is None else math.degrees(value)


def _yaml_number(x: Any) -> str:
    if x is None:
        return "null"
    if isinstance(x, (bool, np.bool_)):
        return "true" if x else "false"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    x = float(x)
    if not math.isfinite(x):
        return ".nan" if x != x else (".inf" if x > 0 else "-.inf")
    text = repr(round(x, 6))
    if "e" in text and "." not in text:  # YAML 1.1 (PyYAML) reads 1e-05 as a string, 1.0e-05 as a float
        text = text.replace("e", ".0e")
    return text


def _yaml_list(values: Sequence[Any]) -> str:
    return "[" + ", ".join(_yaml_number(v) for v in values) + "]"


def write_indicators(docs: Mapping[str, Mapping[str, Any]], directory: Path | str) -> list[Path]:
    """One YAML file per indicator, Eurobench's layout (``type``, then labels, then
    ``value``; a matrix's rows one per line). Numbers are plain YAML floats (``.nan`` where
    undefined at a sample); ``null`` for an undefined scalar."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = []
    for name, doc in docs.items():
        lines = [f"type: '{doc['type']}'"]
        for key in ("label", "labels", "row_labels"):
            if key in doc:
                lines.append(f"{key}: [{', '.join(repr(str(x)) for x in doc[key])}]")
        value = doc["value"]
        if doc["type"] == "scalar":
            lines.append(f"value: {_yaml_number(value)}")
        elif doc["type"] == "vector":
            lines.append(f"value: {_yaml_list(value)}")
        elif not value:
            lines.append("value: []")
        else:
            lines.append("value:")
            lines.extend(f"  - {_yaml_list(row)}" for row in value)
        path = directory / f"{name}.yaml"
        path.write_text("\n".join(lines) + "\n")
        written.append(path)
    return written
