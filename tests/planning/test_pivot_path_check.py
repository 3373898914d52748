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


def _turning_pivot_path() -> PathSequence:
    """East along y = 2 m, a quarter circle of 0.6 m to the left, north along x = 3.1 m (a pivot path)."""
    pts = [(x, 2.0) for x in np.arange(1.0, 2.5, 0.05)]
    pts += [(2.5 + 0.6 * np.sin(a), 2.6 - 0.6 * np.cos(a)) for a in np.linspace(0.0, np.pi / 2, 20)[1:]]
    pts += [(3.1, y) for y in np.arange(2.65, 3.8, 0.05)]
    return PathSequence([Path(np.array(pts))])


class TurningPlanner(FixedPlanner):
    def plan(self, request: PlanRequest) -> PlanResult:
        return PlanResult(PlanStatus.SUCCESS, _turning_pivot_path(), "ok", planner="kinematic")


def _one_cell_request(cell: tuple[int, int]) -> PlanRequest:
    occ = np.zeros((100, 120), dtype=bool)
    occ[cell[1], cell[0]] = True
    grid = OccupancyGrid.from_array(occ, RES)
    return PlanRequest(start=Pose2D(0.72, 2.0, 0.0), goal=Pose2D(3.1, 3.52, np.pi / 2), grid=grid,
                       robot=ROBOT, options={"unknown_is_occupied": True})  # fmt: skip


def test_the_reference_path_is_checked_at_the_plan_s_own_body_headings() -> None:
    # an obstacle cell inside the turn (2.65, 2.45) and one outside it (3.3, 1.8): the body posed at the
    # plan's own headings (its pivot on the pivot path the search checked) keeps clear of each, the body at
    # a heading estimated from the reference path's curvature (which anticipates the turn) does not — the
    # old check refused these plans (0 of 10 Summit XL goals on tb3_sandbox)
    for cell in ((53, 49), (66, 36)):
        res = plan_at_pivot(TurningPlanner(), _one_cell_request(cell), PIVOT_M)
        assert res.ok, (cell, res.reason)


def test_the_headings_checked_put_the_pivot_on_the_pivot_path() -> None:
    from gerona.planning.footprint_plan import reference_segments

    pivot = _turning_pivot_path()[0]
    ((path, heading),) = reference_segments(PathSequence([pivot]), PIVOT_M, 0.025)
    yaw = heading(path.s)
    px, py = path.x + PIVOT_M * np.cos(yaw), path.y + PIVOT_M * np.sin(yaw)
    d = np.hypot(px[:, None] - pivot.x[None, :], py[:, None] - pivot.y[None, :]).min(axis=1)
    assert d.max() < 0.02  # the body's pivot never leaves the planned pivot path by more than the smoothing


def test_a_body_that_meets_the_map_at_the_plan_s_headings_is_still_refused() -> None:
    # a cell on the inner side of the turn, 0.15 m from the pivot path: inside the body's half width
    res = plan_at_pivot(TurningPlanner(), _one_cell_request((50, 45)), PIVOT_M)
    assert res.status is PlanStatus.NO_PATH_FOUND and "reference point" in res.reason
