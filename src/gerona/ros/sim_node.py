"""``gerona ros-sim``: the built-in simulator served over the topics of ``gerona ros-node`` (or of a robot).

It steps the simulator in real time at the scenario's control rate and

- subscribes ``cmd_vel`` (geometry_msgs/Twist, the body velocity; a steered robot's angle follows from
  the yaw rate) and, for an Ackermann robot, ``ackermann_cmd`` (ackermann_msgs/AckermannDriveStamped);
  the newest command of either wins, and none for ``command_timeout_s`` stops the robot (as a base
  driver does); ``initialpose`` (geometry_msgs/PoseWithCovarianceStamped, RViz's "2D Pose Estimate")
  puts the robot there;
- publishes ``odom`` (nav_msgs/Odometry: the pose source's pose — ground truth, or drifting odometry if
  the scenario says so — in ``odom``, the body twist in ``base_link``), ``scan`` (sensor_msgs/LaserScan
  of the simulated lidar in ``laser``, REP-117 ranges) and ``obstacle_cloud`` (sensor_msgs/PointCloud2
  of its returns, in ``base_link``), both at the lidar's rate, ``map`` (nav_msgs/OccupancyGrid, latched,
  if a map is given or ``--obstacle-map`` is on), ``ground_truth/odom`` (nav_msgs/Odometry of the true
  pose in ``map``), ``gerona/events`` (std_msgs/String JSON: collisions, on the stream ``ros-node``
  writes its task events to) and, unless ``publish_tf`` is off, ``/tf`` odom → base_link and
  ``/tf_static`` map → odom (identity) and base_link → laser (the lidar's mount);
- publishes ``/clock`` (rosgraph_msgs/Clock): the simulator's time, from the wall time at its start, one
  tick per simulator step. With ``/use_sim_time`` set (a launch file's ``<param name="use_sim_time"
  value="true"/>``) every stamp is that clock and the other nodes run on it, and ``real_time_factor``
  (default 1) sets how fast it runs against the wall clock; without it the stamps are the wall time and
  the factor must be 1.

The names are the project's table (:mod:`gerona.io.topics`), the ones a simulator log has. The private
parameters are `SimNodeConfig`'s keys (``scenario``, ``robot``, ``map_file`` too, so that a launch file can
set them).

The world is the scenario's: its obstacles and its ``map:`` (``--map FILE`` replaces that), whose
occupied cells collide and are seen by the lidar; the map is also published on ``map`` (what map_server
would do). A scenario without a lidar gets the default one (10 m, 360°, 1°, 10 Hz): the navigation stack
needs a cloud. ``--obstacle-map`` rasterises the world's shape obstacles into the published map (a
perfect prior map; a grid around them and the start if there is no map).
"""

from __future__ import annotations

import json
import math
import threading
import time
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Annotated, Any

import numpy as np
from pydantic import Field, ValidationError

from gerona.core.models import StrictModel
from gerona.errors import ConfigError
from gerona.geometry import Pose2D
from gerona.io import topics as T
from gerona.planning import OCCUPIED, OccupancyGrid
from gerona.robots import Command, Kinematics, RobotModel, stop_command
from gerona.sim.scenario_types import NonNeg, Positive


class SimTopics(StrictModel):
    """The defaults are the project's table (:mod:`gerona.io.topics`), relative names; empty: off."""

    cmd_vel: str = T.live(T.CMD_VEL)
    ackermann_cmd: str = T.live(T.ACKERMANN_CMD)
    initialpose: str = "initialpose"
    odom: str = T.live(T.ODOM)
    scan: str = T.live(T.SCAN)
    obstacle_cloud: str = T.live(T.OBSTACLE_CLOUD)
    map: str = T.live(T.MAP)
    ground_truth: str = T.live(T.GROUND_TRUTH)
    events: str = T.live(T.EVENTS)
    clock: str = "/clock"


