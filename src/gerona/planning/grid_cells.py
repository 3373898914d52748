"""The cells a grid plan searches, per layer and setting: the goal cells of a request, the passable cells and
cost factors of a layer (with the start's and the goal's pads), their flat read-only form for the kept
cost-to-goal field (`gerona.planning.grid_repair`), the landmark heuristic
(`gerona.planning.grid_fields.Landmarks`) of a layer's lineage with its bounds towards a set of cells, and
the reservation of a lineage's first update in the layer pool. Every cache goes with its layer."""

from __future__ import annotations

import math
import weakref
from typing import Any

import numpy as np

from gerona.errors import ConfigError
from gerona.geometry import Pose2D
from gerona.planning.base import GoalMap
from gerona.planning.costmap import _disc_mask, inflate
from gerona.planning.grid import OccupancyGrid
from gerona.planning.grid_fields import Landmarks
from gerona.planning.grid_search import SQRT2, CostFactor, _factor_args
from gerona.planning.inflation import InflationLayer
from gerona.planning.inflation_buffers import copy_with_window, reserve


def octile(dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
    """Octile distance in cells: the exact 8-connected distance on an empty grid (consistent heuristic)."""
    ax, ay = np.abs(dx), np.abs(dy)
    return np.maximum(ax, ay) + (SQRT2 - 1.0) * np.minimum(ax, ay)


#: Landmark heuristics are built for grids of this many cells and more (smaller ones plan fast without)
#: and up to the largest (their fields take 16 bytes per cell and landmark).
LANDMARK_MIN_CELLS = 250_000
LANDMARK_MAX_CELLS = 5_000_000
#: Landmarks per layer: as many as fit in ``LANDMARK_BYTES`` (16 bytes per cell and landmark), within
#: these bounds; each costs two Dijkstras over the map when the layer is first planned on. More landmarks
#: bound more queries tightly (a landmark behind the start, seen from the cells the search crosses, makes
#: the bound exact there): on the warehouse (1.68 M cells) 8 instead of 4 cut the median mid-distance
#: search from 33 k to 13 k expansions.
LANDMARK_MIN_COUNT, LANDMARK_MAX_COUNT = 4, 8
LANDMARK_BYTES = 256 * 2**20


def landmark_count(cells: int) -> int:
    """The number of landmarks of a grid of ``cells`` cells (`LANDMARK_BYTES`)."""
    return max(LANDMARK_MIN_COUNT, min(LANDMARK_MAX_COUNT, LANDMARK_BYTES // (16 * max(cells, 1))))
_LANDMARKS: weakref.WeakKeyDictionary[InflationLayer, dict[tuple, tuple]] = weakref.WeakKeyDictionary()


def _landmarks(layer: InflationLayer, params: Any) -> tuple[np.ndarray, Landmarks] | None:
    """(the passable cells of the landmarks' graph, the `Landmarks`) of the oldest alive layer that
    ``layer`` was updated from (its cells include every passable cell of ``layer`` but pads, its factors
    are no higher), built once per such layer and setting; None for grids outside the size range."""
    n = layer.grid.width * layer.grid.height
    if not LANDMARK_MIN_CELLS <= n <= LANDMARK_MAX_CELLS:
        return None
    root = layer.lineage()[-1]
    per_root = _LANDMARKS.setdefault(root, {})
    key = (params.corner_cutting, params.cost_weight)
    if key not in per_root:
        free = ~np.asarray(root.lethal)
        factor = None
        if params.cost_weight > 0 and float(np.max(root.cost, where=free, initial=0.0)) > 0:
            factor = 1.0 + params.cost_weight * np.asarray(root.cost)
        marks = Landmarks(free, factor, params.corner_cutting, root.resolution, landmark_count(n))
        per_root[key] = (free, marks)
    return per_root[key]


def _alt_bounds(
    marks: tuple[np.ndarray, Landmarks] | None, disc: Any, mask: Any, factor: Any, res: float, to: bool
) -> Any:
    """The landmark bounds (`Landmarks.bounds`) towards the flat cells ``mask`` and their pads, or None."""
    if marks is None:
        return None
    cells, offsets = _entry_cells(marks[0], disc, np.asarray(mask, dtype=np.int64), factor, res)
    return marks[1].bounds(cells, to, offsets)


def _exit_bounds(
    marks: tuple[np.ndarray, Landmarks] | None, disc: Any, start: int, factor: Any, res: float
) -> Any:
    """A function of the start's exits (flat cells, the exact cost of the way from the start to each over
    its pads, `gerona.planning.grid_repair.RepairField.query`) that gives the landmark bounds of the cost
    from the start: towards the exits at those costs (d(start → v) = min over exits e of cost(e) + d(e → v)),
    or where an exit is not a cell of the landmarks' graph (or there is none) the bounds of `_alt_bounds`
    towards the start and its disc; None without landmarks."""
    if marks is None:
        return None
    free = marks[0].reshape(-1)

    def bounds(cells: np.ndarray, costs: np.ndarray) -> Any:
        cells = np.asarray(cells, dtype=np.int64)
        if len(cells) and bool(free[cells].all()):
            return marks[1].bounds(cells, False, np.asarray(costs, dtype=np.float64))
        return _alt_bounds(marks, disc, np.array([start]), factor, res, False)

    return bounds


def _target_bounds(marks: tuple[np.ndarray, Landmarks] | None) -> Any:
    """A function of a flat cell b that gives the landmark bounds of the cost towards b (None where b is not
    a cell of the landmarks' graph); None without landmarks."""
    if marks is None:
        return None
    free = marks[0].reshape(-1)

    def bounds(b: int) -> Any:
        return marks[1].bounds(np.array([b], dtype=np.int64), True) if free[b] else None

    return bounds


def _entry_cells(
    free: np.ndarray,
    disc: tuple[float, float, float] | None,
    cells: np.ndarray,
    factor: CostFactor | None,
    res: float,
) -> tuple[np.ndarray, np.ndarray]:
    """(flat cells, offsets m) for `Landmarks.bounds`: every way between the flat ``cells`` and the
    landmarks' graph (``free``) passes one of them in it, or (through the pads) a cell within a cell and a
    half of the pad disc round them; the offset is a lower bound of the cost between it and ``cells``
    (the octile distance to the nearest one × the smallest factor of the disc's cells)."""
    h, w = free.shape
    ys, xs = np.divmod(cells, w)
    if disc is None:
        keep = free[ys, xs]
        return ys[keep] * w + xs[keep], np.zeros(int(keep.sum()))
    cx, cy, r = disc
    r2 = r + 1.5
    x0, x1 = max(0, math.floor(cx - r2)), min(w, math.ceil(cx + r2) + 1)
    y0, y1 = max(0, math.floor(cy - r2)), min(h, math.ceil(cy + r2) + 1)
    xx, yy = np.meshgrid(np.arange(x0, x1), np.arange(y0, y1))
    near = (xx + 0.5 - cx) ** 2 + (yy + 0.5 - cy) ** 2 <= r2 * r2
    inside = (ys >= y0) & (ys < y1) & (xs >= x0) & (xs < x1)
    near[ys[inside] - y0, xs[inside] - x0] = True
    if not inside.all():  # mask cells beyond the disc's window: themselves, at offset 0
        ey, ex = ys[~inside], xs[~inside]
        keep = free[ey, ex]
        extra = (ey[keep] * w + ex[keep], np.zeros(int(keep.sum())))
    else:
        extra = (np.zeros(0, dtype=np.int64), np.zeros(0))
    fmin = float(factor[y0:y1, x0:x1][near].min()) if factor is not None and near.any() else 1.0
    near &= free[y0:y1, x0:x1]
    ey, ex = yy[near], xx[near]
    off = octile(ex[:, None] - xs[None, :], ey[:, None] - ys[None, :]).min(axis=1) * res * fmin
    return np.concatenate((ey * w + ex, extra[0])), np.concatenate((off, extra[1]))


class _Cells:
    """The passable cells of one request: ``free`` (the layer's non-lethal cells, or the inflated grid's),
    and the pads round the start and the goal (discs, in continuous cell coordinates; lethal cells that
    are not ``obstacles``)."""

    def __init__(self, free: np.ndarray, obstacles: np.ndarray, discs: list) -> None:
        self.free, self.obstacles, self.discs = free, obstacles, [d for d in discs if d is not None]

    def window(self, x0: int, x1: int, y0: int, y1: int) -> np.ndarray:
        out = np.array(self.free[y0:y1, x0:x1])
        for cx, cy, r in self.discs:
            xx, yy = np.meshgrid(np.arange(x0, x1) + 0.5, np.arange(y0, y1) + 0.5)
            out |= ((xx - cx) ** 2 + (yy - cy) ** 2 <= r * r + 1e-9) & ~self.obstacles[y0:y1, x0:x1]
        return out

    def __call__(self, ix: int, iy: int) -> bool:
        return bool(self.window(ix, ix + 1, iy, iy + 1)[0, 0])


def goal_cells(
    request: Any, grid: OccupancyGrid, cells: _Cells, start_cell: tuple[int, int]
) -> tuple[np.ndarray | None, str]:
    """The goal cells of ``request``: for a goal map its mask of the grid, for a pose the flat cells
    (row-major order) within the goal tolerance, looked for in the window round the goal (not the whole
    map); None and why if there is none."""
    goal = request.goal
    if isinstance(goal, GoalMap):
        values = np.asarray(goal.values)
        if values.shape != cells.free.shape:
            raise ConfigError(
                f"grid planner: GoalMap.values has shape {values.shape}, the grid {cells.free.shape}"
            )
        mask = (values >= goal.min_value) & cells.window(0, grid.width, 0, grid.height)
        if goal.min_dist_m > 0:
            yy, xx = np.mgrid[0 : grid.height, 0 : grid.width]
            d = np.hypot(xx - start_cell[0], yy - start_cell[1]) * grid.resolution
            mask &= d >= goal.min_dist_m
        if not mask.any():
            return None, f"no free goal-map cell with value ≥ {goal.min_value:g}"
        return mask, ""
    gix, giy = grid.world_to_cell(goal.x, goal.y)
    tol_cells = request.goal_tolerance_m / grid.resolution
    r = math.ceil(tol_cells) + 1
    x0, x1 = max(0, gix - r), min(grid.width, gix + r + 1)
    y0, y1 = max(0, giy - r), min(grid.height, giy + r + 1)
    found = np.zeros(0, dtype=np.int64)
    if x0 < x1 and y0 < y1:
        lx, ly = grid.origin.to_local(goal.x, goal.y)
        cx, cy = lx / grid.resolution, ly / grid.resolution
        xx, yy = np.meshgrid(np.arange(x0, x1) + 0.5, np.arange(y0, y1) + 0.5)
        near = np.hypot(xx - cx, yy - cy) <= tol_cells
        if x0 <= gix < x1 and y0 <= giy < y1:
            near[giy - y0, gix - x0] = True
        iy, ix = np.nonzero(near & cells.window(x0, x1, y0, y1))
        found = (iy + y0).astype(np.int64) * grid.width + (ix + x0)
    if not len(found):
        where = "outside the map" if not grid.in_bounds(gix, giy) else f"in blocked cell ({gix}, {giy})"
        tol = request.goal_tolerance_m
        return None, f"goal ({goal.x:g}, {goal.y:g}) is {where}, no free cell within {tol:g} m"
    return found, ""


#: The passable cells and cost factors of a layer, per planner setting (the layer is immutable).
_PASSABLE: weakref.WeakKeyDictionary[InflationLayer, dict[tuple, tuple]] = weakref.WeakKeyDictionary()


def _passable(
    layer: InflationLayer, params: Any, grid: OccupancyGrid, keep: list[Pose2D]
) -> tuple[np.ndarray, CostFactor | None, np.ndarray, float]:
    """(free cells, the cost factor or None, obstacle cells, the pad radius in cells) of a request: cached
    per layer and setting, except with ``inflate_m`` (its growth spares the start and the goal)."""
    r_in = layer.params.inscribed_radius_m
    res = grid.resolution
    per_layer = _PASSABLE.setdefault(layer, {})
    key = (params.cost_weight,)
    if key not in per_layer:
        free = _free_cells(layer, key)
        older = (_PASSABLE.get(anc, {}).get(key) for anc in layer.lineage()[1:])
        # costs only rise from a layer to one updated from it: a costed ancestor makes this one costed
        costed = params.cost_weight > 0 and any(e is not None and e[1] is not None for e in older)
        if params.cost_weight > 0 and not costed:
            costed = float(np.max(layer.cost, where=free, initial=0.0)) > 0
        factor = CostFactor(np.asarray(layer.cost), params.cost_weight) if costed else None
        per_layer[key] = (free, factor)
    free, factor = per_layer[key]
    obstacles = np.asarray(layer.obstacles)
    if params.inflate_m > 0:  # the old rule: the lethal zone spared round start and goal, then grown
        blocked = np.array(layer.lethal)
        if r_in > 0:
            blocked &= ~(_disc_mask(grid, keep, r_in + res) & ~layer.obstacles)
        marked = grid.with_data(np.where(blocked, 100, 0))
        free = ~inflate(marked, params.inflate_m, keep_free=keep).occupied_mask()
        return free, factor, np.ones_like(free), 0.0
    return free, factor, obstacles, (r_in + res) / res if r_in > 0 else 0.0


def _free_cells(layer: InflationLayer, key: tuple) -> np.ndarray:
    """The non-lethal cells of ``layer``: where its parent's are known (`_PASSABLE`), a copy of those
    (`gerona.planning.inflation_buffers`: from the pool, restored where it differed) renewed in the
    window where the lethal zones may differ (``cost_window``), not the map inverted anew."""
    lineage = layer.lineage()
    parent = _PASSABLE.get(lineage[1], {}).get(key) if len(lineage) > 1 else None
    if parent is None or layer.cost_window is None:
        return ~np.asarray(layer.lethal)
    y0, x0, y1, x1 = layer.cost_window
    free = copy_with_window(parent[0], layer.cost_window)
    free[y0:y1, x0:x1] = ~layer.lethal[y0:y1, x0:x1]
    return free  # writable, as the root's (the searches' compiled variants take it so)


def _disc_cells(grid: OccupancyGrid, pose: Pose2D, r_cells: float) -> tuple[float, float, float]:
    """(x, y, r) of a disc round ``pose`` in continuous cell coordinates."""
    lx, ly = grid.origin.to_local(pose.x, pose.y)
    return lx / grid.resolution, ly / grid.resolution, r_cells


def _flat_graph(
    layer: InflationLayer, params: Any, free: np.ndarray, obstacles: np.ndarray, factor: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(free, obstacles, cost, (a, b)) of a layer as `RepairField` reads them: flat read-only arrays (cost
    empty without a factor; the factor of a cell is a + b·cost), one set per layer and setting."""
    per_layer = _PASSABLE.setdefault(layer, {})
    key = ("flat", params.cost_weight)
    if key not in per_layer:

        def flat(a: np.ndarray) -> np.ndarray:
            v = np.ascontiguousarray(a).reshape(-1).view()
            v.setflags(write=False)
            return v

        cost, fab = _factor_args(factor)
        per_layer[key] = (flat(free), flat(obstacles), flat(cost), fab)
    return per_layer[key]


def reserve_update(layer: InflationLayer, free: np.ndarray) -> None:
    """Once per lineage of layers (its oldest alive layer), at its first plan on a kept field: the arrays
    of one update of ``layer`` (its grid's data, obstacles, distances, costs, lethal zone and the passable
    cells ``free``) reserved in the layer pool (`gerona.planning.inflation_buffers.reserve`), so that the
    first replan after a sensed obstacle does not page in ≈ 32 MB (the warehouse: ≈ 11 ms) — this plan
    does, once."""
    root = layer.lineage()[-1]
    if root in _RESERVED:
        return
    _RESERVED.add(root)
    arrays = [layer.grid.data, layer.obstacles, layer.dist_m, layer.cost, layer.lethal, free]
    reserve([np.asarray(a) for a in arrays])


#: The lineages (oldest alive layers) whose first update is reserved (`reserve_update`).
_RESERVED: weakref.WeakSet[InflationLayer] = weakref.WeakSet()
