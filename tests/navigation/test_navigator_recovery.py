"""The Navigator's start rotation, goal heading, blocked-progress detection and recovery sequence, stepped
with a synthetic robot (commands integrated into poses, a fixed cloud of world points; no simulator)."""

import math

import numpy as np
import pytest

from gerona.control import make_controller
from gerona.core import Feedback, NavStatus, PlanStatus
from gerona.geometry import Pose2D
from gerona.navigation import Follower, Navigator, NavigatorOptions, RecoveryOptions
from gerona.path import PathSequence
from gerona.planning import PlanResult
from gerona.robots import get_preset
from gerona.safety.collision_box import CollisionAvoider
from navigation.synthetic import SyntheticRobot, wall

ROBOT = get_preset("differential")


def line(start: Pose2D, goal: Pose2D) -> PathSequence:
    xy = np.column_stack([np.linspace(start.x, goal.x, 60), np.linspace(start.y, goal.y, 60)])
    return PathSequence.from_poses(xy)


class StraightPlanner:
    """Plans the straight line to the goal (through anything), counting the requests."""

    def __init__(self) -> None:
        self.calls = 0

    def __call__(self, start, goal, options, obs):  # type: ignore[no-untyped-def]
        self.calls += 1
        return PlanResult(PlanStatus.SUCCESS, line(start, goal), "ok")


class Once:
    """A supervisor stub that fires ``kind`` once, when the robot has passed x ≥ x_fire."""

    def __init__(self, kind: str, x_fire: float) -> None:
        self.kind, self.x_fire, self.fired = kind, x_fire, False

    def reset(self, path) -> None:  # type: ignore[no-untyped-def]
        pass

    def check(self, t, obs, state):  # type: ignore[no-untyped-def]
        if not self.fired and obs.pose.x >= self.x_fire:
            self.fired = True
            return type("Ev", (), {"kind": self.kind, "reason": f"{self.kind} (test)"})()
        return None


def navigator(*, avoider: bool = True, supervisors=(), options=None, plan=None):  # type: ignore[no-untyped-def]
    ctrl = make_controller("unicycle_purepursuit", ROBOT)
    ctrl.set_desired_speed(0.8)
    box = CollisionAvoider() if avoider else None
    fol = Follower(ROBOT, ctrl, avoider=box, supervisors=tuple(supervisors))
    return Navigator(ROBOT, fol, plan=plan or StraightPlanner(), options=options, replan_period_s=0.1)


def drive(nav, bot, goal=None, *, path=None, failure_mode="replan", t_max=200.0):  # type: ignore[no-untyped-def]
    if goal is not None:
        nav.navigate_to(goal, failure_mode=failure_mode)
    else:
        nav.follow_path(path)
    obs, events, poses = bot.observation(), [], []
    while bot.t < t_max:
        out = nav.step(obs, bot.t)
        events.extend(out.events)
        poses.append((bot.t, bot.pose.x, bot.pose.y, bot.pose.yaw, nav.state))
        if out.result is not None:
            return out.result, events, poses
        obs = bot.step(out.command)
    pytest.fail(f"no result within {t_max} s: the navigator stood still silently")


def kinds(events):  # type: ignore[no-untyped-def]
    return [e.kind for e in events]


def test_a_robot_facing_away_turns_on_the_spot_first() -> None:
    bot = SyntheticRobot(ROBOT, Pose2D(0.0, 0.0, math.pi))
    res, ev, poses = drive(navigator(), bot, Pose2D(4.0, 0.0, 0.0))
    assert res.status is NavStatus.SUCCESS
    assert kinds(ev)[:2] == [Feedback.PATH_READY, Feedback.ROTATING]
    turning = [p for p in poses if p[4] == "rotating_start"]
    assert turning and max(math.hypot(x, y) for _, x, y, _, _ in turning) < 1e-6  # on the spot
    following = next(p for p in poses if p[4] == "following")
    assert abs(math.remainder(following[3], 2 * math.pi)) < 0.2  # facing the path when it drives off


