"""``gerona ros-node``: the Navigator as a ROS 1 node, in place of ``move_base`` (and the original's
path_control + path_follower).

Inputs: the robot pose from tf2 (``map → odom → base_link``, :class:`~gerona.ros.config.FramesSpec`; or
the odometry alone with ``pose_source: odom``), ``odom`` (nav_msgs/Odometry: the body twist, and the pose
without tf), ``scan`` (sensor_msgs/LaserScan) and ``obstacle_cloud`` (sensor_msgs/PointCloud2) — the
newest is the obstacle cloud, moved into base_link through tf —, ``map`` (nav_msgs/OccupancyGrid,
optional; or ``map_file``), goals: the ``move_base`` action (move_base_msgs/MoveBaseAction, with its
``move_base/cancel``), ``move_base_simple/goal`` (RViz's "2D Nav Goal": it becomes a move_base action goal,
as in move_base), ``goal`` (geometry_msgs/PoseStamped), ``path`` (nav_msgs/Path: follow it; split at cusps
by the poses' orientations; an empty path stops), ``~cancel`` (std_msgs/Empty), the actions
``navigate_to_goal`` / ``follow_path`` (path_msgs, installed by ``scripts/install-ros.sh``), and
``speed_limit`` (std_msgs/Float64, m/s; 0 or inf lifts it).

Outputs: ``cmd_vel`` (geometry_msgs/Twist, the body velocity), for an Ackermann robot also
``ackermann_cmd`` (ackermann_msgs/AckermannDriveStamped: speed and steering angle), both through the
velocity smoother (:mod:`gerona.ros.output`); ``plan`` and ``move_base/NavfnROS/plan`` (nav_msgs/Path, the
global plan, latched), ``local_plan``, ``move_base/current_goal`` (PoseStamped) and ``gerona/events``
(std_msgs/String, latched): one JSON object per event (``{"kind": "feedback", "type": "path_ready", ...}``,
``"tf_stale"``, ``"odometry_stale"``, ``"aligning"``) and per final result (``{"kind": "result", "status":
"success", "reason": ..., "pose": [x, y, yaw], "attempts": [...]}``). The names are the project's table
(:mod:`gerona.io.topics`) and move_base's, relative to the node's namespace. With ``record`` (``--record
LOG.mcap`` or ``LOG.bag``) the node also writes a log of all of it under the same names
(:mod:`gerona.ros.recording`).

Each control cycle (``control_rate_hz``, default 50, on the ROS clock: ``/use_sim_time`` is honoured) the
latest pose, odometry and cloud form one `Observation` and ``Navigator.step`` runs; callbacks only store
their message, the control loop does the rest (one thread touches the Navigator and the log). SIGINT /
SIGTERM end the loop between two cycles: the robot is sent a stop and the log is closed.

The parts: :mod:`gerona.ros.config` (`NodeConfig`, `load_node_config`), :mod:`gerona.ros.bridge` (the
ROS-free `Bridge`: navigation stack, planning, frames, watchdogs), :mod:`gerona.ros.actions` (the action
servers and their states), :mod:`gerona.ros.recording` (the log); their public names are importable
from here too.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Any

from gerona.core import Feedback, NavStatus
from gerona.errors import ConfigError, GeronaError
from gerona.navigation import NavResult
from gerona.robots import AckermannCommand, Command, Kinematics
from gerona.ros.actions import (
    ACTION_KEYS,
    EndedBy,
    action_task,
    follower_options_from_msg,
    move_base_goal,
    planner_options_from_msg,
    reject,
    send_feedback,
    send_periodic_feedback,
    send_result,
    sequence_from_msg,
    start_servers,
)
from gerona.ros.bridge import (
    MAX_PLANNING_CELLS,
    PLAN_MARGIN_M,
    Bridge,
    NavigationStack,
    StatusKind,
    StepResult,
    Task,
    TaskSource,
    build_stack,
    default_planner,
    planning_grid,
    relabel,
    relabel_grid,
    relabel_path,
    status_json,
)
from gerona.ros.config import (
    ControllerSpec,
    FramesSpec,
    NavigationSpec,
    NodeConfig,
    PlannerSpec,
    RecordSpec,
    TopicsSpec,
    deep_merge,
    format_validation,
    load_node_config,
    read_yaml_mapping,
)

#: Inbox kinds that start a task (they wait until the robot pose is known).
TASK_INPUTS = frozenset({"goal", "path", *ACTION_KEYS})
#: How long a task waits for the map of a map publisher that the master knows (s).
MAP_WAIT_S = 10.0


class RosNavigationNode:
    """The ROS wiring of a `Bridge` (see the module docstring). Call :meth:`spin`; ``node_name`` goes
    into the log's metadata."""

    def __init__(self, cfg: NodeConfig, *, map_file: str | None = None, node_name: str = "gerona") -> None:
        import rospy

        self.rospy = rospy
        self.cfg = cfg
        self.bridge = Bridge(cfg, self._tf_frames() if cfg.pose_source == "tf" else None)
        self.robot = self.bridge.robot
        self._lock = threading.Lock()
        self._inbox: list[tuple[str, Any]] = []
        self._latest: dict[str, Any] = {}
        self._odom_rx: list[tuple[float, Any]] = []  # every odometry message and its arrival (for the log)
        self.recorder: Any = None  # opened last: a node that fails to start leaves no open log
        self._feedback_t = -1e18
        self._goal_seq = 0
        self._map_check = (-1e18, False)  # (wall time, a map publisher exists) of the last master query
        self._map_wait_until: float | None = None
        self._advertise()
        map_file = map_file or cfg.map_file
        if map_file is not None:
            from gerona.planning import load_map

            self.bridge.set_map(load_map(map_file))
        self._subscribe(with_map=map_file is None)
        if cfg.record is not None:
            from gerona.ros.recording import NodeRecorder

            self.recorder = NodeRecorder(
                cfg, self.bridge, rospy.get_time(), node_name=node_name, live_topics=self.live_topics()
            )
            if map_file is not None:
                self._record("map", rospy.get_time(), self.bridge.map)
        rospy.loginfo(
            "gerona ros-node: %s robot, controller %s, planner %s, %g Hz, pose from %s; actions %s%s",
            self.robot.name,
            self.bridge.stack.follower.controller.name,
            self.bridge.stack.planner_name,
            cfg.control_rate_hz,
            "tf" if self.bridge.tf_mode else "odometry",
            ", ".join(rospy.resolve_name(s.ns) for s in self._servers.values()) or "-",
            f"; recording {self.recorder.path}" if self.recorder is not None else "",
        )

    def _tf_frames(self) -> Any:
        """The tf2 listener the bridge looks its frames up with (``pose_source: tf``)."""
        import tf2_ros

        from gerona.ros.frames import Tf2Frames

        self._tf_buffer = tf2_ros.Buffer(cache_time=self.rospy.Duration(10.0))
        self._tf_listener = tf2_ros.TransformListener(self._tf_buffer)
        return Tf2Frames(self._tf_buffer)

    def _advertise(self) -> None:
        """The node's publishers (a topic named empty is not published)."""
        from geometry_msgs.msg import PoseStamped, Twist
        from nav_msgs.msg import Path as PathMsg
        from std_msgs.msg import String

        top = self.cfg.topics

        def pub(name: str, typ: Any, **kw: Any) -> Any:
            return self.rospy.Publisher(name, typ, **kw) if name else None

        self.pub_cmd = pub(top.cmd_vel, Twist, queue_size=1)
        self.pub_ack = None
        if top.ackermann_cmd and self.robot.kinematics is Kinematics.ACKERMANN:
            from gerona.ros.convert import project_messages

            self.pub_ack = pub(top.ackermann_cmd, project_messages().AckermannDriveStamped, queue_size=1)
        self.pub_global = pub(top.plan, PathMsg, queue_size=1, latch=True)
        self.pub_navfn = pub(top.navfn_plan, PathMsg, queue_size=1, latch=True)
        self.pub_local = pub(top.local_plan, PathMsg, queue_size=1, latch=True)
        self.pub_goal = pub(top.current_goal, PoseStamped, queue_size=1, latch=True)
        self.pub_status = pub(top.events, String, queue_size=20, latch=True)
        self._String = String

    def _subscribe(self, *, with_map: bool) -> None:
        """The node's subscriptions (the map's unless a map file was given) and its action servers."""
        from geometry_msgs.msg import PoseStamped
        from nav_msgs.msg import OccupancyGrid as GridMsg
        from nav_msgs.msg import Odometry
        from nav_msgs.msg import Path as PathMsg
        from sensor_msgs.msg import LaserScan, PointCloud2
        from std_msgs.msg import Empty, Float64

        cfg, top, rospy = self.cfg, self.cfg.topics, self.rospy
        subs = [
            (top.odom, Odometry, "odom"),
            (top.obstacle_cloud, PointCloud2, "cloud"),
            (top.scan, LaserScan, "scan"),
            (top.goal, PoseStamped, "goal"),
            (top.path, PathMsg, "path"),
            (top.cancel, Empty, "cancel"),
            (top.speed_limit, Float64, "speed_limit"),
        ]
        if with_map:
            subs.append((top.map, GridMsg, "map"))
        self._servers: dict[str, Any] = {}
        self._relay = None
        if cfg.actions:
            names = {
                TaskSource.NAVIGATE_TO_GOAL: top.navigate_to_goal,
                TaskSource.FOLLOW_PATH: top.follow_path,
            }
            if cfg.move_base.enabled:
                names[TaskSource.MOVE_BASE] = top.move_base
            self._servers = start_servers(names, self._enqueue)
            if cfg.move_base.enabled and top.move_base and top.move_base_simple:
                from move_base_msgs.msg import MoveBaseActionGoal

                self._relay = rospy.Publisher(top.move_base + "/goal", MoveBaseActionGoal, queue_size=5)
                subs.append((top.move_base_simple, PoseStamped, "simple_goal"))
        self._subs = {
            key: rospy.Subscriber(name, typ, self._store, callback_args=key, queue_size=5)
            for name, typ, key in subs
            if name
        }

    def live_topics(self) -> dict[str, str]:
        """The log's topic → the resolved live name it is recorded from (remappings and namespace
        applied), for the node's own traffic."""
        from gerona.io import topics as T

        subs, pubs = self._subs, {
            T.CMD_VEL: self.pub_cmd,
            T.ACKERMANN_CMD: self.pub_ack,
            T.PLAN: self.pub_global,
            T.LOCAL_PLAN: self.pub_local,
            T.EVENTS: self.pub_status,
        }
        ends = {T.ODOM: subs.get("odom"), T.OBSTACLE_CLOUD: subs.get("cloud"), T.MAP: subs.get("map"), **pubs}
        return {topic: end.resolved_name for topic, end in ends.items() if end is not None}

    # -- callbacks: store only ---------------------------------------------------------------------
    def _store(self, msg: Any, key: str) -> None:
        with self._lock:
            if key in ("odom", "cloud", "scan", "map", "speed_limit"):
                self._latest[key] = msg
                if key == "odom" and self.recorder is not None:
                    self._odom_rx.append((self.rospy.get_time(), msg))
            elif key == "simple_goal":  # as move_base: the goal becomes a goal of the move_base action
                self._goal_seq += 1
                now = self.rospy.Time.now()
                goal_id = f"{self.rospy.get_name()}-simple-{self._goal_seq}-{now.to_sec():.6f}"
                assert self._relay is not None
                self._relay.publish(move_base_goal(msg, goal_id, now))
            else:
                self._inbox.append((key, msg))

    def _enqueue(self, key: str, handle: Any) -> None:
        with self._lock:
            self._inbox.append((key, handle))

    # -- the log -----------------------------------------------------------------------------------
    def _record(self, what: str, *args: Any, **kwargs: Any) -> None:
        """``recorder.<what>(...)``; a failing log (disk full, …) is closed and the node drives on."""
        rec = self.recorder
        if rec is None:
            return
        try:
            getattr(rec, what)(*args, **kwargs)
        except (OSError, GeronaError) as exc:
            self.recorder = None
            self.rospy.logerr("gerona ros-node: recording to %s stopped: %s", rec.path, exc)
            with contextlib.suppress(OSError, GeronaError):
                rec.close()

    def close_log(self) -> None:
        """Close the log (metrics, summary, footer / index); idempotent."""
        rec, self.recorder = self.recorder, None
        if rec is not None:
            rec.close()
            self.rospy.loginfo("gerona ros-node: wrote %s", rec.path)

    # -- the control loop --------------------------------------------------------------------------
    def spin(self) -> None:
        """Run the control loop until ROS shuts down; then stop the robot and close the log."""
        rospy = self.rospy
        rate = rospy.Rate(self.cfg.control_rate_hz)
        try:
            while not rospy.is_shutdown():
                self.cycle(rospy.get_time())
                with contextlib.suppress(rospy.ROSTimeMovedBackwardsException):
                    rate.sleep()
        except rospy.ROSInterruptException:
            pass
        finally:
            try:
                self._send(self.bridge.stop)
            finally:
                self.close_log()

    def cycle(self, t: float) -> None:
        """One control cycle: take the stored messages, handle tasks, step, publish."""
        with self._lock:
            latest, self._latest = self._latest, {}
            inbox, self._inbox = self._inbox, []
            odom_rx, self._odom_rx = self._odom_rx, []
        for t_rx, msg in odom_rx:
            self._record("odometry", t_rx, msg)
        self._take_inputs(latest, t)
        waiting_for = self._waiting_for() if any(k in TASK_INPUTS for k, _ in inbox) else None
        if waiting_for is not None:
            # a task waits for the robot pose (it would start without one and trip the watchdog) and for
            # a map that is on its way (planning without it would drive through walls)
            waiting = [(k, i) for k, i in inbox if k in TASK_INPUTS]
            inbox = [(k, i) for k, i in inbox if k not in TASK_INPUTS]
            with self._lock:
                self._inbox[:0] = waiting
            self.rospy.logwarn_throttle(5.0, f"gerona ros-node: a task waits for {waiting_for}")
        for key, item in inbox:
            try:
                self._handle(key, item, t)
            except GeronaError as exc:
                self.rospy.logwarn("gerona ros-node: %s refused: %s", key, exc)
                self._status(StatusKind.REJECTED, {"input": key, "reason": str(exc)})
                if key in self._servers:
                    reject(item, str(exc), self.rospy.logdebug)
        res = self.bridge.step(t)
        self._publish_outputs(res, t)
        self._record("cycle", t)

    def _waiting_for(self) -> str | None:
        """What a new task must wait for: the robot pose, or the map of a publisher the master knows
        (at most `MAP_WAIT_S`); None when it can start."""
        import time

        b = self.bridge
        if not b.ready:
            return "the robot pose (tf " + self.cfg.frames.global_frame + ")" if b.tf_mode else "odometry"
        sub = self._subs.get("map")
        if sub is None or b.map is not None:
            return None
        now = time.monotonic()
        if self._map_wait_until is None:
            self._map_wait_until = now + MAP_WAIT_S
        if now > self._map_wait_until:
            return None
        checked, published = self._map_check
        if now - checked > 1.0:
            try:
                published = any(name == sub.resolved_name for name, _ in self.rospy.get_published_topics())
            except Exception:
                published = False
            self._map_check = (now, published)
        return f"the map on {sub.resolved_name}" if published else None

    def _take_inputs(self, latest: dict[str, Any], t: float) -> None:
        """The cycle's newest messages into the bridge; a bad one is skipped with a warning (each on its
        own: a cloud without a transform does not lose the map that came with it)."""
        for key in ("odom", "scan", "cloud", "map", "speed_limit"):
            if key not in latest:
                continue
            try:
                self._take(key, latest[key], t)
            except GeronaError as exc:
                self.rospy.logwarn_throttle(5.0, f"gerona ros-node: {key} ignored: {exc}")

    def _take(self, key: str, msg: Any, t: float) -> None:
        from gerona.ros.convert import (
            grid_from_msg,
            laser_scan_to_xy,
            odometry_to_state,
            pointcloud2_to_xy,
        )

        b = self.bridge
        if key == "odom":
            t_odom, pose, twist = odometry_to_state(msg)
            if t_odom <= 0.0:  # a driver that leaves the stamp empty: the time of arrival
                t_odom = self.rospy.get_time()
            b.set_odometry(t_odom, pose, twist)
        elif key in ("scan", "cloud"):
            xy = laser_scan_to_xy(msg) if key == "scan" else pointcloud2_to_xy(msg)
            b.set_cloud(xy, msg.header.frame_id, msg.header.stamp.to_sec() or None)
            self._record("cloud", t)
        elif key == "map":
            b.set_map(grid_from_msg(msg))
            self._record("map", t, b.map)
        elif key == "speed_limit":
            v = float(msg.data)
            try:
                b.set_speed_limit(v)
            except ValueError as exc:
                raise ConfigError(str(exc)) from None
            self._status(StatusKind.FEEDBACK, {"t": t, "type": "speed_limit", "speed_limit_mps": v})

    def _handle(self, key: str, item: Any, t: float) -> None:
        from gerona.ros.convert import path_msg_to_sequence, pose_stamped_to_pose

        b = self.bridge
        if key == "goal":
            goal = pose_stamped_to_pose(item, default_frame=b.working_frame())
            task = Task(TaskSource.TOPIC)
            self._preempted(b.navigate_to(goal, task), t)
            goal_xy = list(task.goal.as_tuple()) if task.goal else None
            self._accepted({"source": TaskSource.TOPIC, "goal": goal_xy})
        elif key == "path":
            if not item.poses:
                self._end(*b.cancel(t), ended_by=EndedBy.CANCEL)
                return
            seq = path_msg_to_sequence(item, default_frame=b.working_frame())
            self._preempted(b.follow_path(seq, Task(TaskSource.TOPIC)), t)
            self._accepted({"source": TaskSource.TOPIC, "path_length_m": seq.total_length})
        elif key == "cancel":
            self._end(*b.cancel(t), ended_by=EndedBy.CANCEL)
        elif key in ACTION_KEYS:
            old, info = action_task(TaskSource(key), item, b, self.cfg.init_mode)
            self._preempted(old, t)
            self._accepted(info)
        elif key.endswith("/cancel"):
            active = b.task
            if active is not None and active.handle is not None and active.handle == item:
                self._end(*b.cancel(t), ended_by=EndedBy.CANCEL)

    def _accepted(self, info: dict[str, Any]) -> None:
        self._status(StatusKind.ACCEPTED, info)
        task = self.bridge.task
        if self.pub_goal is not None and task is not None and task.goal is not None:
            from gerona.ros.convert import make_pose_stamped

            self.pub_goal.publish(make_pose_stamped(task.goal, self.rospy.Time.now()))

    def _preempted(self, old: Task | None, t: float) -> None:
        if old is None:
            return
        self._end(old, NavResult(NavStatus.ABORTED, "preempted by a new task", t), ended_by=EndedBy.PREEMPT)

    def _end(
        self, task: Task | None, result: NavResult | None, *, ended_by: EndedBy = EndedBy.RESULT
    ) -> None:
        """A task ended (its result, a cancel or a preemption): tell its action client and the status
        topic. The robot is stopped by the next cycles (through the velocity smoother)."""
        if task is None or result is None:
            return
        pose = self.bridge.pose.pose.as_tuple() if self.bridge.pose is not None else None
        payload = {"source": task.source, "pose": list(pose) if pose else None, **result.to_dict()}
        if task.goal is not None:
            payload["goal"] = list(task.goal.as_tuple())
        if ended_by is not EndedBy.RESULT:
            payload["ended_by"] = ended_by
        self._status(StatusKind.RESULT, payload)
        send_result(task, result, self.rospy.logwarn, ended_by)

    # -- outputs -----------------------------------------------------------------------------------
    def _status(self, kind: StatusKind, payload: dict[str, Any]) -> None:
        if self.pub_status is not None:
            self.pub_status.publish(self._String(data=status_json(kind, payload)))
        self._record("event", self.rospy.get_time(), kind, payload)

    def _send(self, cmd: Command) -> None:
        """Publish a command (cmd_vel, and ackermann_cmd for an Ackermann robot) and log it."""
        from gerona.ros.convert import command_to_ackermann, command_to_twist

        sent = ack = False
        if self.pub_cmd is not None:
            self.pub_cmd.publish(command_to_twist(cmd, self.robot))
            sent = True
        if self.pub_ack is not None and isinstance(cmd, AckermannCommand):
            self.pub_ack.publish(command_to_ackermann(cmd, self.rospy.Time.now(), self.cfg.frames.base))
            sent = ack = True
        if sent:
            self._record("command", self.rospy.get_time(), cmd, ackermann_sent=ack)

    def _publish_outputs(self, res: StepResult, t: float) -> None:
        from gerona.ros.convert import make_pose_stamped, sequence_to_path_msg

        out = res.output
        stamp = self.rospy.Time.now()
        cmd = res.command
        if cmd is None and self.cfg.publish_idle_commands:
            cmd = self.bridge.stop
        if cmd is not None:
            self._send(cmd)
        source = res.task.source if res.task else None
        for ev in out.events:
            if ev.kind is Feedback.PREEMPTED:
                continue  # reported as the preempted task's result
            self._status(StatusKind.FEEDBACK, {"source": source, **ev.to_dict()})
            send_feedback(res.task, ev, self.rospy.logdebug)
        for note in res.events:
            if note["type"].endswith("stale"):
                self.rospy.logwarn("gerona ros-node: %s: %s", note["type"], note["reason"])
            self._status(StatusKind.FEEDBACK, {"source": source, **note})
        if res.new_global_path is not None:
            msg = sequence_to_path_msg(res.new_global_path, stamp)
            for p in (self.pub_global, self.pub_navfn):
                if p is not None:
                    p.publish(msg)
            self._record("global_path", t, res.new_global_path)
        if res.local_changed:
            if self.pub_local is not None:
                self.pub_local.publish(sequence_to_path_msg(res.local_path, stamp, self.bridge.frame))
            if res.local_path is not None:
                self._record("local_path", t, res.local_path)
        task, pose = self.bridge.task, self.bridge.pose
        due = t - self._feedback_t >= 1.0 / self.cfg.move_base.feedback_rate_hz
        if task is not None and task.handle is not None and pose is not None and due:
            self._feedback_t = t
            send_periodic_feedback(task, make_pose_stamped(pose.pose, stamp), self.rospy.logdebug)
        if res.result is not None:
            self._end(res.task, res.result)


