"""Planner ``grid``: optimal costs on the benchmark grid, agreement with a plain Dijkstra, statuses."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest

from datafiles import data
from gerona.core import PlanStatus
from gerona.errors import ConfigError
from gerona.geometry import Pose2D
from gerona.planning import GoalMap, PlanRequest
from gerona.planning.grid import OccupancyGrid
from gerona.planning.grid_astar import GridPlanner, build_graph

SQRT2 = math.sqrt(2.0)
#: The plain shortest-path mode: no cost layer (a point robot on the occupancy), the raw cell path.
PLAIN = {"cost_layer": False, "smooth": False}



def plain_dijkstra(
    free: np.ndarray, start: tuple[int, int], goal: tuple[int, int], corner_cutting: bool
) -> float:
    """Reference: textbook Dijkstra with a binary heap on free[iy, ix]; cost in cells (inf if none)."""
    h, w = free.shape
    dist = {start: 0.0}
    heap = [(0.0, start)]
    done: set[tuple[int, int]] = set()
    while heap:
        d, (x, y) = heapq.heappop(heap)
        if (x, y) in done:
            continue
        done.add((x, y))
        if (x, y) == goal:
            return d
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                nx, ny = x + dx, y + dy
                if (dx, dy) == (0, 0) or not (0 <= nx < w and 0 <= ny < h) or not free[ny, nx]:
                    continue
                if dx and dy and not corner_cutting and not (free[y, nx] and free[ny, x]):
                    continue
                nd = d + (SQRT2 if dx and dy else 1.0)
                if nd < dist.get((nx, ny), math.inf):
                    dist[(nx, ny)] = nd
                    heapq.heappush(heap, (nd, (nx, ny)))
    return math.inf


def request(grid: OccupancyGrid, start: tuple[float, float], goal: tuple[float, float], **kw) -> PlanRequest:
    return PlanRequest(Pose2D(*start, 0.0), Pose2D(*goal, 0.0), grid=grid, **kw)


@pytest.fixture(scope="module")
def bench_grid() -> OccupancyGrid:
    occ = np.load(data("benchmarks/grid500_seed0.npy"))  # occ[ix, iy]
    return OccupancyGrid.from_array(occ, 1.0, xy_indexing=True)


@pytest.mark.parametrize(("corner_cutting", "optimum"), [(True, 713.225), (False, 777.075)])
def test_benchmark_grid_optimal_cost(
    bench_grid: OccupancyGrid, corner_cutting: bool, optimum: float
) -> None:
    planner = GridPlanner({"corner_cutting": corner_cutting, **PLAIN})
    req = request(bench_grid, (5.5, 5.5), (494.5, 494.5))
    res = planner.plan(req)  # its time: benchmarks/planning.py
    assert res.status is PlanStatus.SUCCESS, res.reason
    assert res.cost == pytest.approx(optimum, abs=1e-3)
    assert res.length_m == pytest.approx(optimum, abs=1e-3)  # unit costs: length = cost
    seg = res.path[0]
    assert seg.forward and tuple(seg.xy[0]) == (5.5, 5.5) and tuple(seg.xy[-1]) == (494.5, 494.5)
    # every step is a legal move between free cells
    cells = np.floor(np.asarray(seg.xy)).astype(int)
    assert not bench_grid.occupied_mask()[cells[:, 1], cells[:, 0]].any()
    steps = np.abs(np.diff(cells, axis=0))
    assert steps.max() == 1 and (steps.sum(axis=1) >= 1).all()


@pytest.mark.parametrize("seed", range(12))
def test_agrees_with_plain_dijkstra_on_random_maps(seed: int) -> None:
    rng = np.random.default_rng(seed)
    h, w = rng.integers(5, 26, size=2)
    free = rng.random((h, w)) > rng.uniform(0.1, 0.45)
    start = (int(rng.integers(w)), int(rng.integers(h)))
    goal = (int(rng.integers(w)), int(rng.integers(h)))
    free[start[1], start[0]] = free[goal[1], goal[0]] = True
    res_m = 0.25
    grid = OccupancyGrid.from_array(~free, res_m, Pose2D(-1.0, 2.0, 0.0))
    for cc in (True, False):
        ref = plain_dijkstra(free, start, goal, cc)
        s = grid.cell_to_world(*start)
        g = grid.cell_to_world(*goal)
        out = GridPlanner({"corner_cutting": cc, **PLAIN}).plan(request(grid, s, g, goal_tolerance_m=0.01))
        if math.isinf(ref):
            assert out.status is PlanStatus.NO_PATH_FOUND, out.reason
        elif start == goal:
            assert out.status is PlanStatus.SUCCESS and out.cost == 0.0
        else:
            assert out.status is PlanStatus.SUCCESS, out.reason
            assert out.cost == pytest.approx(ref * res_m, abs=1e-9)
            assert out.length_m == pytest.approx(out.cost, abs=1e-9)


def test_corner_cutting_rule() -> None:
    # two blocked cells touching at a corner: the diagonal between them is the only way
    occ = np.zeros((2, 2), dtype=bool)
    occ[0, 1] = occ[1, 0] = True
    grid = OccupancyGrid.from_array(occ, 1.0)
    req = request(grid, (0.5, 0.5), (1.5, 1.5))
    assert GridPlanner({"corner_cutting": True, **PLAIN}).plan(req).cost == pytest.approx(SQRT2)
    assert GridPlanner(PLAIN).plan(req).status is PlanStatus.NO_PATH_FOUND


def test_invalid_start_and_goal() -> None:
    occ = np.zeros((10, 10), dtype=bool)
    occ[5, 5] = True
    grid = OccupancyGrid.from_array(occ, 1.0)
    p = GridPlanner()
    assert p.plan(request(grid, (-1.0, 2.0), (2.5, 2.5))).status is PlanStatus.INVALID_START
    assert p.plan(request(grid, (5.5, 5.5), (2.5, 2.5))).status is PlanStatus.INVALID_START
    bad = p.plan(request(grid, (1.5, 1.5), (5.5, 5.5)))
    assert bad.status is PlanStatus.INVALID_GOAL and "blocked" in bad.reason
    assert p.plan(request(grid, (1.5, 1.5), (20.0, 2.0))).status is PlanStatus.INVALID_GOAL
    # with a tolerance reaching a free neighbour the blocked goal cell is fine
    near = p.plan(request(grid, (1.5, 1.5), (5.5, 5.5), goal_tolerance_m=1.0))
    assert near.ok and near.path is not None
    end = near.path.end_pose()
    assert math.hypot(end.x - 5.5, end.y - 5.5) <= 1.0


def test_unknown_cells_option() -> None:
    data_ = np.zeros((3, 7), dtype=np.int8)
    data_[:, 3] = -1
    grid = OccupancyGrid(data_, 1.0)
    req = request(grid, (0.5, 1.5), (6.5, 1.5))
    assert GridPlanner().plan(req).ok
    blocked = GridPlanner({"unknown_is_occupied": True}).plan(req)
    assert blocked.status is PlanStatus.NO_PATH_FOUND


def test_timeout_is_honoured(bench_grid: OccupancyGrid) -> None:
    res = GridPlanner().plan(request(bench_grid, (5.5, 5.5), (494.5, 494.5), time_budget_s=1e-6))
    assert res.status is PlanStatus.TIMEOUT and res.path is None and "budget" in res.reason


def test_goal_map_nearest_and_value() -> None:
    grid = OccupancyGrid.from_array(np.zeros((10, 20), dtype=bool), 1.0)
    values = np.zeros((10, 20))
    values[5, 3] = 100  # 3 cells from the start
    values[5, 15] = 120  # farther but more valued
    req = PlanRequest(Pose2D(0.5, 5.5), GoalMap(values), grid=grid)
    near = GridPlanner().plan(req)
    assert near.ok and near.diagnostics["goal_cell"] == [3, 5]
    val = GridPlanner().plan(PlanRequest(Pose2D(0.5, 5.5), GoalMap(values, prefer="value"), grid=grid))
    assert val.diagnostics["goal_cell"] == [15, 5]
    far = PlanRequest(Pose2D(0.5, 5.5), GoalMap(values, min_dist_m=5.0), grid=grid)
    assert GridPlanner().plan(far).diagnostics["goal_cell"] == [15, 5]
    none = PlanRequest(Pose2D(0.5, 5.5), GoalMap(values, min_value=200), grid=grid)
    assert GridPlanner().plan(none).status is PlanStatus.INVALID_GOAL


def test_cost_weight_keeps_away_from_obstacles() -> None:
    occ = np.zeros((21, 41), dtype=bool)
    occ[10, 15:26] = True  # a wall segment in the middle, the straight line grazes it
    grid = OccupancyGrid.from_array(occ, 0.1)
    req = request(grid, (0.55, 1.15), (3.95, 1.15))
    plain = GridPlanner(PLAIN).plan(req)
    weighted = GridPlanner({"cost_weight": 5.0, "cost_scaling_factor": 3.3, "smooth": False}).plan(req)
    assert plain.ok and weighted.ok
    from gerona.planning.costmap import distance_field

    d = distance_field(grid)

    def clearance(res) -> float:
        cells = grid.world_to_cells(np.asarray(res.path[0].xy))
        return float(d[cells[:, 1], cells[:, 0]].min())

    assert clearance(weighted) > clearance(plain)
    assert weighted.cost > weighted.length_m  # the weighted cost includes the penalty


def test_inflation_and_smoothing_options() -> None:
    occ = np.zeros((30, 30), dtype=bool)
    occ[10:20, 14:16] = True
    grid = OccupancyGrid.from_array(occ, 0.1)
    req = request(grid, (0.55, 1.55), (2.95, 1.55))
    plain = GridPlanner(PLAIN).plan(req)
    grown = GridPlanner({"inflate_m": 0.3, **PLAIN}).plan(req)
    assert grown.ok and grown.cost > plain.cost
    smooth = GridPlanner({"smooth": True, "cost_layer": False}).plan(req)
    assert smooth.ok and len(smooth.path) == 1
    cells = grid.world_to_cells(np.asarray(smooth.path[0].xy))
    assert not occ[cells[:, 1], cells[:, 0]].any()
    assert smooth.length_m <= plain.length_m + 1e-9


def test_request_options_are_validated() -> None:
    grid = OccupancyGrid.from_array(np.zeros((3, 3), dtype=bool), 1.0)
    with pytest.raises(ConfigError, match="unknown parameter"):
        GridPlanner().plan(request(grid, (0.5, 0.5), (2.5, 2.5), options={"diagonal": True}))
    with pytest.raises(ConfigError, match="corner_cutting"):
        GridPlanner({"corner_cutting": "yes"})
    res = GridPlanner().plan(request(grid, (0.5, 0.5), (2.5, 2.5), options={"corner_cutting": True}))
    assert res.ok and res.diagnostics["corner_cutting"] is True
    with pytest.raises(ConfigError, match=r"request\.grid"):
        GridPlanner().plan(PlanRequest(Pose2D(), Pose2D(1.0, 1.0)))


def test_rotated_origin_returns_world_points() -> None:
    grid = OccupancyGrid.from_array(np.zeros((5, 5), dtype=bool), 0.5, Pose2D(1.0, 1.0, math.pi / 2))
    s, g = grid.cell_to_world(0, 0), grid.cell_to_world(4, 0)
    res = GridPlanner(PLAIN).plan(request(grid, s, g))
    assert res.ok and res.cost == pytest.approx(2.0)
    np.testing.assert_allclose(res.path[0].xy[-1], g)
    np.testing.assert_allclose(res.path[0].xy[0], s)


def test_build_graph_edges() -> None:
    free = np.ones((2, 2), dtype=bool)
    g = build_graph(free, corner_cutting=False)
    assert g.nnz == 12  # 4 straight pairs and 2 diagonal pairs, both directions
    assert sorted(set(np.round(g.data, 6))) == [1.0, round(SQRT2, 6)]


def test_registered_under_grid() -> None:
    from gerona.planning.base import _PLANNERS

    assert _PLANNERS["grid"] is GridPlanner


@pytest.mark.parametrize("seed", range(4))
def test_windowed_rounds_stay_exact(seed: int) -> None:
    """Short queries on a big map search a window; the cost equals an unrestricted Dijkstra's."""
    from scipy.sparse.csgraph import dijkstra

    rng = np.random.default_rng(100 + seed)
    free = rng.random((300, 300)) > 0.3
    s = (int(rng.integers(100, 200)), int(rng.integers(100, 200)))
    g = (s[0] + int(rng.integers(-40, 40)), s[1] + int(rng.integers(-40, 40)))
    free[s[1], s[0]] = free[g[1], g[0]] = True
    grid = OccupancyGrid.from_array(~free, 0.5)
    for cc in (True, False):
        dist = dijkstra(build_graph(free, corner_cutting=cc, resolution=0.5), indices=s[1] * 300 + s[0])
        ref = dist[g[1] * 300 + g[0]]
        res = GridPlanner({"corner_cutting": cc, **PLAIN}).plan(
            request(grid, grid.cell_to_world(*s), grid.cell_to_world(*g), goal_tolerance_m=0.01)
        )
        if math.isinf(ref):
            assert res.status is PlanStatus.NO_PATH_FOUND
            continue
        assert res.ok and res.cost == pytest.approx(ref, abs=1e-9)
        x0, x1, y0, y1 = res.diagnostics["window"]
        assert (x1 - x0) * (y1 - y0) < 300 * 300  # the search did not need the whole map


