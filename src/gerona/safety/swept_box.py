"""The collision box of the braking growth as the area the footprint sweeps along the commanded motion.

A box that is wider than the robot, or that points straight ahead while the robot drives a curve, or whose
inner side swings out with the steering angle (the original's Ackermann ``enlarge``), stops the robot
beside obstacles it would pass: on a plan checked collision-free with the robot's own footprint it is a
block the map does not justify. Here the box is the convex hull of the footprint at poses along the arc of
the command's constant body twist (v_x, v_y, ω), from where the robot stands until its front has moved
the box length, ahead of the reference point (as the original's box): the footprint's own width,
curving with the motion, and no wider — as convex pieces, the hull of each two consecutive poses (one
hull of the whole sweep would add the chord side of the arc, L²/(8R) for a sweep of length L on radius R:
0.2 m for the Ackermann preset's 1.3 m box on its tightest turn). The filter stops the robot when a point
lies inside a piece; the hull of all pieces is the box's outline for figures.

The body twist of a command: unicycle commands (v, 0, ω); tread speeds through the ICR model (eq. 4.3)
without the sideways slip of the centre (v_y = −x_ICR·ω: with it the body's side swept into the pillars
beside a turn the Summit XL then made without touching them — depot, pure pursuit, query 22 of seed 0:
blocked after 8 recoveries; without it reached, driven/planned 1.046); Ackermann (v, 0, v·tan δ / l);
bi-steer with the centre's course β = atan((tan δ_f + tan δ_r)/2),
ω = v·cos β·(tan δ_f − tan δ_r)/l; omni (v_x, v_y, ω).
"""

from __future__ import annotations

import math

import numpy as np

from gerona.convex import convex_hull, hulls_of_consecutive
from gerona.errors import ConfigError
from gerona.robots.kinematics import (
    AckermannCommand,
    BiSteerCommand,
    Command,
    OmniCommand,
    TrackCommand,
    VelocityCommand,
)
from gerona.robots.model import RobotModel

#: Largest turn (rad) of the footprint between two swept poses.
SWEEP_STEP_RAD = 0.1
#: Largest distance (m) between two swept poses.
SWEEP_STEP_M = 0.25
#: At most this many pieces (a longer sweep gets coarser ones: each the hull of its two end poses, which
#: holds the sweep between them where it turns by less than π).
MAX_PIECES = 64
#: Below this translational speed (m/s) a command has no direction to sweep along.
MIN_SWEEP_SPEED_MPS = 1e-6


def command_twist(command: Command, robot: RobotModel) -> tuple[float, float, float]:
    """The body twist (v_x m/s, v_y m/s, ω rad/s) a command asks for (module docstring)."""
    if isinstance(command, VelocityCommand):
        return command.v, 0.0, command.omega
    if isinstance(command, TrackCommand):
        if robot.icr is None:
            raise ConfigError("collision avoider: a track command needs the robot's ICR model")
        vx, _slip, w = robot.icr.body_velocity(command.v_left, command.v_right)
        return vx, 0.0, w
    if isinstance(command, AckermannCommand):
        return command.v, 0.0, command.v * math.tan(command.steer) / robot.wheelbase_m
    if isinstance(command, BiSteerCommand):
        tf, tr = math.tan(command.steer_front), math.tan(command.steer_rear)
        beta = math.atan(0.5 * (tf + tr))
        v = command.v
        return v * math.cos(beta), v * math.sin(beta), v * math.cos(beta) * (tf - tr) / robot.wheelbase_m
    if isinstance(command, OmniCommand):
        return command.vx, command.vy, command.omega
    raise ConfigError(f"collision avoider: unsupported command type {type(command).__name__}")


def icr_twist(command: Command, robot: RobotModel) -> tuple[float, float, float] | None:
    """The body twist (v_x, v_y, ω) a skid-steered robot's track or velocity command drives under its ICR
    model (eq. 4.3), with the centre's sideways slip v_y = −x_ICR·ω: a velocity command through the base
    driver's nominal differential model to tread speeds first; None for other commands or without a model."""
    if robot.icr is None:
        return None
    if isinstance(command, TrackCommand):
        return robot.icr.body_velocity(command.v_left, command.v_right)
    if isinstance(command, VelocityCommand):
        return robot.icr.body_velocity(*robot.nominal_icr.track_speeds(command.v, command.omega))
    return None


def vertex_speed(vertices: np.ndarray, twist: tuple[float, float, float]) -> float:
    """The speed (m/s) of the fastest of the footprint's ``vertices`` under the body ``twist``."""
    vx, vy, w = twist
    verts = np.asarray(vertices, dtype=float)
    return float(np.max(np.hypot(vx - w * verts[:, 1], vy + w * verts[:, 0])))


