"""The ROS-free core of ``gerona ros-node``: the navigation stack of a `NodeConfig` (robot, controller,
follower, Navigator, global planner) and the `Bridge` that takes the latest inputs (odometry, cloud, map,
transforms) and tasks and runs one control cycle.

Frames (:mod:`gerona.ros.frames`): with ``pose_source: tf`` and a `TransformSource` (the node's tf2
listener) the working frame is ``frames.global_frame`` (map): the robot pose is the transform map →
base_link (map → odom → base_link), and goals, paths, maps and clouds in other frames are transformed into
it (a frame tf does not know is refused by name). Without a transform source (``pose_source: odom``, or the
core used without ROS) the odometry's frame is the working frame and frames of ``frames.world`` are taken
as that frame. Planning runs inside the cycle on the map (padded with free cells so that start and goal lie
on it) or, without a map, on an empty grid around start and goal; the obstacle cloud is marked into a copy
first.

Watchdogs: odometry older than ``navigation.watchdog_timeout_s`` (by its stamp) or a robot pose older than
``frames.tf_timeout_s`` stops the robot at once (an ``odometry_stale`` / ``tf_stale`` event); the
Navigator gets no observation, and when it stays stale for the watchdog time the task ends
(``other_error``, the reason naming the stale input). Commands go out through `CommandShaper` (speed
limit, velocity smoother, the hard stop). At the goal of a navigate-to-goal task a robot that can turn in
place turns to the goal's heading (`HeadingAlignment`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field, replace
from enum import StrEnum
from typing import Any

import numpy as np

from gerona.core import Feedback, NavStatus
from gerona.errors import ConfigError, GeronaError
from gerona.geometry import Pose2D, Twist2D
from gerona.navigation import (
    Follower,
    FollowerOptions,
    Navigator,
    NavOutput,
    NavResult,
    default_planner,
    planner_function,
    resolve_planner,
)
from gerona.observation import EMPTY_CLOUD, Observation
from gerona.path import Path, PathSequence
from gerona.planning import FREE, UNKNOWN, OccupancyGrid, make_planner
from gerona.robots import Command, RobotModel
from gerona.ros.align import HeadingAlignment, can_turn_in_place
from gerona.ros.config import NodeConfig
from gerona.ros.frames import (
    OdometryFrames,
    StampedPose,
    TransformSource,
    grid_to,
    path_to,
    points_to,
    pose_to,
)
from gerona.ros.output import CommandShaper, smoother_for

#: Clearance (m) the planned path keeps from obstacles beyond the footprint (as `gerona navigate`).
PLAN_MARGIN_M = 0.15
#: Largest planning grid (cells) the padding of a map or the empty grid may build.
MAX_PLANNING_CELLS = 16_000_000


@dataclass
class NavigationStack:
    robot: RobotModel
    navigator: Navigator
    follower: Follower
    planner_name: str


def build_stack(cfg: NodeConfig, plan: Any) -> NavigationStack:
    """Robot, controller, follower and Navigator of ``cfg``; ``plan`` is the Navigator's plan callable."""
    from gerona.control import make_controller
    from gerona.sim.build import build_robot, make_follower

    robot = build_robot(cfg.robot)
    c = cfg.controller
    try:
        ctrl = make_controller(c.name, robot, c.params or None, speed_law=c.speed_law or None)
    except GeronaError as exc:
        raise ConfigError(f"controller: {exc}") from None
    ctrl.set_desired_speed(cfg.speed_mps)
    av = cfg.collision_avoider
    if av is not None and "control_period_s" not in av.params:
        av = av.model_copy(update={"params": {**av.params, "control_period_s": 1.0 / cfg.control_rate_hz}})
    # the follower exactly as a scenario builds it, from the scenario's models of the same blocks
    follower = make_follower(
        robot, ctrl, supervisors=cfg.supervisors, collision_avoider=av, local_planner=cfg.local_planner
    )
    n = cfg.navigation
    nav = Navigator(
        robot,
        follower,
        plan=plan,
        num_replan_attempts=n.num_replan_attempts,
        replan_period_s=n.replan_period_s,
        watchdog_timeout_s=n.watchdog_timeout_s,
        task_timeout_s=n.task_timeout_s if n.task_timeout_s is not None else math.inf,
        control_dt=1.0 / cfg.control_rate_hz,
        options=cfg.navigator,
    )
    try:
        planner = resolve_planner(robot, cfg.planner.name)
    except GeronaError as exc:
        raise ConfigError(f"planner.name: {exc}") from None
    return NavigationStack(robot, nav, follower, planner)


