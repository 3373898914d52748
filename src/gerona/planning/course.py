"""Planner ``course``: routes over a graph of directed lane segments (original-framework §10.6).

A course is a list of directed straight lanes ``[[x1, y1], [x2, y2]]``. Where two lanes cross (or one
ends where the next begins) a *transition* joins them: a circular arc of ``radius`` tangent to both lanes
(a fillet), or a plain continuation when they are collinear. The robot's heading on a lane is the lane's
direction; it moves along the lane driving forward, or against it in reverse. Costs (metre equivalents,
the original's parameters): lane and arc length, × ``penalty_backwards`` (2.5) when driven in reverse,
+ ``penalty_turn`` (5.0) + ``turning_straight`` (0.7) for every change of driving direction (a cusp).
Dijkstra over (lane, position, direction) finds the cheapest route; the result is split into forward
and reverse segments at the cusps.

Start and goal are joined to the nearest lane whose heading is within ``max_join_angle_rad`` (π/8) and
whose distance is ≤ ``max_join_distance_m`` (0.5 m): a pose on the lane (offset ≤ 5 cm) is used as is;
otherwise a straight merge to the lane point ``join_distance_m`` further on (start) or from the point as
far before (goal), checked against ``request.grid`` if there is one. When that straight merge collides and
the ``kinematic`` planner is available, it plans the join instead.

Differences from the original: the direct start-to-goal search (``max_distance_for_direct_try`` 7 m) is
done only with the kinematic planner available and a grid given; transitions whose tangent points do not
fit on their lanes are dropped (the original clamps them); a cusp has no extra turning piece, only its
cost; poses get the lane heading (the original's carry none).
"""

from __future__ import annotations

import dataclasses
import heapq
import itertools
import math
import time
from dataclasses import dataclass
from pathlib import Path as FsPath
from typing import Any

import numpy as np
import yaml

from gerona.core import PlanStatus, make_params
from gerona.errors import ConfigError, GeronaError
from gerona.geometry import Pose2D, wrap_angle
from gerona.path import Path, PathSequence
from gerona.planning.base import Planner, PlanRequest, PlanResult, register_planner

_TOL_M = 5e-4  # intersection tolerance (original-framework §10.6)
_ON_LANE_M = 0.05  # a pose this close to a lane starts/ends on it without a join
_ARC_STEP_RAD = math.pi / 32


@dataclass(frozen=True)
class Transition:
    """Lane ``i`` → lane ``j``: leave i at ``s_out`` (m along i), enter j at ``s_in``; ``points`` the arc
    (m, from i to j; two points for a straight continuation); ``length`` m."""

    i: int
    j: int
    s_out: float
    s_in: float
    points: np.ndarray
    length: float


@dataclass(frozen=True, eq=False)
class Course:
    """A lane graph with the original's parameters (original-framework §10.6 ``course/*``)."""

    segments: np.ndarray  # (N, 2, 2): lane k runs from segments[k, 0] to segments[k, 1], m
    radius: float = 1.0
    penalty_backwards: float = 2.5
    penalty_turn: float = 5.0
    turning_straight: float = 0.7
    resolution: float = 0.1
    frame: str = "map"

    def __post_init__(self) -> None:
        seg = np.array(self.segments, dtype=np.float64)
        if seg.ndim != 3 or seg.shape[1:] != (2, 2) or len(seg) == 0 or not np.isfinite(seg).all():
            raise ConfigError(
                f"course: segments must be a non-empty list of [[x1, y1], [x2, y2]], got {seg.shape}"
            )
        lengths = np.hypot(*(seg[:, 1] - seg[:, 0]).T)
        if (lengths < 1e-6).any():
            raise ConfigError(f"course: segment {int(np.argmin(lengths))} has zero length")
        seg.setflags(write=False)
        object.__setattr__(self, "segments", seg)
        for name, low in (("radius", 0.0), ("resolution", 0.0)):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > low):
                raise ConfigError(f"course: {name} must be > 0, got {v!r}")
        for name in ("penalty_backwards", "penalty_turn", "turning_straight"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"course: {name} must be ≥ 0, got {v!r}")
        if self.penalty_backwards < 1.0:
            raise ConfigError(f"course: penalty_backwards must be ≥ 1, got {self.penalty_backwards!r}")

    @property
    def lengths(self) -> np.ndarray:
        return np.hypot(*(self.segments[:, 1] - self.segments[:, 0]).T)

    @property
    def headings(self) -> np.ndarray:
        d = self.segments[:, 1] - self.segments[:, 0]
        return np.arctan2(d[:, 1], d[:, 0])

    def point(self, k: int, s: float) -> np.ndarray:
        a, b = self.segments[k]
        return a + (b - a) * (s / self.lengths[k])

    def transitions(self) -> list[Transition]:
        """All transitions (original-framework §10.6): crossing lanes get a fillet arc of ``radius``; a lane
        ending where a collinear one begins continues straight. Excluded: crossings at the start of i or the
        end of j, U-turns, and fillets whose tangent points do not fit on the lanes."""
        out: list[Transition] = []
        seg, lengths, heads = self.segments, self.lengths, self.headings
        for i in range(len(seg)):
            for j in range(len(seg)):
                if i != j:
                    tr = _transition(i, j, seg, lengths, heads, self.radius)
                    if tr is not None:
                        out.append(tr)
        return out


