"""The free configuration space of a box footprint on a grid, and its connected components: whether a pose
can be reached from another with the robot's real footprint (not a disc).

The configuration space (x, y, yaw) is cut into voxels: cells of ``cell_m`` (a multiple of the map cell) ×
``headings`` heading bins. A voxel is **free** when the footprint, grown by ``margin_m``, overlaps no blocked
map cell at *every* pose inside it (position anywhere in the cell, heading anywhere in the bin): the box is
grown by the cell's half diagonal and by ρ_max·Δθ/2 (ρ_max the farthest box corner from the reference point,
Δθ the bin width: the largest displacement of a footprint point within the voxel), and a blocked cell counts
when its square meets that box (the separating-axis test, exact for squares against a rotated rectangle).
Blocked map cells are max-pooled to the voxel cells first (a coarse cell is blocked if any of its map cells
is), so the test only errs towards blocking.

Two voxels sharing a face (a neighbour cell at the same heading, or the neighbour heading bin at the same
cell, headings wrapping round) are joined. A chain of free voxels is a connected open set of free poses, so
two poses in one component are joined by a collision-free path of poses; every wheeled kinematics the
project knows can follow such a path arbitrarily closely — differential, skid-steered and omni robots turn
on the spot, and a car that may reverse is small-time locally controllable (Reeds–Shepp) — so the
components are a sufficient test of reachability for the footprint (grown by the margin), independent of any
planner. It may miss a way that only exists through gaps narrower than the voxel's growth; that is the
conservative side.

Proving a goal out of reach (``outer=True``): the dual space leaves a voxel out only where every pose
inside it collides (the box *eroded* by the same growth meets a cell that is wholly blocked); every free pose
lies in a voxel of it, and a continuous path of free poses passes from voxel to voxel through shared faces,
edges or corners, so voxels joined that way hold every collision-free path: poses in different components
of it cannot be joined by one. The kinematic planner uses it to end a search that cannot succeed.

Cost: one FFT correlation of the pooled blocked mask with a rotated box kernel per heading bin, one 3-D
labelling; only the box round the cells that are not blocked is computed (measured on a loaded two-core
machine: 1–2 s for tb3_sandbox or the depot with the Summit XL at 72 bins; larger maps are pooled to at
most :data:`MAX_CELLS` cells).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import fft as sfft
from scipy import ndimage
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from gerona.errors import ConfigError
from gerona.planning.grid import OccupancyGrid
from gerona.robots.footprint import Footprint

#: Grids are pooled to voxel cells of k × k map cells so that at most this many cells remain.
MAX_CELLS = 400_000


def box_bounds(footprint: Footprint, margin_m: float = 0.0) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1): the footprint's body-frame bounding box (m) grown by ``margin_m``."""
    v = np.asarray(footprint.vertices, dtype=float)
    return (
        float(v[:, 0].min()) - margin_m,
        float(v[:, 0].max()) + margin_m,
        float(v[:, 1].min()) - margin_m,
        float(v[:, 1].max()) + margin_m,
    )


def _kernel(
    bounds: tuple[float, float, float, float], yaw: float, cell_m: float, m: int
) -> NDArray[np.float64]:
    """1 where a blocked cell square (side ``cell_m``) at that offset from the pose's cell meets the box
    ``bounds`` posed at (0, 0, ``yaw``): (2m + 1)², the pose's cell in the middle, rows along y."""
    x0, x1, y0, y1 = bounds
    cx, cy, hl, hw = 0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (x1 - x0), 0.5 * (y1 - y0)
    c, s = math.cos(yaw), math.sin(yaw)
    bx, by = c * cx - s * cy, s * cx + c * cy
    off = np.arange(-m, m + 1) * cell_m
    qx, qy = np.meshgrid(off - bx, off - by)  # cell centres relative to the box centre
    sq = 0.5 * cell_m
    ex, ey = hl * abs(c) + hw * abs(s), hl * abs(s) + hw * abs(c)  # the box's half extents on the grid axes
    on_x, on_y = np.abs(qx) <= ex + sq, np.abs(qy) <= ey + sq
    sq_u = sq * (abs(c) + abs(s))  # a cell's half extent along the box's own axes
    on_u = np.abs(c * qx + s * qy) <= hl + sq_u
    on_v = np.abs(c * qy - s * qx) <= hw + sq_u
    return (on_x & on_y & on_u & on_v).astype(np.float64)


