"""The configuration of ``gerona ros-node``: one schema (:class:`NodeConfig`), validated once; unknown keys
are refused and a bad value is a `ConfigError` naming its key.

Sources, each over the one before: defaults ← ``--scenario`` (its robot, controller, speed, collision
avoider, supervisors, local planner, navigator) ← ``--config`` YAML ← CLI options ← the node's private ROS
parameters (``_speed_mps:=1.2`` on the command line; a launch file's ``<rosparam file=... command="load"/>``,
e.g. ``ros/gerona_ros/config/navigation.yaml``). Keys: ``robot`` (a preset name or a scenario ``robot:``
block), ``controller`` (a name or ``{name, params, speed_law}``; default the ``orthexp`` family, which
covers every drive), ``speed_mps``, ``planner``, ``navigation`` (failure mode, watchdog, the final turn to
the goal's heading), ``navigator`` (a scenario's ``navigator:`` block: blocked detection and the
recovery sequence, move_base's ``recovery_behaviors``), ``init_mode``, ``collision_avoider`` /
``supervisors`` / ``local_planner`` (the scenario blocks of the same names: the follower is built as a
scenario's), ``topics``, ``frames`` (tf frames and timeout), ``pose_source`` (``tf`` or ``odom``),
``control_rate_hz``, ``actions``,
``move_base``, ``velocity_smoother``, ``publish_idle_commands``, ``map_file`` (plan on this map instead of
the ``map`` topic) and ``record`` (a log of the node's traffic, :class:`RecordSpec`).
A robot description file named in ``robot`` is relative to the ``--config`` file that names it (else to the
working directory).
"""

from __future__ import annotations

import math
from pathlib import Path as FsPath
from typing import Annotated, Any, Literal

from pydantic import Field, ValidationError, field_validator

from gerona.config_file import deep_merge, read_yaml_mapping
from gerona.core.models import StrictModel
from gerona.errors import ConfigError
from gerona.io import topics as T
from gerona.navigation.task import ODOMETRY_WATCHDOG_S
from gerona.sim.scenario import AvoiderSpec, ControllerSpec, LocalPlannerSpec, RobotSpec
from gerona.sim.scenario_types import NonNeg, Positive


class PlannerSpec(StrictModel):
    """The global planner. ``name``: ``grid`` or ``kinematic`` (None: kinematic for Ackermann and
    bi-steer robots, grid otherwise); ``params``: the planner's parameters (defaults added: ``grid``
    ``inflate_m`` = footprint radius + 0.15 m and ``smooth: true``; ``kinematic`` ``collision_margin_m``
    0.15 m). ``goal_tolerance_m`` /
    ``goal_tolerance_rad`` / ``allow_reverse`` / ``time_budget_s``: the plan request's. ``resolution_m``
    and ``margin_m``: the empty grid used without a map (and the padding of a map that does not contain
    start and goal), whose cells are ``outside_map`` (free or unknown). ``mark_obstacles``: mark the
    obstacle cloud into the grid before planning."""

    name: Literal["grid", "kinematic"] | None = None
    params: dict[str, Any] = Field(default_factory=dict)
    goal_tolerance_m: Positive = 0.1
    goal_tolerance_rad: Positive = math.radians(10.0)
    allow_reverse: bool = True
    time_budget_s: Positive = 5.0
    resolution_m: Positive = 0.1
    margin_m: NonNeg = 5.0
    outside_map: Literal["free", "unknown"] = "free"
    mark_obstacles: bool = True


class NavigationSpec(StrictModel):
    """The Navigator of topic and move_base goals (a navigate_to_goal action goal brings its own failure
    mode). ``failure_mode``: ``replan`` (default: plan again, with the obstacles seen meanwhile, up to
    ``num_replan_attempts`` times) or ``abort``. ``task_timeout_s``: None = no limit.
    ``watchdog_timeout_s``: odometry older than this (by its stamp, or not advancing) stops the robot and
    ends the task; no command computed from older odometry is published. ``align_heading``: a robot that
    can turn in place (differential, skid-steer, omni) turns to the goal's heading at the goal, within
    ``yaw_goal_tolerance_rad`` (move_base's ``yaw_goal_tolerance``), at most ``align_timeout_s``."""

    failure_mode: Literal["abort", "replan"] = "replan"
    num_replan_attempts: Annotated[int, Field(ge=0)] = 5
    replan_period_s: Positive = 0.5
    watchdog_timeout_s: Positive = ODOMETRY_WATCHDOG_S
    task_timeout_s: Positive | None = None
    align_heading: bool = True
    yaw_goal_tolerance_rad: Positive = 0.1
    align_timeout_s: Positive = 20.0


