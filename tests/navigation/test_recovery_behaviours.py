"""The recovery behaviours, their motion checks, the progress monitor and the options — stepped with a
synthetic robot (no simulator)."""

import math

import numpy as np
import pytest

from gerona.errors import ConfigError
from gerona.geometry import Pose2D, Twist2D
from gerona.navigation import NavigatorOptions, RecoveryOptions, navigator_options
from gerona.navigation.motion import Surroundings, rotation_pivot_x, spin_command, straight_command
from gerona.navigation.progress import ObstacleMemory, ProgressMonitor
from gerona.navigation.recovery import BackUp, Outcome, RecoveryContext, Replan, Rotate, Wait
from gerona.observation import Observation
from gerona.path import PathSequence
from gerona.planning import OccupancyGrid
from gerona.robots import TrackCommand, VelocityCommand, get_preset
from gerona.safety.collision import CloudChecker
from navigation.synthetic import SyntheticRobot, wall

DIFF = get_preset("differential")  # 0.5 m × 0.4 m, circumradius 0.32 m
SUMMIT = get_preset("summit_xl")
OPTS = NavigatorOptions()


def run(behaviour, bot: SyntheticRobot, t_max: float = 60.0):  # type: ignore[no-untyped-def]
    obs = bot.observation()
    while bot.t < t_max:
        out = behaviour.step(obs, bot.t)
        if out.done:
            return out
        obs = bot.step(out.command)
    pytest.fail("the behaviour never ended")


def ctx(robot=DIFF, **kw):  # type: ignore[no-untyped-def]
    return RecoveryContext(robot, kw.pop("options", OPTS), **kw)


@pytest.mark.parametrize("target", [math.pi / 2, -2.5, math.pi])
def test_rotate_to_a_heading_turns_on_the_spot(target: float) -> None:
    bot = SyntheticRobot(DIFF, Pose2D(1.0, 2.0, 0.0))
    out = run(Rotate(ctx(), target_yaw=target, tolerance_rad=0.05), bot)
    assert out.status is Outcome.SUCCEEDED and out.command == VelocityCommand()
    assert abs(math.remainder(bot.pose.yaw - target, 2 * math.pi)) <= 0.05
    assert math.hypot(bot.pose.x - 1.0, bot.pose.y - 2.0) < 1e-9  # on the spot
    assert bot.t < abs(target) / OPTS.rotate_speed_rps + 2.0


def post(bearing_rad: float, range_m: float) -> np.ndarray:
    return np.array([[range_m * math.cos(bearing_rad), range_m * math.sin(bearing_rad)]])


def test_rotate_takes_the_free_direction_makes_room_or_refuses() -> None:
    # a post 0.3 m away at −0.5 rad (just outside the 0.5 × 0.4 m footprint, inside its 0.32 m swept
    # circle): turning left 1 rad sweeps the front-right corner into it, turning right does not
    bot = SyntheticRobot(DIFF, Pose2D(0.0, 0.0, 0.0), post(-0.5, 0.3))
    out = run(Rotate(ctx(), angle_rad=1.0, tolerance_rad=0.05), bot)
    assert out.status is Outcome.SUCCEEDED and bot.pose.yaw == pytest.approx(-1.0, abs=0.05)
    assert math.hypot(bot.pose.x, bot.pose.y) < 1e-9
    # a post dead ahead: no turn is free where the robot stands; it backs off first, then turns
    bot = SyntheticRobot(DIFF, Pose2D(0.0, 0.0, 0.0), post(0.0, 0.3))
    out = run(Rotate(ctx(), target_yaw=math.pi, tolerance_rad=0.05), bot)
    assert out.status is Outcome.SUCCEEDED and "to make room" in out.reason
    assert -0.3 < bot.pose.x < -0.05 and abs(bot.pose.y) < 1e-9
    # boxed in (no room to turn, none behind or ahead): refused at once
    box = np.vstack([wall(-0.35, -0.3, 0.35, -0.3), wall(-0.35, 0.3, 0.35, 0.3), wall(0.3, -0.3, 0.3, 0.3),
                     wall(-0.3, -0.3, -0.3, 0.3)])  # fmt: skip
    bot = SyntheticRobot(DIFF, Pose2D(0.0, 0.0, 0.0), box)
    out = Rotate(ctx(), angle_rad=2 * math.pi).step(bot.observation(), 0.0)
    assert out.done and out.status is Outcome.FAILED and "no room" in out.reason


