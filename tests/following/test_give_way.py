"""Giving way (`gerona.following.give_way`): a person walking at the robot finds it out of their swath."""

from __future__ import annotations

import math
from typing import Any

import pytest

from gerona.core import make_params
from gerona.errors import ConfigError
from gerona.following import FollowingParams
from gerona.following.give_way import GiveWayParams, give_way_command, give_way_goal, out_of_track
from gerona.robots import presets
from gerona.robots.kinematics import OmniCommand, VelocityCommand
from gerona.sim.follow import follow
from gerona.sim.scenario import parse_scenario

ROBOT = presets.summit_xl()
P = GiveWayParams()


def test_a_person_walking_at_the_robot_is_given_way_to_the_side_it_is_on() -> None:
    goal = give_way_goal(ROBOT, (6.0, 0.1), (-2.0, 0.0), P)  # head-on, the line 0.1 m to the robot's left
    assert goal is not None
    gx, gy = goal
    assert gx == pytest.approx(0.0, abs=1e-9) and gy < 0.0  # to the right, out of the band
    half_width = 0.5 * ROBOT.footprint.width
    assert gy == pytest.approx(0.1 - (P.person_radius_m + P.margin_m) - half_width)
    # from behind, at an angle, walking away, too slow, too far off in time, or passing wide: nothing
    assert give_way_goal(ROBOT, (-4.0, 0.0), (2.0, 0.0), P) is not None
    assert give_way_goal(ROBOT, (6.0, 0.0), (2.0, 0.0), P) is None
    assert give_way_goal(ROBOT, (6.0, 0.0), (-0.3, 0.0), P) is None
    assert give_way_goal(ROBOT, (20.0, 0.0), (-2.0, 0.0), P) is None
    assert give_way_goal(ROBOT, (6.0, 2.0), (-2.0, 0.0), P) is None
    # a crossing pedestrian whose lane the robot waits outside of is no one to give way to
    front = 0.5 * ROBOT.footprint.length
    assert give_way_goal(ROBOT, (front + 0.3 + 0.3, -2.0), (0.0, 1.3), P) is None


def test_the_way_out_of_a_track_is_the_shortest_move_out_of_its_band() -> None:
    half_width = 0.5 * ROBOT.footprint.width
    band = P.person_radius_m + P.margin_m
    # a track 2 m ahead along the robot's heading, 5 cm to its left: the robot stands in its band
    goal = out_of_track(ROBOT, (2.0, 0.05), (2.4, 0.0), P)
    assert goal is not None and goal[0] == pytest.approx(0.0, abs=1e-9)
    assert goal[1] == pytest.approx(-(band + half_width - 0.05))  # to its side of the track, out of the band
    assert out_of_track(ROBOT, (2.0, band + half_width + 0.01), (2.4, 0.0), P) is None  # beside it already
    assert out_of_track(ROBOT, (2.0, 0.0), (0.0, 0.0), P) is None  # no track to leave


def test_the_step_aside_is_a_command_the_robot_can_drive() -> None:
    cmd = give_way_command(ROBOT, (0.0, -0.8), P)
    assert isinstance(cmd, VelocityCommand) and cmd.omega < 0.0 and abs(cmd.v) < 1e-6  # turns first
    ahead = give_way_command(ROBOT, (0.8, -0.1), P)
    assert isinstance(ahead, VelocityCommand) and ahead.v > 0.5
    behind = give_way_command(ROBOT, (-0.8, -0.1), P)
    assert isinstance(behind, VelocityCommand) and behind.v < -0.5  # backwards is nearer the heading
    omni = give_way_command(presets.get_preset("omni"), (0.0, 0.8), P)
    assert isinstance(omni, OmniCommand) and omni.vy > 0.5 and abs(omni.vx) < 1e-9
    assert give_way_command(presets.get_preset("ackermann"), (0.0, 0.8), P) is None  # it holds
    with pytest.raises(ConfigError, match="give_way"):
        make_params(FollowingParams, {"give_way": {"speed_mps": -1.0}})
    assert not FollowingParams().give_way.enabled  # opt-in (docs/vehicle-model.md: measured costs)


def _head_on(give_way: bool) -> Any:
    # the robot waits where the person, coming back along the path, will run: the person starts 14 m ahead
    # and jogs at the robot at 2.2 m/s
    data: dict[str, Any] = {
        "name": "head_on",
        "robot": {"preset": "summit_xl", "controller_icr": "grass"},
        "terrain": "grass",
        "path": {"points": [[14.0, 0.0], [-30.0, 0.0]]},
        "start": {"x": 0.0, "y": 0.0, "yaw": 0.0},
        "controller": "kinematic_hbz_tt",
        "speed": 2.9,
        "target": {"legs": [{"speed_mps": 2.2, "duration_s": 40.0}], "detector": {"miss_probability": 0.0}},
        "following": {"desired_distance_m": 2.0, "give_way": {"enabled": give_way}},
        "sensors": {"lidar": {"range_max_m": 12.0, "fov_deg": 270, "resolution_deg": 1.0, "rate_hz": 10}},
        "sim": {"duration_s": 14.0},
    }
    return follow(parse_scenario(data))


def test_the_person_coming_back_at_the_waiting_robot_does_not_run_into_it() -> None:
    assert _head_on(False).summary["collisions"] == 1  # it stood in the person's way
    run = _head_on(True)
    assert run.summary["collisions"] == 0
    assert run.summary["status"] == "completed"
    assert run.summary["min_gap_m"] > 0.6
    tr = run.trajectory
    assert float(tr["x"][-1]) < -3.0  # and then followed the person the other way
    assert math.isfinite(run.summary["mean_abs_gap_error_m"])
