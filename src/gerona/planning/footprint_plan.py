"""Plans the robot's real footprint can drive, whichever planner made them.

The grid planner plans for a point outside the lethal zone of the cost layer — the footprint's inscribed
radius —, so a rectangular robot posed along its path may still reach an obstacle with a corner where the
path turns close by a wall or threads between posts. :func:`with_footprint` poses the footprint along the
(post-processed) path, on the tangent's heading every half map cell, each pose grown to cover the way to the
next (`gerona.planning.footprint_check.first_collision`); a path that is free is kept as it is. Where the
footprint meets an obstacle, a grid plan is made again with the lethal zone at the footprint's
circumscribed radius (kept if the footprint posed along it is free: a disc round the whole footprint clears
it at any heading), else the kinematic planner plans, whose search checks the full footprint along every
motion, first with the first of :data:`FALLBACK_MARGINS_M` of clearance kept round it (room for the tracking
error), then — where the map does not allow that — with the smaller margins after it, each with a share of
what is left of the time budget. On a budget of expansions, where the footprint's own margin runs out of
them, one more search at that margin is guided by the cost to the goal over the footprint's free poses
(`gerona.planning.pose_field`: it knows the gaps a long body enters but cannot turn in). If none finds a
path, the result is a ``NO_PATH_FOUND`` that says where the footprint met the map: there is no silent
fallback to a path the robot cannot drive.

``diagnostics["footprint"]`` tells what happened: ``free`` (the plan as it was), or ``replanned`` with the
point where the first plan's footprint met the map and the margin of the plan returned.

A robot whose instantaneous centre of rotation lies ``pivot_x_m`` ahead of its reference point (a
skid-steered robot, x_ICR of thesis eq. 4.3) cannot hold its body along the tangent of a curve: its centre
slides sideways at −x_ICR·ω (eq. 4.8), and to follow the curve it holds the body at θ_e = asin(x_ICR·K) off
the tangent, K the curvature ahead averaged over the lever x_ICR (`gerona.path.pivot`; on a circle the
steady state asin(x_ICR·κ) of eq. 4.12 with ẏ_e = x_e = 0; HBZ's side-slip feed-forward holds exactly
this). A point planner's path is checked at that heading (:func:`held_heading_offsets`). Its pivot point
P = q + R(θ)(x_ICR, 0) moves like a unicycle (Ṗ = R(θ)(v_x, 0) by eq. 4.8) and stays put in a turn on the
spot, so the kinematic planner plans for P with the footprint seen from P (:func:`plan_at_pivot`): its
motions and turns are then the robot's own; the path handed back is the reference point's,
q(s) = P(s) − R(θ(s))(x_ICR, 0), along which the body holds P's tangent. That path is checked at the
headings θ the plan carries (:func:`reference_segments`; only the chord smoothing of q is new there), not
at a heading estimated from q's curvature, which anticipates each turn by the lever and refused free plans
round the posts of tb3_sandbox.
"""

from __future__ import annotations

import math
import time
import weakref
from collections.abc import Callable
from dataclasses import fields, replace
from typing import Any

import numpy as np

from gerona.geometry import Pose2D
from gerona.path import Path, PathSequence
from gerona.path.pivot import HELD_SIN_MAX, held_offset, preview_curvature
from gerona.planning.base import PlanRequest, PlanResult, PlanStatus
from gerona.planning.cost_options import CostOptions
from gerona.planning.footprint_check import FootprintChecker, first_collision
from gerona.planning.grid import OccupancyGrid
from gerona.robots.footprint import Footprint

