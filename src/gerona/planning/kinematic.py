"""The kinematic planner ``kinematic``: Hybrid A* for a car (Ackermann, bicycle model, rear-axle reference).

The original (reference spec §10.2, ``path_planner_node`` + cslibs_path_planning) searched a steering
lattice of 0.40 m steps over cells × 32 heading bins × direction with an L2 heuristic, costs in metres
multiplied by ``penalty/backward`` 2.5 on reverse steps and ``penalty/turn`` 4.0 on the step that changes
direction, an over-search distance and a goal test within distance and angle thresholds. This planner
keeps that cost model and state binning and adds what Hybrid A* (Dolgov, Thrun, Montemerlo & Diebel 2010,
IJRR 29(5)) adds:

* continuous poses, binned into ``cell_m`` cells × ``heading_bins`` × direction (one node per bin);
  successors by driving one exact circular arc of ``step_m`` at ``steer_samples`` steering angles in
  [−max_steer, +max_steer] (κ = tan δ / wheelbase), forward and, if ``request.allow_reverse``, backward;
* the heuristic max(obstacle-aware 2-D distance field, non-holonomic bound from Reeds–Shepp / Dubins
  lengths) (:mod:`gerona.planning.heuristics`), the latter evaluated lazily (only for nodes that reach the
  top of the open list), weighted by ``heuristic_weight`` (default 1.6: bounded sub-optimality for speed);
* analytic expansion: a collision-checked Reeds–Shepp (Dubins when reverse is not allowed) shot to the
  exact goal pose from nodes within ``shot_distance_m`` (:mod:`gerona.planning.reeds_shepp`); a shot's
  solution enters the open list under f = cost / ``heuristic_weight`` and is taken when it comes to the
  top — usually at once, later if a node near the goal promises a clearly cheaper way (w² bound);
* conservative box-footprint collision checks of every motion (:mod:`gerona.planning.footprint_check`):
  sample poses are grown to cover the area swept between them, so a returned path never touches an
  occupied (or unknown, by default) cell.

The search never raises: INVALID_START / INVALID_GOAL (footprint in collision or outside the grid, goal
map unusable), NO_PATH_FOUND (open list exhausted, goal unreachable even for a point, ``max_expansions``),
TIMEOUT (``request.time_budget_s``; the best candidate so far is returned as a success if there is one).
The path is a `PathSequence` split at cusps, in the grid's frame, poses every ``path_step_m`` with the car
heading; optionally post-processed (``smooth``) only where that keeps it valid.

The settings are :class:`~gerona.planning.kinematic_params.KinematicParams` (re-exported here), the
search itself is :mod:`gerona.planning.hybrid_astar`; this module prepares a request and shapes the path.
"""

from __future__ import annotations

import math
import time
import weakref
from dataclasses import fields
from typing import Any, ClassVar

import numpy as np

from gerona.control.base import make_params
from gerona.errors import ConfigError
from gerona.geometry import Pose2D, wrap_angle
from gerona.path import Path, PathSequence
from gerona.planning import reeds_shepp as rs
from gerona.planning.base import GoalMap, Planner, PlanRequest, PlanResult, PlanStatus, register_planner
from gerona.planning.footprint_check import FootprintChecker
from gerona.planning.grid import OccupancyGrid
from gerona.planning.heuristics import goal_distance_field, heuristic_free_mask, pool_any
from gerona.planning.hybrid_astar import Samples, _HybridAStar
from gerona.planning.kinematic_params import KinematicParams

#: Curvature tolerance used to accept a post-processed path (fraction of 1/R_min).
_SMOOTH_KAPPA_TOL = 0.05
#: Data derived from a grid (distance field, heuristic free space), shared by all planner instances and
#: requests on the same grid object (grids are immutable); entries go when the grid is collected.
_GRID_CACHE: weakref.WeakKeyDictionary[OccupancyGrid, dict[tuple, Any]] = weakref.WeakKeyDictionary()


def _postprocess_available() -> bool:
    try:
        from gerona.planning import postprocess
    except ImportError:
        return False
    return hasattr(postprocess, "postprocess_sequence")