def test_a_skid_steered_robot_turns_about_its_icr_and_makes_room_first() -> None:
    """The Summit XL's ICR lies 0.28 m ahead of its centre: turning on the spot moves the centre on a
    circle, so a wall 0.75 m ahead (beyond the footprint's 0.48 m circumradius) is in the way; the robot
    backs up first, then turns, and never comes closer than the margin."""
    assert rotation_pivot_x(SUMMIT) == pytest.approx(0.28)
    front = wall(0.75, -2.0, 0.75, 2.0)
    bot = SyntheticRobot(SUMMIT, Pose2D(0.0, 0.0, 0.0), front)
    around = Surroundings(SUMMIT, bot.observation(), clearance_m=0.05, reach_m=3.0)
    assert not around.rotation_free(math.pi)  # about the ICR
    assert around.rotation_free(math.pi, x0=-0.4)  # from 0.4 m further back
    rot = Rotate(ctx(SUMMIT), target_yaw=math.pi, tolerance_rad=0.05)
    obs = bot.observation()
    closest = math.inf
    while True:
        out = rot.step(obs, bot.t)
        if out.done:
            break
        obs = bot.step(out.command)
        closest = min(closest, CloudChecker(obs.obstacles).distance(SUMMIT.footprint, 0.0, 0.0, 0.0))
    assert out.status is Outcome.SUCCEEDED and "to make room" in out.reason
    assert abs(math.remainder(bot.pose.yaw - math.pi, 2 * math.pi)) <= 0.05
    assert closest >= 0.04
    assert isinstance(spin_command(SUMMIT, 1.0), TrackCommand)  # tread speeds from the ICR model


def test_a_turn_is_checked_again_where_the_move_that_made_room_ended() -> None:
    """The Summit XL backs up 0.3 m to make room for a half turn (a wall 0.75 m ahead), but drifts 5 cm
    sideways on the way (a skid-steered body may): a mapped cell that the turn from the checked pose just
    misses, the turn from where the robot stands reaches. The turn is not driven from there (the checks
    while it turns see the cloud only): it is planned once more from where the robot stands, and the robot
    never reaches the cell."""
    from gerona.geometry import inverse_transform_points

    front = wall(3.75, 0.5, 3.75, 3.5)
    start, planned = Pose2D(3.0, 2.0, 0.0), Pose2D(2.7, 2.0, 0.0)
    drifted = Pose2D(3.0 - math.sqrt(0.3**2 - 0.05**2), 1.95, 0.0)  # 0.3 m from the start, 5 cm aside

    def grid_with(cell: tuple[int, int]) -> OccupancyGrid:
        occ = np.zeros((80, 120), dtype=bool)
        occ[cell] = True
        return OccupancyGrid.from_array(occ, 0.05)

    def seen(pose: Pose2D) -> Observation:
        return SyntheticRobot(SUMMIT, pose, front).observation()

    def between(cell: tuple[int, int]) -> bool:  # missed from the checked pose, met from the drifted one
        g = grid_with(cell)
        checked = Surroundings(SUMMIT, seen(planned), clearance_m=0.05, reach_m=3.0, grid=g)
        there = Surroundings(SUMMIT, seen(drifted), clearance_m=0.005, reach_m=3.0, grid=g)
        return checked.rotation_free(math.pi) and not there.rotation_free(math.pi)

    cell = next(c for c in ((iy, ix) for iy in range(20, 30) for ix in range(55, 70)) if between(c))
    square = (np.array([cell[1], cell[0]]) + np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0.5, 0.5]])) * 0.05
    rot = Rotate(ctx(SUMMIT, grid=grid_with(cell)), target_yaw=math.pi, tolerance_rad=0.05)
    first = rot.step(seen(start), 0.0)
    assert not first.done and isinstance(first.command, TrackCommand) and first.command.v_left < 0  # backs up
    out = rot.step(seen(drifted)._replace(t=0.1), 0.1)  # the move ended (0.3 m driven), 5 cm aside
    assert not out.done and out.command == rot._stop  # no turn from here: planned again
    bot = SyntheticRobot(SUMMIT, drifted, front)
    bot.t = 0.1
    closest = math.inf
    obs = bot.observation()
    while not out.done and bot.t < 30.0:
        out = rot.step(obs, bot.t)
        obs = bot.step(out.command)
        closest = min(closest, CloudChecker(inverse_transform_points(square, bot.pose)).distance(
            SUMMIT.footprint, 0.0, 0.0, 0.0))  # fmt: skip
    assert out.done and closest > 0.0
    assert out.status is Outcome.FAILED or abs(math.remainder(bot.pose.yaw - math.pi, 2 * math.pi)) <= 0.05