#: Clearance margins (m) round the footprint the kinematic planner tries in turn where a plan's footprint
#: meets the map: the navigation planner's own margin first, then smaller ones for narrow places (the last:
#: the footprint itself).
FALLBACK_MARGINS_M = (0.15, 0.05, 0.0)
#: The clearance (m) a plan's footprint keeps round it for the tracking error: a plan that is free only
#: with less is planned again for more room where the map has it (else kept, and driven slowly where tight).
KEEP_MARGIN_M = 0.05
#: The share of the time budget the search for more room may take when the plan is free without it.
ROOM_BUDGET_SHARE = 0.25
#: The share of an expansion budget the kinematic planner's search may take at each margin but the last
#: (measured round the posts of tb3_sandbox: a search with a 5 cm margin that finds nothing runs its open
#: list dry after 2.8–5.8 k expansions, 1.5–2.5 s of process time; the footprint's own margin needs 12–16 k).
EARLY_MARGIN_SHARE = 0.25
#: The wall-clock guard (s) of searches that run on an expansion budget (it never ends one on a working
#: machine: the budget does).
GUARD_S = 600.0
#: Options a grid planner request may carry that mean the same to the kinematic planner.
_SHARED = {f.name for f in fields(CostOptions)} | {"unknown_is_occupied"}
#: Half chord (m) of the heading with which a pivot path is moved to the reference point.
PIVOT_CHORD_M = 0.2
#: The half chords (m) `plan_at_pivot` tries in turn until the reference point's path is free for the
#: footprint at the heading the robot holds on it (a wide chord smooths the most but cuts a sharp turn).
PIVOT_CHORDS_M = (PIVOT_CHORD_M, 0.1, 0.05, 0.025)
#: The radius of the unicycle arcs (in levers |x_ICR|) of a pivot plan made again because its reference
#: path met the map: at 2 the body holds at most atan(1/2) ≈ 27° off the tangent on an arc.
PIVOT_ARC_FACTOR = 2.0
#: The kinematic planner's footprint clearance cost (`gerona.planning.kinematic_params.KinematicParams`'s
#: ``footprint_cost_weight``) in a pivot plan: the body swings about the pivot, which the cost layer read at
#: the point does not see. Measured on the Summit XL through a 0.8 m door
#: (tests/planning/test_footprint_clearance.py): the raw plan keeps 5.9 cm of footprint clearance at w_f 0
#: and at this weight alike, 7.0 cm at w_f 3 (the test's weight); the bench figures were measured at 1.0.
#: Off for the other robots: a car's corner-to-corner plan on the warehouse took 43 → 174 ms with it (its
#: heuristic misses the cost).
PIVOT_FOOTPRINT_COST_WEIGHT = 1.0
_CHECKERS: weakref.WeakKeyDictionary[OccupancyGrid, dict[tuple, FootprintChecker]] = (
    weakref.WeakKeyDictionary()
)


def footprint_checker(grid: OccupancyGrid, footprint: Any, unknown_is_occupied: bool) -> FootprintChecker:
    """The exact footprint checker of ``footprint`` on ``grid`` (no margin), cached per grid object."""
    per_grid = _CHECKERS.setdefault(grid, {})
    key = (np.asarray(footprint.vertices).tobytes(), unknown_is_occupied)
    if key not in per_grid:
        per_grid[key] = FootprintChecker(grid, footprint, unknown_is_occupied=unknown_is_occupied)
    return per_grid[key]


def plan_grid(request: PlanRequest) -> OccupancyGrid | None:
    """The grid a request's obstacles are on: its cost layer's (sensed obstacles marked) or its own."""
    layer = request.costmap
    grid = getattr(layer, "grid", None) if layer is not None else None
    return grid if isinstance(grid, OccupancyGrid) else request.grid


def held_heading_offsets(segment: Path, s_m: np.ndarray, pivot_x_m: float) -> np.ndarray:
    """The body's heading off the tangent (rad) at arc lengths ``s_m`` of ``segment`` for a robot whose
    pivot is ``pivot_x_m`` ahead of its reference point: asin(x·K) with K the preview curvature of
    `gerona.path.pivot` (module docstring; K = κ on a circle), with x = −pivot on a reversed segment (the
    body turned by π); |x·K| clamped at `HELD_SIN_MAX`."""
    if pivot_x_m == 0.0:
        return np.zeros(len(s_m))
    x = pivot_x_m if segment.forward else -pivot_x_m
    k_pre = preview_curvature(segment.s, segment.kappa, x)
    return held_offset(np.interp(s_m, segment.s, k_pre), x, HELD_SIN_MAX)


