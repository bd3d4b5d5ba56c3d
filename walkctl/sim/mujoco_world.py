"""The simulated world in MuJoCo: the second engine, with the PyBullet world's interface.

The only module that imports MuJoCo. It mirrors :class:`walkctl.sim.world.World` method by
method (same joint order, same frames, same clipping and servo, same push windows), so that
the loop, the controller and the recorder cannot tell the engines apart except by their
physics. Conventions mapped here:

- MuJoCo's quaternions are (w, x, y, z); walkctl's are (x, y, z, w).
- The free joint's ``qvel[0:3]`` is the linear velocity of the pelvis *link frame* origin in
  the world frame, ``qvel[3:6]`` its angular velocity in the *body* (pelvis) frame. The
  observation (as PyBullet's) carries both in the world frame.
- A MuJoCo body frame is the URDF link frame; ``xipos`` is the link's centre of mass (where
  ``xfrc_applied`` acts, as PyBullet's pushes do at the link's CoM).
- Friction of two geoms combines by maximum (PyBullet: by product). The floor and every robot
  geom get ``spec.friction``, so either rule gives ``spec.friction``.
- PyBullet loads the robot without ``URDF_USE_SELF_COLLISION``: links do not collide with each
  other. Here robot geoms have ``contype=1, conaffinity=0`` and the ground ``1, 1``: robot-ground
  pairs collide, robot-robot pairs never do.

Honest physics: the robot moves only by gravity, contact, the commanded (clipped) torques and
the scheduled pushes, which are written to ``xfrc_applied`` for their window only. No mocap
bodies, welds or equality constraints; ``qpos``/``qvel`` are written in ``reset`` only.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np

from walkctl import WalkctlError
from walkctl.constants import GRAVITY
from walkctl.robot.state import Observation
from walkctl.sim.base import (
    FOOT_LINKS,
    NO_CONTACT_FORCES,
    NO_CONTACT_POINTS,
    FootContact,
    TerrainSpec,
    WorldSpec,
    sole_corners_in_foot,
)
from walkctl.sim.perturbations import Push, active_pushes, apply_model_errors, replacement_pushes
from walkctl.sim.servo import JointDrive
from walkctl.sim.terrain import HeightGrid, rough_heights, slope_heights

#: friction coefficient above which a run is not honest (the reference's foot mu is 1.5)
MAX_FRICTION = 1.5
#: Contact model of every robot and ground geom (measured: docs/engines.md). MuJoCo's default
#: contact is soft for a 148 kg robot on 0.26 m feet: with solref (0.02, 1) the soles sink
#: ~1.5 mm, a PD-held stance (which stands in PyBullet) rocks onto its heels and tips over
#: after ~2.5 s, and the whole-body controller (which assumes rigid contact) excites a growing
#: contact-force oscillation and falls in 0.5 s. ``solref``: a 5 ms time constant (5 timesteps
#: at 1 kHz; MuJoCo asks for >= 2), critically damped. ``solimp``: impedance 0.99-0.999 (the
#: constraint removes 99 % of the violation per time constant instead of 90-95 %).
CONTACT_SOLREF = (0.005, 1.0)
CONTACT_SOLIMP = (0.99, 0.999, 0.001, 0.5, 2.0)
#: [m] depth of the height field's base below its lowest point (MuJoCo's ``size[3]``)
_HFIELD_BASE = 0.5
#: Rough / slope ground where the robot walks: convex pieces, one per planar patch of the
#: surface (docs/engines.md, "Rough terrain"). Each piece is its patch on top and, 10 mm
#: below, the patch grown by 50 mm on every side: bevelled walls at 0.2 (11 deg) below the
#: patch's plane, instead of the height field prisms' vertical walls. [m]
PIECE_THICKNESS, PIECE_BEVEL = 0.010, 0.050
#: [m] rough ground is made of pieces for x in ROUGH_PIECES_X, |y| <= ROUGH_PIECES_HALF_WIDTH
#: (the 60 s terrain runs at 0.2 m/s end near x = 12 m, feet within |y| < 0.25 m) and is the
#: height field elsewhere: MuJoCo places every geom every step, and the whole rough surface
#: would be 360 000 pieces. Slope ground is a few pieces over the whole grid.
ROUGH_PIECES_X, ROUGH_PIECES_HALF_WIDTH = (-2.0, 16.0), 0.6
#: [m] where pieces cover it, the height field is sunk this far below the ground's lowest point
_HFIELD_SUNK = 0.05
#: ground geoms' group (for rays that should see the ground only)
GROUND_GROUP = 3
_BODY = mujoco.mjtObj.mjOBJ_BODY


def _xyzw(quat_wxyz: np.ndarray) -> np.ndarray:
    return np.array((quat_wxyz[1], quat_wxyz[2], quat_wxyz[3], quat_wxyz[0]))


def _urdf_effort_limits(urdf_text: str) -> dict[str, float]:
    root = ET.fromstring(urdf_text)
    return {
        j.get("name"): float(j.find("limit").get("effort"))
        for j in root.findall("joint")
        if j.get("type") == "revolute" and j.find("limit") is not None
    }


def _set_contact(geom: mujoco.MjsGeom, mu: float) -> None:
    """Sliding friction ``mu`` only (condim 3: no torsional or rolling friction, as PyBullet's
    default), and the contact model above."""
    geom.condim = 3
    geom.friction = [mu, 0.0, 0.0]
    geom.solref = CONTACT_SOLREF
    geom.solimp = CONTACT_SOLIMP


def build_model(spec: WorldSpec, urdf_text: str) -> tuple[mujoco.MjModel, HeightGrid | None]:
    """Compile the MuJoCo model: the URDF robot on a free joint, the ground, one motor per
    revolute joint (``ctrlrange`` = URDF effort limit), ``spec.timestep``, gravity as walkctl's."""
    if not 0.0 < spec.friction <= MAX_FRICTION:
        raise WalkctlError(f"world.friction: {spec.friction} is outside (0, {MAX_FRICTION}]")
    ms = mujoco.MjSpec.from_string(urdf_text)
    # Otherwise MuJoCo fuses the pelvis (attached to the world without a joint in a URDF) into
    # the world body: a fixed robot that loses the pelvis' 17.9 kg.
    ms.compiler.fusestatic = False
    ms.option.timestep = spec.timestep
    ms.option.gravity = [0.0, 0.0, -GRAVITY]
    # The Coulomb cone itself; the default pyramid (its linearisation) gives contact-force
    # spikes of 5 x weight under the whole-body controller, the elliptic cone 1.4 x.
    ms.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    ms.body("pelvis").add_freejoint(name="base")
    mu = float(spec.friction)
    for geom in ms.geoms:
        geom.contype, geom.conaffinity = 1, 0  # no self-collision (as PyBullet's load flags)
        _set_contact(geom, mu)
    grid = _add_ground(ms, spec, mu)
    for name, effort in _urdf_effort_limits(urdf_text).items():
        act = ms.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        act.set_to_motor()
        act.ctrllimited = True
        act.ctrlrange = [-effort, effort]
    return ms.compile(), grid


