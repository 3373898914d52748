"""The kinematic planner ``kinematic``: Hybrid A* with a motion model per kinematics, on the cost layer.

The original (original-framework §10.2, ``path_planner_node`` + cslibs_path_planning) searched a steering
lattice of 0.40 m steps over cells × 32 heading bins × direction with an L2 heuristic, costs in metres
multiplied by ``penalty/backward`` 2.5 on reverse steps and ``penalty/turn`` 4.0 on the step that changes
direction, an over-search distance and a goal test within distance and angle thresholds. This planner
keeps that cost model and state binning and adds what Hybrid A* (Dolgov, Thrun, Montemerlo & Diebel 2010,
IJRR 29(5)) adds:

* continuous poses, binned into ``cell_m`` cells × ``heading_bins`` × direction (one node per bin);
  successors from the robot's motion model (:mod:`gerona.planning.motion_models`): for Ackermann and
  bi-steer robots exact circular arcs of ``step_m`` at ``steer_samples`` steering angles, forward and, if
  ``request.allow_reverse``, backward (Reeds–Shepp); for differential, skid-steered and omni robots
  straight steps, arcs of small radius and turns on the spot (penalised), no car-like zig-zag;
* the cost layer (:mod:`gerona.planning.inflation`): a motion costs length × (1 + w·cost), so plans keep
  away from obstacles where the map allows, and the footprint's clearance (`footprint_clearance`);
* the heuristic max(obstacle-aware 2-D field of the cost, non-holonomic bound from Reeds–Shepp / Dubins
  lengths for cars) (:mod:`gerona.planning.heuristics`), the latter evaluated lazily (only for nodes that
  reach the top of the open list), weighted by ``heuristic_weight`` (default 1.6: bounded sub-optimality);
  with ``pose_heuristic``, for a unicycle, also the cost to the goal over the footprint's free poses
  (:mod:`gerona.planning.pose_field`, a guide, not a bound);
* analytic expansion: a collision-checked Reeds–Shepp (Dubins when reverse is not allowed; "turn, straight,
  turn" for a unicycle) shot to the exact goal pose from nodes within ``shot_distance_m``; a shot's
  solution enters the open list under f = cost / ``heuristic_weight`` and is taken when it comes to the
  top — usually at once, later if a node near the goal promises a clearly cheaper way (w² bound);
* conservative box-footprint collision checks of every motion (:mod:`gerona.planning.footprint_check`):
  sample poses are grown to cover the area swept between them, so a returned path never touches an
  occupied (or unknown, by default) cell.

The search never raises: INVALID_START / INVALID_GOAL (footprint in collision or outside the grid, goal
map unusable), NO_PATH_FOUND (open list exhausted, goal unreachable even for a point, ``max_expansions``),
TIMEOUT (``request.time_budget_s``; the best candidate so far is returned as a success if there is one).
The raw path is split at cusps and at turns on the spot, in the grid's frame, and post-processed into a
drivable one (:mod:`gerona.planning.smoother`; checked against the footprint, free and as clear as the raw
plan, the raw path kept where that fails); ``diagnostics["metrics"]`` holds its figures.

The settings are :class:`~gerona.planning.kinematic_params.KinematicParams` (re-exported here), the
search itself is :mod:`gerona.planning.hybrid_astar`; this module prepares a request and shapes the path.
"""

from __future__ import annotations

import math
import time
import weakref
from array import array
from collections import OrderedDict
from dataclasses import dataclass, fields
from typing import Any, ClassVar

import numpy as np
from scipy import ndimage