def _transition(
    i: int, j: int, seg: np.ndarray, lengths: np.ndarray, heads: np.ndarray, radius: float
) -> Transition | None:
    a_i, b_i = seg[i]
    a_j, b_j = seg[j]
    u_i, u_j = (b_i - a_i) / lengths[i], (b_j - a_j) / lengths[j]
    cross = u_i[0] * u_j[1] - u_i[1] * u_j[0]
    beta = wrap_angle(float(heads[j] - heads[i]))
    if abs(cross) < 1e-9 or abs(beta) < 1e-6:
        # parallel: only a collinear continuation, end of i = start of j
        if abs(beta) < 1e-6 and np.hypot(*(b_i - a_j)) <= _TOL_M:
            return Transition(i, j, float(lengths[i]), 0.0, np.array([b_i, a_j]), 0.0)
        return None
    w = a_j - a_i
    t_i = (w[0] * u_j[1] - w[1] * u_j[0]) / cross  # m along i
    t_j = (w[0] * u_i[1] - w[1] * u_i[0]) / cross  # m along j
    if not (-_TOL_M <= t_i <= lengths[i] + _TOL_M and -_TOL_M <= t_j <= lengths[j] + _TOL_M):
        return None
    if t_i <= _TOL_M or t_j >= lengths[j] - _TOL_M:
        return None  # the crossing is the start of i or the end of j
    if abs(beta) > math.pi - 1e-3:
        return None
    d = radius * math.tan(abs(beta) / 2.0)  # P to the tangent points, m
    s_out, s_in = t_i - d, t_j + d
    if s_out < -_TOL_M or s_in > lengths[j] + _TOL_M:
        return None
    s_out, s_in = max(s_out, 0.0), min(s_in, float(lengths[j]))
    t_pt = a_i + u_i * s_out
    normal = np.array([-u_i[1], u_i[0]]) * (1.0 if beta > 0 else -1.0)
    centre = t_pt + radius * normal
    a0 = math.atan2(t_pt[1] - centre[1], t_pt[0] - centre[0])
    n = max(1, math.ceil(abs(beta) / _ARC_STEP_RAD))
    ang = a0 + beta * np.arange(n + 1) / n
    pts = centre + radius * np.column_stack((np.cos(ang), np.sin(ang)))
    pts[-1] = a_j + u_j * s_in
    return Transition(i, j, float(s_out), float(s_in), pts, radius * abs(beta))


