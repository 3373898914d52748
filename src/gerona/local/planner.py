r"""`LocalPlanner`: the high-speed local planner of thesis §5.3 (original-framework §6, §6.1).

Every ``update_interval_s`` the planner searches a tree of car-like arcs from the robot pose, inside a
corridor around the global path and clear of the obstacle cloud (:mod:`gerona.local.tree`), scores the
nodes (:mod:`gerona.local.scoring`), optionally restructures the result into one constant-curvature arc
(:mod:`gerona.local.restructure`) and returns a short local :class:`~gerona.path.PathSequence` for a path
follower. Between replanning instants :meth:`LocalPlanner.plan` returns the previous result object (an
O(1) call, so it can be called every control cycle).

Defaults: the original's ``~local_planner/`` parameters (original-framework §6) and variant ``HS_AStarGR`` (A*
with f = score + h, then restructuring, thesis §5.3.1–5.3.3). Choices, where the thesis, the original and
this implementation differ (each new behaviour has a switch; :meth:`LocalPlannerParams.as_implemented`
sets the original's):

- **Replanning period honoured** (the original replans every follower cycle: a shadowed time stamp,
  original-framework §6.1 quirk; ``replan_every_call=True`` reproduces it).
- **Obstacle distance** (thesis §5.3.2): footprint + static margin ``safety_margin_m`` + a front area
  swept ahead by v·update_interval + v²/(2·a_b), v the *measured* forward speed, a_b the braking
  deceleration (``braking_decel_mps2``; default the robot's deceleration limit, else g·mu). The original
  uses the plain point distance (``obstacle_distance="point"``, constraint d2o > safety_distance_forward).
- **Obstacle cost** (eq. 5.1) evaluated at d_min + ``obstacle_cost_offset_m`` (1 m): with the footprint
  clearance d_min → 0 at the constraint boundary and e^{k/d_min} made every feasible narrow passage look
  infinitely expensive (the robot circled in front of a 0.93 m gap); the original's own d_min was ≥ 0.55
  m there (its constraint), so its cost stayed bounded too. 0 gives the literal form.
- **Reference point on the arcs**: the robot's reference point drives the primitives (G¹ paths); the
  original's nodes are the axle centre of a virtual car, which puts a tangent kink of up to 19° into the
  path at every curvature change (``original_axle_offset``).
- **Restructuring ranks by the search value** of the leaf (``restructure_rank="value"``): the original's
  "lowest score of the new arc" (``"score"``) prefers straight arcs that leave the path (measured with a
  0.6 m box on a straight path: up to 2.6 m off the path, against 0.8 m).
- ``delta_curvature`` uses |κ − κ_parent| (original: signed, ``signed_delta_curvature``); eq. (5.1)
  without the original's (1 + cos a_po) factor (``original_obstacle_cost``).
- **Forward only**: the planner drives the first segment of the global path (the original also plans
  only on the first subpath); a reverse first segment is refused.
- **Step length** from the commanded (goal) velocity ``velocity_mps`` (the original's measured-speed
  running mean is dead code, original-framework §6.1): step = step_scale·v·update_interval, look-ahead
  max_depth·step. The :class:`~gerona.navigation.Follower` sets v to the task's speed
  (:meth:`LocalPlanner.set_velocity`, the original's "planner velocity := goal velocity"; before, a robot at
  2.5 m/s planned 1.5 m local paths for 1 m/s), at most the robot's top speed (a goal velocity of 10⁴ m/s made
  1.5 km steps, arcs wound round their circle a thousand times). The measured speed sizes only the front
  safety area.
- **Curvature bound**: TH = max_steering_angle, further limited by a steered robot's steering limit and
  by the yaw-rate limit at the planning speed (κ ≤ ω_max/v); the unsteered robots use the original's
  L = 0.458 m.
- **Near the goal** (remaining < ``goal_distance_m``, the original's 0.8 m): the remainder of the global
  path is returned if it is collision-free (the original returns no path once, then keeps the old one).
- **Final check**: the sampled local path is checked with the bare footprint wherever its nodes'
  clearance does not already prove it clear (:func:`~gerona.local.tree.poses_to_check`), and so are the
  motions between those poses (:func:`~gerona.local.tree.first_touch`); the path is cut before a
  colliding pose or motion (a safety net; it does not trigger in the tests).
- **A\* batches**: A* expands the ``astar_batch`` best open nodes together (vectorised); 1 = strict A*.
  Children are measured together with their own children (one numpy pass for two levels), which
  changes no result.

Following the global path (all *new*; measured on ``summit_avoidance_oval`` at 2.5 m/s, mean |e| to the
global path 1.26 m before, ≈ 0.2 m after; each has a switch, all off in :meth:`as_implemented`):

- **The search never turns back to the path.** With f = score + h the A* dives along its straight branch:
  a turning node costs w_κ|κ| + w_Δκ|Δκ| (≈ 8 with κ_max ≈ 1.2 /m) while its d2p gain is a few cm, so no
  branch of a robot 0.2–1 m off the path returns to it, and the restructured arc to the best leaf is
  straight (the robot drove the corridor's 2.5 m edge). ``path_targets``: the global path's point one
  look-ahead past the projection competes as a leaf of the restructuring (its arc measured and ranked by
  its value h + score): pure-pursuit-like convergence, taken whenever that arc is valid.
- **Global path when clear** (``global_when_clear``): within the hand-over distance/heading of the
  global path, if the next look-ahead of it keeps the safety polygon (with the front area) clear of the
  cloud, that piece is the local path; no search (single arcs cannot follow a straight-to-curve
  transition, ≈ 0.2 m inside at each). Then the arc to the path target is skipped too (it is about the
  same piece).
- **Hand-over** (``handover_m``, ``handover_rad``): near the previous local path the root takes that
  path's tangent at the robot's projection, not the body yaw. A skid-steered robot on a curve yaws inwards
  of its path (HBZ's side-slip feed-forward, 4–5° on R = 6 m): a root on the body yaw turned every new
  local path inwards and the robot spiralled 0.2–0.3 m inside the curves. (The root curvature is the
  previous path's, as the original.)
- **Consistency** (``consistency_weight``): the restructuring's ranking adds w·(distance of a
  candidate's end from the previous local path, extended along its end tangent): a box straight ahead no
  longer makes successive local paths flip between passing left and right.
- **Escape** (``escape``): when no successor of the root keeps the safety polygon clear but the bare
  footprint is clear (a tracking error took the robot inside its margin), the search is repeated with the
  bare footprint and nodes must keep at least min(margin, 0.9 × the present clearance): the robot leaves
  instead of standing there for ever.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from typing import Any, NamedTuple

import numpy as np

from gerona.core import LocalPlanStatus
from gerona.errors import ConfigError, PlanningError
from gerona.geometry import Pose2D, transform_points
from gerona.local.global_piece import global_piece, poses_clear
from gerona.local.params import LocalPlannerParams
from gerona.local.restructure import Reconnection, restructure
from gerona.local.result import LocalPlanResult
from gerona.local.scoring import (
    ObstacleField,
    PathWindow,
    SafetyShape,
)
from gerona.local.tree import (
    NodeTree,
    discretisation_radius,
    first_touch,
    motion_primitives,
    path_from_arcs,
    poses_to_check,
    sample_edges,
    steering_curvatures,
)
from gerona.local.variants import (
    Evaluator,
    SearchOutcome,
    Variant,
    get_variant,
    search_astar,
    search_bfs,
)
from gerona.observation import Observation
from gerona.path import Path, PathSequence, Projection, Projector
from gerona.robots import Kinematics, RobotModel

__all__ = [
    "GRAVITY_MPS2",
    "ORIGINAL_AXLE_M",
    "LocalPlanResult",
    "LocalPlanStatus",
    "LocalPlanner",
    "LocalPlannerParams",
]

#: The original's hard-coded axle distance L (m) of the Summit XL (original-framework §6.1), used for
#: unsteered robots.
ORIGINAL_AXLE_M = 0.458
GRAVITY_MPS2 = 9.81
#: Largest spacing (m) of the checked poses of a local path (tree edges, the global path's pieces); at most
#: half the footprint's smaller side. The default subdivisions stay below it up to the presets' top speeds.
SAMPLE_DS_M = 0.3


class _Cycle(NamedTuple):
    """One planning cycle's settings: the step (m), the curvature bound (1/m), the braking front (m), the
    safety shape and the look-ahead (m)."""

    step_m: float
    kappa_max: float
    front_m: float
    shape: SafetyShape
    lookahead_m: float


class LocalPlanner:
    """The high-speed local planner (thesis §5.3): ``set_global_path`` once, then ``plan`` every cycle.

    Args:
        robot: the robot model (footprint polygon, wheelbase and steering limit, yaw-rate and
            deceleration limits).
        params: a :class:`LocalPlannerParams`, a dict of its fields (unknown keys refused) or None.

    Raises:
        ConfigError: bad parameters.
    """

    Params = LocalPlannerParams

    def __init__(self, robot: RobotModel, params: LocalPlannerParams | dict[str, Any] | None = None) -> None:
        if params is None:
            params = LocalPlannerParams()
        elif isinstance(params, dict):
            from gerona.core import make_params

            params = make_params(LocalPlannerParams, params)
        elif not isinstance(params, LocalPlannerParams):
            raise ConfigError(f"local planner params must be LocalPlannerParams or a dict, got {params!r}")
        self.robot = robot
        self.params: LocalPlannerParams = params
        self.variant: Variant = get_variant(params.variant)
        p = params
        self.axle_m = p.axle_distance_m or (
            robot.wheelbase_m if robot.kinematics.is_steered else ORIGINAL_AXLE_M
        )
        decel = p.braking_decel_mps2 or robot.limits.decel_mps2
        self.braking_decel_mps2 = decel if math.isfinite(decel) else GRAVITY_MPS2 * p.mu
        self._footprint_vertices = np.asarray(robot.footprint.vertices, dtype=float)
        self._bare = SafetyShape(self._footprint_vertices)
        self._margin_vertices = np.asarray(robot.footprint.inflated(p.safety_margin_m).vertices, dtype=float)
        #: the largest spacing (m) of the poses a local path is checked at (shorter than the footprint, so
        #: that no cloud point fits between the footprints of two successive poses)
        self._sample_ds_m = min(SAMPLE_DS_M, 0.5 * min(robot.footprint.length, robot.footprint.width))
        self._shape_cache: tuple[float, SafetyShape] | None = None
        self.tree = NodeTree(p.max_num_nodes + p.astar_batch * (2 * p.intermediate_angles + 3) + 1)
        self.offset_m = 0.5 * self.axle_m if p.original_axle_offset else 0.0
        self._velocity = float(p.velocity_mps)
        self._path: Path | None = None
        self._projector: Projector | None = None
        self.reset()

    # ------------------------------------------------------------------ lifecycle
    def reset(self) -> None:
        """Forget the last plan (the next :meth:`plan` replans) and the projection memory."""
        self._last: LocalPlanResult | None = None
        self._t_last = -math.inf
        self._last_edges: tuple[Path, np.ndarray, np.ndarray] | None = None
        if self._projector is not None:
            self._projector.reset()

    def set_global_path(self, path: PathSequence) -> None:
        """The global path to follow (world frame). Only its first segment is planned along (forward only).

        Raises:
            ConfigError: the first segment is driven in reverse.
        """
        if not isinstance(path, PathSequence):
            raise ConfigError(f"set_global_path needs a PathSequence, got {type(path).__name__}")
        seg = path[0]
        if not seg.forward:
            raise ConfigError(
                "the high-speed local planner plans forward only; global path segment 0 is reverse"
            )
        self._path = seg
        self._projector = Projector(seg)
        self.reset()

    def set_velocity(self, velocity_mps: float) -> None:
        """The goal velocity v (m/s) that sizes the step (step_scale·v·update_interval, v at most the robot's
        top speed); takes effect at the next replanning.

        Raises:
            ConfigError: not a positive finite number.
        """
        if not (math.isfinite(velocity_mps) and velocity_mps > 0):
            raise ConfigError(
                f"local planner: velocity_mps must be a positive finite number, got {velocity_mps!r}"
            )
        self._velocity = float(velocity_mps)

    @property
    def last_result(self) -> LocalPlanResult | None:
        return self._last

    # ------------------------------------------------------------------ planning
    def plan(self, obs: Observation, t: float) -> LocalPlanResult:
        """The local plan for the observation at time ``t`` (s).

        Replans when ``update_interval_s`` has passed since the last plan (or on the first call, after a
        new global path or :meth:`reset`, or when t went backwards); otherwise returns the previous result
        object — a failed one too, so a robot that must stop stays stopped for at least one period.
        Never raises for an unplannable situation: the result's status and reason say why.

        Raises:
            PlanningError: the robot pose and the global path are in different frames.
        """
        last = self._last
        if last is not None and not self.params.replan_every_call:
            dt = t - self._t_last
            if 0.0 <= dt < self.params.update_interval_s:
                return last
        t0 = time.perf_counter()
        result = replace(self._plan(obs, t), time_s=time.perf_counter() - t0)
        self._last, self._t_last = result, t
        return result

    def _plan(self, obs: Observation, t: float) -> LocalPlanResult:
        p = self.params
        name = self.variant.name
        gp = self._path
        if gp is None or self._projector is None:
            return LocalPlanResult(
                LocalPlanStatus.NO_GLOBAL_PATH, reason="no global path set", t=t, variant=name
            )
        pose = obs.pose
        if pose.frame != gp.frame:
            raise PlanningError(
                f"robot pose frame {pose.frame!r} differs from the global path frame {gp.frame!r}"
            )
        proj = self._projector.update(pose.x, pose.y, pose.yaw)
        remaining = gp.length - proj.s
        if remaining <= p.goal_tolerance_m:
            return LocalPlanResult(
                LocalPlanStatus.GOAL_REACHED,
                reason=f"{remaining:.3f} m before the end of the global path",
                t=t,
                variant=name,
            )
        cyc = self._cycle(obs)
        fieldobj = self._obstacle_field(obs, cyc)
        extra: dict[str, Any] = {
            "step_m": cyc.step_m,
            "front_m": cyc.front_m,
            "kappa_max": cyc.kappa_max,
            "cloud_points": len(fieldobj.cloud),
        }
        if remaining < p.goal_distance_m:
            return self._final_approach(gp, proj.s, pose, fieldobj, t, extra)
        near_path = proj.distance <= p.handover_m and abs(proj.heading_error) <= p.handover_rad
        if p.global_when_clear and near_path:
            res = self._global_when_clear(gp, proj, fieldobj, cyc.shape, cyc.lookahead_m, t, extra)
            if res is not None:
                return res
        return self._tree_plan(gp, proj, pose, fieldobj, cyc, near_path, t, extra)

    def _cycle(self, obs: Observation) -> _Cycle:
        """This cycle's step, curvature bound, braking front, safety shape and look-ahead (module notes,
        "Step length")."""
        p = self.params
        v = min(self._velocity, self.robot.limits.max_speed_mps)  # (module notes, "Step length")
        step = p.step_scale * v * p.update_interval_s
        v_meas = max(0.0, float(obs.twist.vx))
        front = v_meas * p.update_interval_s + v_meas * v_meas / (2.0 * self.braking_decel_mps2)
        shape = self._safety_shape(front if p.speed_scaled_front else 0.0)
        return _Cycle(step, self._kappa_max(v), front, shape, p.max_depth * step)

    def _obstacle_field(self, obs: Observation, cyc: _Cycle) -> ObstacleField:
        """The cloud points the look-ahead can reach (world frame) as an obstacle field."""
        p = self.params
        cloud = np.asarray(obs.obstacles, dtype=float).reshape(-1, 2)
        if cloud.shape[0]:
            shape = cyc.shape
            reach = cyc.lookahead_m + float(np.hypot(*shape.centre)) + shape.circumradius
            keep = np.einsum("ij,ij->i", cloud, cloud) <= (reach + p.obstacle_near_m) ** 2
            cloud = transform_points(cloud[keep], obs.pose)
        return ObstacleField(cloud, near_m=p.obstacle_near_m)

    def _tree_plan(
        self,
        gp: Path,
        proj: Projection,
        pose: Pose2D,
        fieldobj: ObstacleField,
        cyc: _Cycle,
        near_path: bool,
        t: float,
        extra: dict[str, Any],
    ) -> LocalPlanResult:
        """The tree search (thesis §5.3.2), the escape, the restructuring (§5.3.3) and the path."""
        p = self.params
        step, kappa_max, lookahead = cyc.step_m, cyc.kappa_max, cyc.lookahead_m
        window = PathWindow(gp, proj.s - lookahead - 1.0, proj.s + 2.0 * lookahead + 1.0)
        kappas = steering_curvatures(math.atan(kappa_max * self.axle_m), self.axle_m, p.intermediate_angles)
        r_n = discretisation_radius(step, 1.0 / kappas[0])
        prims = motion_primitives(step, self.offset_m, kappas)
        ctx = Evaluator(p, self.tree, window, fieldobj, cyc.shape, step, prims, r_n)
        root_yaw, root_kappa = self._root_state(pose, proj.curvature)
        root = pose if root_yaw == pose.yaw else Pose2D(pose.x, pose.y, root_yaw, pose.frame)
        ctx.init_root(root, root_kappa, proj)
        extra.update(r_n=r_n, lookahead_m=lookahead)
        out = self._search(ctx)
        if out.best < 0 and p.escape and p.obstacle_distance == "footprint" and not fieldobj.empty:
            ctx, out = self._escape(ctx, pose, root, root_kappa, proj, extra, out)
        tree = self.tree
        extra.update(iterations=out.iterations, goal_node=out.goal)
        common: dict[str, Any]
        common = {"t": t, "nodes": tree.n, "expansions": out.expansions, "variant": self.variant.name,
                  "extra": extra}  # fmt: skip
        if out.best < 0:
            return LocalPlanResult(LocalPlanStatus.NO_PATH, reason=self._no_successor_reason(ctx), **common)
        rec: Reconnection | None = None
        if self.variant.restructure:
            cands = np.array([out.best]) if out.goal else tree.leaves()
            rec = restructure(
                tree,
                cands,
                ctx,
                offset_m=self.offset_m,
                step_m=step,
                kappa_max=kappa_max,
                check_step_m=step,
                path_ds_m=window.ds,
                rank=p.restructure_rank,
                max_length_m=lookahead,
                # (on the path with the global path blocked, the arc to its target is blocked as well)
                targets=None
                if p.global_when_clear and near_path
                else self._path_targets(gp, proj.s, lookahead),
                previous=self._previous_polyline(lookahead),
                consistency=p.consistency_weight,
            )
        return self._extract(ctx, out.best, rec, gp.frame, common)

    def _escape(
        self,
        ctx: Evaluator,
        pose: Pose2D,
        root: Pose2D,
        root_kappa: float,
        proj: Projection,
        extra: dict[str, Any],
        out: SearchOutcome,
    ) -> tuple[Evaluator, SearchOutcome]:
        """A robot inside its safety margin (tracking error, a stop) may leave on paths that keep the bare
        footprint at least ~its present clearance from the cloud, instead of standing still: the search
        again with that clearance (the search of ``ctx`` and its outcome ``out`` when it has none)."""
        fieldobj = ctx.field
        bare = fieldobj.clearance(np.array([pose.x]), np.array([pose.y]), np.array([pose.yaw]), self._bare)
        clear = float(bare[0][0])
        if clear <= 0.0:
            return ctx, out
        p = self.params
        ctx = Evaluator(p, self.tree, ctx.window, fieldobj, self._bare, ctx.step, ctx.prims, ctx.r_n)
        ctx.min_clearance_m = min(p.safety_margin_m, 0.9 * clear)
        ctx.init_root(root, root_kappa, proj)
        out = self._search(ctx)
        extra["escape_clearance_m"] = ctx.min_clearance_m
        return ctx, out

    # ------------------------------------------------------------------ helpers
    def _search(self, ctx: Evaluator) -> SearchOutcome:
        if self.variant.is_astar:
            return search_astar(ctx, f_mode=self.variant.f_mode, batch=self.params.astar_batch)
        return search_bfs(ctx)

    def _previous_polyline(self, lookahead: float) -> np.ndarray | None:
        """The previous local path (≤ ~24 points) extended by ``lookahead`` along its end tangent, for the
        consistency term of the restructuring; None without one."""
        if self._last_edges is None or self.params.consistency_weight == 0.0:
            return None
        path = self._last_edges[0]
        k = max(1, path.n // 24)
        xy = path.xy[::k]
        th = float(path.theta[-1])
        end = path.xy[-1] + lookahead * np.array([math.cos(th), math.sin(th)])
        return np.vstack((xy, path.xy[-1:], end[None, :]))

    def _path_targets(self, gp: Path, s: float, lookahead: float) -> np.ndarray | None:
        """The global path's points ``lookahead``·(1 … ½) of arc length past the projection ``s`` (clamped
        at its end): the restructuring's extra leaves (``path_targets`` of them; None for 0)."""
        n = self.params.path_targets
        if n == 0:
            return None
        sk = np.minimum(s + lookahead * np.linspace(1.0, 0.5, n), gp.length)
        return np.column_stack((np.interp(sk, gp.s, gp.x), np.interp(sk, gp.s, gp.y)))

    def _kappa_max(self, v: float) -> float:
        """Rear-axle curvature bound (1/m): max_steering_angle, the robot's steering and yaw-rate limits."""
        p, robot = self.params, self.robot
        k = math.tan(math.radians(p.max_steering_angle_deg)) / self.axle_m
        lim = robot.limits
        if robot.kinematics.is_steered and lim.max_steer_rad < 0.5 * math.pi:
            factor = 2.0 if robot.kinematics is Kinematics.BI_STEER else 1.0
            k = min(k, factor * math.tan(lim.max_steer_rad) / robot.wheelbase_m)
        if math.isfinite(lim.max_yaw_rate_rps):
            k = min(k, lim.max_yaw_rate_rps / v)
        return k

    def _safety_shape(self, front_m: float) -> SafetyShape:
        """Footprint + static margin, swept ``front_m`` forward (convex hull), cached per front length."""
        cached = self._shape_cache
        if cached is not None and cached[0] == front_m:
            return cached[1]
        v = self._margin_vertices
        pts = np.vstack((v, v + np.array([front_m, 0.0]))) if front_m > 0.0 else v
        shape = SafetyShape(pts)
        self._shape_cache = (front_m, shape)
        return shape

    def _root_state(self, pose: Pose2D, fallback: float) -> tuple[float, float]:
        """Heading (rad) and curvature (1/m) of the root. The curvature: that of the previous local path's
        edge at the robot (original-framework §6.1 step 2), else ``fallback``. The heading: the robot's yaw,
        or — the hand-over, when the robot is within ``handover_m`` and ``handover_rad`` of the previous local
        path — that path's tangent at the robot's projection."""
        if self._last_edges is None:
            return pose.yaw, fallback
        path, s_breaks, kappas = self._last_edges
        pr = path.project(pose.x, pose.y, pose.yaw)
        i = int(np.clip(np.searchsorted(s_breaks, pr.s, side="right") - 1, 0, len(kappas) - 1))
        p = self.params
        if pr.distance <= p.handover_m and abs(pr.heading_error) <= p.handover_rad and not pr.at_end:
            return pose.yaw - pr.heading_error, float(kappas[i])
        return pose.yaw, float(kappas[i])

    def _no_successor_reason(self, ctx: Evaluator) -> str:
        """Why the root has no feasible successor (recomputed: this is the rare failure path)."""
        tree = self.tree
        root_clear = ctx.field.clearance(tree.x[:1], tree.y[:1], tree.th[:1], self._bare)[0][0]
        where = "the robot footprint touches an obstacle; " if root_clear <= 0.0 else ""
        c = tree.expand(np.zeros(1, dtype=np.int64), *ctx.prims)
        c["seg"] += ctx.shift
        ctx.measure(c, ctx.half_width)
        obst_ok, path_ok = ctx.constraints(c)
        return (
            f"no collision-free local path: {where}none of the {len(c)} successors of the robot pose "
            f"satisfies the constraints ({int((~obst_ok).sum())} too close to an obstacle, "
            f"{int((obst_ok & ~path_ok).sum())} outside the corridor)"
        )

    def _final_approach(
        self, gp: Path, s: float, pose: Pose2D, field_: ObstacleField, t: float, extra: dict[str, Any]
    ) -> LocalPlanResult:
        """The remainder of the global path from the robot's projection, if its poses are clear of the
        cloud with the static margin."""
        name = self.variant.name
        piece = global_piece(gp, s, gp.length, self._sample_ds_m)
        if piece is None:
            return LocalPlanResult(
                LocalPlanStatus.GOAL_REACHED,
                reason="at the end of the global path",
                t=t,
                variant=name,
                extra=extra,
            )
        if not poses_clear(piece[0], piece[2], field_, self._safety_shape(0.0)):
            return LocalPlanResult(
                LocalPlanStatus.NO_PATH, t=t, variant=name, extra=extra,
                reason="no collision-free local path: the end of the global path is blocked",
            )  # fmt: skip
        path = Path.from_trusted_arrays(*piece, forward=True, frame=gp.frame)
        wp = np.column_stack((path.x[[0, -1]], path.y[[0, -1]], path.theta[[0, -1]]))
        self._last_edges = None
        return LocalPlanResult(
            LocalPlanStatus.FINAL_APPROACH, PathSequence.single(path), t=t, variant=name, extra=extra,
            reason=f"final approach: the last {path.length:.2f} m of the global path", waypoints=wp,
        )  # fmt: skip

    def _global_when_clear(
        self, gp: Path, proj: Projection, field_: ObstacleField, shape: SafetyShape, lookahead: float,
        t: float, extra: dict[str, Any],
    ) -> LocalPlanResult | None:  # fmt: skip
        """The next ``lookahead`` of the global path, if its poses keep the safety polygon clear of the cloud
        (the caller checks that the robot is within the hand-over distance and heading of it); else None."""
        piece = global_piece(gp, proj.s, proj.s + lookahead, self._sample_ds_m)
        if piece is None or not poses_clear(piece[0], piece[2], field_, shape):
            return None
        path = Path.from_trusted_arrays(*piece, forward=True, frame=gp.frame)
        n = path.n
        self._last_edges = (path, path.s[: n - 1].copy(), path.kappa[: n - 1].copy())
        wp = np.column_stack((path.x[[0, -1]], path.y[[0, -1]], path.theta[[0, -1]]))
        extra["global"] = True
        return LocalPlanResult(
            LocalPlanStatus.SUCCESS, PathSequence.single(path), t=t, variant=self.variant.name, extra=extra,
            reason=f"the global path is clear: its next {path.length:.2f} m", waypoints=wp,
            kappa=path.kappa[: n - 1].copy(),
        )  # fmt: skip

    def _extract(
        self, ctx: Evaluator, best: int, rec: Reconnection | None, frame: str, common: dict[str, Any]
    ) -> LocalPlanResult:
        """Sample the chosen branch (or the restructured arc) into the local path and check it."""
        tree, p, step = self.tree, self.params, ctx.step
        root = np.array([tree.x[0], tree.y[0], tree.th[0]])
        # a huge step (a goal velocity far above the robot's) gets more poses per edge: ≤ _sample_ds_m apart
        sub = max(p.curve_segment_subdivisions, math.ceil(step / self._sample_ds_m))
        chain = None
        if rec is not None:
            kap, lens = np.array([rec.kappa]), np.array([rec.length_m])
            waypoints = np.array([root, [rec.x, rec.y, rec.th]])
            n_sub = max(sub, math.ceil(rec.length_m / step * sub))
            best_score = rec.score
        else:
            chain = np.array(tree.chain(best))
            waypoints = np.column_stack((tree.x[chain], tree.y[chain], tree.th[chain]))
            kap = tree.kappa[chain[1:]].copy()
            lens = np.full(kap.size, step)
            n_sub = sub
            best_score = float(tree.score[best])
        x, y, th, k_pt = sample_edges(
            waypoints[:-1] if rec is None else root[None, :], kap, lens, self.offset_m, n_sub
        )
        extra = common["extra"]
        if p.obstacle_distance == "footprint" and self.robot.footprint.kind in ("rectangle", "circle"):
            # clearance of the measured poses next to each sampled one: the tree nodes, or the restructured
            # arc's poses every length/ceil(length/step) (whose minimum the reconnection carries)
            if rec is not None:
                spacing = rec.length_m / max(1, math.ceil(rec.length_m / step))
                clear = np.array([np.inf, rec.min_clearance_m])
            else:
                spacing, clear = step, tree.d2o[chain]
            check = poses_to_check(
                kap, lens, n_sub, clear, spacing=spacing, radius_m=self.robot.footprint.radius,
                margin_m=p.safety_margin_m,
            )  # fmt: skip
        else:  # a plain point distance (or a footprint whose growth is not an exact offset): check all
            check = np.ones(kap.size * n_sub, dtype=bool)
        extra["checked_poses"] = int(check.sum())
        field_ = ctx.field
        cut = first_touch(
            lambda px, py, pth: field_.clearance_lower(px, py, pth, self._bare), (x, y, th, k_pt),
            np.repeat(lens / n_sub, n_sub), check, grow_m=self.offset_m + self.robot.footprint.radius,
            offset_m=self.offset_m,
        )  # fmt: skip
        if cut >= 0:  # safety net: should not happen (the nodes keep the static margin)
            x, y, th, k_pt = x[: cut + 1], y[: cut + 1], th[: cut + 1], k_pt[: cut + 1]
            extra["cut_at_pose"] = cut + 1
        path = path_from_arcs(x, y, th, k_pt, self.offset_m, frame)
        if path.length < max(p.min_path_length_m, 1e-6):
            return LocalPlanResult(
                LocalPlanStatus.NO_PATH, best_score=best_score, restructured=rec is not None,
                reason=f"no collision-free local path: the best local path is {path.length:.3f} m long "
                f"(< min_path_length_m {p.min_path_length_m} m)",
                **common,
            )  # fmt: skip
        s_breaks = path.s[np.minimum(np.arange(kap.size) * n_sub, path.n - 1)]
        self._last_edges = (path, s_breaks, kap)
        how = "restructured arc" if rec is not None else f"{kap.size} arcs"
        return LocalPlanResult(
            LocalPlanStatus.SUCCESS, PathSequence.single(path), best_score=best_score,
            restructured=rec is not None, waypoints=waypoints, kappa=kap,
            reason=f"local path of {path.length:.2f} m ({how})", **common,
        )  # fmt: skip