class SimFrames(StrictModel):
    map: str = T.MAP_FRAME
    odom: str = T.ODOM_FRAME
    base: str = T.BASE_FRAME
    laser: str = T.LASER_FRAME


class ObstacleMapSpec(StrictModel):
    """Rasterise the world's obstacles into the published map: ``resolution_m``, ``margin_m`` around the
    obstacles and the start (ignored when a ``--map`` is given: its grid is used)."""

    enabled: bool = False
    resolution_m: Positive = 0.05
    margin_m: NonNeg = 5.0


class StartSpec(StrictModel):
    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0


class SimNodeConfig(StrictModel):
    """``gerona ros-sim``'s own settings (the robot, world and sensors come from the scenario:
    ``scenario``, a built-in name or YAML file, None an empty world; ``robot`` replaces its robot;
    ``map_file`` its map). ``real_time_factor``: simulated seconds per wall second (needs
    ``/use_sim_time``)."""

    scenario: str | None = None
    robot: str | None = None
    map_file: str | None = None
    real_time_factor: Annotated[float, Field(gt=0, le=100)] = 1.0
    topics: SimTopics = Field(default_factory=SimTopics)
    frames: SimFrames = Field(default_factory=SimFrames)
    publish_tf: bool = True
    command_timeout_s: Positive = 0.5
    max_catch_up_steps: Annotated[int, Field(ge=1, le=100)] = 5
    start: StartSpec | None = None
    obstacle_map: ObstacleMapSpec = Field(default_factory=ObstacleMapSpec)


def load_sim_config(
    config_file: str | FsPath | None = None,
    *,
    overrides: dict[str, Any] | None = None,
    ros_params: dict[str, Any] | None = None,
) -> SimNodeConfig:
    """Defaults ← ``config_file`` ← ``overrides`` ← the node's private ROS parameters; ConfigError names
    the offending key."""
    from gerona.ros.config import deep_merge, format_validation, read_yaml_mapping

    data: dict[str, Any] = {}
    source = "defaults"
    if config_file is not None:
        data = read_yaml_mapping(config_file, "ros-sim configuration")
        source = str(config_file)
    if overrides:
        data = deep_merge(data, overrides)
    if ros_params:
        data = deep_merge(data, ros_params)
        source += " + ROS parameters"
    try:
        return SimNodeConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation(exc, source).replace("ros-node", "ros-sim")) from None


# ---------------------------------------------------------------------- maps ↔ obstacles
def rasterise(world: Any, grid: OccupancyGrid) -> OccupancyGrid:
    """``grid`` with every cell touched by one of ``world``'s obstacles set occupied."""
    import shapely

    res = grid.resolution
    ix, iy = np.meshgrid(np.arange(grid.width), np.arange(grid.height))
    o = grid.origin
    c, s = math.cos(o.yaw), math.sin(o.yaw)
    lx, ly = (ix + 0.5) * res, (iy + 0.5) * res
    xs, ys = o.x + c * lx - s * ly, o.y + s * lx + c * ly
    data = np.array(grid.data)
    for ob in world.obstacles:
        shape = ob.to_shapely().buffer(0.5 * math.sqrt(2.0) * res)  # any cell the obstacle touches
        data[shapely.contains_xy(shape, xs, ys)] = OCCUPIED
    return grid.with_data(data)


def obstacle_grid(world: Any, start: Pose2D, spec: ObstacleMapSpec, frame: str) -> OccupancyGrid:
    """An empty grid around the world's obstacles and the start (``spec.margin_m``), obstacles marked."""
    pts = [(start.x, start.y)]
    for ob in world.obstacles:
        r = ob.bounding_radius
        pts += [(ob.cx - r, ob.cy - r), (ob.cx + r, ob.cy + r)]
    xy = np.asarray(pts)
    lo, hi = xy.min(axis=0) - spec.margin_m, xy.max(axis=0) + spec.margin_m
    res = spec.resolution_m
    nx, ny = math.ceil((hi[0] - lo[0]) / res), math.ceil((hi[1] - lo[1]) / res)
    grid = OccupancyGrid(
        np.zeros((ny, nx), np.int8), res, Pose2D(float(lo[0]), float(lo[1]), 0.0, frame), frame
    )
    return rasterise(world, grid)


