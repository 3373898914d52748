"""Plans for the real footprint: a rectangle through a gap narrower than its circumscribed diameter (a plan
whose posed footprint never overlaps the map), a gap narrower than its width (a named failure), the
footprint's configuration space and the bench's reachable query draw, calm car paths on a curved
corridor."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gerona.bench.nav_queries import robot_queries
from gerona.core import PlanStatus
from gerona.geometry import Pose2D, Twist2D
from gerona.navigation.plan import navigation_planner
from gerona.observation import Observation
from gerona.planning import PlanRequest, make_planner
from gerona.planning.footprint_check import FootprintChecker, first_collision
from gerona.planning.footprint_plan import footprint_checker, with_footprint
from gerona.planning.footprint_space import FootprintSpace
from gerona.planning.grid import OccupancyGrid
from gerona.robots.presets import get_preset

RES = 0.05
START, GOAL = Pose2D(1.2, 0.9, 0.0), Pose2D(6.8, 3.1, 0.0)


def wall_with_gap(gap_m: float) -> OccupancyGrid:
    """8 m × 4 m, walled, a 0.1 m wall at x = 4 m with a gap of ``gap_m`` centred on y = 2 m."""
    occ = np.zeros((80, 160), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[:, 79:81] = True
    n = round(gap_m / RES)
    occ[40 - n // 2 : 40 - n // 2 + n, 79:81] = False
    return OccupancyGrid.from_array(occ, RES)


def overlaps(seq, grid: OccupancyGrid, footprint) -> bool:
    """The exact footprint test every centimetre along the path, on the tangent's heading (no growth)."""
    exact = FootprintChecker(grid, footprint)
    for seg in seq:
        s = np.linspace(0.0, seg.length, max(2, math.ceil(seg.length / 0.01) + 1))
        yaw = np.interp(s, seg.s, np.unwrap(seg.yaw_along()))
        for x, y, th in zip(np.interp(s, seg.s, seg.x), np.interp(s, seg.s, seg.y), yaw, strict=True):
            if not exact.pose_free_exact(x, y, th):
                return True
    return False


def test_a_rectangle_passes_a_gap_narrower_than_its_circumscribed_diameter() -> None:
    summit = get_preset("summit_xl")  # 0.73 m × 0.61 m: circumscribed diameter 0.95 m
    grid = wall_with_gap(0.70)
    goal = Pose2D(4.6, 3.3, 0.0)  # just beyond the gap, up along the wall: the point path turns there
    req = PlanRequest(START, goal, grid=grid, robot=summit, goal_tolerance_m=0.1, time_budget_s=20.0)
    first = make_planner("grid").plan(req)
    assert first.ok
    # the point plan keeps the inscribed radius clear only: posed along it, the box meets the wall
    assert first_collision(first.path, footprint_checker(grid, summit.footprint, True), grid.origin)
    res = with_footprint(first, req, margins_m=(0.15, 0.0))
    assert res.ok and res.path is not None, res.reason
    assert res.diagnostics["footprint"]["status"] == "replanned"
    assert not overlaps(res.path, grid, summit.footprint)
    end = res.path.end_pose()
    assert math.hypot(end.x - goal.x, end.y - goal.y) <= 0.1
    wide = wall_with_gap(1.2)  # room enough: the grid plan is kept as it is
    req = PlanRequest(START, GOAL, grid=wide, robot=summit, goal_tolerance_m=0.1)
    kept = with_footprint(make_planner("grid").plan(req), req)
    assert kept.planner == "grid" and kept.diagnostics["footprint"]["status"] == "free"


@pytest.mark.parametrize(("robot", "planner"), [("summit_xl", "grid"), ("summit_xl", "kinematic"),
                                                ("ackermann", "kinematic")])  # fmt: skip
def test_a_gap_narrower_than_the_width_is_a_named_planning_failure(robot: str, planner: str) -> None:
    model = get_preset(robot)
    grid = wall_with_gap(model.footprint.width - 0.1)
    plan = navigation_planner(planner, model, grid, unknown_is_occupied=True, time_budget_s=5.0)
    res = plan(START, GOAL, {}, Observation(t=0.0, pose=START, twist=Twist2D()))
    assert res.status == PlanStatus.NO_PATH_FOUND and res.path is None
    assert res.reason


