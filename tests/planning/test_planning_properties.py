"""Property tests of the global planners on degenerate but legal requests — start == goal, a goal in an
obstacle or off the map (or 10⁶ m away), a start off the map or in a wall, blocked and full maps, maps of one
cell, tiny tolerances, lane graphs with duplicated and crossing lanes, static chains of tiny items, the
person follower's rolling window with the person at the robot: a valid path or a status with a reason (or a
clear gerona error), within the time budget — and the regressions found so."""

import math
import time
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gerona.core import PlanStatus
from gerona.errors import ConfigError, GeronaError, PathError
from gerona.following import RollingGridPlanner
from gerona.geometry import Pose2D
from gerona.planning import OccupancyGrid, PlanRequest, make_planner
from gerona.planning.course import Course, CoursePlanner
from gerona.planning.static import StaticPlanner
from gerona.robots import get_preset

BUDGET_S = 0.5
#: The option sets of the grid planner's property test.
GRID_OPTIONS: list[dict[str, Any]] = [{}, {"inflate_m": 0.2}, {"smooth": True}, {"cost_weight": 1.0}]


@pytest.fixture(autouse=True, scope="module")
def _kernels_loaded() -> None:
    """The grid planner's compiled kernels loaded before any plan is timed: loading them (once per process,
    seconds on a loaded machine; in a fresh clone numba compiles them) is outside every time budget by
    design. Each compiled module's ``ready`` loads every signature a plan uses
    (`test_grid_search.test_ready_loads_every_kernel_signature_a_plan_uses`)."""
    from gerona.planning import grid_astar, grid_fields, grid_repair, grid_search

    grid_search.ready()
    grid_repair.ready()
    grid_fields.ready()
    grid_astar.ready()


@st.composite
def grid_map(draw: st.DrawFn, big: bool) -> tuple[OccupancyGrid, np.ndarray]:
    """A map of 1–30 cells a side (``big``: 40–70, for footprints) at 0.05–0.25 m: empty, random, full,
    walled or partly unknown, its origin at 0, offset, or 10⁵ m away. Returns the grid and its blocked
    mask."""
    res = draw(st.sampled_from([0.05, 0.1, 0.25] if not big else [0.1]))
    lo, hi = (40, 70) if big else (1, 30)
    w, h = draw(st.integers(lo, hi)), draw(st.integers(lo, hi))
    rng = np.random.default_rng(draw(st.integers(0, 1000)))
    kinds = ["empty", "random", "full", "walls", "unknown"]
    kind = draw(st.sampled_from(kinds if not big else ["empty", "empty", "walls", "walls", *kinds]))
    occ = np.zeros((h, w), dtype=bool)
    if kind == "random":
        occ = rng.random((h, w)) < draw(st.floats(0.0, 0.05 if big else 0.6))
    elif kind == "full":
        occ[:] = True
    elif kind == "walls":
        occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    origin = Pose2D(*draw(st.sampled_from([(0.0, 0.0), (-1.0, -2.0), (1e5, 1e5)])), 0.0)
    grid = OccupancyGrid.from_array(occ, res, origin)
    if kind == "unknown":  # unknown cells are free for these planners (the original's default)
        data = grid.data.copy()
        data[rng.random(data.shape) < 0.3] = -1
        grid = OccupancyGrid(data, res, origin)
    return grid, occ


@st.composite
def pose_on(draw: st.DrawFn, grid: OccupancyGrid, inside: int = 2) -> tuple[Pose2D, str]:
    """A pose in the map (``inside`` times as likely), on its corner, on a cell centre, off the map, or
    10⁶ m away."""
    o, res = grid.origin, grid.resolution
    kind = draw(st.sampled_from(["in"] * inside + ["edge", "centre", "off", "far"]))
    yaw = draw(st.floats(-4.0, 4.0))
    if kind in ("in", "edge"):  # in: away from the border (where hypothesis's favourite 0.0 would be)
        fx, fy = (draw(st.floats(0.1, 0.9)), draw(st.floats(0.1, 0.9))) if kind == "in" else (0.0, 1.0)
        p = Pose2D(o.x + fx * grid.width * res, o.y + fy * grid.height * res, yaw)
    elif kind == "centre":
        i, j = draw(st.integers(0, grid.width - 1)), draw(st.integers(0, grid.height - 1))
        p = Pose2D(o.x + (i + 0.5) * res, o.y + (j + 0.5) * res, yaw)
    elif kind == "off":  # 0.5 m left of the map, above its top
        p = Pose2D(o.x - 0.5, o.y + grid.height * res + 0.3, yaw)
    else:
        p = Pose2D(1e6, -1e6, yaw)
    return p, kind