def _add_ground(ms: mujoco.MjSpec, spec: WorldSpec, mu: float) -> HeightGrid | None:
    """A plane for flat ground. Otherwise the PyBullet surface (``terrain.py``'s heights on
    its 0.05 m grid, each cell split into two triangles along the same diagonal) as convex
    pieces (:func:`_add_pieces`) where the robot walks, and as a height field elsewhere.

    Why not the height field alone (measured, docs/engines.md): MuJoCo collides a box with
    each height-field triangle as a prism with vertical side walls. A sole whose edge overlaps
    a prism by less than its penetration depth (~1-2 mm) gets a contact on that wall, with a
    horizontal normal and forces up to ~160 x the weight; the whole-body QP then fails and
    terrain.yaml falls. A piece's walls slope down at 0.2 under its own plane (and under its
    neighbours'), so every contact normal is within 11 deg of the surface normal."""
    t = spec.terrain
    if t.kind == "flat":
        geom = ms.worldbody.add_geom(
            name="ground", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 1], contype=1, conaffinity=1
        )
        geom.group = GROUND_GROUP
        _set_contact(geom, mu)
        return None
    cell = 0.05  # as the PyBullet world
    if t.kind == "rough":
        grid = rough_heights(spec.extent_x, spec.extent_y, cell, t.amplitude, t.wavelength, t.seed)
    elif t.kind == "slope":
        grid = slope_heights(spec.extent_x, spec.extent_y, cell, t.start, t.increment, t.every, t.max)
    else:
        raise WalkctlError(f"world.terrain.kind: expected flat, rough or slope, got {t.kind!r}")
    nx, ny = grid.heights.shape
    if t.kind == "slope":
        i0, i1, j0, j1 = 0, nx - 1, 0, ny - 1
    else:
        xs = grid.x0 + cell * np.arange(nx)
        ys = grid.y0 + cell * np.arange(ny)
        inside_x = np.nonzero((xs >= ROUGH_PIECES_X[0] - 1e-9) & (xs <= ROUGH_PIECES_X[1] + 1e-9))[0]
        inside_y = np.nonzero(np.abs(ys) <= ROUGH_PIECES_HALF_WIDTH + 1e-9)[0]
        i0, i1, j0, j1 = int(inside_x[0]), int(inside_x[-1]), int(inside_y[0]), int(inside_y[-1])
    _add_pieces(ms, grid, (i0, i1, j0, j1), mu)
    if (i0, i1, j0, j1) == (0, nx - 1, 0, ny - 1):
        return grid
    # the height field elsewhere, sunk under the pieces (vertices strictly inside their area,
    # so that the cells along the area's edge slope down beneath the pieces' bevels)
    heights = grid.heights.copy()
    heights[i0 + 1 : i1, j0 + 1 : j1] = heights.min() - _HFIELD_SUNK
    low, high = float(heights.min()), float(heights.max())
    span = max(high - low, 1e-6)
    hf = ms.add_hfield(name="terrain")
    # MuJoCo's height field: row r is y, column c is x (row-major), elevations normalised to
    # [0, 1] and scaled by size[2] above the geom's z; size[0:2] are half extents.
    hf.nrow, hf.ncol = ny, nx
    hf.size = [cell * (nx - 1) / 2, cell * (ny - 1) / 2, span, _HFIELD_BASE]
    hf.userdata = ((heights.T - low) / span).ravel().tolist()
    center = [grid.x0 + cell * (nx - 1) / 2, grid.y0 + cell * (ny - 1) / 2, low]
    geom = ms.worldbody.add_geom(
        name="ground", type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="terrain", pos=center, contype=1, conaffinity=1
    )
    geom.group = GROUND_GROUP
    _set_contact(geom, mu)
    return grid


