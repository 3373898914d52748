"""The start turn where the map leaves little room: a turn the usual margin refuses but the map's cells
allow (the tight check) is made; one that does not fit at all is a named block, never the path followed
anyway (a controller converging from a heading error swings the body through the walls the turn was refused
for). Synthetic robot, a corridor of map cells, its faces as the sensed cloud."""

import math

import numpy as np
import pytest

from gerona.control import make_controller
from gerona.core import Feedback, NavStatus, PlanStatus
from gerona.geometry import Pose2D
from gerona.navigation import Follower, Navigator
from gerona.path import PathSequence
from gerona.planning import OccupancyGrid, PlanResult
from gerona.robots import get_preset
from navigation.synthetic import SyntheticRobot, wall

ROBOT = get_preset("differential")  # 0.5 m × 0.4 m: it sweeps a circle of 0.32 m turning on the spot
RES = 0.05
Y0 = 1.0  # the corridor's centre line


def corridor(half_width_m: float) -> tuple[OccupancyGrid, np.ndarray]:
    """A corridor along x of ``half_width_m`` either side of y = Y0 (cell faces on it), 6 m long, and the
    points of its two faces."""
    rows = np.arange(40) * RES  # the cells' lower edges
    occ = np.zeros((40, 120), dtype=bool)
    occ[(rows + RES <= Y0 - half_width_m + 1e-9) | (rows >= Y0 + half_width_m - 1e-9), :] = True
    grid = OccupancyGrid.from_array(occ, RES)
    faces = np.vstack([wall(0.0, Y0 - half_width_m, 6.0, Y0 - half_width_m),
                       wall(0.0, Y0 + half_width_m, 6.0, Y0 + half_width_m)])  # fmt: skip
    return grid, faces


class LinePlanner:
    """The straight line to the goal."""

    def __call__(self, start, goal, options, obs):  # type: ignore[no-untyped-def]
        xy = np.column_stack([np.linspace(start.x, goal.x, 60), np.linspace(start.y, goal.y, 60)])
        return PlanResult(PlanStatus.SUCCESS, PathSequence.from_poses(xy), "ok")


def drive(half_width_m: float, goal: Pose2D, t_max: float = 120.0):  # type: ignore[no-untyped-def]
    grid, faces = corridor(half_width_m)
    ctrl = make_controller("unicycle_purepursuit", ROBOT)
    ctrl.set_desired_speed(0.8)
    nav = Navigator(ROBOT, Follower(ROBOT, ctrl), plan=LinePlanner(), grid=grid, replan_period_s=0.1)
    bot = SyntheticRobot(ROBOT, Pose2D(3.0, Y0, 0.0), faces)
    nav.navigate_to(goal, failure_mode="replan")
    obs, events, reach = bot.observation(), [], 0.0
    v = ROBOT.footprint.vertices
    while bot.t < t_max:
        out = nav.step(obs, bot.t)
        events.extend(out.events)
        c, s = math.cos(bot.pose.yaw), math.sin(bot.pose.yaw)
        reach = max(reach, float(np.max(np.abs(bot.pose.y + s * v[:, 0] + c * v[:, 1] - Y0))))
        if out.result is not None:
            return out.result, events, reach
        obs = bot.step(out.command)
    pytest.fail("no result")


def test_a_turn_that_fits_only_without_the_usual_margin_is_made_and_the_goal_reached() -> None:
    # 0.35 m either side: 0.03 m round the turn's 0.32 m circle, less than the 0.05 m margin
    res, events, reach = drive(0.35, Pose2D(1.0, Y0, math.pi))
    assert res.status is NavStatus.SUCCESS, res.reason
    assert reach < 0.35  # the footprint never entered a wall
    assert any(e.kind is Feedback.ROTATING and "done" in e.reason for e in events)
    assert not any(e.kind is Feedback.BLOCKED for e in events)  # the old one refused it and stood 10 s


def test_a_start_turn_that_does_not_fit_is_a_named_block_not_a_drive_into_the_wall() -> None:
    # 0.3 m either side: the 0.4 m wide robot fits, its turn (0.32 m) does not, ahead, behind or anywhere
    res, events, reach = drive(0.3, Pose2D(1.0, Y0, math.pi))
    assert res.status is NavStatus.BLOCKED and res.reason.startswith("stuck after recovery")
    assert "no room to turn" in next(e.reason for e in events if e.kind is Feedback.BLOCKED)
    assert reach < 0.3  # the old navigator followed the path behind it and swung into the wall
    assert any(e.kind is Feedback.RECOVERY for e in events)  # recoveries were tried first