# ---------------------------------------------------------------------- the simulator setup
@dataclass
class SimSetup:
    robot: RobotModel
    simulator: Any
    start: Pose2D
    map: OccupancyGrid | None
    seed: int
    name: str


def build_sim(
    *,
    scenario: str | None = None,
    robot: str | None = None,
    map_file: str | None = None,
    cfg: SimNodeConfig | None = None,
    seed: int | None = None,
) -> SimSetup:
    """The simulator of ``scenario`` (a built-in name or YAML file; None: an empty world) with ``robot``
    (a preset name or a robot description file, replacing the scenario's), ``map_file`` as the scenario's
    map (its occupied cells are obstacles), a default lidar if the scenario has none, and ``seed`` (if
    given) as the scenario's seed;
    the engine is the scenario's (`gerona.sim.engine.build_engine`, every engine-level field honoured).
    Raises ConfigError naming the bad field or file."""
    from gerona.sim.build import build_map, build_path, build_robot, build_world, start_pose
    from gerona.sim.engine import build_engine, check_terrains
    from gerona.sim.runner import resolve_scenario
    from gerona.sim.scenario import parse_scenario

    cfg = cfg or SimNodeConfig()
    scenario = scenario if scenario is not None else cfg.scenario
    robot = robot if robot is not None else cfg.robot
    map_file = map_file if map_file is not None else cfg.map_file
    if scenario is not None:
        scn = resolve_scenario(scenario)
    else:
        scn = parse_scenario({"name": "ros_sim_empty", "start": {}}, source="ros-sim")
    changes: dict[str, Any] = {}
    if robot is not None:
        from gerona.robots.description import resolve_robot_path

        changes["robot"] = {"preset": resolve_robot_path(robot, FsPath.cwd())}  # not the scenario's folder
        changes["controller"] = "orthexp"  # the simulator runs none; a family that fits every drive
    if scn.sensors.lidar is None:
        changes["sensors"] = {**scn.sensors.model_dump(), "lidar": {}}
    if map_file is not None:
        p = FsPath(map_file)
        if not p.is_file():
            raise ConfigError(f"--map: {p}: map file not found")
        changes["map"] = {"file": str(p.resolve())}
    if seed is not None:
        changes["seed"] = seed
    if changes:
        scn = scn.with_overrides(**changes)
    robot_model = build_robot(scn.robot)
    check_terrains(scn, robot_model)
    path = build_path(scn) if scn.path is not None else None  # where the robot starts, planted obstacles
    world = build_world(scn, path)
    engine = build_engine(scn, robot_model, world)
    if path is not None:
        start = start_pose(scn, path)
    else:
        s = scn.start
        start = Pose2D(s.x, s.y, s.yaw) if s is not None else Pose2D(0.0, 0.0, 0.0)
    grid = build_map(scn)  # the scenario's map (or --map): walls in the world, published on `map`
    if cfg.start is not None:
        start = Pose2D(cfg.start.x, cfg.start.y, cfg.start.yaw)
    if cfg.obstacle_map.enabled and world.obstacles:
        if grid is not None:
            grid = rasterise(world, grid)
        else:
            grid = obstacle_grid(world, start, cfg.obstacle_map, cfg.frames.map)
    return SimSetup(robot_model, engine, start, grid, scn.seed, scn.name)


