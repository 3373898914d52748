"""Car plans that weave no more than once in 2 m, and the kinematic planner's 2-D heuristic and reachability
on the footprint's configuration space (`gerona.planning.footprint_space`)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from datafiles import data
from gerona.geometry import Pose2D
from gerona.planning import PlanRequest, make_planner
from gerona.planning.footprint_check import FootprintChecker
from gerona.planning.footprint_space import FootprintSpace, fit_mask
from gerona.planning.grid import OccupancyGrid
from gerona.planning.maps import load_map
from gerona.planning.smoother import weave_count
from gerona.robots.presets import get_preset

#: Depot queries (start, goal) whose car plans weaved: the heading fit kept the lattice's alternating arcs
#: (2–8 curvature sign changes in 2 m) where its wide window lost clearance.
WEAVING = {
    "bi_steer q14": ("bi_steer", (7.1901, 13.5462, -1.4694), (18.4721, 7.2966, -2.8871)),
    "bi_steer q25": ("bi_steer", (23.2835, 9.0357, -2.092), (6.0698, 2.4955, 0.3858)),
    "ackermann q6": ("ackermann", (4.3679, 5.4786, -1.1192), (25.3169, 11.0696, 2.4522)),
}


@pytest.fixture(scope="module")
def depot() -> OccupancyGrid:
    return load_map(data("maps/depot.yaml"))


@pytest.mark.parametrize("case", sorted(WEAVING))
def test_car_plans_on_the_depot_weave_at_most_once_in_2m(depot: OccupancyGrid, case: str) -> None:
    name, s, g = WEAVING[case]
    robot = get_preset(name)
    req = PlanRequest(
        Pose2D(*s), Pose2D(*g), grid=depot, robot=robot, goal_tolerance_m=0.1, time_budget_s=10.0
    )
    res = make_planner("kinematic").plan(req)
    assert res.ok and res.path is not None, res.reason
    m = res.diagnostics["metrics"]
    assert m["kappa_sign_changes_max_2m"] <= 1, res.diagnostics["smoothing_segments"]
    assert m["max_abs_kappa"] <= 1.0 / res.diagnostics["min_turning_radius_m"]
    assert m["min_clearance_m"] >= min(m["raw_min_clearance_m"], 0.3) - 0.011


def test_weave_count_counts_sign_changes_in_2m_away_from_the_ends() -> None:
    s = np.linspace(0.0, 6.0, 601)
    straight_then_weave = np.column_stack((s, np.where(s > 3.0, 0.05 * np.sin(2 * math.pi * (s - 3.0)), 0.0)))
    assert weave_count(straight_then_weave) >= 3  # κ flips every 0.5 m
    arc = np.column_stack((np.cos(s / 3.0) * 3.0, np.sin(s / 3.0) * 3.0))
    assert weave_count(arc) == 0


def posts(res: float = 0.05) -> OccupancyGrid:
    """A 6 m × 4 m walled field of 0.2 m posts 1.1 m apart (as in tb3_sandbox): a disc of the Summit XL's
    inscribed radius passes between any two, its 0.73 m × 0.61 m box only square to the gap."""
    occ = np.zeros((round(4.0 / res), round(6.0 / res)), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    for cx in np.arange(1.0, 5.5, 1.1):
        for cy in np.arange(0.9, 3.5, 1.1):
            i0, j0 = round((cx - 0.1) / res), round((cy - 0.1) / res)
            occ[j0 : j0 + 4, i0 : i0 + 4] = True
    return OccupancyGrid.from_array(occ, res)


def test_fit_mask_holds_every_free_pose_and_leaves_out_the_gaps_the_box_cannot_pass() -> None:
    grid, fp = posts(), get_preset("summit_xl").footprint
    fits = fit_mask(grid, fp)
    checker = FootprintChecker(grid, fp)
    rng = np.random.default_rng(3)
    for _ in range(3000):  # every free pose has its reference point in a cell of the mask
        x, y, yaw = rng.uniform(0, 6.0), rng.uniform(0, 4.0), rng.uniform(-math.pi, math.pi)
        if checker.pose_free_exact(x, y, yaw):
            assert fits[int(y / grid.resolution), int(x / grid.resolution)]
    assert fits.mean() < 0.9 * (~grid.occupied_mask()).mean()  # tighter than the free cells


def test_outer_space_proves_a_gap_too_narrow_for_the_box() -> None:
    """Two rooms joined by a 0.5 m gap: the Summit XL (0.61 m wide) cannot pass at any heading, so start and
    goal lie in different components of the outer space; with a 0.8 m gap in one."""
    fp = get_preset("summit_xl").footprint
    for gap, joined in ((0.5, False), (0.8, True)):
        occ = np.zeros((80, 120), dtype=bool)
        occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
        occ[:, 59:61] = True
        half = round(0.5 * gap / 0.05)
        occ[40 - half : 40 + half, 59:61] = False
        space = FootprintSpace.build(OccupancyGrid.from_array(occ, 0.05), fp, outer=True)
        assert space.connected((1.5, 2.0, 0.0), (4.5, 2.0, 0.0)) is joined


def test_a_car_plan_between_the_posts_keeps_its_curvature_limit() -> None:
    """Where no smoothing passed, the raw lattice segment was returned, whose spline (what a controller
    reads) overshot the turning limit where arcs of different curvature meet (1.79 1/m against 1.68 on this
    tb3_sandbox query); its heading averaged over a few centimetres keeps the limit."""
    grid = load_map(data("maps/tb3_sandbox.yaml"))
    robot = get_preset("ackermann")
    req = PlanRequest(Pose2D(-2.0134, 0.2307, -2.9634), Pose2D(0.5965, 0.7033, 2.1446), grid=grid,
                      robot=robot, goal_tolerance_m=0.1, time_budget_s=10.0)  # fmt: skip
    res = make_planner("kinematic").plan(req)
    assert res.ok and res.path is not None, res.reason
    m, limit = res.diagnostics["metrics"], 1.0 / res.diagnostics["min_turning_radius_m"]
    assert m["max_abs_kappa"] <= limit
    assert m["min_clearance_m"] >= m["raw_min_clearance_m"] - 0.011


def test_a_car_plan_keeps_the_collision_box_clear_where_the_corridor_allows() -> None:
    """The collision box stops a car when a point lies within its half width of the path (0.25 m for the
    Ackermann preset: the box's 0.5 m against the 0.3 m footprint); in a 1.4 m corridor the plan keeps
    more than that from both walls, also where it starts 0.3 m from one."""
    from gerona.geometry import Twist2D
    from gerona.observation import Observation
    from gerona.robots.kinematics import AckermannCommand
    from gerona.safety.collision_box import CollisionAvoider

    robot = get_preset("ackermann")
    obs = Observation(0.0, Pose2D(0.0, 0.0, 0.0), Twist2D(1.0, 0.0, 0.0))
    box = CollisionAvoider().box(AckermannCommand(1.0, 0.0), obs, robot)
    half_box = float(np.abs(box[:, 1]).max())
    occ = np.zeros((60, 240), dtype=bool)  # 12 m × 3 m, walls leaving a 1.4 m corridor at y ∈ [0.8, 2.2]
    occ[:16, :] = occ[44:, :] = occ[:, 0] = occ[:, -1] = True
    grid = OccupancyGrid.from_array(occ, 0.05)
    req = PlanRequest(Pose2D(1.0, 1.1, 0.0), Pose2D(11.0, 1.5, 0.0), grid=grid, robot=robot,
                      goal_tolerance_m=0.1, time_budget_s=10.0)  # fmt: skip
    res = make_planner("kinematic").plan(req)
    assert res.ok and res.path is not None, res.reason
    xy = np.vstack([np.asarray(s.xy) for s in res.path])
    away = xy[:, 0] > 3.0  # past the start's first metres
    d = np.minimum(xy[away, 1] - 0.8, 2.2 - xy[away, 1])
    assert d.min() > half_box


def test_turn_table_never_frees_a_turn_that_collides() -> None:
    """The search's turns on the spot are checked with one look at the cells round a node (`TurnTable`)
    and poses only beyond the angle it proves free, instead of a pose every few degrees; a turn either lets
    through has no colliding pose in a sweep every half degree (exact rectangle test), and in the post
    field the table alone decides a good share of them."""
    from gerona.planning.motion_models import ROTATIONS_RAD, _rotation_probe

    grid, fp = posts(), get_preset("summit_xl").footprint
    checker = FootprintChecker(grid, fp)
    table = checker.turn_table()
    rng = np.random.default_rng(7)
    decided = tried = 0
    while tried < 600:
        x, y, yaw = rng.uniform(0, 6.0), rng.uniform(0, 4.0), rng.uniform(-math.pi, math.pi)
        if not checker.pose_free_exact(x, y, yaw):
            continue
        left, right = table.free_turns(x, y, yaw)
        for a in ROTATIONS_RAD:
            known = left if a > 0 else right
            tried += 1
            decided += abs(a) <= known
            if checker.turn_free(x, y, yaw, _rotation_probe(checker, a, 0.061), known):
                sweep = np.linspace(0.0, a, max(2, math.ceil(abs(math.degrees(a)) * 2)))
                assert all(checker.pose_free_exact(x, y, yaw + t) for t in sweep), (x, y, yaw, a)
    assert decided > 0.2 * tried  # the rest: mostly turns that do collide (the poses find them)
