"""The compiled grid searches: exact costs with landmark heuristics and cached cost-to-goal fields, the
window update of the cost layer, the compiled line checks, the bounded 2-D field of the kinematic planner."""

from __future__ import annotations

import dataclasses
import heapq
import math
from pathlib import Path

import numpy as np
import pytest

from gerona.core import PlanStatus
from gerona.geometry import Pose2D
from gerona.navigation.plan import planner_function
from gerona.planning import PlanRequest, grid_cells
from gerona.planning import grid_astar as ga
from gerona.planning.grid import OccupancyGrid
from gerona.planning.grid_astar import GridPlanner
from gerona.planning.heuristics import distance_graph, goal_distance_field
from gerona.planning.inflation import InflationLayer, InflationParams
from gerona.planning.line_checks import line_clearance_cost

SQRT2 = math.sqrt(2.0)
#: Cost layer without pads (inscribed radius 0) but with costs: the weighted exact problem.
COSTED = {"inscribed_radius_m": 0.0, "inflation_radius_m": 1.0, "cost_weight": 2.0, "smooth": False}


def weighted_dijkstra(
    free: np.ndarray, factor: np.ndarray, s: tuple[int, int], goals: set, cc: bool
) -> float:
    """Reference: textbook Dijkstra, a move costs its length (cells) × the factor of the cell entered."""
    h, w = free.shape
    dist = {s: 0.0}
    heap = [(0.0, s)]
    done: set = set()
    while heap:
        d, (x, y) = heapq.heappop(heap)
        if (x, y) in done:
            continue
        done.add((x, y))
        if (x, y) in goals:
            return d
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                nx, ny = x + dx, y + dy
                if (dx, dy) == (0, 0) or not (0 <= nx < w and 0 <= ny < h) or not free[ny, nx]:
                    continue
                if dx and dy and not cc and not (free[y, nx] and free[ny, x]):
                    continue
                nd = d + (SQRT2 if dx and dy else 1.0) * factor[ny, nx]
                if nd < dist.get((nx, ny), math.inf):
                    dist[(nx, ny)] = nd
                    heapq.heappush(heap, (nd, (nx, ny)))
    return math.inf


@pytest.fixture
def landmarks_everywhere(monkeypatch: pytest.MonkeyPatch) -> None:
    """Landmark heuristics on grids of any size (they are built for large maps only by default)."""
    monkeypatch.setattr(grid_cells, "LANDMARK_MIN_CELLS", 0)


def random_case(seed: int) -> tuple[OccupancyGrid, tuple[int, int], tuple[int, int]]:
    rng = np.random.default_rng(seed)
    h, w = (int(v) for v in rng.integers(12, 40, size=2))
    occ = rng.random((h, w)) < rng.uniform(0.1, 0.35)
    s = (int(rng.integers(w)), int(rng.integers(h)))
    g = (int(rng.integers(w)), int(rng.integers(h)))
    occ[s[1], s[0]] = occ[g[1], g[0]] = False
    return OccupancyGrid.from_array(occ, 0.2), s, g


@pytest.mark.parametrize("seed", range(10))
def test_weighted_costs_are_exact_with_landmarks(seed: int, landmarks_everywhere: None) -> None:
    """With the cost layer's factors and the landmark heuristic (and without it), the cost is a textbook
    Dijkstra's on the same graph."""
    grid, s, g = random_case(seed)
    for cc in (True, False):
        planner = GridPlanner({**COSTED, "corner_cutting": cc})
        req = PlanRequest(Pose2D(*grid.cell_to_world(*s)), Pose2D(*grid.cell_to_world(*g)), grid=grid,
                          goal_tolerance_m=0.01)  # fmt: skip
        layer = planner.cost_layer(req)
        free = ~np.asarray(layer.lethal)
        ref = weighted_dijkstra(free, 1.0 + 2.0 * np.asarray(layer.cost), s, {g}, cc) * grid.resolution
        res = planner.plan(req)
        if math.isinf(ref):
            assert res.status is PlanStatus.NO_PATH_FOUND, res.reason
            continue
        assert res.ok, res.reason
        assert res.cost == pytest.approx(ref, abs=1e-9)
        if s != g:
            assert "landmark" in res.diagnostics["search"]


