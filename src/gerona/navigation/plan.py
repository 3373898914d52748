"""The usual ``plan`` callable of a `Navigator`: a `gerona.planning.Planner` on an occupancy grid, with the
sensed obstacles the map does not explain marked into its cost layer first.

Sensed points within `MAPPED_POINT_M` of an occupied map cell are the map's own walls seen by the lidar and
are left out; only the others (unmapped obstacles, remembered points of a blocked episode) are marked. So a
plan on a static map reuses the planner's cached layer, distance fields and heuristic graphs of that grid
(one distance transform per map, not per plan: ≈ 2 s a plan on the 1.7 M-cell warehouse map otherwise),
and a plan round an unmapped obstacle recomputes only a window round it
(`gerona.planning.inflation.InflationLayer.with_points`).

:func:`navigation_planner` is the navigator's planner for a robot on a map (the one set of planner settings
`gerona navigate` and the benches use): the planner's own cost layer and drivable post-processing, unknown
cells as the map says, the goal heading tolerance of the navigator for the kinematic planner.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from gerona.geometry import Pose2D
from gerona.observation import Observation
from gerona.planning.base import PlanRequest, PlanResult, PlanStatus
from gerona.planning.footprint_plan import (
    EARLY_MARGIN_SHARE,
    FALLBACK_MARGINS_M,
    GUARD_S,
    plan_at_pivot,
    with_footprint,
)
from gerona.robots import RobotModel

PlanFn = Callable[[Pose2D, Pose2D, dict[str, Any], Observation], PlanResult]
#: The option of a `navigation_planner` call that asks for a manoeuvre (the kinematic planner's plan).
MANOEUVRE_OPTION = "manoeuvre"
#: Sensed points nearer than this (m, beyond half a cell) to an occupied map cell are the map's walls.
MAPPED_POINT_M = 0.1
#: Clearance (m) the kinematic planner's footprint check keeps on top of the footprint; where no plan keeps
#: it, the navigation planner tries the smaller margins of `FALLBACK_MARGINS_M` after it.
KINEMATIC_COLLISION_MARGIN_M = FALLBACK_MARGINS_M[0]
#: The navigation planner's budget of kinematic search expansions at the footprint's own margin (measured:
#: 12–16 k between the posts of tb3_sandbox with the Summit XL, ≈ 0.45 ms of process time each; a few
#: hundred on open maps).
KINEMATIC_EXPANSIONS = 20_000
#: Planners that plan for a point (their paths are checked with the footprint).
POINT_PLANNERS = ("grid",)
#: Plan statuses after which the kinematic planner is tried again with a smaller footprint margin.
RETRY_STATUSES = (
    PlanStatus.NO_PATH_FOUND,
    PlanStatus.TIMEOUT,
    PlanStatus.INVALID_START,
    PlanStatus.INVALID_GOAL,
)


def unmapped_points(
    points_xy: np.ndarray, grid: Any, *, unknown_is_occupied: bool = False, near_m: float = MAPPED_POINT_M
) -> np.ndarray:
    """The world points (N×2) of ``points_xy`` farther than ``near_m`` (+ half a cell diagonal) from every
    occupied cell of ``grid`` (unknown cells too if ``unknown_is_occupied``); points off the grid are
    kept."""
    pts = np.asarray(points_xy, dtype=float).reshape(-1, 2)
    if not len(pts):
        return pts
    from gerona.planning.inflation import InflationParams, inflation_layer

    layer = inflation_layer(
        grid, InflationParams(0.0, 0.0, unknown="lethal" if unknown_is_occupied else "free")
    )  # cached per grid: one distance transform
    cells = grid.world_to_cells(pts)
    ix, iy = cells[:, 0], cells[:, 1]
    inside = (ix >= 0) & (ix < grid.width) & (iy >= 0) & (iy < grid.height)
    far = np.ones(len(pts), dtype=bool)
    far[inside] = layer.dist_m[iy[inside], ix[inside]] > near_m + 0.71 * grid.resolution
    return pts[far]


def planner_function(
    planner: Any,
    *,
    grid: Any = None,
    robot: RobotModel | None = None,
    mark_obstacles: bool = True,
    request_defaults: dict[str, Any] | None = None,
    footprint_check: bool = True,
    pivot_x_m: float = 0.0,
    expansions: int | None = None,
) -> PlanFn:
    """The usual ``plan`` callable of a Navigator: ``planner`` (a `gerona.planning.Planner`) on ``grid``, with
    the sensed obstacles the map does not explain marked into its cost layer first (``mark_obstacles``;
    module docstring); a point planner's path checked with the robot's footprint posed along it and planned
    again for the footprint where it meets the map (``footprint_check``;
    `gerona.planning.footprint_plan.with_footprint`). ``pivot_x_m``: where on its body x axis the robot
    turns on the spot (`gerona.navigation.motion.rotation_pivot_x`); a point planner's path is checked at
    the heading such a robot holds on it, and the kinematic planner plans for the pivot
    (`gerona.planning.footprint_plan.plan_at_pivot`). ``expansions``: the footprint check's kinematic
    searches run on that budget of expansions instead of the request's time budget; the plan is then a
    function of the request, and a request that failed is answered with the same failure while nothing
    changed (start and goal pose, options, the unmapped points marked) instead of searching again (the
    navigator asked six times, 78 s of process time, for one Summit XL query on tb3_sandbox)."""

    defaults = dict(request_defaults or {})
    failed: list[Any] = []  # (the last failed request's key, its sensed points, its result)

    def plan(start: Pose2D, goal: Pose2D, options: dict[str, Any], obs: Observation) -> Any:
        req, points = _request(start, goal, options, obs)
        key = (start.as_tuple(), goal.as_tuple(), start.frame, repr(sorted(options.items())))
        if expansions is not None and failed and failed[0] == key and np.array_equal(failed[1], points):
            return failed[2]  # the same request on an expansion budget: the same failure, not planned again
        point = planner.name in POINT_PLANNERS
        res = planner.plan(req) if point else plan_at_pivot(planner, req, pivot_x_m)
        if footprint_check and point:
            own_unknown = getattr(planner.params, "unknown_is_occupied", False)
            unknown = bool(req.options.get("unknown_is_occupied", own_unknown))
            res = with_footprint(res, req, unknown_is_occupied=unknown, pivot_x_m=pivot_x_m,
                                 expansions=expansions)  # fmt: skip
        failed[:] = [] if res.ok else [key, points, res]
        return res

    def _request(
        start: Pose2D, goal: Pose2D, options: dict[str, Any], obs: Observation
    ) -> tuple[PlanRequest, np.ndarray]:
        """The planner's request and the unmapped points (map frame) marked into it."""
        kw = {**defaults, **options}
        kw.pop(MANOEUVRE_OPTION, None)  # the planner this callable has is the one that plans
        req_opts = kw.pop("options", {})
        req = PlanRequest(start=start, goal=goal, grid=grid, robot=robot, options=req_opts, **kw)
        if grid is None or not mark_obstacles or not len(obs.obstacles):
            return req, np.zeros((0, 2))
        from gerona.geometry import transform_points

        own_unknown = getattr(planner.params, "unknown_is_occupied", False)
        unknown = bool(req_opts.get("unknown_is_occupied", own_unknown))
        pts = unmapped_points(transform_points(obs.obstacles, obs.pose), grid, unknown_is_occupied=unknown)
        if not len(pts) or not hasattr(planner, "cost_layer"):
            if len(pts):  # a planner without a cost layer: mark the points into a copy of the grid
                from gerona.planning.costmap import mark_points

                marked = mark_points(grid, pts)
                return PlanRequest(
                    start=start, goal=goal, grid=marked, robot=robot, options=req_opts, **kw
                ), pts
            return req, pts
        layer = planner.cost_layer(req).with_points(pts)
        # the grid planner blocks by the layer alone (its grid only places cells); the kinematic planner
        # checks the footprint against the grid, so it plans on the layer's grid with the points marked
        marked_grid = layer.grid if planner.name != "grid" else grid
        return PlanRequest(
            start=start, goal=goal, grid=marked_grid, robot=robot, options=req_opts, costmap=layer, **kw
        ), pts

    return plan


