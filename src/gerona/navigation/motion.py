"""Simple motions of the navigator (turn on the spot, drive straight) and their collision checks.

The commands are of the robot's own type (``VelocityCommand`` for differential robots, tread speeds from
the ICR model (eq. 4.2) for skid-steered ones,
``OmniCommand`` for omni, ``AckermannCommand`` / ``BiSteerCommand`` with zero steering for car-like robots
driving straight), brought within its limits. `Surroundings` checks a motion against what the robot
knows around it: the sensed cloud (robot frame), the points remembered in the world frame (the lidar may
have a blind sector behind), and the static map cells near the robot (each cell as its centre, with half
a cell diagonal added to the margin). Poses are in the robot frame: the robot stands at (0, 0, 0). A
robot that stopped closer than the margin to something may still move if it keeps 80 % of the clearance
it has (so it can back out of a tight spot).
"""

from __future__ import annotations

import math

import numpy as np

from gerona.errors import ConfigError
from gerona.geometry import Pose2D, inverse_transform_points
from gerona.observation import Observation
from gerona.planning.costmap import DEFAULT_THRESHOLD as OCCUPIED_THRESHOLD
from gerona.planning.grid import OccupancyGrid
from gerona.robots import Command, RobotModel
from gerona.robots.kinematics import (
    AckermannCommand,
    BiSteerCommand,
    Kinematics,
    OmniCommand,
    TrackCommand,
    VelocityCommand,
)
from gerona.robots.saturation import limit_command
from gerona.safety.collision import CloudChecker

#: Slowest yaw rate (rad/s) of a rotation that has not arrived (a P law alone would crawl).
MIN_YAW_RATE_RPS = 0.1
#: Gain (1/s) of the rotation's P law near its target.
YAW_GAIN = 3.0
#: Smallest margin (m) of a motion check (a robot closer than this to a point does not move).
MIN_MARGIN_M = 0.005
#: Margin (m) of the tight check (``exact_map``): the map cells as squares, the sensed points the map
#: explains left to the map (the planners check their plans with the footprint's own outline, margin 0).
TIGHT_CLEARANCE_M = 0.02
#: A sensed point within this distance (m, + half a cell diagonal) of an occupied cell is the map's
#: (the lidar's noise about a wall) in the tight check.
EXPLAINED_POINT_M = 0.05


def can_turn_in_place(robot: RobotModel) -> bool:
    """Differential, skid-steered and omni robots can; car-like (Ackermann, bi-steer) robots cannot."""
    return not robot.kinematics.is_steered


def rotation_pivot_x(robot: RobotModel) -> float:
    """Where on the body x axis (m) a robot turning on the spot turns about: the ICR's x_icr for a
    skid-steered robot (thesis eq. 4.3: its reference point then moves on a circle of radius |x_icr|,
    0.28 m for the Summit XL on grass), the reference point for the others."""
    if robot.kinematics is Kinematics.SKID_STEER and robot.icr is not None:
        return float(robot.icr.x_icr)
    return 0.0


def rotation_reach_m(robot: RobotModel) -> float:
    """How far (m) from the reference point the footprint reaches while turning on the spot: the pivot's
    offset plus the farthest vertex from the pivot."""
    px = rotation_pivot_x(robot)
    v = robot.footprint.vertices
    return abs(px) + float(np.max(np.hypot(v[:, 0] - px, v[:, 1])))


def spin_command(robot: RobotModel, omega_rps: float) -> Command:
    """Turn on the spot at ``omega_rps`` (within the robot's limits)."""
    k = robot.kinematics
    if k is Kinematics.OMNI:
        return limit_command(OmniCommand(0.0, 0.0, omega_rps), robot)
    if k is Kinematics.SKID_STEER:
        return _treads(robot, 0.0, omega_rps)
    if k.is_unicycle_like:
        return limit_command(VelocityCommand(0.0, omega_rps), robot)
    raise ConfigError(f"a {k.value} robot cannot turn on the spot")