def _planar_patches(heights: np.ndarray, area: tuple[int, int, int, int]) -> list[np.ndarray]:
    """The surface over grid cells [i0, i1) x [j0, j1) as convex planar patches: maximal
    rectangles of cells whose two triangles lie in one plane (a slope's strips, the rough
    ground's level start), else each cell's two triangles (the diagonal from vertex (i, j) to
    (i+1, j+1), PyBullet's and MuJoCo's). Each patch: its corners as grid indices (k, 2),
    counter-clockwise seen from above."""
    i0, i1, j0, j1 = area
    h = heights
    dx = h[i0 + 1 : i1 + 1, j0:j1] - h[i0:i1, j0:j1]  # along x, at the cell's lower edge
    dy = h[i0:i1, j0 + 1 : j1 + 1] - h[i0:i1, j0:j1]
    twist = h[i0 + 1 : i1 + 1, j0 + 1 : j1 + 1] - h[i0:i1, j0 + 1 : j1 + 1] - dx  # 0: the cell is one plane
    tol = 1e-9  # [m] per cell: a merged rectangle's corners are on its plane to ~1e-7 m
    planar = np.abs(twist) <= tol
    patches: list[np.ndarray] = []
    runs: dict[tuple[int, int], tuple[int, float, float]] = {}  # (ja, jb) -> (first i, dx, dy) open
    for a in range(i1 - i0):
        row: list[tuple[int, int]] = []
        b = 0
        while b < j1 - j0:
            if not planar[a, b]:
                i, j = i0 + a, j0 + b
                patches.append(np.array([(i, j), (i + 1, j), (i + 1, j + 1)]))
                patches.append(np.array([(i, j), (i + 1, j + 1), (i, j + 1)]))
                b += 1
                continue
            e = b + 1
            while e < j1 - j0 and planar[a, e] and abs(dx[a, e] - dx[a, b]) <= tol and abs(dy[a, e] - dy[a, b]) <= tol:
                e += 1
            row.append((b, e))
            b = e
        still_open = {}
        for b, e in row:
            run = runs.pop((b, e), None)
            if run is not None and abs(run[1] - dx[a, b]) <= tol and abs(run[2] - dy[a, b]) <= tol:
                still_open[(b, e)] = run
            else:
                if run is not None:
                    runs[(b, e)] = run  # closed below
                still_open[(b, e)] = (a, float(dx[a, b]), float(dy[a, b]))
        for (b, e), (first, _, _) in runs.items():  # rectangles that end before row a
            patches.append(_rectangle(i0 + first, i0 + a, j0 + b, j0 + e))
        runs = still_open
    for (b, e), (first, _, _) in runs.items():
        patches.append(_rectangle(i0 + first, i1, j0 + b, j0 + e))
    return patches


