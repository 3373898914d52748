"""Brake or pass for pedestrians in view (`gerona.safety.crossing`): a pedestrian the robot clears with a
margin is passed, one it cannot is stopped for with the whole footprint outside its lane, a walker going
away or along the path releases the robot, and an unconfirmed mover only slows it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gerona.core import make_params
from gerona.errors import ConfigError
from gerona.following import FollowingParams
from gerona.robots import presets
from gerona.safety.collision_box import CollisionAvoider
from gerona.safety.crossing import CrossingParams, CrossingRule, Pedestrian, travel_time_s

ROBOT = presets.summit_xl()
FRONT = float(np.max(ROBOT.footprint.vertices[:, 0]))
PATH = np.column_stack((np.linspace(0.0, 20.0, 201), np.zeros(201)))  # straight ahead, robot frame


def _pedestrian(x: float, y: float) -> np.ndarray:
    """The near half of a 0.3 m pedestrian centred at (x, y), as the lidar sees it from the origin."""
    a = np.linspace(math.pi / 2, 3 * math.pi / 2, 9) + math.atan2(y, x)
    return np.column_stack((x + 0.3 * np.cos(a), y + 0.3 * np.sin(a)))


def _rule(**kw: float) -> CrossingRule:
    return CrossingRule(CrossingParams(**kw), ROBOT)


def _one(x: float, y: float, vel: tuple[float, float], speed: float, *, hits: int = 6) -> tuple[str, float]:
    lim = _rule().limit(PATH, speed, speed, [Pedestrian(_pedestrian(x, y), vel, 7, hits)])
    return dict(lim.actions)[7], lim.speed_mps


def test_a_pedestrian_the_robot_clears_with_a_margin_is_passed_and_not_braked_for() -> None:
    # 3 m ahead, 4 m to the side, 1 m/s across: it reaches the swath in ≈ 2.9 s, the robot's rear is past its
    # lane in ≈ 1.5 s at 2.5 m/s — a post-encroachment time above the 1 s margin
    rule = _rule()
    lim = rule.limit(PATH, 2.5, 2.5, [Pedestrian(_pedestrian(3.0, -4.0), (0.0, 1.0), 7, 6)])
    assert dict(lim.actions)[7] == "pass"
    assert math.isinf(lim.speed_mps)
    assert lim.passed == frozenset({7})  # its predictions leave the collision box's cloud
    # the same pedestrian, robot slower (1.0 m/s): the rear clears the lane only ≈ 0.1 s before it arrives
    assert _one(3.0, -4.0, (0.0, 1.0), 1.0)[0] == "yield"


def test_a_pedestrian_the_robot_cannot_pass_is_stopped_for_outside_its_lane() -> None:
    rule = _rule()
    action, v = _one(2.3, -1.5, (0.0, 1.3), 2.5)  # reaches the swath in 0.4 s: no pass
    assert action == "yield"
    # the stopping law brings the front to rest stop_margin_m before the lane (its centre ± r_p)
    centre_x = float(_pedestrian(2.3, -1.5)[:, 0].mean())
    s_stop = centre_x - 0.3 - FRONT - rule.params.stop_margin_m
    t, a = CollisionAvoider().latency(ROBOT), ROBOT.limits.decel_mps2
    assert v * t + v * v / (2.0 * a) == pytest.approx(s_stop, abs=1e-6)
    assert v < 2.5
    # where it stopped, it waits (limit 0) while the pedestrian is in the way
    pts = _pedestrian(2.0, -0.4)
    pts[:, 0] += FRONT + rule.params.stop_margin_m + 0.3 - pts[:, 0].mean()  # its lane begins at the line
    held = rule.limit(PATH, 0.0, 2.5, [Pedestrian(pts, (0.0, 1.3), 7, 9)])
    assert held.speed_mps == pytest.approx(0.0, abs=1e-9) and dict(held.actions)[7] == "yield"


def test_a_pedestrian_walking_away_along_the_path_or_already_past_releases_the_robot() -> None:
    assert _one(4.0, -1.5, (0.0, -1.3), 2.5) == ("clear", math.inf)  # walking away from the path
    assert _one(4.0, -1.5, (1.3, 0.2), 2.5) == ("clear", math.inf)  # walking along it
    assert _one(4.0, 1.2, (0.0, 1.3), 0.0) == ("clear", math.inf)  # crossed, going on: the robot may go
    assert _one(12.0, -1.5, (0.0, 1.3), 2.5) == ("clear", math.inf)  # across and gone before it gets there


def test_in_the_lane_or_unable_to_stop_before_it_the_robot_drives_on_rather_than_stop_in_it() -> None:
    # its lane begins 0.35 m ahead of the front at 2.5 m/s (1.3 m to stop); the rear is out of the lane
    # 0.64 s later, the pedestrian reaches the swath in 1.0 s: stopping would leave the robot in the lane
    action, v = _one(FRONT + 0.65, -2.1, (0.0, 1.3), 2.5)
    assert (action, v) == ("pass", math.inf)
    # the same, the pedestrian 0.4 s from the swath: no pass is possible, the robot brakes
    assert _one(FRONT + 0.65, -1.3, (0.0, 1.3), 2.5) == ("yield", 0.0)


def test_an_unconfirmed_mover_near_the_path_only_slows_the_robot() -> None:
    rule = _rule()
    ped = Pedestrian(_pedestrian(2.3, -1.75), (-0.99, 0.64), 7, 2)  # a heading not to trust
    lim = rule.limit(PATH, 2.5, 2.5, (), [ped])
    assert dict(lim.actions)[7] == "precaution"
    assert rule.params.precaution_min_speed_mps <= lim.speed_mps < 2.5
    # the stopping law with the scans still needed to confirm it (2 of 4 at 10 Hz) added to the latency
    s_stop = float(ped.points[:, 0].min()) - FRONT - rule.params.stop_margin_m
    t, a = rule.reaction_s + 0.2, ROBOT.limits.decel_mps2
    v = lim.speed_mps
    assert v * t + v * v / (2.0 * a) == pytest.approx(s_stop, abs=1e-6)
    near = Pedestrian(_pedestrian(FRONT + 0.8, -1.0), (0.0, 1.3), 7, 3)
    floor = rule.params.precaution_min_speed_mps
    assert rule.limit(PATH, 2.5, 2.5, (), [near]).speed_mps == floor  # a slow-down, not a stop
    far = Pedestrian(_pedestrian(2.3, -5.0), (0.0, 1.3), 7, 2)
    assert math.isinf(rule.limit(PATH, 2.5, 2.5, (), [far]).speed_mps)  # out of a walker's reach


def test_travel_time_accelerates_to_the_cruise_speed() -> None:
    assert travel_time_s(0.0, 1.0, 2.0, 3.0) == 0.0
    assert travel_time_s(4.0, 2.0, 2.0, 3.0) == pytest.approx(2.0)
    assert travel_time_s(1.5, 0.0, 3.0, 3.0) == pytest.approx(1.0)  # 1.5 m = a t²/2
    assert travel_time_s(3.0, 0.0, 3.0, 3.0) == pytest.approx(1.5)  # ramp 1 s / 1.5 m, then 0.5 s
    assert math.isinf(travel_time_s(1.0, 0.0, 0.0, 3.0))


def test_the_parameters_are_checked_by_name() -> None:
    bad_values = ({"pass_margin_s": -1.0}, {"horizon_s": 0.0}, {"enabled": "yes"}, {"step_s": math.inf})
    for bad in bad_values:
        with pytest.raises(ConfigError, match=r"following\.crossing"):
            CrossingParams(**bad)  # type: ignore[arg-type]
    assert FollowingParams().crossing.enabled  # on by default
    p = make_params(FollowingParams, {"crossing": {"pass_margin_s": 1.5}})
    assert p.crossing == CrossingParams(pass_margin_s=1.5)
    with pytest.raises(ConfigError, match="crossing"):
        make_params(FollowingParams, {"crossing": {"no_such": 1}})