def _default_avoider() -> AvoiderSpec:
    # on a robot a stop at an obstacle should end the attempt, so that a replan goes around it
    return AvoiderSpec(abort=True)


class TopicsSpec(StrictModel):
    """Topic and action names; the defaults are the project's table (:mod:`gerona.io.topics`: the names
    of the logs, relative here) and move_base's. Relative names resolve in the node's namespace, ``~`` in
    its private one; standard ROS remapping ``odom:=/robot/odom`` works too. An empty name disables that
    input/output. Inputs: ``odom``, ``scan`` (sensor_msgs/LaserScan) and ``obstacle_cloud``
    (PointCloud2) — the newest of the two is the obstacle cloud —, ``map``, ``goal`` and
    ``move_base_simple`` (PoseStamped goals; the latter becomes a ``move_base`` action goal, as in
    move_base), ``path``, ``cancel``, ``speed_limit`` (std_msgs/Float64, m/s; 0 or inf lifts it).
    Outputs: ``cmd_vel``, ``ackermann_cmd``, ``plan`` / ``local_plan`` (Nav2's names) and ``navfn_plan``
    (the plan again, under move_base's name), ``current_goal``, ``events`` (one JSON object per task
    event and result). Actions: ``move_base`` (move_base_msgs/MoveBase), ``navigate_to_goal``,
    ``follow_path`` (path_msgs)."""

    odom: str = T.live(T.ODOM)
    scan: str = T.live(T.SCAN)
    obstacle_cloud: str = T.live(T.OBSTACLE_CLOUD)
    map: str = T.live(T.MAP)
    goal: str = "goal"
    move_base_simple: str = "move_base_simple/goal"
    path: str = "path"
    cancel: str = "~cancel"
    speed_limit: str = "speed_limit"
    cmd_vel: str = T.live(T.CMD_VEL)
    ackermann_cmd: str = T.live(T.ACKERMANN_CMD)
    plan: str = T.live(T.PLAN)
    navfn_plan: str = "move_base/NavfnROS/plan"
    local_plan: str = T.live(T.LOCAL_PLAN)
    current_goal: str = "move_base/current_goal"
    events: str = T.live(T.EVENTS)
    move_base: str = "move_base"
    navigate_to_goal: str = "navigate_to_goal"
    follow_path: str = "follow_path"


class FramesSpec(StrictModel):
    """Frames (REP-105). With ``pose_source: tf`` the robot pose is the transform ``global_frame`` →
    ``base`` (move_base's ``global_frame`` and ``robot_base_frame``; map → odom → base_link through tf2),
    goals, paths, maps and clouds in other frames are transformed into it, and a pose older than
    ``tf_timeout_s`` (by its stamp; move_base's ``transform_tolerance``) stops the robot with a
    ``tf_stale`` event. ``base``: the robot frame (clouds in it are used as is). ``world``: with
    ``pose_source: odom``, the frames taken as the odometry's frame (no tf lookup)."""

    global_frame: str = T.MAP_FRAME
    odom: str = T.ODOM_FRAME
    base: str = T.BASE_FRAME
    tf_timeout_s: Positive = 0.5
    world: list[str] = Field(default_factory=lambda: [T.ODOM_FRAME, T.MAP_FRAME])


class LinearAxisSpec(StrictModel):
    """A linear axis of the velocity smoother; None: from the robot's limits."""

    max_velocity_mps: Positive | None = None
    max_accel_mps2: Positive | None = None
    max_jerk_mps3: Positive | None = None


class AngularAxisSpec(StrictModel):
    """The yaw axis of the velocity smoother; None: from the robot's limits."""

    max_velocity_rps: Positive | None = None
    max_accel_rps2: Positive | None = None
    max_jerk_rps3: Positive | None = None