@pytest.mark.parametrize("seed", range(8))
def test_replan_on_a_marked_layer_is_exact_and_reuses_the_field(
    seed: int, landmarks_everywhere: None
) -> None:
    """After obstacles are marked into the layer, a plan to the same goal starts from the cached
    cost-to-goal field and costs what a plan from nothing on the same map costs (a fresh layer)."""
    grid, s, g = random_case(100 + seed)
    rng = np.random.default_rng(seed)
    planner = GridPlanner({**COSTED, "inscribed_radius_m": 0.3})  # pads round start and goal too
    start, goal = Pose2D(*grid.cell_to_world(*s)), Pose2D(*grid.cell_to_world(*g))
    req = PlanRequest(start, goal, grid=grid, goal_tolerance_m=0.01)
    first = planner.plan(req)
    if not first.ok or first.path is None or len(first.path[0].xy) < 5:
        return
    xy = np.asarray(first.path[0].xy)
    pts = xy[len(xy) // 2] + rng.normal(0.0, 0.2, size=(6, 2))
    marked = planner.cost_layer(req).with_points(pts)
    again = planner.plan(dataclasses.replace(req, costmap=marked))
    fresh_layer = InflationLayer.build(marked.grid, marked.params)
    fresh_planner = GridPlanner({**COSTED, "inscribed_radius_m": 0.3})
    fresh = fresh_planner.plan(dataclasses.replace(req, costmap=fresh_layer))
    assert again.status == fresh.status
    assert "cached cost-to-goal field" in again.diagnostics.get("search", "") or not again.ok
    if fresh.ok:
        assert again.cost == pytest.approx(fresh.cost, abs=1e-9)
        assert again.cost >= first.cost - 1e-9  # marking only raises costs


def test_unchanged_replan_follows_the_path() -> None:
    """A second plan to the same goal on the same layer has the exact cost to the goal of every cell on
    its way: it expands little more than the path (ties of open space go to the deeper cell)."""
    rng = np.random.default_rng(11)
    grid = OccupancyGrid.from_array(rng.random((80, 120)) < 0.03, 0.05)
    req = PlanRequest(Pose2D(0.33, 0.33), Pose2D(5.7, 3.7), grid=grid, options={"smooth": False},
                      robot=None)  # fmt: skip
    planner = GridPlanner(COSTED)
    first = planner.plan(req)
    again = planner.plan(req)
    assert first.ok and again.cost == pytest.approx(first.cost, abs=1e-9)
    assert again.expansions <= 2 * again.diagnostics["cells"] < first.expansions


def test_layer_window_update_matches_a_rebuild_and_keeps_its_lineage() -> None:
    rng = np.random.default_rng(3)
    occ = rng.random((120, 90)) < 0.05
    grid = OccupancyGrid.from_array(occ, 0.05)
    params = InflationParams(inscribed_radius_m=0.2, unknown="lethal")
    base = InflationLayer.build(grid, params)
    pts = rng.uniform(1.0, 3.0, size=(15, 2))
    new = base.with_points(pts)
    full = InflationLayer.build(new.grid, params)
    np.testing.assert_allclose(new.dist_m, np.minimum(full.dist_m, new.exact_up_to_m), atol=1e-12)
    np.testing.assert_array_equal(new.cost, full.cost)
    np.testing.assert_array_equal(new.lethal, full.lethal)
    assert new.lineage() == [new, base] and base.lineage() == [base]
    assert new.with_points(pts) is new  # nothing new to mark


def test_line_checks_match_the_layer_queries() -> None:
    rng = np.random.default_rng(5)
    occ = rng.random((60, 70)) < 0.08
    grid = OccupancyGrid.from_array(occ, 0.1, Pose2D(-1.0, 2.0, 0.4))
    layer = InflationLayer.build(grid, InflationParams(inscribed_radius_m=0.15))
    for _ in range(50):
        a = rng.uniform(-2.0, 8.0, size=2) + np.array([0.0, 2.0])
        b = rng.uniform(-2.0, 8.0, size=2) + np.array([0.0, 2.0])
        n = max(2, math.ceil(math.hypot(*(b - a)) / 0.05) + 1)
        pts = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
        dmin, cmean = line_clearance_cost(layer, a, b, 0.05)
        assert dmin == pytest.approx(float(layer.clearance_at(pts).min()), abs=1e-9)
        assert cmean == pytest.approx(float(layer.cost_at(pts)[1:].mean()), abs=1e-12)


def test_bounded_heuristic_field_is_a_lower_bound_and_exact_near_the_start() -> None:
    rng = np.random.default_rng(7)
    free = rng.random((150, 200)) > 0.15
    goal = np.zeros_like(free)
    goal[75, 20] = free[75, 20] = True
    start = (75, 60)
    free[start] = True
    graph = distance_graph(free, 0.1)
    full = goal_distance_field(free, 0.1, goal, graph)
    part = goal_distance_field(free, 0.1, goal, graph, start, (1.5, 1.0))
    ok = np.isfinite(full)
    assert (part[ok] <= full[ok] + 1e-9).all()
    assert part[start] == pytest.approx(full[start], abs=1e-9)
    assert (part[ok] < full[ok] - 1e-6).any()  # it did stop short of the far cells


def test_planner_function_marks_the_cloud_into_the_cached_layer() -> None:
    """The navigator's plan callable marks the cloud into the planner's layer of the map (a window
    update whose lineage holds the map's layer) instead of building a layer of a marked copy."""
    from gerona.geometry import Twist2D
    from gerona.observation import Observation

    grid = OccupancyGrid.from_array(np.zeros((60, 60), dtype=bool), 0.1)
    seen = []

    class Spy(GridPlanner):
        def plan(self, request: PlanRequest):  # type: ignore[no-untyped-def]
            seen.append(request)
            return super().plan(request)

    planner = Spy()
    fn = planner_function(planner, grid=grid)
    obs = Observation(0.0, Pose2D(0.5, 0.5, 0.0), Twist2D(), obstacles=np.array([[2.5, 2.5]]))
    res = fn(Pose2D(0.5, 0.5), Pose2D(5.0, 5.0), {}, obs)
    assert res.ok
    layer = seen[-1].costmap
    base = planner.cost_layer(PlanRequest(Pose2D(0.5, 0.5), Pose2D(5.0, 5.0), grid=grid))
    assert layer is not None and layer.lineage()[-1] is base and layer.obstacles[30, 30]


def test_a_released_search_leaves_its_arrays_as_new() -> None:
    """A finished forward search hands its arrays to the next search of the same size: every cell it
    touched (expanded, queued, its sources) is reset, so the next search starts from nothing."""
    from gerona.planning import grid_search as gs

    free = np.random.default_rng(3).random((60, 80)) > 0.2
    free[0, 0] = free[-1, -1] = True
    first = gs.GridSearch(free, np.array([0]), res=0.1, target=free.size - 1, heuristic=(79, 59, 0))
    first.run()
    assert first.expansions > 10
    first.release()
    g, came, closed, pos = gs._SPARE[free.size]
    assert np.isinf(g).all() and (came == -1).all() and (closed == 0).all() and (pos == -1).all()
    again = gs.GridSearch(free, np.array([0]), res=0.1, target=free.size - 1, heuristic=(79, 59, 0))
    fresh = gs.GridSearch(free, np.array([0]), res=0.1, target=free.size - 1, heuristic=(79, 59, 0))
    assert again.g is g  # the released arrays were taken
    assert again.run() == fresh.run()
    assert again.g[free.size - 1] == fresh.g[free.size - 1]
    assert np.array_equal(again.path_to(free.size - 1), fresh.path_to(free.size - 1))


def test_an_updated_layer_costs_moves_without_a_map_sized_factor_array() -> None:
    """The planner's move factor of a layer is 1 + weight · cost read where the search needs it, on the
    layer and on one updated from it by marking points (no array of the grid's size per update)."""
    grid, s, g = random_case(7)
    start, goal = Pose2D(*grid.cell_to_world(*s)), Pose2D(*grid.cell_to_world(*g))
    req = PlanRequest(start, goal, grid=grid)
    planner = GridPlanner({**COSTED, "inscribed_radius_m": 0.3})
    layer = planner.cost_layer(req).with_points(np.array([[2.0, 2.0]]))
    _, factor, _, _ = ga._passable(layer, planner.params, layer.grid, [start, goal])
    assert isinstance(factor, ga.CostFactor)
    np.testing.assert_array_equal(factor.array(), 1.0 + COSTED["cost_weight"] * np.asarray(layer.cost))
    np.testing.assert_array_equal(factor[3:5, 4:9], factor.array()[3:5, 4:9])


def test_the_first_plan_of_a_process_is_not_timed_out_by_loading_the_kernels() -> None:
    """Loading the compiled kernels (seconds on a loaded machine) is not search time: a small plan with a
    0.2 s budget succeeds as the first plan of a fresh process."""
    import subprocess
    import sys

    code = (
        "import numpy as np\n"
        "from gerona.geometry import Pose2D\n"
        "from gerona.planning import OccupancyGrid, PlanRequest, make_planner\n"
        "occ = np.zeros((20, 30), bool); occ[5:15, 10] = True\n"
        "grid = OccupancyGrid.from_array(occ, 0.1, Pose2D(0.0, 0.0, 0.0))\n"
        "req = PlanRequest(Pose2D(0.2, 0.2, 0.0), Pose2D(2.5, 1.5, 0.0), grid=grid, time_budget_s=0.2)\n"
        "print(make_planner('grid').plan(req).status.value)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert out.stdout.strip() == "success", out.stderr


#: Run in a fresh interpreter: the kernels' signatures after the ``ready`` calls, then after plans with every
#: option of the grid planner (corner cutting, inflation, costs or not, a robot's pads, one goal cell, a
#: tolerance disc, a goal map, a replan on a layer with marked points): a signature the plans added was
#: compiled (or loaded) inside a timed plan.
_READY_PROBE = r"""
import json, sys
import numpy as np
from numba.core.registry import CPUDispatcher
from gerona.geometry import Pose2D
from gerona.planning import GoalMap, PlanRequest, grid_astar, grid_fields, grid_heap, grid_lpa, grid_repair
from gerona.planning import grid_search, line_checks
from gerona.planning.grid import OccupancyGrid
from gerona.robots import get_preset

MODULES = (grid_search, grid_heap, grid_lpa, grid_fields, line_checks)

def signatures():
    return {f"{m.__name__}.{k}": len(v.signatures) for m in MODULES for k, v in vars(m).items()
            if isinstance(v, CPUDispatcher)}

grid_search.ready(); grid_repair.ready(); grid_fields.ready(); grid_astar.ready()
before = signatures()
occ = np.zeros((40, 40), bool); occ[0, :] = occ[:, 0] = occ[20, 5:35] = True
grid = OccupancyGrid.from_array(occ, 0.1)
robot = get_preset("summit_xl")
values = np.zeros((40, 40)); values[30:35, 30:35] = 1.0
goals = [(Pose2D(3.2, 3.1, 0.0), 0.01), (Pose2D(3.2, 3.1, 0.0), 0.5), (GoalMap(values, min_value=0.5), 0.1)]
for options in ({}, {"corner_cutting": True}, {"inflate_m": 0.2}, {"cost_layer": False, "smooth": False},
                {"cost_weight": 0.0}, {"inscribed_radius_m": 0.0}):
    for goal, tol in goals:
        for bot in (None, robot):
            req = PlanRequest(Pose2D(0.55, 0.45, 0.0), goal, grid=grid, robot=bot, goal_tolerance_m=tol,
                              options=options)
            planner = grid_astar.GridPlanner()
            res = planner.plan(req)
            if isinstance(goal, Pose2D) and res.ok:
                layer = planner.cost_layer(req).with_points(np.array([[1.5, 1.0], [2.5, 2.6]]))
                planner.plan(PlanRequest(req.start, goal, grid=grid, robot=bot, goal_tolerance_m=tol,
                                         options=options, costmap=layer))
after = signatures()
print(json.dumps({k: [before.get(k, 0), v] for k, v in after.items() if v != before.get(k, 0)}))
"""


def test_ready_loads_every_kernel_signature_a_plan_uses() -> None:
    """After `grid_search.ready`, `grid_repair.ready`, `grid_fields.ready` and `grid_astar.ready` no plan
    compiles or loads a kernel: in a fresh clone (numba's cache empty) a kernel compiled inside a plan took
    its time budget (3.35 s for a property test's first plan)."""
    import json
    import os
    import subprocess
    import sys

    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(__file__).resolve().parents[2] / "src"),
                                                         os.environ.get("PYTHONPATH", "")])}  # fmt: skip
    done = subprocess.run([sys.executable, "-c", _READY_PROBE], capture_output=True, text=True, env=env,
                          check=False, timeout=600)  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    added = json.loads(done.stdout.strip().splitlines()[-1])
    assert added == {}, f"kernel signatures first used inside a plan (before, after): {added}"