def _rectangle(ia: int, ib: int, ja: int, jb: int) -> np.ndarray:
    return np.array([(ia, ja), (ib, ja), (ib, jb), (ia, jb)])


def _add_pieces(ms: mujoco.MjSpec, grid: HeightGrid, area: tuple[int, int, int, int], mu: float) -> None:
    """One static convex mesh geom per planar patch (:func:`_planar_patches`): the patch on
    top; below it, parallel to it and ``PIECE_THICKNESS`` lower, the patch with every edge
    moved ``PIECE_BEVEL`` outward. The union's top surface is the triangulated surface itself
    (a piece's walls stay under its neighbours: they drop 0.2 m per m under the piece's
    plane, the surface's slope changes by < 0.06 per cell up to 0.4 m roughness); a foot
    overlapping a piece's edge meets a wall tilted 11 deg from the piece's plane."""
    h, cell = grid.heights, grid.cell
    for n, corners in enumerate(_planar_patches(h, area)):
        top = np.column_stack(
            [grid.x0 + cell * corners[:, 0], grid.y0 + cell * corners[:, 1], h[corners[:, 0], corners[:, 1]]]
        )
        # the patch's plane z = z0 + g . (xy - xy0), from its first three corners
        e1, e2 = top[1] - top[0], top[2] - top[0]
        normal = np.cross(e1, e2)
        grad = -normal[:2] / normal[2]
        # each vertex moves so that both adjacent edges move PIECE_BEVEL outward (a convex,
        # counter-clockwise polygon: the outward normal of edge (p, q) is (q - p) rotated -90 deg)
        xy = top[:, :2]
        edges = np.roll(xy, -1, axis=0) - xy
        out = np.column_stack([edges[:, 1], -edges[:, 0]])
        out /= np.linalg.norm(out, axis=1, keepdims=True)
        before, after = np.roll(out, 1, axis=0), out  # the edges ending and starting at a vertex
        shift = PIECE_BEVEL * (before + after) / (1.0 + np.sum(before * after, axis=1, keepdims=True))
        bottom_xy = xy + shift
        bottom_z = top[:, 2] + shift @ grad - PIECE_THICKNESS
        vertices = np.vstack([top, np.column_stack([bottom_xy, bottom_z])])
        center = top.mean(axis=0)
        mesh = ms.add_mesh(name=f"ground_piece{n}")
        mesh.uservert = (vertices - center).ravel().tolist()
        geom = ms.worldbody.add_geom(
            name=f"ground_piece{n}",
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=f"ground_piece{n}",
            pos=center.tolist(),
            contype=1,
            conaffinity=1,
        )
        geom.group = GROUND_GROUP
        _set_contact(geom, mu)


