"""A heading-aware guide for the kinematic planner: the cost to the goal over the footprint's free poses.

The planner's 2-D heuristic (`gerona.planning.heuristics`, on the cells where the footprint fits at *some*
heading) cannot see that a body which enters a gap at one heading cannot turn in it: it leads the search
into every such gap, and a long robot that turns about its front edge (the RMP 440) spends its whole
expansion budget there among shelves. :class:`PoseField` is the cost from each voxel (x, y, heading) of the
footprint's **free** configuration space (`gerona.planning.footprint_space`: every pose of a free voxel
keeps the footprint, grown by the margin, off the map) to the goal's voxel, by a Dijkstra over the voxels
that moves as a unicycle does — the reference point (the robot's pivot) turns on the spot or moves along
its heading:

- a step to one of the 8 neighbour cells at the same heading bin, forwards or backwards, whose direction
  lies within 45° of the bin's heading (on a grid a line at any heading is a mix of the two directions
  either side of it), costs its length / cos(the angle between them);
- a step to the next heading bin at the same cell costs ``penalty_rotate`` · Δθ (the planner's cost of a
  turn on the spot, per radian).

It is a guide, not a bound: the free voxels are a conservative subset of the free poses (the box is grown
by the voxel's half diagonal and by its farthest corner's swing over a heading bin), so the cost through
them may exceed the true one. The search takes max(2-D heuristic, this field) where the field reaches the
pose, and the 2-D heuristic plus :data:`OFF_FIELD_M` elsewhere (a pose whose voxel is blocked or cut off
may still be free: it is not pruned, only put behind the poses that have a way to the goal). The kinematic
planner uses it where its plain search failed (`gerona.planning.footprint_plan`), for the unicycle model.

Cost: the free voxels are one FFT correlation per heading bin (`footprint_space`, :data:`HEADINGS` bins),
cached per grid and footprint; the Dijkstra is compiled (numba) and settles voxels
until the start's voxel and those up to :data:`REACH_FACTOR` × its cost (plus :data:`REACH_EXTRA_M`) are
settled; voxels beyond read as off the field.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numba import njit

from gerona.planning.footprint_space import _voxels
from gerona.planning.grid import OccupancyGrid
from gerona.robots.footprint import Footprint

#: Heading bins of the voxels (5°, as the bench's reachability test). Measured on the bookstore with the
#: RMP 440 (first plans that had failed): 2.5° bins, which join more of the tight places to the goal,
#: guided the search into them and found 1–2 plans of 7 instead of 4.
HEADINGS = 72
#: What a pose off the field adds to the 2-D heuristic (m).
OFF_FIELD_M = 5.0
#: Voxels are settled up to this factor of the start's cost, plus :data:`REACH_EXTRA_M` (m).
REACH_FACTOR = 1.5
REACH_EXTRA_M = 3.0
_DX = np.array([1, 1, 0, -1, -1, -1, 0, 1], dtype=np.int64)
_DY = np.array([0, 1, 1, 1, 0, -1, -1, -1], dtype=np.int64)


def _step_costs(headings: int, cell_m: float) -> np.ndarray:
    """(headings, 8): the cost of a step in each neighbour direction at each heading bin (module doc), inf
    where the direction is more than 45° off the heading both ways."""
    th = np.arange(headings)[:, None] * (2.0 * math.pi / headings)
    phi = np.arctan2(_DY, _DX)[None, :].astype(float)
    cos = np.abs(np.cos(phi - th))  # forwards or backwards alike
    length = cell_m * np.hypot(_DX, _DY)[None, :]
    return np.where(cos >= math.cos(math.pi / 4) - 1e-9, length / np.maximum(cos, 1e-9), np.inf)


@njit(cache=True, nogil=True)
def _dijkstra(
    free: np.ndarray, seeds: np.ndarray, steps: np.ndarray, dx: np.ndarray, dy: np.ndarray, rot_m: float,
    start: int, factor: float, extra: float,
) -> np.ndarray:  # pragma: no cover - compiled  # fmt: skip
    """Cost (float32, inf where unsettled) from the free voxels of ``free`` (headings, rows, cols) to the
    nearest of ``seeds`` (flat voxel indices), steps costing ``steps`` (headings, 8) and ``rot_m`` per
    heading bin; settles up to ``factor`` · cost(start) + ``extra`` (all if ``start`` < 0)."""
    nh, nr, nc = free.shape
    plane = nr * nc
    dist = np.full(nh * plane, np.inf, dtype=np.float32)
    done = np.zeros(nh * plane, dtype=np.bool_)
    heap = [(0.0, np.int64(0))]
    heap.pop()
    for s in seeds:
        dist[s] = 0.0
        heapq.heappush(heap, (0.0, np.int64(s)))
    cap = np.inf
    while len(heap) > 0:
        d, u = heapq.heappop(heap)
        if done[u]:
            continue
        if d > cap:
            break
        done[u] = True
        if u == start:
            cap = factor * d + extra
        j = u // plane
        r = (u - j * plane) // nc
        c = u - j * plane - r * nc
        for k in range(10):  # the 8 neighbour cells at this heading, then the two neighbour headings
            if k < 8:
                jj, rr, cc, w = j, r + dy[k], c + dx[k], steps[j, k]
                if w == np.inf or rr < 0 or rr >= nr or cc < 0 or cc >= nc:
                    continue
            else:
                jj, rr, cc, w = (j + 2 * k - 17) % nh, r, c, rot_m  # k = 8: j − 1, k = 9: j + 1
            if not free[jj, rr, cc]:
                continue
            v = jj * plane + rr * nc + cc
            nd = d + w
            if nd < dist[v]:
                dist[v] = nd
                heapq.heappush(heap, (nd, np.int64(v)))
    dist[~done] = np.inf
    return dist


def free_voxels(
    grid: OccupancyGrid, footprint: Footprint, margin_m: float, unknown_is_occupied: bool = True
) -> tuple[np.ndarray, float]:
    """(free voxels (headings, rows, cols), voxel cell size in m) of ``footprint`` (about its reference
    point) grown by ``margin_m`` on ``grid`` (`gerona.planning.footprint_space`, the free space, not the
    outer one), :data:`HEADINGS` bins (on a grid pooled to `footprint_space.MAX_CELLS` cells at most)."""
    return _voxels(grid, footprint, margin_m, HEADINGS, unknown_is_occupied, None, False)


@dataclass(frozen=True)
class PoseField:
    """The cost to the goal per free voxel (module doc), in the grid's local frame (x, y from its origin,
    heading from its yaw).

    Attributes:
        cell_m: voxel cell size (m).
        headings: heading bins over 2π (bin k centred on k·2π/headings).
        rows, cols: voxel rows and columns (the flat index is (bin · rows + row) · cols + col).
        values: flat float32 costs (m), inf where the voxel is blocked, cut off or beyond the reach.
    """

    cell_m: float
    headings: int
    rows: int
    cols: int
    values: np.ndarray

    @classmethod
    def build(
        cls,
        voxels: tuple[np.ndarray, float],
        goal: tuple[float, float, float],
        start: tuple[float, float, float],
        *,
        rotate_m_per_rad: float,
    ) -> PoseField | None:
        """The field over ``voxels`` (`free_voxels`) to ``goal`` (local x, y, heading), settled towards
        ``start``; None where the goal's voxel and its neighbour bins are blocked (it would guide
        nowhere)."""
        free, cell = voxels
        headings, rows, cols = free.shape
        gx, gy = math.floor(goal[0] / cell), math.floor(goal[1] / cell)
        if not (0 <= gx < cols and 0 <= gy < rows):
            return None
        dth = 2.0 * math.pi / headings
        gj = round(goal[2] / dth) % headings
        js = [(gj + k) % headings for k in (0, -1, 1, -2, 2)]  # the goal's bin may be blocked (conservative)
        seeds = np.array([(j * rows + gy) * cols + gx for j in js if free[j, gy, gx]][:1], dtype=np.int64)
        if not len(seeds):
            return None
        sx, sy = math.floor(start[0] / cell), math.floor(start[1] / cell)
        sj = round(start[2] / dth) % headings
        s = (sj * rows + sy) * cols + sx if (0 <= sx < cols and 0 <= sy < rows) else -1
        steps = _step_costs(headings, cell)
        values = _dijkstra(free, seeds, steps, _DX, _DY, rotate_m_per_rad * dth, s, REACH_FACTOR,
                           REACH_EXTRA_M)  # fmt: skip
        return cls(cell, headings, rows, cols, values)

    def lookup(self) -> tuple[Any, float, float, int, int, int]:
        """(values as a memoryview of floats, 1/cell, bins per radian, headings, rows, cols) for the
        search's inner loop."""
        return (self.values.data, 1.0 / self.cell_m, self.headings / (2.0 * math.pi), self.headings,
                self.rows, self.cols)  # fmt: skip

    def at(self, x: float, y: float, yaw: float) -> float:
        """The field at local pose (x, y, yaw) (inf off the grid or off the field)."""
        return field_value(self.lookup(), x, y, yaw)


def field_value(lookup: tuple[Any, float, float, int, int, int], x: float, y: float, yaw: float) -> float:
    """The field of a `PoseField.lookup` at local pose (x, y, yaw): inf off the grid or off the field."""
    vals, inv, bins_per_rad, headings, rows, cols = lookup
    ix, iy = math.floor(x * inv), math.floor(y * inv)
    if not (0 <= ix < cols and 0 <= iy < rows):
        return math.inf
    return float(vals[(math.floor(yaw * bins_per_rad + 0.5) % headings * rows + iy) * cols + ix])


__all__ = ["HEADINGS", "OFF_FIELD_M", "PoseField", "field_value", "free_voxels"]
