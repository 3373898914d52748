"""The grid planner's detour replan (`gerona.planning.grid_detour`): after an obstacle is added on the way
to the same goal from the same start, a detour round it within its proven bound of the optimum, at a small
part of the exact repair's work; the exact repair wherever the bound does not hold or cannot be proven."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from gerona.errors import ConfigError
from gerona.geometry import Pose2D
from gerona.planning import PlanRequest
from gerona.planning import grid_astar as ga
from gerona.planning.grid_astar import GridPlanner
from gerona.planning.inflation import inscribed_radius_m
from gerona.planning.maps import load_map
from gerona.robots.presets import get_preset
from grid_reference import reference

MAPS = Path(__file__).resolve().parents[2] / "src" / "gerona" / "maps"
DETOUR = "detour of the last way"
REPAIRED = "incremental repair of the cached cost-to-goal field"


def disc(centre: np.ndarray, radius: float = 0.15) -> np.ndarray:
    """Points of a disc of ``radius`` every 5 cm (as the planning benchmark's obstacle)."""
    ang = np.linspace(0, 2 * math.pi, 12, endpoint=False)
    ring = np.column_stack((np.cos(ang), np.sin(ang)))
    return np.vstack([centre + r * ring for r in np.arange(0.0, radius + 1e-9, 0.05)])


def midpoint(result: object) -> np.ndarray:
    xy = np.vstack([np.asarray(s.xy) for s in result.path])  # type: ignore[attr-defined]
    s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))))
    return xy[int(np.searchsorted(s, 0.5 * s[-1]))]


@pytest.fixture(scope="module")
def depot() -> object:
    return load_map(MAPS / "depot.yaml")


def fresh(planner: GridPlanner, req: PlanRequest) -> object:
    ga.clear_caches()
    return planner.plan(req)


def test_a_detour_round_a_new_obstacle_keeps_its_bound_and_its_distance(depot: object) -> None:
    """A 0.3 m obstacle half-way along a long depot way: the replan is a detour whose cost is within its
    bound of a fresh plan's (the optimum), whose path keeps the robot's inscribed radius from the obstacle,
    and whose search expands a small part of what the exact repair of the same field needs."""
    robot = get_preset("summit_xl")
    planner = GridPlanner()
    req = PlanRequest(Pose2D(3.0, 12.0), Pose2D(27.5, 8.5), grid=depot, robot=robot, goal_tolerance_m=0.1)
    first = fresh(planner, req)
    assert first.ok
    pts = disc(midpoint(first))
    new = planner.cost_layer(req).with_points(pts)
    got = planner.plan(PlanRequest(req.start, req.goal, grid=depot, robot=robot, costmap=new,
                                   goal_tolerance_m=0.1))  # fmt: skip
    assert got.ok and DETOUR in got.diagnostics["search"], got.diagnostics.get("search")
    bound = got.diagnostics["replan_bound"]
    assert 1.0 <= bound <= 1.0 + planner.params.replan_tolerance
    exact_req = PlanRequest(req.start, req.goal, grid=depot, robot=robot, costmap=new, goal_tolerance_m=0.1,
                            options={"replan_tolerance": 0.0})  # fmt: skip
    exact = planner.plan(exact_req)  # the same field, repaired exactly
    best = fresh(planner, exact_req)
    assert REPAIRED in exact.diagnostics["search"] and exact.cost == pytest.approx(best.cost, abs=1e-9)
    assert best.cost - 1e-9 <= got.cost <= bound * best.cost + 1e-9
    assert got.expansions * 3 < exact.expansions
    xy = np.vstack([np.asarray(s.xy) for s in got.path])
    gap = np.hypot(xy[:, None, 0] - pts[None, :, 0], xy[:, None, 1] - pts[None, :, 1]).min()
    assert gap >= inscribed_radius_m(robot.footprint) - depot.resolution  # outside the lethal zone


def test_a_cleared_obstacle_a_moved_start_or_a_tight_tolerance_plan_exactly(depot: object) -> None:
    """Where the bound cannot be proven (an obstacle gone: a cost fell; another start) or does not hold (a
    tolerance below the detour's excess), the replan is the exact repair: a fresh plan's cost."""
    robot = get_preset("summit_xl")
    planner = GridPlanner()
    start, goal = Pose2D(3.0, 12.0), Pose2D(27.5, 8.5)

    def req(layer: object, s: Pose2D = start, **options: float) -> PlanRequest:
        return PlanRequest(s, goal, grid=depot, robot=robot, costmap=layer, goal_tolerance_m=0.1,
                           options=options)  # fmt: skip

    base = planner.cost_layer(req(None))
    first = fresh(planner, req(base))
    one = base.with_points(disc(midpoint(first)))
    assert DETOUR in planner.plan(req(one)).diagnostics["search"]
    assert REPAIRED in planner.plan(req(one, replan_tolerance=0.0)).diagnostics["search"]  # the field on one
    other = base.with_points(disc(midpoint(first) + np.array([0.0, 3.0])))  # the first obstacle gone
    cleared = planner.plan(req(other))
    assert REPAIRED in cleared.diagnostics["search"]
    assert cleared.cost == pytest.approx(fresh(planner, req(other)).cost, abs=1e-9)
    # another start on the same layer lineage: exact
    fresh(planner, req(base))
    xy = np.asarray(first.path[0].xy)
    moved = planner.plan(req(one, Pose2D(*xy[30])))
    assert REPAIRED in moved.diagnostics["search"]
    assert moved.cost == pytest.approx(fresh(planner, req(one, Pose2D(*xy[30]))).cost, abs=1e-9)
    # a tolerance the detour exceeds
    fresh(planner, req(base))
    tight = planner.plan(req(one, replan_tolerance=1e-6))
    assert REPAIRED in tight.diagnostics["search"]
    assert tight.cost == pytest.approx(fresh(planner, req(one)).cost, abs=1e-9)


