"""Turn a validated `Scenario` into the objects of a run: robot, path, world, controller, follower; the
engine comes from `gerona.sim.engine.build_engine`, the agents of the three modes from `gerona.sim.agents`
and `gerona.sim.person_agent` (`gerona.sim.pipeline` puts them together)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import TYPE_CHECKING, Any

import numpy as np

from gerona.config_file import is_file
from gerona.control import Controller
from gerona.control.base import SEGMENT_END_TOLERANCE_M
from gerona.control.registry import make_controller, resolve
from gerona.control.speed import ExpSpeedParams
from gerona.core import make_params
from gerona.errors import ConfigError, GeronaError
from gerona.geometry import Pose2D
from gerona.input_limits import MAX_PATH_FILE_BYTES, MAX_PATH_POINTS
from gerona.navigation.follower import Follower
from gerona.path import PathSequence, generators, highest_curvature_point, load_path
from gerona.robots import Footprint, ICRParams, RobotFileError, RobotModel, load_robot
from gerona.sim.engine import build_engine, build_faults, check_terrains
from gerona.sim.movers import ConstantVelocity, MovingObstacle, WaypointMotion
from gerona.sim.named import in_scenario
from gerona.sim.named import named as _named
from gerona.sim.scenario import (
    AvoiderSpec,
    FootprintSpec,
    LocalPlannerSpec,
    ObstacleSpec,
    RobotSpec,
    Scenario,
)
from gerona.sim.world import BoxObstacle, CircleObstacle, PolygonObstacle, World

if TYPE_CHECKING:
    from gerona.planning.grid import OccupancyGrid
    from gerona.sim.mujoco.simulator import MujocoSimulator
    from gerona.sim.simulator import Simulator

__all__ = [
    "RunSetup",
    "build",
    "build_controller",
    "build_faults",
    "build_follower",
    "build_footprint",
    "build_map",
    "build_path",
    "build_robot",
    "build_world",
    "check_speed",
    "check_start",
    "give_map",
    "in_scenario",
    "make_follower",
    "map_file",
    "path_file",
    "start_pose",
]


@dataclass
class RunSetup:
    """Everything a run needs, built from one scenario."""

    scenario: Scenario
    robot: RobotModel
    path: PathSequence
    start: Pose2D
    world: World
    controller: Controller
    simulator: Simulator | MujocoSimulator
    follower: Follower


def build_footprint(spec: FootprintSpec) -> Footprint:
    return spec.build()


def build_robot(spec: RobotSpec) -> RobotModel:
    """The robot of a scenario: its preset or robot description file, with the scenario's overrides."""
    try:
        robot = load_robot(spec.preset)
    except RobotFileError:
        raise
    except GeronaError as exc:
        raise ConfigError(f"robot.preset: {exc}") from None
    changes: dict[str, object] = {}
    if spec.limits is not None:
        changes["limits"] = spec.limits.model_dump(exclude_none=True)
    if spec.footprint is not None:
        changes["footprint"] = build_footprint(spec.footprint)
    for name in ("track_width_m", "wheelbase_m", "actuator_time_constant_s", "steer_time_constant_s"):
        v = getattr(spec, name)
        if v is not None:
            changes[name] = v
    if spec.controller_icr is not None:
        ci = spec.controller_icr
        if isinstance(ci, str):
            if ci == "differential":
                changes["icr"] = ICRParams.differential(0.5 * (spec.track_width_m or robot.track_width_m))
            elif ci in robot.icr_by_terrain:
                changes["icr"] = robot.icr_by_terrain[ci]
            else:
                raise ConfigError(
                    f"robot.controller_icr: unknown ICR set {ci!r} for {robot.name}; choose 'differential' "
                    f"or one of {', '.join(sorted(robot.icr_by_terrain))}"
                )
        else:
            changes["icr"] = ICRParams(*ci)
    try:
        return robot.with_overrides(**changes) if changes else robot
    except GeronaError as exc:
        raise ConfigError(f"robot: {exc}") from None


@_named
def build_path(scn: Scenario) -> PathSequence:
    """The scenario's path (errors name ``path.params``, ``path.segments``, ``path.points`` or
    ``path.file``; at most `MAX_PATH_POINTS` samples)."""
    if scn.path is None:
        raise ConfigError("path: this scenario has no path (give one, or use `gerona navigate`)")
    seq = _build_path(scn)
    n = sum(seg.n for seg in seq)
    if n > MAX_PATH_POINTS:
        raise ConfigError(f"path: {n} samples, more than the limit MAX_PATH_POINTS = {MAX_PATH_POINTS}")
    if scn.path.reverse:
        seq = PathSequence([seg.with_direction(not seg.forward) for seg in seq])
    return seq


