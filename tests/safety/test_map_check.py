"""The collision box also checks the static map's occupied cells while the robot backs up: a pillar in the
lidar's blind sector behind the robot (no cloud point) stops a reversing command."""

import math

import numpy as np
import pytest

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
    grid = _grid_with_pillar(2.02, 0.67)  # cell centre 0.325 m behind the reference point, 0.075 m behind
    a = CollisionAvoider()                # the rear: within the stopping distance at 0.5 m/s
    back = BiSteerCommand(-0.5, 0.0, 0.0)
    assert a.filter(back, _obs(-0.5), robot)[1] is ControlStatus.OKAY  # the cloud alone: blind
    a.set_map(grid)
    assert a.filter(back, _obs(-0.5), robot)[1] is ControlStatus.OBSTACLE
    assert a.filter(BiSteerCommand(0.5, 0.0, 0.0), _obs(0.5), robot)[1] is ControlStatus.OKAY
    a.set_map(_grid_with_pillar(2.9, 0.67))  # beside the reverse sweep: no stop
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
    Navigator(robot, follower, grid=_grid_with_pillar(2.02, 0.67))
    assert avoider.filter(VelocityCommand(-0.5, 0.0), _obs(-0.5), robot)[1] is ControlStatus.OBSTACLE


def _reverse_towards(avoider: CollisionAvoider, robot, target_gap_m: float | None) -> tuple[float, int]:
    """Back the bi-steer preset up along −y (1 cm cells below it: the pillar cell at y ∈ [0, 0.05]) from
    0.4 m beyond the pillar's edge at up to 0.5 m/s; with ``target_gap_m`` a planned cusp that far from
    the pillar's edge, approached with the cusp braking √(2·a·d) (a = 1 m/s²), else straight on. The speed
    follows the filtered command one cycle late, within the deceleration limit. Returns (the smallest gap
    between the rear and the pillar's edge, m; the cycles the box stopped)."""
    rear = float(-robot.footprint.vertices[:, 0].min())
    y, v, pending, stops, gap_min = 0.05 + rear + 0.4, 0.0, 0.0, 0, math.inf
    dt, decel = 0.02, robot.limits.decel_mps2
    for _ in range(400):
        gap = y - rear - 0.05
        gap_min = min(gap_min, gap)
        want = 0.5 if target_gap_m is None else min(0.5, math.sqrt(2.0 * max(gap - target_gap_m, 0.0)))
        obs = Observation(0.0, Pose2D(2.0, y, math.pi / 2), Twist2D(v, 0.0, 0.0), obstacles=np.zeros((0, 2)))
        cmd, status = avoider.filter(BiSteerCommand(-want, 0.0, 0.0), obs, robot)
        stops += status is ControlStatus.OBSTACLE
        speed, pending = pending, (-cmd.v if isinstance(cmd, BiSteerCommand) else 0.0)  # one cycle late
        v = max(speed, v - decel * dt) if speed < v else min(speed, v + 2.0 * dt)
        y -= v * dt
    return gap_min, stops


def test_the_map_check_stops_a_real_reverse_before_the_pillar_and_lets_a_planned_one_through() -> None:
    """The mapped cells are checked against the footprint's sweep over its stopping distance (plus half a
    cell), not the original box's 0.5 m behind the reference point: a reverse into a mapped pillar stops
    before its edge, and a planned reverse to a cusp that keeps the planner's footprint margin (5 cm) from
    it is never stopped (the original length stopped the Ackermann preset 0.41 m away from a pillar on a
    planned manoeuvre, tb3_sandbox)."""
    robot = get_preset("bi_steer")
    occ = np.zeros((400, 400), dtype=bool)  # 4 m × 4 m at 1 cm
    occ[0:5, 150:250] = True  # a wall segment y ∈ [0, 0.05] m across x = 1.5 … 2.5
    a = CollisionAvoider()
    a.set_map(OccupancyGrid.from_array(occ, 0.01))
    gap, stops = _reverse_towards(a, robot, None)
    assert stops > 0 and 0.0 < gap < 0.2
    gap, stops = _reverse_towards(a, robot, 0.05)
    assert stops == 0 and gap == pytest.approx(0.05, abs=0.01)