def test_the_configuration_space_joins_only_what_the_footprint_can_drive() -> None:
    summit = get_preset("summit_xl")
    left, right = (2.0, 2.0, 0.0), (6.0, 2.0, 0.0)
    assert FootprintSpace.build(wall_with_gap(0.8), summit.footprint).connected(left, right)
    # wider than the inscribed disc (0.61 m) but not than the box with the voxel's growth
    narrow = FootprintSpace.build(wall_with_gap(0.65), summit.footprint)
    assert not narrow.connected(left, right)
    assert narrow.connected(left, (2.0, 2.0, math.pi))  # turning on the spot: headings wrap round
    assert narrow.component(2.0, 2.0, math.pi) == narrow.component(2.0, 2.0, -math.pi)
    # sound: every pose of a free voxel is free for the exact test
    exact = FootprintChecker(wall_with_gap(0.8), summit.footprint)
    space = FootprintSpace.build(wall_with_gap(0.8), summit.footprint)
    rng = np.random.default_rng(0)
    j, iy, ix = (a[:400] for a in np.nonzero(space.labels))
    pick = rng.permutation(len(j))
    for k in pick:
        x, y = (ix[k] + rng.uniform()) * space.cell_m, (iy[k] + rng.uniform()) * space.cell_m
        th = (j[k] + rng.uniform(-0.5, 0.5)) * 2.0 * math.pi / space.headings
        assert exact.pose_free_exact(x, y, th)


def test_the_bench_draws_only_queries_reachable_for_the_footprint() -> None:
    summit = get_preset("summit_xl")

    def sides(grid: OccupancyGrid) -> set[tuple[bool, bool]]:
        return {(q.start[0] < 4.0, q.goal[0] < 4.0) for q in robot_queries(grid, summit, 12, 0)}

    # a disc of the inscribed radius passes a 0.64 m gap (the lethal zone of the cost layer); the box not
    assert sides(wall_with_gap(0.64)) <= {(True, True), (False, False)}
    assert {(True, False), (False, True)} & sides(wall_with_gap(1.2))


def s_corridor() -> OccupancyGrid:
    """Two quarter annuli (radii 3–5 m) joined into an S, 10 m × 10 m: a left bend, then a right bend."""
    yy, xx = (np.mgrid[0:200, 0:200] + 0.5) * RES
    r1, r2 = np.hypot(xx - 5.0, yy - 1.0), np.hypot(xx - 5.0, yy - 9.0)
    free = ((r1 >= 3) & (r1 <= 5) & (xx >= 5) & (yy >= 1)) | ((r2 >= 3) & (r2 <= 5) & (xx <= 5) & (yy <= 9))
    return OccupancyGrid.from_array(~free, RES)


@pytest.mark.parametrize("robot", ["ackermann", "bi_steer"])
@pytest.mark.parametrize("reverse", [False, True])
def test_car_paths_on_a_curved_corridor_change_curvature_sign_at_most_once_per_2_m(
    robot: str, reverse: bool
) -> None:
    a, b = Pose2D(9.0, 1.5, math.pi / 2), Pose2D(1.0, 8.5, math.pi / 2)
    start, goal = (Pose2D(b.x, b.y, -b.yaw), Pose2D(a.x, a.y, -a.yaw)) if reverse else (a, b)
    req = PlanRequest(start, goal, grid=s_corridor(), robot=get_preset(robot), goal_tolerance_m=0.1,
                      time_budget_s=20.0)  # fmt: skip
    res = make_planner("kinematic").plan(req)
    assert res.ok, res.reason
    m = res.diagnostics["metrics"]
    assert m["kappa_sign_changes_max_2m"] <= 1
    assert m["kappa_sign_changes"] >= 1  # the S itself: one change (where the bends meet)
    assert m["max_abs_kappa"] <= 1.0 / res.diagnostics["min_turning_radius_m"] + 1e-6


def test_a_plan_free_only_within_the_tracking_margin_is_kept_as_tight_and_one_with_room_as_free() -> None:
    """The footprint check keeps `KEEP_MARGIN_M` round the footprint for the tracking error: a straight
    plan through a gap that leaves 4.5 cm a side is free but tight (planned again for room, which the map
    does not have, so kept and said so); the old check called it free. Through a wide gap it is free."""
    from gerona.planning.footprint_plan import KEEP_MARGIN_M

    summit = get_preset("summit_xl")
    a, b = Pose2D(2.0, 2.0, 0.0), Pose2D(6.0, 2.0, 0.0)
    req = PlanRequest(a, b, grid=wall_with_gap(0.70), robot=summit, goal_tolerance_m=0.1, time_budget_s=4.0)
    first = make_planner("grid").plan(req)
    assert first.ok
    res = with_footprint(first, req)
    fp = res.diagnostics["footprint"]
    assert res.ok and res.path is first.path
    assert fp["status"] == "tight" and fp["margin_m"] == KEEP_MARGIN_M
    assert 3.4 < fp["within_margin_at"][0] < 4.6  # at the gap
    wide = PlanRequest(a, b, grid=wall_with_gap(1.2), robot=summit, goal_tolerance_m=0.1)
    assert with_footprint(make_planner("grid").plan(wide), wide).diagnostics["footprint"]["status"] == "free"