@dataclass(frozen=True)
class FootprintSpace:
    """The components of a footprint's free configuration space on one grid (module doc).

    Attributes:
        grid: the grid.
        cell_m: voxel cell size (m), a multiple of the grid's resolution.
        headings: heading bins over 2π (bin k centred on k·2π/headings in the grid's frame).
        labels: (headings, rows, columns) component of each voxel, 0 where it is blocked.
    """

    grid: OccupancyGrid
    cell_m: float
    headings: int
    labels: NDArray[np.signedinteger[Any]]

    @classmethod
    def build(
        cls,
        grid: OccupancyGrid,
        footprint: Footprint,
        *,
        margin_m: float = 0.0,
        headings: int = 72,
        unknown_is_occupied: bool = True,
        pool: int | None = None,
        outer: bool = False,
    ) -> FootprintSpace:
        """The space of ``footprint`` grown by ``margin_m`` on ``grid`` (unknown cells blocking if
        ``unknown_is_occupied``; everything outside the grid blocks). ``pool``: voxel cells of that many map
        cells (None: 1, or the smallest k that keeps :data:`MAX_CELLS`).

        ``outer``: the space that holds every free pose instead (module doc, "Proving a goal out of
        reach"): a voxel is left out only where *every* pose inside it collides — the box shrunk by the
        voxel's growth meets a cell that is blocked (a coarse cell only if all its map cells are) — and
        voxels that touch at all (faces, edges or corners; headings wrapping) are joined. Poses in
        different components of it are joined by no collision-free path."""
        free, cell = _voxels(grid, footprint, margin_m, headings, unknown_is_occupied, pool, outer)
        connect = 3 if outer else 1
        labels, n = ndimage.label(free, structure=ndimage.generate_binary_structure(3, connect))
        labels = _wrap_headings(labels, n, diagonal=outer)
        return cls(grid, cell, headings, labels)

    def component(self, x: float, y: float, yaw: float) -> int:
        """The component (> 0) of the voxel holding world pose (x, y, yaw); 0 if it is blocked or off the
        grid."""
        o = self.grid.origin
        lx, ly = o.to_local(x, y)
        ix, iy = math.floor(lx / self.cell_m), math.floor(ly / self.cell_m)
        _, rows, cols = self.labels.shape
        if not (0 <= ix < cols and 0 <= iy < rows):
            return 0
        j = round((yaw - o.yaw) / (2.0 * math.pi / self.headings)) % self.headings
        return int(self.labels[j, iy, ix])

    def connected(self, a: tuple[float, float, float], b: tuple[float, float, float]) -> bool:
        """Whether poses ``a`` and ``b`` (x, y, yaw) lie in one component (module doc)."""
        ca = self.component(*a)
        return ca > 0 and ca == self.component(*b)