class SmootherSpec(StrictModel):
    """The velocity smoother every published command passes (:mod:`gerona.safety.velocity_smoother`):
    per axis velocity, acceleration and jerk limits (defaults: the robot's limits, jerk 5 × the
    acceleration per second) and ``timeout_s``: a command stream older than this gives zero;
    ``enabled: false`` passes commands unsmoothed."""

    enabled: bool = True
    timeout_s: Positive = 0.25
    vx: LinearAxisSpec = Field(default_factory=LinearAxisSpec)
    vy: LinearAxisSpec = Field(default_factory=LinearAxisSpec)
    omega: AngularAxisSpec = Field(default_factory=AngularAxisSpec)

    def overrides(self) -> dict[str, dict[str, float | None]]:
        """Per axis ``max_velocity`` / ``max_accel`` / ``max_jerk`` (None: the robot's)."""
        out: dict[str, dict[str, float | None]] = {}
        for axis in ("vx", "vy", "omega"):
            spec = getattr(self, axis)
            out[axis] = {k.rsplit("_", 1)[0]: v for k, v in spec.model_dump().items()}
        return out


class MoveBaseSpec(StrictModel):
    """The move_base action server (``topics.move_base``) and ``move_base_simple/goal``. While an action's
    task runs, its feedback goes out ``feedback_rate_hz`` (move_base: the robot pose; navigate_to_goal
    and follow_path: ``MOVING``, as the original's path follower sent it)."""

    enabled: bool = True
    feedback_rate_hz: Annotated[float, Field(gt=0, le=1000)] = 10.0


class RecordSpec(StrictModel):
    """A log of the node's traffic (:mod:`gerona.io.mcap_bridge`): ``file`` (an MCAP log, or a ROS 1 bag
    for a ``.bag`` name; its directory must exist; a plain string for ``record`` is this field),
    ``cloud_period_s`` (obstacle clouds at most this often; 0: every one), ``chunk_period_s`` (log time
    per chunk: what a killed node can lose at most) and ``compression``."""

    file: str
    cloud_period_s: NonNeg = 0.1
    chunk_period_s: Positive = 1.0
    compression: Literal["zstd", "lz4", "none"] = "zstd"

    @field_validator("file")
    @classmethod
    def _directory_exists(cls, v: str) -> str:
        if not v.strip():
            raise ValueError("an empty file name")
        parent = FsPath(v).expanduser().parent
        if not parent.is_dir():
            raise ValueError(f"directory {str(parent)!r} does not exist")
        return str(FsPath(v).expanduser())


class NodeConfig(StrictModel):
    """Everything ``gerona ros-node`` needs (see the module docstring). ``collision_avoider`` defaults to
    the collision box with ``abort: true`` (a stop ends the attempt, and ``failure_mode: replan`` plans
    around what the cloud shows); ``null`` disables it."""

    robot: RobotSpec = Field(default="summit_xl", validate_default=True)
    controller: ControllerSpec = Field(default_factory=ControllerSpec)
    speed_mps: Positive = 0.8
    planner: PlannerSpec = Field(default_factory=PlannerSpec)
    navigation: NavigationSpec = Field(default_factory=NavigationSpec)
    navigator: Any = Field(default=None, validate_default=True)
    init_mode: Literal["stop", "continue"] = "stop"
    collision_avoider: AvoiderSpec | None = Field(default_factory=_default_avoider)
    supervisors: list[dict[str, Any]] = Field(default_factory=list)
    local_planner: LocalPlannerSpec | None = None
    topics: TopicsSpec = Field(default_factory=TopicsSpec)
    frames: FramesSpec = Field(default_factory=FramesSpec)
    pose_source: Literal["tf", "odom"] = "tf"
    control_rate_hz: Annotated[float, Field(gt=0, le=1000)] = 50.0
    actions: bool = True
    move_base: MoveBaseSpec = Field(default_factory=MoveBaseSpec)
    velocity_smoother: SmootherSpec = Field(default_factory=SmootherSpec)
    publish_idle_commands: bool = False
    map_file: str | None = None
    record: RecordSpec | None = None

    @field_validator("controller", mode="before")
    @classmethod
    def _controller_str(cls, v: Any) -> Any:
        return {"name": v} if isinstance(v, str) else v

    @field_validator("record", mode="before")
    @classmethod
    def _record_str(cls, v: Any) -> Any:
        if isinstance(v, FsPath):
            v = str(v)
        if isinstance(v, str):
            return {"file": v} if v else None  # an empty ROS parameter: no log
        return v

    @field_validator("navigator", mode="before")
    @classmethod
    def _navigator(cls, v: Any) -> Any:
        """A scenario's ``navigator:`` block (start rotation, goal heading, blocked detection, the recovery
        sequence: `gerona.navigation.navigator_options`) → `NavigatorOptions`."""
        from gerona.navigation import NavigatorOptions, navigator_options

        if isinstance(v, NavigatorOptions):
            return v
        if v is not None and not isinstance(v, dict):
            raise ValueError("must be a mapping")
        try:
            return navigator_options(v)
        except ConfigError as exc:
            raise ValueError(str(exc)) from None

    @field_validator("robot", mode="before")
    @classmethod
    def _robot(cls, v: Any) -> Any:
        if isinstance(v, RobotSpec):
            return v
        return RobotSpec.model_validate({"preset": v} if isinstance(v, str) else v)


