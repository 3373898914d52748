"""A pivot plan keeps its turns on the spot as turns (`gerona.planning.footprint_plan.plan_at_pivot` plans
with ``split_turns_rad`` 0): rounded into a curve, a 15° turn about the pivot became a swing of the body
that the reference path's footprint check refused between the posts of tb3_sandbox (no plan at the
footprint's own margin although the search had found one)."""

from __future__ import annotations

import math

from gerona.geometry import Pose2D
from gerona.planning import PlanRequest, make_planner
from gerona.planning.footprint_plan import plan_at_pivot
from gerona.planning.kinematic_samples import to_sequence
from gerona.planning.maps import builtin_map, load_map
from gerona.robots.presets import get_preset


def _samples_with_a_small_turn() -> tuple[list[float], list[float], list[float], list[int]]:
    """1 m along x, a turn on the spot by 15° (a sample at the same point, turned), 1 m on."""
    a = math.radians(15.0)
    xs = [0.1 * k for k in range(11)]
    ys = [0.0] * 11
    ts = [0.0] * 11
    xs.append(1.0)
    ys.append(0.0)
    ts.append(a)
    for k in range(1, 11):
        xs.append(1.0 + 0.1 * k * math.cos(a))
        ys.append(0.1 * k * math.sin(a))
        ts.append(a)
    return xs, ys, ts, [1] * len(xs)


def test_small_turns_on_the_spot_split_the_path_only_when_asked() -> None:
    origin = Pose2D(0.0, 0.0, 0.0)
    one = to_sequence(_samples_with_a_small_turn(), origin, "map")
    two = to_sequence(_samples_with_a_small_turn(), origin, "map", split_turns_rad=0.0)
    assert one is not None and two is not None
    assert len(one) == 1  # below the 40° of a corner: smoothed into a curve
    assert len(two) == 2
    assert abs(two[0].x[-1] - 1.0) < 1e-9 and abs(two[1].x[0] - 1.0) < 1e-9


def test_a_pivot_plan_between_the_posts_of_tb3_sandbox_at_the_footprints_own_margin() -> None:
    grid = load_map(builtin_map("tb3_sandbox"))
    start = Pose2D(-0.4165, 1.8524, -1.4598)
    goal = Pose2D(-1.8451, 0.2362, 1.7092)
    opts = {"collision_margin_m": 0.0, "max_expansions": 20000, "footprint_cost_weight": 0.0}
    req = PlanRequest(start, goal, grid=grid, robot=get_preset("summit_xl"), time_budget_s=60.0, options=opts)
    res = plan_at_pivot(make_planner("kinematic"), req, 0.28)
    assert res.ok, res.reason