def _build_path(scn: Scenario) -> PathSequence:
    ps = scn.path
    assert ps is not None
    start = Pose2D(ps.start.x, ps.start.y, ps.start.yaw) if ps.start else None
    source = "params" if ps.generator is not None else "segments" if ps.segments is not None else ""
    source = source or ("points" if ps.points is not None else "file")
    try:
        if ps.generator is not None:
            fn = getattr(generators, ps.generator)
            kwargs = dict(ps.params)
            if start is not None:
                kwargs["start"] = start
            try:
                return fn(**kwargs)
            except TypeError as exc:
                raise ConfigError(f"path.params: {exc}") from None
        if ps.segments is not None:
            return generators.static_segments(ps.segments, start=start)
        if ps.points is not None:
            return PathSequence.from_poses(np.asarray(ps.points, dtype=float))
        f = path_file(scn)
        if is_file(f) and f.stat().st_size > MAX_PATH_FILE_BYTES:
            raise ConfigError(
                f"path.file: {f} has {f.stat().st_size} bytes, more than the limit MAX_PATH_FILE_BYTES = "
                f"{MAX_PATH_FILE_BYTES}"
            )
        return load_path(f)
    except ConfigError:
        raise
    except GeronaError as exc:
        raise ConfigError(f"path.{source}: {exc}") from None
    except (OSError, ValueError, MemoryError) as exc:
        raise ConfigError(f"path.{source}: {type(exc).__name__}: {exc}") from None


def _planted(o: ObstacleSpec, path: PathSequence | None) -> CircleObstacle:
    """A circle ``lateral_m`` to the left of the path at the highest curvature or at an arc length."""
    if path is None:
        raise ConfigError("a planted obstacle is placed on the scenario's path, and this run has none")
    if o.at == "highest_curvature":
        hx, hy = highest_curvature_point(path)
        proj = min((seg.project(hx, hy) for seg in path), key=lambda p: p.distance)
        x, y, theta = proj.x, proj.y, proj.theta_t
    else:
        seg = path[0]
        s = float(o.at)  # type: ignore[arg-type]
        if not 0.0 <= s <= seg.length:
            raise ConfigError(
                f"obstacles: planted 'at' {s} m is outside the first segment (0..{seg.length:.2f})"
            )
        x, y, theta, _ = seg.point_at(s)
    assert o.radius is not None
    return CircleObstacle(x - math.sin(theta) * o.lateral_m, y + math.cos(theta) * o.lateral_m, o.radius)


def _mover(o: ObstacleSpec) -> MovingObstacle:
    """A moving circle or box (gerona.sim.movers) from a validated obstacle entry with a ``motion``."""
    m = o.motion
    assert m is not None
    motion: WaypointMotion | ConstantVelocity
    if m.type == "crossing":
        from gerona.sim.person import crossing_pedestrian

        if o.type != "circle" or o.radius is None:
            raise ConfigError("a crossing pedestrian is a circle: give type circle and a radius")
        return crossing_pedestrian(
            m.points[0],
            m.points[1],
            m.speed_mps,
            pause_s=m.pause_s,
            start_delay_s=m.start_delay_s,
            radius_m=o.radius,
            back_and_forth=m.back_and_forth,
        )
    if m.type == "waypoints":
        motion = WaypointMotion(tuple(m.points), m.speed_mps, m.loop)
    else:
        assert o.x is not None and o.y is not None
        motion = ConstantVelocity(o.x, o.y, m.vx_mps, m.vy_mps)
    if o.type == "circle":
        assert o.radius is not None
        return MovingObstacle.circle(o.radius, motion)
    assert o.length is not None and o.width is not None
    return MovingObstacle.box(o.length, o.width, motion, yaw=o.yaw)


@_named
def build_world(scn: Scenario, path: PathSequence | None) -> World:
    """The scenario's obstacles (planted ones on ``path``; None: a run without a path refuses them),
    movers and map; errors name ``obstacles.<i>`` or ``map.file``."""
    obs: list[CircleObstacle | BoxObstacle | PolygonObstacle] = []
    movers = []
    for i, o in enumerate(scn.obstacles):
        try:
            if o.motion is not None:
                movers.append(_mover(o))
            elif o.type == "circle":
                obs.append(CircleObstacle(o.x, o.y, o.radius))  # type: ignore[arg-type]
            elif o.type == "box":
                obs.append(BoxObstacle(o.x, o.y, o.length, o.width, o.yaw))  # type: ignore[arg-type]
            elif o.type == "polygon":
                obs.append(PolygonObstacle(tuple(o.points or ())))
            else:
                obs.append(_planted(o, path))
        except GeronaError as exc:
            raise ConfigError(f"obstacles.{i}: {exc}") from None
    grid = build_map(scn)
    layer = None
    if grid is not None and scn.map is not None:
        from gerona.sim.grid_world import GridLayer

        layer = GridLayer(grid, unknown_is_occupied=scn.map.unknown_is_occupied)
    return World(obs, movers=movers, grid=layer)