def first_collision_held(
    seq: PathSequence,
    checker: FootprintChecker,
    origin: Pose2D,
    pivot_x_m: float = 0.0,
    margin_m: float = 0.0,
) -> tuple[float, float] | None:
    """Where the footprint (grown by ``margin_m`` all round), posed along ``seq`` at the heading the robot
    holds there (the tangent plus :func:`held_heading_offsets`; every half map cell, each pose grown to
    cover the way to the next), first meets an obstacle: its (x, y) in m, or None. With ``pivot_x_m`` 0
    the tangent's heading, as `gerona.planning.footprint_check.first_collision`."""
    return first_collision(seq, checker, origin, lambda seg, s: held_heading_offsets(seg, s, pivot_x_m),
                           margin_m)  # fmt: skip


def to_pivot(pose: Pose2D, pivot_x_m: float) -> Pose2D:
    """The pose of the pivot point of a robot at ``pose`` (the same heading)."""
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    return Pose2D(pose.x + pivot_x_m * c, pose.y + pivot_x_m * s, pose.yaw, pose.frame)


def pivot_robot(robot: Any, pivot_x_m: float) -> Any:
    """``robot`` with its reference point moved to the pivot (the footprint seen from P)."""
    v = np.asarray(robot.footprint.vertices, dtype=float) - np.array([pivot_x_m, 0.0])
    return replace(robot, footprint=Footprint(v, kind=robot.footprint.kind))


def from_pivot_path(seq: PathSequence, pivot_x_m: float, chord_m: float = PIVOT_CHORD_M) -> PathSequence:
    """The reference point's path q(s) = P(s) − R(θ(s))(x_ICR, 0) of a pivot path ``seq`` (module doc);
    θ(s) the bearing of the chord P(s − d) → P(s + d), d = ``chord_m`` (a sample's own tangent carries
    the planner's sample noise, which the offset would scale into the path's curvature), q averaged over
    ±d of arc length."""
    return PathSequence([path for path, _ in reference_segments(seq, pivot_x_m, chord_m)])


def reference_segments(
    seq: PathSequence, pivot_x_m: float, chord_m: float = PIVOT_CHORD_M
) -> list[tuple[Path, Callable[[np.ndarray], np.ndarray]]]:
    """Per segment of the pivot path ``seq``: the reference point's path (`from_pivot_path`) and the body
    heading θ the plan carries along it, as a function of the reference path's arc length (rad, unwrapped;
    + π on a reversed segment: the body's heading, not the direction of travel)."""
    out = []
    for seg in seq:
        s = seg.s
        a, b = np.clip(s - chord_m, 0.0, seg.length), np.clip(s + chord_m, 0.0, seg.length)
        dx = np.interp(b, s, seg.x) - np.interp(a, s, seg.x)
        dy = np.interp(b, s, seg.y) - np.interp(a, s, seg.y)
        yaw = np.unwrap(np.arctan2(dy, dx) + (0.0 if seg.forward else math.pi))
        xy = _smoothed(seg.xy - pivot_x_m * np.column_stack((np.cos(yaw), np.sin(yaw))), s, chord_m)
        path = Path(xy, forward=seg.forward, frame=seg.frame)
        s_ref = np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))))
        out.append((path, _heading_along(s_ref, yaw)))
    return out


