"""The collision box also checks the static map's occupied cells while the robot backs up: a pillar in the
lidar's blind sector behind the robot (no cloud point) stops a reversing command."""

import math

import numpy as np

from gerona.control import make_controller
from gerona.core import ControlStatus
from gerona.geometry import Pose2D, Twist2D
from gerona.navigation import Follower, Navigator
from gerona.observation import Observation
from gerona.planning.grid import OccupancyGrid
from gerona.robots import BiSteerCommand, OmniCommand, VelocityCommand, get_preset
from gerona.safety.collision_box import CollisionAvoider

POSE = Pose2D(2.0, 1.0, math.pi / 2)  # facing +y: "behind" is −y


def _grid_with_pillar(x_m: float, y_m: float) -> OccupancyGrid:
    occ = np.zeros((80, 80), dtype=bool)  # 4 m × 4 m at 5 cm, origin (0, 0)
    occ[int(y_m / 0.05), int(x_m / 0.05)] = True
    return OccupancyGrid.from_array(occ, 0.05)


def _obs(v: float) -> Observation:
    return Observation(0.0, POSE, Twist2D(v, 0.0, 0.0), obstacles=np.zeros((0, 2)))


def test_a_mapped_pillar_behind_stops_a_reversing_command_the_lidar_cannot_see() -> None:
    robot = get_preset("bi_steer")
    grid = _grid_with_pillar(2.02, 0.52)  # 0.48 m behind the reference point
    a = CollisionAvoider()
    back = BiSteerCommand(-0.5, 0.0, 0.0)
    assert a.filter(back, _obs(-0.5), robot)[1] is ControlStatus.OKAY  # the cloud alone: blind
    a.set_map(grid)
    assert a.filter(back, _obs(-0.5), robot)[1] is ControlStatus.OBSTACLE
    assert a.filter(BiSteerCommand(0.5, 0.0, 0.0), _obs(0.5), robot)[1] is ControlStatus.OKAY
    a.set_map(_grid_with_pillar(2.9, 0.52))  # beside the reverse sweep: no stop
    assert a.filter(back, _obs(-0.5), robot)[1] is ControlStatus.OKAY
    a.set_map(None)
    assert a.filter(back, _obs(-0.5), robot)[1] is ControlStatus.OKAY


def test_backs_up_is_a_motion_into_the_rear_half_plane() -> None:
    omni, bi = get_preset("omni"), get_preset("bi_steer")
    assert CollisionAvoider.backs_up(OmniCommand(-0.3, 0.5, 0.0), omni)
    assert not CollisionAvoider.backs_up(OmniCommand(0.3, -0.5, 0.0), omni)
    assert not CollisionAvoider.backs_up(OmniCommand(0.0, 0.0, 1.0), omni)
    assert CollisionAvoider.backs_up(BiSteerCommand(-0.2, 0.1, -0.1), bi)
    assert not CollisionAvoider.backs_up(BiSteerCommand(0.2, 0.1, -0.1), bi)


def test_the_navigator_gives_its_map_to_the_collision_box() -> None:
    robot = get_preset("differential")
    avoider = CollisionAvoider()
    follower = Follower(robot, make_controller("unicycle_purepursuit", robot), avoider=avoider)
    Navigator(robot, follower, grid=_grid_with_pillar(2.02, 0.52))
    assert avoider.filter(VelocityCommand(-0.5, 0.0), _obs(-0.5), robot)[1] is ControlStatus.OBSTACLE