def navigation_planner(
    name: str,
    robot: RobotModel,
    grid: Any,
    *,
    unknown_is_occupied: bool = False,
    time_budget_s: float = 5.0,
    goal_tolerance_m: float = 0.05,
    goal_heading_tolerance_rad: float = 0.1,
    expansions: int | None = KINEMATIC_EXPANSIONS,
) -> PlanFn:
    """The navigator's plan callable for ``robot`` on ``grid`` with planner ``name`` (module docstring):
    the planner's cost layer and post-processing (its defaults), unknown cells blocking as the map's
    ``unknown_is_occupied``, the kinematic planner's footprint check with a
    `KINEMATIC_COLLISION_MARGIN_M` margin (half the time budget; then the smaller margins of
    `FALLBACK_MARGINS_M` with the rest, where no plan keeps it), a grid plan's footprint checked along it
    (`planner_function`) and the navigator's goal heading tolerance. A robot that turns about a pivot
    off its reference point (`gerona.navigation.motion.rotation_pivot_x`) has its grid plans checked at
    the heading it holds on them and its kinematic plans made for the pivot.

    The kinematic searches run on a budget of ``expansions`` (the last margin's; the earlier margins get
    `EARLY_MARGIN_SHARE` of it), not of time: a plan does not depend on the machine's load (the time
    budget then only guards; None: the time budget as before).

    The options of a call may hold ``MANOEUVRE_OPTION`` (True): that plan is the kinematic planner's from
    the start *pose* whatever ``name`` is (a manoeuvre out of a place where the robot cannot turn on the
    spot; the Navigator asks for it)."""
    from gerona.navigation.motion import rotation_pivot_x

    pivot = rotation_pivot_x(robot)
    own_pivot = pivot if name in POINT_PLANNERS else 0.0  # the kinematic planner's own plans as before
    own = _margin_chain(name, robot, grid, unknown_is_occupied, time_budget_s, goal_tolerance_m,
                        goal_heading_tolerance_rad, own_pivot, expansions)  # fmt: skip
    manoeuvre = None if name == "kinematic" else _margin_chain(
        "kinematic", robot, grid, unknown_is_occupied, time_budget_s, goal_tolerance_m,
        goal_heading_tolerance_rad, pivot, expansions,
    )  # fmt: skip

    def plan(start: Pose2D, goal: Pose2D, options: dict[str, Any], obs: Observation) -> Any:
        opts = dict(options)
        if opts.pop(MANOEUVRE_OPTION, False) and manoeuvre is not None:
            return manoeuvre(start, goal, opts, obs)
        return own(start, goal, opts, obs)

    return plan