def load_course(source: str | FsPath | dict[str, Any]) -> Course:
    """A course from a YAML file (or an already parsed mapping).

    Keys, top level or under ``course:`` (the original's parameter namespace): ``map_segments`` (or
    ``segments``) [[[x1, y1], [x2, y2]], …] (required), ``radius`` (1.0), ``penalty: {backwards: 2.5,
    turn: 5.0}``, ``turning: {straight: 0.7}``, ``resolution`` (0.1), ``frame`` ("map").

    Raises:
        ConfigError: missing file, bad YAML, missing segments, a malformed segment (named by index), or
            a bad parameter; the message names the file and the key.
    """
    where = "course"
    if isinstance(source, dict):
        raw: Any = source
    else:
        path = FsPath(source)
        where = str(path)
        if not path.is_file():
            raise ConfigError(f"{path}: course file not found")
        try:
            raw = yaml.safe_load(path.read_text())
        except yaml.YAMLError as exc:
            raise ConfigError(f"{path}: not valid YAML: {exc}".splitlines()[0]) from None
    if isinstance(raw, dict) and isinstance(raw.get("course"), dict):
        raw = raw["course"]
    if not isinstance(raw, dict):
        raise ConfigError(f"{where}: a course must be a YAML mapping with 'map_segments'")
    segs = raw.get("map_segments", raw.get("segments"))
    if segs is None:
        raise ConfigError(f"{where}: missing key 'map_segments'")
    if not isinstance(segs, list) or not segs:
        raise ConfigError(f"{where}: key 'map_segments' must be a non-empty list, got {segs!r}")
    for k, s in enumerate(segs):
        ok = isinstance(s, list) and len(s) == 2 and all(isinstance(p, list) and len(p) == 2 for p in s)
        ok = ok and all(isinstance(v, int | float) and not isinstance(v, bool) for p in s for v in p)
        if not ok:
            raise ConfigError(f"{where}: map_segments[{k}] must be [[x1, y1], [x2, y2]], got {s!r}")
    penalty = raw.get("penalty", {}) or {}
    turning = raw.get("turning", {}) or {}
    if not isinstance(penalty, dict) or not isinstance(turning, dict):
        raise ConfigError(f"{where}: keys 'penalty' and 'turning' must be mappings")
    unknown = sorted(
        set(raw) - {"map_segments", "segments", "radius", "penalty", "turning", "resolution", "frame"}
    )
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {unknown}")
    try:
        return Course(
            np.array(segs, dtype=np.float64),
            radius=raw.get("radius", 1.0),
            penalty_backwards=penalty.get("backwards", 2.5),
            penalty_turn=penalty.get("turn", 5.0),
            turning_straight=turning.get("straight", 0.7),
            resolution=raw.get("resolution", 0.1),
            frame=raw.get("frame", "map"),
        )
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


@dataclass(frozen=True)
class CourseParams:
    """Options of the ``course`` planner (also per request in ``PlanRequest.options``).

    ``course``: a :class:`Course`, a YAML path or a mapping (required). Joins: ``max_join_distance_m``
    0.5, ``max_join_angle_rad`` π/8, ``join_distance_m`` 1.0 (merge length along the lane),
    ``kinematic_joins`` True. Direct try: ``direct_max_distance_m`` 7.0, ``direct_time_s`` 1.0.
    """

    course: Any = None
    max_join_distance_m: float = 0.5
    max_join_angle_rad: float = math.pi / 8
    join_distance_m: float = 1.0
    kinematic_joins: bool = True
    direct_max_distance_m: float = 7.0
    direct_time_s: float = 1.0

    def __post_init__(self) -> None:
        for f in ("max_join_distance_m", "max_join_angle_rad", "join_distance_m", "direct_max_distance_m"):
            v = getattr(self, f)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"course planner: {f} must be a non-negative number, got {v!r}")
        if not (isinstance(self.direct_time_s, int | float) and self.direct_time_s > 0):
            raise ConfigError(f"course planner: direct_time_s must be > 0 s, got {self.direct_time_s!r}")