# ---------------------------------------------------------------------- the ROS node
class RosSimNode:
    """The ROS wiring of a `SimSetup` (module docstring). Call :meth:`spin`."""

    def __init__(self, setup: SimSetup, cfg: SimNodeConfig) -> None:
        import rospy
        from std_msgs.msg import String

        self.rospy = rospy
        self.setup = setup
        self.cfg = cfg
        self.robot = setup.robot
        self.sim = setup.simulator
        self._stop = stop_command(self.robot.kinematics)
        self._lock = threading.Lock()
        self._cmd: tuple[float, Command] | None = None
        self._reset_to: Pose2D | None = None
        self._String = String
        self.sim_time = bool(rospy.get_param("/use_sim_time", False))
        if cfg.real_time_factor != 1.0 and not self.sim_time:
            raise ConfigError(
                f"real_time_factor {cfg.real_time_factor:g} needs /use_sim_time (the stamps are wall time)"
            )
        self._clock0 = time.time()
        self._clock_s = self._clock0  # the simulator's clock (s): wall time at the start + steps × dt
        self._steps = 0
        self._advertise()
        self._subscribe()
        self._collided = False
        self._last_cloud: Any = None
        self.pub_clock = None
        if cfg.topics.clock:
            from rosgraph_msgs.msg import Clock

            self.pub_clock = rospy.Publisher(cfg.topics.clock, Clock, queue_size=10)
            self._Clock = Clock
        rospy.loginfo(
            "gerona ros-sim: scenario %s, %s robot at (%.2f, %.2f, %.2f), %g Hz, %d obstacle(s)%s",
            setup.name,
            self.robot.name,
            *setup.start.as_tuple(),
            1.0 / self.sim.control_dt,
            len(self.sim.world.obstacles),
            ", map published" if self.pub_map is not None else "",
        )
        if self.sim_time:
            rospy.loginfo("gerona ros-sim: /use_sim_time: clock at %g × real time", cfg.real_time_factor)

    def _advertise(self) -> None:
        """The simulator's publishers (a topic named empty is not published); the map is published once."""
        from nav_msgs.msg import OccupancyGrid as GridMsg
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import LaserScan, PointCloud2
        from std_msgs.msg import String

        rospy, cfg, setup, top = self.rospy, self.cfg, self.setup, self.cfg.topics
        self.pub_odom = rospy.Publisher(top.odom, Odometry, queue_size=5)
        self.pub_cloud = (
            rospy.Publisher(top.obstacle_cloud, PointCloud2, queue_size=2) if top.obstacle_cloud else None
        )
        self.pub_scan = rospy.Publisher(top.scan, LaserScan, queue_size=2) if top.scan else None
        self.pub_truth = (
            rospy.Publisher(top.ground_truth, Odometry, queue_size=5) if top.ground_truth else None
        )
        self.pub_events = (
            rospy.Publisher(top.events, String, queue_size=10, latch=True) if top.events else None
        )
        self.pub_map = None
        if setup.map is not None and top.map:
            from gerona.ros.convert import grid_to_msg

            self.pub_map = rospy.Publisher(top.map, GridMsg, queue_size=1, latch=True)
            self.pub_map.publish(grid_to_msg(setup.map, self._stamp(), frame=cfg.frames.map))
        self.pub_tf = self.pub_tf_static = None
        if cfg.publish_tf:
            from tf2_msgs.msg import TFMessage

            self.pub_tf = rospy.Publisher("/tf", TFMessage, queue_size=10)
            self.pub_tf_static = rospy.Publisher("/tf_static", TFMessage, queue_size=1, latch=True)

    def _subscribe(self) -> None:
        """The command topics (cmd_vel, ackermann_cmd for an Ackermann robot) and initialpose."""
        from geometry_msgs.msg import PoseWithCovarianceStamped, Twist

        rospy, top = self.rospy, self.cfg.topics
        self._subs = (
            [rospy.Subscriber(top.cmd_vel, Twist, self._on_twist, queue_size=1)] if top.cmd_vel else []
        )
        if top.ackermann_cmd and self.robot.kinematics is Kinematics.ACKERMANN:
            from gerona.ros.convert import project_messages

            self._subs.append(
                rospy.Subscriber(
                    top.ackermann_cmd,
                    project_messages().AckermannDriveStamped,
                    self._on_ackermann,
                    queue_size=1,
                )
            )
        if top.initialpose:
            self._subs.append(
                rospy.Subscriber(top.initialpose, PoseWithCovarianceStamped, self._on_initialpose)
            )

    # -- callbacks ---------------------------------------------------------------------------------
    def _on_twist(self, msg: Any) -> None:
        from gerona.ros.convert import twist_to_command

        cmd = twist_to_command(msg.linear.x, msg.linear.y, msg.angular.z, self.robot)
        if cmd.is_finite():
            with self._lock:
                self._cmd = (self._now(), cmd)

    def _on_ackermann(self, msg: Any) -> None:
        from gerona.ros.convert import ackermann_to_command

        cmd = ackermann_to_command(msg)
        if cmd.is_finite():
            with self._lock:
                self._cmd = (self._now(), cmd)

    def _on_initialpose(self, msg: Any) -> None:
        from gerona.ros.convert import pose_from_msg

        try:
            pose = pose_from_msg(msg.pose.pose, self.cfg.frames.map)
        except ConfigError:
            return
        with self._lock:
            self._reset_to = pose

    # -- the clock ---------------------------------------------------------------------------------
    def _now(self) -> float:
        """ROS time (s): the simulator's clock with /use_sim_time, else the wall clock."""
        return self._clock_s if self.sim_time else self.rospy.get_time()

    def _stamp(self) -> Any:
        return self.rospy.Time.from_sec(self._clock_s) if self.sim_time else self.rospy.Time.now()

    def _tick(self, steps: int) -> None:
        """``steps`` simulator steps were taken: advance the clock and publish it."""
        self._steps += steps
        self._clock_s = self._clock0 + self._steps * self.sim.control_dt
        if self.pub_clock is not None:
            self.pub_clock.publish(self._Clock(clock=self.rospy.Time.from_sec(self._clock_s)))

    # -- the loop ----------------------------------------------------------------------------------
    def spin(self) -> None:
        """Step the simulator at the control rate × ``real_time_factor`` of the wall clock until ROS shuts
        down (a loaded machine that falls behind by more than ``max_catch_up_steps`` drops the time)."""
        rospy = self.rospy
        sim = self.sim
        obs = sim.reset(pose=self.setup.start, seed=self.setup.seed)
        self._tick(0)
        self._publish_static_tf()
        dt = sim.control_dt
        step_wall = dt / self.cfg.real_time_factor  # wall seconds per step
        wall0 = time.monotonic()
        done = 0  # steps taken since wall0
        self._publish(obs)
        while not rospy.is_shutdown():
            with self._lock:
                cmd_entry = self._cmd
                reset_to, self._reset_to = self._reset_to, None
            if reset_to is not None:
                obs = sim.reset(pose=reset_to, seed=self.setup.seed)
                self._collided = False
                self._publish(obs)
            cmd = self._stop
            if cmd_entry is not None and self._now() - cmd_entry[0] <= self.cfg.command_timeout_s:
                cmd = cmd_entry[1]
            due = int((time.monotonic() - wall0) / step_wall) - done
            if due > self.cfg.max_catch_up_steps:  # too far behind (a loaded machine): drop the time
                wall0 += (due - self.cfg.max_catch_up_steps) * step_wall
                due = self.cfg.max_catch_up_steps
            for _ in range(max(0, due)):
                obs = sim.step(cmd)
                done += 1
            if due > 0:
                self._tick(due)
                self._publish(obs)
            time.sleep(max(0.0, wall0 + (done + 1) * step_wall - time.monotonic()))

    def _publish(self, obs: Any) -> None:
        from gerona.ros.convert import make_laser_scan, make_odometry, xy_to_pointcloud2

        rospy, f = self.rospy, self.cfg.frames
        stamp = self._stamp()
        pose = Pose2D(obs.pose.x, obs.pose.y, obs.pose.yaw, f.odom)
        self.pub_odom.publish(make_odometry(pose, obs.twist, stamp, child_frame=f.base))
        if self.pub_truth is not None:
            tp = self.sim.true_pose
            truth = Pose2D(tp.x, tp.y, tp.yaw, f.map)
            self.pub_truth.publish(make_odometry(truth, self.sim.true_twist, stamp, child_frame=f.base))
        if self.pub_tf is not None:
            self._publish_tf(pose, stamp)
        if obs.obstacles is not self._last_cloud:  # a new scan
            self._last_cloud = obs.obstacles
            if self.pub_cloud is not None:
                self.pub_cloud.publish(xy_to_pointcloud2(obs.obstacles, f.base, stamp))
            lidar = self.sim.lidar
            if self.pub_scan is not None and lidar is not None and lidar.last_scan is not None:
                scan = make_laser_scan(lidar.angles, lidar.last_scan, lidar.config, f.laser, stamp)
                self.pub_scan.publish(scan)
        if self.sim.collided and not self._collided:
            self._collided = True
            tp = self.sim.true_pose
            rospy.logwarn("gerona ros-sim: collision at (%.2f, %.2f), t = %.2f s", tp.x, tp.y, self.sim.t)
            if self.pub_events is not None:
                ev = {"kind": "collision", "t": self.sim.t, "x": tp.x, "y": tp.y}
                self.pub_events.publish(self._String(data=json.dumps(ev)))

    def _transform(self, parent: str, child: str, pose: Pose2D, stamp: Any) -> Any:
        from geometry_msgs.msg import TransformStamped

        from gerona.ros.convert import quaternion_from_yaw

        t = TransformStamped()
        t.header.stamp = stamp
        t.header.frame_id = parent
        t.child_frame_id = child
        t.transform.translation.x, t.transform.translation.y = pose.x, pose.y
        q = t.transform.rotation
        q.x, q.y, q.z, q.w = quaternion_from_yaw(pose.yaw)
        return t

    def _publish_tf(self, pose: Pose2D, stamp: Any) -> None:
        from tf2_msgs.msg import TFMessage

        assert self.pub_tf is not None
        self.pub_tf.publish(
            TFMessage([self._transform(self.cfg.frames.odom, self.cfg.frames.base, pose, stamp)])
        )

    def _publish_static_tf(self) -> None:
        """map → odom (identity, unless they are one frame) and base_link → laser (the lidar's mount)."""
        from tf2_msgs.msg import TFMessage

        if self.pub_tf_static is None:
            return
        f = self.cfg.frames
        stamp = self._stamp()
        static = []
        if f.map != f.odom:
            static.append(self._transform(f.map, f.odom, Pose2D(0.0, 0.0, 0.0, f.map), stamp))
        lidar = self.sim.lidar
        if lidar is not None:
            mount = Pose2D(lidar.config.mount_x_m, lidar.config.mount_y_m, 0.0, f.base)
            static.append(self._transform(f.base, f.laser, mount, stamp))
        if static:
            self.pub_tf_static.publish(TFMessage(static))


def run_sim(
    setup_loader: Any,
    *,
    node_name: str = "gerona_sim",
    argv: list[str] | None = None,
) -> None:
    """Start rospy, read the private parameters, build the simulator and spin until shutdown.

    ``setup_loader(ros_params) -> (SimSetup, SimNodeConfig)``.
    """
    import rospy

    rospy.init_node(node_name, argv=argv, anonymous=False)
    params = rospy.get_param("~", {})
    try:
        setup, cfg = setup_loader(params if isinstance(params, dict) else {})
        node = RosSimNode(setup, cfg)
    except ConfigError as exc:
        rospy.logfatal("gerona ros-sim: %s", exc)
        raise
    node.spin()