@register_planner
class KinematicPlanner(Planner):
    """Hybrid A* for car-like robots (see the module doc). ``request.robot`` supplies ``wheelbase_m``,
    ``limits.max_steer_rad`` and the footprint (None: the ``ackermann`` preset)."""

    name: ClassVar[str] = "kinematic"
    Params: ClassVar[type] = KinematicParams

    def _effective_params(self, request: PlanRequest) -> KinematicParams:
        if not request.options:
            return self.params
        base = {f.name: getattr(self.params, f.name) for f in fields(KinematicParams)}
        unknown = sorted(set(request.options) - set(base))
        if unknown:
            raise ConfigError(f"unknown kinematic planner option(s) {unknown}; valid: {sorted(base)}")
        return make_params(KinematicParams, {**base, **request.options})

    @staticmethod
    def _prepared(grid: OccupancyGrid, robot: Any, p: KinematicParams, cell_m: float) -> tuple:
        """(checker, heuristic free mask, its factor, cache hit), cached per grid object."""
        per_grid = _GRID_CACHE.setdefault(grid, {})
        key = (np.asarray(robot.footprint.vertices).tobytes(), p.collision_margin_m, p.unknown_is_occupied)
        hit = key in per_grid
        if not hit:
            per_grid[key] = FootprintChecker(
                grid,
                robot.footprint,
                margin_m=p.collision_margin_m,
                unknown_is_occupied=p.unknown_is_occupied,
            )
        checker = per_grid[key]
        # heuristic cells of about half a bin, but no wider than the obstacle band the inscribed radius
        # adds round every blocked cell (/√2), so that even a one-cell wall stays closed to the 2-D field
        band = (checker.r_inscribed - math.sqrt(2.0) * checker.clear_res) / math.sqrt(2.0)
        factor = max(1, min(round(0.5 * cell_m / checker.clear_res), math.floor(band / checker.clear_res)))
        if (key, factor) not in per_grid:
            k = round(checker.clear_res / checker.res)
            per_grid[(key, factor)] = heuristic_free_mask(
                checker.dist_m, checker.clear_res, checker.r_inscribed, factor, checker.blocked, k
            )
        return checker, per_grid[(key, factor)], factor, hit

    def plan(self, request: PlanRequest) -> PlanResult:
        """Plan a path for the car; never raises for an unreachable goal (see the module doc).

        Raises:
            ConfigError: unknown or invalid options, no grid, or an unusable robot model.
        """
        t0 = time.perf_counter()
        p = self._effective_params(request)
        grid = request.grid
        if not isinstance(grid, OccupancyGrid):
            raise ConfigError(
                f"kinematic planner: request.grid must be an OccupancyGrid, got {type(grid).__name__}"
            )
        robot, diag = request.robot, {}
        if robot is None:
            from gerona.robots.presets import get_preset

            robot, diag["robot"] = get_preset("ackermann"), "ackermann preset (request.robot was None)"
        try:
            wheelbase, max_steer = float(robot.wheelbase_m), float(robot.limits.max_steer_rad)
        except AttributeError as exc:
            raise ConfigError(
                f"kinematic planner: request.robot lacks wheelbase_m / limits.max_steer_rad: {exc}"
            ) from None
        if not 0 < max_steer < 0.5 * math.pi:
            raise ConfigError(f"kinematic planner: robot max_steer_rad must be in (0, π/2), got {max_steer}")
        r_min, res = wheelbase / math.tan(max_steer), grid.resolution
        step, cell = _lattice(p, res, r_min)
        checker, free_h, h_factor, cached = self._prepared(grid, robot, p, cell)
        h_res = h_factor * checker.clear_res
        shot_dist = p.shot_distance_m if p.shot_distance_m is not None else max(10.0 * r_min, 20.0 * step)
        diag.update(
            step_m=step, cell_m=cell, heading_bins=p.heading_bins, steer_samples=p.steer_samples,
            turning_radius_m=r_min, heuristic_cell_m=h_res, clearance_cell_m=checker.clear_res,
            collision_step_m=p.collision_step_m or max(0.5 * res, 0.1 * min(2 * checker.hl, 2 * checker.hw)),
            shot_distance_m=shot_dist, grid_cache_hit=cached,
        )  # fmt: skip

        def result(status: PlanStatus, reason: str, **kw: Any) -> PlanResult:
            diag["time_total_s"] = time.perf_counter() - t0
            return PlanResult(status, reason=reason, time_s=diag["time_total_s"], planner=self.name,
                              diagnostics=diag, **kw)  # fmt: skip

        o = grid.origin
        start = (*o.to_local(request.start.x, request.start.y), wrap_angle(request.start.yaw - o.yaw))
        if not checker.pose_free_exact(*start):
            why = f"start pose {request.start.as_tuple()} puts the footprint into an obstacle or off the grid"
            return result(PlanStatus.INVALID_START, why)
        goal_pose, goal_values = None, None
        if isinstance(request.goal, GoalMap):
            goal_values, why = _goal_cells(request.goal, grid, checker, start)
            if goal_values is None:
                return result(PlanStatus.INVALID_GOAL, why)
            fine = round(checker.clear_res / res) * h_factor
            src = pool_any(np.isfinite(goal_values), fine, free_h.shape)
        else:
            g = request.goal
            goal_pose = (*o.to_local(g.x, g.y), wrap_angle(g.yaw - o.yaw))
            if not checker.pose_free_exact(*goal_pose):
                why = f"goal pose {g.as_tuple()} puts the footprint into an obstacle or off the grid"
                return result(PlanStatus.INVALID_GOAL, why)
            src = np.zeros(free_h.shape, dtype=bool)
            src[_cell(src, h_res, goal_pose)] = True
        t1 = time.perf_counter()
        h_field = goal_distance_field(free_h, h_res, src)
        diag["time_prepare_s"], diag["time_heuristic_s"] = t1 - t0, time.perf_counter() - t1
        if not math.isfinite(h_field[_cell(h_field, h_res, start)]):
            why = "the goal cannot be reached even by a disc of the footprint's inscribed radius (2-D field)"
            return result(PlanStatus.NO_PATH_FOUND, why)
        search = _HybridAStar(
            p, checker, start, goal_pose, request, wheelbase_m=wheelbase, max_steer_rad=max_steer,
            step_m=step, cell_m=cell, coll_step_m=diag["collision_step_m"], shot_distance_m=shot_dist,
            h_field=h_field, h_res_m=h_res, goal_values=goal_values, deadline=t0 + request.time_budget_s,
        )  # fmt: skip
        out = search.run()
        diag.update(out.diagnostics)
        if out.samples is None:
            return result(out.status, out.reason, expansions=out.expansions)
        seq = _to_sequence(out.samples, o, grid.frame)
        if seq is None:
            why = out.reason + " (the start already meets the goal: no motion, no path)"
            return result(PlanStatus.SUCCESS, why, expansions=out.expansions, cost=out.cost)
        if p.smooth if p.smooth is not None else _postprocess_available():
            seq = _smoothed(
                seq, grid, checker, r_min, max(step, 2.0), diag, unknown_is_occupied=p.unknown_is_occupied
            )
        diag["cusps"] = len(seq) - 1
        return result(PlanStatus.SUCCESS, out.reason, path=seq, expansions=out.expansions, cost=out.cost)