from gerona.core import PlanStatus, make_params
from gerona.errors import ConfigError
from gerona.geometry import Pose2D, wrap_angle
from gerona.path import Path, PathSequence
from gerona.planning import footprint_clearance, kinematic_field
from gerona.planning.base import GoalMap, Planner, PlanRequest, PlanResult, register_planner
from gerona.planning.cost_options import (
    centre_clearance_m,
    clearance_target_m,
    layer_summary,
    request_grid,
    request_layer,
    robot_radii,
)
from gerona.planning.footprint_check import FootprintChecker, world_poses_free
from gerona.planning.grid import OccupancyGrid
from gerona.planning.heuristics import (
    coarse_graph,
    distance_graph,
    goal_distance_field,
    heuristic_fine_mask,
    pool_any,
    pool_min,
)
from gerona.planning.hybrid_astar import Samples, _HybridAStar
from gerona.planning.inflation import InflationLayer
from gerona.planning.kinematic_field import FixedField, LazyGoalField
from gerona.planning.kinematic_params import KinematicParams
from gerona.planning.metrics import plan_metrics
from gerona.planning.motion_models import car_primitives, unicycle_primitives
from gerona.planning.pose_field import PoseField, free_voxels
from gerona.planning.smoother import SmootherParams, SmoothingTask, drivable_sequence

#: The 2-D heuristic field is settled at most where g + octile to the start ≤ α·d(start) + β (m), a lower
#: bound beyond (`LazyGoalField`).
FIELD_REACH = (1.5, 5.0)
#: Heuristic fields kept per grid for replans to the same goal (the latest ones; each ≈ 44 bytes per cell).
FIELD_CACHE = 4
#: Data derived from a grid (distance field, heuristic free space and graph, cost arrays), shared by all
#: planner instances and requests on the same grid object (grids are immutable); entries go with the grid.
_GRID_CACHE: weakref.WeakKeyDictionary[OccupancyGrid, dict[tuple, Any]] = weakref.WeakKeyDictionary()


