"""The collision box of a skid-steered robot also holds its whole body's sweep: turning about its ICR (ahead
of the centre) the rear swings out sideways, beside and behind the box ahead of the reference point, and in
the lidar's blind sector behind it (the Summit XL on tb3_sandbox touched a pillar with a rear corner)."""

import math

import numpy as np
import pytest

from gerona.convex import any_point_inside
from gerona.core import ControlStatus
from gerona.errors import ConfigError
from gerona.geometry import Pose2D, Twist2D
from gerona.observation import Observation
from gerona.planning.grid import OccupancyGrid
from gerona.robots import TrackCommand, VelocityCommand, get_preset
from gerona.safety.collision_box import CollisionAvoider, CollisionBoxParams
from gerona.safety.swept_box import body_sweep, icr_twist, vertex_speed, vertex_tracks

#: Beside the Summit XL's rear-left side (half width 0.305 m), 1.5 cm out.
REAR_LEFT = (-0.30, 0.32)


def _obs(points: object = (), pose: Pose2D | None = None, twist: Twist2D | None = None) -> Observation:
    cloud = np.asarray(points, dtype=float).reshape(-1, 2)
    return Observation(0.0, pose or Pose2D(), twist or Twist2D(0.12, 0.0, 0.0), obstacles=cloud)


def test_the_rear_swinging_towards_a_point_beside_it_stops_a_skid_steered_turn() -> None:
    robot = get_preset("summit_xl")
    a = CollisionAvoider()
    right = VelocityCommand(0.12, -0.2)  # turning right about the ICR ahead: the rear swings left
    assert a.filter(right, _obs([REAR_LEFT]), robot)[1] is ControlStatus.OBSTACLE
    assert a.filter(VelocityCommand(0.12, 0.0), _obs([REAR_LEFT]), robot)[1] is ControlStatus.OKAY
    assert a.filter(VelocityCommand(0.12, 0.2), _obs([REAR_LEFT]), robot)[1] is ControlStatus.OKAY
    assert a.filter(right, _obs([(-0.30, 0.60)]), robot)[1] is ControlStatus.OKAY  # out of reach


def test_the_swing_counts_the_measured_turn_too() -> None:
    robot = get_preset("summit_xl")
    turning = Twist2D(0.12, 0.28 * 0.2, -0.2)  # still turning right, with the centre's slip
    obs = _obs([REAR_LEFT], twist=turning)
    assert CollisionAvoider().filter(VelocityCommand(0.12, 0.0), obs, robot)[1] is ControlStatus.OBSTACLE


def test_a_mapped_cell_beside_the_rear_stops_the_swing_the_lidar_cannot_see() -> None:
    robot = get_preset("summit_xl")
    occ = np.zeros((80, 80), dtype=bool)  # 4 m × 4 m at 5 cm; the robot at (2, 1.99) facing +x
    occ[46, 33] = True  # the cell (1.65–1.70, 2.30–2.35): 0.5 cm beside the rear-left side, at 135–145°
    grid = OccupancyGrid.from_array(occ, 0.05)
    pose = Pose2D(2.0, 1.99, 0.0)
    a = CollisionAvoider()
    right = VelocityCommand(0.12, -0.2)
    assert a.filter(right, _obs(pose=pose), robot)[1] is ControlStatus.OKAY  # no cloud point: blind
    a.set_map(grid)
    assert a.filter(right, _obs(pose=pose), robot)[1] is ControlStatus.OBSTACLE
    assert a.filter(VelocityCommand(0.12, 0.0), _obs(pose=pose), robot)[1] is ControlStatus.OKAY


def test_only_skid_steered_robots_get_the_swing() -> None:
    a = CollisionAvoider()
    diff = get_preset("differential")
    assert a.swing_pieces(VelocityCommand(0.12, -0.2), _obs(), diff) == []
    assert (
        CollisionAvoider({"growth": "original"}).swing_pieces(
            VelocityCommand(0.12, -0.2), _obs(), get_preset("summit_xl")
        )
        == []
    )


def test_icr_twist_has_the_centres_slip_and_the_sweep_covers_the_turn_about_the_icr() -> None:
    robot = get_preset("summit_xl")
    assert robot.icr is not None
    vx, vy, w = icr_twist(TrackCommand(-0.5, 0.5), robot) or (0.0, 0.0, 0.0)
    assert w > 0.0 and math.isclose(vy, -robot.icr.x_icr * w) and abs(vx) < 0.05
    assert icr_twist(VelocityCommand(0.0, 1.0), get_preset("ackermann")) is None
    verts = robot.footprint.vertices
    twist = (0.0, -0.28, 1.0)  # on the spot about (0.28, 0): the rear corners are the fastest, 0.71 m/s
    assert math.isclose(vertex_speed(verts, twist), math.hypot(0.645, 0.305), rel_tol=1e-9)
    pieces = body_sweep(verts, twist, 0.2)
    assert pieces is not None and all(len(p) >= 3 for p in pieces)
    assert body_sweep(verts, (0.0, 0.0, 0.0), 0.2) is None