def _cell(a: np.ndarray, res: float, pose: tuple) -> tuple[int, int]:
    """(row, column) of the cell of size ``res`` of array ``a`` holding ``pose``'s point (clipped)."""
    return min(int(pose[1] / res), a.shape[0] - 1), min(int(pose[0] / res), a.shape[1] - 1)


def _goal_cells(gm: GoalMap, grid: OccupancyGrid, checker: FootprintChecker, start: tuple) -> tuple:
    """(values where a cell is a goal, −inf elsewhere; or None) and the reason when there is none."""
    vals = np.asarray(gm.values, dtype=float)
    if vals.shape != grid.data.shape:
        return None, f"goal map shape {vals.shape} differs from the grid's {grid.data.shape}"
    if gm.prefer not in ("nearest", "value"):
        return None, f"goal map prefer must be 'nearest' or 'value', got {gm.prefer!r}"
    cells = (vals >= gm.min_value) & ~checker.blocked
    if gm.min_dist_m > 0:
        jy, ix = np.mgrid[0 : grid.height, 0 : grid.width]
        res = grid.resolution
        cells &= np.hypot((ix + 0.5) * res - start[0], (jy + 0.5) * res - start[1]) >= gm.min_dist_m
    if not cells.any():
        return (
            None,
            f"goal map has no free cell with value ≥ {gm.min_value} at ≥ {gm.min_dist_m} m from the start",
        )
    return np.where(cells, vals, -np.inf), ""