def planning_grid(
    grid: OccupancyGrid | None,
    points: list[tuple[float, float]],
    *,
    resolution_m: float,
    margin_m: float,
    outside: int = FREE,
    frame: str = "map",
) -> OccupancyGrid:
    """The grid to plan on: ``grid`` as is if it contains every point (start, goal) with ``margin_m``
    around; else ``grid`` copied into a larger one (same resolution and alignment, new cells ``outside``);
    without a grid an empty one around the points. A map with a rotated origin is used as is.

    Raises:
        ConfigError: the grid would exceed `MAX_PLANNING_CELLS`.
    """
    xy = np.asarray(points, dtype=float).reshape(-1, 2)
    if grid is not None and grid.origin.yaw != 0.0:
        return grid
    res = grid.resolution if grid is not None else resolution_m
    lo, hi = xy.min(axis=0) - margin_m, xy.max(axis=0) + margin_m
    if grid is None:
        nx, ny = math.ceil((hi[0] - lo[0]) / res), math.ceil((hi[1] - lo[1]) / res)
        _check_size(nx, ny)
        return OccupancyGrid(
            np.full((ny, nx), outside, np.int8), res, Pose2D(lo[0], lo[1], 0.0, frame), frame
        )
    o = grid.origin
    # cells to add on each side (≥ 0), in whole cells so the map keeps its alignment
    add_l = max(0, math.ceil((o.x - lo[0]) / res))
    add_b = max(0, math.ceil((o.y - lo[1]) / res))
    add_r = max(0, math.ceil((hi[0] - (o.x + grid.width * res)) / res))
    add_t = max(0, math.ceil((hi[1] - (o.y + grid.height * res)) / res))
    if add_l == add_b == add_r == add_t == 0:
        return grid
    nx, ny = grid.width + add_l + add_r, grid.height + add_b + add_t
    _check_size(nx, ny)
    data = np.full((ny, nx), outside, np.int8)
    data[add_b : add_b + grid.height, add_l : add_l + grid.width] = grid.data
    origin = Pose2D(o.x - add_l * res, o.y - add_b * res, 0.0, o.frame)
    return OccupancyGrid(data, res, origin, grid.frame)


def _check_size(nx: int, ny: int) -> None:
    if nx * ny > MAX_PLANNING_CELLS:
        raise ConfigError(
            f"planning grid of {nx}×{ny} cells is too large (> {MAX_PLANNING_CELLS}): "
            "raise planner.resolution_m or lower planner.margin_m"
        )


def relabel(pose: Pose2D, frame: str) -> Pose2D:
    return pose if pose.frame == frame else Pose2D(pose.x, pose.y, pose.yaw, frame)


def relabel_grid(grid: OccupancyGrid, frame: str) -> OccupancyGrid:
    if grid.frame == frame:
        return grid
    return OccupancyGrid(grid.data, grid.resolution, relabel(grid.origin, frame), frame)


def relabel_path(path: PathSequence, frame: str) -> PathSequence:
    if path.frame == frame:
        return path
    return PathSequence([Path(seg.xy, forward=seg.forward, frame=frame) for seg in path])


def _clean(obj: Any) -> Any:
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.generic):
        return _clean(obj.item())
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if obj is None or isinstance(obj, bool | int | str):
        return obj
    return str(obj)


def status_json(kind: str, payload: dict[str, Any]) -> str:
    """One ``gerona/events`` message: ``{"kind": kind, **payload}`` as JSON (non-finite floats → null)."""
    return json.dumps(_clean({"kind": kind, **payload}), allow_nan=False)