@_named
def build_map(scn: Scenario) -> OccupancyGrid | None:
    """The scenario's map as an OccupancyGrid (None without one); built-in maps by name."""
    if scn.map is None:
        return None
    from gerona.planning.maps import load_map

    f = map_file(scn)
    key = _map_key(f)
    grid = _MAPS.get(key) if key is not None else None
    if grid is not None:
        return grid
    try:
        grid = load_map(f)
    except GeronaError as exc:
        raise ConfigError(f"map.file: {exc}") from None
    if key is not None:
        if len(_MAPS) >= _MAPS_KEPT:
            _MAPS.pop(next(iter(_MAPS)))
        _MAPS[key] = grid
    return grid


#: The maps loaded in this process (:func:`build_map`), the oldest dropped beyond `_MAPS_KEPT`: runs on one
#: map share its (read-only) grid, so the planners' caches per grid (cost layers, heuristics, landmarks)
#: serve every run instead of being built again — and kept, one set per run — for each new grid object.
_MAPS: dict[tuple[Any, ...], Any] = {}
_MAPS_KEPT = 4


def _map_key(f: FsPath) -> tuple[Any, ...] | None:
    """The map file and its image as they are now (path, size, mtime of both), None if unreadable."""
    import yaml

    try:
        meta = yaml.safe_load(f.read_text(encoding="utf-8"))
        image = f.parent / str(meta["image"])
        a, b = f.stat(), image.stat()
    except (OSError, TypeError, KeyError, ValueError, UnicodeError, yaml.YAMLError):
        return None  # load_map names the problem
    return (str(f.resolve()), a.st_size, a.st_mtime_ns, str(image.resolve()), b.st_size, b.st_mtime_ns)


def map_file(scn: Scenario) -> FsPath:
    """The YAML file of the scenario's map: a built-in map by name, else relative to the scenario file."""
    assert scn.map is not None
    from gerona.planning.maps import builtin_map

    f = FsPath(scn.map.file)
    if not f.is_absolute():
        builtin = builtin_map(scn.map.file)
        if builtin is not None:
            return builtin
        if scn.base_dir:
            return FsPath(scn.base_dir) / f
    return f


def path_file(scn: Scenario) -> FsPath:
    """The file of the scenario's ``path.file`` (relative to the scenario file)."""
    assert scn.path is not None and scn.path.file is not None
    f = FsPath(scn.path.file)
    return FsPath(scn.base_dir) / f if not f.is_absolute() and scn.base_dir else f


def start_pose(scn: Scenario, path: PathSequence) -> Pose2D:
    if scn.start is not None:
        return Pose2D(scn.start.x, scn.start.y, scn.start.yaw)
    xy, yaw = path.to_poses()
    return Pose2D(float(xy[0, 0]), float(xy[0, 1]), float(yaw[0]))


def check_start(scn: Scenario, path: PathSequence, start: Pose2D) -> None:
    """Refuse, before the run, a start from which the run could not truthfully begin: farther from the path
    than ``sim.max_error_m`` (the run would be lost at once), or projecting onto the path's end (there is
    nothing left to drive: a start beside or past the end point). Raises ConfigError naming the scenario
    (its file if it came from one), ``start``, the distance and the limit."""
    from gerona.sim.metrics import ErrorTracker

    where = f"{scn.source or scn.name}: start" + ("" if scn.start is not None else " (the path's first pose)")
    x, y = start.x, start.y
    d = min(seg.project(x, y).distance for seg in path)
    limit = scn.sim.max_error_m
    if d > limit:
        raise ConfigError(
            f"{where}: ({x:g}, {y:g}) is {d:.2f} m from the path, farther than sim.max_error_m = {limit:g} m"
        )
    tracker = ErrorTracker(path)  # the first projection, as the follower and the metrics make it
    tracker.update(x, y, start.yaw)
    left = path.total_length - tracker.s_total
    if tracker.index == len(path) - 1 and (tracker.at_end or left <= SEGMENT_END_TOLERANCE_M):
        end = path[-1]
        gap = math.hypot(x - float(end.x[-1]), y - float(end.y[-1]))
        raise ConfigError(
            f"{where}: ({x:g}, {y:g}) projects onto the end of the path ({gap:.2f} m from its end point, "
            f"{left:.2f} m of path left): nothing to drive; start before the end"
        )


def check_speed(scn: Scenario, robot: RobotModel) -> None:
    """The desired speed is at most the robot's ``limits.max_speed_mps`` (a faster one would be capped
    silently while the results report it): ConfigError naming ``speed``, the value, robot and limit."""
    limit = robot.limits.max_speed_mps
    if scn.speed > limit:
        raise ConfigError(
            f"speed: {scn.speed:g} m/s is above the {robot.name} robot's limits.max_speed_mps "
            f"({limit:g} m/s); lower it, or raise robot.limits.max_speed_mps"
        )