def _heading_along(s_ref: np.ndarray, yaw: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    return lambda s_m: np.interp(s_m, s_ref, yaw)


def first_collision_planned(
    segments: list[tuple[Path, Callable[[np.ndarray], np.ndarray]]],
    checker: FootprintChecker,
    origin: Pose2D,
    margin_m: float = 0.0,
) -> tuple[float, float] | None:
    """Where the footprint posed along the reference paths of ``segments`` (`reference_segments`) at the
    body heading the plan carries there (every half map cell, each pose grown to cover the way to the
    next) first meets an obstacle: its (x, y) in m, or None."""
    heading = {id(path): along for path, along in segments}
    seq = PathSequence([path for path, _ in segments])
    return first_collision(seq, checker, origin, margin_m=margin_m,
                           headings=lambda seg, s: heading[id(seg)](s))  # fmt: skip


def _smoothed(xy: np.ndarray, s: np.ndarray, half_m: float) -> np.ndarray:
    """``xy`` averaged over ±``half_m`` of arc length (the window shrunk near the ends, which stay)."""
    if len(xy) < 3:
        return xy
    cum = np.concatenate(([[0.0, 0.0]], np.cumsum(xy, axis=0)))
    half = np.minimum(half_m, np.minimum(s, s[-1] - s))
    lo = np.searchsorted(s, s - half - 1e-9, side="left")
    hi = np.searchsorted(s, s + half + 1e-9, side="right")
    return (cum[hi] - cum[lo]) / (hi - lo)[:, None]


def plan_at_pivot(planner: Any, request: PlanRequest, pivot_x_m: float) -> PlanResult:
    """``planner``'s plan for the pivot point of ``request.robot`` (module docstring): from the start's
    pivot to the goal's, the footprint seen from the pivot; the path returned is the reference point's.
    The kinematic planner plans it with the footprint clearance cost `PIVOT_FOOTPRINT_COST_WEIGHT` unless
    the request sets ``footprint_cost_weight``."""
    goal = request.goal
    if pivot_x_m == 0.0 or request.robot is None or not isinstance(goal, Pose2D):  # (a goal map: as it is)
        return planner.plan(request)
    opts = request.options
    if getattr(planner, "name", "") == "kinematic" and "footprint_cost_weight" not in opts:
        opts = {**opts, "footprint_cost_weight": PIVOT_FOOTPRINT_COST_WEIGHT}
    req = replace(
        request,
        start=to_pivot(request.start, pivot_x_m),
        goal=to_pivot(goal, pivot_x_m),
        robot=pivot_robot(request.robot, pivot_x_m),
        options=opts,
    )
    t0 = time.perf_counter()
    res = planner.plan(req)
    if not res.ok or res.path is None:
        return res
    res.diagnostics["pivot_x_m"] = pivot_x_m
    grid = plan_grid(request)
    if grid is None:
        return replace(res, path=from_pivot_path(res.path, pivot_x_m))
    # The pivot path is free for the body at P's heading; the reference point's path the robot follows is
    # smoothed and the robot holds the heading of its own geometry on it (the preview curvature's
    # asin(x·K), linear in the lever), which can cut a sharp turn in a narrow place: it is checked for the
    # footprint, made with a shorter chord where it meets the map, and else planned again with the
    # unicycle arcs at least `PIVOT_ARC_FACTOR` levers wide (sharper turns become turns on the spot).
    unknown = bool(request.options.get("unknown_is_occupied", getattr(planner.params, "unknown_is_occupied",
                                                                      True)))  # fmt: skip
    checker = footprint_checker(grid, request.robot.footprint, unknown)
    hit = _free_reference_path(res, pivot_x_m, checker, grid)
    if not isinstance(hit, PlanResult) and getattr(planner, "name", "") == "kinematic" and (
        "unicycle_radius_m" not in req.options
    ):
        left = request.time_budget_s - (time.perf_counter() - t0)
        wide = {**req.options, "unicycle_radius_m": PIVOT_ARC_FACTOR * abs(pivot_x_m)}
        again = planner.plan(replace(req, options=wide, time_budget_s=max(0.0, left))) if left > 0 else None
        if again is not None and again.ok and again.path is not None:
            again.diagnostics["pivot_x_m"] = pivot_x_m
            again.diagnostics["pivot_arc_radius_m"] = wide["unicycle_radius_m"]
            second = _free_reference_path(again, pivot_x_m, checker, grid)
            if isinstance(second, PlanResult):
                return second
    if isinstance(hit, PlanResult):
        return hit
    return PlanResult(
        PlanStatus.NO_PATH_FOUND,
        reason=f"the path of the reference point (the pivot's path moved by {pivot_x_m:g} m) meets an "
        f"obstacle with the footprint at ({hit[0]:.2f}, {hit[1]:.2f})",
        time_s=time.perf_counter() - t0,
        planner=res.planner,
        diagnostics={**res.diagnostics, "pivot_collision_at": list(hit)},
    )


def _free_reference_path(
    res: PlanResult, pivot_x_m: float, checker: FootprintChecker, grid: OccupancyGrid
) -> PlanResult | tuple[float, float]:
    """``res`` with its pivot path moved to the reference point with the first chord of `PIVOT_CHORDS_M`
    whose path is free for the footprint at the body headings the plan carries (the chord's bearing: the
    search checked the footprint at P's own headings, so only the chord's smoothing is checked here; a
    heading estimated from the reference path's curvature disagrees with the plan's in turns on the spot
    and sharp turns), or where the last one first meets the map."""
    assert res.path is not None
    hit: tuple[float, float] = (math.nan, math.nan)
    for chord in PIVOT_CHORDS_M:
        segments = reference_segments(res.path, pivot_x_m, chord)
        found = first_collision_planned(segments, checker, grid.origin)
        if found is None:
            res.diagnostics["pivot_chord_m"] = chord
            return replace(res, path=PathSequence([path for path, _ in segments]))
        hit = found
    return hit


def with_footprint(
    result: PlanResult,
    request: PlanRequest,
    *,
    unknown_is_occupied: bool = True,
    margins_m: tuple[float, ...] = FALLBACK_MARGINS_M,
    pivot_x_m: float = 0.0,
    expansions: int | None = None,
) -> PlanResult:
    """``result`` if its path is free for ``request.robot``'s footprint posed along it (at the heading a
    robot with its pivot ``pivot_x_m`` ahead holds), else the kinematic planner's plan for the footprint
    (module doc). Results without a path, and requests without a robot or a grid, pass through
    unchanged."""
    robot, grid = request.robot, plan_grid(request)
    fp = getattr(robot, "footprint", None)
    if not result.ok or result.path is None or fp is None or grid is None:
        return result
    t0 = time.perf_counter()
    checker = footprint_checker(grid, fp, unknown_is_occupied)
    hit = first_collision_held(result.path, checker, grid.origin, pivot_x_m, KEEP_MARGIN_M)
    if hit is None:
        result.diagnostics["footprint"] = {"status": "free", "time_s": time.perf_counter() - t0}
        return result
    # free without the margin: the plan to keep if no plan with more room is found (in a share of the budget)
    tight = first_collision_held(result.path, checker, grid.origin, pivot_x_m) is None
    keep = KEEP_MARGIN_M if tight else 0.0
    if result.planner == "grid":  # a disc round the whole footprint: free at any heading, turns included
        wide = _grid_circumscribed(request, checker.rho_max)
        if wide is not None and wide.ok and wide.path is not None:
            again = first_collision_held(wide.path, checker, grid.origin, pivot_x_m, keep)
            if again is None:
                wide.diagnostics["footprint"] = {
                    "status": "replanned",
                    "first_plan": result.planner,
                    "first_collision_at": list(hit),
                    "lethal_radius_m": checker.rho_max,
                    "time_s": time.perf_counter() - t0,
                }
                return wide
    budget_s = max(0.0, request.time_budget_s - result.time_s)
    deadline = t0 + (ROOM_BUDGET_SHARE * budget_s if tight else budget_s)
    if expansions is not None:  # a budget of expansions, not of time: the same plan at any machine load
        deadline = t0 + GUARD_S
        expansions = max(1, round(ROOM_BUDGET_SHARE * expansions)) if tight else expansions
    where = f"({hit[0]:.2f}, {hit[1]:.2f})"
    if tight:
        margins_m = tuple(m for m in margins_m if m >= KEEP_MARGIN_M)
    out, margin, tried = _kinematic_for_footprint(
        request, grid, margins_m, pivot_x_m, deadline, unknown_is_occupied, expansions, guide=not tight
    )
    if out is not None:
        out.diagnostics["footprint"] = {
            "status": "replanned",
            "first_plan": result.planner,
            "first_collision_at": list(hit),
            "collision_margin_m": margin,
            "time_s": time.perf_counter() - t0,
        }
        return out
    if tight:
        result.diagnostics["footprint"] = {
            "status": "tight",
            "within_margin_at": list(hit),
            "margin_m": KEEP_MARGIN_M,
            "tried": tried,
            "time_s": time.perf_counter() - t0,
        }
        return result
    why = (
        f"the {result.planner} plan's footprint meets an obstacle at {where}, and the kinematic planner "
        f"found no path for the footprint ({'; '.join(tried) or 'no time left'})"
    )
    diag = {"footprint": {"status": "no_path", "first_collision_at": list(hit), "tried": tried}}
    return PlanResult(
        PlanStatus.NO_PATH_FOUND,
        reason=why,
        time_s=result.time_s + (time.perf_counter() - t0),
        planner=result.planner,
        diagnostics=diag,
    )


def _kinematic_for_footprint(
    request: PlanRequest,
    grid: Any,
    margins_m: tuple[float, ...],
    pivot_x_m: float,
    deadline: float,
    unknown_is_occupied: bool,
    expansions: int | None = None,
    guide: bool = True,
) -> tuple[PlanResult | None, float, list[str]]:
    """(plan, margin, tries): the kinematic planner's plan for the footprint with the first of ``margins_m``
    that gives one before ``deadline`` (`time.perf_counter`; the time left shared among the margins still
    to try) and that margin, else (None, nan); and what each try gave. ``expansions``: instead of a time
    budget, each try's search expansions (`EARLY_MARGIN_SHARE` of them for every margin but the last, the
    footprint's own), so that the outcome does not depend on the machine's load; where the last margin's
    search ran out of them (and ``guide``), one more search at that margin with ``pose_heuristic``
    (module doc)."""
    from gerona.planning import make_planner

    planner = make_planner("kinematic")
    opts = {k: v for k, v in request.options.items() if k in _SHARED}
    opts["unknown_is_occupied"] = unknown_is_occupied
    tried: list[str] = []
    out: PlanResult | None = None
    o: dict[str, Any] = opts
    for k, margin in enumerate(margins_m):
        left = deadline - time.perf_counter()
        if left <= 0:
            break
        budget = left / (len(margins_m) - k) if k < len(margins_m) - 1 else left
        o = {**opts, "collision_margin_m": margin}
        if expansions is not None:
            last = k == len(margins_m) - 1
            o["max_expansions"] = expansions if last else max(1, round(EARLY_MARGIN_SHARE * expansions))
        req = replace(request, grid=grid, options=o, time_budget_s=budget)
        out = plan_at_pivot(planner, req, pivot_x_m)  # its motions the robot's own (module docstring)
        tried.append(f"margin {margin:g} m: {out.status.value} ({out.reason})")
        if out.ok and out.path is not None:
            return out, margin, tried
    spent = out is not None and expansions is not None and (out.expansions or 0) > expansions
    if guide and spent:  # the last margin ran out of expansions: once more, guided by the free poses
        o = {**o, "pose_heuristic": True}
        req = replace(request, grid=grid, options=o, time_budget_s=GUARD_S)
        out = plan_at_pivot(planner, req, pivot_x_m)
        tried.append(f"margin {margins_m[-1]:g} m, free poses guiding: {out.status.value} ({out.reason})")
        if out.ok and out.path is not None:
            return out, margins_m[-1], tried
    return None, math.nan, tried


def _grid_circumscribed(request: PlanRequest, radius_m: float) -> PlanResult | None:
    """The grid planner's plan with its lethal zone at ``radius_m`` (the footprint's circumscribed radius
    about the reference point) instead of the inscribed radius; None where that is no larger."""
    from gerona.planning import make_planner
    from gerona.planning.grid_astar import GridPlanner
    from gerona.planning.inflation import InflationParams

    planner = make_planner("grid")
    assert isinstance(planner, GridPlanner), "the grid planner"
    layer = planner.cost_layer(request)
    p = layer.params
    if radius_m <= p.inscribed_radius_m + 1e-9:
        return None
    extra = (p.radius_m - p.inscribed_radius_m) if p.inflation_radius_m is not None else 1.0
    wide = InflationParams(radius_m, radius_m + extra, p.cost_scaling_factor, p.unknown, p.threshold,
                           p.update_margin_m)  # fmt: skip
    return planner.plan(replace(request, costmap=layer.with_params(wide)))


__all__ = [
    "FALLBACK_MARGINS_M",
    "first_collision_held",
    "first_collision_planned",
    "footprint_checker",
    "from_pivot_path",
    "held_heading_offsets",
    "pivot_robot",
    "plan_at_pivot",
    "plan_grid",
    "reference_segments",
    "to_pivot",
    "with_footprint",
]
