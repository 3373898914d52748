"""The speed is capped to stop at a cusp: the direction flips there (the original's goal distance of
eq. 3.8 is to its subpath's end). Before, only the goal term braked, for the end of the whole path: a
car reversed the 0.25 m of a manoeuvre's first segment at 0.95 m/s and overshot the cusp by 0.11 m, in
reverse, into a pillar its lidar's blind sector hid (tb3_sandbox, Ackermann, query 832 of seed 0)."""

import math

import numpy as np
import pytest

from gerona.control import make_controller
from gerona.core import ControlStatus
from gerona.geometry import Pose2D, Twist2D
from gerona.observation import Observation
from gerona.path import Path, PathSequence
from gerona.robots import get_preset


def manoeuvre(reverse_m: float = 0.25) -> PathSequence:
    """``reverse_m`` straight back along −x from the origin, then 3 m forward along +y (a cusp)."""
    n = max(2, round(reverse_m / 0.01) + 1)
    back = Path(np.column_stack((np.linspace(0.0, -reverse_m, n), np.zeros(n))), forward=False)
    ahead = Path(np.column_stack((np.full(61, -reverse_m), np.linspace(0.0, 3.0, 61))))
    return PathSequence([back, ahead])


def reached(family: str, preset: str = "ackermann") -> tuple[float, float]:
    """Drive the manoeuvre with exact car kinematics and a 2 m/s² acceleration limit on the speed; returns
    how far (m) the car reversed (the cusp is 0.25 m back) and when (s) it started forward."""
    robot = get_preset(preset)
    ctrl = make_controller(family, robot)
    ctrl.set_desired_speed(1.0)
    ctrl.set_path(manoeuvre())
    x, y, th, v, dt, t = 0.0, 0.0, 0.0, 0.0, 0.02, 0.0
    most_back = 0.0
    for _ in range(400):
        out = ctrl.step(Observation(t, Pose2D(x, y, th), Twist2D(v, 0.0, 0.0)), dt)
        if out.status is ControlStatus.END_OF_PATH:
            break
        cmd = out.command
        v += max(-2.0 * dt, min(2.0 * dt, cmd.v - v))
        x, y = x + v * math.cos(th) * dt, y + v * math.sin(th) * dt
        th += v * math.tan(cmd.steer) / robot.wheelbase_m * dt
        most_back = min(most_back, x)
        t += dt
        if ctrl.segment_index == 1 and v > 0.0:
            break
    return -most_back, t


@pytest.mark.parametrize("family", ["pure_pursuit", "stanley", "orthexp"])
def test_a_car_stops_at_the_cusp(family: str) -> None:
    """The old law reached the cusp at ≈ 0.85 m/s and went on 0.13 m backwards; a switch to the next
    segment 5 cm before the cusp would start it as much too early; the goal term of eq. (3.8) alone crawls
    onto it (3.4 s)."""
    back_m, t_s = reached(family)
    assert 0.25 - 0.025 < back_m < 0.25 + 0.03
    assert t_s < 1.5


def test_the_stop_distance_is_the_next_cusp_and_caps_the_speed() -> None:
    ctrl = make_controller("pure_pursuit", get_preset("ackermann"))
    ctrl.set_path(manoeuvre(1.0))
    ctrl.step(Observation(0.0, Pose2D(-0.6, 0.0, 0.0), Twist2D()), 0.02)
    proj = ctrl.last_projection
    assert proj is not None
    assert ctrl.stop_distance(proj) == pytest.approx(0.4, abs=0.02)  # not 0.4 + 3 m
    assert ctrl.cusp_speed_cap(proj) == pytest.approx(math.sqrt(2.0 * 1.0 * 0.4), abs=0.03)


def test_segments_in_one_direction_brake_for_the_path_end() -> None:
    a = Path(np.column_stack((np.linspace(0.0, 1.0, 21), np.zeros(21))))
    b = Path(np.column_stack((np.linspace(1.0, 3.0, 41), np.zeros(41))))
    ctrl = make_controller("pure_pursuit", get_preset("ackermann"))
    ctrl.set_path(PathSequence([a, b]))
    ctrl.step(Observation(0.0, Pose2D(0.5, 0.0, 0.0), Twist2D()), 0.02)
    proj = ctrl.last_projection
    assert proj is not None
    assert ctrl.stop_distance(proj) == pytest.approx(2.5, abs=0.02)
    assert ctrl.cusp_speed_cap(proj) == math.inf
