"""The kinematic planner's lazily settled 2-D heuristic field (`gerona.planning.kinematic_field`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gerona.geometry import Pose2D
from gerona.planning import OccupancyGrid, PlanRequest, make_planner
from gerona.planning.heuristics import OCTILE_RATIO, distance_graph, goal_distance_field
from gerona.planning.kinematic_field import UNSETTLED, LazyGoalField
from gerona.robots.presets import get_preset


def _maze(seed: int = 7) -> np.ndarray:
    rng = np.random.default_rng(seed)
    free = rng.random((150, 200)) > 0.15
    free[75, 20] = free[75, 60] = True
    return free


def test_lazy_field_equals_the_eager_bounded_field_cell_by_cell() -> None:
    free = _maze()
    graph = distance_graph(free, 0.1)
    goal = np.zeros_like(free)
    goal[75, 20] = True
    eager = goal_distance_field(free, 0.1, goal, graph, (75, 60), (1.5, 1.0))
    lazy = LazyGoalField(graph, free.shape[1], 0.1, np.flatnonzero(goal.ravel()), 75 * 200 + 60, (1.5, 1.0))
    # each cell asked for on its own (settled on demand, or bounded past the reach) as the eager field has it
    rng = np.random.default_rng(1)
    for cell in rng.permutation(free.size)[:3000]:
        assert lazy.at(int(cell)) == pytest.approx(eager.ravel()[cell], abs=1e-9)
    np.testing.assert_allclose(lazy.full(free.shape), eager, atol=1e-9)


def test_lazy_field_settles_only_what_is_asked_for() -> None:
    free = np.ones((300, 300), dtype=bool)
    graph = distance_graph(free, 0.1)
    start, goal = 150 * 300 + 150, 150 * 300 + 100
    lazy = LazyGoalField(graph, 300, 0.1, np.array([goal]), start, (1.5, 5.0))
    # the first run stops at the start: about the cells of one straight way (ties go to the deeper cell)
    assert lazy.settled <= 2 * 51
    assert lazy.values[start] == pytest.approx((5.0 - 0.1 * math.sqrt(2.0)) / OCTILE_RATIO, rel=1e-9)
    assert lazy.values[0] == UNSETTLED
    near = 152 * 300 + 140  # a cell beside the way: settled on demand, exact
    octile_m = 0.1 * (40 + 2 * (math.sqrt(2.0) - 1.0))  # 40 × 2 cells from the goal
    assert lazy.at(near) == pytest.approx((octile_m - 0.1 * math.sqrt(2.0)) / OCTILE_RATIO, rel=1e-9)
    assert lazy.settled < 0.05 * free.size  # the eager field settled its whole ellipse (≈ 30 % of the grid)


def test_unreachable_goal_reads_inf() -> None:
    free = np.ones((40, 40), dtype=bool)
    free[:, 20] = False
    graph = distance_graph(free, 0.1)
    lazy = LazyGoalField(graph, 40, 0.1, np.array([20 * 40 + 5]), 20 * 40 + 30, (1.5, 1.0))
    assert lazy.at(20 * 40 + 30) == math.inf
    assert lazy.at(20 * 40 + 6) < 1.0


def test_planner_settles_a_small_part_of_a_large_map() -> None:
    """A short query on a large open map: the field the plan needs, not an ellipse nor the map."""
    occ = np.zeros((600, 600), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[250:350, 300] = True
    grid = OccupancyGrid.from_array(occ, 0.05)
    req = PlanRequest(Pose2D(12.0, 15.0, 0.0), Pose2D(18.0, 15.0, 0.0), grid=grid,
                      robot=get_preset("ackermann"), time_budget_s=10.0)  # fmt: skip
    res = make_planner("kinematic").plan(req)
    assert res.ok
    settled = res.diagnostics["heuristic_cells_settled"]
    cells = (30.0 / res.diagnostics["heuristic_cell_m"]) ** 2
    # the eager field settled its ellipse round start and goal (F = 1.5·d + 5 m): 23 k of these 90 k cells
    assert settled < 0.08 * cells


def test_retargeted_field_is_exact_where_settled_and_a_lower_bound_elsewhere() -> None:
    free = _maze(11)
    graph = distance_graph(free, 0.1)
    goal = np.zeros_like(free)
    goal[75, 20] = True
    full = goal_distance_field(free, 0.1, goal, graph)
    src = np.flatnonzero(goal.ravel())
    lazy = LazyGoalField(graph, 200, 0.1, src, 75 * 200 + 60, (1.5, 1.0))
    for start in (75 * 200 + 60, 30 * 200 + 150, 120 * 200 + 40, 75 * 200 + 190):
        if not free.ravel()[start]:
            continue
        lazy.retarget(start, (1.5, 1.0))
        fresh = LazyGoalField(graph, 200, 0.1, src, start, (1.5, 1.0))
        assert lazy.at(start) == pytest.approx(full.ravel()[start], abs=1e-9)
        assert fresh.at(start) == pytest.approx(full.ravel()[start], abs=1e-9)
        values = lazy.full(free.shape)
        ok = np.isfinite(full)
        assert (values[ok] <= full[ok] + 1e-9).all()
        settled = np.asarray(lazy.h).reshape(free.shape) >= 0
        np.testing.assert_allclose(values[settled], full[settled], atol=1e-9)


def test_replan_to_the_same_goal_reuses_the_field() -> None:
    """A second plan to the same goal from a start on the first plan's way settles little more."""
    occ = np.zeros((400, 400), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[100:300, 200] = True
    grid = OccupancyGrid.from_array(occ, 0.05)
    planner = make_planner("kinematic")
    robot = get_preset("ackermann")
    goal = Pose2D(16.0, 10.0, 0.0)
    first = planner.plan(PlanRequest(Pose2D(4.0, 10.0, 0.0), goal, grid=grid, robot=robot,
                                     time_budget_s=10.0))  # fmt: skip
    seg = first.path.segments[0]
    k = len(seg.xy) // 3
    start = Pose2D(float(seg.xy[k][0]), float(seg.xy[k][1]), float(seg.theta[k]))
    again = planner.plan(PlanRequest(start, goal, grid=grid, robot=robot, time_budget_s=10.0))
    assert first.ok and again.ok
    n1, n2 = first.diagnostics["heuristic_cells_settled"], again.diagnostics["heuristic_cells_settled"]
    assert n1 <= n2 < 1.5 * n1  # the first plan's cells and a few more (a new field: fewer than n1)
