"""The navigator slows where the footprint has a few centimetres of room (the narrow-passage speed limit of
`gerona.control.speed_clearance`, on by default): between the faces of a corridor 5 cm wider than the robot
on either side its speed stays near the limit's slow speed, and it still reaches the goal. Synthetic robot,
the corridor's faces as the sensed cloud."""

import math

import numpy as np
import pytest

from gerona.control import make_controller
from gerona.core import NavStatus
from gerona.errors import ConfigError
from gerona.geometry import Pose2D
from gerona.navigation import Follower, Navigator, NavigatorOptions
from gerona.navigation.options import navigator_options
from gerona.robots import get_preset
from navigation.synthetic import SyntheticRobot
from navigation.test_start_turn_room import Y0, LinePlanner, corridor

ROBOT = get_preset("differential")  # 0.4 m wide


def run(options: NavigatorOptions) -> tuple[NavStatus, float]:
    """Drive the corridor (0.25 m either side of its centre line) from x = 0.6 m to 5.4 m; the status and
    the highest speed between x = 2 m and 4 m."""
    grid, faces = corridor(0.25)
    ctrl = make_controller("unicycle_purepursuit", ROBOT)
    ctrl.set_desired_speed(0.8)
    nav = Navigator(ROBOT, Follower(ROBOT, ctrl), plan=LinePlanner(), grid=grid, options=options)
    bot = SyntheticRobot(ROBOT, Pose2D(0.6, Y0, 0.0), faces)
    nav.navigate_to(Pose2D(5.4, Y0, 0.0), failure_mode="replan")
    obs, top = bot.observation(), 0.0
    while bot.t < 120.0:
        out = nav.step(obs, bot.t)
        if out.result is not None:
            return out.result.status, top
        obs = bot.step(out.command)
        if 2.0 < bot.pose.x < 4.0:
            top = max(top, math.hypot(bot.twist.vx, bot.twist.vy))
    pytest.fail("no result")


def test_a_passage_with_centimetres_of_room_is_driven_slowly_and_the_goal_reached() -> None:
    status, top = run(NavigatorOptions())
    assert status is NavStatus.SUCCESS
    p = NavigatorOptions().narrow_speed
    assert p is not None
    cap = p.slow_speed_mps + (0.8 - p.slow_speed_mps) * 0.05 / p.clearance_full_m
    assert top <= cap + 1e-6 and top < 0.3  # the old navigator drove the corridor at 0.8 m/s


def test_the_limit_can_be_switched_off() -> None:
    status, top = run(NavigatorOptions(narrow_speed=None))
    assert status is NavStatus.SUCCESS
    assert top > 0.7


def test_scenario_settings_of_the_limit_are_checked_by_name() -> None:
    o = navigator_options({"narrow_speed": {"clearance_full_m": 0.4, "slow_speed_mps": 0.2}})
    assert o.narrow_speed is not None and o.narrow_speed.clearance_full_m == 0.4
    assert navigator_options({"narrow_speed": None}).narrow_speed is None
    with pytest.raises(ConfigError, match=r"navigator\.narrow_speed.*speed"):
        navigator_options({"narrow_speed": {"speed": 1.0}})
    with pytest.raises(ConfigError, match="slow_speed_mps"):
        navigator_options({"narrow_speed": {"slow_speed_mps": 0.0}})
    assert np.isfinite(NavigatorOptions().narrow_speed.lookahead_m)  # type: ignore[union-attr]
