"""Pure pursuit looks ahead by the speed it drives, not by the desired one: a robot that a speed limit (the
navigator's narrow-passage limit, 0.12 m/s beside obstacles) keeps slow does not aim 0.8 m down the path
and cut a corner it has not reached (tb3_sandbox, differential preset, seed 0, queries 283 and 1353: the
collision box stopped it heading into a pillar corner the plan went round; blocked or timed out after the
recoveries, both reached with no recovery since)."""

import math

import numpy as np
import pytest

from gerona.control import make_controller
from gerona.geometry import Pose2D, Twist2D
from gerona.observation import Observation
from gerona.path import PathSequence
from gerona.robots import get_preset


def _yaw_rate_before_a_corner(name: str, preset: str, measured_mps: float) -> tuple[float, float]:
    """(command speed m/s, its curvature 1/m) 0.6 m before a left corner of an L-shaped path, the robot on
    the path and aligned with it, v_n = 1 m/s, driving at ``measured_mps``."""
    robot = get_preset(preset)
    ctrl = make_controller(name, robot)
    ctrl.set_desired_speed(1.0)
    leg = np.linspace(0.0, 1.0, 21)
    xy = np.vstack((np.column_stack((leg, 0.0 * leg)), np.column_stack((np.ones(20), leg[1:]))))
    ctrl.set_path(PathSequence.from_poses(xy))
    out = ctrl.step(Observation(0.0, Pose2D(0.4, 0.0, 0.0), Twist2D(measured_mps, 0.0, 0.0)), 0.02)
    cmd = out.command
    if hasattr(cmd, "omega"):
        return cmd.v, cmd.omega / cmd.v
    phi = cmd.steer_front if hasattr(cmd, "steer_front") else cmd.steer
    gain = 2.0 if preset == "bi_steer" else 1.0
    return cmd.v, gain * math.tan(phi) / robot.wheelbase_m


@pytest.mark.parametrize(("name", "preset"), [("unicycle_purepursuit", "differential"),
                                              ("2steer_purepursuit", "bi_steer"),
                                              ("ackermann_purepursuit", "ackermann")])  # fmt: skip
def test_a_slow_robot_does_not_turn_before_the_corner(name: str, preset: str) -> None:
    _, kappa_slow = _yaw_rate_before_a_corner(name, preset, 0.12)
    _, kappa_fast = _yaw_rate_before_a_corner(name, preset, 1.0)
    assert abs(kappa_slow) < 0.05  # the look-ahead point (0.4 m, the floor) is still on the first leg
    assert kappa_fast > 0.5  # at speed it turns in early, as before (0.8 m ahead: round the corner)
