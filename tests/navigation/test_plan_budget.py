"""The navigation planner's kinematic searches run on a budget of expansions, not of wall-clock time (the
same plan at any machine load), and a request that failed is not searched again while nothing changed."""

import numpy as np

import gerona.planning as planning
from gerona.core import PlanStatus
from gerona.geometry import Pose2D, Twist2D
from gerona.navigation.plan import KINEMATIC_EXPANSIONS, navigation_planner, planner_function
from gerona.observation import Observation
from gerona.planning import OccupancyGrid, PlanResult
from gerona.planning.footprint_plan import EARLY_MARGIN_SHARE, FALLBACK_MARGINS_M
from gerona.robots import get_preset


class Recording:
    """A kinematic planner that records its requests and finds no path."""

    name = "kinematic"
    params = None

    def __init__(self) -> None:
        self.requests: list = []

    def plan(self, request):
        self.requests.append(request)
        return PlanResult(PlanStatus.NO_PATH_FOUND, reason="none", planner="kinematic")


def _obs(pose: Pose2D) -> Observation:
    return Observation(0.0, pose, Twist2D(0.0, 0.0, 0.0))


def test_each_margin_runs_on_an_expansion_budget(monkeypatch) -> None:
    made: list[Recording] = []

    def make(name: str) -> Recording:
        made.append(Recording())
        return made[-1]

    monkeypatch.setattr(planning, "make_planner", make)
    grid = OccupancyGrid.from_array(np.zeros((40, 40), dtype=bool), 0.1)
    plan = navigation_planner("kinematic", get_preset("differential"), grid, time_budget_s=0.5)
    res = plan(Pose2D(1.0, 1.0, 0.0), Pose2D(3.0, 3.0, 0.0), {}, _obs(Pose2D(1.0, 1.0, 0.0)))
    assert res.status is PlanStatus.NO_PATH_FOUND
    got = [(r.options["collision_margin_m"], r.options["max_expansions"]) for p in made for r in p.requests]
    early = round(EARLY_MARGIN_SHARE * KINEMATIC_EXPANSIONS)
    last = (FALLBACK_MARGINS_M[-1], KINEMATIC_EXPANSIONS)
    assert got == [(m, early) for m in FALLBACK_MARGINS_M[:-1]] + [last]
    # the wall clock only guards: no search is cut short by the caller's 0.5 s at a high machine load
    assert all(r.time_budget_s > 60.0 for p in made for r in p.requests)


def test_a_failed_request_is_answered_again_without_a_search() -> None:
    planner = Recording()
    grid = OccupancyGrid.from_array(np.zeros((40, 40), dtype=bool), 0.1)
    plan = planner_function(planner, grid=grid, robot=get_preset("differential"), expansions=1000)
    start, goal = Pose2D(1.0, 1.0, 0.0), Pose2D(3.0, 3.0, 0.0)
    first = plan(start, goal, {}, _obs(start))
    again = plan(start, goal, {}, _obs(start))
    assert not first.ok and again is first and len(planner.requests) == 1
    moved = Pose2D(1.2, 1.0, 0.0)
    plan(moved, goal, {}, _obs(moved))  # the robot moved: planned again
    assert len(planner.requests) == 2
    # a time-budget planner (expansions None) plans every time: its outcome depends on the load
    timed = planner_function(planner, grid=grid, robot=get_preset("differential"))
    timed(start, goal, {}, _obs(start))
    timed(start, goal, {}, _obs(start))
    assert len(planner.requests) == 4