def _treads(robot: RobotModel, v_mps: float, omega_rps: float) -> Command:
    """A skid-steered robot's tread speeds for (v, ω) from its ICR model, eq. (4.2) (the base driver's
    nominal differential model turns ≈ half as fast on grass: the treads slip)."""
    if robot.icr is None:
        return limit_command(VelocityCommand(v_mps, omega_rps), robot)
    return limit_command(TrackCommand(*robot.icr.track_speeds(v_mps, omega_rps)), robot)


def straight_command(robot: RobotModel, v_mps: float) -> Command:
    """Drive straight at ``v_mps`` (< 0: reverse), zero steering / yaw rate (within the limits)."""
    k = robot.kinematics
    cmd: Command
    if k is Kinematics.OMNI:
        cmd = OmniCommand(v_mps, 0.0, 0.0)
    elif k is Kinematics.ACKERMANN:
        cmd = AckermannCommand(v_mps, 0.0)
    elif k is Kinematics.BI_STEER:
        cmd = BiSteerCommand(v_mps, 0.0, 0.0)
    elif k is Kinematics.SKID_STEER:
        return _treads(robot, v_mps, 0.0)
    else:
        cmd = VelocityCommand(v_mps, 0.0)
    return limit_command(cmd, robot)


def arc_command(robot: RobotModel, v_mps: float, curvature_1pm: float) -> Command:
    """Drive at ``v_mps`` (< 0: reverse) along an arc of ``curvature_1pm`` (1/m, > 0 left) of the reference
    point's path (a skid-steered robot's: its pivot's, `rotation_pivot_x`, which does not slip sideways):
    the yaw rate v·κ, a car's steering atan(κ·l) (a bi-steered car's axles ±atan(κ·l/2)), within the
    limits."""
    k = robot.kinematics
    w = v_mps * curvature_1pm
    cmd: Command
    if k is Kinematics.OMNI:
        cmd = OmniCommand(v_mps, 0.0, w)
    elif k is Kinematics.ACKERMANN:
        cmd = AckermannCommand(v_mps, math.atan(curvature_1pm * robot.wheelbase_m))
    elif k is Kinematics.BI_STEER:
        d = math.atan(0.5 * curvature_1pm * robot.wheelbase_m)
        cmd = BiSteerCommand(v_mps, d, -d)
    elif k is Kinematics.SKID_STEER:
        return _treads(robot, v_mps, w)
    else:
        cmd = VelocityCommand(v_mps, w)
    return limit_command(cmd, robot)


def yaw_rate_towards(remaining_rad: float, omega_max_rps: float, accel_rps2: float) -> float:
    """Yaw rate for a rotation with ``remaining_rad`` to go: at most ``omega_max_rps``, braking at
    ``accel_rps2`` to stop at the target (ω = √(2·a·|e|)), a P law (`YAW_GAIN`) near it, never below
    `MIN_YAW_RATE_RPS` (signed like ``remaining_rad``)."""
    e = abs(remaining_rad)
    w = min(omega_max_rps, math.sqrt(2.0 * accel_rps2 * e), max(MIN_YAW_RATE_RPS, YAW_GAIN * e))
    return math.copysign(w, remaining_rad)


def is_still(obs: Observation, *, v_mps: float = 0.03, omega_rps: float = 0.05) -> bool:
    """The robot has (nearly) stopped: body speed ≤ ``v_mps`` and |yaw rate| ≤ ``omega_rps``."""
    return obs.twist.speed <= v_mps and abs(obs.twist.omega) <= omega_rps