def check_result(res, start: Pose2D, goal: Pose2D, tol: float, cell: float, elapsed: float) -> None:  # type: ignore[no-untyped-def]
    assert isinstance(res.status, PlanStatus) and res.reason  # always says why
    assert elapsed < BUDGET_S + 1.5  # no hang: the budget (plus the set-up) is honoured
    if not res.ok:
        assert res.path is None
        return
    if res.path is None:  # "nothing to plan": the start already meets the goal
        assert math.hypot(goal.x - start.x, goal.y - start.y) <= tol + 1.5 * cell
        return
    for seg in res.path:
        assert np.all(np.isfinite(seg.xy)) and seg.length > 0.0
    first, end = res.path[0], res.path.end_pose()
    assert math.hypot(first.x[0] - start.x, first.y[0] - start.y) <= 1.5 * cell + 1e-9
    assert math.hypot(end.x - goal.x, end.y - goal.y) <= tol + 1.5 * cell + 1e-9


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    data=st.data(),
    tol=st.sampled_from([1e-9, 0.01, 0.1, 1.0]),
    same=st.sampled_from([False, False, True]),
    options=st.sampled_from(GRID_OPTIONS),
)
def test_grid_planner_on_degenerate_requests(data, tol, same, options) -> None:  # type: ignore[no-untyped-def]
    grid, occ = data.draw(grid_map(big=False))
    (start, s_kind), (goal, g_kind) = data.draw(pose_on(grid)), data.draw(pose_on(grid))
    if same:
        goal, g_kind = start, s_kind
    req = PlanRequest(start, goal, grid=grid, goal_tolerance_m=tol, time_budget_s=BUDGET_S, options=options)
    t0 = time.perf_counter()
    res = make_planner("grid").plan(req)
    check_result(res, start, goal, tol, grid.resolution, time.perf_counter() - t0)
    if s_kind in ("off", "far"):
        assert res.status is PlanStatus.INVALID_START
    elif g_kind in ("off", "far") and tol < 0.3 and res.status is not PlanStatus.INVALID_START:
        assert res.status is PlanStatus.INVALID_GOAL
    if res.ok and res.path is not None and not options:  # every sample in a free cell of the map
        xy = np.vstack([seg.xy for seg in res.path])
        cells = grid.world_to_cells(xy)
        assert not occ[cells[:, 1], cells[:, 0]].any()


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    data=st.data(),
    robot=st.sampled_from(["ackermann", "bi_steer", "differential", "omni"]),
    tol=st.sampled_from([1e-9, 0.1, 1.0]),
    reverse=st.booleans(),
    same=st.sampled_from([False, True]),
)
def test_kinematic_planner_on_degenerate_requests(data, robot, tol, reverse, same) -> None:  # type: ignore[no-untyped-def]
    grid, _ = data.draw(grid_map(big=True))
    (start, s_kind), (goal, _) = data.draw(pose_on(grid, 8)), data.draw(pose_on(grid, 8))
    if same:
        goal = start
    req = PlanRequest(
        start, goal, grid=grid, robot=get_preset(robot), goal_tolerance_m=tol, allow_reverse=reverse,
        time_budget_s=BUDGET_S,
    )  # fmt: skip
    t0 = time.perf_counter()
    try:
        res = make_planner("kinematic").plan(req)
    except ConfigError as err:  # a robot whose motions do not fit the map's cells: refused by name
        assert "kinematic planner" in str(err)
        return
    check_result(res, start, goal, tol, grid.resolution, time.perf_counter() - t0)
    if s_kind in ("off", "far"):
        assert res.status is PlanStatus.INVALID_START


P = st.floats(-10.0, 10.0)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    lanes=st.lists(st.tuples(st.tuples(P, P), st.tuples(P, P)), min_size=1, max_size=6),
    duplicate=st.booleans(),
    si=st.integers(0, 6),
    gi=st.integers(0, 6),
    fs=st.floats(0.0, 1.0),
    fg=st.floats(0.0, 1.0),
    same=st.booleans(),
    off=st.sampled_from([0.0, 1e-9, 0.03, 0.3, 5.0]),
    radius=st.sampled_from([1e-3, 1.0, 5.0]),
    reverse=st.booleans(),
)
def test_course_planner_on_degenerate_lane_graphs(
    lanes, duplicate, si, gi, fs, fg, same, off, radius, reverse
) -> None:  # type: ignore[no-untyped-def]
    segs = np.array(lanes, dtype=float)
    if duplicate:
        segs = np.vstack([segs, segs[:1]])
    try:
        course = Course(segs, radius=radius)
    except ConfigError as err:  # a zero-length lane, named
        assert "zero length" in str(err)
        return

    def on_lane(i: int, f: float) -> Pose2D:
        a, b = segs[i % len(segs)]
        p, th = a + f * (b - a), math.atan2(b[1] - a[1], b[0] - a[0])
        return Pose2D(p[0] - off * math.sin(th), p[1] + off * math.cos(th), th)

    start = on_lane(si, fs)
    goal = start if same else on_lane(gi, fg)
    t0 = time.perf_counter()
    res = CoursePlanner({"course": course}).plan(PlanRequest(start, goal, allow_reverse=reverse))
    assert isinstance(res.status, PlanStatus) and res.reason and time.perf_counter() - t0 < 2.0
    if res.ok and res.path is not None:
        assert all(np.all(np.isfinite(seg.xy)) for seg in res.path)
        end = res.path.end_pose()
        assert math.hypot(end.x - goal.x, end.y - goal.y) <= off + 0.1


