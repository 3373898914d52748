"""The kinematic planner's guide over the footprint's free poses (`gerona.planning.pose_field`): the cost to
the goal per voxel (x, y, heading) moves as a unicycle does, knows where the body fits only at some
headings, and leads the search round a gap the 2-D heuristic would send it into."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gerona.errors import ConfigError
from gerona.geometry import Pose2D
from gerona.planning import PlanRequest, make_planner
from gerona.planning.grid import OccupancyGrid
from gerona.planning.pose_field import PoseField, free_voxels
from gerona.robots.footprint import Footprint
from gerona.robots.presets import get_preset

RES = 0.05
BOX = Footprint.rectangle(0.8, 0.4)  # 0.8 m × 0.4 m about its centre


def _grid(occ: np.ndarray) -> OccupancyGrid:
    occ = occ.copy()
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    return OccupancyGrid.from_array(occ, RES)


Pose = tuple[float, float, float]


def _field(grid: OccupancyGrid, goal: Pose, start: Pose) -> PoseField:
    f = PoseField.build(free_voxels(grid, BOX, 0.0), goal, start, rotate_m_per_rad=0.4)
    assert f is not None
    return f


def test_the_field_moves_as_a_unicycle_turning_on_the_spot() -> None:
    grid = _grid(np.zeros((120, 120), dtype=bool))  # a 6 m × 6 m room
    goal = (3.0, 3.0, 0.0)
    f = _field(grid, goal, (5.0, 5.0, 0.0))
    assert f.at(*goal) == 0.0
    ahead, aside = f.at(4.0, 3.0, 0.0), f.at(3.0, 4.0, 0.0)  # 1 m along the heading, 1 m beside it
    assert abs(ahead - 1.0) < 0.1
    # beside: no sliding sideways at the cost of its length (on 8 neighbours a step may be up to 45° off the
    # heading, at 1/cos of its length: turning an eighth, then driving diagonally, is the cheapest way)
    assert aside > 1.5
    assert abs(f.at(3.0, 3.0, math.pi / 2) - 0.4 * math.pi / 2) < 0.05  # a quarter turn on the spot


def test_a_corridor_the_body_fits_only_along() -> None:
    occ = np.ones((120, 120), dtype=bool)
    occ[20:100, 20:100] = False  # a 4 m × 4 m room with a corridor off it, 0.6 m wide and 0.9 m long:
    occ[54:66, 100:118] = False  # the 0.8 m × 0.4 m body fits in it only along it
    grid = _grid(occ)
    goal = (3.0, 3.0, 0.0)
    f = _field(grid, goal, (5.4, 3.0, 0.0))
    along, across = f.at(5.4, 3.0, 0.0), f.at(5.4, 3.0, math.pi / 2)
    assert math.isfinite(along) and along > 2.0
    assert across == math.inf  # the 0.8 m body does not fit across a 0.6 m corridor
    shut = occ.copy()
    shut[54:66, 99:101] = True  # the corridor closed off from the room
    g2 = _grid(shut)
    assert _field(g2, goal, (5.4, 3.0, 0.0)).at(5.4, 3.0, 0.0) == math.inf


def _wall_with_a_slit() -> OccupancyGrid:
    """An 8 m × 6 m room cut at x = 4 m by a wall with a slit 0.55 m wide on the straight line from start
    to goal (the Summit XL, 0.61 m wide, cannot pass it) and a door 1.0 m wide to one side."""
    occ = np.zeros((120, 160), dtype=bool)
    occ[:, 78:82] = True
    occ[54:65, 78:82] = False  # the slit, y 2.70–3.25 m
    occ[96:116, 78:82] = False  # the door, y 4.8–5.8 m
    return _grid(occ)


def test_the_guide_leads_the_search_round_a_gap_the_body_cannot_pass() -> None:
    grid, robot = _wall_with_a_slit(), get_preset("summit_xl")
    runs = {}
    for guided in (False, True):
        opts = {"pose_heuristic": guided, "smooth": False, "max_expansions": 40_000}
        req = PlanRequest(Pose2D(1.5, 3.0, 0.0), Pose2D(6.5, 3.0, 0.0), grid=grid, robot=robot,
                          time_budget_s=120.0, options=opts)  # fmt: skip
        runs[guided] = make_planner("kinematic").plan(req)
    plain, guided_run = runs[False], runs[True]
    assert guided_run.ok and guided_run.diagnostics["pose_field"] is True
    assert plain.expansions is not None and guided_run.expansions is not None
    assert guided_run.expansions < 0.5 * plain.expansions, (plain.expansions, guided_run.expansions)
    ys = np.concatenate([s.y for s in guided_run.path])
    assert ys.max() > 4.7  # through the door


def test_pose_heuristic_must_be_true_or_false() -> None:
    req = PlanRequest(Pose2D(1.5, 3.0, 0.0), Pose2D(6.5, 3.0, 0.0), grid=_wall_with_a_slit(),
                      robot=get_preset("summit_xl"), options={"pose_heuristic": "yes"})  # fmt: skip
    with pytest.raises(ConfigError, match="pose_heuristic"):
        make_planner("kinematic").plan(req)
