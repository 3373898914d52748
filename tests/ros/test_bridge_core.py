"""The node's core without ROS (`gerona.ros.bridge.Bridge`) closed on the built-in simulator: robot pose from
a transform source (as from tf), stale tf and stale odometry, the final turn to the goal's heading, the
dynamic speed limit, the velocity smoother on what is published, frames of goals and clouds, and the one
mapping of task ends onto move_base's action states."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from gerona.core import NavStatus
from gerona.errors import ConfigError
from gerona.geometry import Pose2D, Twist2D, angle_diff
from gerona.navigation import NavResult
from gerona.robots import AckermannCommand
from gerona.robots.body_velocity import command_body_velocity, twist_to_command
from gerona.ros.actions import EndedBy, GoalState, goal_state
from gerona.ros.bridge import Bridge, Task, TaskSource
from gerona.ros.config import load_node_config
from gerona.ros.frames import StampedPose
from gerona.sim import LidarConfig, Simulator


class FakeTf:
    """A transform source like tf2's: map → odom identity (static), odom → base_link from the simulator
    (stamped with its time, until ``stop_at``), base_link → laser fixed."""

    def __init__(self) -> None:
        self.odom_base: StampedPose | None = None
        self.stop_at = math.inf
        self.laser = Pose2D(0.2, 0.0, math.pi, "base_link")

    def update(self, t: float, pose: Pose2D) -> None:
        if t <= self.stop_at:
            self.odom_base = StampedPose(Pose2D(pose.x, pose.y, pose.yaw, "odom"), t)

    def lookup(self, target: str, source: str, stamp_s: float | None = None) -> StampedPose | None:
        if target == source:
            return StampedPose(Pose2D(0.0, 0.0, 0.0, target), 0.0)
        if target in ("map", "odom") and source == "base_link" and self.odom_base is not None:
            p, st = self.odom_base
            return StampedPose(Pose2D(p.x, p.y, p.yaw, target), st)
        if target == "base_link" and source == "laser":
            return StampedPose(self.laser, 0.0)
        if {target, source} == {"map", "odom"}:
            return StampedPose(Pose2D(0.0, 0.0, 0.0, target), 0.0)
        return None


def _loop(
    bridge: Bridge, sim: Simulator, tf: FakeTf | None, t_max_s: float, *, odom_until: float = math.inf
) -> tuple[list[tuple[float, Any, Any]], Any]:
    """Step bridge and simulator as the topics join them (the *published* command drives the robot, as the
    base driver gets it on cmd_vel / ackermann_cmd). Returns (t, published command, result) per cycle."""
    robot = bridge.robot
    obs = sim.reset(pose=Pose2D(0.0, 0.0, 0.0))
    log = []

    def inputs() -> None:
        if obs.t <= odom_until:
            bridge.set_odometry(obs.t, Pose2D(obs.pose.x, obs.pose.y, obs.pose.yaw, "odom"), obs.twist)
        if tf is not None:
            tf.update(obs.t, obs.pose)
        bridge.set_cloud(obs.obstacles, "base_link")

    inputs()
    result = None
    while obs.t < t_max_s:
        res = bridge.step(obs.t)
        log.append((obs.t, res.command, res.output.result))
        if res.output.result is not None and result is None:
            result = res.output.result
        cmd = res.command if res.command is not None else bridge.stop
        if not isinstance(cmd, AckermannCommand):
            cmd = twist_to_command(*command_body_velocity(cmd, robot), robot)
        obs = sim.step(cmd)
        inputs()
        if result is not None and res.command is None:
            break
    return log, result


def _bridge(robot: str = "summit_xl", tf: FakeTf | None = None, **overrides: Any) -> tuple[Bridge, Simulator]:
    b = Bridge(load_node_config(overrides={"robot": robot, **overrides}), tf)
    return b, Simulator(b.robot, lidar=LidarConfig())


# A skid-steered robot turns about its ICRs, not its centre: the true Summit XL (x_ICR ≈ 0.28 m on grass)
# moves ≈ x_ICR × the turn while it turns on the spot (here ≈ 0.4 m); shifting the goal so that the turn
# ends on it is the Navigator's (its start and goal rotations), not the bridge's.
@pytest.mark.parametrize(("preset", "xy_tol_m"), [("summit_xl", 0.6), ("differential", 0.3), ("omni", 0.3)])
def test_robots_that_can_turn_end_at_the_goals_heading(preset: str, xy_tol_m: float) -> None:
    tf = FakeTf()
    b, sim = _bridge(preset, tf)
    assert b.tf_mode and b.working_frame() == "map"
    goal = Pose2D(2.5, 1.0, 2.0, "map")
    b.navigate_to(goal, Task(TaskSource.MOVE_BASE))
    _, result = _loop(b, sim, tf, 60.0)
    assert result is not None and result.status is NavStatus.SUCCESS, result
    p = sim.true_pose
    assert math.hypot(p.x - goal.x, p.y - goal.y) < xy_tol_m
    assert abs(angle_diff(p.yaw, goal.yaw)) <= 0.1 + 0.02  # the tolerance, and what the stop carries on
    assert "heading" in result.reason


def test_a_car_gets_no_turn_in_place() -> None:
    b, sim = _bridge("ackermann")
    b.set_odometry(0.0, Pose2D(0.0, 0.0, 0.0, "odom"), Twist2D())
    b.navigate_to(Pose2D(3.0, 1.0, 0.0, "map"), Task(TaskSource.TOPIC))
    _, result = _loop(b, sim, None, 60.0)
    assert result is not None and result.status is NavStatus.SUCCESS
    assert "heading" not in result.reason  # the Navigator's own result: no alignment phase


def test_the_navigator_parameter_sets_the_recovery_and_a_bad_value_is_named() -> None:
    b, _ = _bridge(navigator={"recovery": {"sequence": ["wait"], "rounds": 1, "wait_s": 0.5}})
    rec = b.stack.navigator.options.recovery
    assert (rec.sequence, rec.rounds, rec.wait_s) == (("wait",), 1, 0.5)
    assert _bridge()[0].stack.navigator.options.recovery.rounds == 2  # the Navigator's defaults
    with pytest.raises(ConfigError, match=r"navigator\.recovery\.rounds"):
        load_node_config(overrides={"navigator": {"recovery": {"rounds": 0}}})
    with pytest.raises(ConfigError, match="navigator"):
        load_node_config(overrides={"navigator": [1, 2]})


def test_a_scenarios_navigator_block_reaches_the_node(tmp_path: Any) -> None:
    scn = tmp_path / "s.yaml"
    scn.write_text(
        "name: s\nrobot: {preset: differential}\npath: {points: [[0, 0], [1, 0]]}\n"
        "navigator: {recovery: {rounds: 3}}\n"
    )
    assert load_node_config(scenario=str(scn)).navigator.recovery.rounds == 3
    over = load_node_config(scenario=str(scn), overrides={"navigator": {"recovery": {"wait_s": 1.0}}})
    assert (over.navigator.recovery.rounds, over.navigator.recovery.wait_s) == (3, 1.0)  # merged


def test_a_stale_transform_stops_the_robot_at_once_and_ends_the_task_with_a_named_status() -> None:
    tf = FakeTf()
    b, sim = _bridge("summit_xl", tf)
    tf_timeout, watchdog = b.cfg.frames.tf_timeout_s, b.cfg.navigation.watchdog_timeout_s
    b.navigate_to(Pose2D(8.0, 0.0, 0.0, "map"), Task(TaskSource.MOVE_BASE))
    tf.stop_at = 4.0  # the transform stops at t = 4 s; odometry goes on
    log, result = _loop(b, sim, tf, 30.0)
    moving = [c for t, c, _ in log if 3.0 < t < 4.0]
    assert max(command_body_velocity(c, b.robot)[0] for c in moving) > 0.3  # it was driving
    after = [(t, c) for t, c, _ in log if t > 4.0 + tf_timeout + 1e-6]
    assert after and all(c is None or command_body_velocity(c, b.robot) == (0.0, 0.0, 0.0) for _, c in after)
    assert result is not None and result.status is NavStatus.OTHER_ERROR
    assert "tf_stale" not in result.reason and "map → base_link" in result.reason  # names the transform
    t_end = next(t for t, _, r in log if r is not None)
    assert 4.0 + tf_timeout < t_end <= 4.0 + tf_timeout + watchdog + 0.1


def test_stale_odometry_is_never_driven_on() -> None:
    b, sim = _bridge("summit_xl", navigation={"watchdog_timeout_s": 0.4, "failure_mode": "abort"})
    b.set_odometry(0.0, Pose2D(0.0, 0.0, 0.0, "odom"), Twist2D())
    b.navigate_to(Pose2D(8.0, 0.0, 0.0, "map"), Task(TaskSource.TOPIC))
    log, result = _loop(b, sim, None, 20.0, odom_until=3.0)
    late = [c for t, c, _ in log if t > 3.0 + 0.4 + 1e-6]
    assert all(c is None or command_body_velocity(c, b.robot) == (0.0, 0.0, 0.0) for c in late)
    assert result is not None and result.status is NavStatus.OTHER_ERROR and "odometry" in result.reason


def test_the_speed_limit_caps_what_is_published_and_lifts_again() -> None:
    b, sim = _bridge("differential")
    b.set_odometry(0.0, Pose2D(0.0, 0.0, 0.0, "odom"), Twist2D())
    b.set_speed_limit(0.3)
    b.navigate_to(Pose2D(6.0, 0.0, 0.0, "map"), Task(TaskSource.TOPIC))
    log, _ = _loop(b, sim, None, 6.0)
    speeds = [abs(command_body_velocity(c, b.robot)[0]) for _, c, _ in log if c is not None]
    assert max(speeds) <= 0.3 + 1e-9 and max(speeds) > 0.25
    b.set_speed_limit(0.0)  # lifted
    assert b.shaper.speed_limit_mps is None
    with pytest.raises(ValueError, match="speed limit"):
        b.set_speed_limit(-1.0)


def test_a_cancel_ramps_down_within_the_smoothers_limits_then_sends_nothing() -> None:
    b, sim = _bridge("differential")
    lim = b.shaper.smoother.limits.vx  # type: ignore[union-attr]
    obs = sim.reset(pose=Pose2D(0.0, 0.0, 0.0))
    b.set_odometry(0.0, Pose2D(0.0, 0.0, 0.0, "odom"), obs.twist)
    b.navigate_to(Pose2D(8.0, 0.0, 0.0, "map"), Task(TaskSource.TOPIC))
    v_prev, cancelled, sent_after, t = 0.0, False, [], 0.0
    for _ in range(400):
        res = b.step(t)
        if t >= 3.0 and not cancelled:
            b.cancel(t)
            cancelled = True
        if res.command is not None:
            v = command_body_velocity(res.command, b.robot)[0]
            assert abs(v - v_prev) <= lim.max_accel * 0.02 * (1 + 1e-9) + 1e-12
            v_prev = v
        if cancelled:
            sent_after.append(res.command)
        obs = sim.step(res.command if res.command is not None else b.stop)
        t = obs.t
        b.set_odometry(t, Pose2D(obs.pose.x, obs.pose.y, obs.pose.yaw, "odom"), obs.twist)
    assert sent_after[0] is not None and command_body_velocity(sent_after[0], b.robot)[0] > 0.1
    assert sent_after[-1] is None  # at rest and idle: nothing more is published


def test_goals_and_clouds_in_other_frames() -> None:
    tf = FakeTf()
    b, _ = _bridge("summit_xl", tf)
    tf.update(1.0, Pose2D(1.0, 2.0, 0.5))
    b.set_odometry(1.0, Pose2D(1.0, 2.0, 0.5, "odom"), Twist2D())
    with pytest.raises(ConfigError, match="'nowhere'"):
        b.navigate_to(Pose2D(1.0, 1.0, 0.0, "nowhere"), Task(TaskSource.MOVE_BASE))
    task = Task(TaskSource.MOVE_BASE)
    b.navigate_to(Pose2D(1.0, 0.0, 0.0, "base_link"), task)  # 1 m ahead of the robot
    assert task.goal is not None and task.goal.frame == "map"
    assert (task.goal.x, task.goal.y) == pytest.approx((1.0 + math.cos(0.5), 2.0 + math.sin(0.5)))
    b.set_cloud(np.array([[1.0, 0.0]]), "laser")  # 1 m in front of a laser mounted backwards at x = 0.2
    assert b.cloud == pytest.approx(np.array([[0.2 - 1.0, 0.0]]))
    with pytest.raises(ConfigError, match="'camera'"):
        b.set_cloud(np.array([[1.0, 0.0]]), "camera")


def test_without_tf_the_odometry_frame_is_the_working_frame() -> None:
    b, _ = _bridge("summit_xl")  # no transform source: the odometry's frame, frames.world as it
    assert not b.tf_mode
    b.set_cloud(np.array([[1.0, 3.0]]), "map")  # before any odometry: nothing to place it with
    assert len(b.cloud) == 0
    b.set_odometry(0.0, Pose2D(1.0, 2.0, math.pi / 2, "odom"), Twist2D())
    assert b.working_frame() == "odom" and b.accepts_frame("map") and not b.accepts_frame("laser")
    b.set_cloud(np.array([[1.0, 3.0]]), "map")  # a world-frame cloud → the robot frame
    np.testing.assert_allclose(b.cloud, [[1.0, 0.0]], atol=1e-12)  # 1 m ahead of the robot
    same = np.array([[0.5, 0.5]])
    b.set_cloud(same, "base_link")
    assert b.cloud is same
    with pytest.raises(ConfigError, match="laser"):
        b.set_cloud(same, "laser")


@pytest.mark.parametrize(
    ("status", "ended_by", "state"),
    [
        (NavStatus.SUCCESS, EndedBy.RESULT, GoalState.SUCCEEDED),
        (NavStatus.NO_PATH_FOUND, EndedBy.RESULT, GoalState.ABORTED),
        (NavStatus.OBSTACLE, EndedBy.RESULT, GoalState.ABORTED),
        (NavStatus.OTHER_ERROR, EndedBy.RESULT, GoalState.ABORTED),  # stale odometry or tf, a failed turn
        (NavStatus.TIMEOUT, EndedBy.RESULT, GoalState.ABORTED),
        (NavStatus.BLOCKED, EndedBy.RESULT, GoalState.ABORTED),  # stuck after recovery
        (NavStatus.ABORTED, EndedBy.CANCEL, GoalState.PREEMPTED),
        (NavStatus.ABORTED, EndedBy.PREEMPT, GoalState.PREEMPTED),
        (NavStatus.SUCCESS, EndedBy.PREEMPT, GoalState.PREEMPTED),
    ],
)
def test_task_ends_map_onto_move_bases_states(status: NavStatus, ended_by: EndedBy, state: GoalState) -> None:
    assert goal_state(NavResult(status, "why", 0.0), ended_by) is state


def test_a_task_source_is_a_member_and_an_unknown_one_is_named() -> None:
    assert Task("move_base").source is TaskSource.MOVE_BASE  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match=r"task source must be one of .*got 'rviz'"):
        Task("rviz")  # type: ignore[arg-type]