def test_motions_keep_the_footprint_on_the_map() -> None:
    """The planners refuse a footprint off the grid, so a turn or a back-up checked with the map never
    ends there: a free 4 × 4 m map, the Summit XL 0.5 m from its left border facing it. Turning about its
    ICR (0.28 m ahead) swings the body over the border; backing away from it first makes the room."""
    grid = OccupancyGrid.from_array(np.zeros((80, 80), bool), 0.05)
    bot = SyntheticRobot(SUMMIT, Pose2D(0.5, 2.0, math.pi))
    near = Surroundings(SUMMIT, bot.observation(), clearance_m=0.05, reach_m=3.0, grid=grid)
    assert not near.rotation_free(math.pi / 2) and not near.rotation_free(-math.pi / 2)
    assert not near.pose_free(0.3)  # its front 0.065 m past the border
    assert near.free_length(-1.0) == pytest.approx(1.0, abs=0.06)  # away from the border: free
    mid = Surroundings(SUMMIT, SyntheticRobot(SUMMIT, Pose2D(2.0, 2.0, math.pi)).observation(),
                       clearance_m=0.05, reach_m=3.0, grid=grid)  # fmt: skip
    assert mid.rotation_free(math.pi)
    out = run(Rotate(ctx(SUMMIT, grid=grid), target_yaw=math.pi / 2, tolerance_rad=0.05), bot)
    assert out.status is Outcome.SUCCEEDED and "to make room" in out.reason
    fp = np.asarray(SUMMIT.footprint.vertices)
    c, s = math.cos(bot.pose.yaw), math.sin(bot.pose.yaw)
    corners = fp @ np.array([[c, s], [-s, c]]) + [bot.pose.x, bot.pose.y]
    assert corners[:, 0].min() > 0.0  # on the map


def test_a_car_cannot_rotate() -> None:
    car = get_preset("ackermann")
    out = Rotate(ctx(car), angle_rad=1.0).step(SyntheticRobot(car, Pose2D()).observation(), 0.0)
    assert out.done and out.status is Outcome.FAILED and "cannot turn on the spot" in out.reason


def test_back_up_only_as_far_as_the_space_behind_is_free() -> None:
    # a wall 0.45 m behind the centre: 0.2 m behind the robot's back (0.25 m), 0.3 m asked for
    bot = SyntheticRobot(DIFF, Pose2D(0.0, 0.0, 0.0), wall(-0.45, -1.0, -0.45, 1.0))
    out = run(BackUp(ctx()), bot)
    assert out.status is Outcome.SUCCEEDED
    assert 0.1 < -bot.pose.x < 0.2 - 0.05 + 0.02  # stopped short of the margin
    # already at the margin: refused, without a motion
    bot = SyntheticRobot(DIFF, Pose2D(0.0, 0.0, 0.0), wall(-0.28, -1.0, -0.28, 1.0))
    out = BackUp(ctx()).step(bot.observation(), 0.0)
    assert out.done and out.status is Outcome.FAILED and "no free space behind" in out.reason
    # the lidar does not see behind, the map does
    grid_a = np.zeros((40, 40), bool)
    grid_a[:, 15] = True  # a wall along x = 1.5..1.6 m
    grid = OccupancyGrid.from_array(grid_a, 0.1)
    bot = SyntheticRobot(DIFF, Pose2D(1.9, 2.0, 0.0))
    out = BackUp(ctx(grid=grid)).step(bot.observation(), 0.0)
    assert out.done and out.status is Outcome.FAILED


def test_wait_ends_early_once_the_way_is_free() -> None:
    r = RecoveryOptions(wait_s=4.0)
    o = NavigatorOptions(recovery=r)
    blocked = SyntheticRobot(DIFF, Pose2D(), wall(0.6, -0.5, 0.6, 0.5))
    out = run(Wait(ctx(options=o)), blocked)
    assert out.status is Outcome.SUCCEEDED and blocked.t == pytest.approx(4.0, abs=0.03)
    free = SyntheticRobot(DIFF, Pose2D())
    out = run(Wait(ctx(options=o)), free)
    assert "free" in out.reason and free.t < 0.6