def test_a_point_under_the_body_does_not_stop_the_swing() -> None:
    robot = get_preset("summit_xl")  # the lidar's noise beside a pillar 2 cm away: no stop avoids it
    assert CollisionAvoider().filter(VelocityCommand(0.12, -0.2), _obs([(-0.30, 0.30)]), robot)[1] is (
        ControlStatus.OKAY
    )


def test_the_swing_reaches_its_stopping_distance_plus_its_own_small_margin() -> None:
    robot = get_preset("summit_xl")
    right, obs = VelocityCommand(0.12, -0.2), _obs([(-0.30, 0.33)])  # 2.5 cm beside the rear-left side
    assert CollisionAvoider().filter(right, obs, robot)[1] is ControlStatus.OKAY  # 3 cm margin: not yet
    wide = CollisionAvoider({"swing_margin_m": 0.1})
    assert wide.filter(right, obs, robot)[1] is ControlStatus.OBSTACLE
    with pytest.raises(ConfigError):
        CollisionBoxParams(swing_margin_m=-0.01)


def _one_cell_map(near_side_mid: np.ndarray, side_angle: float, res: float) -> OccupancyGrid:
    """A map with one occupied cell whose near side (along ``side_angle``) has its middle at
    ``near_side_mid``; the cell lies to the left of the side's direction."""
    c, s = math.cos(side_angle), math.sin(side_angle)
    centre = near_side_mid + 0.5 * res * np.array([-s, c])
    origin = centre - 40.5 * res * np.array([c - s, s + c])
    occ = np.zeros((81, 81), dtype=bool)
    occ[40, 40] = True
    grid = OccupancyGrid.from_array(occ, res, origin=Pose2D(float(origin[0]), float(origin[1]), side_angle))
    assert grid.cell_to_world(40, 40) == pytest.approx(tuple(centre), abs=1e-9)
    return grid


def test_a_rear_corner_swinging_into_a_mapped_cell_between_its_corners_stops_the_turn() -> None:
    """The RMP 440 turning right about its ICR (0.6 m ahead): its rear-left corner swings out into one
    occupied cell, 3 mm deep through the middle of the cell's side, with none of the cell's corners inside
    the body's sweep — the simulator's contact (a body point in an occupied cell) that the corner check
    alone does not see."""
    robot = get_preset("rmp440")
    res = 0.05
    pose = Pose2D(2.0, 2.0, 0.0)  # yaw 0: robot-frame offsets are map offsets
    a = CollisionAvoider()
    right = VelocityCommand(0.3, -0.4)
    obs = _obs(pose=pose, twist=Twist2D(0.0, 0.0, 0.0))
    twist = icr_twist(right, robot)
    assert twist is not None
    verts = robot.footprint.vertices
    travel = a.stopping_distance(vertex_speed(verts, twist), robot) + a.params.swing_margin_m
    tracks = vertex_tracks(verts, twist, travel, 0.005)
    assert tracks is not None
    track = tracks[:, int(np.argmin(verts[:, 0] - verts[:, 1]))]  # the rear-left corner's way
    end = np.array([pose.x, pose.y]) + track[-1]
    swing = a.swing_pieces(right, obs, robot)
    found = None
    for deg in range(0, 360, 5):  # the cell's side turned until both of its near corners lie off the sweep
        ang = math.radians(deg)
        d, n = np.array([math.cos(ang), math.sin(ang)]), np.array([-math.sin(ang), math.cos(ang)])
        if float(np.dot(n, track[-1] - track[-2])) <= 0.0:
            continue  # the corner moves out of the cell's side, not into it
        near = end - 0.003 * n
        corners = np.array([near + 0.5 * res * d, near - 0.5 * res * d, near + 0.5 * res * d + res * n,
                            near - 0.5 * res * d + res * n]) - [pose.x, pose.y]  # fmt: skip
        if not any_point_inside(corners, swing):
            found = _one_cell_map(near, ang, res)
            break
    assert found is not None
    assert a.filter(right, obs, robot)[1] is ControlStatus.OKAY  # no map yet
    a.set_map(found)
    assert a.filter(right, obs, robot)[1] is ControlStatus.OBSTACLE
    assert a.filter(VelocityCommand(0.3, 0.0), obs, robot)[1] is ControlStatus.OKAY  # no swing straight on
