"""Planner ``grid``: optimal 8-connected search on grid cells (the original's ``omni`` / ``2d`` algorithms).

Moves to the 8 neighbours cost 1 (straight) or √2 (diagonal) cells × resolution, times
``1 + cost_weight·cost`` of the cell entered when a cost map is used (original-framework §10.2, table row
"omni, 2d": A*, L2, costs 1/√2 cells, free cells only). ``corner_cutting=False`` (default) lets a diagonal
move pass only when both orthogonal neighbours are free. The lethal zone blocks except for *pads*, its
cells within the inscribed radius + a cell of the start or the goal: a start pad is entered only from the
start or another start pad, a goal pad left only into another goal pad (a robot by a wall can leave and
arrive; `gerona.planning.grid_search`).

How it is fast: the search is compiled (`gerona.planning.grid_search`, numba) and exact — the optimal
cost on any grid, with and without corner cutting — with a consistent heuristic, the largest of

* the octile distance (the exact distance on an empty grid; factors are ≥ 1);
* landmark bounds (ALT, `gerona.planning.grid_fields.Landmarks`): cost fields from and to four landmark
  cells, built once per map (per layer that later layers were updated from) for grids of 250 k to 5 M
  cells — the triangle inequality bounds the cost between any two cells;
* in a replan (below), the cost of the last plan from the same start less a cell's earlier cost to the goal
  while the layer's costs only rose since.

A plan to a goal (a pose; grids up to 5 M cells) searches from the goal to the start and keeps that search
— its cost to the goal of every cell it settled and its open list — per lineage of layers
(`gerona.planning.grid_repair.RepairField`, LPA* rooted at the goal as D* Lite). The next plan to the same
goal on any layer of that lineage (`InflationLayer.with_points` of the map's layer: obstacles marked, or
the marks of an earlier cloud gone) repairs it where the layers differ and goes on from there, from any
start: its work grows with the change and the detour, not with the map, and its cost is a fresh search's.
A replan from the same start after obstacles were only added may instead detour the last way round what
changed (`gerona.planning.grid_detour`): taken when its cost is proven within 1 + ``replan_tolerance`` of
the optimum (``diagnostics["replan_bound"]``), since an exact replan must re-settle every cell within the
detour's slack along the whole way.
Otherwise (inflate_m, goal maps, a start whose pads touch the goal) the search is `grid_search.GridSearch`,
with the cached field of an earlier plan to the goal as heuristic (`FieldHint`) where there is one. The
time budget is checked every 200 000 expansions (``TIMEOUT``); building the landmarks does not count.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time
import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.sparse import csr_matrix

from gerona.core import PlanStatus, make_params
from gerona.errors import ConfigError
from gerona.geometry import Pose2D
from gerona.path import Path, PathSequence
from gerona.planning import grid_fields, grid_repair, grid_search
from gerona.planning.base import GoalMap, Planner, PlanRequest, PlanResult, register_planner
from gerona.planning.cost_options import (
    CostOptions,
    centre_clearance_m,
    clearance_target_m,
    layer_summary,
    request_grid,
    request_layer,
)
from gerona.planning.grid import OccupancyGrid
from gerona.planning.grid_cells import (
    _alt_bounds,
    _Cells,
    _disc_cells,
    _exit_bounds,
    _flat_graph,
    _landmarks,
    _passable,
    _target_bounds,
    goal_cells,
    octile,
    reserve_update,
)
from gerona.planning.grid_fields import Landmarks
from gerona.planning.grid_search import EXHAUSTED, RUNNING, CostFactor, FieldHint, GridSearch
from gerona.planning.inflation import InflationLayer
from gerona.planning.metrics import plan_metrics
from gerona.planning.smoother import SmootherParams, SmoothingTask, drivable_sequence, prune

SQRT2 = math.sqrt(2.0)
#: The 8 moves (dx, dy) in cells; the first four are straight.
MOVES = ((1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (-1, 1), (1, -1), (-1, -1))
_MOVE_LEN = np.array([SQRT2 if dx and dy else 1.0 for dx, dy in MOVES])


@dataclass(frozen=True)
class GridParams(CostOptions):
    """Options of the ``grid`` planner (also accepted per request in ``PlanRequest.options``).

    Attributes:
        corner_cutting: allow a diagonal move between two blocked orthogonal neighbours (default False).
        unknown_is_occupied: unknown cells (−1) block; default False (the original: unknown = free).
        threshold: cell values ≥ this block (default 50, original-framework §10.1 free ≤ 50).
        inflate_m: grow obstacles by this radius (m) first, keeping start and goal free
        (original-framework §10.1). smooth: post-process the cell path into a drivable one
        (`gerona.planning.smoother`: line-of-sight
            pruning, smoothing, checks; default True).
        replan_tolerance: a replan to the same goal from the same start after obstacles were added may be
            a detour of the last way whose cost is proven at most 1 + this × the optimum's
            (`gerona.planning.grid_detour`; default 0.05, in [0, 1]; 0: every replan exact).

    The inherited :class:`~gerona.planning.cost_options.CostOptions` set the cost layer: cells within the
    robot's inscribed radius of an obstacle block (cells round the start and the goal excepted, so that a
    robot next to a wall can leave), and a move costs its length × (1 + ``cost_weight``·cost of the cell
    entered). ``cost_layer=False`` is the plain shortest path on the occupancy (the exact-optimal mode).
    """

    corner_cutting: bool = False
    unknown_is_occupied: bool = False
    threshold: int = 50
    inflate_m: float = 0.0
    smooth: bool = True
    replan_tolerance: float = 0.05

    def __post_init__(self) -> None:
        for name in ("corner_cutting", "unknown_is_occupied", "smooth"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"grid planner: {name} must be true or false, got {getattr(self, name)!r}")
        if not (isinstance(self.threshold, int) and 1 <= self.threshold <= 100):
            raise ConfigError(f"grid planner: threshold must be an integer in 1..100, got {self.threshold!r}")
        v = self.inflate_m
        if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
            raise ConfigError(f"grid planner: inflate_m must be a non-negative number, got {v!r}")
        v = self.replan_tolerance
        if not (isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) and 0 <= v <= 1):
            raise ConfigError(f"grid planner: replan_tolerance must be a number in [0, 1], got {v!r}")
        self._check_cost_options("grid planner")


def build_graph(
    free: np.ndarray,
    *,
    corner_cutting: bool,
    resolution: float = 1.0,
    factor: np.ndarray | None = None,
    potential: np.ndarray | None = None,
) -> csr_matrix:
    """The 8-connected move graph of ``free[iy, ix]``: node iy·W + ix, edges between free cells.

    Edge weight = move length (1 or √2) × ``resolution`` × ``factor`` of the cell entered (if given),
    then − potential(u) + potential(v) (if given; clipped at 0 against rounding).
    """
    h, w = free.shape
    n = h * w
    pad = np.zeros((h + 2, w + 2), dtype=bool)
    pad[1:-1, 1:-1] = free
    fpad = ppad = None
    if factor is not None:
        fpad = np.ones((h + 2, w + 2))
        fpad[1:-1, 1:-1] = factor
    if potential is not None:
        ppad = np.zeros((h + 2, w + 2))
        ppad[1:-1, 1:-1] = potential
    ok = np.empty((h, w, len(MOVES)), dtype=bool)
    target = np.empty((h, w, len(MOVES)), dtype=np.int32)
    weight = np.empty((h, w, len(MOVES)))
    idx = np.arange(n, dtype=np.int32).reshape(h, w)
    # every array is built per move with slices (the cell entered is the shifted view), then gathered once
    for k, (dx, dy) in enumerate(MOVES):
        ys, xs = slice(1 + dy, h + 1 + dy), slice(1 + dx, w + 1 + dx)
        o = pad[ys, xs] & free
        if dx and dy and not corner_cutting:
            o &= pad[ys, 1 : w + 1] & pad[1 : h + 1, xs]
        ok[:, :, k] = o
        target[:, :, k] = idx + (dy * w + dx)
        wk = _MOVE_LEN[k] * resolution
        wk = wk * fpad[ys, xs] if fpad is not None else np.full((h, w), wk)
        if ppad is not None:
            wk = np.maximum(wk - potential + ppad[ys, xs], 0.0)
        weight[:, :, k] = wk
    flat = ok.reshape(-1)
    indptr = np.zeros(n + 1, dtype=np.int32)
    np.cumsum(ok.reshape(n, len(MOVES)).sum(axis=1), out=indptr[1:])
    v = target.reshape(-1)[flat]
    weight = weight.reshape(-1)[flat]
    return csr_matrix((weight, v, indptr), shape=(n, n))


@register_planner
class GridPlanner(Planner):
    """8-connected optimal grid search (see the module doc). Never raises for an unreachable goal."""

    name = "grid"
    Params = GridParams

    def cost_layer(self, request: PlanRequest) -> InflationLayer:
        """The inflation layer ``request`` plans on (cached per grid; ``request.costmap`` if given)."""
        params = self._request_params(request)
        grid = request_grid(request, "grid planner")
        return self._layer(request, grid, params)

    @staticmethod
    def _layer(request: PlanRequest, grid: OccupancyGrid, params: GridParams) -> InflationLayer:
        unknown = params.unknown_is_occupied
        return request_layer(request, grid, params, request.robot, unknown, params.threshold)

    def plan(self, request: PlanRequest) -> PlanResult:
        grid_search.ready()
        grid_repair.ready()
        grid_fields.ready()
        t0, c0 = time.perf_counter(), time.process_time()
        params = self._request_params(request)
        grid = request_grid(request, "grid planner")
        layer = self._layer(request, grid, params)

        def result(status: PlanStatus, reason: str, **kw: Any) -> PlanResult:
            return PlanResult(status, reason=reason, time_s=time.perf_counter() - t0, planner=self.name, **kw)

        q = self._query(request, params, layer, t0)
        if isinstance(q, tuple):
            return result(*q)
        found, cells, diag = self._search(q)
        if found is not None:
            return result(found, diag.pop("reason"), expansions=diag.pop("expansions"))
        expansions = diag.pop("expansions")
        cost = _path_cost(cells, grid.width, grid.resolution, q.factor)
        diag["cost_layer"] = layer_summary(layer, params.cost_weight if q.factor is not None else 0.0)
        if len(cells) < 2:
            return result(
                PlanStatus.SUCCESS, "start cell is a goal cell: nothing to plan", cost=0.0, diagnostics=diag
            )
        xy = _cell_centres(grid, cells)
        raw = PathSequence.single(_polyline(xy, grid.frame))
        t_search = time.process_time() - c0
        seq = self._postprocess(request, params, layer, q.factor, raw, diag)
        t_post = time.process_time() - c0 - t_search
        optimum = None
        if params.report_optimum:
            t1 = time.process_time()
            optimum = optimum_length_m(request, layer)
            diag["time_optimum_s"] = time.process_time() - t1
        goal_yaw = request.goal.yaw if isinstance(request.goal, Pose2D) else None
        diag["metrics"] = plan_metrics(
            seq, layer, raw=raw, start_yaw=request.start.yaw, goal_yaw=goal_yaw, optimum_length_m=optimum,
            time_search_s=t_search, time_postprocess_s=t_post,
        )  # fmt: skip
        return result(
            PlanStatus.SUCCESS,
            f"path of {len(cells)} cells, cost {cost:.3f}",
            path=seq,
            expansions=expansions,
            cost=cost,
            diagnostics=diag,
        )

    def _query(
        self, request: PlanRequest, params: GridParams, layer: InflationLayer, t0: float
    ) -> _Query | tuple[PlanStatus, str]:
        """The cells of ``request`` on ``layer`` (`_Query`), or (INVALID_START / INVALID_GOAL, why)."""
        grid = layer.grid
        goal_pose = request.goal if isinstance(request.goal, Pose2D) else None
        keep = [request.start] + ([goal_pose] if goal_pose is not None else [])
        six, siy = grid.world_to_cell(request.start.x, request.start.y)
        if not grid.in_bounds(six, siy):
            where = f"({request.start.x:g}, {request.start.y:g})"
            return PlanStatus.INVALID_START, f"start {where} is outside the map"
        free, factor, obstacles, pad_r = _passable(layer, params, grid, keep)
        discs = [_disc_cells(grid, p, pad_r) if pad_r > 0 else None for p in keep]
        passable = _Cells(free, obstacles, discs)
        if not passable(six, siy):
            return PlanStatus.INVALID_START, f"start cell ({six}, {siy}) is blocked"
        goals, reason = goal_cells(request, grid, passable, (six, siy))
        if goals is None:
            return PlanStatus.INVALID_GOAL, reason
        return _Query(request, params, layer, free, obstacles, factor, goals, discs, (six, siy),
                      siy * grid.width + six, t0)  # fmt: skip

    @staticmethod
    def _postprocess(
        request: PlanRequest,
        params: GridParams,
        layer: InflationLayer,
        factor: CostFactor | None,
        raw: PathSequence,
        diag: dict[str, Any],
    ) -> PathSequence:
        """The drivable path of the raw cell path (`gerona.planning.smoother.drivable_sequence`; with
        ``smooth`` off, the raw path); the post-processor's notes go into ``diag``."""
        if not params.smooth:
            return PathSequence([_spline_path(seg) for seg in raw])
        task = SmoothingTask(
            layer,
            clearance_target_m(params, request.robot, layer),
            centre_clearance_m=centre_clearance_m(params, request.robot, layer),
            prune=True,
            cost_weight=params.cost_weight if factor is not None else 0.0,
        )
        smoother = SmootherParams(params.smoother_spacing_m, params.smoothing_length_m)
        seq, info = drivable_sequence(raw, task, smoother)
        diag.update(info)
        kept = {id(seg) for seg in raw}  # a segment the post-processor kept raw: as a spline, as ever
        return PathSequence([_spline_path(seg) if id(seg) in kept else seg for seg in seq])

    def _search(self, q: _Query) -> tuple[PlanStatus | None, np.ndarray, dict[str, Any]]:
        """The A* (module doc): (None, the cell nodes of the path, diagnostics) or (a failure status, empty,
        diagnostics with its reason)."""
        t_marks = time.perf_counter()
        marks = _landmarks(q.layer, q.params) if q.params.inflate_m == 0 else None
        q.t0 += time.perf_counter() - t_marks  # building landmarks is not search
        if isinstance(q.request.goal, Pose2D) and q.params.inflate_m == 0:
            kept = self._field_search(q, marks)
            if kept is not None:
                return kept
        search, how, key = self._new_search(q, marks)
        t_prepared = time.perf_counter()
        search.run(0)  # loads (or compiles, once per machine) the kernel for these argument types
        q.t0 += time.perf_counter() - t_prepared  # not search either
        chunks, timeout = _run_chunks(search, q)
        expansions = search.expansions
        if timeout is not None:
            return PlanStatus.TIMEOUT, np.empty(0, np.int64), {"reason": timeout, "expansions": expansions}
        if search.status == EXHAUSTED and (search.reverse or len(search.found_cells) == 0):
            search.release()
            why = "no goal cell is connected to the start cell"
            return PlanStatus.NO_PATH_FOUND, np.empty(0, np.int64), {"reason": why, "expansions": expansions}
        if search.reverse:
            cells = search.path_to(q.start_cell)
            if key is not None:  # settle a margin beyond the path's cost for later plans to this goal
                cost = float(search.g[q.start_cell])
                search.extend(cost * (1.0 + HINT_MARGIN) + HINT_MARGIN_M)
                _store_hint(q.layer, key, search.hint(q.start_xy))
        else:
            w = q.layer.grid.width
            cells = search.path_to(self._choose(q.request.goal, search.found_cells, search.g, w))
        goal = int(cells[-1])
        x0, x1, y0, y1 = search.settled_box()
        if not (search.reverse and key is not None):  # a kept cost-to-goal field holds on to its arrays
            search.release()
        w = q.layer.grid.width
        diag = {"search": how, "rounds": chunks, "window": [x0, x1, y0, y1],
                "goal_cell": [goal % w, goal // w], "cells": len(cells),
                "corner_cutting": q.params.corner_cutting, "expansions": expansions}  # fmt: skip
        return None, cells, diag

    @staticmethod
    def _new_search(
        q: _Query, marks: tuple[np.ndarray, Landmarks] | None
    ) -> tuple[GridSearch, str, tuple | None]:
        """(the `GridSearch` of a query that plans without a kept field, how it searches, the key of its
        cost-to-goal hint or None): A* with the hint of an earlier plan to the goal on this lineage, a
        reverse A* (goal to start), or a Dijkstra to a goal map's cells."""
        grid, res, params = q.layer.grid, q.layer.grid.resolution, q.params
        goals = q.goals
        common: dict[str, Any] = {"res": res, "obstacles": q.obstacles, "factor": q.factor,
                                  "start": q.start_cell, "corner_cutting": params.corner_cutting,
                                  "start_disc": q.discs[0]}  # fmt: skip
        if not isinstance(q.request.goal, Pose2D):
            need = 1
            if q.request.goal.prefer == "value":
                need = min(q.request.goal.min_candidates, len(goals))
            start = np.array([q.start_cell])
            search = GridSearch(q.free, start, target_mask=q.goal_mask, need=need, **common)
            return search, "Dijkstra (goal map)", None
        goal_disc = q.discs[1] if len(q.discs) > 1 else None
        key = (goals.tobytes(), goal_disc, params.corner_cutting, params.cost_weight, params.inflate_m)
        hint = _cached_hint(q.layer, key)
        fields = marks[1].fields if marks is not None else None
        if hint is not None and hint.alt is not None and hint.alt[0] is not fields:
            hint = None  # its bound needs the landmark fields it was made with
        if hint is not None:  # a goal planned to before on this layer or one it was updated from
            how = "A* with the cached cost-to-goal field"
            alt = _alt_bounds(marks, goal_disc, goals, q.factor, res, True)
            search = GridSearch(q.free, np.array([q.start_cell]), goal_disc=goal_disc,
                                target_mask=q.goal_mask, heuristic=_goal_centre(q.request.goal, grid, goals),
                                hint=hint, alt=alt, **common)  # fmt: skip
        else:
            how = "reverse A* (goal to start)"
            alt = _alt_bounds(marks, q.discs[0], np.array([q.start_cell]), q.factor, res, False)
            search = GridSearch(q.free, goals, goal_disc=goal_disc, target=q.start_cell, reverse=True,
                                heuristic=(q.start_xy[0], q.start_xy[1], 0.0), alt=alt, **common)  # fmt: skip
        return search, how + (", landmark heuristic" if alt is not None else ""), key

    @staticmethod
    def _field_search(
        q: _Query, marks: tuple[np.ndarray, Landmarks] | None
    ) -> tuple[PlanStatus | None, np.ndarray, dict[str, Any]] | None:
        """The search on the goal's kept cost-to-goal field (`gerona.planning.grid_repair.field_search`);
        None where it does not apply (the caller searches without it)."""
        params = q.params
        graph = _flat_graph(q.layer, params, q.free, q.obstacles, q.factor)
        if q.layer.grid.width * q.layer.grid.height <= grid_repair.FIELD_MAX_CELLS:
            reserve_update(q.layer, q.free)
        res = q.layer.grid.resolution
        alt = _exit_bounds(marks, q.discs[0], q.start_cell, q.factor, res)
        out = grid_repair.field_search(q.layer, graph, q.goals, q.discs, q.start_cell, alt,
                                       params.corner_cutting, params.cost_weight, q.late,
                                       SEARCH_CHUNK, params.replan_tolerance,
                                       _target_bounds(marks))  # fmt: skip
        if out is None:
            return None
        status, cells, diag = out
        if status is PlanStatus.TIMEOUT:
            why = f"time budget {q.request.time_budget_s:g} s exhausted after {diag['expansions']} expansions"
            return PlanStatus.TIMEOUT, cells, {"reason": why, "expansions": diag["expansions"]}
        if status is PlanStatus.NO_PATH_FOUND:
            why = "no goal cell is connected to the start cell"
            return PlanStatus.NO_PATH_FOUND, cells, {"reason": why, "expansions": diag["expansions"]}
        diag["corner_cutting"] = params.corner_cutting
        return None, cells, diag

    # ------------------------------------------------------------------ helpers
    def _request_params(self, request: PlanRequest) -> GridParams:
        if not request.options:
            return self.params
        merged = {**dataclasses.asdict(self.params), **request.options}
        return make_params(GridParams, merged)

    @staticmethod
    def _choose(goal: Any, found: np.ndarray, dist: np.ndarray, width: int) -> int:
        """The goal cell among ``found`` (in the order they were settled, the cheapest first): the first, or
        for a GoalMap preferring "value" the most valued of them (the ``min_candidates`` cheapest)."""
        if isinstance(goal, GoalMap) and goal.prefer == "value":
            best = found[: goal.min_candidates]
            values = np.asarray(goal.values)[best // width, best % width]
            return int(best[int(np.argmax(values))])
        return int(found[0])


@dataclass
class _Query:
    """One request's cells on its layer: the passable cells, obstacles and cost factor (`_passable`), the
    goal cells (``goal_cells``: a goal map's mask, or a goal pose's flat cells), the pads' discs (start,
    goal), the start cell ((x, y) and flat), and ``t0``, when the time budget started (moved on by what
    does not count as search)."""

    request: PlanRequest
    params: GridParams
    layer: InflationLayer
    free: np.ndarray
    obstacles: np.ndarray
    factor: CostFactor | None
    goal_cells: np.ndarray
    discs: list[tuple[float, float, float] | None]
    start_xy: tuple[int, int]
    start_cell: int
    t0: float

    @functools.cached_property
    def goal_mask(self) -> np.ndarray:
        """The goal cells as a mask of the grid (built only for the searches that read one)."""
        if self.goal_cells.dtype == np.bool_:
            return self.goal_cells
        mask = np.zeros(self.free.shape, dtype=bool)
        mask.reshape(-1)[self.goal_cells] = True
        return mask

    @functools.cached_property
    def goals(self) -> np.ndarray:
        """The flat goal cells in row-major order."""
        if self.goal_cells.dtype == np.bool_:
            return np.flatnonzero(self.goal_cells.reshape(-1))
        return self.goal_cells

    def late(self) -> bool:
        """The time budget is spent."""
        return time.perf_counter() - self.t0 > self.request.time_budget_s


def _run_chunks(search: GridSearch, q: _Query) -> tuple[int, str | None]:
    """Run ``search`` in chunks of `SEARCH_CHUNK` expansions until it ends or the budget is spent: (chunks,
    None) or (chunks, why it timed out; the search released)."""
    chunks = 0
    while True:
        if q.late():
            n = search.expansions
            search.release()
            return chunks, f"time budget {q.request.time_budget_s:g} s exhausted after {n} expansions"
        chunks += 1
        if search.run(SEARCH_CHUNK) != RUNNING:
            return chunks, None


def _cell_centres(grid: OccupancyGrid, cells: np.ndarray) -> np.ndarray:
    """(N, 2) world points of the centres of flat ``cells``."""
    return grid.cells_to_world(cells % grid.width, cells // grid.width)


def _polyline(xy: np.ndarray, frame: str) -> Path:
    """The raw cell path as a polyline (chord headings, no curvature): the post-processor reads its points
    and the metrics its length and clearance; a `Path` would fit a spline through every cell (≈ 1 ms for
    a thousand cells). Consecutive cell centres are distinct, so its arc length rises strictly."""
    d = np.diff(xy, axis=0)
    s = np.concatenate(([0.0], np.cumsum(np.hypot(d[:, 0], d[:, 1]))))
    chord = np.arctan2(d[:, 1], d[:, 0])
    turn = np.diff(chord)
    turn -= 2.0 * math.pi * np.round(turn / (2.0 * math.pi))  # unwrapped (a cell path never turns back)
    theta = np.concatenate((chord[:1], chord[0] + np.cumsum(turn)))
    theta = np.append(theta, theta[-1])
    return Path.from_trusted_arrays(xy, s, theta, np.zeros(len(xy)), forward=True, frame=frame)


def _spline_path(seg: Path) -> Path:
    """The raw polyline ``seg`` as a path that is output (the spline through its points, `Path`)."""
    return Path(np.asarray(seg.xy), forward=seg.forward, frame=seg.frame)


#: A reverse search may go on past the start until f exceeds its cost × (1 + this) + HINT_MARGIN_M, so that
#: the cells of ways that cost up to that much more keep their exact cost to the goal for later plans to
#: it (measured on the warehouse: 5 % + 1 m doubles the first plan's search and gains little on replans
#: after an obstacle on the path, whose detours leave that band anyway; so none).
HINT_MARGIN = 0.0
HINT_MARGIN_M = 0.0
#: Expansions between two checks of the time budget (≈ 0.1 s).
SEARCH_CHUNK = 200_000
#: Cost-to-goal fields of finished reverse searches, per layer (one goal each); entries go with the layer.
_HINTS: weakref.WeakKeyDictionary[InflationLayer, tuple[tuple, FieldHint]] = weakref.WeakKeyDictionary()


_READY: list[bool] = []


def ready() -> None:
    """Load every compiled kernel a grid plan reaches once per process: `grid_search.ready`,
    `grid_repair.ready`, `gerona.planning.grid_fields.ready` and the post-processor's (the line checks of
    `gerona.planning.smoother`, its clearance queries), the latter through two plans on a 12 × 12 grid (with
    the cost layer and a robot's lethal zone, and on the plain occupancy)."""
    grid_search.ready()
    grid_repair.ready()
    grid_fields.ready()
    if _READY:
        return
    data = np.zeros((12, 12), dtype=np.int8)
    data[0, :] = 100
    grid = OccupancyGrid(data, 0.1)
    for options in ({"inscribed_radius_m": 0.05}, {"cost_layer": False}):
        req = PlanRequest(Pose2D(0.35, 0.45, 0.0), Pose2D(0.85, 0.95, 0.0), grid=grid, options=options)
        GridPlanner().plan(req)
    _READY.append(True)


def clear_caches() -> None:
    """Forget the kept cost-to-goal fields and hints (the next plan to every goal starts from nothing)."""
    grid_repair.clear_fields()
    _HINTS.clear()


def _cached_hint(layer: InflationLayer, key: tuple) -> FieldHint | None:
    """The field of a search to the same goal (``key``) on ``layer`` or a layer it was updated from by
    marking obstacles (`InflationLayer.with_points`: costs only rise, so the old costs to the goal are
    lower bounds)."""
    for anc in layer.lineage():
        entry = _HINTS.get(anc)
        if entry is not None and entry[0] == key:
            return entry[1]
    return None


def _store_hint(layer: InflationLayer, key: tuple, hint: FieldHint) -> None:
    _HINTS[layer] = (key, hint)


def _goal_centre(goal: Pose2D, grid: OccupancyGrid, goals: np.ndarray) -> tuple[float, float, float]:
    """(x, y, slack) of the octile heuristic towards the goal cells: the goal's cell and the largest octile
    distance from it to a goal cell."""
    gx, gy = grid.world_to_cell(goal.x, goal.y)
    slack = float(octile(goals % grid.width - gx, goals // grid.width - gy).max())
    return float(gx), float(gy), slack


def _path_cost(cells: np.ndarray, width: int, res: float, factor: CostFactor | None) -> float:
    """The path's cost with the true move weights (m, × cost factor): recomputed, free of the potential."""
    if len(cells) < 2:
        return 0.0
    ix, iy = cells % width, cells // width
    step = np.where((np.diff(ix) != 0) & (np.diff(iy) != 0), SQRT2, 1.0) * res
    if factor is not None:
        step = step * factor[iy[1:], ix[1:]]
    return float(step.sum())


def optimum_length_m(request: PlanRequest, layer: InflationLayer) -> float:
    """The grid optimum's length with the lethal zone of ``layer`` and no cost, pulled taut by line of sight
    (`gerona.planning.smoother.prune`): the reference of ``length_ratio`` (inf if there is no such path)."""
    req = dataclasses.replace(
        request, costmap=layer, options={"cost_weight": 0.0, "smooth": False, "report_optimum": False}
    )
    res = GridPlanner().plan(req)
    if not res.ok or res.path is None:
        return math.inf if not res.ok else 0.0
    xy = np.vstack([np.asarray(seg.xy) for seg in res.path])
    taut = prune(xy, layer, float(layer.clearance_at(xy).min()), 0.0)
    return float(np.hypot(*np.diff(taut, axis=0).T).sum())
