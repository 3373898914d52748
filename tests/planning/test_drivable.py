"""Drivable plans: through the middle of a door, the raw plan's clearance kept, no wiggle for any kinematics
on the depot map, curvature within a car's limit, cusps kept, turns on the spot for robots that can."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from datafiles import data
from gerona.geometry import Pose2D
from gerona.path import Path, PathSequence
from gerona.planning import PlanRequest, PlanResult, make_planner
from gerona.planning.grid import OccupancyGrid
from gerona.planning.inflation import InflationParams, inflation_layer
from gerona.planning.maps import load_map
from gerona.planning.metrics import path_metrics
from gerona.planning.smoother import clearance_tolerance_m, heading_smoothed, prune
from gerona.robots.presets import get_preset

RES = 0.05
DEPOT_QUERY = (Pose2D(3.0, 12.0, 0.0), Pose2D(27.5, 8.5, 0.0))
PRESETS = ("summit_xl", "rmp440", "differential", "omni", "ackermann", "bi_steer")


@pytest.fixture(scope="module")
def depot() -> OccupancyGrid:
    return load_map(data("maps/depot.yaml"))


def two_rooms(door_m: float = 1.0) -> OccupancyGrid:
    """10 m × 6 m, walled, split at x = 5 m by a 0.1 m wall with a door centred on y = 3 m."""
    occ = np.zeros((120, 200), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[:, 99:101] = True
    half = round(0.5 * door_m / RES)
    occ[60 - half : 60 + half, 99:101] = False
    return OccupancyGrid.from_array(occ, RES)


def plan(grid: OccupancyGrid, start: Pose2D, goal: Pose2D, robot: str, planner: str, **kw) -> PlanResult:
    req = PlanRequest(start, goal, grid=grid, robot=get_preset(robot), goal_tolerance_m=0.1, **kw)
    res = make_planner(planner).plan(req)
    assert res.ok and res.path is not None, res.reason
    return res


def crossing_y(seq: PathSequence, x: float) -> float:
    xy = np.vstack([np.asarray(s.xy) for s in seq])
    k = int(np.flatnonzero(np.diff(np.sign(xy[:, 0] - x)) != 0)[0])
    t = (x - xy[k, 0]) / (xy[k + 1, 0] - xy[k, 0])
    return float(xy[k, 1] + t * (xy[k + 1, 1] - xy[k, 1]))


# ---------------------------------------------------------------------- clearance
@pytest.mark.parametrize("planner", ["grid", "kinematic"])
@pytest.mark.parametrize("robot", ["summit_xl", "differential"])
def test_a_plan_through_a_door_runs_through_its_middle(planner: str, robot: str) -> None:
    grid = two_rooms(1.0)
    # an oblique approach: the shortest path would cut the door frame's corner
    res = plan(grid, Pose2D(1.5, 1.0, 0.0), Pose2D(8.5, 5.0, 0.0), robot, planner)
    assert abs(crossing_y(res.path, 5.0) - 3.0) <= 0.03
    shortest = plan(grid, Pose2D(1.5, 1.0, 0.0), Pose2D(8.5, 5.0, 0.0), robot, "grid",
                    options={"cost_layer": False, "smooth": False})  # fmt: skip
    assert abs(crossing_y(shortest.path, 5.0) - 3.0) > 0.15  # what the cost layer changes


@pytest.mark.parametrize("planner", ["grid", "kinematic"])
def test_post_processing_keeps_the_raw_plans_clearance(depot: OccupancyGrid, planner: str) -> None:
    rng = np.random.default_rng(2)
    free = np.argwhere(depot.data == 0)
    robot = get_preset("summit_xl")
    done = 0
    while done < 4:
        (ay, ax), (by, bx) = free[rng.integers(len(free), size=2)]
        start, goal = Pose2D(*depot.cell_to_world(ax, ay), 0.0), Pose2D(*depot.cell_to_world(bx, by), 0.0)
        req = PlanRequest(start, goal, grid=depot, robot=robot, goal_tolerance_m=0.2)
        p = make_planner(planner)
        raw = p.plan(PlanRequest(start, goal, grid=depot, robot=robot, goal_tolerance_m=0.2,
                                 options={"smooth": False}))  # fmt: skip
        if not raw.ok or raw.path is None or math.hypot(goal.x - start.x, goal.y - start.y) < 3.0:
            continue
        res = p.plan(req)
        layer = p.cost_layer(req)
        m = res.diagnostics["metrics"]
        target = 0.305 + 0.15
        raw_min = float(layer.clearance_at(np.vstack([s.xy for s in raw.path])).min())
        assert m["raw_min_clearance_m"] == pytest.approx(raw_min)
        assert m["min_clearance_m"] >= min(raw_min, target) - clearance_tolerance_m(layer)
        assert res.diagnostics["smoothing"].startswith("applied")
        done += 1


# ---------------------------------------------------------------------- wiggle and curvature
@pytest.mark.parametrize("robot", PRESETS)
def test_no_wiggle_on_the_depot_query(depot: OccupancyGrid, robot: str) -> None:
    """The Summit XL's plan on this query alternated its yaw between −0.34 and −0.91 rad every 0.2 m
    (curvature ±2 1/m, car-like primitives for a skid-steered robot) and its smoothing was rejected."""
    res = plan(depot, *DEPOT_QUERY, robot, "kinematic")
    m = res.diagnostics["metrics"]
    assert res.diagnostics["smoothing"] == "applied"
    assert m["kappa_sign_changes_max_2m"] <= 1 and m["kappa_sign_changes"] <= 3
    assert m["max_abs_kappa"] < 1.5
    for seg in res.path:  # no yaw alternation: the heading never turns back and forth within 0.4 m
        dyaw = np.diff(np.unwrap(seg.yaw_along()))
        flips = np.flatnonzero(np.sign(dyaw[1:]) * np.sign(dyaw[:-1]) < 0)
        big = flips[np.abs(dyaw[flips]) > 0.02]
        assert len(big) <= 2
    assert m["min_clearance_m"] >= 0.5  # between the pillar rows, not along them
    assert m["length_m"] < 1.05 * math.hypot(24.5, 3.5) + 0.3


@pytest.mark.parametrize("robot", ["ackermann", "bi_steer"])
def test_car_curvature_within_the_turning_limit(depot: OccupancyGrid, robot: str) -> None:
    model = get_preset(robot)
    k_lim = math.tan(model.limits.max_steer_rad) / model.wheelbase_m * (2.0 if robot == "bi_steer" else 1.0)
    rng = np.random.default_rng(5)
    queries = [DEPOT_QUERY, (Pose2D(20.0, 7.0, math.pi), Pose2D(12.0, 9.0, -math.pi / 2)),
               (Pose2D(5.0, 5.0, math.pi / 2), Pose2D(6.0, 3.0, 0.0))]  # fmt: skip
    for start, goal in queries:
        res = plan(depot, start, goal, robot, "kinematic", goal_tolerance_rad=math.radians(5.0))
        assert res.diagnostics["min_turning_radius_m"] == pytest.approx(1.0 / k_lim)
        for seg in res.path:
            assert float(np.abs(seg.kappa).max()) <= k_lim  # the path's own curvature (what controllers read)
        end = res.path.end_pose()
        assert abs(math.remainder(end.yaw - goal.yaw, 2 * math.pi)) <= math.radians(5.0) + 0.02
        assert rng is not None


def test_cusps_stay_cusps_with_one_heading() -> None:
    # a 6 m × 4 m room whose top metre is solid but for a 0.5 m slot: the car reverses into it
    occ = np.zeros((80, 120), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[60:, :] = True
    occ[60:79, 56:66] = False
    grid = OccupancyGrid.from_array(occ, RES)
    res = plan(grid, Pose2D(1.0, 1.0, 0.0), Pose2D(3.05, 3.5, -math.pi / 2), "ackermann", "kinematic")
    seq = res.path
    assert len(seq) >= 2 and res.diagnostics["metrics"]["cusps"] == len(seq) - 1
    for a, b in itertools.pairwise(seq):
        assert a.forward != b.forward and np.allclose(a.xy[-1], b.xy[0])
        # the car does not turn at a cusp: the heading before it is the heading after it
        assert abs(math.remainder(a.yaw_along()[-1] - b.yaw_along()[0], 2 * math.pi)) < 0.05


def test_a_robot_facing_away_turns_on_the_spot_and_a_car_cannot(depot: OccupancyGrid) -> None:
    start, goal = Pose2D(5.0, 9.2, math.pi), Pose2D(15.0, 9.2, 0.0)
    diff = plan(depot, start, goal, "differential", "kinematic")
    m = diff.diagnostics["metrics"]
    assert m["start_heading_change_rad"] > 2.0  # the path leaves towards the goal: turn first
    assert m["length_m"] < 10.3 and m["kappa_sign_changes_max_2m"] <= 1
    car = plan(depot, start, goal, "ackermann", "kinematic")
    assert car.diagnostics["metrics"]["start_heading_change_rad"] < 0.05  # the car starts with its heading
    assert car.length_m > m["length_m"] + 0.5  # and has to turn round (a manoeuvre)


# ---------------------------------------------------------------------- the pieces
def test_heading_smoothing_bounds_the_curvature_and_keeps_the_end_poses() -> None:
    s = np.linspace(0.0, 1.5, 16)  # a left arc (κ = 1), a straight, a right arc (κ = −1): jumps of κ
    arc1 = np.column_stack((np.sin(s), 1.0 - np.cos(s)))
    p0, h0 = arc1[-1], 1.5
    line = p0 + np.outer(np.linspace(0.1, 1.0, 10), [math.cos(h0), math.sin(h0)])
    c = line[-1] + np.array([math.sin(h0), -math.cos(h0)])  # centre of the right arc
    arc2 = c + np.column_stack((-np.sin(h0 - s[1:]), np.cos(h0 - s[1:])))
    xy = np.vstack((arc1, line, arc2))
    out = heading_smoothed(xy, 0.8, 0.05)
    path = Path(out)
    raw = Path(xy)
    # the plan's κ jumps 1 → 0 → −1 (its spline overshoots them); the smoothed one ramps, within 10 % of
    # the plan's largest (the end correction adds a little)
    assert float(np.abs(path.kappa).max()) <= min(1.1, float(np.abs(raw.kappa).max()))
    np.testing.assert_allclose(out[0], xy[0], atol=1e-9)
    np.testing.assert_allclose(out[-1], xy[-1], atol=1e-9)
    assert abs(path.theta[0] - raw.theta[0]) < 0.02 and abs(path.theta[-1] - raw.theta[-1]) < 0.02
    assert (
        path_metrics(PathSequence.single(path))["max_abs_dkappa_ds"]
        < path_metrics(PathSequence.single(raw))["max_abs_dkappa_ds"]
    )


def test_pruning_straightens_a_staircase_but_never_cuts_closer() -> None:
    occ = np.zeros((60, 60), dtype=bool)
    occ[28:32, 28:32] = True  # a block in the middle
    grid = OccupancyGrid.from_array(occ, 0.1)
    layer = inflation_layer(grid, InflationParams(inscribed_radius_m=0.2))
    stairs = np.array([[0.55 + 0.1 * k, 0.55 + 0.1 * (k + (k % 2))] for k in range(40)])
    taut = prune(stairs, layer, 1.0, 0.0)
    assert len(taut) < 6
    d_raw = layer.clearance_at(stairs)
    samples = np.vstack(
        [a + np.linspace(0, 1, 20)[:, None] * (b - a) for a, b in itertools.pairwise(taut)]
    )
    assert layer.clearance_at(samples).min() >= min(float(d_raw.min()), 1.0) - 1e-9


def _prune_reference(xy, layer, cap, w, max_turn=None, incoming=None):
    """Line-of-sight pruning written out in Python (the rule of `prune`, one check at a time)."""
    from gerona.planning.line_checks import line_clearance_cost

    n, d = len(xy), layer.clearance_at(xy)
    cost = layer.cost_at(xy)
    cum = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T) * (1.0 + w * cost[1:]))))
    cos_max = math.cos(max_turn) if max_turn is not None else -2.0

    def ok(i, j, span, into):
        if j == i + 1:
            return True
        v = xy[j] - xy[i]
        length = math.hypot(*v)
        if into is not None and cos_max > -1.0:
            norm = math.hypot(*into) * length
            if norm > 1e-12 and float(into @ v) / norm < cos_max:
                return False
        dmin, cmean = line_clearance_cost(layer, xy[i], xy[j], 0.5 * layer.resolution)
        return dmin >= min(span, cap) - 1e-9 and length * (1.0 + w * cmean) <= cum[j] - cum[i] + 1e-9

    out, i, into = [0], 0, incoming
    while i < n - 1:  # gallop 2, 4, 8, ... vertices on, then bisect between the last good and the first bad
        run_min = np.minimum.accumulate(d[i:])
        best, k = i + 1, 1
        while i + 2 * k < n and ok(i, i + 2 * k, float(run_min[2 * k]), into):
            best, k = i + 2 * k, 2 * k
        lo, hi = best, min(n - 1, i + 2 * k)
        if hi > lo and ok(i, hi, float(run_min[hi - i]), into):
            lo = hi
        while hi - lo > 1:
            mid = (lo + hi) // 2
            lo, hi = (mid, hi) if ok(i, mid, float(run_min[mid - i]), into) else (lo, mid)
        into, i = xy[lo] - xy[i], lo
        out.append(i)
    return out


def test_compiled_pruning_keeps_the_vertices_of_the_rule_written_out() -> None:
    rng = np.random.default_rng(11)
    occ = rng.random((80, 90)) < 0.12
    grid = OccupancyGrid.from_array(occ, 0.1, Pose2D(-1.0, 2.0, 0.3))
    layer = inflation_layer(grid, InflationParams(inscribed_radius_m=0.1))
    kept = []
    for trial in range(40):
        steps = rng.choice([-1, 0, 1], size=(60, 2)) * 0.1
        steps[np.all(steps == 0, axis=1)] = (0.1, 0.0)
        xy = grid.cells_to_world(np.array([40]), np.array([40]))[0] + np.cumsum(steps, axis=0)
        w = (0.0, 2.0)[trial % 2]
        turn = (None, 0.8)[(trial // 2) % 2]
        into = np.array([1.0, 0.5]) if trial % 3 == 0 else None
        ref = _prune_reference(xy, layer, 0.4, w, turn, into)
        np.testing.assert_array_equal(prune(xy, layer, 0.4, w, max_turn_rad=turn, incoming=into), xy[ref])
        kept.append(len(ref))
    assert max(kept) < 60 and sum(k > 4 for k in kept) >= 10, kept  # shortened, mostly not to one line


def test_sign_changes_counted_where_the_curvature_matters() -> None:
    s = np.linspace(0.0, 10.0, 501)
    wiggle = np.column_stack((s, 0.02 * np.sin(2.0 * math.pi * s / 1.0)))  # |κ| up to 0.8, period 1 m
    m = path_metrics(PathSequence.single(Path(wiggle)))
    assert m["kappa_sign_changes"] >= 18 and m["kappa_sign_changes_max_2m"] >= 3
    gentle = np.column_stack((s, 0.01 * np.sin(2.0 * math.pi * s / 10.0)))  # |κ| ≤ 0.004: straight
    assert path_metrics(PathSequence.single(Path(gentle)))["kappa_sign_changes"] == 0


def test_narrowing_the_heading_window_at_a_corner_cuts_it_less_and_keeps_the_curvature_continuous() -> None:
    t = np.linspace(0.0, 4.0, 81)  # a right-angle corner at (4, 0), a point every 5 cm (as a plan's samples)
    xy = np.vstack((np.column_stack((t, 0 * t)), np.column_stack((4.0 + 0 * t[1:], t[1:]))))
    corner = xy[1]
    plain = heading_smoothed(xy, 2.0, 0.05)
    narrowed = heading_smoothed(xy, 2.0, 0.05, narrow_at=np.array([0.5, 0.5]))  # twice: a quarter
    cut = [float(np.hypot(*(p - corner).T).min()) for p in (plain, narrowed)]
    assert cut[1] < 0.6 * cut[0]  # closer to the corner
    for p in (plain, narrowed):
        np.testing.assert_allclose(p[[0, -1]], xy[[0, -1]], atol=1e-9)
        k = np.asarray(Path(p).kappa)
        assert float(np.abs(np.diff(k)).max()) < 0.2 * float(np.abs(k).max())  # no jump
        assert float(k.min()) > -0.05  # one turn, no wiggle
