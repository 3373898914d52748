"""Pure pursuit's final approach: a robot that comes to the end of its path with a lateral offset pursues
the end point itself, so it ends within the goal tolerance (before, the look-ahead point ran on along the
last tangent beyond the end, and a bi-steer robot stopped 0.22–0.23 m from a goal with a 0.20 m
tolerance)."""

import math

import numpy as np
import pytest

from gerona.control import make_controller
from gerona.core import ControlStatus
from gerona.geometry import Pose2D, Twist2D
from gerona.observation import Observation
from gerona.path import PathSequence
from gerona.robots import get_preset


def drive_to_the_end(name: str, preset: str, start: tuple[float, float, float]) -> tuple[float, float]:
    """Follow the straight path (0, 0) → (3, 0) from ``start`` at v_n = 1 m/s with exact kinematics (a
    bi-steer robot: κ = 2 tan φ / l, a car: κ = tan φ / l) until the controller reports the end; returns
    (distance to the end point m, |heading error| rad)."""
    robot = get_preset(preset)
    ctrl = make_controller(name, robot)
    ctrl.set_desired_speed(1.0)
    ctrl.set_path(PathSequence.from_poses(np.column_stack((np.linspace(0.0, 3.0, 61), np.zeros(61)))))
    x, y, th = start
    t, dt, v = 0.0, 0.02, 0.0
    gain = 2.0 if preset == "bi_steer" else 1.0
    for _ in range(3000):
        out = ctrl.step(Observation(t, Pose2D(x, y, th), Twist2D(v, 0.0, 0.0)), dt)
        if out.status is ControlStatus.END_OF_PATH:
            break
        cmd = out.command
        v = cmd.v
        phi = cmd.steer_front if hasattr(cmd, "steer_front") else cmd.steer
        x, y = x + v * math.cos(th) * dt, y + v * math.sin(th) * dt
        th += v * gain * math.tan(phi) / robot.wheelbase_m * dt
        t += dt
    else:
        raise AssertionError("never came to the end of the path")
    return math.hypot(x - 3.0, y), abs(th)


@pytest.mark.parametrize(("name", "preset"), [("2steer_purepursuit", "bi_steer"),
                                              ("ackermann_purepursuit", "ackermann")])  # fmt: skip
def test_the_end_of_the_path_is_reached_from_a_lateral_offset(name: str, preset: str) -> None:
    """1 m before the end, 0.5 m aside: the old look-ahead beyond the end left 0.23 m (bi-steer)."""
    d, _ = drive_to_the_end(name, preset, (2.0, 0.5, 0.0))
    assert d < 0.15


def test_on_the_path_the_end_is_reached_along_it() -> None:
    """No offset: the robot drives straight onto the end point (the end point is on the tangent)."""
    d, yaw_err = drive_to_the_end("2steer_purepursuit", "bi_steer", (1.0, 0.0, 0.0))
    assert d < 0.06 and yaw_err < 1e-6