def test_replan_waits_for_the_robot_to_stand_still() -> None:
    moving = Observation(0.0, Pose2D(), Twist2D(0.5, 0.0, 0.0))
    still = Observation(0.1, Pose2D(), Twist2D(0.0, 0.0, 0.0))
    b = Replan(ctx())
    assert not b.step(moving, 0.0).done
    assert b.step(still, 0.1).done


def test_straight_and_spin_commands_stay_within_limits() -> None:
    for preset in ("differential", "summit_xl", "omni", "ackermann", "bi_steer"):
        robot = get_preset(preset)
        cmd = straight_command(robot, -10.0)
        assert type(cmd).__name__ in ("VelocityCommand", "TrackCommand", "OmniCommand", "AckermannCommand",
                                      "BiSteerCommand")  # fmt: skip
    assert spin_command(DIFF, 100.0).omega == pytest.approx(DIFF.limits.max_yaw_rate_rps)
    with pytest.raises(ConfigError, match="cannot turn on the spot"):
        spin_command(get_preset("bi_steer"), 1.0)


def test_progress_monitor_says_why_progress_stopped() -> None:
    path = PathSequence.from_poses(np.column_stack((np.linspace(0, 10, 101), np.zeros(101))))
    mon = ProgressMonitor(path, 0.0, obstacle_stop_s=1.0, no_progress_s=5.0, progress_min_m=0.1)
    obs = lambda t, x: Observation(t, Pose2D(x, 0.0, 0.0), Twist2D(0.0, 0.0, 0.0))  # noqa: E731
    t = 0.0
    while t < 3.0:  # moving at 0.5 m/s: fine
        assert mon.update(obs(t, 0.5 * t), t, obstacle=False) is None
        t += 0.02
    # the collision box holds the robot: blocked after 1 s, not before
    held = [mon.update(obs(3.0 + k * 0.02, 1.5), 3.0 + k * 0.02, obstacle=True) for k in range(51)]
    assert all(h is None for h in held[:-1]) and "collision box" in (held[-1] or "")
    # a robot that crawls (no box): blocked after 5 s without 0.1 m of progress
    mon = ProgressMonitor(path, 0.0, obstacle_stop_s=1.0, no_progress_s=5.0, progress_min_m=0.1)
    why = [mon.update(obs(k * 0.02, 0.001 * k * 0.02), k * 0.02, obstacle=False) for k in range(252)]
    assert why[240] is None and "progress" in (why[251] or "")


def test_obstacle_memory_forgets_and_deduplicates() -> None:
    mem = ObstacleMemory(memory_s=2.0)
    cloud = np.array([[1.0, 0.0], [1.01, 0.0], [2.0, 0.0]])
    mem.add(Observation(0.0, Pose2D(0.0, 0.0, math.pi / 2), Twist2D(0, 0, 0), obstacles=cloud), 0.0)
    pts = mem.points(0.5)
    assert len(pts) == 2 and np.allclose(np.sort(pts[:, 1]), [1.0, 2.0], atol=0.02)  # world frame
    assert len(mem.points(3.0)) == 0


def test_options_are_validated_by_name() -> None:
    assert NavigatorOptions().recovery.max_recoveries == 10
    with pytest.raises(ConfigError, match=r"navigator\.recovery\.rounds"):
        navigator_options({"recovery": {"rounds": 0}})
    with pytest.raises(ConfigError, match=r"navigator\.recovery\.sequence.*'dance'"):
        navigator_options({"recovery": {"sequence": ["replan", "dance"]}})
    with pytest.raises(ConfigError, match=r"navigator: unknown field.*'speed'"):
        navigator_options({"speed": 1})
    with pytest.raises(ConfigError, match=r"navigator\.goal_heading_tolerance_rad"):
        navigator_options({"goal_heading_tolerance_rad": -0.1})
    with pytest.raises(ConfigError, match=r"navigator\.recovery\.wait_s"):
        navigator_options({"recovery": {"wait_s": float("nan")}})
    o = navigator_options({"recovery": {"sequence": ["wait"], "rounds": 3}, "obstacle_stop_s": 2})
    assert o.recovery.sequence == ("wait",) and o.recovery.max_recoveries == 3 and o.obstacle_stop_s == 2