@register_planner
class KinematicPlanner(Planner):
    """Hybrid A* with a motion model per kinematics (see the module doc). ``request.robot`` supplies the
    kinematics, ``wheelbase_m``, ``limits.max_steer_rad`` (car-like) and the footprint (None: the
    ``ackermann`` preset)."""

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
    def _prepared(
        grid: OccupancyGrid, robot: Any, p: KinematicParams, cell_m: float, layer: InflationLayer
    ) -> tuple:
        """(checker, heuristic free mask, its factor, its cost graph, cache hit), cached per grid object."""
        per_grid = _GRID_CACHE.setdefault(grid, {})
        key = (np.asarray(robot.footprint.vertices).tobytes(), p.collision_margin_m, p.unknown_is_occupied)
        hit = key in per_grid
        if not hit:
            lethal_unknown = layer.params.unknown == "lethal"
            same_rule = lethal_unknown == p.unknown_is_occupied and layer.params.threshold == 50
            dist = np.minimum(layer.dist_m, layer.exact_up_to_m) if same_rule else None
            per_grid[key] = FootprintChecker(
                grid,
                robot.footprint,
                margin_m=p.collision_margin_m,
                unknown_is_occupied=p.unknown_is_occupied,
                distance_m=dist,
            )
        checker = per_grid[key]
        # heuristic cells of about half a bin; cells wider than the obstacle band the inscribed radius adds
        # round every blocked cell (/√2) would open one-cell walls to a pooled field, so then (up to 2 × 2
        # map cells) the graph joins two cells only where their map cells touch (`coarse_graph`)
        band = (checker.r_inscribed - math.sqrt(2.0) * checker.clear_res) / math.sqrt(2.0)
        want = max(1, round(max(0.5 * cell_m, 0.1) / checker.clear_res))
        factor = max(1, min(want, math.floor(band / checker.clear_res)))
        k = round(checker.clear_res / checker.res)
        joined = k == 1 and factor < min(want, 2)
        if joined:
            factor = min(want, 2)
        if (key, "fits") not in per_grid:
            per_grid[(key, "fits")] = _fit_cells(grid, robot, p, checker)
        fits = per_grid[(key, "fits")]
        if (key, factor) not in per_grid:
            fine = heuristic_fine_mask(
                checker.dist_m, checker.clear_res, checker.r_inscribed, checker.blocked, k
            )
            f = k * factor
            shape = (-(-checker.height // f), -(-checker.width // f))
            per_grid[(key, factor)] = pool_any(fine & fits, f, shape)
        free_h = per_grid[(key, factor)]
        weight = p.cost_weight if p.cost_layer else 0.0
        gkey = (key, factor, "graph", layer.params, weight)
        if gkey not in per_grid:
            cost = None
            if weight > 0:  # the smallest cost of each heuristic cell's map cells keeps the bound a bound
                cost = pool_min(np.asarray(layer.cost), k * factor, free_h.shape)
            if joined:
                fine = heuristic_fine_mask(
                    checker.dist_m, checker.clear_res, checker.r_inscribed, checker.blocked, 1
                )
                per_grid[gkey] = coarse_graph(fine & fits, factor, checker.clear_res, cost, weight)
            else:
                per_grid[gkey] = distance_graph(free_h, factor * checker.clear_res, cost, weight)
        return checker, free_h, factor, per_grid[gkey], hit

    @staticmethod
    def _goal_field(
        grid: OccupancyGrid, free_h: np.ndarray, h_res: float, src: np.ndarray, graph: Any,
        start: tuple[int, int], goal_pose: tuple | None,
    ) -> LazyGoalField | FixedField:  # fmt: skip
        """The 2-D heuristic field to ``src``: for a goal pose settled lazily towards the start
        (`LazyGoalField`, at most to the bound of :data:`FIELD_REACH`), and kept for later plans to the same
        goal cell (the :data:`FIELD_CACHE` latest goals), which settle on from what earlier plans settled,
        towards their own start; a goal map's in full."""
        if goal_pose is None:  # a goal map needs all of it
            return FixedField(goal_distance_field(free_h, h_res, src, graph))
        per_grid = _GRID_CACHE.setdefault(grid, {})
        sources = np.flatnonzero((src & free_h).ravel())
        kept = per_grid.setdefault(("fields",), OrderedDict())
        key = (id(graph), sources.tobytes())
        cell = start[0] * free_h.shape[1] + start[1]
        entry = kept.get(key)
        if entry is not None and entry.graph is graph:
            kept.move_to_end(key)
            entry.retarget(cell, FIELD_REACH)
            return entry
        field = LazyGoalField(graph, free_h.shape[1], h_res, sources, cell, FIELD_REACH)
        kept[key] = field
        while len(kept) > FIELD_CACHE:
            kept.popitem(last=False)
        return field

    @staticmethod
    def _cost_table(grid: OccupancyGrid, layer: InflationLayer, weight: float) -> tuple | None:
        """(flat w·cost per map cell, 1/res, width) for the search's inner loop, cached; None if w = 0."""
        if weight <= 0 or float(layer.cost.max(initial=0.0)) <= 0:
            return None
        per_grid = _GRID_CACHE.setdefault(grid, {})
        key = ("cost", layer.params, weight)
        if key not in per_grid:
            flat = (weight * np.asarray(layer.cost, dtype=np.float64)).ravel()
            per_grid[key] = (array("d", flat.tobytes()), 1.0 / grid.resolution, grid.width)
        return per_grid[key]

    def cost_layer(self, request: PlanRequest) -> InflationLayer:
        """The inflation layer ``request`` plans on (cached per grid; ``request.costmap`` if given)."""
        p = self._effective_params(request)
        robot = request.robot
        if robot is None:
            from gerona.robots.presets import get_preset

            robot = get_preset("ackermann")
        grid = request_grid(request, "kinematic planner")
        return request_layer(request, grid, p, robot, p.unknown_is_occupied)

    def plan(self, request: PlanRequest) -> PlanResult:
        """Plan a path for the robot; never raises for an unreachable goal (see the module doc).

        Raises:
            ConfigError: unknown or invalid options, no grid, or an unusable robot model.
        """
        t0, c0 = time.perf_counter(), time.process_time()
        ctx = self._context(request)

        def result(status: PlanStatus, reason: str, **kw: Any) -> PlanResult:
            ctx.diag["time_total_s"] = time.perf_counter() - t0
            return PlanResult(status, reason=reason, time_s=ctx.diag["time_total_s"], planner=self.name,
                              diagnostics=ctx.diag, **kw)  # fmt: skip

        ends = self._ends(request, ctx, t0)
        if isinstance(ends, tuple):
            return result(*ends)
        out = self._search(request, ctx, ends).run()
        ctx.diag.update(out.diagnostics)
        if isinstance(ends.h_field, LazyGoalField):
            ctx.diag["heuristic_cells_settled"] = ends.h_field.settled
        if out.samples is None:
            return result(out.status, out.reason, expansions=out.expansions)
        raw = _to_sequence(out.samples, ctx.grid.origin, ctx.grid.frame)
        if raw is None:
            why = out.reason + " (the start already meets the goal: no motion, no path)"
            return result(PlanStatus.SUCCESS, why, expansions=out.expansions, cost=out.cost)
        seq = self._shape(request, ctx, raw, time.process_time() - c0)
        return result(PlanStatus.SUCCESS, out.reason, path=seq, expansions=out.expansions, cost=out.cost)

    def _context(self, request: PlanRequest) -> _Context:
        """The request's settings, layer, lattice and cached checker and heuristic graph."""
        p = self._effective_params(request)
        grid = request_grid(request, "kinematic planner")
        kinematic_field.ready()  # the field's kernel loaded before the time budget runs
        robot, diag = request.robot, dict[str, Any]()
        if robot is None:
            from gerona.robots.presets import get_preset

            robot, diag["robot"] = get_preset("ackermann"), "ackermann preset (request.robot was None)"
        model = _motion_model(p, robot)
        res = grid.resolution
        layer = request_layer(request, grid, p, robot, p.unknown_is_occupied)
        kappa_max = _car_kappa_max(robot) if model == "car" else None
        r_car = (1.0 + p.turning_radius_margin) / kappa_max if kappa_max is not None else None
        step, cell, radius = _lattice(p, res, model, r_car, robot)
        checker, free_h, h_factor, h_graph, cached = self._prepared(grid, robot, p, cell, layer)
        h_res = h_factor * checker.clear_res
        shot_dist = p.shot_distance_m
        if shot_dist is None:
            shot_dist = max(10.0 * radius, 20.0 * step) if model == "car" else 20.0 * step
        weight = p.cost_weight if p.cost_layer else 0.0
        diag.update(
            motion_model=model, step_m=step, cell_m=cell, heading_bins=p.heading_bins,
            steer_samples=p.steer_samples, turning_radius_m=radius, heuristic_cell_m=h_res,
            clearance_cell_m=checker.clear_res,
            collision_step_m=p.collision_step_m or max(0.5 * res, 0.1 * min(2 * checker.hl, 2 * checker.hw)),
            shot_distance_m=shot_dist, grid_cache_hit=cached, cost_layer=layer_summary(layer, weight),
        )  # fmt: skip
        if kappa_max is not None:
            diag["min_turning_radius_m"] = 1.0 / kappa_max
        return _Context(p, grid, robot, model, layer, kappa_max, step, cell, radius, checker, free_h,
                        h_factor, h_graph, h_res, shot_dist, weight, diag)  # fmt: skip

    def _ends(self, request: PlanRequest, ctx: _Context, t0: float) -> _Ends | tuple[PlanStatus, str]:
        """Start and goal in the grid's frame and the 2-D heuristic field to the goal, or (status, reason)
        when the start or goal is unusable or the goal provably out of reach."""
        o, checker, grid, res = ctx.grid.origin, ctx.checker, ctx.grid, ctx.grid.resolution
        start = (*o.to_local(request.start.x, request.start.y), wrap_angle(request.start.yaw - o.yaw))
        if not checker.pose_free_exact(*start):
            why = f"start pose {request.start.as_tuple()} puts the footprint into an obstacle or off the grid"
            return PlanStatus.INVALID_START, why
        goal_pose, goal_values = None, None
        if isinstance(request.goal, GoalMap):
            goal_values, why = _goal_cells(request.goal, grid, checker, start)
            if goal_values is None:
                return PlanStatus.INVALID_GOAL, why
            fine = round(checker.clear_res / res) * ctx.h_factor
            src = pool_any(np.isfinite(goal_values), fine, ctx.free_h.shape)
        else:
            g = request.goal
            goal_pose = (*o.to_local(g.x, g.y), wrap_angle(g.yaw - o.yaw))
            if not _goal_free(checker, goal_pose, ctx.model == "unicycle"):
                why = f"goal pose {g.as_tuple()} puts the footprint into an obstacle or off the grid"
                return PlanStatus.INVALID_GOAL, why
            src = np.zeros(ctx.free_h.shape, dtype=bool)
            src[_cell(src, ctx.h_res, goal_pose)] = True
        t1 = time.perf_counter()
        # the field is settled from the goal towards the start, then as the search asks for cells (at most
        # to the bound of FIELD_REACH, a lower bound beyond); kept for replans to the same goal
        start_cell = _cell(ctx.free_h, ctx.h_res, start)
        h_field = self._goal_field(grid, ctx.free_h, ctx.h_res, src, ctx.h_graph, start_cell, goal_pose)
        ctx.diag["time_prepare_s"], ctx.diag["time_heuristic_s"] = t1 - t0, time.perf_counter() - t1
        if not math.isfinite(h_field.at(start_cell[0] * ctx.free_h.shape[1] + start_cell[1])):
            why = "the goal cannot be reached even by a disc of the footprint's inscribed radius (2-D field)"
            return PlanStatus.NO_PATH_FOUND, why
        if goal_pose is not None and _disc_cannot_pass(grid, ctx.layer, checker, ctx.p, start, goal_pose,
                                                       ctx.model):  # fmt: skip
            why = (
                "the goal cannot be reached: a disc inside the footprint (half its smaller side, "
                f"{min(checker.hl, checker.hw):.3f} m with the margin) finds no way there"
            )
            return PlanStatus.NO_PATH_FOUND, why
        return _Ends(start, goal_pose, goal_values, h_field)

    def _search(self, request: PlanRequest, ctx: _Context, ends: _Ends) -> _HybridAStar:
        """The Hybrid-A* search of the request, with the robot's motion model."""
        p, coll_step = ctx.p, ctx.diag["collision_step_m"]
        if ctx.model == "car":
            motion = car_primitives(
                p, ctx.checker, 1.0 / ctx.radius, _max_steer(ctx.robot), ctx.step, coll_step,
                request.allow_reverse,
            )  # fmt: skip
        else:
            motion = unicycle_primitives(
                p, ctx.checker, ctx.radius, ctx.step, coll_step, request.allow_reverse
            )
        return _HybridAStar(
            p, ctx.checker, ends.start, ends.goal_pose, request, motion=motion,
            unicycle=ctx.model == "unicycle", r_search_m=ctx.radius, step_m=ctx.step, cell_m=ctx.cell,
            coll_step_m=coll_step, shot_distance_m=ctx.shot_dist, h_field=ends.h_field, h_res_m=ctx.h_res,
            goal_values=ends.goal_values,
            deadline=time.perf_counter() + request.time_budget_s,
            cost=self._cost_table(ctx.grid, ctx.layer, ctx.weight),
            pose_field=self._pose_field(ctx, ends) if p.pose_heuristic and ctx.model == "unicycle" else None,
        )  # fmt: skip

    @staticmethod
    def _pose_field(ctx: _Context, ends: _Ends) -> PoseField | None:
        """The guide over the footprint's free poses to the goal pose (`gerona.planning.pose_field`; its
        free voxels cached per grid and footprint), timed in ``diagnostics["time_pose_field_s"]``; None
        for a goal map or where the goal's cell has no free voxel."""
        if ends.goal_pose is None:
            return None
        t0, p = time.perf_counter(), ctx.p
        per_grid = _GRID_CACHE.setdefault(ctx.grid, {})
        key = ("pose voxels", np.asarray(ctx.robot.footprint.vertices).tobytes(), p.collision_margin_m,
               p.unknown_is_occupied)  # fmt: skip
        if key not in per_grid:
            per_grid[key] = free_voxels(ctx.grid, ctx.robot.footprint, p.collision_margin_m,
                                        p.unknown_is_occupied)  # fmt: skip
        field = PoseField.build(per_grid[key], ends.goal_pose, ends.start, rotate_m_per_rad=p.penalty_rotate)
        ctx.diag["time_pose_field_s"] = time.perf_counter() - t0
        ctx.diag["pose_field"] = field is not None
        return field

    def _shape(self, request: PlanRequest, ctx: _Context, raw: PathSequence, t_search: float) -> PathSequence:
        """The raw path post-processed into a drivable one (unless ``smooth`` is off), its metrics recorded
        in the diagnostics."""
        p, robot, layer, diag = ctx.p, ctx.robot, ctx.layer, ctx.diag
        c0 = time.process_time()
        seq = raw
        if p.smooth is None or p.smooth:
            keep = max(ctx.step, p.smoothing_length_m) if ctx.kappa_max is None else 1.0 / ctx.kappa_max
            task = SmoothingTask(
                layer,
                clearance_target_m(p, robot, layer),
                centre_clearance_m=centre_clearance_m(p, robot, layer),
                kappa_max=ctx.kappa_max,
                fix_heading=ctx.model == "car",
                prune=True,
                keep_ends_m=keep,
                max_turn_rad=math.radians(45.0),
                cost_weight=ctx.weight,
                pose_free=world_poses_free(ctx.checker, ctx.grid.origin),
                **footprint_clearance.smoothing_options(ctx.checker, ctx.grid.origin, p),
            )
            smoother = SmootherParams(p.smoother_spacing_m, p.smoothing_length_m)
            seq, info = drivable_sequence(raw, task, smoother)
            diag.update(info)
        t_post = time.process_time() - c0
        optimum = None
        if p.report_optimum:
            from gerona.planning.grid_astar import optimum_length_m

            t2 = time.process_time()
            optimum = optimum_length_m(request, layer)
            diag["time_optimum_s"] = time.process_time() - t2
        goal_yaw = request.goal.yaw if isinstance(request.goal, Pose2D) else None
        diag["metrics"] = plan_metrics(
            seq, layer, raw=raw, start_yaw=request.start.yaw, goal_yaw=goal_yaw, optimum_length_m=optimum,
            time_search_s=t_search, time_postprocess_s=t_post,
        )  # fmt: skip
        diag["cusps"] = diag["metrics"]["cusps"]
        return seq


@dataclass
class _Context:
    """What one request plans with (`KinematicPlanner._context`)."""

    p: KinematicParams
    grid: OccupancyGrid
    robot: Any
    model: str
    layer: InflationLayer
    kappa_max: float | None
    step: float
    cell: float
    radius: float
    checker: FootprintChecker
    free_h: np.ndarray
    h_factor: int
    h_graph: Any
    h_res: float
    shot_dist: float
    weight: float
    diag: dict[str, Any]


@dataclass
class _Ends:
    """Start and goal of a search in the grid's frame and its 2-D heuristic field."""

    start: tuple[float, float, float]
    goal_pose: tuple[float, float, float] | None
    goal_values: np.ndarray | None
    h_field: LazyGoalField | FixedField


def _fit_cells(grid: OccupancyGrid, robot: Any, p: KinematicParams, checker: FootprintChecker) -> np.ndarray:
    """The map cells where the reference point of a free pose of the footprint (grown by the collision
    margin) may lie at some heading (`gerona.planning.footprint_space.fit_mask`): the 2-D heuristic's free
    space. The footprint's inscribed disc alone opened gaps the box cannot pass at any heading (between the
    posts of tb3_sandbox: the search explored every one of them)."""
    from gerona.planning.footprint_space import fit_mask

    if checker.clear_res != checker.res:  # a coarse distance field: a map this large is not refined
        return np.ones(checker.blocked.shape, dtype=bool)
    return fit_mask(
        grid, robot.footprint, margin_m=p.collision_margin_m, unknown_is_occupied=p.unknown_is_occupied
    )


def _motion_model(p: KinematicParams, robot: Any) -> str:
    """The model to plan with: ``p.motion_model``, or for "auto" the robot's kinematics."""
    if p.motion_model != "auto":
        return p.motion_model
    kin = getattr(robot, "kinematics", None)
    return "car" if kin is None or getattr(kin, "is_steered", True) else "unicycle"


def _max_steer(robot: Any) -> float:
    try:
        max_steer = float(robot.limits.max_steer_rad)
    except AttributeError as exc:
        raise ConfigError(f"kinematic planner: request.robot lacks limits.max_steer_rad: {exc}") from None
    if not 0 < max_steer < 0.5 * math.pi:
        raise ConfigError(f"kinematic planner: robot max_steer_rad must be in (0, π/2), got {max_steer}")
    return max_steer


def _car_kappa_max(robot: Any) -> float:
    """Largest curvature (1/m) of a car-like robot: tan δ_max / l (Ackermann, rear-axle reference), 2·tan
    δ_max / l for a bi-steer robot (both axles ±δ, reference point midway; thesis eq. 6.11)."""
    try:
        wheelbase = float(robot.wheelbase_m)
    except AttributeError as exc:
        raise ConfigError(f"kinematic planner: request.robot lacks wheelbase_m: {exc}") from None
    k = math.tan(_max_steer(robot)) / wheelbase
    kin = getattr(robot, "kinematics", None)
    return 2.0 * k if getattr(kin, "value", "") == "bi_steer" else k


def _goal_free(checker: FootprintChecker, pose: tuple, unicycle: bool) -> bool:
    """The goal pose is usable: its footprint is free (a unicycle may also arrive with another heading and
    turn on the spot, so any free heading at the goal position will do)."""
    if checker.pose_free_exact(*pose):
        return True
    if not unicycle:
        return False
    headings = np.linspace(0, 2 * math.pi, 24)
    return any(checker.pose_free_exact(pose[0], pose[1], pose[2] + a) for a in headings)


def _disc_cannot_pass(
    grid: OccupancyGrid, layer: InflationLayer, checker: FootprintChecker, p: KinematicParams, start: tuple,
    goal: tuple, model: str,
) -> bool:  # fmt: skip
    """Whether no pose path can join ``start`` and ``goal`` (local frame), proved with the disc of radius
    r = half the box's smaller side about the box's centre, which every footprint contains: along a free
    path that centre keeps ≥ r + res/2 from every blocked cell centre, so the cells it passes lie where the
    layer's distance (cell centre to blocked cell centre, never below the true one) is ≥ r − (√2 − 1)/2·res,
    and they are 8-connected. Start and goal in different components of those cells: no path. (A goal of a
    robot that turns on the spot may be reached with any heading: the centre is then taken at the reference
    point, with the disc about it inside the box.) Only where the layer blocks as the checker does."""
    if (layer.params.unknown == "lethal") != p.unknown_is_occupied or layer.params.threshold != 50:
        return False
    r = min(checker.hl, checker.hw)
    centred = model == "car" or math.hypot(checker.cx, checker.cy) < 1e-9
    if not centred:
        r = checker.r_inscribed
    if r <= 0:
        return False
    per_grid = _GRID_CACHE.setdefault(layer.grid, {})
    key = ("disc", r, id(layer.dist_m))
    if key not in per_grid or per_grid[key][0] is not layer.dist_m:
        free = np.asarray(layer.dist_m) >= r - 0.5 * (math.sqrt(2.0) - 1.0) * grid.resolution - 1e-9
        per_grid[key] = (layer.dist_m, ndimage.label(free, structure=np.ones((3, 3), bool))[0])
    labels = per_grid[key][1]

    def label(pose: tuple) -> int:
        x, y, yaw = pose
        if centred:
            x += math.cos(yaw) * checker.cx - math.sin(yaw) * checker.cy
            y += math.sin(yaw) * checker.cx + math.cos(yaw) * checker.cy
        ix, iy = math.floor(x / grid.resolution), math.floor(y / grid.resolution)
        if not (0 <= ix < grid.width and 0 <= iy < grid.height):
            return -1
        return int(labels[iy, ix])

    a, b = label(start), label(goal)
    return a >= 0 and b >= 0 and a != b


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


def _lattice(
    p: KinematicParams, res: float, model: str, r_car: float | None, robot: Any
) -> tuple[float, float, float]:
    """(step_m, cell_m, turning radius of the search) from the options, the map resolution and the robot
    (see `KinematicParams`).

    Raises:
        ConfigError: a motion at the tightest curvature would not leave its cell (chord < cell·√2): the
            search would prune its own successors.
    """
    assert r_car is not None or model != "car", "a car's turning radius"
    step = p.step_m
    if step is None:
        if r_car is not None and model == "car":
            step = min(2.0, max(1.5 * res, 0.35 * r_car))
        else:
            step = max(1.5 * res, min(0.5, max(0.2, robot_radii(robot)[0])))
        if p.cell_m is not None:
            step = max(step, 1.5 * p.cell_m)
    radius = r_car if r_car is not None and model == "car" else (p.unicycle_radius_m or 2.0 * step)
    cell = p.cell_m if p.cell_m is not None else max(res, step / 1.5)
    a = step / radius
    chord = 2.0 * radius * abs(math.sin(0.5 * a)) if a < math.pi else 0.0
    if chord < math.sqrt(2.0) * cell * (1.0 - 1e-9):
        raise ConfigError(
            f"kinematic planner: step_m {step:.3f} m (chord {chord:.3f} m at full steering) must exceed "
            f"cell_m·√2 = {math.sqrt(2.0) * cell:.3f} m so that every motion leaves its cell"
        )
    return step, cell, radius


#: A heading change between consecutive path chords above this (rad) is a turn on the spot, and splits
#: the path there (the robot stops, turns and drives on; the post-processor keeps the point).
TURN_SPLIT_RAD = math.radians(40.0)


def _to_sequence(samples: Samples, origin: Pose2D, frame: str) -> PathSequence | None:
    """Local-frame samples (x, y, yaw, direction into the sample) → a `PathSequence` in the grid's frame,
    split at cusps and at turns on the spot of more than :data:`TURN_SPLIT_RAD` (near-duplicate samples
    dropped); None if the samples do not move."""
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
    chord = np.arctan2(np.diff(ly), np.diff(lx))
    turn = np.abs(np.remainder(np.diff(chord) + math.pi, 2 * math.pi) - math.pi)  # at points 1 .. n − 2
    segments, first = [], 0
    for k in range(1, len(kx)):
        if k == len(kx) - 1 or kd[k + 1] != kd[k] or (kd[k + 1] == kd[k] and turn[k - 1] > TURN_SPLIT_RAD):
            segments.append(Path(pts[first : k + 1], forward=kd[k] > 0, frame=frame))
            first = k
    return PathSequence(segments)


__all__ = ["KinematicParams", "KinematicPlanner"]