def _smoothed(seq: PathSequence, grid: OccupancyGrid, checker: FootprintChecker, r_min: float, taper_m: float,
              diag: dict[str, Any], *, unknown_is_occupied: bool) -> PathSequence:  # fmt: skip
    """The post-processed path (:func:`gerona.planning.postprocess.postprocess_sequence`), blended back
    into the exact one over ``taper_m`` at each segment end (the smoother holds the end points but leaves
    a kink next to them), if every pose keeps the footprint free and the polyline curvature stays
    ≤ (1 + 5 %)/R_min; else ``seq``. The outcome is in ``diagnostics["smoothing"]``."""
    try:
        from gerona.planning.postprocess import postprocess_sequence

        smooth = postprocess_sequence(seq, grid, unknown_is_occupied=unknown_is_occupied)
    except Exception as exc:  # a failing post-processor must not fail the plan
        diag["smoothing"] = f"skipped: post-processing raised {type(exc).__name__}: {exc}"
        return seq
    o, out = grid.origin, []
    for raw, sm in zip(seq, smooth, strict=True):
        xy = np.asarray(sm.xy)
        if len(xy) == raw.n:
            s_arc = np.asarray(raw.s)
            t = np.clip(np.minimum(s_arc, s_arc[-1] - s_arc) / taper_m, 0.0, 1.0)
            xy = np.asarray(raw.xy) + (t * t * (3.0 - 2.0 * t))[:, None] * (xy - np.asarray(raw.xy))
        if len(xy) >= 3 and float(rs.polyline_curvature(xy).max()) > (1.0 + _SMOOTH_KAPPA_TOL) / r_min:
            diag["smoothing"] = "rejected: the smoothed path exceeds the curvature limit"
            return seq
        seg = Path(xy, forward=raw.forward, frame=raw.frame)
        c, s = math.cos(o.yaw), math.sin(o.yaw)
        d = np.asarray(seg.xy) - (o.x, o.y)
        local = np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])
        gap = float(np.diff(np.asarray(seg.s)).max())
        if not checker.poses_free(local[:, 0], local[:, 1], seg.yaw_along() - o.yaw,
                                  0.5 * gap * (1.0 + checker.rho_max / r_min)):  # fmt: skip
            diag["smoothing"] = "rejected: a smoothed pose puts the footprint into an obstacle"
            return seq
        out.append(seg)
    diag["smoothing"] = "applied"
    return PathSequence(out)


def _lattice(p: KinematicParams, res: float, r_min: float) -> tuple[float, float]:
    """(step_m, cell_m) from the options and the map resolution (see `KinematicParams`).

    Raises:
        ConfigError: a motion at full steering would not leave its cell (chord < cell·√2): the search
            would prune its own successors.
    """
    step = p.step_m
    if step is None:
        step = min(2.0, max(1.5 * res, 0.35 * r_min))
        if p.cell_m is not None:
            step = max(step, 1.5 * p.cell_m)
    cell = p.cell_m if p.cell_m is not None else max(res, step / 1.5)
    a = step / r_min
    chord = 2.0 * r_min * abs(math.sin(0.5 * a)) if a < math.pi else 0.0
    if chord < math.sqrt(2.0) * cell * (1.0 - 1e-9):
        raise ConfigError(
            f"kinematic planner: step_m {step:.3f} m (chord {chord:.3f} m at full steering) must exceed "
            f"cell_m·√2 = {math.sqrt(2.0) * cell:.3f} m so that every motion leaves its cell"
        )
    return step, cell


def _to_sequence(samples: Samples, origin: Pose2D, frame: str) -> PathSequence | None:
    """Local-frame samples (x, y, yaw, direction into the sample) → a `PathSequence` in the grid's frame,
    split at cusps (near-duplicate samples dropped); None if the samples do not move."""
    xs, ys, _, dirs = samples
    kx, ky, kd = [xs[0]], [ys[0]], [dirs[0]]
    for x, y, d in zip(xs[1:], ys[1:], dirs[1:], strict=True):
        if math.hypot(x - kx[-1], y - ky[-1]) > 1e-6:
            kx.append(x)
            ky.append(y)
            kd.append(d)
    if len(kx) < 2:
        return None
    c, s = math.cos(origin.yaw), math.sin(origin.yaw)
    lx, ly = np.asarray(kx), np.asarray(ky)
    pts = np.column_stack([origin.x + c * lx - s * ly, origin.y + s * lx + c * ly])
    segments, first = [], 0
    for k in range(1, len(kx)):
        if k == len(kx) - 1 or kd[k + 1] != kd[k]:
            segments.append(Path(pts[first : k + 1], forward=kd[k] > 0, frame=frame))
            first = k
    return PathSequence(segments)


__all__ = ["KinematicParams", "KinematicPlanner"]
