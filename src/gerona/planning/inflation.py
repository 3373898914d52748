"""The inflation cost layer: lethal within the robot's inscribed radius of obstacles, a decaying cost beyond.

As Nav2's inflation layer (and the original planner's ``weight/cost``, original-framework §10.1): with d the
distance (m) from a cell centre to the nearest obstacle cell centre and r_in the footprint's inscribed radius
about the reference point,

* d ≤ r_in: **lethal** (the reference point cannot be there without the footprint touching the obstacle);
* r_in < d ≤ ``inflation_radius_m``: cost = exp(−``cost_scaling_factor`` · (d − r_in)) ∈ (0, 1) — Nav2's
  253·exp(−k·(d − r_in)) scaled to 1 at the inscribed radius;
* beyond: 0.

Obstacles are the cells ≥ ``threshold``; unknown cells (−1) are free (``unknown="free"``), obstacles
(``"lethal"``) or free cells that cost a fixed amount (a number in [0, 1)). The grid's border is not an
obstacle (a rolling window must not push plans to its middle); planners that must stay on the grid check that
themselves.

The distance field is one exact Euclidean distance transform (``scipy.ndimage``) per grid, cached per grid
object (:func:`inflation_layer`); an update's window has its own (`gerona.planning.inflation_edt`, the same
values). :meth:`InflationLayer.with_points` / :meth:`InflationLayer.with_cells` mark
sensed obstacles and return a new layer (and a new grid) recomputing only the window the new obstacles can
change: distances only shrink when obstacles are added, so new = min(old, distance to the new cells), exact
up to the window margin ``update_margin_m`` beyond the marked cells (:attr:`InflationLayer.exact_up_to_m`).
Every array is read-only; the layer is immutable. An updated layer's arrays come from a pool of the arrays
of layers that are gone (`gerona.planning.inflation_buffers`): a copy of the parent's then costs the
windows where the two differ, not the map.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass
from typing import Any, TypeGuard

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from gerona.errors import ConfigError
from gerona.planning import inflation_edt
from gerona.planning.grid import OCCUPIED, UNKNOWN, OccupancyGrid
from gerona.planning.inflation_buffers import copy_with_window

FloatArray = NDArray[np.float64]
#: Distances within this (m) of the inscribed or inflation radius count as on it (cell multiples × res).
_EPS_M = 1e-9
#: ``unknown`` settings that are names (a number is a cost).
UNKNOWN_MODES = ("free", "lethal")


def _number(v: Any) -> TypeGuard[float]:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


@dataclass(frozen=True)
class InflationParams:
    """Settings of the inflation layer (every planner option of the same name maps here).

    Attributes:
        inscribed_radius_m: r_in (m, ≥ 0): lethal within it; the planners take it from the robot's footprint
            (:func:`inscribed_radius_m`) unless it is given.
        inflation_radius_m: where the cost ends (m, ≥ r_in); None: r_in + 1.0 m.
        cost_scaling_factor: k (1/m, > 0) of exp(−k·(d − r_in)); Nav2's default 3.0.
        unknown: "free", "lethal" or a cost in [0, 1) for unknown cells.
        threshold: cells ≥ this are obstacles (1..100, default 50).
        update_margin_m: the window margin (m) of :meth:`InflationLayer.with_points`; distances are exact up
            to max(this, inflation_radius_m) from marked cells.
    """

    inscribed_radius_m: float = 0.0
    inflation_radius_m: float | None = None
    cost_scaling_factor: float = 3.0
    unknown: str | float = "free"
    threshold: int = 50
    update_margin_m: float = 3.0

    def __post_init__(self) -> None:
        r = self.inscribed_radius_m
        if not (_number(r) and r >= 0):
            raise ConfigError(f"inflation layer: inscribed_radius_m must be a number ≥ 0 m, got {r!r}")
        big = self.inflation_radius_m
        if big is not None and not (_number(big) and big >= r):
            raise ConfigError(
                f"inflation layer: inflation_radius_m must be a number ≥ inscribed_radius_m ({r:g} m) "
                f"or null, got {big!r}"
            )
        k = self.cost_scaling_factor
        if not (_number(k) and k > 0):
            raise ConfigError(f"inflation layer: cost_scaling_factor must be a number > 0 (1/m), got {k!r}")
        u = self.unknown
        if not (u in UNKNOWN_MODES or (_number(u) and 0 <= u < 1)):
            raise ConfigError(
                f"inflation layer: unknown must be 'free', 'lethal' or a cost in [0, 1), got {u!r}"
            )
        t = self.threshold
        if not (isinstance(t, int) and not isinstance(t, bool) and 1 <= t <= 100):
            raise ConfigError(f"inflation layer: threshold must be an integer in 1..100, got {t!r}")
        m = self.update_margin_m
        if not (_number(m) and m > 0):
            raise ConfigError(f"inflation layer: update_margin_m must be a number > 0 m, got {m!r}")

    @property
    def radius_m(self) -> float:
        """The inflation radius (m): ``inflation_radius_m`` or r_in + 1 m."""
        if self.inflation_radius_m is None:
            return self.inscribed_radius_m + 1.0
        return float(self.inflation_radius_m)

    def cost_of_distance(self, d: ArrayLike) -> FloatArray:
        """The cost in [0, 1] of a distance d (m) to the nearest obstacle (1 within r_in: lethal)."""
        d = np.asarray(d, dtype=np.float64)
        r = self.inscribed_radius_m
        c = np.exp(-self.cost_scaling_factor * np.maximum(d - r, 0.0))
        return np.where(d <= r + _EPS_M, 1.0, np.where(d <= self.radius_m + _EPS_M, c, 0.0))


def inscribed_radius_m(footprint: Any) -> float:
    """The largest disc about the reference point (the body origin) inside the footprint polygon (m); 0 if
    the point lies outside it (Nav2's inscribed radius)."""
    v = np.asarray(footprint.vertices, dtype=np.float64)
    a, b = v, np.roll(v, -1, axis=0)
    e = b - a
    t = np.clip(-(a * e).sum(axis=1) / np.maximum((e * e).sum(axis=1), 1e-300), 0.0, 1.0)
    dist = np.hypot(*(a + t[:, None] * e).T)
    # ray casting along +x: the origin is inside if it crosses an odd number of edges
    crosses = ((a[:, 1] > 0) != (b[:, 1] > 0)) & (
        a[:, 0] - a[:, 1] * e[:, 0] / np.where(e[:, 1] == 0, 1.0, e[:, 1]) > 0
    )
    return float(dist.min()) if int(crosses.sum()) % 2 == 1 else 0.0


def _obstacles(grid: OccupancyGrid, params: InflationParams) -> NDArray[np.bool_]:
    return grid.occupied_mask(unknown_is_occupied=params.unknown == "lethal", threshold=params.threshold)


def _edt(obstacles: NDArray[np.bool_], res: float) -> FloatArray:
    if not obstacles.any():
        return np.full(obstacles.shape, np.inf)
    return ndimage.distance_transform_edt(~obstacles) * res


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


class InflationLayer:
    """The cost layer of one grid (see the module doc). Build with :func:`inflation_layer` (cached) or
    :meth:`build`.

    Attributes (read-only arrays shaped like ``grid.data``, row 0 the lowest y): ``dist_m`` distance (m) from
    each cell centre to the nearest obstacle cell centre (0 in obstacles, inf without any); ``cost`` in
    [0, 1]; ``lethal`` (True where d ≤ r_in, obstacles included); ``obstacles``. ``exact_up_to_m``: distances
    are exact up to this (inf unless the layer was updated with marked points).
    """

    def __init__(
        self,
        grid: OccupancyGrid,
        params: InflationParams,
        obstacles: NDArray[np.bool_],
        dist_m: FloatArray,
        exact_up_to_m: float = math.inf,
        *,
        parent: InflationLayer | None = None,
        window: tuple[int, int, int, int] | None = None,
        cost_window: tuple[int, int, int, int] | None = None,
    ) -> None:
        self.grid, self.params = grid, params
        self.obstacles = _readonly(obstacles)
        self.dist_m = _readonly(dist_m)
        self.exact_up_to_m = float(exact_up_to_m)
        #: the layer this one was updated from by marking obstacles (a weak reference), or None
        self._parent = weakref.ref(parent) if parent is not None else None
        #: (y0, x0, y1, x1): the cells where this layer may differ from its parent (None: anywhere)
        self.window = window if parent is not None else None
        #: the part of ``window`` where the obstacles, the lethal zone and the cost may differ from the
        #: parent's (within the inflation radius of the marked cells: beyond it the distances that shrank
        #: stay above the radius)
        self.cost_window = (cost_window or window) if parent is not None else None
        if parent is not None and self.cost_window is not None:  # only the window changed: recompute it
            y0, x0, y1, x1 = self.cost_window
            cost = copy_with_window(parent.cost, self.cost_window)
            lethal = copy_with_window(parent.lethal, self.cost_window)
            cost[y0:y1, x0:x1] = self._cost(grid.data[y0:y1, x0:x1], dist_m[y0:y1, x0:x1])
            lethal[y0:y1, x0:x1] = dist_m[y0:y1, x0:x1] <= params.inscribed_radius_m + _EPS_M
        else:
            cost = self._cost(grid.data, dist_m)
            lethal = dist_m <= params.inscribed_radius_m + _EPS_M
        self.cost: np.ndarray = _readonly(cost)
        self.lethal: np.ndarray = _readonly(lethal)

    def _cost(self, data: np.ndarray, dist_m: FloatArray) -> FloatArray:
        cost = self.params.cost_of_distance(dist_m)
        if _number(self.params.unknown):
            cost = np.where(data == UNKNOWN, np.maximum(cost, float(self.params.unknown)), cost)
        return cost

    def lineage(self) -> list[InflationLayer]:
        """This layer, the layer it was updated from (:meth:`with_points`, :meth:`with_cells`), that one's, …
        as far as they are still alive: every one has move costs no higher than this one's."""
        out: list[InflationLayer] = [self]
        ref = self._parent
        while ref is not None:
            layer = ref()
            if layer is None:
                break
            out.append(layer)
            ref = layer._parent
        return out

    @classmethod
    def build(cls, grid: OccupancyGrid, params: InflationParams | None = None) -> InflationLayer:
        """The layer of ``grid`` (one distance transform; not cached — see :func:`inflation_layer`)."""
        if not isinstance(grid, OccupancyGrid):
            raise ConfigError(f"inflation layer: grid must be an OccupancyGrid, got {type(grid).__name__}")
        params = params or InflationParams()
        inflation_edt.ready()  # the kernel of the layer's updates, loaded before any update is timed
        obstacles = _obstacles(grid, params)
        return cls(grid, params, obstacles, _edt(obstacles, grid.resolution))

    @property
    def resolution(self) -> float:
        return self.grid.resolution

    def with_params(self, params: InflationParams) -> InflationLayer:
        """The same grid with other cost settings (the distance field is reused when the obstacles agree)."""
        same = (params.unknown == "lethal") == (self.params.unknown == "lethal")
        if same and params.threshold == self.params.threshold:
            return InflationLayer(self.grid, params, self.obstacles, self.dist_m, self.exact_up_to_m)
        return InflationLayer.build(self.grid, params)

    # ------------------------------------------------------------------ updates
    def with_points(self, points_xy: ArrayLike) -> InflationLayer:
        """A new layer whose grid has every cell holding one of ``points_xy`` ((N, 2) m, the grid's frame)
        marked occupied; points outside the grid are ignored. Only a window round the points is recomputed.

        Raises:
            ConfigError: ``points_xy`` is not a finite N×2 array.
        """
        pts = np.asarray(points_xy, dtype=np.float64)
        if pts.size == 0:
            return self
        if pts.ndim != 2 or pts.shape[1] != 2 or not np.isfinite(pts).all():
            raise ConfigError(
                f"inflation layer: points_xy must be a finite N×2 array of metres, got shape {pts.shape}"
            )
        cells = self.grid.world_to_cells(pts)
        ix, iy = cells[:, 0], cells[:, 1]
        inside = (ix >= 0) & (ix < self.grid.width) & (iy >= 0) & (iy < self.grid.height)
        return self._with_marked(iy[inside], ix[inside])

    def with_cells(self, mask: ArrayLike) -> InflationLayer:
        """A new layer whose grid has the cells where ``mask`` (bool, shaped like the grid) is True marked
        occupied (a region of sensed obstacles); only a window round them is recomputed.

        Raises:
            ConfigError: ``mask`` does not have the grid's shape.
        """
        m = np.asarray(mask, dtype=bool)
        if m.shape != self.obstacles.shape:
            raise ConfigError(f"inflation layer: mask has shape {m.shape}, the grid {self.obstacles.shape}")
        iy, ix = np.nonzero(m)
        return self._with_marked(iy, ix)

    def _with_marked(self, iy: np.ndarray, ix: np.ndarray) -> InflationLayer:
        """The layer with cells (iy, ix) marked occupied: the distances recomputed in a window round the new
        obstacle cells (min of the old and the distance to them), the cost and the lethal zone there."""
        new = self.grid.data[iy, ix] < OCCUPIED
        if not new.any():
            return self
        box = (int(iy.min()), int(ix.min()), int(iy.max()) + 1, int(ix.max()) + 1)
        data = copy_with_window(self.grid.data, box)
        data[iy[new], ix[new]] = OCCUPIED
        grid = self.grid.with_trusted_data(data)
        fresh = ~self.obstacles[iy, ix]
        obstacles = copy_with_window(self.obstacles, box)
        obstacles[iy, ix] = True
        if not fresh.any():  # only unknown cells that were already lethal obstacles
            return InflationLayer(grid, self.params, obstacles, self.dist_m, self.exact_up_to_m, parent=self,
                                  window=box)  # fmt: skip
        ys, xs = iy[fresh], ix[fresh]
        res = self.resolution
        margin = max(self.params.update_margin_m, self.params.radius_m)
        pad = math.ceil(margin / res) + 1
        h, w = obstacles.shape
        y0, y1 = max(0, int(ys.min()) - pad), min(h, int(ys.max()) + pad + 1)
        x0, x1 = max(0, int(xs.min()) - pad), min(w, int(xs.max()) + pad + 1)
        dist = copy_with_window(self.dist_m, (y0, x0, y1, x1))
        inflation_edt.ready()
        near = inflation_edt.marked_distances(y1 - y0, x1 - x0, (ys - y0).astype(np.int64),
                                              (xs - x0).astype(np.int64)) * res  # fmt: skip
        reach = math.ceil(self.params.radius_m / res) + 1
        by0, bx0, by1, bx1 = box
        costs = (max(y0, by0 - reach), max(x0, bx0 - reach), min(y1, by1 + reach), min(x1, bx1 + reach))
        dist[y0:y1, x0:x1] = np.minimum(dist[y0:y1, x0:x1], near)
        whole = (y0, x0, y1, x1) == (0, 0, h, w)
        exact = self.exact_up_to_m if whole else min(self.exact_up_to_m, margin)
        return InflationLayer(grid, self.params, obstacles, dist, exact, parent=self, window=(y0, x0, y1, x1),
                              cost_window=costs)  # fmt: skip

    def changed_boxes(
        self, other: InflationLayer, costs_only: bool = False
    ) -> list[tuple[int, int, int, int]] | None:
        """The windows (y0, x0, y1, x1) outside which this layer and ``other`` are equal (``costs_only``:
        their obstacles, lethal zones and costs): those of the updates between each and their nearest
        common ancestor (`lineage`); None if they have none alive (or an update of unknown extent lies
        between)."""
        mine = self.lineage()
        theirs = other.lineage()
        ids = {id(layer): i for i, layer in enumerate(mine)}
        j = next((j for j, layer in enumerate(theirs) if id(layer) in ids), None)
        if j is None:
            return None
        between = mine[: ids[id(theirs[j])]] + theirs[:j]
        if any(layer.window is None for layer in between):
            return None
        if costs_only:
            return [layer.cost_window for layer in between if layer.cost_window is not None]
        return [layer.window for layer in between if layer.window is not None]

    # ------------------------------------------------------------------ queries (world points)
    def clearance_at(self, xy: ArrayLike) -> FloatArray:
        """Distance (m) from world points to the nearest obstacle cell centre, bilinear in the distance field
        (0 inside an obstacle cell; outside the grid the nearest border cell's value). Compiled
        (`gerona.planning.line_checks`)."""
        from gerona.planning.line_checks import clearance_points

        p = np.ascontiguousarray(np.asarray(xy, dtype=np.float64).reshape(-1, 2))
        out = np.empty(len(p))
        o = self.grid.origin
        clearance_points(self.dist_m, self.obstacles, o.x, o.y, math.cos(o.yaw), math.sin(o.yaw),
                         self.resolution, p, out)  # fmt: skip
        return out

    def cost_at(self, xy: ArrayLike) -> FloatArray:
        """The cost (the cell's value, [0, 1]) at world points; 1 outside the grid."""
        cells = self.grid.world_to_cells(np.asarray(xy, dtype=np.float64).reshape(-1, 2))
        ix, iy = cells[:, 0], cells[:, 1]
        inside = (ix >= 0) & (ix < self.grid.width) & (iy >= 0) & (iy < self.grid.height)
        out = np.ones(len(cells))
        out[inside] = self.cost[iy[inside], ix[inside]]
        return out

    def clearance_gradient(self, xy: ArrayLike) -> FloatArray:
        """(N, 2) world-frame gradient of :meth:`clearance_at` (central differences of half a cell): unit
        length away from the nearest obstacle, shorter on a ridge between two (a corridor's middle)."""
        p = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        h = 0.5 * self.resolution
        o = self.grid.origin
        ex, ey = np.array([math.cos(o.yaw), math.sin(o.yaw)]), np.array([-math.sin(o.yaw), math.cos(o.yaw)])
        stack = np.vstack((p + h * ex, p - h * ex, p + h * ey, p - h * ey))
        d = np.minimum(self.clearance_at(stack), 1e6).reshape(4, -1)
        gu, gv = (d[0] - d[1]) / (2 * h), (d[2] - d[3]) / (2 * h)
        return gu[:, None] * ex + gv[:, None] * ey


#: Layers and distance fields per grid object (grids are immutable); entries go with the grid.
_CACHE: weakref.WeakKeyDictionary[OccupancyGrid, dict[tuple, Any]] = weakref.WeakKeyDictionary()


def inflation_layer(grid: OccupancyGrid, params: InflationParams | None = None) -> InflationLayer:
    """The layer of ``grid`` with ``params``, cached per grid object: the distance transform runs once per
    grid and obstacle rule, the cost once per setting."""
    if not isinstance(grid, OccupancyGrid):
        raise ConfigError(f"inflation layer: grid must be an OccupancyGrid, got {type(grid).__name__}")
    params = params or InflationParams()
    inflation_edt.ready()  # the kernel of the layer's updates, loaded before any update is timed
    per_grid = _CACHE.setdefault(grid, {})
    key = ("layer", params)
    if key not in per_grid:
        dkey = ("dist", params.unknown == "lethal", params.threshold)
        if dkey not in per_grid:
            obstacles = _obstacles(grid, params)
            per_grid[dkey] = (_readonly(obstacles), _readonly(_edt(obstacles, grid.resolution)))
        obstacles, dist = per_grid[dkey]
        per_grid[key] = InflationLayer(grid, params, obstacles, dist)
    return per_grid[key]
