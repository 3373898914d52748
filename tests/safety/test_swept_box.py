"""The braking box as the footprint's sweep along the commanded arc: a car on a curve is not stopped by
posts its footprint passes (the original's box, 0.1 m wider than the car each side and swung to the inside
of the turn by enlarge·sin δ, stopped it beside them), and is stopped by one on its way."""

import math

import numpy as np
import pytest

from gerona.convex import clip_ahead, points_in_convex_polygon
from gerona.core import ControlStatus
from gerona.geometry import Pose2D, Twist2D
from gerona.observation import Observation
from gerona.robots import AckermannCommand, BiSteerCommand, OmniCommand, VelocityCommand, get_preset
from gerona.safety.collision_box import CollisionAvoider
from gerona.safety.swept_box import command_twist, swept_box, swept_pieces, twist_poses

CAR = get_preset("ackermann")  # 0.5 m × 0.3 m, rear axle 0.08 m from its back, wheelbase 0.34 m
R = 1.0  # the arc's radius (m) about the ICR (0, R)


def _obs(points: np.ndarray, v: float, twist: tuple[float, float, float] | None = None) -> Observation:
    """The robot at the origin driving straight at ``v`` (or with ``twist``, the body's (v_x, v_y, ω))."""
    tw = Twist2D(*twist) if twist is not None else Twist2D(v, 0.0, 0.0)
    return Observation(0.0, Pose2D(), tw, obstacles=np.asarray(points, dtype=float))


def _on_circle(radius_m: float, angles: np.ndarray) -> np.ndarray:
    return np.column_stack((radius_m * np.sin(angles), R - radius_m * np.cos(angles)))


def test_a_car_on_a_curve_passes_posts_beside_its_sweep_and_stops_for_one_on_it() -> None:
    cmd = AckermannCommand(1.0, math.atan(CAR.wheelbase_m / R))
    a = CollisionAvoider()
    angles = np.linspace(0.05, 0.8, 16)
    # the footprint sweeps radii 0.85 (the rear axle's inner end) .. 1.22 m (the outer front corner)
    inner, outer = _on_circle(0.80, angles), _on_circle(1.27, angles)
    on = command_twist(cmd, CAR)  # the car on the arc
    for posts in (inner, outer):
        assert a.filter(cmd, _obs(posts, 1.0, on), CAR)[1] is ControlStatus.OKAY
    assert a.filter(cmd, _obs(_on_circle(1.0, np.array([0.6])), 1.0, on), CAR)[1] is ControlStatus.OBSTACLE
    old = CollisionAvoider({"enlarge_m": 0.5, "width_m": 0.5, "growth": "original"})
    assert old.filter(cmd, _obs(inner, 1.0), CAR)[1] is ControlStatus.OBSTACLE  # what stopped the car


def test_the_box_reaches_the_stopping_distance_along_the_arc_and_not_behind_the_axle() -> None:
    cmd = AckermannCommand(1.0, 0.4)
    a = CollisionAvoider()
    box = a.box(cmd, _obs(np.zeros((0, 2)), 1.0), CAR)
    reach = float(np.max(np.hypot(box[:, 0], box[:, 1])))
    front = float(np.max(CAR.footprint.vertices[:, 0]))
    assert reach >= front + a.stopping_distance(1.0, CAR) * 0.9  # a chord of the arc, not the arc itself
    assert box[:, 0].min() >= -1e-9  # ahead of the reference point, as the original's box


@pytest.mark.parametrize("twist", [(1.0, 0.0, 0.0), (0.8, 0.0, 1.5), (0.5, 0.3, -0.7), (-0.6, 0.0, 0.9)])
def test_the_pieces_hold_every_swept_footprint_point_ahead_of_the_reference(
    twist: tuple[float, float, float],
) -> None:
    verts = get_preset("summit_xl").footprint.vertices
    pieces = swept_pieces(verts, twist, 1.2)
    assert pieces is not None
    speed = math.hypot(twist[0], twist[1])
    u = np.array(twist[:2]) / speed
    g = np.linspace(0.02, 0.98, 7)  # points inside the footprint (a rectangle), off its outline
    lo, hi = verts.min(axis=0), verts.max(axis=0)
    body = np.array([[lo[0] + a * (hi[0] - lo[0]), lo[1] + b * (hi[1] - lo[1])] for a in g for b in g])
    duration = (1.2 - float(np.max(verts @ u))) / speed  # until the front has moved the box's length
    for p in twist_poses(twist, np.linspace(0.0, duration, 60)):
        c, s = math.cos(p[2]), math.sin(p[2])
        rot = np.array([[c, s], [-s, c]])
        pts = p[:2] + body @ rot
        pts = pts[pts @ u > 1e-6]
        inside = np.zeros(len(pts), dtype=bool)
        for piece in pieces:
            inside |= points_in_convex_polygon(pts, piece)
        assert inside.all()