class TaskSource(StrEnum):
    """Where a task came from: a topic (``goal``, ``path``) or one of the actions."""

    TOPIC = "topic"
    MOVE_BASE = "move_base"
    NAVIGATE_TO_GOAL = "navigate_to_goal"
    FOLLOW_PATH = "follow_path"


class StatusKind(StrEnum):
    """The kind of a message on the node's status topic (and of its event in a recording)."""

    ACCEPTED = "accepted"
    REJECTED = "rejected"
    FEEDBACK = "feedback"
    RESULT = "result"


@dataclass
class Task:
    """The running task: where it came from (`TaskSource`; a source's name is taken too), the goal (None
    for a path) and, for an action, its goal handle."""

    source: TaskSource
    goal: Pose2D | None = None
    handle: Any = None
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        try:
            self.source = TaskSource(self.source)
        except ValueError:
            raise ConfigError(
                f"task source must be one of {', '.join(TaskSource)}, got {self.source!r}"
            ) from None


@dataclass
class StepResult:
    """One cycle: the stack's output (the Navigator's, or the final turn's; ``output.result`` is the
    task's result on the cycle it ends), the task it ran, a new global / local path, the bridge's own
    events (``tf_stale``, ``odometry_stale``, ``aligning``; dicts with ``type`` and ``reason``) and
    ``command``: what to publish (None: nothing)."""

    output: NavOutput
    task: Task | None
    new_global_path: PathSequence | None = None
    local_path: PathSequence | None = None
    local_changed: bool = False
    events: list[dict[str, Any]] = field(default_factory=list)
    command: Command | None = None

    @property
    def result(self) -> NavResult | None:
        return self.output.result