def _voxels(
    grid: OccupancyGrid, footprint: Footprint, margin_m: float, headings: int, unknown_is_occupied: bool,
    pool: int | None, outer: bool,
) -> tuple[NDArray[np.bool_], float]:  # fmt: skip
    """(the free voxels (headings, rows, cols), the voxel cell size in m) of `FootprintSpace.build`."""
    if not (isinstance(headings, int) and headings >= 4):
        raise ConfigError(f"footprint space: headings must be an integer ≥ 4, got {headings!r}")
    if not (math.isfinite(margin_m) and margin_m >= 0):
        raise ConfigError(f"footprint space: margin_m must be a number ≥ 0, got {margin_m!r}")
    blocked = grid.occupied_mask(unknown_is_occupied=unknown_is_occupied)
    h, w = blocked.shape
    k = pool if pool is not None else max(1, math.ceil(math.sqrt(h * w / MAX_CELLS)))
    hc, wc = -(-h // k), -(-w // k)
    pooled = np.ones((hc * k, wc * k), dtype=bool)
    pooled[:h, :w] = blocked
    blocks = pooled.reshape(hc, k, wc, k)
    pooled = np.asarray(blocks.all(axis=(1, 3)) if outer else blocks.any(axis=(1, 3)))
    cell = k * grid.resolution
    dth = 2.0 * math.pi / headings
    x0, x1, y0, y1 = box_bounds(footprint, margin_m)
    rho = max(math.hypot(px, py) for px in (x0, x1) for py in (y0, y1))
    grow = cell / math.sqrt(2.0) + 0.5 * dth * rho
    if outer:  # what every pose of a voxel covers: the box eroded by the growth
        grow = -grow
    bounds = (x0 - grow, x1 + grow, y0 - grow, y1 + grow)
    m = math.ceil((math.hypot(max(-x0, x1), max(-y0, y1)) + max(grow, 0.0)) / cell) + 1
    inside = x0 <= 0.0 <= x1 and y0 <= 0.0 <= y1  # the reference point's cell is a free pose's own
    if outer and (bounds[0] >= bounds[1] or bounds[2] >= bounds[3] or not inside):
        free = np.ones((headings, hc, wc), dtype=bool)  # nothing is certain: every voxel may be free
    else:
        free = _free_voxels(pooled, bounds, headings, cell, m)
    return free, cell


def fit_mask(
    grid: OccupancyGrid, footprint: Footprint, *, margin_m: float = 0.0, headings: int = 72,
    unknown_is_occupied: bool = True,
) -> NDArray[np.bool_]:  # fmt: skip
    """The map cells (height, width) where the reference point of a free pose of ``footprint`` (grown by
    ``margin_m``) may lie at some heading: the outer space's voxels (module doc) of any heading. A path of
    free poses keeps its reference point in these cells, which are 8-connected along it, so distances
    through them bound the length of any such path from below (the kinematic planner's 2-D heuristic)."""
    free, cell = _voxels(grid, footprint, margin_m, headings, unknown_is_occupied, None, True)
    k = round(cell / grid.resolution)
    h, w = grid.data.shape
    return np.repeat(np.repeat(free.any(axis=0), k, axis=0), k, axis=1)[:h, :w]


def _free_voxels(
    pooled: NDArray[np.bool_], bounds: tuple[float, float, float, float], headings: int, cell: float, m: int
) -> NDArray[np.bool_]:
    """(headings, rows, cols): voxels where the box ``bounds`` posed at the cell centre and the bin's
    heading meets no blocked cell of ``pooled`` (one FFT correlation per heading)."""
    hc, wc = pooled.shape
    dth = 2.0 * math.pi / headings
    # only the box round the cells that are not blocked matters (beyond it every voxel is blocked)
    rows, cols = np.flatnonzero(~pooled.all(axis=1)), np.flatnonzero(~pooled.all(axis=0))
    free = np.zeros((headings, hc, wc), dtype=bool)
    if not len(rows):
        return free
    r0, r1, c0, c1 = rows[0], rows[-1] + 1, cols[0], cols[-1] + 1
    occ = np.pad(pooled[r0:r1, c0:c1], m, constant_values=True).astype(np.float64)
    shape = [sfft.next_fast_len(n + 2 * m, real=True) for n in occ.shape]
    occ_f = sfft.rfft2(occ, shape)
    for j in range(headings):
        # correlation: a pose is blocked if a blocked cell lies where the kernel is 1
        kern = _kernel(bounds, j * dth, cell, m)[::-1, ::-1]
        hits = sfft.irfft2(occ_f * sfft.rfft2(kern, shape), shape)
        free[j, r0:r1, c0:c1] = hits[2 * m : 2 * m + r1 - r0, 2 * m : 2 * m + c1 - c0] < 0.5
    return free


def _wrap_headings(
    labels: NDArray[np.signedinteger[Any]], n: int, diagonal: bool = False
) -> NDArray[np.signedinteger[Any]]:
    """Labels of a (headings, rows, cols) labelling with the first and last heading bins joined (cells
    side by side too if ``diagonal``)."""
    a, b = labels[0], labels[-1]
    if n == 0:
        return labels
    pairs_list = []
    shifts = [(dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1)] if diagonal else [(0, 0)]
    for dy, dx in shifts:
        bb = np.roll(b, (dy, dx), axis=(0, 1))  # the grid's edge cells are blocked: no wrap-round joins
        both = (a > 0) & (bb > 0)
        if both.any():
            pairs_list.append(np.column_stack((a[both], bb[both])))
    if not pairs_list:
        return labels
    pairs = np.unique(np.concatenate(pairs_list), axis=0)
    g = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n + 1, n + 1))
    _, comp = connected_components(g, directed=False)
    comp = comp + 1  # 0 stays "blocked" only where labels are 0
    return np.where(labels > 0, comp[labels], 0)


__all__ = ["MAX_CELLS", "FootprintSpace", "box_bounds", "fit_mask"]
