"""Ground shapes as height functions z = h(x, y) sampled on a grid (no PyBullet here)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class HeightGrid:
    """Heights [m] on a regular grid: heights[i, j] at (x0 + i*cell, y0 + j*cell)."""

    x0: float
    y0: float
    cell: float
    heights: np.ndarray  # (nx, ny)

    def height_at(self, x: float, y: float) -> float:
        """Bilinear interpolation (the simulator triangulates each cell; they agree to ~mm)."""
        nx, ny = self.heights.shape
        fx = min(max((x - self.x0) / self.cell, 0.0), nx - 1.000001)
        fy = min(max((y - self.y0) / self.cell, 0.0), ny - 1.000001)
        i, j = int(fx), int(fy)
        tx, ty = fx - i, fy - j
        h = self.heights
        return float(
            (1 - tx) * (1 - ty) * h[i, j]
            + tx * (1 - ty) * h[i + 1, j]
            + (1 - tx) * ty * h[i, j + 1]
            + tx * ty * h[i + 1, j + 1]
        )

    def mesh(self) -> tuple[np.ndarray, np.ndarray]:
        """Vertices (V, 3) and triangles (T, 3) for display."""
        nx, ny = self.heights.shape
        xs = self.x0 + self.cell * np.arange(nx)
        ys = self.y0 + self.cell * np.arange(ny)
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        vertices = np.stack([gx.ravel(), gy.ravel(), self.heights.ravel()], axis=1)
        idx = np.arange(nx * ny).reshape(nx, ny)
        a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
        triangles = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
        return vertices, triangles


#: [m] the rough terrain is level within this radius of the origin, fully rough beyond the blend
START_PAD, START_BLEND = 0.5, 1.5


def _grid_axes(x_range: tuple[float, float], y_range: tuple[float, float], cell: float) -> tuple[np.ndarray, ...]:
    return (np.arange(x_range[0], x_range[1] + cell / 2, cell), np.arange(y_range[0], y_range[1] + cell / 2, cell))


def rough_heights(
    x_range: tuple[float, float],
    y_range: tuple[float, float],
    cell: float,
    amplitude: float,
    wavelength: float,
    seed: int,
) -> HeightGrid:
    """A smooth random surface: a sum of random-phase plane waves around ``wavelength``,
    zero mean, scaled so that max - min height over the grid equals ``amplitude``; level
    within ``START_PAD`` of the origin (where the robot starts, standing: flat feet on a tilted
    patch start it on the soles' edges), blending smoothly into the surface by
    ``START_BLEND``. The pad's height is the surface's at the origin (it may start on a hill)."""
    rng = np.random.default_rng(seed)
    xs, ys = _grid_axes(x_range, y_range, cell)
    gx, gy = np.meshgrid(xs, ys, indexing="ij")
    z = np.zeros_like(gx)
    for _ in range(24):
        k = 2 * math.pi / (wavelength * rng.uniform(0.7, 1.4))
        theta = rng.uniform(0, 2 * math.pi)
        z += np.cos(k * (math.cos(theta) * gx + math.sin(theta) * gy) + rng.uniform(0, 2 * math.pi))
    z -= z.mean()
    r = np.hypot(gx, gy)
    s = np.clip((r - START_PAD) / (START_BLEND - START_PAD), 0.0, 1.0)
    z_origin = HeightGrid(float(xs[0]), float(ys[0]), cell, z).height_at(0.0, 0.0)
    z = z_origin + (3 * s**2 - 2 * s**3) * (z - z_origin)
    z -= z.mean()
    span = float(z.max() - z.min())
    z *= amplitude / span if span > 0 else 0.0
    return HeightGrid(float(xs[0]), float(ys[0]), cell, z)


def slope_profile(x: np.ndarray, start: float, increment: float, every: float, max_angle: float) -> np.ndarray:
    """Height h(x) of the paper's Fig. 6 ground: flat until ``start``, then the incline grows
    by ``increment`` rad every ``every`` m up to ``max_angle`` (piecewise-constant angle)."""
    dx = np.diff(x, prepend=x[0])
    distance = np.maximum(x - start, 0.0)
    angle = np.minimum(np.floor(distance / every + 1e-12) * increment + increment, max_angle)
    angle = np.where(x > start, angle, 0.0)
    return np.cumsum(np.tan(angle) * dx)


def slope_heights(
    x_range: tuple[float, float],
    y_range: tuple[float, float],
    cell: float,
    start: float,
    increment: float,
    every: float,
    max_angle: float,
) -> HeightGrid:
    xs, ys = _grid_axes(x_range, y_range, cell)
    profile = slope_profile(xs, start, increment, every, max_angle)
    return HeightGrid(float(xs[0]), float(ys[0]), cell, np.repeat(profile[:, None], len(ys), axis=1))
