"""The Hybrid-A* search of the kinematic planner, in the grid's local frame (one search per request).

:class:`_HybridAStar` expands a steering lattice of exact circular arcs from the start, with the lazy
max(2-D field, Reeds–Shepp / Dubins) heuristic and analytic curve shots to the goal, and returns an
:class:`_Outcome`: the status, the reason, and the path samples from the start to the goal. Its
parameters, cost model and statuses are described in :mod:`gerona.planning.kinematic` (which builds it)
and :class:`gerona.planning.kinematic_params.KinematicParams`. Internal to the planning package.

An expansion poses and costs every primitive and checks the arcs in two compiled calls
(`gerona.planning.hybrid_kernels`, the Python loop's arithmetic: the same lattice, bit for bit); the bins'
costs, the open list, turns on the spot and the heuristics stay here.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from gerona.core import PlanStatus
from gerona.geometry import wrap_angle
from gerona.planning import footprint_clearance
from gerona.planning import hybrid_kernels as hk
from gerona.planning import reeds_shepp as rs
from gerona.planning.base import PlanRequest
from gerona.planning.footprint_check import FootprintChecker
from gerona.planning.footprint_clearance import box_clearance, checker_clearances, clearance_penalty
from gerona.planning.heuristics import curve_cost, nonholonomic_lower_bound
from gerona.planning.kinematic_field import FixedField, LazyGoalField
from gerona.planning.kinematic_params import KinematicParams
from gerona.planning.motion_models import LineShot, MotionSet, _rotation_probe, rotation_cost
from gerona.planning.pose_field import OFF_FIELD_M, PoseField, field_value

#: Largest factor by which failing shots stretch ``shot_interval``.
_MAX_BACKOFF = 8
#: Curve words tried per shot, cheapest first (the shortest one often clips an obstacle that the next
#: avoids; measured on a parking pocket: 1 → 3446 expansions, 3 → 1030, 4 → 576, more → no gain).
_SHOT_CANDIDATES = 4
Samples = tuple[list[float], list[float], list[float], list[int]]


@dataclass
class _Outcome:
    status: PlanStatus
    reason: str
    expansions: int = 0
    cost: float = math.nan
    samples: Samples | None = None
    diagnostics: dict[str, Any] = field(default_factory=dict)


@dataclass
class _SearchState:
    """The counters and candidates of one search."""

    expansions: int = 0
    shots_tried: int = 0
    shots_ok: int = 0
    lazy: int = 0
    last_shot: int = -(10**9)
    shot_h2: float = math.inf
    backoff: int = 1
    best: tuple[float, int, Any] | None = None
    map_cands: list[tuple[float, float, int]] = field(default_factory=list)
    shot_cands: list[tuple[float, int, Any]] = field(default_factory=list)
    status: PlanStatus = PlanStatus.NO_PATH_FOUND
    reason: str = ""


@dataclass
class _Nodes:
    """The search's nodes as parallel lists (pose, cost, parent, primitive, direction, steering index, bin
    key, 2-D heuristic, whether the curve bound was looked at), the cheapest cost per bin and the open
    list."""

    X: list[float]
    Y: list[float]
    TH: list[float]
    G: list[float]
    PAR: list[int]
    PRIM: list[int]
    DIR: list[int]
    STEER: list[int]
    KEY: list[int]
    H2D: list[float]
    EVAL: list[bool]
    best_g: dict[int, float]
    heap: list[tuple[float, float, int]]

    @classmethod
    def at_start(cls, search: _HybridAStar) -> _Nodes:
        """The start node alone, in the open list."""
        sx, sy, sth = search.start
        hinv = 1.0 / search.h_res_m
        h2 = search.h_field.at(int(sy * hinv) * search.h_field.width + int(sx * hinv))
        h2 = search.guided(h2, sx, sy, sth)
        steer = search.p.steer_samples // 2 if not search.unicycle else 0
        w = search.p.heuristic_weight
        return cls([sx], [sy], [sth], [0.0], [-1], [-1], [0], [steer], [-1], [h2], [False], {-1: 0.0},
                   [(w * h2, w * h2, 0)])  # fmt: skip


class _HybridAStar:
    """One search in the grid's local frame (see :mod:`gerona.planning.kinematic`): build per request,
    :meth:`run` once."""

    def __init__(
        self,
        p: KinematicParams,
        checker: FootprintChecker,
        start: tuple[float, float, float],
        goal_pose: tuple[float, float, float] | None,
        request: PlanRequest,
        *,
        motion: MotionSet,
        unicycle: bool,
        r_search_m: float,
        step_m: float,
        cell_m: float,
        coll_step_m: float,
        shot_distance_m: float,
        h_field: LazyGoalField | FixedField,
        h_res_m: float,
        goal_values: np.ndarray | None,
        deadline: float,
        cost: tuple[Any, float, int] | None = None,
        pose_field: PoseField | None = None,
    ) -> None:
        self.p, self.checker, self.start, self.goal_pose = p, checker, start, goal_pose
        self.goal_map: Any = request.goal if goal_pose is None else None
        self.goal_values = goal_values
        self.tol_m, self.tol_rad = request.goal_tolerance_m, request.goal_tolerance_rad
        self.allow_reverse = request.allow_reverse
        self.motion, self.unicycle, self.r_min = motion, unicycle, r_search_m
        self.step_m, self.cell_m = step_m, cell_m
        self.coll_step_m, self.shot_distance_m, self.deadline = coll_step_m, shot_distance_m, deadline
        self.h_field, self.h_res_m = h_field, h_res_m
        #: (flat array of w·cost per layer cell, 1 / cell size, row width), or None without a cost layer
        self.cost = cost
        self.prims = motion.prims
        self.steer_change = motion.steer_change
        self.shot_inflate = 0.5 * self.coll_step_m * (1.0 + checker.rho_max / max(self.r_min, 1e-9))
        nh_range = p.nonholonomic_range_m
        self.nh_range: float = nh_range if nh_range is not None else max(3.5 * self.r_min, 10.0 * step_m)
        self.nh_kw: dict[str, Any] = {
            "allow_reverse": self.allow_reverse,
            "penalty_backward": p.penalty_backward,
            "switch_min_m": (p.penalty_turn - 1.0) * step_m,
        }
        #: the field's values as Python floats (UNSETTLED until `h_field.at` settles a cell)
        self.hfield: Any = h_field.values  # a memoryview (indexing gives Python floats)
        #: the footprint clearance cost: w_f, c₀, and the box-centre clearance from which it is 0
        self.fp_w, self.fp_c0 = p.footprint_cost_weight, p.footprint_clearance_m
        self.fp_quick = checker.r_box + self.fp_c0
        footprint_clearance.ready()  # compiled once per process (a no-op after)
        #: the guide over the footprint's free poses (`gerona.planning.pose_field`), or None
        self.pose = pose_field.lookup() if pose_field is not None else None
        #: the primitives packed for the compiled successor step, and its constants
        self.packed = hk.PackedPrims.of(self.prims, self.steer_change)
        self.rot_prim = (self.packed.pi[:, 2] != 0).tolist()  # turns on the spot, as Python bools
        self.expand_consts = hk.expansion_consts(checker, cell_m, p.heading_bins, cost)
        self.check_arrays = checker.kernel_arrays
        hk.ready()
        rs.ready()

    def guided(self, h2: float, x: float, y: float, th: float) -> float:
        """The 2-D heuristic ``h2`` of a pose with the pose field's guide (`gerona.planning.pose_field`):
        max(h2, field) where the field reaches the pose, h2 + OFF_FIELD_M where not; h2 without a field."""
        if self.pose is None or h2 == math.inf:
            return h2
        v = field_value(self.pose, x, y, th)
        return h2 + OFF_FIELD_M if v == math.inf else max(h2, v)

    def _goal_heading_ok(self, x: float, y: float, th: float) -> bool:
        """A pose at the goal position meets the goal heading: within the tolerance, or (a unicycle) after a
        collision-free turn on the spot."""
        assert self.goal_pose is not None, "a pose goal"
        turn = wrap_angle(self.goal_pose[2] - th)
        if abs(turn) <= self.tol_rad:
            return True
        probe = _rotation_probe(self.checker, turn, self.coll_step_m)
        return self.unicycle and self.checker.arc_free(x, y, th, probe)

    def _path_cost(self, xs: np.ndarray, ys: np.ndarray, ts: np.ndarray) -> float:
        """w·∫cost ds along sampled poses (local frame), from the cost layer (0 without one), plus the
        footprint clearance cost of the pieces between them (as the lattice's: each piece's length at the
        clearance of its end pose; turns on the spot cost none)."""
        if len(xs) < 2:
            return 0.0
        ds = np.hypot(np.diff(xs), np.diff(ys))
        out = 0.0
        if self.cost is not None:
            flat, inv, width = self.cost
            ix = np.clip((np.asarray(xs) * inv).astype(np.int64), 0, width - 1)
            iy = np.clip((np.asarray(ys) * inv).astype(np.int64), 0, len(flat) // width - 1)
            c = np.asarray(flat)[iy * width + ix]
            out = float((0.5 * (c[1:] + c[:-1]) * ds).sum())
        if self.fp_w > 0.0:
            clr = checker_clearances(self.checker, xs[1:], ys[1:], ts[1:], self.fp_c0)
            out += self.fp_w * float((ds * clearance_penalty(clr, self.fp_c0)).sum())
        return out

    def _footprint_cost(self, x: float, y: float, th: float, length: float) -> float:
        """The footprint clearance cost (`KinematicParams.footprint_cost_weight`) of a motion of ``length``
        (m) ending at pose (x, y, th): 0 where the box's centre is clear by its half diagonal and c₀ (one
        look-up), else from the footprint's clearance there."""
        ch = self.checker
        c, s = math.cos(th), math.sin(th)
        fx = (x + c * ch.cx - s * ch.cy) * ch.clear_inv_res + 1.0
        fy = (y + s * ch.cx + c * ch.cy) * ch.clear_inv_res + 1.0
        w = ch.clear_w
        if 0.0 <= fx < w and 0.0 <= fy < ch.clear_h and ch.clear[int(fy) * w + int(fx)] >= self.fp_quick:
            return 0.0
        m, c0 = ch.margin_m, self.fp_c0
        clr = box_clearance(ch.blocked, ch.res, x, y, th, ch.cx, ch.cy, ch.hl - m, ch.hw - m, c0)
        return length * self.fp_w * (c0 - clr) / c0 if clr < c0 else 0.0

    def _shot(self, x: float, y: float, th: float, prev_dir: int) -> tuple[float, Any] | None:
        """(cost, shot) of a collision-free analytic way to the exact goal, or None: the cheapest free one of
        the ``_SHOT_CANDIDATES`` cheapest curve paths (Reeds–Shepp words, or Dubins without reverse) for a
        car; turn–straight–turn for a unicycle, else Dubins curves of its arc radius."""
        p, start, goal = self.p, (x, y, th), self.goal_pose
        assert goal is not None, "a pose goal"
        if self.unicycle:
            dx, dy = goal[0] - x, goal[1] - y
            length = math.hypot(dx, dy)
            if length < 1e-9:
                return None
            h = math.atan2(dy, dx)
            shot = LineShot(wrap_angle(h - th), length, wrap_angle(goal[2] - h))
            if abs(shot.turn2) <= self.tol_rad:
                shot = LineShot(shot.turn1, length, 0.0)
            if abs(shot.turn1) < 1e-3:
                shot = LineShot(0.0, length, shot.turn2)
            xs, ys, ts, _ = shot.sample(start, self.coll_step_m)
            free = self.checker.poses_free(xs, ys, ts, self.shot_inflate)
            for turn, (px, py, pth) in ((shot.turn1, start), (shot.turn2, (goal[0], goal[1], h))):
                if free and abs(turn) > 1e-9:
                    probe = _rotation_probe(self.checker, turn, self.coll_step_m)
                    free = self.checker.arc_free(px, py, pth, probe)
            if free:
                cost = length + rotation_cost(p, shot.turn1) + rotation_cost(p, shot.turn2)
                return cost + self._path_cost(xs, ys, ts), shot
            # where a turn on the spot does not fit (a goal pose by a wall): arrive on arcs (Dubins)
        paths = (rs.reeds_shepp_paths if self.allow_reverse and not self.unicycle else rs.dubins_paths)(
            start, goal, self.r_min
        )
        kw = {"penalty_backward": p.penalty_backward, "penalty_turn": p.penalty_turn,
              "penalty_steer": p.penalty_steer, "switch_step_m": self.step_m}  # fmt: skip
        costs = [curve_cost(q, prev_dir, **kw) for q in paths]
        for k in sorted(range(len(paths)), key=lambda i: (costs[i], i))[:_SHOT_CANDIDATES]:
            xs, ys, ts, _ = rs.sample_path(paths[k], start, self.coll_step_m)
            if self.checker.poses_free(xs, ys, ts, self.shot_inflate):
                return costs[k] + self._path_cost(xs, ys, ts), paths[k]
        return None

    def run(self) -> _Outcome:
        """Expand the lattice until the goal is reached, the open list runs dry or a limit is met."""
        p, goal, nodes = self.p, self.goal_pose, _Nodes.at_start(self)
        use_nh = p.nonholonomic_heuristic and goal is not None and not self.unicycle
        shots = p.analytic_expansion and goal is not None
        w, oversearch, max_exp = p.heuristic_weight, p.oversearch_distance_m, p.max_expansions
        heappush, heappop, perf = heapq.heappush, heapq.heappop, time.perf_counter
        st = _SearchState()
        heap = nodes.heap
        while heap:
            f, hf, nid = heappop(heap)
            if nid < 0:  # a shot's solution, under f = cost / w: no open node promises less
                cand = st.shot_cands[-nid - 1]
                st.best = cand if st.best is None or cand[0] < st.best[0] else st.best
                if oversearch == 0.0:
                    break
                continue
            g = nodes.G[nid]
            if g > nodes.best_g[nodes.KEY[nid]]:
                continue  # a cheaper node took this bin
            if st.best is not None and f > st.best[0] + oversearch:
                break
            if use_nh and not nodes.EVAL[nid] and self._lazy_bound(nodes, nid, hf, st):
                continue
            st.expansions += 1
            if not st.expansions & 15 and perf() > self.deadline:
                st.status = PlanStatus.TIMEOUT
                st.reason = f"time budget exhausted after {st.expansions} expansions"
                break
            if max_exp is not None and st.expansions > max_exp:
                st.reason = f"expansion limit max_expansions={max_exp} reached"
                break
            if goal is None:
                if self._map_goal(nodes, nid, st):
                    break
            elif self._pose_goal(nodes, nid, st):
                if oversearch == 0.0:
                    break
                continue
            elif shots and self._shot_due(nodes.H2D[nid], st):
                self._try_shot(nodes, nid, st, heappush, w)
            self._expand(nodes, nid)
        return self._outcome(nodes, st)

    def _lazy_bound(self, nodes: _Nodes, nid: int, hf: float, st: _SearchState) -> bool:
        """Look at the (costly) curve bound of a node once, when it first reaches the top of the open list;
        True if it raised the node's f (the node went back into the open list)."""
        nodes.EVAL[nid] = True
        h2 = nodes.H2D[nid]
        if h2 >= self.nh_range:
            return False
        assert self.goal_pose is not None, "a pose goal"
        st.lazy += 1
        pose = (nodes.X[nid], nodes.Y[nid], nodes.TH[nid])
        bound = nonholonomic_lower_bound(pose, self.goal_pose, self.r_min, nodes.DIR[nid], **self.nh_kw)
        hn = self.p.heuristic_weight * max(h2, bound)
        if hn > hf + 1e-9:
            heapq.heappush(nodes.heap, (nodes.G[nid] + hn, hn, nid))
            return True
        return False

    def _map_goal(self, nodes: _Nodes, nid: int, st: _SearchState) -> bool:
        """Record node ``nid`` as a candidate if it lies on a goal-map cell; True once there are enough."""
        assert self.goal_values is not None, "a goal map's values"
        v = self.goal_values[int(nodes.Y[nid] / self.checker.res), int(nodes.X[nid] / self.checker.res)]
        if not math.isfinite(v):
            return False
        st.map_cands.append((-v if self.goal_map.prefer == "value" else 0.0, nodes.G[nid], nid))
        return len(st.map_cands) >= self.goal_map.min_candidates

    def _pose_goal(self, nodes: _Nodes, nid: int, st: _SearchState) -> bool:
        """Whether node ``nid`` meets the pose goal (position and heading tolerance); if so it becomes a
        candidate (from the start itself: a shot to the exact goal)."""
        x, y, th, g = nodes.X[nid], nodes.Y[nid], nodes.TH[nid], nodes.G[nid]
        goal = self.goal_pose
        assert goal is not None, "a pose goal"
        if (x - goal[0]) ** 2 + (y - goal[1]) ** 2 > self.tol_m**2 or not self._goal_heading_ok(x, y, th):
            return False
        shot = self._shot(x, y, th, nodes.DIR[nid]) if nid == 0 else None  # at the start: the exact goal
        turn = wrap_angle(goal[2] - th)
        extra = rotation_cost(self.p, turn) if self.unicycle and abs(turn) > self.tol_rad else 0.0
        cand = (shot[0], 0, shot[1]) if shot is not None else (g + extra, nid, None)
        st.best = cand if st.best is None or cand[0] < st.best[0] else st.best
        return True

    def _shot_due(self, h2: float, st: _SearchState) -> bool:
        """A shot is tried within ``shot_distance_m`` of the goal: whenever the search is closer to it than at
        any shot before, else every ``shot_interval`` expansions (stretched by failures)."""
        if h2 > self.shot_distance_m:
            return False
        due = st.expansions - st.last_shot >= self.p.shot_interval * st.backoff
        return h2 < st.shot_h2 - self.step_m or due

    def _try_shot(self, nodes: _Nodes, nid: int, st: _SearchState, heappush: Any, w: float) -> None:
        """Try an analytic shot from node ``nid``; a free one waits in the open list under f = cost / w."""
        st.last_shot, st.shot_h2 = st.expansions, min(st.shot_h2, nodes.H2D[nid])
        st.shots_tried += 1
        shot = self._shot(nodes.X[nid], nodes.Y[nid], nodes.TH[nid], nodes.DIR[nid])
        if shot is None:
            st.backoff = min(_MAX_BACKOFF, 2 * st.backoff)
            return
        st.shots_ok += 1
        # taken once no node's f = g + w·h is lower, i.e. its cost is within w × (w × the optimum) — at
        # once unless a node close to the goal promises clearly better
        g = nodes.G[nid]
        st.shot_cands.append((g + shot[0], nid, shot[1]))
        heappush(nodes.heap, ((g + shot[0]) / w, -1.0, -len(st.shot_cands)))

    def _candidates(
        self, best_g: dict[int, float], x: float, y: float, th: float, g: float, pd: int, last_steer: int
    ) -> tuple[list[list[float]], list[list[int]], list[int], dict[int, bool]]:
        """Every primitive from a node posed and costed (`gerona.planning.hybrid_kernels.successors`: rows
        (x, y, θ, cost) and (kind, direction, bin key)), the primitives whose bin does not hold them cheaper
        (in order; a bin's cost only falls while the node expands), and for the arcs among them that one
        look-up did not prove free, whether they are (one `hybrid_kernels.arcs_free` call)."""
        pk, ch = self.packed, self.checker
        kf, ki, costs = self.expand_consts
        after_turn = last_steer >= self.motion.n_steer
        hk.successors(x, y, th, g, pd, after_turn, pk.steer_change[last_steer], pk.pf, pk.pi, kf, ki,
                      ch.clear_np, costs, pk.out_f, pk.out_i)  # fmt: skip
        poses, kinds = pk.out_f.tolist(), pk.out_i.tolist()
        cands, todo, n_todo, rot_prim = [], pk.todo, 0, self.rot_prim
        for k, (kind, _, key) in enumerate(kinds):
            if kind == hk.SKIP:
                continue
            old = best_g.get(key)
            if old is not None and old <= poses[k][3]:
                continue
            cands.append(k)
            if kind == hk.CHECK and not rot_prim[k]:
                todo[n_todo] = k
                n_todo += 1
        arc_ok: dict[int, bool] = {}
        if n_todo:
            hk.arcs_free(*self.check_arrays, x, y, th, todo, n_todo, pk.pf, pk.pi, pk.samples, pk.ok)
            arc_ok = dict(zip(todo[:n_todo].tolist(), pk.ok[:n_todo].tolist(), strict=True))
        return poses, kinds, cands, arc_ok

    def _expand(self, nodes: _Nodes, nid: int) -> None:  # the hot loop: locals bound for speed
        """Push the successors of node ``nid`` that are new or cheaper in their bin and collision-free
        (:meth:`_candidates`), in the primitives' order; turns on the spot checked beyond what the
        footprint's `TurnTable` proves free."""
        ch = self.checker
        hfield, h_at, hinv, hw = self.hfield, self.h_field.at, 1.0 / self.h_res_m, self.h_field.width
        fp_w, guided, w = self.fp_w > 0.0, self.pose is not None, self.p.heuristic_weight
        best_g, heap, push = nodes.best_g, nodes.heap, heapq.heappush
        X, Y, TH, G, PAR, PRIM, DIR, STEER, KEY, H2D, EVAL = (
            nodes.X, nodes.Y, nodes.TH, nodes.G, nodes.PAR, nodes.PRIM, nodes.DIR, nodes.STEER, nodes.KEY,
            nodes.H2D, nodes.EVAL,
        )  # fmt: skip
        x, y, th = X[nid], Y[nid], TH[nid]
        poses, kinds, cands, arc_ok = self._candidates(best_g, x, y, th, G[nid], DIR[nid], STEER[nid])
        if not cands:
            return
        rot_prim = self.rot_prim
        table = ch.turn_table()
        turns: list[float] | None = None  # free turn each way (table, then checked), failed turn each way
        prims = self.prims
        for k in cands:
            nx, ny, nth, g2 = poses[k]
            kind, nd, key = kinds[k]
            old = best_g.get(key)
            if old is not None and old <= g2:
                continue
            prim = prims[k]
            if kind == hk.CHECK:
                if rot_prim[k]:  # how far it may turn each way, once per node; the poses beyond that checked
                    eth, probe = prim[5], prim[9]
                    if turns is None:
                        turns = [*table.free_turns(x, y, th), math.inf, math.inf]
                    side, angle = (0 if eth > 0 else 1), abs(eth)
                    if angle >= turns[2 + side]:
                        continue  # a shorter turn this way met the map: this one sweeps through it too
                    if angle > turns[side]:
                        if not ch.turn_free(x, y, th, probe, turns[side]):
                            turns[2 + side] = angle
                            continue
                        turns[side] = angle  # free up to here: a longer turn checks only beyond it
                elif not arc_ok[k]:
                    continue
            plen = prim[13]
            if fp_w and plen:
                extra = self._footprint_cost(nx, ny, nth, plen)
                if extra:
                    g2 += extra
                    if old is not None and old <= g2:
                        continue
            hcell = int(ny * hinv) * hw + int(nx * hinv)
            h2n = hfield[hcell]
            if h2n < 0.0:  # not settled yet: the field settles (or bounds) it now
                h2n = h_at(hcell)
            if h2n == math.inf:
                continue
            h2n = self.guided(h2n, nx, ny, nth) if guided else h2n  # the free poses' guide, if any
            best_g[key] = g2
            X.append(nx)
            Y.append(ny)
            TH.append(nth)
            G.append(g2)
            PAR.append(nid)
            PRIM.append(k)
            DIR.append(nd)
            STEER.append(prim[1])
            KEY.append(key)
            H2D.append(h2n)
            EVAL.append(False)
            push(heap, (g2 + w * h2n, w * h2n, len(X) - 1))

    def _outcome(self, nodes: _Nodes, st: _SearchState) -> _Outcome:
        """The search's result: the cheapest candidate's samples, or why there is none."""
        diag: dict[str, Any] = {
            "expansions": st.expansions,
            "nodes": len(nodes.X),
            "shots_tried": st.shots_tried,
            "shots_ok": st.shots_ok,
            "curve_bounds": st.lazy,
        }
        best = st.best
        if st.map_cands:
            _, g, nid = min(st.map_cands)
            best = (g, nid, None)
            diag["goal_candidates"] = len(st.map_cands)
        first = min(st.shot_cands, key=lambda c: c[0]) if st.shot_cands else None
        if first is not None and (best is None or first[0] < best[0]):  # stopped before it was popped
            best = first
        if best is None:
            why = st.reason or (
                f"open list exhausted after {st.expansions} expansions: no collision-free way to the goal"
            )
            return _Outcome(st.status, why, st.expansions, diagnostics=diag)
        cost, nid, shot = best
        diag["goal_reached_by"] = "analytic shot" if shot is not None else ("lattice" if nid else "start")
        how = "an analytic curve shot" if shot is not None else "the lattice"
        note = " (time budget exhausted; best candidate so far)" if st.status is PlanStatus.TIMEOUT else ""
        why = f"goal reached via {how} after {st.expansions} expansions{note}"
        samples = self._samples(nid, shot, nodes.X, nodes.Y, nodes.TH, nodes.PAR, nodes.PRIM)
        return _Outcome(PlanStatus.SUCCESS, why, st.expansions, cost, samples, diag)

    def _samples(self, nid: int, shot: Any, X: list[float], Y: list[float], TH: list[float],
                 PAR: list[int], PRIM: list[int]) -> Samples:  # fmt: skip
        """Poses every ≤ ``path_step_m`` along the motions from the start to node ``nid`` (each primitive's
        exact output samples), then along the shot; each with the direction of the motion into it (turns
        on the spot take the direction of the motion that follows)."""
        chain = []
        while nid >= 0:
            chain.append(nid)
            nid = PAR[nid]
        chain.reverse()
        xs, ys, ts, ds = [X[0]], [Y[0]], [TH[0]], [0]
        for k in chain[1:]:
            prim = self.prims[PRIM[k]]
            dx, dy, dth = prim[-1]
            q = PAR[k]
            c, s = math.cos(TH[q]), math.sin(TH[q])
            xs += (X[q] + c * dx - s * dy).tolist()
            ys += (Y[q] + s * dx + c * dy).tolist()
            ts += (TH[q] + dth).tolist()
            ds += [prim[0]] * len(dx)
        if shot is not None:
            e = chain[-1]
            pose, step = (X[e], Y[e], TH[e]), self.p.path_step_m
            line = isinstance(shot, LineShot)
            sx, sy, st, sd = shot.sample(pose, step) if line else rs.sample_path(shot, pose, step)
            xs += sx[1:].tolist()
            ys += sy[1:].tolist()
            ts += st[1:].tolist()
            ds += [int(v) for v in sd[1:]]
        nxt = 1  # turns on the spot (0) take the next motion's direction; a trailing one the last one's
        for i in range(len(ds) - 1, -1, -1):
            if ds[i]:
                nxt = ds[i]
            else:
                ds[i] = nxt
        return xs, ys, ts, ds