def format_validation(exc: ValidationError, source: str) -> str:
    parts = []
    for e in exc.errors():
        loc = ".".join(str(p) for p in e["loc"]) or "(top level)"
        msg = "unknown key" if e["type"] == "extra_forbidden" else e["msg"]
        val = e.get("input")
        shown = "" if isinstance(val, dict | list) or e["type"] == "missing" else f" (got {val!r})"
        parts.append(f"{loc}: {msg}{shown}")
    return f"{source}: invalid ros-node configuration: " + "; ".join(parts)


def _robot_file_relative_to(data: dict[str, Any], config_file: str | FsPath) -> dict[str, Any]:
    """``data`` with a relative robot description file in ``robot`` made relative to ``config_file``."""
    from gerona.robots.description import resolve_robot_path

    robot = data.get("robot")
    folder = FsPath(config_file).resolve().parent
    if isinstance(robot, str):
        return {**data, "robot": resolve_robot_path(robot, folder)}
    if isinstance(robot, dict) and isinstance(robot.get("preset"), str):
        return {**data, "robot": {**robot, "preset": resolve_robot_path(robot["preset"], folder)}}
    return data


def load_node_config(
    *,
    config_file: str | FsPath | None = None,
    scenario: str | None = None,
    overrides: dict[str, Any] | None = None,
    ros_params: dict[str, Any] | None = None,
) -> NodeConfig:
    """The node's configuration: defaults ← ``scenario`` (robot, controller, speed) ← ``config_file`` ←
    ``overrides`` (CLI options) ← ``ros_params`` (the node's private parameters).

    Raises:
        ConfigError: a missing or malformed file, an unknown key or an invalid value (named).
    """
    data: dict[str, Any] = {}
    source = "defaults"
    if scenario is not None:
        from gerona.sim.runner import resolve_scenario

        scn = resolve_scenario(scenario)
        data = {
            "robot": scn.robot.model_dump(exclude_none=True),
            "controller": scn.controller.model_dump(),
            "speed_mps": scn.speed,
            "supervisors": list(scn.supervisors),
        }
        if scn.collision_avoider is not None:
            data["collision_avoider"] = scn.collision_avoider.model_dump()
        if scn.local_planner is not None:
            data["local_planner"] = scn.local_planner.model_dump()
        if scn.navigator:
            data["navigator"] = dict(scn.navigator)
        source = f"scenario {scn.name}"
    if config_file is not None:
        top = _robot_file_relative_to(read_yaml_mapping(config_file, "ros-node configuration"), config_file)
        data = deep_merge(data, top)
        source = str(config_file)
    if overrides:
        data = deep_merge(data, {k: v for k, v in overrides.items() if v is not None})
    if ros_params:
        data = deep_merge(data, ros_params)
        source += " + ROS parameters"
    try:
        return NodeConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation(exc, source)) from None


__all__ = [
    "ControllerSpec",
    "FramesSpec",
    "NavigationSpec",
    "NodeConfig",
    "PlannerSpec",
    "RecordSpec",
    "TopicsSpec",
    "deep_merge",
    "format_validation",
    "load_node_config",
    "read_yaml_mapping",
]
