"""A pivot plan moved to the reference point (`gerona.planning.footprint_plan.plan_at_pivot`) is checked for
the footprint at the heading the robot holds on it: a reference path that meets the map is never handed
out (it was, and the Summit XL following it touched the pillars of tb3_sandbox), it is a named
``NO_PATH_FOUND`` saying where."""

import numpy as np

from gerona.core import PlanStatus
from gerona.geometry import Pose2D
from gerona.path import Path, PathSequence
from gerona.planning import OccupancyGrid, PlanResult
from gerona.planning.base import PlanRequest
from gerona.planning.footprint_plan import plan_at_pivot
from gerona.robots import get_preset

ROBOT = get_preset("summit_xl")
PIVOT_M = 0.28
RES = 0.05


class FixedPlanner:
    """A planner that returns one pivot path (a straight line along y = 2 m), whatever the map holds."""

    name = "kinematic"
    params = None

    def plan(self, request: PlanRequest) -> PlanResult:
        xy = np.column_stack([np.linspace(1.5, 4.5, 61), np.full(61, 2.0)])
        return PlanResult(PlanStatus.SUCCESS, PathSequence([Path(xy)]), "ok", planner="kinematic")


def request(post_xy: tuple[float, float] | None) -> PlanRequest:
    occ = np.zeros((80, 120), dtype=bool)
    if post_xy is not None:
        i, j = int(post_xy[0] / RES), int(post_xy[1] / RES)
        occ[j : j + 2, i : i + 2] = True
    grid = OccupancyGrid.from_array(occ, RES)
    return PlanRequest(start=Pose2D(1.2, 2.0, 0.0), goal=Pose2D(4.2, 2.0, 0.0), grid=grid, robot=ROBOT,
                       options={"unknown_is_occupied": True})  # fmt: skip


def test_a_free_reference_path_is_handed_out() -> None:
    res = plan_at_pivot(FixedPlanner(), request(None), PIVOT_M)
    assert res.ok and res.path is not None
    assert res.path[0].x[0] < 1.5 - 0.2  # the reference point behind the pivot
    assert res.diagnostics["pivot_chord_m"] > 0


def test_a_reference_path_whose_footprint_meets_the_map_is_a_named_failure() -> None:
    # a post 0.2 m beside the line: inside the 0.61 m wide footprint's half width
    res = plan_at_pivot(FixedPlanner(), request((3.0, 2.2)), PIVOT_M)
    assert res.status is PlanStatus.NO_PATH_FOUND  # the old code handed the path out
    assert "reference point" in res.reason
    x, y = res.diagnostics["pivot_collision_at"]  # the reference point's pose where the body meets the post
    assert f"({x:.2f}, {y:.2f})" in res.reason
    assert 3.05 - 0.5 < x < 3.05 and abs(y - 2.0) < 0.1