ITEM = st.one_of(
    st.tuples(st.sampled_from([1e-12, -1e-10, 1e-7, 2e-6, 0.3, -2.0, 50.0])),
    st.tuples(st.sampled_from([1e-13, 0.5, -3.0, 7.0]), st.sampled_from([1e-9, 1e-3, -0.5, 4.0])),
)


@settings(max_examples=40, deadline=None)
@given(items=st.lists(ITEM, min_size=1, max_size=5), yaw=st.floats(-4.0, 4.0))
def test_static_planner_builds_a_chain_or_names_the_bad_item(items, yaw) -> None:  # type: ignore[no-untyped-def]
    req = PlanRequest(Pose2D(1.0, -2.0, yaw), Pose2D(), options={"segments": [list(i) for i in items]})
    try:
        res = StaticPlanner().plan(req)
    except ConfigError as err:
        assert "static planner" in str(err)
        return
    assert res.ok and res.path is not None
    want = sum(abs(i[0]) if len(i) == 1 else abs(i[0] * i[1]) for i in items)
    assert res.path.total_length == pytest.approx(want, rel=0.02)  # chords of 0.1 rad are a bit shorter
    first = res.path[0]
    assert (first.x[0], first.y[0]) == pytest.approx((1.0, -2.0))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    goal=st.one_of(
        st.sampled_from(["start", "tiny", "far"]),
        st.tuples(st.floats(-8.0, 8.0), st.floats(-8.0, 8.0)),
    ),
    cloud=st.lists(st.tuples(st.floats(-6.0, 6.0), st.floats(-6.0, 6.0)), max_size=40),
    at_goal=st.booleans(),
    at_start=st.booleans(),
)
def test_rolling_window_planner_on_degenerate_requests(goal, cloud, at_goal, at_start) -> None:  # type: ignore[no-untyped-def]
    start = Pose2D(0.5, -0.5, 0.3)
    if goal == "start":
        g = (start.x, start.y)
    elif goal == "tiny":
        g = (start.x + 1e-9, start.y)
    elif goal == "far":
        g = (1e6, -1e6)
    else:
        g = goal
    pts = np.array(cloud, dtype=float).reshape(-1, 2)
    if at_goal:  # the person (goal) and the robot (start) inside obstacles
        pts = np.vstack([pts, [g]])
    if at_start:
        pts = np.vstack([pts, [[start.x, start.y]]])
    planner = RollingGridPlanner(inflate_m=0.45)
    t0 = time.perf_counter()
    try:
        plan = planner.plan(start, g, pts)
    except PathError as err:  # nothing to plan: named
        assert "is at the start" in str(err) and math.hypot(g[0] - start.x, g[1] - start.y) < 1e-6
        return
    except GeronaError as err:  # pragma: no cover - a failure shows what was refused
        raise AssertionError(f"unexpected {err!r}") from err
    assert time.perf_counter() - t0 < 2.0
    assert plan.ok or plan.reason
    seg = plan.path[0]
    assert np.all(np.isfinite(seg.xy)) and (seg.x[0], seg.y[0]) == pytest.approx((start.x, start.y))
    end = seg.xy[-1]
    assert math.hypot(*(end - start_xy(start))) <= planner.max_distance_m + 1e-6
    if math.hypot(g[0] - start.x, g[1] - start.y) <= planner.max_distance_m:
        assert end == pytest.approx(g, abs=1e-6)  # it reaches the person


def start_xy(p: Pose2D) -> np.ndarray:
    return np.array([p.x, p.y])


# ---------------------------------------------------------------------------------------------- regressions
def test_static_items_shorter_than_a_micrometre_are_refused_by_name() -> None:
    """[[1e-12]] (or [1.0], [-1e-10]) split the straight into zero steps: a ZeroDivisionError."""
    for items, k in (([[1e-12]], 0), ([[1.0], [-1e-10]], 1), ([[1e-13, 1.0]], 0)):
        req = PlanRequest(Pose2D(), Pose2D(), options={"segments": items})
        with pytest.raises(ConfigError, match=rf"segments\[{k}\] is .* shorter than 1e-06 m"):
            StaticPlanner().plan(req)