def test_the_goal_heading_is_reached_within_the_tolerance() -> None:
    bot = SyntheticRobot(ROBOT, Pose2D(0.0, 0.0, 0.0))
    res, ev, _ = drive(navigator(), bot, Pose2D(3.0, 0.0, math.pi / 2))
    assert res.status is NavStatus.SUCCESS and Feedback.ALIGNING in kinds(ev)
    assert res.final_heading_error_rad is not None and res.final_heading_error_rad <= 0.1
    assert abs(math.remainder(bot.pose.yaw - math.pi / 2, 2 * math.pi)) <= 0.1
    o = NavigatorOptions(align_goal_heading=False)
    bot = SyntheticRobot(ROBOT, Pose2D(0.0, 0.0, 0.0))
    res, ev, _ = drive(navigator(options=o), bot, Pose2D(3.0, 0.0, math.pi / 2))
    assert Feedback.ALIGNING not in kinds(ev) and res.final_heading_error_rad > 1.0  # reported as it is


def test_the_collision_box_holding_the_robot_is_never_silent() -> None:
    """abort mode: the box stops the robot before a wall, and the task ends BLOCKED obstacle_stop_s later
    (the old navigator stood still until the caller's time limit)."""
    bot = SyntheticRobot(ROBOT, Pose2D(0.0, 0.0, 0.0), wall(2.0, -2.0, 2.0, 2.0))
    res, ev, poses = drive(navigator(), bot, Pose2D(5.0, 0.0, 0.0), failure_mode="abort")
    assert res.status is NavStatus.BLOCKED and "collision box" in res.reason
    assert Feedback.OBSTACLE in kinds(ev) and Feedback.BLOCKED in kinds(ev)
    t_stop = next(e.t for e in ev if e.kind is Feedback.OBSTACLE)
    assert res.t - t_stop < NavigatorOptions().obstacle_stop_s + 1.0
    assert max(x for _, x, _, _, _ in poses) < 2.0 - 0.25  # it never touched the wall


def test_a_stuck_robot_is_reported_after_the_progress_timeout() -> None:
    bot = SyntheticRobot(ROBOT, Pose2D(0.0, 0.0, 0.0), frozen=True)  # the wheels turn, the robot does not
    res, _ev, _ = drive(navigator(avoider=False), bot, Pose2D(5.0, 0.0, 0.0), failure_mode="abort")
    assert res.status is NavStatus.BLOCKED and "progress" in res.reason
    assert res.t == pytest.approx(NavigatorOptions().no_progress_timeout_s, abs=0.1)


def test_a_wall_across_the_way_uses_every_recovery_then_gives_up_by_name() -> None:
    bot = SyntheticRobot(ROBOT, Pose2D(0.0, 0.0, 0.0), wall(2.0, -3.0, 2.0, 3.0))
    nav = navigator()
    res, ev, poses = drive(nav, bot, Pose2D(5.0, 0.0, 0.0))
    rec = NavigatorOptions().recovery
    assert res.status is NavStatus.BLOCKED and res.reason.startswith("stuck after recovery")
    assert [r.behaviour for r in res.recoveries] == list(rec.sequence) * rec.rounds
    started = [e for e in ev if e.kind is Feedback.RECOVERY and e.details.get("outcome") == "started"]
    ended = [e for e in ev if e.kind is Feedback.RECOVERY and e.details.get("outcome") != "started"]
    assert len(started) == len(ended) == rec.max_recoveries
    assert f"recovering: replan (1/{rec.max_recoveries})" in started[0].reason
    assert all(r.outcome in ("succeeded", "failed") and r.reason for r in res.recoveries)
    assert res.t < rec.timeout_s
    assert max(x for _, x, _, _, _ in poses) < 2.0 - 0.25  # never into the wall
    n = rec.max_recoveries
    assert res.to_dict()["recoveries"] == n and len(res.to_dict()["recovery_log"]) == n