@register_planner
class CoursePlanner(Planner):
    """The course planner (see the module doc)."""

    name = "course"
    Params = CourseParams

    def plan(self, request: PlanRequest) -> PlanResult:
        t0 = time.perf_counter()
        params = self.params
        if request.options:
            params = make_params(CourseParams, {**dataclasses.asdict(self.params), **request.options})
        if params.course is None:
            raise ConfigError("course planner: options['course'] is required (a Course or a YAML file)")
        course = params.course if isinstance(params.course, Course) else load_course(params.course)
        if not isinstance(request.goal, Pose2D):
            raise ConfigError("course planner: the goal must be a Pose2D (map goals are not supported)")

        def result(status: PlanStatus, reason: str, **kw: Any) -> PlanResult:
            return PlanResult(status, reason=reason, time_s=time.perf_counter() - t0, planner=self.name, **kw)

        direct = self._direct(request, params)
        if direct is not None:
            return direct
        start = _attach(course, request.start, params)
        if start is None:
            return result(PlanStatus.INVALID_START, "no lane within the join distance and angle of the start")
        goal = _attach(course, request.goal, params)
        if goal is None:
            return result(PlanStatus.INVALID_GOAL, "no lane within the join distance and angle of the goal")
        joins = []
        for pose, (k, s_on, offset), first in ((request.start, start, True), (request.goal, goal, False)):
            piece = self._join(course, request, params, pose, k, s_on, offset, first)
            if piece is None:
                status = PlanStatus.INVALID_START if first else PlanStatus.INVALID_GOAL
                return result(status, f"cannot join the {'start' if first else 'goal'} to lane {k}")
            joins.append(piece)
        (ks, ss), (kg, sg) = (joins[0][0], joins[0][1]), (joins[1][0], joins[1][1])
        route = _dijkstra(course, (ks, ss, joins[0][3]), (kg, sg, joins[1][3]))
        if route is None:
            return result(PlanStatus.NO_PATH_FOUND, f"lane {kg} cannot be reached from lane {ks}")
        cost, runs, n_nodes = route
        runs = _with_joins(runs, joins[0][2], joins[1][2])
        segments = [Path(np.array(pts), forward=fwd, frame=course.frame) for fwd, pts in runs if _moves(pts)]
        if not segments:
            return result(PlanStatus.SUCCESS, "start and goal coincide on the course", cost=0.0)
        seq = PathSequence(segments)
        cost += sum(_polyline_length(j[2]) for j in joins if j[2] is not None)
        dirs = "".join("F" if s.forward else "R" for s in seq)
        return result(
            PlanStatus.SUCCESS,
            f"route over {n_nodes} course node(s), {len(seq)} segment(s) [{dirs}]",
            path=seq,
            cost=cost,
            expansions=n_nodes,
            diagnostics={"start_lane": ks, "goal_lane": kg, "directions": dirs},
        )

    # ------------------------------------------------------------------ joins
    @staticmethod
    def _kinematic(request: PlanRequest, start: Pose2D, goal: Pose2D, budget_s: float) -> PathSequence | None:
        """A kinematic-planner path start → goal, or None (not available, no grid/robot, failure)."""
        if request.grid is None or request.robot is None:
            return None
        try:
            from gerona.planning.base import make_planner

            planner = make_planner("kinematic")
            req = PlanRequest(
                start,
                goal,
                grid=request.grid,
                robot=request.robot,
                allow_reverse=request.allow_reverse,
                time_budget_s=budget_s,
                goal_tolerance_m=request.goal_tolerance_m,
            )
            res = planner.plan(req)
        except (GeronaError, ImportError):
            return None
        return res.path if res.ok else None

    def _direct(self, request: PlanRequest, params: CourseParams) -> PlanResult | None:
        goal = request.goal
        if (
            not isinstance(goal, Pose2D)
            or request.start.distance_to(goal) >= params.direct_max_distance_m
            or not params.kinematic_joins
        ):
            return None
        t0 = time.perf_counter()
        path = self._kinematic(request, request.start, goal, params.direct_time_s)
        if path is None:
            return None
        return PlanResult(
            PlanStatus.SUCCESS,
            path=path,
            reason="direct kinematic search (start and goal are close)",
            time_s=time.perf_counter() - t0,
            planner=self.name,
            cost=path.total_length,
            diagnostics={"direct": True},
        )

    def _join(
        self,
        course: Course,
        request: PlanRequest,
        params: CourseParams,
        pose: Pose2D,
        k: int,
        s_on: float,
        offset: float,
        first: bool,
    ) -> tuple[int, float, list[np.ndarray] | None, bool] | None:
        """(lane, position, join points or None, on_lane) — None if the join is impossible."""
        if offset <= _ON_LANE_M:
            return k, s_on, None, True
        length = float(course.lengths[k])
        s = min(s_on + params.join_distance_m, length) if first else max(s_on - params.join_distance_m, 0.0)
        lane_pt = course.point(k, s)
        here = np.array([pose.x, pose.y])
        a, b = (here, lane_pt) if first else (lane_pt, here)
        n = max(1, math.ceil(float(np.hypot(*(b - a))) / course.resolution))
        pts = [a + (b - a) * (t / n) for t in range(n + 1)]
        if request.grid is not None and _collides(request.grid, np.array(pts)):
            if not params.kinematic_joins:
                return None
            lane_pose = Pose2D(float(lane_pt[0]), float(lane_pt[1]), float(course.headings[k]), pose.frame)
            seq = self._kinematic(request, pose if first else lane_pose, lane_pose if first else pose, 1.0)
            if seq is None or len(seq) != 1 or not seq[0].forward:
                return None
            pts = list(np.asarray(seq[0].xy))
        return k, s, pts, False