def test_successive_obstacles_each_get_a_detour_bounded_by_the_last_exact_plan(
    depot: object, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Obstacles marked one after another on the current way (each layer from the last): every replan is
    a detour of the last way or the exact repair, and a detour's cost stays within its bound of the
    optimum; its lower bound is the cost of the last exact plan (the costs only rose since)."""
    robot = get_preset("summit_xl")
    planner = GridPlanner()
    start, goal = Pose2D(3.0, 12.0), Pose2D(27.5, 8.5)
    layer = planner.cost_layer(PlanRequest(start, goal, grid=depot, robot=robot))
    got = fresh(planner, PlanRequest(start, goal, grid=depot, robot=robot, costmap=layer,
                                     goal_tolerance_m=0.1))  # fmt: skip
    exact_cost, kinds, layers = got.cost, [], [layer]  # each layer kept: a lineage is its living layers
    for frac in (0.3, 0.6, 0.8, 0.45):
        xy = np.vstack([np.asarray(s.xy) for s in got.path])
        s = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))))
        layer = layer.with_points(disc(xy[int(np.searchsorted(s, frac * s[-1]))]))
        layers.append(layer)
        req = PlanRequest(start, goal, grid=depot, robot=robot, costmap=layer, goal_tolerance_m=0.1)
        got = planner.plan(req)
        assert got.ok
        best = reference(planner, req, monkeypatch)
        if DETOUR in got.diagnostics["search"]:
            kinds.append("detour")
            assert got.diagnostics["replan_lower_bound"] == pytest.approx(exact_cost, abs=1e-9)
            assert best.cost - 1e-9 <= got.cost <= got.diagnostics["replan_bound"] * best.cost + 1e-9
            assert got.diagnostics["replan_bound"] <= 1.0 + planner.params.replan_tolerance
        else:
            kinds.append("exact")
            assert got.cost == pytest.approx(best.cost, abs=1e-9)
            exact_cost = got.cost
    assert "detour" in kinds, kinds


@pytest.mark.parametrize("bad", [-0.1, 1.5, float("nan"), True, "lots"])
def test_replan_tolerance_is_checked(bad: object) -> None:
    with pytest.raises(ConfigError, match="replan_tolerance"):
        GridPlanner({"replan_tolerance": bad})


def test_the_window_search_never_queues_past_its_cost_limit() -> None:
    from gerona.planning.grid_detour import _NO_ALT, _window_astar  # the kernel itself

    w, h, res = 60, 40, 0.05
    free = np.ones(w * h, dtype=bool)
    free.reshape(h, w)[5:35, 30] = False  # a wall between a and b, open at both ends
    obst, cost, fab, nodisc = ~free, np.zeros(0), np.array([1.0, 0.0]), np.array([0.0, 0.0, -1.0])
    a, b, box = 20 * w + 10, 20 * w + 50, np.array([0, w, 0, h], dtype=np.int64)

    def search(limit: float, to: int = b) -> tuple[np.ndarray, np.ndarray, int]:
        return _window_astar(a, to, box, w, h, free, obst, cost, fab, nodisc, nodisc, False, res, *_NO_ALT,
                             10**6, limit)  # fmt: skip

    cells, g, n = search(math.inf)
    assert len(cells) and cells[0] == a and cells[-1] == b
    best = float(g[-1])
    assert best > 40 * res * 1.05  # round the wall, not through it
    # a limit at the optimum: a way of the same cost (a tie may take another way: cells past the limit are
    # not queued)
    same, g2, _ = search(best * (1 + 1e-9))
    assert len(same) and same[-1] == b and abs(g2[-1] - best) <= 1e-9
    none, _, n_low = search(best * 0.99)  # below it: no way, and less searched
    assert not len(none) and n_low < n
    # a goal walled in: without a limit the whole box is searched, with a tight one a small part of it
    free.reshape(h, w)[18:23, 48] = free.reshape(h, w)[18:23, 52] = False
    free.reshape(h, w)[18, 48:53] = free.reshape(h, w)[22, 48:53] = False
    obst = ~free
    _, _, n_all = search(math.inf)
    lost, _, n_cut = search(1.1 * 40 * res)
    assert not len(lost) and n_all > 0.8 * free.sum() and n_cut < 0.2 * n_all