def test_the_recovery_budget_and_sequence_are_options() -> None:
    o = NavigatorOptions(recovery=RecoveryOptions(sequence=("wait",), rounds=2, wait_s=1.0))
    bot = SyntheticRobot(ROBOT, Pose2D(0.0, 0.0, 0.0), wall(2.0, -3.0, 2.0, 3.0))
    res, _, _ = drive(navigator(options=o), bot, Pose2D(5.0, 0.0, 0.0))
    assert res.status is NavStatus.BLOCKED and [r.behaviour for r in res.recoveries] == ["wait", "wait"]
    off = NavigatorOptions(recovery=RecoveryOptions(enabled=False))
    bot = SyntheticRobot(ROBOT, Pose2D(0.0, 0.0, 0.0), wall(2.0, -3.0, 2.0, 3.0))
    res, _, _ = drive(navigator(options=off), bot, Pose2D(5.0, 0.0, 0.0))
    assert res.status is NavStatus.BLOCKED and not res.recoveries


def test_an_obstacle_that_goes_away_is_passed_after_a_recovery() -> None:
    """A supervisor reports an obstacle on the path once: the robot recovers (replans) and arrives."""
    nav = navigator(supervisors=[Once("obstacle_on_path", 1.0)])
    bot = SyntheticRobot(ROBOT, Pose2D(0.0, 0.0, 0.0))
    res, ev, _ = drive(nav, bot, Pose2D(4.0, 0.0, 0.0))
    assert res.status is NavStatus.SUCCESS
    assert [r.behaviour for r in res.recoveries] == ["replan"]
    assert kinds(ev).count(Feedback.BLOCKED) == 1
    assert [a.follow_status for a in res.attempts] == [NavStatus.OBSTACLE, NavStatus.SUCCESS]


def test_a_blocked_path_task_ends_at_once_with_a_status() -> None:
    bot = SyntheticRobot(ROBOT, Pose2D(0.0, 0.0, 0.0), wall(2.0, -2.0, 2.0, 2.0))
    res, _ev, _ = drive(navigator(), bot, path=line(Pose2D(), Pose2D(5.0, 0.0, 0.0)))
    assert res.status is NavStatus.BLOCKED and not res.recoveries
    assert res.final_heading_error_rad is None  # no goal pose


def test_every_status_has_an_action_result_code() -> None:
    from gerona.ros.convert import FOLLOW_RESULT_CODE, NAV_RESULT_CODE

    assert set(NAV_RESULT_CODE) == set(NavStatus) == set(FOLLOW_RESULT_CODE)


class FirstOnly(StraightPlanner):
    """Plans the straight line once; every later request finds no path."""

    def __call__(self, start, goal, options, obs):  # type: ignore[no-untyped-def]
        if self.calls:
            self.calls += 1
            return PlanResult(PlanStatus.NO_PATH_FOUND, None, "no way round (test)")
        return super().__call__(start, goal, options, obs)


def test_no_plan_again_from_where_a_plan_failed_when_a_recovery_could_not_move() -> None:
    """Boxed in (a wall ahead, one close behind and at the sides: no room to back up or turn): the rotate
    and backup behaviours fail where they stand, so a plan from there would see what the failed plan saw.
    The navigator goes on to the next behaviour instead, and ends BLOCKED by name within the timeout.
    Before, it planned after every behaviour (9 requests, 4 now: on a real map each failed one spends the
    planner's whole time budget)."""
    pts = np.concatenate([wall(0.45, -0.28, 0.45, 0.28), wall(-0.3, -0.28, -0.3, 0.28),
                          wall(-0.3, 0.28, 0.45, 0.28), wall(-0.3, -0.28, 0.45, -0.28)])  # fmt: skip
    bot = SyntheticRobot(ROBOT, Pose2D(0.0, 0.0, 0.0), pts)
    planner = FirstOnly()
    res, events, _ = drive(navigator(plan=planner), bot, Pose2D(5.0, 0.0, 0.0))
    assert res.status is NavStatus.BLOCKED and res.reason.startswith("stuck after recovery")
    assert res.t < NavigatorOptions().recovery.timeout_s
    failed = [r.behaviour for r in res.recoveries if r.outcome == "failed" and r.behaviour != "wait"]
    assert failed, "the box leaves no room to rotate or back up"
    # the first plan, then one plan after the first replan and one after each wait (the world may change)
    waits = sum(r.behaviour == "wait" for r in res.recoveries)
    replans = sum(r.behaviour == "replan" for r in res.recoveries)
    assert planner.calls <= 1 + replans + waits < 1 + len(res.recoveries)
    assert any("did not move" in e.reason for e in events if e.kind is Feedback.BLOCKED)
