"""A recovery changes something: the points that stopped the robot beside a mapped obstacle are marked
into the next plan (with a ring that lies off the mapped cells), and a replan that takes the blocked way
again is not followed — the next recovery step runs instead (before, every replan beside a mapped pillar
returned the same path: seven recoveries on one depot query)."""

import math

import numpy as np

from gerona.core import Feedback, NavStatus
from gerona.geometry import Pose2D, Twist2D, inverse_transform_points
from gerona.navigation import NavigatorOptions
from gerona.navigation.plan import navigation_planner
from gerona.navigation.progress import BLOCKER_HALO_M, blocker_points, same_way
from gerona.observation import Observation
from gerona.planning import OccupancyGrid
from gerona.robots import get_preset
from navigation.synthetic import SyntheticRobot, wall
from navigation.test_navigator_recovery import ROBOT, drive, navigator

RES = 0.05


def hall_with_pillar() -> tuple[OccupancyGrid, np.ndarray]:
    """An 8 m × 4 m hall (walls round it) with a mapped 0.3 m pillar at (4, 1.75); the pillar's cells'
    centres (what a lidar sees of it)."""
    a = np.zeros((80, 160), bool)
    a[0, :] = a[-1, :] = a[:, 0] = a[:, -1] = True
    a[32:38, 77:83] = True  # x 3.85–4.15, y 1.6–1.9
    iy, ix = np.nonzero(a[32:38, 77:83])
    pillar = np.column_stack(((ix + 77 + 0.5) * RES, (iy + 32 + 0.5) * RES))
    return OccupancyGrid.from_array(a, RES), pillar


def seen(points_world: np.ndarray, pose: Pose2D) -> Observation:
    local = inverse_transform_points(points_world, pose)
    return Observation(0.0, pose, Twist2D(0.0, 0.0, 0.0), obstacles=local)


def test_the_points_that_stopped_the_robot_are_those_ahead_with_a_ring() -> None:
    pose = Pose2D(1.0, 1.0, 0.0)
    ahead, behind, aside = [1.6, 1.0], [0.2, 1.0], [1.6, 2.5]
    pts = blocker_points(seen(np.array([ahead, behind, aside]), pose), ROBOT.footprint)
    d = np.hypot(pts[:, 0] - ahead[0], pts[:, 1] - ahead[1])
    assert len(pts) == 9 and np.all(d <= BLOCKER_HALO_M + 1e-9) and np.sum(d > 0.2) == 8
    back = blocker_points(seen(np.array([ahead, behind]), pose), ROBOT.footprint, forward=False)
    assert np.allclose(back[np.argmin(np.hypot(*(back - behind).T))], behind)


def test_a_replan_beside_a_mapped_pillar_keeps_away_from_what_stopped_the_robot() -> None:
    """The pillar's own points are the map's (not marked): the plan is the same with or without them; with
    the points that stopped the robot marked (their ring) the plan takes another way."""
    grid, pillar = hall_with_pillar()
    robot = get_preset("summit_xl")
    plan = navigation_planner("grid", robot, grid, unknown_is_occupied=True)
    start, goal = Pose2D(2.6, 1.45, 0.0), Pose2D(7.0, 1.45, 0.0)
    first = plan(start, goal, {}, seen(np.zeros((0, 2)), start)).path
    again = plan(start, goal, {}, seen(pillar, start)).path
    assert same_way(again, first)  # what the old replan did: the same way past the pillar
    ring = blocker_points(seen(pillar, start), robot.footprint)
    assert len(ring) > len(pillar)
    marked = seen(np.concatenate((pillar, ring)), start)
    other = plan(start, goal, {}, marked).path
    assert not same_way(other, first)
    xy = np.vstack([seg.xy for seg in other])
    near = np.hypot(xy[:, 0] - 4.0, xy[:, 1] - 1.75).min()
    assert near > np.hypot(*(np.vstack([s.xy for s in first]) - [4.0, 1.75]).T).min() + 0.1


def test_a_replan_that_takes_the_blocked_way_is_not_followed_twice() -> None:
    """A planner that always returns the straight line (through a wall the collision box stops at): the
    first replan of the same way is followed (what blocked it may have gone), after that the same line is
    never followed again; the next recovery step runs at once."""
    bot = SyntheticRobot(ROBOT, Pose2D(0.0, 0.0, 0.0), wall(2.0, -3.0, 2.0, 3.0))
    res, ev, _ = drive(navigator(), bot, Pose2D(5.0, 0.0, 0.0))
    assert res.status is NavStatus.BLOCKED
    after = [i for i, e in enumerate(ev) if e.kind is Feedback.RECOVERY and e.reason.startswith("replan ")]
    assert len(after) >= 2
    for i in after[1:]:  # the next thing after a later replan recovery: blocked at once, no path followed
        nxt = next(e for e in ev[i + 1 :] if e.kind in (Feedback.PATH_READY, Feedback.BLOCKED))
        assert nxt.kind is Feedback.BLOCKED and "way that was blocked" in nxt.reason
    rec = NavigatorOptions().recovery
    assert [r.behaviour for r in res.recoveries] == list(rec.sequence) * rec.rounds
    assert math.isfinite(res.t) and res.t < rec.timeout_s
