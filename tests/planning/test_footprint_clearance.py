"""The footprint's clearance (a box's distance to the map), the kinematic planner's cost on it (a plan
through a door keeps the box clear of the jambs) and the smoother's floor (it keeps the raw plan's)."""

from __future__ import annotations

import math

import numpy as np

from gerona.geometry import Pose2D
from gerona.path import Path, PathSequence
from gerona.planning import PlanRequest, make_planner
from gerona.planning.cost_options import centre_clearance_m, clearance_target_m, layer_params
from gerona.planning.footprint_check import FootprintChecker, dense_poses, world_poses_free
from gerona.planning.footprint_clearance import box_clearance, checker_clearances, path_clearances
from gerona.planning.footprint_plan import pivot_robot
from gerona.planning.grid import OccupancyGrid
from gerona.planning.inflation import inflation_layer
from gerona.planning.kinematic_params import KinematicParams
from gerona.planning.smoother import SmoothingTask, drivable_sequence
from gerona.planning.smoothing_task import FLOOR_TOLERANCE_M
from gerona.robots.presets import get_preset

RES = 0.05


def _brute(blocked: np.ndarray, x: float, y: float, yaw: float, hl: float, hw: float, cap: float) -> float:
    """Distance from the box centred at (x, y) to blocked cell centres less half a cell, capped."""
    jj, ii = np.nonzero(blocked)
    qx, qy = (ii + 0.5) * RES - x, (jj + 0.5) * RES - y
    c, s = math.cos(yaw), math.sin(yaw)
    du = np.maximum(np.abs(c * qx + s * qy) - hl, 0.0)
    dv = np.maximum(np.abs(c * qy - s * qx) - hw, 0.0)
    d = float((np.hypot(du, dv) - 0.5 * RES).min(initial=math.inf))
    return min(cap, max(0.0, d))


def test_box_clearance_matches_a_brute_force_distance() -> None:
    rng = np.random.default_rng(3)
    blocked = rng.random((60, 60)) < 0.01
    for _ in range(200):
        x, y, yaw = rng.uniform(0.8, 2.2), rng.uniform(0.8, 2.2), rng.uniform(-math.pi, math.pi)
        got = box_clearance(blocked, RES, x, y, yaw, 0.0, 0.0, 0.36, 0.3, 0.3)
        assert abs(got - _brute(blocked, x, y, yaw, 0.36, 0.3, 0.3)) < 1e-9


def test_box_clearance_of_a_box_beside_a_wall_and_turned() -> None:
    blocked = np.zeros((40, 40), dtype=bool)
    blocked[:, 30:] = True  # a wall from x = 1.5 m
    # a box 0.4 m long ending 0.1 m before the wall: 0.1 m; turned by 0.3 rad its corner comes closer
    assert abs(box_clearance(blocked, RES, 1.2, 1.0, 0.0, 0.0, 0.0, 0.2, 0.1, 0.5) - 0.1) < 1e-9
    turned = box_clearance(blocked, RES, 1.2, 1.0, 0.3, 0.0, 0.0, 0.2, 0.1, 0.5)
    assert abs(turned - (1.5 - 1.2 - 0.2 * math.cos(0.3) - 0.1 * math.sin(0.3))) < RES
    assert box_clearance(blocked, RES, 1.2, 1.0, 0.0, 0.0, 0.0, 0.2, 0.1, 0.05) == 0.05  # capped
    assert box_clearance(blocked, RES, 1.4, 1.0, 0.0, 0.0, 0.0, 0.2, 0.1, 0.5) == 0.0  # overlapping


def test_checker_clearances_take_the_collision_margin_off() -> None:
    blocked = np.zeros((40, 80), dtype=bool)
    blocked[:, 60:] = True
    grid = OccupancyGrid.from_array(blocked, RES)
    fp = get_preset("summit_xl").footprint
    plain, grown = FootprintChecker(grid, fp), FootprintChecker(grid, fp, margin_m=0.05)
    pose = ([1.0 + plain.cx + 0.0], [1.0], [0.0])
    a = checker_clearances(plain, *pose, 1.0)
    b = checker_clearances(grown, *pose, 1.0)
    assert abs(a[0] - b[0]) < 1e-9 and 0.0 < a[0] < 1.0