def _shutdown_on_signals(rospy: Any) -> None:
    """SIGINT / SIGTERM ask rospy to shut down (the control loop then stops the robot and closes the
    log between two cycles, never in the middle of a write); a second signal interrupts at once."""

    def handler(sig: int, _frame: Any) -> None:
        if rospy.is_shutdown():
            raise KeyboardInterrupt
        rospy.signal_shutdown(f"signal {signal.Signals(sig).name}")

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, handler)


def run_node(
    cfg_loader: Any,
    *,
    node_name: str = "gerona",
    argv: list[str] | None = None,
    map_file: str | None = None,
) -> None:
    """Start rospy, read the private parameters, build the node and spin until shutdown.

    ``cfg_loader(ros_params) -> NodeConfig`` builds the configuration once the parameters are known.

    Raises:
        ConfigError: a bad parameter (named; also logged as a fatal error on /rosout).
    """
    import rospy

    main = threading.current_thread() is threading.main_thread()
    if main:
        _shutdown_on_signals(rospy)
    rospy.init_node(node_name, argv=argv, anonymous=False, disable_signals=main)
    params = rospy.get_param("~", {})
    try:
        cfg = cfg_loader(params if isinstance(params, dict) else {})
        node = RosNavigationNode(cfg, map_file=map_file, node_name=rospy.get_name())
    except GeronaError as exc:
        rospy.logfatal("gerona ros-node: %s", exc)
        raise
    node.spin()


__all__ = [
    "MAX_PLANNING_CELLS",
    "PLAN_MARGIN_M",
    "TASK_INPUTS",
    "Bridge",
    "ControllerSpec",
    "FramesSpec",
    "NavigationSpec",
    "NavigationStack",
    "NodeConfig",
    "PlannerSpec",
    "RecordSpec",
    "RosNavigationNode",
    "StepResult",
    "Task",
    "TopicsSpec",
    "build_stack",
    "deep_merge",
    "default_planner",
    "follower_options_from_msg",
    "format_validation",
    "load_node_config",
    "planner_options_from_msg",
    "planning_grid",
    "read_yaml_mapping",
    "relabel",
    "relabel_grid",
    "relabel_path",
    "run_node",
    "sequence_from_msg",
    "status_json",
]
