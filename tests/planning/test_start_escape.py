"""Escape motions of the kinematic planner out of a start pose close to an obstacle (`start_escape`)."""

from __future__ import annotations

import math

import numpy as np

from gerona.core import PlanStatus
from gerona.geometry import Pose2D
from gerona.path import Path, PathSequence
from gerona.planning import OccupancyGrid, PlanRequest, make_planner
from gerona.planning.footprint_check import FootprintChecker, first_collision
from gerona.planning.start_escape import motion_free, pose_clearance
from gerona.robots.presets import get_preset

RES = 0.05
ROBOT = get_preset("summit_xl")  # 0.73 m × 0.61 m, reference point at the box centre


def post_room() -> OccupancyGrid:
    """A 6 m × 4 m room with a 0.3 m square post whose lower face is at y = 2.0 m, x 2.5 … 2.8 m."""
    occ = np.zeros((round(4.0 / RES), round(6.0 / RES)), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[round(2.0 / RES) : round(2.3 / RES), round(2.5 / RES) : round(2.8 / RES)] = True
    return OccupancyGrid.from_array(occ, RES)


def touching_start() -> Pose2D:
    """Facing +x with the footprint's left side 0.5 mm below the post (the post beside its front half)."""
    return Pose2D(2.45, 2.0 - 0.305 - 0.0005, 0.0)


def test_start_touching_a_post_is_free_but_closer_than_the_motion_growth() -> None:
    grid, start = post_room(), touching_start()
    checker = FootprintChecker(grid, ROBOT.footprint)
    clear = pose_clearance(checker, start.x, start.y, start.yaw)
    assert 0.0 <= clear < 0.001
    # driving straight along the post: free (the swept box, exactly), though each sample grown is not
    assert motion_free(checker, (start.x, start.y, start.yaw), 0.0, -0.3, 0.0, clear, 0.06)
    assert not checker.pose_free(start.x - 0.03, start.y, start.yaw, 0.03)


def test_kinematic_plan_leaves_a_start_inside_the_margin() -> None:
    """A start 0.5 mm from a post: inside the 5 cm margin (the search saw an invalid start) and closer than
    the growth of its motion checks (no motion was free even without the margin); the escape motions,
    checked for the bare footprint, leave it."""
    grid, start = post_room(), touching_start()
    goal = Pose2D(1.0, 1.0, math.pi)
    for margin in (0.05, 0.0):
        req = PlanRequest(start=start, goal=goal, grid=grid, robot=ROBOT, time_budget_s=30.0,
                          goal_tolerance_m=0.05, goal_tolerance_rad=0.1,
                          options={"collision_margin_m": margin, "max_expansions": 20_000})  # fmt: skip
        res = make_planner("kinematic").plan(req)
        assert res.status is PlanStatus.SUCCESS, (margin, res.reason)
        first = res.path[0]
        assert math.hypot(first.x[0] - start.x, first.y[0] - start.y) < 1e-6


def test_a_plan_that_leaves_by_an_escape_is_not_smoothed() -> None:
    """The escape is driven as it was checked: straight along the start heading, 0.5 mm beside the post
    (the smoother bent a Summit XL's escape by 3° at 7 mm from a post of tb3_sandbox: it hit the post)."""
    grid, start = post_room(), touching_start()
    req = PlanRequest(start=start, goal=Pose2D(1.0, 1.0, math.pi), grid=grid, robot=ROBOT, time_budget_s=30.0,
                      options={"collision_margin_m": 0.05, "max_expansions": 20_000})  # fmt: skip
    res = make_planner("kinematic").plan(req)
    assert res.ok and res.diagnostics["start_escape"] is True
    first = res.path[0]
    k = np.searchsorted(first.s, 0.04)  # the first few cm: along the start heading, to the millimetre
    dx, dy = first.x[: k + 1] - start.x, first.y[: k + 1] - start.y
    off = -dx * math.sin(start.yaw) + dy * math.cos(start.yaw)
    assert np.abs(off).max() < 1e-3
    assert "smoothing" not in res.diagnostics


def test_kinematic_plan_still_refuses_a_colliding_start() -> None:
    grid = post_room()
    start = Pose2D(2.45, 2.0 - 0.305 + 0.01, 0.0)  # the footprint 1 cm into the post
    req = PlanRequest(start=start, goal=Pose2D(1.0, 1.0, 0.0), grid=grid, robot=ROBOT, time_budget_s=10.0,
                      options={"collision_margin_m": 0.05})  # fmt: skip
    assert make_planner("kinematic").plan(req).status is PlanStatus.INVALID_START


def test_first_collision_checks_a_straight_start_along_a_post_exactly() -> None:
    """A path that starts straight along the post, 0.5 mm beside it, is free (its swept box); each pose
    grown by half the sample spacing was not."""
    grid, start = post_room(), touching_start()
    checker = FootprintChecker(grid, ROBOT.footprint)
    xs = np.linspace(start.x, start.x - 1.0, 21)
    seq = PathSequence([Path(np.column_stack((xs, np.full_like(xs, start.y))), forward=False)])
    assert first_collision(seq, checker, grid.origin) is None
    into = Pose2D(start.x, start.y + 0.01, 0.0)
    seq = PathSequence([Path(np.column_stack((xs, np.full_like(xs, into.y))), forward=False)])
    assert first_collision(seq, checker, grid.origin) is not None
