"""The retrace recovery: a robot that drove into a tight spot between two posts, its body turned off the
gap, gets out the way it came in (the recorded trail driven back) — stepped with a synthetic robot."""

import math

import numpy as np
import pytest

from gerona.core import ControlStatus
from gerona.geometry import Pose2D, transform_points
from gerona.navigation import NavigatorOptions
from gerona.navigation.motion import arc_command
from gerona.navigation.recovery import BackUp, Outcome, RecoveryContext, make_behaviour
from gerona.navigation.retrace import Retrace, Trail
from gerona.robots import get_preset
from gerona.safety.collision import CloudChecker
from navigation.synthetic import SyntheticRobot

SUMMIT = get_preset("summit_xl")  # 0.73 m × 0.61 m, turns about its ICR 0.28 m ahead of its centre
DIFF = get_preset("differential")
OPTS = NavigatorOptions()


def disc(cx: float, cy: float, r: float, n: int = 48) -> np.ndarray:
    a = np.arange(n) * 2 * math.pi / n
    return np.column_stack((cx + r * np.cos(a), cy + r * np.sin(a)))


def drive_in(robot, curvature: float, seconds: float):  # type: ignore[no-untyped-def]
    """Drive an arc from (−1.5, 0) heading +x; the trail recorded on the way and the poses driven."""
    bot = SyntheticRobot(robot, Pose2D(-1.5, 0.0, 0.0))
    trail = Trail(0.28 if robot is SUMMIT else 0.0, 2.0)
    poses = [bot.pose]
    while bot.t < seconds:
        trail.add(bot.pose)
        bot.step(arc_command(robot, 0.2, curvature))
        poses.append(bot.pose)
    trail.add(bot.pose)
    return bot, trail, poses


def posts_beside(robot, pose: Pose2D, gap_m: float) -> np.ndarray:  # type: ignore[no-untyped-def]
    """Two round posts (0.35 m) across world x at the robot's x, ``gap_m`` apart about its y: the body,
    turned off the gap's axis, stands between them."""
    r = 0.175
    return np.vstack([disc(pose.x, pose.y + gap_m / 2 + r, r), disc(pose.x, pose.y - gap_m / 2 - r, r)])


def clearance(robot, pose: Pose2D, pts: np.ndarray) -> float:  # type: ignore[no-untyped-def]
    from gerona.geometry import inverse_transform_points

    local = inverse_transform_points(pts, pose)
    return CloudChecker(local).distance(robot.footprint, 0.0, 0.0, 0.0)


def stuck_between_posts(robot=SUMMIT):  # type: ignore[no-untyped-def]
    """The robot turned 0.3 rad off the gap between two posts, 1–2 cm from both; the posts were never
    closer than that on the way in."""
    bot, trail, poses = drive_in(robot, 0.25, 6.0)  # 1.2 m on an arc: yaw 0.3 rad at the end
    end = bot.pose
    g = float(robot.footprint.width) - 0.05  # the gap: as narrow as leaves the turned body 1.5 cm
    while clearance(robot, end, posts_beside(robot, end, g)) < 0.015:
        g += 0.005
    pts = posts_beside(robot, end, g)
    on_the_way = min(clearance(robot, p, pts) for p in poses)
    assert on_the_way > 0.0  # driven in without touching
    bot.points = pts
    bot.step(arc_command(robot, 0.0, 0.0))  # stand still and see the posts
    return bot, trail, pts, on_the_way


def run(behaviour, bot: SyntheticRobot, pts: np.ndarray, t_max: float = 60.0):  # type: ignore[no-untyped-def]
    obs = bot.observation()
    closest = math.inf
    t0 = bot.t
    while bot.t < t0 + t_max:
        out = behaviour.step(obs, bot.t)
        if out.done:
            return out, closest
        obs = bot.step(out.command)
        closest = min(closest, clearance(bot.robot, bot.pose, pts))
    pytest.fail("the behaviour never ended")


def test_a_robot_stuck_turned_between_two_posts_gets_out_the_way_it_came() -> None:
    bot, trail, pts, on_the_way = stuck_between_posts()
    start = bot.pose
    assert clearance(SUMMIT, start, pts) < 0.02
    ctx = RecoveryContext(SUMMIT, OPTS, trail=trail)
    out, closest = run(make_behaviour("retrace", ctx), bot, pts)
    assert out.status is Outcome.SUCCEEDED and "retraced" in out.reason, out.reason
    assert clearance(SUMMIT, bot.pose, pts) >= OPTS.recovery.retrace_clearance_m  # room again
    assert closest >= 0.9 * min(on_the_way, clearance(SUMMIT, start, pts))  # never nearer than on the way in
    assert bot.pose.x < start.x - 0.1 and abs(bot.pose.yaw) < abs(start.yaw)  # back, less turned
    assert len(trail) and trail.driven_m < 2.0  # the part driven back is off the trail