class Bridge:
    """The node without ROS: the latest inputs in (odometry, cloud, map), tasks in, one cycle out.

    ``transforms``: where frames are (the node passes its tf2 listener); None: the odometry's frame only
    (see the module docstring). All methods are called from one thread (the control loop); the ROS layer
    hands the callbacks' data over under its own lock.
    """

    def __init__(self, cfg: NodeConfig, transforms: TransformSource | None = None) -> None:
        self.cfg = cfg
        self.stack = build_stack(cfg, self._plan)
        self.robot = self.stack.robot
        self.navigator = self.stack.navigator
        p = cfg.planner
        params = dict(p.params)
        # as `gerona navigate`: keep the path off the walls by the footprint's radius plus a margin (grid
        # A* plans for a point; the kinematic planner checks the footprint itself and gets the margin only)
        if self.stack.planner_name == "grid":
            params.setdefault("inflate_m", round(self.robot.footprint.radius + PLAN_MARGIN_M, 3))
            params.setdefault("smooth", True)
        else:
            params.setdefault("collision_margin_m", PLAN_MARGIN_M)
        try:
            self.planner = make_planner(self.stack.planner_name, params or None)
        except GeronaError as exc:
            raise ConfigError(f"planner.params: {exc}") from None
        f = cfg.frames
        self.world_frames = tuple(f.world)
        self.tf_mode = cfg.pose_source == "tf" and transforms is not None
        self._odom_frames = OdometryFrames(f.base, self.world_frames)
        self.transforms: TransformSource = (
            transforms if transforms is not None and self.tf_mode else self._odom_frames
        )
        #: the working frame: the global frame with tf, else the first odometry's frame
        self.frame: str | None = f.global_frame if self.tf_mode else None
        self.odom: tuple[float, Pose2D, Twist2D] | None = None  # stamp, pose in its frame, body twist
        self.pose: StampedPose | None = None  # the robot in the working frame at the last cycle
        self.cloud = EMPTY_CLOUD
        self.map: OccupancyGrid | None = None
        self.task: Task | None = None
        self._last_local: Any = None
        self.shaper = CommandShaper(self.robot, smoother_for(self.robot, cfg.velocity_smoother))
        self.stop = self.shaper.stop
        self._align: HeadingAlignment | None = None
        self._align_attempts: tuple[Any, ...] = ()
        self._task_speed = cfg.speed_mps
        self.stale: str | None = None  # why the pose or odometry is stale, None when fresh
        self._stale_since = math.inf

    # -- inputs ------------------------------------------------------------------------------------
    def set_odometry(self, t: float, pose: Pose2D, twist: Twist2D) -> None:
        """An odometry message: its stamp (s), pose (in its frame) and body twist."""
        if not self.tf_mode:
            if self.frame is None:
                self.frame = pose.frame
            pose = relabel(pose, self.frame)
            self._odom_frames.update(t, pose)
        self.odom = (t, pose, twist)

    def set_cloud(self, points: np.ndarray, frame: str, stamp_s: float | None = None) -> None:
        """An obstacle cloud (N×2, in ``frame``, taken at ``stamp_s``) into the robot frame; a cloud in a
        frame with no transform to the robot is skipped (ConfigError names it)."""
        base = self.cfg.frames.base
        if not frame or frame == base:
            self.cloud = points
            return
        sp = self.transforms.lookup(base, frame, stamp_s)
        if sp is None:
            if not self.tf_mode and self.odom is None and frame in self.world_frames:
                return  # a world-frame cloud before the first odometry: nothing to place it with
            raise ConfigError(
                f"point cloud in frame {frame!r}: no transform to the robot frame {base!r}"
                + (" (tf)" if self.tf_mode else f" (frames.base, frames.world {list(self.world_frames)})")
            )
        self.cloud = points_to(sp.pose, points)

    def set_map(self, grid: OccupancyGrid) -> None:
        """A map (in its frame; with tf moved into the global frame)."""
        frame = self.working_frame()
        if self.tf_mode and grid.frame and grid.frame != frame:
            grid = grid_to(self._transform_to_working(grid.frame, "map"), grid)
        self.map = grid
        self.navigator.grid = grid  # the rotations and the back-up check the map besides the cloud

    def set_speed_limit(self, v_mps: float | None) -> None:
        """The dynamic speed limit (m/s; None, 0 or inf: none). Raises ValueError for a bad value."""
        self.shaper.set_speed_limit(v_mps)

    def working_frame(self) -> str:
        return self.frame or (self.odom[1].frame if self.odom is not None else "map")

    def accepts_frame(self, frame: str) -> bool:
        if not frame or frame == self.frame:
            return True
        return self.transforms.lookup(self.working_frame(), frame) is not None

    def robot_pose(self) -> StampedPose | None:
        """The robot in the working frame now (tf: the latest transform; else the latest odometry)."""
        if self.tf_mode:
            return self.transforms.lookup(self.working_frame(), self.cfg.frames.base)
        if self.odom is None:
            return None
        return StampedPose(self.odom[1], self.odom[0])

    @property
    def ready(self) -> bool:
        """Odometry arrived and the robot pose is known: a task can start."""
        return self.odom is not None and self.robot_pose() is not None

    def observation(self) -> Observation | None:
        if self.odom is None or self.pose is None:
            return None
        return Observation(self.pose.stamp_s, self.pose.pose, self.odom[2], obstacles=self.cloud)

    # -- tasks -------------------------------------------------------------------------------------
    def _transform_to_working(self, frame: str, what: str) -> Pose2D:
        wf = self.working_frame()
        sp = self.transforms.lookup(wf, frame)
        if sp is None:
            if self.tf_mode:
                raise ConfigError(f"{what} in frame {frame!r}: tf has no transform {wf!r} ← {frame!r}")
            raise ConfigError(
                f"{what} in frame {frame!r}: the bridge works in the odometry frame {wf!r} and takes "
                f"frames {list(self.world_frames)} as that frame (pose_source: odom, no tf lookup)"
            )
        return sp.pose

    def to_working(self, pose: Pose2D, what: str = "goal") -> Pose2D:
        """``pose`` (in its frame; empty: the working frame) in the working frame.

        Raises:
            ConfigError: no transform from its frame.
        """
        wf = self.working_frame()
        if not pose.frame or pose.frame == wf:
            return relabel(pose, wf)
        return pose_to(self._transform_to_working(pose.frame, what), pose)

    def _begin(self, task: Task, options: FollowerOptions | None) -> Task | None:
        v = options.velocity_mps if options is not None else None
        self._task_speed = v if v is not None else self.cfg.speed_mps
        self._align = None
        old, self.task = self.task, task
        return old

    def navigate_to(
        self,
        goal: Pose2D,
        task: Task,
        *,
        planner_options: dict[str, Any] | None = None,
        follower_options: FollowerOptions | None = None,
        failure_mode: str | None = None,
    ) -> Task | None:
        """Start a navigate-to-goal task; returns the task it preempted (if any).

        Raises:
            ConfigError: the goal's frame has no transform to the working frame.
        """
        goal = self.to_working(goal, "goal")
        task.goal = goal
        opts = follower_options or FollowerOptions(init_mode=self.cfg.init_mode)
        self.navigator.navigate_to(
            goal,
            planner_options=planner_options,
            follower_options=opts,
            failure_mode=failure_mode or self.cfg.navigation.failure_mode,
        )
        return self._begin(task, opts)

    def follow_path(
        self, path: PathSequence, task: Task, options: FollowerOptions | None = None
    ) -> Task | None:
        """Start following ``path``; returns the task it preempted (if any)."""
        wf = self.working_frame()
        if path.frame and path.frame != wf:
            path = path_to(self._transform_to_working(path.frame, "path"), path)
        opts = options or FollowerOptions(init_mode=self.cfg.init_mode)
        self.navigator.follow_path(relabel_path(path, wf), opts)
        return self._begin(task, opts)

    def cancel(self, t: float) -> tuple[Task | None, NavResult | None]:
        task, self.task = self.task, None
        if self._align is not None:
            self._align = None
            return task, NavResult(NavStatus.ABORTED, "cancelled", t)
        return task, self.navigator.cancel(t)

    @property
    def active(self) -> bool:
        """A task runs (the Navigator's, or the final turn to the goal's heading)."""
        return self.navigator.active or self._align is not None

    # -- planning ----------------------------------------------------------------------------------
    def _plan(self, start: Pose2D, goal: Pose2D, options: dict[str, Any], obs: Observation) -> Any:
        p = self.cfg.planner
        frame = start.frame
        grid = relabel_grid(self.map, frame) if self.map is not None else None
        g = planning_grid(
            grid,
            [(start.x, start.y), (goal.x, goal.y)],
            resolution_m=p.resolution_m,
            margin_m=p.margin_m,
            outside=FREE if p.outside_map == "free" else UNKNOWN,
            frame=frame,
        )
        defaults = {
            "goal_tolerance_m": p.goal_tolerance_m,
            "goal_tolerance_rad": p.goal_tolerance_rad,
            "allow_reverse": p.allow_reverse,
            "time_budget_s": p.time_budget_s,
        }
        fn = planner_function(
            self.planner, grid=g, robot=self.robot, mark_obstacles=p.mark_obstacles, request_defaults=defaults
        )
        return fn(start, goal, options, obs)

    # -- the cycle ---------------------------------------------------------------------------------
    def _check_stale(self, t: float, res: StepResult) -> None:
        """Set ``self.stale`` (why odometry or the robot pose is too old at ``t``); an event when it
        becomes stale."""
        n, f = self.cfg.navigation, self.cfg.frames
        why = None
        if self.odom is not None and t - self.odom[0] > n.watchdog_timeout_s:
            why = (
                f"odometry_stale: the last odometry is {t - self.odom[0]:.2f} s old "
                f"(> navigation.watchdog_timeout_s {n.watchdog_timeout_s:g} s)"
            )
        elif self.tf_mode and self.pose is not None and t - self.pose.stamp_s > f.tf_timeout_s:
            why = (
                f"tf_stale: the transform {self.working_frame()} → {f.base} is {t - self.pose.stamp_s:.2f} s "
                f"old (> frames.tf_timeout_s {f.tf_timeout_s:g} s)"
            )
        if why is not None and self.stale is None:
            kind, _, reason = why.partition(": ")
            res.events.append({"t": t, "type": kind, "reason": reason})
            self._stale_since = t
        self.stale = why

    def _speed(self) -> None:
        """The controller's desired speed: the task's, under the speed limit."""
        lim = self.shaper.speed_limit_mps
        v = self._task_speed if lim is None else min(self._task_speed, lim)
        ctrl = self.stack.follower.controller
        if ctrl.desired_speed_mps != v:
            ctrl.set_desired_speed(v)
            lp = self.stack.follower.local_planner
            if lp is not None and hasattr(lp, "set_velocity"):
                lp.set_velocity(v)

    def step(self, t: float) -> StepResult:
        """One control cycle at ``t`` (s, the clock of the stamps)."""
        task = self.task
        self.pose = self.robot_pose()
        res = StepResult(NavOutput(self.stop), task)
        self._check_stale(t, res)
        obs = None if self.stale is not None else self.observation()
        if self._align is not None:
            self._step_alignment(t, obs, res)
        else:
            self._speed()
            out = self.navigator.step(obs, t)
            res.output = out
            self._paths(out, res)
            result = out.result
            if result is not None and self.stale is not None and result.status is NavStatus.OTHER_ERROR:
                out.result = replace(result, reason=self.stale.partition(": ")[2])
            if result is not None and result.status is NavStatus.SUCCESS and self._wants_alignment(task):
                assert task is not None and task.goal is not None
                n = self.cfg.navigation
                self._align = HeadingAlignment(
                    self.robot, task.goal.yaw, n.yaw_goal_tolerance_rad, n.align_timeout_s, t
                )
                self._align_attempts = result.attempts
                res.events.append({"t": t, "type": "aligning", "reason": "turning to the goal's heading"})
                self._step_alignment(t, obs, res, out.events)
        if res.result is not None:
            self.task = None
        active = self.active and res.result is None
        res.command = self.shaper.shape(t, res.output.command, active=active, stale=self.stale is not None)
        return res

    def _wants_alignment(self, task: Task | None) -> bool:
        return (
            task is not None
            and task.goal is not None
            and self.cfg.navigation.align_heading
            and can_turn_in_place(self.robot)
        )

    def _step_alignment(
        self, t: float, obs: Observation | None, res: StepResult, events: list[Any] | None = None
    ) -> None:
        """The final turn: ``res.output`` is its command (and its result when it ends)."""
        al = self._align
        assert al is not None
        res.output = NavOutput(self.stop, list(events or []))
        if obs is None:  # stale: hold still; the watchdog time ends the task as the Navigator's would
            if self.stale is not None and t - self._stale_since > self.cfg.navigation.watchdog_timeout_s:
                self._align = None
                reason = self.stale.partition(": ")[2]
                res.output.result = NavResult(NavStatus.OTHER_ERROR, reason, t, self._align_attempts)
            return
        cmd, done = al.step(obs.pose.yaw, t)
        res.output.command = cmd
        if done is None:
            return
        self._align = None
        if done:
            reason = f"goal reached, heading within {al.tolerance_rad:g} rad"
            res.output.result = NavResult(NavStatus.SUCCESS, reason, t, self._align_attempts)
        else:
            err = al.error(obs.pose.yaw)
            reason = f"at the goal but not at its heading after {al.timeout_s:g} s ({err:+.2f} rad off)"
            res.output.result = NavResult(NavStatus.OTHER_ERROR, reason, t, self._align_attempts)

    def _paths(self, out: NavOutput, res: StepResult) -> None:
        fol = self.stack.follower
        if any(e.kind is Feedback.PATH_READY for e in out.events) and fol.path is not None:
            res.new_global_path = fol.path
        local = fol.local_path if fol.local_path is not None else fol.controller.active_segment
        if local is not self._last_local:
            self._last_local = local
            res.local_changed = True
            if local is not None:
                res.local_path = local if isinstance(local, PathSequence) else PathSequence([local])


__all__ = [
    "MAX_PLANNING_CELLS",
    "PLAN_MARGIN_M",
    "Bridge",
    "NavigationStack",
    "StepResult",
    "Task",
    "build_stack",
    "default_planner",
    "planning_grid",
    "relabel",
    "relabel_grid",
    "relabel_path",
    "status_json",
]