def _attach(course: Course, pose: Pose2D, params: CourseParams) -> tuple[int, float, float] | None:
    """Nearest lane within the join distance and angle: (lane, position m, lateral distance m)."""
    best: tuple[int, float, float] | None = None
    for k, (a, b) in enumerate(course.segments):
        if abs(wrap_angle(pose.yaw - float(course.headings[k]))) > params.max_join_angle_rad + 1e-12:
            continue
        u = (b - a) / course.lengths[k]
        s = float(np.clip((pose.x - a[0]) * u[0] + (pose.y - a[1]) * u[1], 0.0, course.lengths[k]))
        p = a + u * s
        d = math.hypot(pose.x - p[0], pose.y - p[1])
        if d <= params.max_join_distance_m + 1e-12 and (best is None or d < best[2]):
            best = (k, s, d)
    return best


def _collides(grid: Any, pts: np.ndarray) -> bool:
    from gerona.planning.postprocess import occupied_test

    return bool(occupied_test(grid, outside_is_occupied=False)(pts).any())


def _moves(pts: list[np.ndarray]) -> bool:
    return len(pts) >= 2 and _polyline_length(pts) > 1e-9


def _polyline_length(pts: list[np.ndarray] | None) -> float:
    if pts is None or len(pts) < 2:
        return 0.0
    return float(np.hypot(*np.diff(np.array(pts), axis=0).T).sum())


def _with_joins(
    runs: list[tuple[bool, list[np.ndarray]]],
    start_join: list[np.ndarray] | None,
    goal_join: list[np.ndarray] | None,
) -> list[tuple[bool, list[np.ndarray]]]:
    """Prepend/append the (forward) join pieces, merging them into adjacent forward runs."""
    runs = [(f, list(p)) for f, p in runs if _moves(p)] or [(True, [])]
    if start_join is not None:
        if runs[0][0]:
            runs[0] = (True, list(start_join) + runs[0][1][1:])
        else:
            runs.insert(0, (True, list(start_join)))
    if goal_join is not None:
        if runs[-1][0]:
            runs[-1] = (True, runs[-1][1] + list(goal_join)[1:] if runs[-1][1] else list(goal_join))
        else:
            runs.append((True, list(goal_join)))
    return runs


# ---------------------------------------------------------------------- the search
#: A node of the route search: (lane, index of a position on it, driving forward).
_Node = tuple[int, int, bool]
#: A node's predecessor and the transition taken into it (None: along its lane or a cusp).
_Link = tuple[_Node, Transition | None] | None