class Surroundings:
    """What a simple motion may hit: cloud points, remembered points and map cells near the robot.

    ``obs``: the observation (cloud in the robot frame, pose in the world frame); ``memory_xy``: N×2 world
    points; ``grid``: an `OccupancyGrid` (None: no map); ``reach_m``: only points within this distance of
    the robot matter; ``clearance_m``: the margin kept from every point (with ``adapt``, less where the
    robot is closer already: 80 % of its clearance). `min_margin_m` is the smallest margin applied.
    ``exact_map``: the tight check — the map's cells as their squares (corners and edge midpoints, with at
    least a quarter cell of margin: a footprint corner between two samples reaches at most that far into a
    cell), and the sensed and remembered points within `EXPLAINED_POINT_M` of an occupied cell left to the
    map; ``explained_by`` (a grid) filters the points so without checking the cells (the checks while a
    motion runs).
    """

    def __init__(
        self,
        robot: RobotModel,
        obs: Observation,
        *,
        clearance_m: float,
        reach_m: float,
        memory_xy: np.ndarray | None = None,
        grid: OccupancyGrid | None = None,
        adapt: bool = True,
        exact_map: bool = False,
        explained_by: OccupancyGrid | None = None,
    ) -> None:
        self.robot = robot
        self.margin_m = clearance_m
        pts = [np.asarray(obs.obstacles, dtype=float).reshape(-1, 2)]
        if memory_xy is not None and len(memory_xy):
            pts.append(inverse_transform_points(np.asarray(memory_xy, dtype=float), obs.pose))
        cloud = np.concatenate(pts) if len(pts) > 1 else pts[0]
        cloud = cloud[np.hypot(cloud[:, 0], cloud[:, 1]) <= reach_m] if len(cloud) else cloud
        explainer = explained_by if explained_by is not None else (grid if exact_map else None)
        if explainer is not None and len(cloud):
            cloud = unexplained_points(cloud, obs.pose, explainer)
        self._checkers = [(CloudChecker(cloud), clearance_m)]
        if grid is not None:
            cells, res = map_cells_near(grid, obs.pose, reach_m, outline=exact_map)
            if len(cells):
                m = max(clearance_m, 0.25 * res) if exact_map else clearance_m + res * math.sqrt(0.5)
                self._checkers.append((CloudChecker(cells), m))

        if adapt:  # a robot closer than the margin to something (it stopped there) may still move, as long
            fp = robot.footprint  # as it keeps 80 % of the clearance it has now
            self._checkers = [
                (c, max(MIN_MARGIN_M, min(m, 0.8 * c.distance(fp, 0.0, 0.0, 0.0, max_m=m))))
                for c, m in self._checkers
            ]

    def pose_free(self, x: float = 0.0, y: float = 0.0, yaw: float = 0.0) -> bool:
        fp = self.robot.footprint
        return not any(c.collides(fp, x, y, yaw, margin_m=m) for c, m in self._checkers)

    def rotation_free(self, angle_rad: float, *, x0: float = 0.0) -> bool:
        """The footprint turned on the spot from yaw 0 to ``angle_rad`` (signed) at (``x0``, 0) keeps half
        the margin everywhere. It turns about the pivot (`rotation_pivot_x`); poses every margin/R (R the
        farthest footprint vertex from the pivot), so no point moves more than margin/2 between two
        poses, each of which keeps the whole margin."""
        px = rotation_pivot_x(self.robot)
        r = max(rotation_reach_m(self.robot) - abs(px), 1e-3)
        n = max(1, math.ceil(abs(angle_rad) / (self.min_margin_m / r)))
        for k in range(n + 1):
            a = angle_rad * k / n
            if not self.pose_free(x0 + px - px * math.cos(a), -px * math.sin(a), a):
                return False
        return True

    def free_length(self, length_m: float) -> float:
        """How far (m, unsigned) the footprint can drive straight (``length_m`` < 0: reverse) keeping half
        the margin everywhere: poses every margin, the distance of the last one before the first that is
        within the margin of a point."""
        step = self.min_margin_m
        n = max(1, math.ceil(abs(length_m) / step))
        free = 0.0
        for k in range(n + 1):
            d = length_m * k / n
            if not self.pose_free(d, 0.0, 0.0):
                return free
            free = abs(d)
        return free

    @property
    def min_margin_m(self) -> float:
        return min(m for _, m in self._checkers)


def unexplained_points(local_xy: np.ndarray, pose: Pose2D, grid: OccupancyGrid) -> np.ndarray:
    """The points (robot frame, N×2) of ``local_xy`` farther than `EXPLAINED_POINT_M` (+ half a cell
    diagonal) from every occupied or unknown cell of ``grid`` (points off the grid kept)."""
    from gerona.geometry import transform_points
    from gerona.navigation.plan import unmapped_points

    world = transform_points(local_xy, pose)
    keep = unmapped_points(world, grid, unknown_is_occupied=True, near_m=EXPLAINED_POINT_M)
    return inverse_transform_points(keep, pose) if len(keep) else np.zeros((0, 2))