def _margin_chain(
    name: str,
    robot: RobotModel,
    grid: Any,
    unknown_is_occupied: bool,
    time_budget_s: float,
    goal_tolerance_m: float,
    goal_heading_tolerance_rad: float,
    pivot_x_m: float,
    expansions: int | None = None,
) -> PlanFn:
    """`navigation_planner`'s plan callable of planner ``name`` (the kinematic planner with its margins in
    turn; on ``expansions`` per margin if given)."""
    from gerona.planning import make_planner

    opts: dict[str, Any] = {"unknown_is_occupied": unknown_is_occupied}
    margins = FALLBACK_MARGINS_M if name == "kinematic" else (None,)
    fns = []
    for k, margin in enumerate(margins):
        o = dict(opts) if margin is None else {**opts, "collision_margin_m": margin}
        # the first margin gets half the budget, the others share what it left
        budget = time_budget_s * (0.5 if k < len(margins) - 1 else 1.0)
        if expansions is not None and margin is not None:
            last = k == len(margins) - 1
            o["max_expansions"] = expansions if last else max(1, round(EARLY_MARGIN_SHARE * expansions))
            budget = GUARD_S
        fns.append(
            planner_function(
                make_planner(name),
                grid=grid,
                robot=robot,
                request_defaults={
                    "time_budget_s": budget,
                    "goal_tolerance_m": goal_tolerance_m,
                    "goal_tolerance_rad": goal_heading_tolerance_rad,  # the kinematic planner's
                    "options": o,
                },
                pivot_x_m=pivot_x_m,
                expansions=expansions,
            )
        )
    if len(fns) == 1:
        return fns[0]

    def plan(start: Pose2D, goal: Pose2D, options: dict[str, Any], obs: Observation) -> Any:
        """The kinematic planner with the margins in turn, until one finds a path (module docstring)."""
        import time

        t0, res = time.perf_counter(), None
        tried: list[str] = []
        for k, fn in enumerate(fns):
            total = time_budget_s if expansions is None else GUARD_S
            left = total - (time.perf_counter() - t0)
            if res is not None and left <= 0:
                break
            extra = {} if k == 0 or expansions is not None else {"time_budget_s": left / (len(fns) - k)}
            res = fn(start, goal, {**options, **extra}, obs)
            if res.ok or res.status not in RETRY_STATUSES:
                if tried:
                    res.diagnostics["margins_tried"] = tried
                return res
            tried.append(f"margin {margins[k]:g} m: {res.status.value} ({res.reason})")
        return res

    return plan


__all__ = ["MANOEUVRE_OPTION", "PlanFn", "navigation_planner", "planner_function", "unmapped_points"]