@dataclass(frozen=True)
class _LaneGraph:
    """The positions of a route search on each lane (its ends, the transitions' ends, the start's and the
    goal's; sorted), their indices, and the transitions out of and into each (lane, position index)."""

    positions: list[list[float]]
    index: list[dict[float, int]]
    out_of: dict[tuple[int, int], list[Transition]]
    into: dict[tuple[int, int], list[Transition]]

    @classmethod
    def build(cls, course: Course, ends: list[tuple[int, float]]) -> _LaneGraph:
        trans = course.transitions()
        pos: list[set[float]] = [{0.0, float(length)} for length in course.lengths]
        for tr in trans:
            pos[tr.i].add(tr.s_out)
            pos[tr.j].add(tr.s_in)
        for k, s in ends:
            pos[k].add(s)
        positions = [sorted(p) for p in pos]
        index = [{s: n for n, s in enumerate(p)} for p in positions]
        out_of: dict[tuple[int, int], list[Transition]] = {}
        into: dict[tuple[int, int], list[Transition]] = {}
        for tr in trans:
            out_of.setdefault((tr.i, index[tr.i][tr.s_out]), []).append(tr)
            into.setdefault((tr.j, index[tr.j][tr.s_in]), []).append(tr)
        return cls(positions, index, out_of, into)

    def successors(self, course: Course, node: _Node) -> list[tuple[_Node, float, Transition | None]]:
        """(next node, cost, transition or None) of every move out of ``node``: a cusp (turn the driving
        direction), along the lane to the next position (× ``penalty_backwards`` in reverse), a transition."""
        pb, turn = course.penalty_backwards, course.penalty_turn + course.turning_straight
        k, p, fwd = node
        succ: list[tuple[_Node, float, Transition | None]] = [((k, p, not fwd), turn, None)]
        ps = self.positions[k]
        if fwd and p + 1 < len(ps):
            succ.append(((k, p + 1, True), ps[p + 1] - ps[p], None))
        if not fwd and p > 0:
            succ.append(((k, p - 1, False), (ps[p] - ps[p - 1]) * pb, None))
        for tr in self.out_of.get((k, p), []) if fwd else self.into.get((k, p), []):
            if fwd:
                succ.append(((tr.j, self.index[tr.j][tr.s_in], True), tr.length, tr))
            else:
                succ.append(((tr.i, self.index[tr.i][tr.s_out], False), tr.length * pb, tr))
        return succ


def _dijkstra(
    course: Course, start: tuple[int, float, bool], goal: tuple[int, float, bool]
) -> tuple[float, list[tuple[bool, list[np.ndarray]]], int] | None:
    """Cheapest route between two lane positions over (lane, position, direction) nodes.

    ``start``/``goal`` are (lane, s, on_lane); a joined (off-lane) end must be driven forward there.
    Returns (cost, runs of (forward, points), number of settled nodes) or None.
    """
    graph = _LaneGraph.build(course, [start[:2], goal[:2]])
    s_node = (start[0], graph.index[start[0]][start[1]])
    g_node = (goal[0], graph.index[goal[0]][goal[1]])
    heap: list[tuple[float, int, _Node]] = []
    best: dict[_Node, float] = {}
    parent: dict[_Node, _Link] = {}
    tick = 0
    for fwd in (True, False) if start[2] else (True,):
        node = (*s_node, fwd)
        best[node], parent[node] = 0.0, None
        heapq.heappush(heap, (0.0, tick := tick + 1, node))
    done: set[_Node] = set()
    found: _Node | None = None
    while heap:
        cost, _, node = heapq.heappop(heap)
        if node in done:
            continue
        done.add(node)
        if node[:2] == g_node and (node[2] or goal[2]):
            found = node
            break
        for nxt, c, tr in graph.successors(course, node):
            nc = cost + c
            if nxt not in done and nc < best.get(nxt, math.inf) - 1e-12:
                best[nxt], parent[nxt] = nc, (node, tr)
                heapq.heappush(heap, (nc, tick := tick + 1, nxt))
    if found is None:
        return None
    return best[found], _runs(course, graph, parent, found), len(done)


def _runs(
    course: Course, graph: _LaneGraph, parent: dict[_Node, _Link], found: _Node
) -> list[tuple[bool, list[np.ndarray]]]:
    """The route's points from the start to ``found`` (along ``parent``) as runs of one driving direction
    (forward, points), split at the cusps."""
    chain = [found]
    while (link := parent[chain[-1]]) is not None:
        chain.append(link[0])
    chain.reverse()
    runs: list[tuple[bool, list[np.ndarray]]] = []
    for a, b in itertools.pairwise(chain):
        link = parent[b]
        tr = link[1] if link is not None else None
        if a[2] != b[2]:
            continue  # a cusp: the next run starts here
        if tr is not None:
            pts = list(tr.points if b[2] else tr.points[::-1])
        else:
            s0, s1 = graph.positions[a[0]][a[1]], graph.positions[b[0]][b[1]]
            n = max(1, math.ceil(abs(s1 - s0) / course.resolution))
            pts = [course.point(a[0], s0 + (s1 - s0) * t / n) for t in range(n + 1)]
        if runs and runs[-1][0] == b[2]:
            runs[-1][1].extend(pts[1:])
        else:
            runs.append((b[2], pts))
    return runs