def _door() -> OccupancyGrid:
    """A 6 m × 4 m room split at x = 2.9–3.1 m by a wall with a door 0.8 m wide centred on y = 2 m."""
    occ = np.zeros((80, 120), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[:, 58:62] = True
    occ[32:48, 58:62] = False
    return OccupancyGrid.from_array(occ, RES)


def _door_clearance(weight: float) -> float:
    """The smallest footprint clearance (m) of the Summit XL's raw kinematic plan through the door (to a goal
    down and beyond it) within 0.6 m of the wall, ``footprint_cost_weight`` = ``weight``."""
    grid, robot = _door(), get_preset("summit_xl")
    opts = {"footprint_cost_weight": weight, "smooth": False}
    req = PlanRequest(Pose2D(1.0, 2.0, 0.0), Pose2D(4.2, 0.6, -1.57), grid=grid, robot=robot,
                      time_budget_s=30.0, options=opts)  # fmt: skip
    res = make_planner("kinematic").plan(req)
    assert res.ok and res.path is not None
    x = np.concatenate([s.x for s in res.path])
    y = np.concatenate([s.y for s in res.path])
    yaw = np.concatenate([np.unwrap(s.yaw_along()) for s in res.path])
    near = np.abs(x - 3.0) < 0.6
    return float(path_clearances(FootprintChecker(grid, robot.footprint), grid.origin, x[near], y[near],
                                 yaw[near], 0.5).min())  # fmt: skip


def test_the_footprint_cost_keeps_the_box_clear_through_a_door() -> None:
    # without it the shot to the goal crosses the door diagonally, its corners 6 cm from the jambs
    assert _door_clearance(3.0) > _door_clearance(0.0) + 0.008


def _smoothed_door_clearance(keep: bool) -> tuple[float, float]:
    """(smoothed, raw) smallest footprint clearance (m) of a straight raw plan through the door of `_door`
    for the Summit XL planned at its pivot (the box 0.28 m behind the path's point), a wall 0.45 m above
    the way beyond the door (the smoother pulls the point away from it while the box is still in the door);
    ``keep``: with the footprint clearance floor."""
    occ = np.asarray(_door().data) >= 50
    occ = np.pad(occ, ((0, 0), (0, 20)))
    occ[1:-1, 119] = False  # the room 1 m longer
    occ[:, -1] = occ[0, :] = occ[-1, :] = True
    occ[49:52, 62:110] = True
    grid = OccupancyGrid.from_array(occ, RES)
    robot = pivot_robot(get_preset("summit_xl"), 0.28)
    checker = FootprintChecker(grid, robot.footprint)
    p = KinematicParams()
    layer = inflation_layer(grid, layer_params(p, robot, True))
    xs = np.arange(1.0, 6.01, 0.1)
    raw = PathSequence([Path(np.column_stack((xs, np.full(len(xs), 2.0))))])
    task = SmoothingTask(
        layer, clearance_target_m(p, robot, layer), centre_clearance_m=centre_clearance_m(p, robot, layer),
        prune=True, keep_ends_m=0.2, max_turn_rad=math.radians(45.0), cost_weight=p.cost_weight,
        pose_free=world_poses_free(checker, grid.origin),
        footprint_clearance=(lambda x, y, yaw: path_clearances(checker, grid.origin, x, y, yaw, 0.24))
        if keep else None,
        footprint_clearance_m=0.12,
    )  # fmt: skip
    seq, _ = drivable_sequence(raw, task)
    out = []
    for path in (seq[0], raw[0]):
        x, y, yaw, _ = dense_poses(path, 0.025)
        out.append(float(path_clearances(checker, grid.origin, x, y, yaw, 0.3).min()))
    return out[0], out[1]


def test_the_smoother_keeps_the_raw_plans_footprint_clearance() -> None:
    lost, raw = _smoothed_door_clearance(False)
    assert lost < raw - 0.03  # the pull beyond the door turns the box in it
    kept, raw = _smoothed_door_clearance(True)
    assert kept >= raw - FLOOR_TOLERANCE_M - 1e-9


def test_pivot_plans_carry_the_footprint_cost_and_other_plans_do_not() -> None:
    from gerona.planning.base import PlanResult, PlanStatus
    from gerona.planning.footprint_plan import PIVOT_FOOTPRINT_COST_WEIGHT, plan_at_pivot

    class Recorder:
        name = "kinematic"
        params = KinematicParams()

        def __init__(self) -> None:
            self.options: list[dict] = []

        def plan(self, request: PlanRequest) -> PlanResult:
            self.options.append(dict(request.options))
            return PlanResult(PlanStatus.NO_PATH_FOUND, reason="recorded")

    robot, grid = get_preset("summit_xl"), _door()
    req = PlanRequest(Pose2D(1.0, 2.0, 0.0), Pose2D(4.2, 0.6, -1.57), grid=grid, robot=robot)
    rec = Recorder()
    plan_at_pivot(rec, req, 0.28)
    plan_at_pivot(rec, req, 0.0)  # no pivot: the request as it is
    plan_at_pivot(rec, PlanRequest(req.start, req.goal, grid=grid, robot=robot,
                                   options={"footprint_cost_weight": 0.0}), 0.28)  # fmt: skip
    assert KinematicParams().footprint_cost_weight == 0.0
    assert PIVOT_FOOTPRINT_COST_WEIGHT > 0.0
    assert rec.options[0]["footprint_cost_weight"] == PIVOT_FOOTPRINT_COST_WEIGHT
    assert "footprint_cost_weight" not in rec.options[1]
    assert rec.options[2]["footprint_cost_weight"] == 0.0  # the caller's setting wins