#: Samples of a cell's outline (corners and edge midpoints), in cells from its centre.
_OUTLINE = np.array([[-0.5, -0.5], [0.0, -0.5], [0.5, -0.5], [0.5, 0.0], [0.5, 0.5], [0.0, 0.5],
                     [-0.5, 0.5], [-0.5, 0.0]])  # fmt: skip


def map_cells_near(
    grid: OccupancyGrid, pose: Pose2D, reach_m: float, *, outline: bool = False
) -> tuple[np.ndarray, float]:
    """Centres (robot frame, N×2) of the occupied cells of ``grid`` within ``reach_m`` of ``pose`` (with
    ``outline``: each cell's corners and edge midpoints instead, unknown cells counted as occupied), and the
    grid's resolution. Where the window meets the grid's border, points along the border (every half cell)
    join them: the planners refuse a footprint off the grid (`FootprintChecker.pose_free_exact`), so a
    motion checked with these points never leaves the robot where no plan can start."""
    res = float(grid.resolution)
    ix, iy = grid.world_to_cell(pose.x, pose.y)
    n = math.ceil(reach_m / res) + 1
    x0, x1 = max(0, ix - n), min(grid.width, ix + n + 1)
    y0, y1 = max(0, iy - n), min(grid.height, iy + n + 1)
    if x0 >= x1 or y0 >= y1:
        return np.zeros((0, 2)), res
    window = np.asarray(grid.data)[y0:y1, x0:x1]
    occ = (window >= OCCUPIED_THRESHOLD) | (window < 0) if outline else window >= OCCUPIED_THRESHOLD
    cy, cx = np.nonzero(occ)
    lx, ly = (cx + x0 + 0.5) * res, (cy + y0 + 0.5) * res
    if outline:
        lx = (lx[:, None] + _OUTLINE[:, 0] * res).ravel()
        ly = (ly[:, None] + _OUTLINE[:, 1] * res).ravel()
    bx, by = _border_points(grid, x0, x1, y0, y1)
    lx, ly = np.concatenate((lx, bx)), np.concatenate((ly, by))
    if not len(lx):
        return np.zeros((0, 2)), res
    o = grid.origin
    c, s = math.cos(o.yaw), math.sin(o.yaw)
    world = np.column_stack((o.x + c * lx - s * ly, o.y + s * lx + c * ly))
    local = inverse_transform_points(world, pose)
    return local[np.hypot(local[:, 0], local[:, 1]) <= reach_m + res], res


def _border_points(grid: OccupancyGrid, x0: int, x1: int, y0: int, y1: int) -> tuple[np.ndarray, np.ndarray]:
    """Points (grid frame, m) every half cell along the parts of the grid's border that the cell window
    [x0, x1) × [y0, y1) touches."""
    res, w, h = float(grid.resolution), grid.width, grid.height
    along_x = np.arange(2 * x0, 2 * x1 + 1) * (0.5 * res)
    along_y = np.arange(2 * y0, 2 * y1 + 1) * (0.5 * res)
    xs: list[np.ndarray] = []
    ys: list[np.ndarray] = []
    for touches, fixed, along, vertical in (
        (x0 == 0, 0.0, along_y, True), (x1 == w, w * res, along_y, True),
        (y0 == 0, 0.0, along_x, False), (y1 == h, h * res, along_x, False),
    ):  # fmt: skip
        if touches:
            xs.append(np.full(len(along), fixed) if vertical else along)
            ys.append(along if vertical else np.full(len(along), fixed))
    if not xs:
        return np.zeros(0), np.zeros(0)
    return np.concatenate(xs), np.concatenate(ys)


__all__ = [
    "Surroundings",
    "arc_command",
    "can_turn_in_place",
    "is_still",
    "map_cells_near",
    "rotation_pivot_x",
    "rotation_reach_m",
    "spin_command",
    "straight_command",
    "unexplained_points",
    "yaw_rate_towards",
]
