"""The ROS 1 bridge end to end: rosmaster, `gerona ros-sim` and `gerona ros-node` as processes.

The integration tests use the session's ``rosmaster`` (``graph``, `ros_graph`), start ``gerona ros-sim``
and ``gerona ros-node`` as processes (each test in its own ROS namespace), send a goal and read
``gerona/events`` and ``odom`` from this process. Every process started here is stopped (its whole process
group) in a ``finally``. Skipped when rospy cannot be imported, unless ``GERONA_REQUIRE_ROS`` is set (CI
installs ROS with ``scripts/install-ros.sh`` and sets it): then a missing ROS fails the tests.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from gerona.core import NavStatus
from gerona.geometry import Pose2D
from gerona.io import topics as T
from gerona.planning import OccupancyGrid
from gerona.robots import AckermannCommand
from gerona.ros import convert as cv
from gerona.ros.bridge import TaskSource
from ros_graph import (
    PEN,
    Graph,
    Listener,
    live_topics,
    odom_xy,
    ros1_type,
    rospy_duration,
    send_goal,
    start_stack,
    wait_for,
)

# Debian's rospy / actionlib (Python 3.11) still call the deprecated threading and logging aliases
pytestmark = [
    pytest.mark.filterwarnings("ignore:notifyAll\\(\\) is deprecated:DeprecationWarning"),
    pytest.mark.filterwarnings("ignore:The 'warn' method is deprecated:DeprecationWarning"),
    # genpy compiles the runtime action messages from ROS message texts whose comments hold a backslash
    pytest.mark.filterwarnings("ignore:invalid escape sequence:DeprecationWarning"),
]


def test_the_robot_drives_to_a_goal_and_the_status_says_success(graph: Graph, tmp_path: Path) -> None:
    from nav_msgs.msg import Path as PathMsg
    from sensor_msgs.msg import LaserScan
    from tf2_msgs.msg import TFMessage

    ns = "/reach"
    log = tmp_path / "reach.mcap"
    t0 = time.monotonic()
    try:
        lis = start_stack(graph, ns, [], ["--record", str(log)])
        lis.keep(f"{ns}/plan", PathMsg, "global_path")
        lis.keep(f"{ns}/scan", LaserScan, "scan")
        lis.keep(T.TF_STATIC, TFMessage, "tf_static")
        goal = (4.0, 1.5)
        send_goal(graph, ns, *goal)
        result = wait_for(lis.result, 90, "the navigation result on ~status", graph)
        assert result["status"] == "success", result
        assert result["reached_goal"] is True
        time.sleep(0.5)  # a few more odometry messages: the robot has stopped there
        x, y = odom_xy(lis)
        assert math.hypot(x - goal[0], y - goal[1]) < 0.3, (x, y)
        with lis.lock:
            kinds = [m.get("type") for m in lis.status if m["kind"] == "feedback"]
            path = lis.latest.get("global_path")
        assert "path_ready" in kinds
        assert path is not None and len(path.poses) > 10  # the plan, for RViz
        live = live_topics(graph, ns)
        check_sim_topics(lis, live)
        lis.close()
        node = graph.procs[-1][1]
        graph.stop_all(keep=1)  # SIGINT: the node stops the robot and closes its log
        assert node.returncode == 0, graph.log("ros-node_reach")
    finally:
        graph.stop_all(keep=1)
    check_bridge_log(log, tmp_path, goal, (x, y))
    check_live_names_equal_the_log(log, live, ns)
    print(f"reach test: {time.monotonic() - t0:.1f} s")


def check_sim_topics(lis: Listener, live: dict[str, str]) -> None:
    """ros-sim and ros-node publish the table's names (a simulator log's) with its types; the scan is a
    LaserScan of the default lidar (360 beams of 1°, an empty world: REP-117 +inf everywhere), and
    /tf_static holds map → odom and base_link → laser."""
    expected = {T.ODOM, T.SCAN, T.OBSTACLE_CLOUD, T.GROUND_TRUTH, T.TF, T.TF_STATIC}  # ros-sim
    expected |= {T.CMD_VEL, T.PLAN, T.LOCAL_PLAN, T.EVENTS}  # ros-node
    assert expected <= set(live), live
    in_table = [t for t in live if t in T.TYPES]
    assert {t: live[t] for t in in_table} == {t: ros1_type(T.TYPES[t]) for t in in_table}
    assert not {"/path", "/cmd_ackermann", "/gerona/status", "/gerona/global_path"} & set(live)
    with lis.lock:
        scan, static = lis.latest["scan"], lis.latest["tf_static"]
    assert scan.header.frame_id == "laser" and len(scan.ranges) == 360
    assert all(math.isinf(r) and r > 0 for r in scan.ranges)
    assert scan.angle_increment == pytest.approx(math.radians(1.0)) and scan.range_max == pytest.approx(10.0)
    frames = [(t.header.frame_id, t.child_frame_id) for t in static.transforms]
    assert frames == [("map", "odom"), ("base_link", "laser")]


def check_live_names_equal_the_log(log: Path, live: dict[str, str], ns: str) -> None:
    """Every topic of the node's bridge log that is live traffic has the same name live (relative to the
    node's namespace) and the same type; the log's metadata names where each one was recorded from."""
    from rosbags.highlevel import AnyReader

    from gerona.io.mcap_read import read_run

    with AnyReader([log]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
    traffic = {t: typ for t, typ in types.items() if t not in T.BRIDGE_LOG_ONLY}
    assert {T.ODOM, T.OBSTACLE_CLOUD, T.CMD_VEL, T.PLAN, T.LOCAL_PLAN, T.EVENTS} <= set(traffic), types
    assert {t: live.get(t) for t in traffic} == {t: ros1_type(typ) for t, typ in traffic.items()}
    for t in (T.TF, T.TF_STATIC):  # made by the recorder; ros-sim publishes them live under these names
        assert live[t] == ros1_type(types[t])
    recorded_from = read_run(log)["info"]["topics"]
    assert {t: recorded_from[t] for t in traffic} == {t: ns + t for t in traffic}
    assert all(name == ns + t for t, name in recorded_from.items())


#: What a bridge log must hold, and the types (those of the simulator's run logs, tests/io).
BRIDGE_LOG_TYPES = {
    "/odom": "nav_msgs/msg/Odometry",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/cmd_vel": "geometry_msgs/msg/Twist",
    "/gerona/trajectory": "std_msgs/msg/Float64MultiArray",
    "/plan": "nav_msgs/msg/Path",
    "/local_plan": "nav_msgs/msg/Path",
    "/obstacle_cloud": "sensor_msgs/msg/PointCloud2",
    "/markers": "visualization_msgs/msg/MarkerArray",
    "/gerona/events": "std_msgs/msg/String",
    "/gerona/metrics": "std_msgs/msg/String",
}


def check_bridge_log(log: Path, tmp_path: Path, goal: tuple[float, float], end: tuple[float, float]) -> None:
    """The log of a goal-reaching bridge run, read by rosbags and by gerona, and redrawn by gerona plot."""
    from rosbags.highlevel import AnyReader

    from gerona.cli.log import plot_command
    from gerona.io.mcap_read import read_run
    from gerona.ros.recording import STATE_COLUMNS

    types: dict[str, str] = {}
    msgs: dict[str, list[Any]] = {}
    with AnyReader([log]) as reader:  # an independent reader: needs the summary and footer
        types = {c.topic: c.msgtype for c in reader.connections}
        for conn, _, raw in reader.messages():
            msgs.setdefault(conn.topic, []).append(reader.deserialize(raw, conn.msgtype))
    for topic, typ in BRIDGE_LOG_TYPES.items():
        assert types.get(topic) == typ, (topic, types)
    assert len(msgs["/odom"]) > 50 and len(msgs["/cmd_vel"]) > 50
    assert len(msgs["/tf"]) == len(msgs["/odom"])  # one transform message per odometry message
    first = [msgs[T.TF][0], msgs[T.TF_STATIC][0]]
    frames = [[(f.header.frame_id, f.child_frame_id) for f in m.transforms] for m in first]
    assert frames == [[("odom", "base_link")], [("map", "odom")]]  # map → odom: one frame, static
    last = msgs["/odom"][-1].pose.pose.position
    assert math.hypot(last.x - end[0], last.y - end[1]) < 0.05  # the log ends where the robot stopped
    plan = msgs["/plan"][0]
    assert len(plan.poses) > 10 and plan.header.frame_id == "map"  # the global frame (the pose from tf)
    p_end = plan.poses[-1].pose.position
    assert math.hypot(p_end.x - goal[0], p_end.y - goal[1]) < 0.3  # the plan ends at the goal
    assert max(m.linear.x for m in msgs["/cmd_vel"]) > 0.2 and msgs["/cmd_vel"][-1].linear.x == 0.0
    ns = {m.ns for arr in msgs["/markers"] for m in arr.markers}
    assert {"footprint", "goal"} <= ns
    events = [json.loads(m.data) for m in msgs["/gerona/events"]]
    assert events[-1]["kind"] == "result" and events[-1]["status"] == "success", events[-1]
    assert any(e.get("type") == "path_ready" for e in events)

    d = read_run(log)  # the project's reader
    assert d["complete"] and d["warning"] is None
    assert {t: v["type"] for t, v in d["topics"].items() if t in BRIDGE_LOG_TYPES} == BRIDGE_LOG_TYPES
    assert d["topics"]["/odom"]["count"] == len(msgs["/odom"]) and d["topics"]["/cmd_vel"]["count"] > 0
    assert d["path"] is not None and d["path"].total_length > 3.0
    finals = [e for e in d["events"] if e["kind"] == "result"]
    assert len(finals) == 1 and finals[0]["status"] == "success" and finals[0]["reached_goal"]
    traj = d["trajectory"]
    assert list(traj) == [*STATE_COLUMNS, "cmd_v", "cmd_omega"]  # a skid-steered Summit XL: (v, ω)
    assert np.all(np.diff(traj["t"]) > 0)
    assert math.hypot(traj["x"][-1] - end[0], traj["y"][-1] - end[1]) < 0.05
    assert np.nanmax(np.abs(traj["error"])) < 0.5  # the controller's lateral error while driving
    assert d["metrics"]["results"] == {"success": 1} and d["metrics"]["distance_m"] > 3.0

    counts = {t: v["count"] for t, v in d["topics"].items()}
    print(f"bridge log: {log.stat().st_size} bytes, {d['duration_s']:.1f} s, {counts}")
    out = tmp_path / "plots"
    plot_command(log, out=out, prefix="reach", as_json=True)  # `gerona plot LOG.mcap --json`
    pngs = sorted(out.glob("reach_*.png"))
    assert [p.name for p in pngs] == ["reach_error.png", "reach_path.png", "reach_speed.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in pngs)


def test_a_robot_description_file_drives_to_a_goal_over_ros(graph: Graph) -> None:
    """ros-sim and ros-node both take a robot that is not a preset (--robot FILE)."""
    robot = str(Path(__file__).resolve().parents[2] / "examples" / "robots" / "field_skid.yaml")
    ns = "/robotfile"
    try:
        lis = start_stack(graph, ns, ["--robot", robot], ["--robot", robot, "--speed", "0.8"])
        goal = (3.0, 1.0)
        send_goal(graph, ns, *goal)
        result = wait_for(lis.result, 90, "the navigation result on ~status", graph)
        assert result["status"] == "success", result
        time.sleep(0.5)
        x, y = odom_xy(lis)
        assert math.hypot(x - goal[0], y - goal[1]) < 0.3, (x, y)
        lis.close()
    finally:
        graph.stop_all(keep=1)


def test_a_walled_in_goal_ends_with_no_path_found(graph: Graph) -> None:
    ns = "/pen"
    scn = graph.logs / "pen.yaml"
    scn.write_text(PEN)
    t0 = time.monotonic()
    try:
        lis = start_stack(graph, ns, ["--scenario", str(scn), "--obstacle-map"], [])
        send_goal(graph, ns, 4.0, 0.0)
        result = wait_for(lis.result, 90, "the navigation result on ~status", graph)
        # the map shows the pen, so planning fails at once (lidar only, the robot would try and stop at
        # the wall: "obstacle")
        assert result["status"] == "no_path_found", result
        assert result["reached_goal"] is False
        x, y = odom_xy(lis)
        assert x < 2.5, (x, y)  # still outside the pen
        with lis.lock:
            assert not [m for m in lis.status if m["kind"] == "collision"]  # ros-sim's, on gerona/events
        lis.close()
    finally:
        graph.stop_all(keep=1)
    print(f"pen test: {time.monotonic() - t0:.1f} s")


def test_an_ackermann_robot_through_the_navigate_to_goal_action(graph: Graph, tmp_path: Path) -> None:
    import actionlib

    ns = "/car"
    t0 = time.monotonic()
    msgs = cv.runtime_messages()
    steer: list[float] = []
    log = tmp_path / "car.mcap"
    try:
        # the log's file as a private ROS parameter (`~record`)
        lis = start_stack(graph, ns, ["--robot", "ackermann"], ["--robot", "ackermann", f"_record:={log}"])
        lis.keep(
            f"{ns}/ackermann_cmd",
            msgs.AckermannDriveStamped,
            "ackermann",
            on=lambda m: steer.append(m.drive.steering_angle),
        )
        client = actionlib.SimpleActionClient(f"{ns}/navigate_to_goal", msgs.NavigateToGoalAction)
        wait_for(lambda: client.wait_for_server(rospy_duration(0.5)), 60, "the action server", graph)
        goal = msgs.NavigateToGoalGoal()
        goal.goal.type = 0
        goal.goal.pose.header.frame_id = "map"
        goal.goal.pose.pose.position.x, goal.goal.pose.pose.position.y = 3.0, 1.0
        goal.goal.pose.pose.orientation.w = 1.0
        goal.failure_mode = 1  # replan
        feedback: list[int] = []
        client.send_goal(goal, feedback_cb=lambda fb: feedback.append(fb.status))
        done = client.wait_for_result(rospy_duration(90))
        assert done, graph.log("ros-node_car")
        r = client.get_result()
        assert r.status == 1 and r.reached_goal, (r, graph.log("ros-node_car"))
        x, y = odom_xy(lis)
        assert math.hypot(x - 3.0, y - 1.0) < 0.3, (x, y)
        assert 3 in feedback  # STATUS_PATH_READY
        assert steer and max(abs(s) for s in steer) > 0.05  # the steering angle, in its own message
        # then back 1.5 m in reverse along a FollowPath goal (one DirectionalPath, forward = false)
        follow = actionlib.SimpleActionClient(f"{ns}/follow_path", msgs.FollowPathAction)
        assert follow.wait_for_server(rospy_duration(30))
        fg = msgs.FollowPathGoal()
        fg.path.header.frame_id = "odom"
        seg = msgs.DirectionalPath()
        seg.forward = False
        end = (x - 1.5, y)
        seg.poses = [cv.make_pose_stamped(Pose2D(x - 0.1 * k, y, 0.0, "odom")) for k in range(16)]
        fg.path.paths.append(seg)
        follow.send_goal(fg)
        assert follow.wait_for_result(rospy_duration(60)), graph.log("ros-node_car")
        assert follow.get_result().status == 0, graph.log("ros-node_car")  # RESULT_STATUS_SUCCESS
        x, y = odom_xy(lis)
        assert math.hypot(x - end[0], y - end[1]) < 0.3, (x, y, end)
        lis.close()
    finally:
        graph.stop_all(keep=1)
    from gerona.io.mcap_read import read_run

    d = read_run(log)
    assert d["complete"], d["warning"]
    assert d["topics"]["/ackermann_cmd"]["type"] == "ackermann_msgs/msg/AckermannDriveStamped"
    assert d["topics"]["/ackermann_cmd"]["count"] == d["topics"]["/cmd_vel"]["count"] > 50
    assert d["info"]["topics"]["/ackermann_cmd"] == f"{ns}/ackermann_cmd"  # the name it went out on
    results = [(e["source"], e["status"]) for e in d["events"] if e["kind"] == "result"]
    assert results == [("navigate_to_goal", "success"), ("follow_path", "success")]
    steer_log = d["trajectory"]["cmd_steer"]
    # every command is logged; the listener saw some of them (its queue may drop)
    assert np.nanmax(np.abs(steer_log)) >= max(abs(s) for s in steer) - 1e-6
    print(f"action test: {time.monotonic() - t0:.1f} s")


# ---------------------------------------------------------------------- the node's core, without ROS
def _close_loop(bridge: Any, sim: Any, start: Pose2D, goal: Pose2D, t_max_s: float) -> Any:
    """ros-node's Bridge and ros-sim's simulator joined the way the topics join them: the command goes
    out as the body twist (ackermann_cmd for a car) and comes back through the base-driver inverse."""
    from gerona.ros.node import Task

    robot = bridge.robot
    obs = sim.reset(pose=start)
    bridge.set_odometry(obs.t, Pose2D(obs.pose.x, obs.pose.y, obs.pose.yaw, "odom"), obs.twist)
    bridge.navigate_to(Pose2D(goal.x, goal.y, goal.yaw, "map"), Task(TaskSource.TOPIC))
    while obs.t < t_max_s:
        res = bridge.step(obs.t)
        if res.output.result is not None:
            return res.output.result, obs
        cmd = res.output.command
        if not isinstance(cmd, AckermannCommand):
            cmd = cv.twist_to_command(*cv.command_body_velocity(cmd, robot), robot)
        obs = sim.step(cmd)
        bridge.set_odometry(obs.t, Pose2D(obs.pose.x, obs.pose.y, obs.pose.yaw, "odom"), obs.twist)
        bridge.set_cloud(obs.obstacles, "base_link")
    pytest.fail(f"no result within {t_max_s} s (simulated)")


@pytest.mark.parametrize("preset", ["summit_xl", "differential", "omni", "ackermann", "bi_steer"])
def test_the_node_core_reaches_a_goal_with_every_drive(preset: str) -> None:
    from gerona.ros.node import Bridge, load_node_config
    from gerona.sim import LidarConfig, Simulator

    bridge = Bridge(load_node_config(overrides={"robot": preset}))
    sim = Simulator(bridge.robot, lidar=LidarConfig())
    goal = Pose2D(3.0, 1.0, 0.0)
    result, obs = _close_loop(bridge, sim, Pose2D(0.0, 0.0, 0.0), goal, 60.0)
    assert result.status is NavStatus.SUCCESS, result
    assert math.hypot(obs.pose.x - goal.x, obs.pose.y - goal.y) < 0.3


def test_the_node_core_plans_on_the_map_and_refuses_a_walled_in_goal() -> None:
    from gerona.ros.node import Bridge, load_node_config
    from gerona.sim import LidarConfig, Simulator

    data = np.zeros((60, 100), np.int8)  # 10 m × 6 m at 0.1 m, origin (−2, −3)
    data[18:42, 48:52] = data[18:22, 48:72] = data[38:42, 48:72] = data[18:42, 68:72] = 100  # a pen
    grid = OccupancyGrid(data, 0.1, Pose2D(-2.0, -3.0, 0.0, "map"))
    bridge = Bridge(load_node_config(overrides={"navigation": {"failure_mode": "abort"}}))
    bridge.set_map(grid)
    sim = Simulator(bridge.robot, lidar=LidarConfig())
    result, obs = _close_loop(bridge, sim, Pose2D(0.0, 0.0, 0.0), Pose2D(4.0, 0.0, 0.0), 10.0)
    assert result.status is NavStatus.NO_PATH_FOUND, result
    assert obs.pose.x == pytest.approx(0.0, abs=1e-6)  # it never moved
