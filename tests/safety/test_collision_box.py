"""The speed-dependent collision box and the CollisionAvoider filter (reference spec §5)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gerona.convex import points_in_convex_polygon
from gerona.core import ControlStatus
from gerona.errors import ConfigError
from gerona.geometry import Pose2D, Twist2D
from gerona.observation import Observation
from gerona.robots import (
    AckermannCommand,
    BiSteerCommand,
    OmniCommand,
    TrackCommand,
    VelocityCommand,
    get_preset,
    stop_command,
)
from gerona.safety.collision_box import CollisionAvoider, CollisionBoxParams, command_motion

PRESETS = ("summit_xl", "rmp440", "ackermann")


def _obs(points: object = (), v: float = 0.0) -> Observation:
    cloud = np.asarray(points, dtype=float).reshape(-1, 2)
    return Observation(0.0, Pose2D(), Twist2D(v, 0.0, 0.0), obstacles=cloud)


def _forward(robot_name: str, v: float) -> VelocityCommand | AckermannCommand:
    return AckermannCommand(v, 0.0) if robot_name == "ackermann" else VelocityCommand(v, 0.0)


# -- the original formula ---------------------------------------------------------------------------
def test_original_length_hand_values() -> None:
    a = CollisionAvoider({"growth": "original"})
    assert a.original_length(0.0) == pytest.approx(0.5)  # below v_min: min_length
    assert a.original_length(-1.5) == pytest.approx(0.5)  # signed speed: reverse ⇒ min_length
    # interp = (1.2 − 0.4) / (2.0 − 0.4) = 0.5 ⇒ 0.5 + 0.5·0.5
    assert a.original_length(1.2) == pytest.approx(0.75)
    assert a.original_length(2.0) == pytest.approx(1.0)
    assert a.original_length(5.0) == pytest.approx(1.0)  # saturated
    # near the goal: L > g ⇒ g + 0.2, then at least crit_length 0.3
    assert a.original_length(1.2, goal_distance_m=0.3) == pytest.approx(0.5)
    assert a.original_length(1.2, goal_distance_m=0.05) == pytest.approx(0.3)
    assert a.original_length(1.2, goal_distance_m=5.0) == pytest.approx(0.75)
    b = CollisionAvoider({"growth": "original", "velocity_saturation_mps": 1.2, "velocity_factor": 0.5})
    # interp = (0.8 − 0.4) / (1.2 − 0.4) = 0.5, × factor 0.5 ⇒ 0.5 + 0.5·0.25
    assert b.original_length(0.8) == pytest.approx(0.625)


def test_original_box_geometry_omnidrive_and_ackermann() -> None:
    robot = get_preset("summit_xl")
    a = CollisionAvoider({"growth": "original"})
    box = a.box(VelocityCommand(1.2, 0.0), _obs(), robot)
    assert np.allclose(np.sort(box[:, 0]), [0.0, 0.0, 0.75, 0.75])
    assert np.allclose(np.sort(box[:, 1]), [-0.25, -0.25, 0.25, 0.25])
    car = get_preset("ackermann")
    steer = 0.3
    box = a.box(AckermannCommand(1.2, steer), _obs(), car)  # p, q, s, r
    e = 0.5 * math.sin(steer)
    assert box[0] == pytest.approx([0.0, 0.25 + e])  # inner (left) side pushed out
    assert box[1] == pytest.approx([0.0, -0.25])
    assert box[2] == pytest.approx([0.75 * math.cos(steer), -0.25 + 0.75 * math.sin(steer)])
    assert box[3] == pytest.approx([0.75 * math.cos(steer), 0.25 + e + 0.75 * math.sin(steer)])


def test_params_are_validated() -> None:
    with pytest.raises(ConfigError, match="max_length_m"):
        CollisionBoxParams(max_length_m=0.4)  # < min_length 0.5 (the original would clamp)
    with pytest.raises(ConfigError, match="crit_length_m"):
        CollisionBoxParams(crit_length_m=0.6)
    with pytest.raises(ConfigError, match="shape"):
        CollisionBoxParams(shape="round")
    with pytest.raises(ConfigError, match="growth"):
        CollisionBoxParams(growth="fast")
    with pytest.raises(ConfigError, match=r"unknown collision_box parameter.*'wdth'.*valid"):
        CollisionAvoider({"wdth": 1.0})
    with pytest.raises(ConfigError, match="latency_s"):
        CollisionBoxParams(latency_s=-0.1)


# -- growth with speed ------------------------------------------------------------------------------
@pytest.mark.parametrize("name", PRESETS)
def test_box_is_longer_than_the_stopping_distance_at_every_speed(name: str) -> None:
    robot = get_preset(name)
    a = CollisionAvoider()
    decel = robot.limits.decel_mps2
    t_lat = a.latency(robot)
    front = float(robot.footprint.vertices[:, 0].max())
    for v in np.linspace(0.0, robot.limits.max_speed_mps, 31):
        box = a.box(_forward(name, float(v)), _obs(v=float(v)), robot)
        needed = front + v * v / (2.0 * decel) + v * t_lat
        assert box[:, 0].max() >= needed + 0.1 - 1e-9
        assert np.ptp(box[:, 1]) >= robot.footprint.width - 1e-9  # at least as wide as the robot


@pytest.mark.parametrize("name", PRESETS)
def test_original_growth_is_too_short_at_top_speed(name: str) -> None:
    """Why the braking growth exists: the original box stops the thesis robots inside the obstacle."""
    robot = get_preset(name)
    a = CollisionAvoider({"growth": "original"})
    v = robot.limits.max_speed_mps
    box = a.box(_forward(name, v), _obs(v=v), robot)
    needed = float(robot.footprint.vertices[:, 0].max()) + v * v / (2.0 * robot.limits.decel_mps2)
    assert box[:, 0].max() < needed
    assert _approach_wall(name, a, v) < 0.0  # contact


def _approach_wall(name: str, avoider: CollisionAvoider, v0: float, dt: float = 0.02) -> float:
    """Drive straight at ``v0`` towards a wall; return the smallest front-to-wall clearance (m).

    The actuator is the simulator's model: a first-order lag (the robot's time constant) with the
    deceleration limit as rate limit, and one cycle of command delay.
    """
    robot = get_preset(name)
    decel = robot.limits.decel_mps2
    tau = robot.actuator_time_constant_s
    k = 1.0 - math.exp(-dt / tau) if tau > 0 else 1.0
    front = float(robot.footprint.vertices[:, 0].max())
    start_box = avoider.box(_forward(name, v0), _obs(v=v0), robot)[:, 0].max()
    x_wall = start_box + 1.0 + v0  # one second of cruising before the wall enters the box
    wall = np.column_stack([np.full(81, x_wall), np.linspace(-2.0, 2.0, 81)])
    x, v, applied = 0.0, v0, v0
    clearance = math.inf
    saw_obstacle = False
    for step in range(int(30.0 / dt)):
        obs = Observation(step * dt, Pose2D(x, 0.0, 0.0), Twist2D(v, 0.0, 0.0), obstacles=wall - [x, 0.0])
        cmd, status = avoider.filter(_forward(name, v0), obs, robot)
        saw_obstacle |= status is ControlStatus.OBSTACLE
        target, applied = applied, cmd.v  # the command reaches the wheels one cycle later
        x += v * dt
        dv = (target - v) * k
        v += max(-decel * dt, min(decel * dt, dv))
        clearance = min(clearance, x_wall - (x + front))
        if saw_obstacle and abs(v) < 1e-3:
            break
    assert saw_obstacle
    return clearance


@pytest.mark.parametrize("name", PRESETS)
def test_robot_stops_before_the_wall_at_every_speed(name: str) -> None:
    robot = get_preset(name)
    a = CollisionAvoider()
    for v in np.linspace(0.3, robot.limits.max_speed_mps, 8):
        clearance = _approach_wall(name, a, float(v))
        assert clearance > 0.0, f"{name} at {v:.2f} m/s hits the wall"
        # the box does not stop absurdly early: within the margin plus one cycle of travel + lag
        assert clearance < 0.1 + 2.0 * v * a.latency(robot) + 0.05


def test_measured_speed_grows_the_box_when_the_command_is_slower() -> None:
    robot = get_preset("rmp440")
    a = CollisionAvoider()
    slow = a.box(VelocityCommand(0.5, 0.0), _obs(v=0.5), robot)
    coasting = a.box(VelocityCommand(0.5, 0.0), _obs(v=6.0), robot)
    assert coasting[:, 0].max() > slow[:, 0].max() + 5.0


# -- where the box is ---------------------------------------------------------------------------------
@pytest.mark.parametrize("growth", ["braking", "original"])
def test_point_beside_the_box_does_not_stop(growth: str) -> None:
    robot = get_preset("summit_xl")
    a = CollisionAvoider({"growth": growth})
    cmd = VelocityCommand(1.0, 0.0)
    half = 0.5 * np.ptp(a.box(cmd, _obs(v=1.0), robot)[:, 1])
    beside = _obs([[0.5, half + 0.05], [0.6, -half - 0.05], [0.3, half + 0.2]], v=1.0)
    assert a.filter(cmd, beside, robot) == (cmd, ControlStatus.OKAY)
    ahead = _obs([[0.5, half + 0.05], [0.5, 0.0]], v=1.0)
    out, status = a.filter(cmd, ahead, robot)
    assert status is ControlStatus.OBSTACLE
    assert out == stop_command(robot.kinematics)


def test_point_beyond_the_box_does_not_stop_and_boundary_is_not_inside() -> None:
    robot = get_preset("summit_xl")
    a = CollisionAvoider({"growth": "original"})
    cmd = VelocityCommand(1.2, 0.0)  # original length 0.75 m
    assert a.filter(cmd, _obs([[0.8, 0.0]]), robot)[1] is ControlStatus.OKAY
    assert a.filter(cmd, _obs([[0.75, 0.0]]), robot)[1] is ControlStatus.OKAY  # strictly inside only
    assert a.filter(cmd, _obs([[0.7, 0.0]]), robot)[1] is ControlStatus.OBSTACLE


@pytest.mark.parametrize(
    ("name", "reverse", "forward"),
    [
        ("summit_xl", VelocityCommand(-1.0, 0.0), VelocityCommand(1.0, 0.0)),
        ("summit_xl", TrackCommand(-1.0, -1.0), TrackCommand(1.0, 1.0)),
        ("ackermann", AckermannCommand(-1.0, 0.0), AckermannCommand(1.0, 0.0)),
        ("omni", OmniCommand(-1.0, 0.0, 0.0), OmniCommand(1.0, 0.0, 0.0)),
        ("bi_steer", BiSteerCommand(-1.0, 0.0, 0.0), BiSteerCommand(1.0, 0.0, 0.0)),
    ],
)
def test_reverse_driving_uses_a_box_behind(name: str, reverse: object, forward: object) -> None:
    robot = get_preset(name)
    for growth in ("braking", "original"):
        a = CollisionAvoider({"growth": growth})
        # measured moving the commanded way (a skid-steered body's box also holds its measured motion)
        behind, ahead = _obs([[-0.4, 0.0]], v=-1.0), _obs([[0.4, 0.0]], v=-1.0)
        assert a.box(reverse, behind, robot)[:, 0].max() <= 1e-12
        assert a.filter(reverse, behind, robot)[1] is ControlStatus.OBSTACLE
        assert a.filter(reverse, ahead, robot)[1] is ControlStatus.OKAY
        behind, ahead = _obs([[-0.4, 0.0]], v=1.0), _obs([[0.4, 0.0]], v=1.0)
        assert a.filter(forward, ahead, robot)[1] is ControlStatus.OBSTACLE
        assert a.filter(forward, behind, robot)[1] is ControlStatus.OKAY


def test_ackermann_box_follows_the_steering_and_keeps_it_when_stopping() -> None:
    car = get_preset("ackermann")
    a = CollisionAvoider()
    left = AckermannCommand(1.0, 0.5)
    obs_left = _obs([[0.7, 0.45]], v=1.0)
    obs_right = _obs([[0.7, -0.45]], v=1.0)
    out, status = a.filter(left, obs_left, car)
    assert status is ControlStatus.OBSTACLE
    assert out == AckermannCommand(0.0, 0.5)  # "direction kept" (spec §5 step 7)
    assert a.filter(left, obs_right, car)[1] is ControlStatus.OKAY
    b = CollisionAvoider({"keep_direction": False})
    assert b.filter(left, obs_left, car) == (AckermannCommand(0.0, 0.0), ControlStatus.OBSTACLE)


def test_omni_box_points_along_the_velocity() -> None:
    robot = get_preset("omni")
    a = CollisionAvoider()
    sideways = OmniCommand(0.0, 1.0, 0.3)
    assert command_motion(sideways, robot) == pytest.approx((1.0, math.pi / 2))
    out, status = a.filter(sideways, _obs([[0.0, 0.6]], v=1.0), robot)
    assert (out, status) == (OmniCommand(0.0, 0.0, 0.0), ControlStatus.OBSTACLE)
    assert a.filter(sideways, _obs([[0.6, 0.0]], v=1.0), robot)[1] is ControlStatus.OKAY


def test_empty_cloud_never_stops_and_last_box_is_recorded() -> None:
    robot = get_preset("summit_xl")
    a = CollisionAvoider()
    assert a.last_box is None
    cmd = VelocityCommand(2.0, 0.5)
    assert a.filter(cmd, _obs(v=2.0), robot) == (cmd, ControlStatus.OKAY)
    assert a.last_box is not None and a.last_box.shape[1] == 2 and len(a.last_box) >= 3


def test_points_in_convex_polygon_either_orientation() -> None:
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    pts = np.array([[0.5, 0.5], [1.0, 0.5], [1.5, 0.5], [0.0, 0.0], [0.999, 0.001]])
    expect = [True, False, False, False, True]
    assert points_in_convex_polygon(pts, square).tolist() == expect
    assert points_in_convex_polygon(pts, square[::-1]).tolist() == expect
    assert points_in_convex_polygon(np.zeros((0, 2)), square).shape == (0,)