@_named
def build_controller(scn: Scenario, robot: RobotModel) -> Controller:
    """The scenario's controller for ``robot``; errors name ``controller.name``, ``controller.params.<p>``,
    ``controller.speed_law.<p>`` or ``speed``."""
    c = scn.controller
    check_speed(scn, robot)
    try:
        cls = resolve(c.name, robot)
    except GeronaError as exc:
        raise ConfigError(f"controller.name: {exc}") from None
    params = make_params(cls.Params, c.params, field="controller.params")
    speed_law = make_params(ExpSpeedParams, c.speed_law, field="controller.speed_law")
    try:
        ctrl = make_controller(c.name, robot, params, speed_law=speed_law)
    except GeronaError as exc:
        raise ConfigError(f"controller: {exc}") from None
    ctrl.set_desired_speed(scn.speed)
    return ctrl


def give_map(ctrl: Controller, scn: Scenario, grid: Any) -> None:
    """A controller that reads a static map (MPPI's costmap critic: ``set_costmap``) gets the scenario's
    occupancy grid (the map frame is the pose frame; ``map.unknown_is_occupied`` as the scenario says)."""
    set_costmap = getattr(ctrl, "set_costmap", None)
    if grid is not None and set_costmap is not None:
        set_costmap(grid, unknown_is_occupied=bool(scn.map is not None and scn.map.unknown_is_occupied))


@_named
def build_follower(
    scn: Scenario, robot: RobotModel, ctrl: Controller, *, goal_tolerance_m: float | None = None
) -> Follower:
    """The path follower of a scenario (`make_follower` with its ``supervisors``, ``collision_avoider``
    and ``local_planner``)."""
    return make_follower(
        robot,
        ctrl,
        supervisors=scn.supervisors,
        collision_avoider=scn.collision_avoider,
        local_planner=scn.local_planner,
        goal_tolerance_m=goal_tolerance_m,
    )


def make_follower(
    robot: RobotModel,
    ctrl: Controller,
    *,
    supervisors: Sequence[Mapping[str, Any]] = (),
    collision_avoider: AvoiderSpec | None = None,
    local_planner: LocalPlannerSpec | None = None,
    goal_tolerance_m: float | None = None,
) -> Follower:
    """A path follower: controller + optional local planner, avoider and supervisors, from the scenario's
    models of those blocks (a scenario and a ros-node configuration hold the same ones);
    ``goal_tolerance_m`` None = the follower's default (half the robot's width, at least 0.15 m)."""
    built: tuple[Any, ...] = ()
    if supervisors:
        from gerona.safety.supervisors import make_supervisors

        try:
            built = tuple(make_supervisors(list(supervisors)))
        except GeronaError as exc:
            raise ConfigError(f"supervisors: {exc}") from None
    avoider = None
    abort = False
    if collision_avoider is not None and collision_avoider.enabled:
        from gerona.safety.collision_box import CollisionAvoider

        try:
            avoider = CollisionAvoider(collision_avoider.params or None)
        except GeronaError as exc:
            raise ConfigError(f"collision_avoider.params: {exc}") from None
        abort = collision_avoider.abort
    local = None
    k_o = 0.0
    if local_planner is not None:
        from gerona.local.planner import LocalPlanner

        try:
            local = LocalPlanner(robot, {**local_planner.params, "variant": local_planner.name})
        except GeronaError as exc:
            raise ConfigError(f"local_planner: {exc}") from None
        k_o = local_planner.k_o
    return Follower(
        robot,
        ctrl,
        local_planner=local,
        avoider=avoider,
        supervisors=built,
        obstacle_k_o=k_o,
        abort_if_obstacle_ahead=abort,
        goal_tolerance_m=goal_tolerance_m,
    )


@_named
def build(scn: Scenario, *, check_start_pose: bool = True) -> RunSetup:
    """Build every object of a path-following run (`gerona run`); raises ConfigError starting with the
    scenario's file (or name) and naming the offending field and value. ``check_start_pose`` False: the
    path is a stand-in (no start check)."""
    robot = build_robot(scn.robot)
    check_terrains(scn, robot)
    path = build_path(scn)
    world = build_world(scn, path)
    ctrl = build_controller(scn, robot)
    give_map(ctrl, scn, world.grid_layer.grid if world.grid_layer is not None else None)
    sim = build_engine(scn, robot, world)
    start = start_pose(scn, path)
    if check_start_pose:
        check_start(scn, path, start)
    ctrl.set_path(path)
    follower = build_follower(scn, robot, ctrl, goal_tolerance_m=scn.sim.goal_tolerance_m)
    return RunSetup(scn, robot, path, start, world, ctrl, sim, follower)
