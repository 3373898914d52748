"""The grid planner's kept cost-to-goal field (`gerona.planning.grid_repair`): after obstacles are added to
or removed from the layer, and as the start moves, a plan to the same goal repairs the field and costs
exactly what a search from nothing costs (the planner's independent A* of `grid_search`)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from gerona.geometry import Pose2D, Twist2D
from gerona.navigation.plan import planner_function
from gerona.observation import Observation
from gerona.planning import PlanRequest, grid_cells
from gerona.planning import grid_astar as ga
from gerona.planning.grid import OccupancyGrid
from gerona.planning.grid_astar import GridPlanner
from gerona.planning.maps import load_map
from grid_reference import reference

MAPS = Path(__file__).resolve().parents[2] / "src" / "gerona" / "maps"
REPAIRED = "incremental repair of the cached cost-to-goal field"
DETOUR = "detour of the last way"


@pytest.fixture
def landmarks_everywhere(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(grid_cells, "LANDMARK_MIN_CELLS", 0)


def free_cell(layer: object, rng: np.random.Generator) -> tuple[int, int]:
    free = ~np.asarray(layer.lethal)  # type: ignore[attr-defined]
    ys, xs = np.nonzero(free)
    k = int(rng.integers(len(xs)))
    return int(xs[k]), int(ys[k])


def check_sequence(
    planner: GridPlanner, grid: OccupancyGrid, seed: int, monkeypatch: pytest.MonkeyPatch, steps: int,
    blob_m: float, robot: object = None, detours: list[int] | None = None,
) -> int:
    """Plans to one goal through ``steps`` changes — obstacles added on the path, the layer's own obstacles
    gone again (a sibling layer of the map's), a moved start — each checked against the reference;
    returns how many plans went through the repair (the steps that took a detour appended to
    ``detours``)."""
    detours = [] if detours is None else detours
    rng = np.random.default_rng(seed)
    ga.clear_caches()
    base = planner.cost_layer(PlanRequest(Pose2D(0, 0), Pose2D(0, 0), grid=grid, robot=robot))
    s, g = free_cell(base, rng), free_cell(base, rng)
    start, goal = Pose2D(*grid.cell_to_world(*s)), Pose2D(*grid.cell_to_world(*g))
    layer, repaired = base, 0
    for step in range(steps):
        req = PlanRequest(start, goal, grid=grid, costmap=layer, robot=robot, goal_tolerance_m=0.01,
                          time_budget_s=30.0)  # fmt: skip
        got = planner.plan(req)
        ref = reference(planner, req, monkeypatch)
        assert got.status == ref.status, (step, got.reason, ref.reason)
        if step and got.ok:
            repaired += REPAIRED in got.diagnostics["search"]
        if got.ok and "replan_bound" in got.diagnostics:  # a detour: within its proven bound of the optimum
            check_detour(got, ref, planner.params.replan_tolerance)
            detours.append(step)
        elif got.ok:
            assert got.cost == pytest.approx(ref.cost, abs=1e-9), (seed, step)
        move = rng.integers(3)
        if got.ok and got.path is not None and move == 0:  # an obstacle on the path
            xy = np.asarray(got.path[0].xy)
            centre = xy[int(rng.integers(len(xy)))]
            layer = layer.with_points(centre + rng.normal(0.0, blob_m, size=(5, 2)))
        elif move == 1:  # the map's layer with other points: this layer's obstacles are gone
            centre = np.array(grid.cell_to_world(*free_cell(base, rng)))
            layer = base.with_points(centre + rng.normal(0, blob_m, (4, 2)))
        elif got.ok and got.path is not None:  # the robot moved along its path
            xy = np.asarray(got.path[0].xy)
            start = Pose2D(*xy[min(len(xy) - 1, int(rng.integers(1, 6)))])
    return repaired


def check_detour(got: object, ref: object, tolerance: float) -> None:
    """A detour's cost is its bound × the lower bound it reports, that lower bound is at most the optimum
    (``ref``, a search from nothing), the bound at most 1 + ``tolerance``, and the way no cheaper than the
    optimum."""
    d = got.diagnostics  # type: ignore[attr-defined]
    cost, best = got.cost, ref.cost  # type: ignore[attr-defined]
    assert DETOUR in d["search"]
    assert cost == pytest.approx(d["replan_bound"] * d["replan_lower_bound"], rel=1e-9)
    assert d["replan_lower_bound"] <= best + 1e-9
    assert best - 1e-9 <= cost <= (1.0 + tolerance) * best + 1e-9
    assert d["replan_bound"] <= 1.0 + tolerance


def random_grid(seed: int) -> OccupancyGrid:
    rng = np.random.default_rng(seed)
    h, w = (int(v) for v in rng.integers(20, 45, size=2))
    return OccupancyGrid.from_array(rng.random((h, w)) < rng.uniform(0.05, 0.25), 0.1)


@pytest.mark.parametrize("tolerance", [0.0, 0.05])
@pytest.mark.parametrize("seed", range(12))
def test_repaired_plans_cost_what_a_fresh_search_costs_on_random_grids(
    seed: int, tolerance: float, landmarks_everywhere: None, monkeypatch: pytest.MonkeyPatch
) -> None:
    """With and without corner cutting, with pads round start and goal and with costs, and with the plain
    shortest path (no cost layer); with ``replan_tolerance`` 0 every replan is exact, with 0.05 a replan
    after an obstacle was added may be a detour within its bound (`check_detour`)."""
    grid = random_grid(seed)
    settings = [
        {"inscribed_radius_m": 0.15, "inflation_radius_m": 0.6, "cost_weight": 2.0},
        {"inscribed_radius_m": 0.0, "inflation_radius_m": 0.4, "cost_weight": 1.0},
        {"cost_layer": False},
    ]
    repaired, detours = 0, []
    for cc in (False, True):
        for opts in settings:
            planner = GridPlanner({**opts, "corner_cutting": cc, "smooth": False,
                                   "replan_tolerance": tolerance})  # fmt: skip
            repaired += check_sequence(planner, grid, 1000 * seed + 7 * cc, monkeypatch, 8, 0.12,
                                       detours=detours)  # fmt: skip
    assert repaired > 0
    assert tolerance > 0 or not detours


@pytest.mark.parametrize("tolerance", [0.0, 0.05])
@pytest.mark.parametrize("seed", range(3))
def test_repaired_plans_are_exact_on_a_real_map(
    seed: int, tolerance: float, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The depot map (0.05 m, landmark heuristic) with the Summit XL's layer: obstacles of a person's size;
    exact, or detours within their bound."""
    from gerona.robots.presets import get_preset

    grid = load_map(MAPS / "depot.yaml")
    planner = GridPlanner({"smooth": False, "replan_tolerance": tolerance})
    check_sequence(planner, grid, seed, monkeypatch, 6, 0.2, robot=get_preset("summit_xl"))


def test_a_moved_start_and_a_far_change_cost_little(landmarks_everywhere: None) -> None:
    """The robot driving along its path, or an obstacle appearing far from the searched region, re-uses
    the field: far fewer expansions than the first plan, nothing invalidated by the far obstacle."""
    rng = np.random.default_rng(5)
    occ = rng.random((200, 300)) < 0.04
    occ[:, 150] = True
    occ[90:110, 150] = False
    grid = OccupancyGrid.from_array(occ, 0.05)
    ga.clear_caches()
    planner = GridPlanner({"inscribed_radius_m": 0.05, "smooth": False})
    goal = Pose2D(14.0, 5.0)
    first = planner.plan(PlanRequest(Pose2D(1.0, 5.0), goal, grid=grid, goal_tolerance_m=0.01))
    assert first.ok and first.expansions > 1000
    xy = np.asarray(first.path[0].xy)
    moved = planner.plan(PlanRequest(Pose2D(*xy[40]), goal, grid=grid, goal_tolerance_m=0.01))
    assert moved.ok and REPAIRED in moved.diagnostics["search"] and moved.diagnostics["rekeyed"]
    assert moved.expansions < first.expansions / 20
    layer = planner.cost_layer(PlanRequest(Pose2D(1.0, 5.0), goal, grid=grid))
    far = layer.with_points(np.array([[14.0, 0.3], [1.0, 9.7]]))
    again = planner.plan(PlanRequest(Pose2D(*xy[40]), goal, grid=grid, costmap=far, goal_tolerance_m=0.01))
    assert again.ok and again.cost == pytest.approx(moved.cost, abs=1e-9)
    assert again.diagnostics["changed_cells"] > 0 and again.diagnostics["invalidated_cells"] == 0
    assert again.expansions < first.expansions / 20


def test_a_start_by_a_wall_keeps_the_landmark_bound_tight(landmarks_everywhere: None) -> None:
    """A start whose pad disc reaches the lethal zone of a wall: the landmark bound is taken towards the
    start's exits at their exact costs, so with a landmark behind the start (the corner) the search
    follows the path. Bounded towards every cell round the disc at a lower bound of its cost, the bound
    lost the pads' width on every cell and the search expanded the whole band of equally short ways of
    the open room."""
    occ = np.zeros((200, 240), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    grid = OccupancyGrid.from_array(occ, 0.05)
    ga.clear_caches()
    planner = GridPlanner({"inscribed_radius_m": 0.3, "smooth": False})
    req = PlanRequest(Pose2D(0.55, 0.55), Pose2D(11.0, 8.0), grid=grid, goal_tolerance_m=0.01)
    layer = planner.cost_layer(req)
    assert bool(np.asarray(layer.lethal)[10, 3])  # the pads (r + 1 cell: 7 cells) meet the lethal zone
    got = planner.plan(req)
    assert got.ok and "landmark heuristic" in got.diagnostics["search"]
    assert got.expansions < 3 * got.diagnostics["cells"]
    ref = reference(planner, req, pytest.MonkeyPatch())
    assert got.cost == pytest.approx(ref.cost, abs=1e-9)


def test_sibling_layers_differ_only_in_their_windows() -> None:
    """`InflationLayer.changed_boxes`: two updates of one layer differ only within their two windows."""
    rng = np.random.default_rng(2)
    grid = OccupancyGrid.from_array(rng.random((150, 160)) < 0.05, 0.05)
    planner = GridPlanner()
    base = planner.cost_layer(PlanRequest(Pose2D(0, 0), Pose2D(1, 1), grid=grid))
    a, b = base.with_points([[1.0, 1.0]]), base.with_points([[6.0, 6.0], [6.5, 6.0]])
    boxes = a.changed_boxes(b)
    assert boxes is not None and len(boxes) == 2
    inside = np.zeros(grid.data.shape, dtype=bool)
    for y0, x0, y1, x1 in boxes:
        inside[y0:y1, x0:x1] = True
    differ = (a.cost != b.cost) | (a.lethal != b.lethal) | (a.obstacles != b.obstacles)
    assert differ.any() and not (differ & ~inside).any()
    assert a.changed_boxes(a) == [] and a.with_points([[3.0, 3.0]]).changed_boxes(a) is not None


def test_the_navigators_replans_go_through_the_repair() -> None:
    """The navigator's plan callable marks each cycle's cloud into the map's layer; its next plan to the
    same goal repairs the kept field (the cloud's old points gone, new ones in) at a fresh plan's cost."""
    grid = OccupancyGrid.from_array(np.zeros((80, 120), dtype=bool), 0.1)
    ga.clear_caches()
    planner = GridPlanner({"smooth": False})
    fn = planner_function(planner, grid=grid)
    goal = Pose2D(11.0, 4.0)
    runs = []
    for x in (6.0, 6.5):
        cloud = np.array([[x - 1.0, dy] for dy in np.linspace(-0.6, 0.6, 13)])
        obs = Observation(0.0, Pose2D(1.0, 4.0, 0.0), Twist2D(), obstacles=cloud)
        runs.append(fn(Pose2D(1.0, 4.0), goal, {}, obs))
    assert all(r.ok for r in runs)
    assert REPAIRED in runs[1].diagnostics["search"]
    ga.clear_caches()
    fresh = fn(Pose2D(1.0, 4.0), goal, {}, obs)
    assert runs[1].cost == pytest.approx(fresh.cost, abs=1e-9) and not math.isclose(runs[0].cost, 0.0)


def test_landmark_count_follows_the_memory_budget() -> None:
    """As many landmarks as fit in the fields' budget (16 bytes per cell and landmark), 4 to 8."""
    assert grid_cells.landmark_count(1_000_000) == 8
    assert grid_cells.landmark_count(4_000_000) == 4
    for n in (250_000, 1_684_044, 2_500_000, 5_000_000):
        k = grid_cells.landmark_count(n)
        assert 4 <= k <= 8 and (k == 4 or 16 * n * k <= grid_cells.LANDMARK_BYTES)


@pytest.mark.parametrize("cc", [False, True])
def test_an_update_that_invalidates_a_wide_region_leaves_every_rhs_as_defined(cc: bool) -> None:
    """A wall put up near the goal of an open room invalidates most of the field (cells whose way ran
    through it, and every cell reached through those): afterwards every cell's rhs is still min over its
    moves of move cost + g (`grid_lpa._recompute`, the general renewal), including the cells inside the
    invalidated region that `grid_lpa._update` settles at inf without looking at their moves, and the next
    query costs what a fresh search on the new cells costs."""
    from gerona.planning import grid_lpa
    from gerona.planning.grid_repair import RepairField
    from gerona.planning.grid_search import GridSearch

    h, w = 40, 60
    free = np.ones((h, w), dtype=bool)
    free[:4, 3] = free[3, :4] = False  # a pocket round (1, 1): a query from there settles the whole room

    def graph(f: np.ndarray) -> tuple[np.ndarray, ...]:
        return (f.reshape(-1).copy(), np.zeros(h * w, dtype=bool), np.zeros(0), np.array([1.0, 0.0]))

    goal, start = 20 * w + 55, 20 * w + 3
    field = RepairField((h, w), np.array([goal]), res=0.1, corner_cutting=cc, goal_disc=None,
                        graph=graph(free))  # fmt: skip
    assert not len(field.query(1 * w + 1, None, None, budget=10**6).cells)  # no way out of the pocket
    assert np.isfinite(field.g).sum() > 0.9 * h * w
    wall = free.copy()
    wall[5:36, 50] = False
    changed = np.flatnonzero(wall.reshape(-1) != free.reshape(-1))
    invalidated = field.update(graph(wall), changed)
    assert invalidated > 0.5 * h * w
    g, rhs, came = field.g, field.rhs.copy(), field.came.copy()
    f1, o1, c1, fab = field.free, field.obst, field.cost, field.fab
    inside = 0
    for a in range(h * w):
        if a == goal:
            continue
        grid_lpa._recompute(a, w, h, f1, o1, c1, fab, field.sdisc, field.gdisc, cc, 0.1, g, rhs, came)
        assert field.rhs[a] == rhs[a], (a % w, a // w)
        assert not field.rhs[a] > field.g[a], (a % w, a // w)
        inside += bool(g[a] == np.inf and rhs[a] == np.inf)
    assert inside > 0.3 * h * w  # the region the update settles without the general renewal
    got = field.query(start, None, None, budget=10**6)
    ref = GridSearch(wall, np.array([start]), res=0.1, corner_cutting=cc, target=goal)
    ref.run()
    assert got.cost == pytest.approx(float(ref.g[goal]), abs=1e-9)


def test_an_updated_layers_passable_cells_are_its_own_not_its_parents() -> None:
    from gerona.planning.grid_astar import GridParams
    from gerona.planning.grid_cells import _passable
    from gerona.planning.inflation import InflationLayer, InflationParams

    rng = np.random.default_rng(3)
    occ = rng.random((400, 400)) < 0.02  # above the pool's size: the free cells come from it
    grid = OccupancyGrid.from_array(occ, 0.05)
    base = InflationLayer.build(grid, InflationParams(inscribed_radius_m=0.2))
    params = GridParams()
    free0 = _passable(base, params, grid, [])[0].copy()
    layer = base
    for _ in range(6):  # a lineage of updates, each marking a new obstacle (the pool reuses arrays)
        layer = layer.with_points(rng.uniform(1.0, 19.0, size=(5, 2)))
        free = _passable(layer, params, grid, [])[0]
        np.testing.assert_array_equal(free, ~layer.lethal)
    np.testing.assert_array_equal(_passable(base, params, grid, [])[0], free0)


def test_a_lineages_first_update_takes_arrays_reserved_by_its_first_plan() -> None:
    """The first plan on a kept field pages in one update's arrays (the layer pool), once per lineage: the
    first sensed obstacle then copies into them instead of faulting in fresh pages during a replan."""
    from gerona.planning import inflation_buffers
    from gerona.planning.inflation import InflationLayer

    rng = np.random.default_rng(8)
    occ = rng.random((400, 400)) < 0.02  # above the pool's size
    grid = OccupancyGrid.from_array(occ, 0.05)
    ga.clear_caches()
    inflation_buffers.clear()
    planner = GridPlanner({"inscribed_radius_m": 0.1, "smooth": False})
    req = PlanRequest(Pose2D(1.0, 1.0), Pose2D(18.0, 18.0), grid=grid, goal_tolerance_m=0.1)
    layer = planner.cost_layer(req)
    assert planner.plan(req).ok
    key = (layer.dist_m.shape, layer.dist_m.dtype.str)
    reserved = [id(e.array) for e in inflation_buffers._POOL.get(key, []) if e.source() is layer.dist_m]
    assert len(reserved) == 1  # (by id: a reference held here would keep the pool from handing it out)
    assert planner.plan(PlanRequest(Pose2D(2.0, 1.0), Pose2D(18.0, 17.0), grid=grid)).ok
    assert sum(e.source() is layer.dist_m for e in inflation_buffers._POOL[key]) == 1  # once per lineage
    new = layer.with_points(np.array([[10.0, 10.0]]))
    assert id(new.dist_m) == reserved[0]
    fresh = InflationLayer.build(grid.with_data(np.asarray(new.grid.data)), layer.params)
    np.testing.assert_array_equal(new.lethal, fresh.lethal)
