"""Static obstacles given as an occupancy grid (a ROS map): footprint collisions, clearance and lidar rays.

The simulator uses it beside the `World`'s shapes when a scenario has a map. Everything here is numpy on
the whole footprint / all rays at once; the per-step collision test first looks up the distance field at
the robot's centre, so it costs one array read while the robot is farther than its radius from any wall.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from scipy import ndimage

from gerona.robots import Footprint
from gerona.sim.grid_rays import first_hits, min_under

if TYPE_CHECKING:
    from gerona.planning.grid import OccupancyGrid


class GridLayer:
    """Occupied cells of ``grid`` (an `gerona.planning.OccupancyGrid`) as obstacles.

    ``unknown_is_occupied``: unknown cells (−1) block too. Cells outside the map are free.
    """

    def __init__(
        self, grid: OccupancyGrid, *, unknown_is_occupied: bool = False, threshold: int = 50
    ) -> None:
        self.grid = grid
        occ = grid.occupied_mask(unknown_is_occupied=unknown_is_occupied, threshold=threshold)
        self.occ = np.ascontiguousarray(occ)
        self.res = float(grid.resolution)
        # metres from each cell centre to the nearest occupied cell centre (0 inside obstacles)
        self.dist = (
            ndimage.distance_transform_edt(~self.occ) * self.res
            if self.occ.any()
            else (np.full(self.occ.shape, np.inf))
        )
        o = grid.origin
        self._ox, self._oy, self._c, self._s = o.x, o.y, math.cos(o.yaw), math.sin(o.yaw)
        self._h, self._w = self.occ.shape
        self._samples: dict[int, np.ndarray] = {}

    @property
    def is_empty(self) -> bool:
        return not bool(self.occ.any())

    # -- geometry ----------------------------------------------------------------------------------
    def distance_at(self, x: float, y: float) -> float:
        """Distance (m) from the cell containing (x, y) to the nearest occupied cell (inf off the map)."""
        dx, dy = x - self._ox, y - self._oy
        ix = math.floor((self._c * dx + self._s * dy) / self.res)
        iy = math.floor((-self._s * dx + self._c * dy) / self.res)
        if 0 <= ix < self._w and 0 <= iy < self._h:
            return float(self.dist[iy, ix])
        return math.inf

    def _footprint_samples(self, footprint: Footprint) -> np.ndarray:
        """Body-frame points covering the footprint polygon (interior grid + boundary), spacing res/2."""
        key = id(footprint)
        pts = self._samples.get(key)
        if pts is None:
            v = footprint.vertices
            step = 0.5 * self.res
            xs = np.arange(v[:, 0].min(), v[:, 0].max() + step, step)
            ys = np.arange(v[:, 1].min(), v[:, 1].max() + step, step)
            gx, gy = np.meshgrid(xs, ys)
            cand = np.column_stack([gx.ravel(), gy.ravel()])
            from matplotlib.path import Path as MplPath

            inside = MplPath(v).contains_points(cand, radius=1e-9)
            edges = []
            for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
                n = max(2, math.ceil(float(np.hypot(*(b - a))) / step) + 1)
                edges.append(np.linspace(a, b, n))
            pts = np.vstack([cand[inside], *edges])
            self._samples[key] = pts
        return pts

    def _min_dist(self, footprint: Footprint, x: float, y: float, yaw: float) -> float:
        """The distance field's smallest value over the footprint's samples at (x, y, yaw) (0: a sample in an
        occupied cell; inf: none on the map)."""
        pts = self._footprint_samples(footprint)
        grid = (self.dist, self._ox, self._oy, self._c, self._s, self.res)
        return float(min_under(*grid, x, y, math.cos(yaw), math.sin(yaw), pts[:, 0], pts[:, 1]))

    def collides(self, footprint: Footprint, x: float, y: float, yaw: float) -> bool:
        """True if any occupied cell lies under the footprint at (x, y, yaw)."""
        if self.distance_at(x, y) > footprint.radius + self.res:
            return False
        return self._min_dist(footprint, x, y, yaw) == 0.0

    def clearance(
        self, footprint: Footprint, x: float, y: float, yaw: float, *, horizon_m: float = 5.0
    ) -> float:
        """Approximate distance (m) from the footprint to the nearest occupied cell (±res); inf beyond the
        horizon; 0 when colliding."""
        d0 = self.distance_at(x, y)
        if d0 - footprint.radius > horizon_m:
            return math.inf
        d = self._min_dist(footprint, x, y, yaw)
        if d == math.inf:  # no sample on the map (or a map without obstacles)
            return math.inf
        if d == 0.0:
            return 0.0
        d = max(0.0, d - 0.5 * self.res)  # cell centre to cell edge
        return d if d <= horizon_m else math.inf

    def ray_ranges(self, x: float, y: float, yaw: float, angles: np.ndarray, range_max: float) -> np.ndarray:
        """Range (m) along each ray (robot-frame angles) to the first occupied cell, inf if none."""
        if self.is_empty:
            return np.full(angles.shape, np.inf)
        step = 0.5 * self.res
        r = np.arange(step, range_max + step, step)
        a = angles + yaw
        grid = (self.occ, self._ox, self._oy, self._c, self._s, self.res)
        return first_hits(*grid, x, y, np.cos(a), np.sin(a), r, 0.5 * step)