def test_a_differential_robot_retraces_too_and_a_short_trail_is_nothing_to_retrace() -> None:
    bot, trail, pts, _ = stuck_between_posts(DIFF)
    out, _ = run(Retrace(RecoveryContext(DIFF, OPTS, trail=trail)), bot, pts)
    assert out.status is Outcome.SUCCEEDED and clearance(DIFF, bot.pose, pts) >= 0.05
    empty = Trail(0.0, 2.0)
    out = Retrace(RecoveryContext(DIFF, OPTS, trail=empty)).step(bot.observation(), bot.t)
    assert out.done and out.status is Outcome.FAILED and "no driven way" in out.reason


def test_room_where_it_stands_is_nothing_to_retrace() -> None:
    bot, trail, _ = drive_in(SUMMIT, 0.0, 3.0)  # open space
    out = Retrace(RecoveryContext(SUMMIT, OPTS, trail=trail)).step(bot.observation(), bot.t)
    assert out.done and out.status is Outcome.FAILED and "room where it stands" in out.reason


class StopAll:
    """A collision avoider that stops every command (an obstacle appeared behind)."""

    def filter(self, command, obs, robot, *, goal_distance_m=None):  # type: ignore[no-untyped-def]
        return arc_command(robot, 0.0, 0.0), ControlStatus.OBSTACLE


def test_the_collision_box_decides_and_an_obstacle_on_the_way_back_shortens_it() -> None:
    bot, trail, pts, _ = stuck_between_posts()
    start = bot.pose
    out, _ = run(Retrace(RecoveryContext(SUMMIT, OPTS, trail=trail, avoider=StopAll())), bot, pts)
    assert out.status is Outcome.FAILED and "collision box" in out.reason
    assert math.hypot(bot.pose.x - start.x, bot.pose.y - start.y) < 1e-9  # it never moved
    # a sensed obstacle now where the robot was 0.5 m back: the way ends before it
    back = transform_points(np.array([[-0.5 - 0.4, 0.0]]), start)
    bot.points = np.vstack((pts, back))
    obs = bot.step(arc_command(SUMMIT, 0.0, 0.0))
    out, _ = run(Retrace(RecoveryContext(SUMMIT, OPTS, trail=trail)), bot, bot.points)
    assert clearance(SUMMIT, bot.pose, back) > 0.0
    assert out.done and obs is not None


class StopOnce:
    """A collision avoider that stops the first command only (the body's sweep at speed met a point; a
    slower body's shorter sweep clears it)."""

    def __init__(self) -> None:
        self.calls = 0

    def filter(self, command, obs, robot, *, goal_distance_m=None):  # type: ignore[no-untyped-def]
        self.calls += 1
        if self.calls == 1:
            return arc_command(robot, 0.0, 0.0), ControlStatus.OBSTACLE
        return command, ControlStatus.OKAY


def test_a_stop_of_the_collision_box_holds_while_the_body_still_rolls() -> None:
    """As in the follower's cycle (`gerona.navigation.held_stop`): the box's stop goes on out while the
    body rolls faster than REST_SPEED_MPS, and the retrace drives on once it stands still."""
    from gerona.geometry import Twist2D
    from gerona.navigation.held_stop import REST_SPEED_MPS

    bot, trail, _pts, _ = stuck_between_posts()
    behaviour = Retrace(RecoveryContext(SUMMIT, OPTS, trail=trail, avoider=StopOnce()))
    obs = bot.observation()
    stop = arc_command(SUMMIT, 0.0, 0.0)
    assert behaviour.step(obs, bot.t).command == stop  # the box's stop
    rolling = obs._replace(t=obs.t + 0.05, twist=Twist2D(-0.1, 0.0, 0.0))
    out = behaviour.step(rolling, bot.t + 0.05)
    assert not out.done and out.command == stop  # held: the body still rolls at 0.1 m/s
    still = obs._replace(t=obs.t + 0.1, twist=Twist2D(0.5 * REST_SPEED_MPS, 0.0, 0.0))
    out = behaviour.step(still, bot.t + 0.1)
    assert not out.done and out.command != stop  # at rest: the box lets the way back through