class MujocoWorld:
    """MuJoCo world with the robot standing at the origin (``reset``) and a torque interface:
    the same public interface and semantics as the PyBullet :class:`~walkctl.sim.world.World`."""

    engine = "mujoco"

    def __init__(self, spec: WorldSpec, joint_names: Sequence[str]) -> None:
        self.spec = spec
        self.dt = spec.timestep
        self.time = 0.0
        self.step_count = 0
        if spec.gui:
            raise WalkctlError("--gui is PyBullet's; the MuJoCo world runs headless")
        text = Path(spec.urdf_path).read_text()
        if spec.added_mass or spec.link_length:
            text = apply_model_errors(text, spec.added_mass or {}, spec.link_length or {})
        self._urdf_text = text
        self.model, self.height_grid = build_model(spec, text)
        self.data = mujoco.MjData(self.model)
        # Link placements between steps come from mj_kinematics, which also places every geom:
        # on pieced ground (thousands of static geoms) that pass would cost as much as the step.
        # A twin of the robot on flat ground (the same bodies, joints and order) takes the
        # state and gives the same link placements at the robot's cost.
        if self.height_grid is None:
            self._kin_model, self._kin_data = self.model, self.data
        else:
            self._kin_model, _ = build_model(replace(spec, terrain=TerrainSpec()), text)
            self._kin_data = mujoco.MjData(self._kin_model)
        self._index(joint_names)
        self._pushes = tuple(spec.pushes)
        for push in self._pushes:
            if push.link not in self._body_of_link:
                raise WalkctlError(f"perturbations.pushes: no link {push.link!r}; links are {sorted(self.link_names)}")
        self._push_bodies: set[int] = set()
        mujoco.mj_forward(self.model, self.data)
        self._kinematics_step = 0 if self._kin_data is self.data else -1  # the twin: not yet

    # --- building ------------------------------------------------------------------------------

    def _index(self, joint_names: Sequence[str]) -> None:
        m = self.model
        # links: every body but the world, in MuJoCo's (depth-first, URDF) order, which is
        # PyBullet's link order (base first)
        self.link_names = [mujoco.mj_id2name(m, _BODY, b) for b in range(1, m.nbody)]
        self._body_ids = np.arange(1, m.nbody)
        self._body_of_link = {name: int(b) for name, b in zip(self.link_names, self._body_ids, strict=True)}
        self._pelvis = self._body_of_link["pelvis"]
        by_name = {}
        for j in range(m.njnt):
            if m.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE:
                by_name[mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j)] = j
        missing = sorted(set(joint_names) - set(by_name))
        if missing:
            raise WalkctlError(f"the simulated robot lacks joints {missing}")
        self.joint_names = list(joint_names)
        joints = [by_name[n] for n in self.joint_names]
        self._qpos_idx = np.array([m.jnt_qposadr[j] for j in joints])
        self._qvel_idx = np.array([m.jnt_dofadr[j] for j in joints])
        actuators = {mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a): a for a in range(m.nu)}
        self._ctrl_idx = np.array([actuators[n] for n in self.joint_names])
        limits = _urdf_effort_limits(self._urdf_text)
        self.effort_limit_by_name = {n: limits[n] for n in by_name}
        self.effort_limit = np.array([limits[n] for n in self.joint_names])
        #: the ground's geoms (the plane, or the pieces and the height field): the world body's
        self._is_ground_geom = m.geom_bodyid == 0
        self._foot_bodies = {self._body_of_link[n]: n for n in FOOT_LINKS}
        self._foot_body_of_link = tuple((n, self._body_of_link[n]) for n in FOOT_LINKS)
        self._is_ground_list = self._is_ground_geom.tolist()
        self._geom_body_list = m.geom_bodyid.tolist()
        self._contacts_step, self._contacts, self._robot_is_geom2 = -1, [], []
        self.drive = JointDrive(
            self.joint_names,
            self.effort_limit,
            dict(self.spec.servo_gains or {}),
            self.spec.torque_noise_nm,
            self.spec.seed,
        )
        self._sole_corners = {n: sole_corners_in_foot(self._urdf_text, n) for n in FOOT_LINKS}
        self._force6 = np.zeros(6)

    def reset(
        self, joint_positions: np.ndarray, base_xy: tuple[float, float] = (0.0, 0.0), clearance: float = 0.0005
    ) -> None:
        """Place the robot (before the first step only): joints at ``joint_positions``, the
        pelvis link frame upright above ``base_xy``, the lowest sole corner ``clearance``
        above the ground under it. Zero velocity. (The only ``qpos``/``qvel`` writes.)"""
        if self.step_count:
            raise WalkctlError("World.reset is only allowed before the first step (honest physics)")
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[0:7] = (base_xy[0], base_xy[1], 2.0, 1.0, 0.0, 0.0, 0.0)
        d.qpos[self._qpos_idx] = joint_positions
        mujoco.mj_kinematics(m, d)
        lift = -math.inf
        for link in FOOT_LINKS:
            b = self._body_of_link[link]
            corners = d.xpos[b] + self._sole_corners[link] @ d.xmat[b].reshape(3, 3).T
            lift = max(lift, max(self.ground_height(c[0], c[1]) - c[2] for c in corners))
        d.qpos[2] += lift + clearance
        d.qvel[:] = 0.0
        mujoco.mj_forward(m, d)
        self._kinematics_step = self.step_count if self._kin_data is d else -1
        self._contacts_step = -1
        self.drive.hold(joint_positions)

    # --- the loop ------------------------------------------------------------------------------

    def ground_height(self, x: float, y: float) -> float:
        return 0.0 if self.height_grid is None else self.height_grid.height_at(x, y)

    def _kinematics(self) -> mujoco.MjData:
        """``mj_step`` leaves ``xpos``/``xquat`` at the state *before* its integration: bring
        the link placements to the current ``qpos`` (once per step, when asked)."""
        if self._kinematics_step != self.step_count:
            if self._kin_data is not self.data:
                self._kin_data.qpos[:] = self.data.qpos
            mujoco.mj_kinematics(self._kin_model, self._kin_data)
            self._kinematics_step = self.step_count
        return self._kin_data

    def observe(self) -> Observation:
        """True state (sensor noise and delay are added by the caller), in PyBullet's frames:
        pelvis link frame pose, its origin's linear velocity and its angular velocity in world."""
        d = self.data
        qpos, qvel = d.qpos, d.qvel
        w, x, y, z = qpos[3:7].tolist()
        quat = np.array((x, y, z, w))
        # angular velocity: body frame -> world (R(q) omega_body)
        ox, oy, oz = qvel[3:6].tolist()
        tx, ty, tz = 2 * (y * oz - z * oy), 2 * (z * ox - x * oz), 2 * (x * oy - y * ox)  # t = 2 u x v
        omega = np.array(
            (ox + w * tx + (y * tz - z * ty), oy + w * ty + (z * tx - x * tz), oz + w * tz + (x * ty - y * tx))
        )
        return Observation(
            self.time,
            qpos[self._qpos_idx],
            qvel[self._qvel_idx],
            qpos[0:3].copy(),
            quat,
            qvel[0:3].copy(),
            omega,
        )

    def step(self, commanded_torques: np.ndarray) -> np.ndarray:
        """Apply torques (joint order of the world) for one timestep and step. The on-board
        servos add their PD on the upper body; noise is added; the sum is clipped to the URDF
        effort limits. Returns the torques applied [N m]."""
        m, d = self.model, self.data
        # the joint state now, as the PyBullet world reads it for the servo
        if self.drive.needs_joint_state:
            tau = self.drive.torques(commanded_torques, d.qpos[self._qpos_idx], d.qvel[self._qvel_idx])
        else:
            tau = self.drive.torques(commanded_torques, None, None)
        d.ctrl[self._ctrl_idx] = tau
        if self._pushes:
            # a push acts for its window only: clear last step's, write the active ones (at the
            # link's centre of mass, in world coordinates, as PyBullet's applyExternalForce)
            for b in self._push_bodies:
                d.xfrc_applied[b] = 0.0
            self._push_bodies = set()
            for push in active_pushes(self._pushes, self.time):
                b = self._body_of_link[push.link]
                d.xfrc_applied[b, 0:3] += push.force_in_world
                self._push_bodies.add(b)
        mujoco.mj_step(m, d)
        self.step_count += 1
        self.time = self.step_count * self.dt
        return tau

    def add_push(self, push: Push) -> None:
        """Schedule one more push, applied by :meth:`step` like the spec's pushes."""
        if push.link not in self._body_of_link:
            raise WalkctlError(f"push: no link {push.link!r}; links are {sorted(self.link_names)}")
        self._pushes = (*self._pushes, push)

    def replace_pushes(self, pushes: Sequence[Push]) -> None:
        """Replace every scheduled push by ``pushes``, before any old or new one has acted (a
        sweep's shared prefix, walkctl/sweep/prefix.py: a run continued with other push forces
        from a state no push has touched yet)."""
        self._pushes = replacement_pushes(self._pushes, pushes, self.step_count, self.dt, self._body_of_link)

    def push_arrows(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """(application point, force) of the pushes acting now (for the recording)."""
        out = []
        for push in active_pushes(self._pushes, self.time) if self._pushes else ():
            d = self._kinematics()
            out.append((d.xipos[self._body_of_link[push.link]].copy(), np.array(push.force_in_world, float)))
        return out

    def _ground_contacts(self) -> list[tuple[int, int]]:
        """(contact index, robot body) of the last step's robot-ground contacts, read once per
        step (the fall rule and the metrics both ask every tick); ``_robot_is_geom2`` beside."""
        if self._contacts_step != self.step_count:
            found, robot_is_geom2 = [], []
            d = self.data
            if d.ncon:
                ground, bodies = self._is_ground_list, self._geom_body_list
                con = d.contact
                for i, (g1, g2) in enumerate(zip(con.geom1.tolist(), con.geom2.tolist(), strict=True)):
                    if ground[g1]:
                        found.append((i, bodies[g2]))
                        robot_is_geom2.append(True)
                    elif ground[g2]:
                        found.append((i, bodies[g1]))
                        robot_is_geom2.append(False)
            self._contacts, self._robot_is_geom2, self._contacts_step = found, robot_is_geom2, self.step_count
        return self._contacts

    def non_foot_ground_contacts(self) -> list[str]:
        """Names of robot links other than the feet touching the ground now."""
        names = {b for _, b in self._ground_contacts() if b not in self._foot_bodies}
        return sorted(self.link_names[b - 1] for b in names)

    def foot_contact_forces(self) -> dict[str, float]:
        """Total normal force [N] of each foot on the ground (the last step's contact solve)."""
        out = dict.fromkeys(FOOT_LINKS, 0.0)
        for i, b in self._ground_contacts():
            name = self._foot_bodies.get(b)
            if name is not None:
                mujoco.mj_contactForce(self.model, self.data, i, self._force6)
                out[name] += float(self._force6[0])  # contact frame: x is the normal
        return out

    def foot_contacts(self) -> dict[str, FootContact]:
        """Each foot's contact over the last step. A contact's force in its contact frame
        (x the normal, from geom1 to geom2; the frame's rows are its axes in world) is the
        force geom1 exerts on geom2: with the elliptic cone and condim 3 of every geom here,
        its 3 ``efc_force`` rows, which ``mj_contactForce`` copies. Rotated to the world,
        negated where the foot is geom1. Points: ``contact.pos`` (midway between the surfaces)."""
        rows: dict[int, list] = {}
        contacts = self._ground_contacts()
        if contacts:
            # Python floats over the few contacts: NumPy's per-call cost would dominate
            d = self.data
            con = d.contact
            efc = d.efc_force.tolist()
            address = con.efc_address.tolist()
            frames, positions = con.frame.tolist(), con.pos.tolist()
            feet = self._foot_bodies
            for (i, b), robot_is_geom2 in zip(contacts, self._robot_is_geom2, strict=True):
                a = address[i]
                if a < 0 or b not in feet:
                    continue  # a contact without a constraint has no force
                if robot_is_geom2:
                    fn, f1, f2 = efc[a], efc[a + 1], efc[a + 2]
                else:  # the opposite force
                    fn, f1, f2 = -efc[a], -efc[a + 1], -efc[a + 2]
                r = frames[i]  # rows: the normal and the two tangents in world
                rows.setdefault(b, []).append(
                    (
                        fn * r[0] + f1 * r[3] + f2 * r[6],
                        fn * r[1] + f1 * r[4] + f2 * r[7],
                        fn * r[2] + f1 * r[5] + f2 * r[8],
                        abs(fn),
                        positions[i],
                    )
                )
        out = {}
        for name, b in self._foot_body_of_link:
            found = rows.get(b)
            if not found:
                out[name] = FootContact(np.zeros(3), NO_CONTACT_POINTS, NO_CONTACT_FORCES)
                continue
            out[name] = FootContact(
                np.array((sum(c[0] for c in found), sum(c[1] for c in found), sum(c[2] for c in found))),
                np.array([c[4] for c in found]),
                np.array([c[3] for c in found]),
            )
        return out

    def link_poses(self) -> tuple[np.ndarray, np.ndarray]:
        """URDF link frame positions (L, 3) and quaternions xyzw (L, 4), in ``link_names`` order."""
        d = self._kinematics()
        positions = d.xpos[1:].copy()
        quaternions = d.xquat[1:][:, [1, 2, 3, 0]]
        return positions, quaternions

    def link_world_position(self, link: str) -> np.ndarray:
        return self._kinematics().xpos[self._body_of_link[link]].copy()

    def link_z_axis_in_world_z(self, link: str) -> float:
        """The world z component of the link frame's z axis (the cosine of its tilt)."""
        return float(self._kinematics().xmat[self._body_of_link[link], 8])

    def link_world_rotation(self, link: str) -> np.ndarray:
        return self._kinematics().xmat[self._body_of_link[link]].reshape(3, 3).copy()

    def close(self) -> None:
        """Nothing to release but memory (MuJoCo has no server); kept for the protocol."""

    def __enter__(self) -> MujocoWorld:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