def test_clip_ahead_and_commands_without_translation() -> None:
    square = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])
    clipped = clip_ahead(square, (1.0, 0.0))
    assert clipped[:, 0].min() == pytest.approx(0.0) and len(clipped) == 4
    verts = CAR.footprint.vertices
    assert swept_box(verts, (0.0, 0.0, 1.0), 1.0) is None  # a turn on the spot: the straight box
    robot = get_preset("omni")
    a = CollisionAvoider()
    assert a.box(OmniCommand(0.0, 0.0, 1.0), _obs(np.zeros((0, 2)), 0.0), robot)[:, 0].max() > 0.26
    diff = get_preset("differential")
    assert a.box(VelocityCommand(0.0, 1.0), _obs(np.zeros((0, 2)), 0.0), diff).shape == (4, 2)


def test_a_differential_robot_on_a_curve_passes_posts_beside_its_sweep() -> None:
    """The 0.4 m wide differential preset on an R = 1 m arc (its centre on the circle of radius R): posts
    5 cm outside the swept band do not stop it (the straight 0.5 m rectangle along the body axis had the
    outer ones inside), a post on the arc does. A skid-steered robot keeps the rectangle (its ICR slips)."""
    diff = get_preset("differential")  # 0.5 m × 0.4 m about the reference point
    cmd = VelocityCommand(1.0, 1.0 / R)
    a = CollisionAvoider()
    angles = np.linspace(0.3, 0.9, 13)
    inner = _on_circle(R - 0.2 - 0.05, angles)  # the side sweeps radii 0.8 .. ≈ 1.23 m
    outer = _on_circle(math.hypot(R + 0.2, 0.25) + 0.05, angles)
    on = command_twist(cmd, diff)
    for posts in (inner, outer):
        assert a.filter(cmd, _obs(posts, 1.0, on), diff)[1] is ControlStatus.OKAY
    assert a.filter(cmd, _obs(_on_circle(R, np.array([0.6])), 1.0, on), diff)[1] is ControlStatus.OBSTACLE
    rectangle = a.box_pieces(cmd, _obs(np.zeros((0, 2)), 1.0), get_preset("summit_xl"))
    assert len(rectangle) == 1 and rectangle[0].shape == (4, 2)
    assert any(points_in_convex_polygon(outer, rectangle[0]))


def test_an_omni_robot_on_a_curve_passes_posts_beside_its_sweep() -> None:
    """The 0.52 m omni disc driving (v_x, v_y, ω) on an R = 1 m arc, course 0.4 rad off its body axis:
    posts 5 cm outside the swept band (radii R ± 0.26 m) do not stop it (the straight rectangle along the
    course had the outer ones inside), a post on the arc does."""
    omni = get_preset("omni")
    beta = 0.4
    cmd = OmniCommand(math.cos(beta), math.sin(beta), 1.0 / R)
    a = CollisionAvoider()
    angles = np.linspace(0.25, 0.9, 14) + beta
    centre = np.array([-R * math.sin(beta), R * math.cos(beta)])  # the ICR
    inner = centre + (R - 0.26 - 0.05) * np.column_stack((np.sin(angles), -np.cos(angles)))
    outer = centre + (R + 0.26 + 0.05) * np.column_stack((np.sin(angles), -np.cos(angles)))
    on = command_twist(cmd, omni)
    for posts in (inner, outer):
        assert a.filter(cmd, _obs(posts, 1.0, on), omni)[1] is ControlStatus.OKAY
    on_arc = centre + R * np.array([[math.sin(0.6 + beta), -math.cos(0.6 + beta)]])
    assert a.filter(cmd, _obs(on_arc, 1.0, on), omni)[1] is ControlStatus.OBSTACLE
    rect = CollisionAvoider({"growth": "original", "width_m": 0.52, "max_length_m": 1.2, "min_length_m": 1.2})
    assert rect.filter(cmd, _obs(outer, 1.0), omni)[1] is ControlStatus.OBSTACLE  # the straight box's block


def test_the_box_also_sweeps_the_arc_the_body_is_on_while_its_steering_lags() -> None:
    """Just after a cusp a bi-steer robot's wheels still steer the old way (1.7 rad/s of steering rate):
    the body drives the measured arc, not the commanded one. A post on the measured arc, beside the
    commanded one, stops it; the same post with the body already on the commanded arc does not; a body
    still rolling the other way adds nothing."""
    bi = get_preset("bi_steer")  # 0.5 m × 0.3 m about its centre
    cmd = BiSteerCommand(0.5, 0.45, -0.45)  # a tight left turn
    on, lag = command_twist(cmd, bi), command_twist(BiSteerCommand(0.5, -0.45, 0.45), bi)  # right, late
    radius = 0.5 / abs(lag[2])  # 0.35 m: the right arc's centre (0, −radius)
    post = np.array([[radius * math.sin(1.2), -radius + radius * math.cos(1.2)]])  # on the right arc
    a = CollisionAvoider()
    assert a.filter(cmd, _obs(post, 0.5, on), bi)[1] is ControlStatus.OKAY
    assert a.filter(cmd, _obs(post, 0.5, lag), bi)[1] is ControlStatus.OBSTACLE
    assert a.filter(cmd, _obs(post, 0.5, (-lag[0], 0.0, -lag[2])), bi)[1] is ControlStatus.OKAY