def test_backing_up_straight_is_not_the_way_out() -> None:
    """The straight back-up keeps the body's heading, turned off the gap: it does not get it out."""
    bot, _trail, pts, _ = stuck_between_posts()
    out, _ = run(BackUp(RecoveryContext(SUMMIT, OPTS)), bot, pts)
    assert out.status is Outcome.SUCCEEDED
    assert clearance(SUMMIT, bot.pose, pts) < OPTS.recovery.retrace_clearance_m


class OutOnlyWithRoom:
    """The first plan leads on through the gap (the way the robot was driving); every later one is the
    straight line back to the goal if the footprint keeps 5 cm from the posts where it stands (the
    planner's start check), else no path (an invalid start)."""

    def __init__(self, pts: np.ndarray) -> None:
        self.pts, self.calls = pts, 0

    def __call__(self, start, goal, options, obs):  # type: ignore[no-untyped-def]
        from gerona.core import PlanStatus
        from gerona.path import PathSequence
        from gerona.planning import PlanResult

        self.calls += 1
        if self.calls == 1:  # on along its heading
            end = (start.x + 2.0 * math.cos(start.yaw), start.y + 2.0 * math.sin(start.yaw))
        elif clearance(SUMMIT, start, self.pts) < 0.05:
            return PlanResult(PlanStatus.INVALID_START, None, "the footprint meets an obstacle at the start")
        else:
            end = (goal.x, goal.y)
        xy = np.column_stack([np.linspace(start.x, end[0], 60), np.linspace(start.y, end[1], 60)])
        return PlanResult(PlanStatus.SUCCESS, PathSequence.from_poses(xy), "ok")


def navigate_out(sequence: tuple[str, ...]):  # type: ignore[no-untyped-def]
    """The Summit XL drove an arc into a gap between two posts (a follow-path task, recorded on its trail),
    stands there turned 0.3 rad, 1.5 cm from both, a wall just ahead; then a navigate task to a goal back
    where it came from, with the recovery ``sequence``."""
    from gerona.control import make_controller
    from gerona.navigation import Follower, Navigator, RecoveryOptions
    from gerona.path import PathSequence
    from gerona.safety.collision_box import CollisionAvoider

    _, _, poses = drive_in(SUMMIT, 0.25, 6.0)
    path = PathSequence.from_poses(np.array([[p.x, p.y] for p in poses[::10]]))
    ctrl = make_controller("unicycle_purepursuit", SUMMIT)
    ctrl.set_desired_speed(0.2)
    opts = NavigatorOptions(recovery=RecoveryOptions(sequence=sequence))
    planner = OutOnlyWithRoom(np.zeros((0, 2)))
    nav = Navigator(SUMMIT, Follower(SUMMIT, ctrl, avoider=CollisionAvoider()), plan=planner, options=opts,
                    replan_period_s=0.1)  # fmt: skip
    bot = SyntheticRobot(SUMMIT, Pose2D(-1.5, 0.0, 0.0))
    nav.follow_path(path)
    obs = bot.observation()
    while nav.active:
        obs = bot.step(nav.step(obs, bot.t).command)
    g = float(SUMMIT.footprint.width) - 0.05
    while clearance(SUMMIT, bot.pose, posts_beside(SUMMIT, bot.pose, g)) < 0.015:
        g += 0.005
    pts = posts_beside(SUMMIT, bot.pose, g)
    ahead = bot.pose.x + 0.56  # a wall just ahead of its front: the way on is closed
    pts = np.vstack((pts, np.column_stack((np.full(41, ahead), np.linspace(-1.0, 1.0, 41)))))
    planner.pts, bot.points = pts, pts
    obs = bot.step(arc_command(SUMMIT, 0.0, 0.0))
    nav.navigate_to(Pose2D(-2.5, 0.0, 0.0), failure_mode="replan")
    closest, events = math.inf, []
    while bot.t < 200.0:
        out = nav.step(obs, bot.t)
        events.extend(out.events)
        if out.result is not None:
            return out.result, events, closest
        obs = bot.step(out.command)
        closest = min(closest, clearance(SUMMIT, bot.pose, pts))
    pytest.fail("no result")


def test_the_navigator_gets_a_robot_stuck_between_two_posts_out_the_way_it_came_and_to_its_goal() -> None:
    res, _, closest = navigate_out(("replan", "retrace", "wait"))
    assert res.reached_goal, res.reason
    assert any(r.behaviour == "retrace" and r.outcome == "succeeded" for r in res.recoveries)
    assert closest > 0.0  # never touched a post
    # without the retrace the robot stays between the posts and ends by name
    res, _, closest = navigate_out(("replan", "wait"))
    assert not res.reached_goal and res.reason.startswith("stuck after recovery") and closest > 0.0
