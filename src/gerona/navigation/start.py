"""How a navigation task starts: the default planner for a robot's kinematics, and the heading of a path
where the robot joins it (what the start rotation turns to).

Default planner (one rule for `gerona navigate` and `gerona ros-node`: :func:`resolve_planner`): car-like
robots (Ackermann, bi-steer) get the ``kinematic`` planner, which plans from the start *pose* (heading
included) with reverse motions allowed, so a car facing away from its goal gets a manoeuvre (a turn with a
cusp, or a loop) it can drive; robots that turn on the spot get the ``grid`` planner, and the Navigator
turns them on the spot to the path's heading before they follow it. A point planner (``grid``) for a
car-like robot is refused: its path ignores the start heading and the turning radius.
"""

from __future__ import annotations

import math

from gerona.errors import ConfigError
from gerona.geometry import Pose2D, wrap_angle
from gerona.path import Path, PathSequence
from gerona.robots import RobotModel

#: Planners that plan for a point (no heading, no turning radius).
POINT_PLANNERS = ("grid",)


def default_planner(robot: RobotModel) -> str:
    """``kinematic`` for car-like robots, ``grid`` for robots that turn on the spot (module docstring)."""
    return "kinematic" if robot.kinematics.is_steered else "grid"


def check_planner(robot: RobotModel, planner: str) -> str:
    """``planner`` if it suits the robot's kinematics; ConfigError for a point planner and a car."""
    if robot.kinematics.is_steered and planner in POINT_PLANNERS:
        raise ConfigError(
            f"planner {planner!r} plans for a point robot that turns on the spot; a {robot.kinematics.value} "
            f"robot needs a manoeuvre from its start heading: use 'kinematic' (the default for it)"
        )
    return planner


def resolve_planner(robot: RobotModel, planner: str | None) -> str:
    """The planner a task uses: ``planner`` (checked by :func:`check_planner`), or the robot's default."""
    return check_planner(robot, planner or default_planner(robot))


def path_heading(path: PathSequence, pose: Pose2D, lookahead_m: float) -> float:
    """The heading (rad) the robot should have to join ``path``'s first segment: the bearing from the
    robot to the point ``lookahead_m`` beyond its projection (the segment's end if nearer), plus π on a
    segment driven in reverse. The tangent of the projection when the robot stands on that point."""
    seg = path[0]
    proj = seg.project(pose.x, pose.y, pose.yaw)
    s = min(seg.length, proj.s + lookahead_m)
    x, y, theta, _ = seg.point_at(s)
    dx, dy = x - pose.x, y - pose.y
    heading = math.atan2(dy, dx) if math.hypot(dx, dy) > 1e-3 else theta
    return heading if seg.forward else heading + math.pi


#: At most this many fixed-point iterations of :func:`pivot_path_heading` (each moves the reference point
#: by less), until the heading changes by less than `PIVOT_HEADING_TOL_RAD`.
PIVOT_HEADING_ITERATIONS = 20
PIVOT_HEADING_TOL_RAD = 1e-4


def pivot_path_heading(path: PathSequence, pose: Pose2D, lookahead_m: float, pivot_x_m: float) -> float:
    """The heading (rad) a robot that turns on the spot about a pivot ``pivot_x_m`` ahead of its reference
    point (`gerona.navigation.motion.rotation_pivot_x`) should turn to, to join ``path``: turning about
    the pivot P moves the reference point to P − R(θ)(x_p, 0), and :func:`path_heading` is taken from
    there — the fixed point θ = path_heading(pose turned to θ about P), found by iteration. With the pivot
    at the reference point it is :func:`path_heading`."""
    heading = path_heading(path, pose, lookahead_m)
    if pivot_x_m == 0.0:
        return heading
    px = pose.x + pivot_x_m * math.cos(pose.yaw)
    py = pose.y + pivot_x_m * math.sin(pose.yaw)
    for _ in range(PIVOT_HEADING_ITERATIONS):
        turned = Pose2D(px - pivot_x_m * math.cos(heading), py - pivot_x_m * math.sin(heading), heading,
                        pose.frame)  # fmt: skip
        new = path_heading(path, turned, lookahead_m)
        done = abs(wrap_angle(new - heading)) < PIVOT_HEADING_TOL_RAD
        heading = new
        if done:
            break
    return heading


#: Length (m) of the chord whose bearing is a segment's heading at its ends (a planner's first and last
#: samples of a segment have a noisy tangent).
END_CHORD_M = 0.5


def end_heading(seg: Path, at_start: bool) -> float:
    """The robot's heading at the start (or end) of ``seg``: the bearing of its first (last) `END_CHORD_M`
    chord, plus π on a segment driven in reverse."""
    a = 0.0 if at_start else max(0.0, seg.length - END_CHORD_M)
    b = min(seg.length, END_CHORD_M) if at_start else seg.length
    x0, y0, th, _ = seg.point_at(a)
    x1, y1, _, _ = seg.point_at(b)
    h = math.atan2(y1 - y0, x1 - x0) if math.hypot(x1 - x0, y1 - y0) > 1e-6 else th
    return h if seg.forward else h + math.pi


def split_legs(path: PathSequence, turn_rad: float) -> list[PathSequence]:
    """``path`` cut into legs where the robot must turn on the spot between two segments: where the heading
    at a segment's start differs from the one at the previous segment's end by more than ``turn_rad`` (a
    kinematic plan's turns on the spot; a cusp keeps the heading). The Navigator turns between legs."""
    legs: list[list[Path]] = [[path[0]]]
    for k in range(1, len(path)):
        jump = wrap_angle(end_heading(path[k], True) - end_heading(path[k - 1], False))
        if abs(jump) > turn_rad:
            legs.append([])
        legs[-1].append(path[k])
    return [PathSequence(leg) for leg in legs]


__all__ = [
    "POINT_PLANNERS",
    "check_planner",
    "default_planner",
    "end_heading",
    "path_heading",
    "pivot_path_heading",
    "resolve_planner",
    "split_legs",
]