def test_a_raw_path_that_is_output_is_the_spline_through_its_cells() -> None:
    """The search hands the post-processor its cell path as a polyline (no spline through every cell);
    where the raw path is the output (``smooth`` off) it is the `Path` of those points, curvature and all,
    and the figures of the raw plan are the same as from that path."""
    from gerona.path import Path
    from gerona.planning.metrics import path_metrics

    occ = np.zeros((30, 40), dtype=bool)
    occ[5:25, 20] = True
    grid = OccupancyGrid.from_array(occ, 0.1)
    req = PlanRequest(Pose2D(0.5, 1.5, 0.0), Pose2D(3.5, 1.2, 0.0), grid=grid, goal_tolerance_m=0.05)
    raw = GridPlanner({"smooth": False}).plan(req)
    seg = raw.path[0]
    ref = Path(np.asarray(seg.xy))
    np.testing.assert_allclose(seg.kappa, ref.kappa)
    np.testing.assert_allclose(seg.theta, ref.theta)
    assert np.abs(np.asarray(seg.kappa)).max() > 0.1  # it turns round the wall's end
    smooth = GridPlanner().plan(req)
    m = smooth.diagnostics["metrics"]
    ref_m = path_metrics(raw.path, GridPlanner().cost_layer(req))
    assert m["raw_length_m"] == pytest.approx(ref_m["length_m"])
    assert m["raw_min_clearance_m"] == pytest.approx(ref_m["min_clearance_m"])


def test_cells_to_world_is_cell_to_world_for_many_cells_on_a_rotated_origin() -> None:
    from gerona.geometry import Pose2D

    grid = OccupancyGrid(np.zeros((4, 5), dtype=np.int8), 0.1, origin=Pose2D(1.0, -2.0, 0.7))
    ix, iy = np.array([0, 3, 4]), np.array([0, 2, 3])
    xy = grid.cells_to_world(ix, iy)
    assert xy.shape == (3, 2)
    for k in range(3):
        assert xy[k] == pytest.approx(grid.cell_to_world(int(ix[k]), int(iy[k])))
    assert np.array_equal(grid.world_to_cells(xy), np.column_stack((ix, iy)))