def body_sweep(
    vertices: np.ndarray, twist: tuple[float, float, float], travel_m: float
) -> list[np.ndarray] | None:
    """The area the whole footprint ``vertices`` sweeps along the constant body ``twist`` until its
    fastest vertex has moved ``travel_m``, as convex pieces (the hull of two consecutive poses each, robot
    frame, not cut at the reference point: the rear of a skid-steered body that turns about its ICR swings
    out sideways); None when no vertex moves."""
    verts = np.asarray(vertices, dtype=float)
    fastest = vertex_speed(verts, twist)
    if fastest < MIN_SWEEP_SPEED_MPS or not math.isfinite(travel_m) or travel_m <= 0.0:
        return None
    xs, ys = _vertex_tracks(verts, twist, travel_m / fastest, travel_m)
    return hulls_of_consecutive(xs, ys, None) or None


def vertex_tracks(
    vertices: np.ndarray, twist: tuple[float, float, float], travel_m: float, step_m: float
) -> np.ndarray | None:
    """The footprint's ``vertices`` (robot frame) at the poses of the constant body ``twist`` until its
    fastest vertex has moved ``travel_m``, one pose per ``step_m`` of that vertex's travel (at most
    `MAX_PIECES` + 1 poses), the start pose first: (poses, vertices, 2); None when no vertex moves."""
    verts = np.asarray(vertices, dtype=float)
    fastest = vertex_speed(verts, twist)
    if fastest < MIN_SWEEP_SPEED_MPS or not math.isfinite(travel_m) or travel_m <= 0.0:
        return None
    steps = min(MAX_PIECES, max(1, math.ceil(travel_m / step_m)))
    xs, ys = _vertices_at(verts, twist_poses(twist, np.linspace(0.0, travel_m / fastest, steps + 1)))
    return np.stack((xs, ys), axis=-1)


def _vertex_tracks(
    verts: np.ndarray, twist: tuple[float, float, float], dur_s: float, dist_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """The footprint's vertex coordinates (poses × vertices: x, y; start frame) at the poses of ``twist``
    over ``dur_s``, one pose per `SWEEP_STEP_RAD` of turn or `SWEEP_STEP_M` of ``dist_m`` (at most
    `MAX_PIECES` steps)."""
    steps = max(1, math.ceil(abs(twist[2]) * dur_s / SWEEP_STEP_RAD), math.ceil(dist_m / SWEEP_STEP_M))
    return _vertices_at(verts, twist_poses(twist, np.linspace(0.0, dur_s, min(MAX_PIECES, steps) + 1)))


def _vertices_at(verts: np.ndarray, poses: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The coordinates (x, y: poses × vertices) of the body-frame ``verts`` at ``poses`` (N×3)."""
    c, s = np.cos(poses[:, 2])[:, None], np.sin(poses[:, 2])[:, None]
    xs = poses[:, 0:1] + c * verts[:, 0] - s * verts[:, 1]
    return xs, poses[:, 1:2] + s * verts[:, 0] + c * verts[:, 1]


def twist_poses(twist: tuple[float, float, float], times_s: np.ndarray) -> np.ndarray:
    """Poses (N×3: x, y, yaw; start frame) after ``times_s`` of the constant body twist."""
    vx, vy, w = twist
    t = np.asarray(times_s, dtype=float)
    th = w * t
    if abs(w) < 1e-9:
        return np.column_stack((vx * t, vy * t, th))
    s, c = np.sin(th), np.cos(th)
    return np.column_stack(((vx * s + vy * (c - 1.0)) / w, (vx * (1.0 - c) + vy * s) / w, th))


def swept_box(
    vertices: np.ndarray,
    twist: tuple[float, float, float],
    length_m: float,
    ahead: tuple[float, float] | None = None,
) -> np.ndarray | None:
    """The hull (M×2, robot frame) of `swept_pieces` (the box's outline, for figures); None when the twist
    does not translate."""
    pieces = swept_pieces(vertices, twist, length_m, ahead)
    return None if pieces is None else convex_hull(np.vstack(pieces))


def swept_pieces(
    vertices: np.ndarray,
    twist: tuple[float, float, float],
    length_m: float,
    ahead: tuple[float, float] | None = None,
) -> list[np.ndarray] | None:
    """The area the footprint ``vertices`` sweeps along ``twist`` until its front (its extent along the
    direction of motion) has reached ``length_m`` from the reference point, as convex pieces (M×2, robot
    frame; the hull of two consecutive poses each, so the inside of a tight turn is not filled as one
    hull's chord would), each cut to the part ahead of the reference point along ``ahead`` (a unit vector;
    None: the twist's direction); None when the twist does not translate (a turn on the spot, a stop)."""
    vx, vy, _ = twist
    speed = math.hypot(vx, vy)
    if speed < MIN_SWEEP_SPEED_MPS or not math.isfinite(length_m):
        return None
    verts = np.asarray(vertices, dtype=float)
    front = float(np.max(verts @ np.array([vx / speed, vy / speed])))
    dist = max(length_m - max(front, 0.0), 0.0)
    xs, ys = _vertex_tracks(verts, twist, dist / speed, dist)
    u = ahead if ahead is not None else (vx / speed, vy / speed)
    return hulls_of_consecutive(xs, ys, u) or None


__all__ = [
    "body_sweep",
    "command_twist",
    "icr_twist",
    "swept_box",
    "swept_pieces",
    "twist_poses",
    "vertex_speed",
]
