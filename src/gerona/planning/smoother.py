"""Drivable paths from raw plans: any-angle pruning, a clearance-aware smoother, checks (planners' output).

Each direction segment of a plan is processed on its own with its end points held, so cusps stay cusps (and
turns on the spot, where the kinematic planner splits a path, stay where they are):

1. **Pruning** (:func:`prune`): the cell staircase of a grid plan, or the lattice steps of a kinematic one
   (its first and last motion kept), is replaced by the longest straight shortcuts that are no costlier than
   what they replace (length + w·∫cost, the planner's own objective), keep the clearance floor below and,
   for lattice plans, turn by at most 45° at a vertex.
2. **Smoothing**, for robots that turn on the spot (as Nav2's Smac smoother, but solved exactly): points
   every ``spacing_m`` minimise Σ αᵢ|pᵢ − qᵢ|² + λ Σ |pᵢ₋₁ − 2pᵢ + pᵢ₊₁|² + Σ βᵢ|pᵢ − tᵢ|², q the pruned
   plan, λ = (``smoothing_length_m``/spacing)⁴ — a bending energy, whose minimiser is a discrete cubic
   spline: the curvature is continuous — and tᵢ pulls across the path: to the middle of a door or
   corridor narrower than twice the centring clearance, elsewhere to the clearance target where a point
   has less, and back above its floor where it lost clearance (:func:`centred`). One banded solve per
   round (LAPACK ``pbsv``, which ``scipy.linalg.solveh_banded`` calls); the rest of a round, the targets
   before the solve and the floor test after it, compiled (`gerona.planning.smoother_kernels`). **Cars**
   instead get their heading averaged over a window (:func:`heading_smoothed`: clothoid-like transitions,
   the curvature never above the plan's largest), the plan kept where a point would lose clearance.
3. **Checks**: every point keeps its floor — min(the plan's clearance there, the target), at least ¾ of a
   cell, less a tolerance of a fifth of a cell (at most 1 cm, :func:`clearance_tolerance_m`: below what the
   distance field resolves) — so a smoothed path never comes closer to an obstacle than the raw plan where
   that was closer than the target; the curvature (the path's own spline, what a controller reads) stays
   within ``kappa_max``; the footprint, posed along the tangent every half cell, stays free (when a checker
   is given) and keeps the raw plan's clearance where that was below c₀ (when a clearance function is
   given: `gerona.planning.smoothing_task.ClearanceFloor`; the pull across the path centres the path's
   point, which for a box off that point can turn it in a gap). Failing checks retry with less
   smoothing, then the pruned (or raw) geometry is kept; the outcome is reported.

The yaws of the result are the tangents of the smoothed geometry (``Path.theta``), not of the raw poses.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.linalg.lapack import dpbsv

from gerona.errors import ConfigError
from gerona.path import Path, PathSequence
from gerona.planning import car_smoothing, line_checks, smoother_kernels
from gerona.planning.car_smoothing import (
    CAR_FIT_ROUNDS,
    WIDER_WINDOWS,
    heading_fits,
    heading_smoothed,
    raw_fallback,
    weave_count,
)
from gerona.planning.inflation import InflationLayer
from gerona.planning.line_checks import cross_section_picks, prune_chain
from gerona.planning.smoothing_task import (
    ClearanceFloor,
    FloatArray,
    SmootherParams,
    SmoothingTask,
    arc_lengths,
    clearance_tolerance_m,
    colliding_poses,
    end_tangents,
    floor_cap_m,
    menger_curvature,
    on_end_arc,
    path_ok,
    points_ok,
    resample,
    resample_smooth,
)

__all__ = [
    "SmootherParams",
    "SmoothingTask",
    "clearance_tolerance_m",
    "drivable_sequence",
    "end_tangents",
    "floor_cap_m",
    "heading_smoothed",
    "prune",
    "resample",
    "smooth_segment",
    "weave_count",
]


def prune(
    xy: FloatArray,
    layer: InflationLayer,
    floor_cap_m: float,
    cost_weight: float,
    keep_ends_m: float = 0.0,
    max_turn_rad: float | None = None,
    incoming: FloatArray | None = None,
) -> FloatArray:
    """Line-of-sight shortening of a polyline: from each kept vertex, the farthest later vertex reachable by
    a straight line that keeps every sample at least min(the smallest clearance of the vertices it replaces,
    ``floor_cap_m``) from obstacles, costs no more than they do (length + w·∫cost) and (``max_turn_rad``)
    turns by no more than that from the line before it (``incoming``: the direction into the first
    point). Ends are kept, and the first and last ``keep_ends_m`` of the polyline as they are."""
    if keep_ends_m > 0 and len(xy) > 2:
        s = arc_lengths(xy)
        a = int(np.searchsorted(s, keep_ends_m))
        b = int(np.searchsorted(s, s[-1] - keep_ends_m, side="right")) - 1
        if b - a < 2:
            return xy
        into = xy[a] - xy[a - 1] if a > 0 else incoming
        inner = prune(xy[a : b + 1], layer, floor_cap_m, cost_weight, 0.0, max_turn_rad, into)
        return np.vstack((xy[:a], inner, xy[b + 1 :]))
    n = len(xy)
    if n <= 2:
        return xy
    xy = np.array(xy, dtype=np.float64)  # writable and contiguous: one compiled variant of the kernel
    d = layer.clearance_at(xy)
    seg = np.hypot(*np.diff(xy, axis=0).T)
    cost = layer.cost_at(xy)
    cum = np.concatenate(([0.0], np.cumsum(seg * (1.0 + cost_weight * cost[1:]))))
    cos_max = math.cos(max_turn_rad) if max_turn_rad is not None else -2.0
    into = np.zeros(2) if incoming is None else np.asarray(incoming, dtype=np.float64)
    o = layer.grid.origin
    line_checks.ready()
    out = prune_chain(layer.dist_m, layer.obstacles, layer.cost, o.x, o.y, math.cos(o.yaw), math.sin(o.yaw),
                      layer.resolution, xy, d, cum, float(floor_cap_m), float(cost_weight),
                      0.5 * layer.resolution, cos_max, float(into[0]), float(into[1]),
                      incoming is not None)  # fmt: skip
    return xy[out]


def centred(
    p: FloatArray, layer: InflationLayer, low_m: float, high_m: float, only: NDArray[np.bool_] | None = None
) -> FloatArray:
    """Where each point of a polyline should be across the path (on its normal, within the free
    cross-section up to ``high_m`` each side): in a cross-section narrower than 2 × ``high_m`` (a door, a
    corridor) its middle (the clearance maximum); in a wider one the nearest point with a clearance of
    ``low_m`` (the point itself if it has that). ``only``: the points to look at (the others stay where
    they are). Compiled (`gerona.planning.line_checks.cross_section_picks`)."""
    n = len(p)
    at = np.flatnonzero(only) if only is not None else np.arange(n)
    out = np.array(p, dtype=np.float64)
    if not len(at) or n < 2:
        return out
    # the tangent at those points only, as np.gradient(p, axis=0) gives it: central differences / 2 inside,
    # one-sided at the ends
    lo, hi = np.maximum(at - 1, 0), np.minimum(at + 1, n - 1)
    tang = (p[hi] - p[lo]) / np.where((at > 0) & (at < n - 1), 2.0, 1.0)[:, None]
    tang /= np.maximum(np.hypot(tang[:, 0], tang[:, 1]), 1e-12)[:, None]
    normal = np.column_stack((-tang[:, 1], tang[:, 0]))
    h = 0.5 * layer.resolution
    m = max(1, math.ceil(high_m / h))
    offs = np.arange(-m, m + 1) * h  # index m is the point itself
    sub = np.empty(len(at), dtype=np.int64)
    o = layer.grid.origin
    cross_section_picks(layer.dist_m, layer.obstacles, o.x, o.y, math.cos(o.yaw), math.sin(o.yaw),
                        layer.resolution, np.ascontiguousarray(p[at], dtype=np.float64),
                        np.ascontiguousarray(normal), h, m, float(low_m), float(high_m), sub)  # fmt: skip
    out[at] = p[at] + offs[sub][:, None] * normal
    return out


class _System:
    """argmin Σ αᵢ|pᵢ − qᵢ|² + βᵢ|pᵢ − tᵢ|² + Σ_r λ_r |p_r − 2p_{r+1} + p_{r+2}|², a banded SPD system, for
    fixed q and α: what does not change with β and t is made once (:meth:`refresh` after λ changed in
    place). :meth:`solve` makes the same sums in the same order as building the bands anew each time, and
    calls the LAPACK ``pbsv`` that ``scipy.linalg.solveh_banded`` calls: the same numbers, less overhead."""

    def __init__(self, q: FloatArray, alpha: FloatArray, lam: FloatArray) -> None:
        self.alpha, self.aq, self.lam = alpha, alpha[:, None] * q, lam
        self.refresh()

    def refresh(self) -> None:
        """The off-diagonal bands and the diagonal's λ terms (zero where a sum has no such term) from λ."""
        lam, n = self.lam, len(self.alpha)
        self.d1, self.d4, self.d2 = np.zeros(n), np.zeros(n), np.zeros(n)
        self.d1[:-2], self.d4[1:-1], self.d2[2:] = lam, 4.0 * lam, lam
        self.off = np.zeros((2, n))
        self.off[1, 1:-1] += -2.0 * lam
        self.off[1, 2:] += -2.0 * lam
        self.off[0, 2:] += lam

    def solve(self, t: FloatArray, beta: FloatArray) -> FloatArray:
        ab = np.empty((3, len(beta)))
        ab[:2] = self.off
        diag = self.alpha + beta
        diag += self.d1
        diag += self.d4
        diag += self.d2
        ab[2] = diag
        _, x, info = dpbsv(ab, self.aq + beta[:, None] * t, lower=0)
        if info != 0:
            raise np.linalg.LinAlgError(f"smoother: the banded system is not positive definite (info {info})")
        return np.asarray(x)


#: Solve rounds in a row with some point below its floor after which a fit is given up (it loses clearance).
#: Measured on the depot, warehouse and tb3_sandbox (31 + 11 + 31 queries, four robots): every fit with 15 or
#: more such rounds in a row (up to 60, the rounds of a car's fit) ended with a point below its floor.
STUCK_ROUNDS = 20


def _rounds(
    q: FloatArray, fixed: NDArray[np.bool_], floor: FloatArray, task: SmoothingTask, params: SmootherParams,
    lam: float,
) -> FloatArray:  # fmt: skip
    """Solve rounds (module doc) with bending weight ``lam``; the points of the last round.

    A point is pulled across the path (along its normal, within the free cross-section) to the middle of
    a cross-section narrower than twice ``centre_clearance_m`` (a door, a corridor), or in a wider one to
    the nearest place with the clearance target if it has less (the pull fades out over the first and
    last metre of a segment, where the start or goal pose may be close to an obstacle); a point that came
    closer than its floor is pushed back along the distance gradient, 4× harder each round it stays there.
    Pulls are forces spread by the bending term, so the result stays smooth (no point is pinned). After
    :data:`STUCK_ROUNDS` rounds in a row with a point below its floor the rounds stop (the caller refuses
    the fit for the lost clearance)."""
    layer, n, tol = task.layer, len(q), clearance_tolerance_m(task.layer)
    big = 1e6 * max(1.0, lam)
    idx = np.arange(n)
    ends = np.minimum(idx, n - 1 - idx)
    alpha = np.where(fixed, big, 1.0)
    reach = np.minimum(1.0, (ends * params.spacing_m / 0.5) ** 2) * params.obstacle_weight
    strength = np.full(n, params.obstacle_weight)
    lam_r = np.full(n - 2, lam)
    system = _System(q, alpha, lam_r)
    centre = task.centre_clearance_m if task.centre_clearance_m is not None else task.clearance_target_m
    o = layer.grid.origin
    grid_args = (layer.dist_m, layer.obstacles, o.x, o.y, math.cos(o.yaw), math.sin(o.yaw), layer.resolution)
    low = float(task.clearance_target_m)
    smoother_kernels.ready()
    p = np.array(q, dtype=np.float64)  # C order, as every round's (one compiled variant of the kernels)
    t, beta = np.empty((n, 2)), np.empty(n)
    stuck = 0
    for _ in range(params.max_rounds):
        smoother_kernels.round_targets(*grid_args, p, fixed, floor, tol, float(centre), low, reach, strength,
                                       t, beta)  # fmt: skip
        new = np.ascontiguousarray(system.solve(t, beta))
        bad, moved = smoother_kernels.round_check(*grid_args, new, p, fixed, floor, strength, big)
        p = new
        sharp = _stiffen(p, lam_r, task.kappa_max, params.spacing_m)
        if sharp:
            system.refresh()
        stuck = stuck + 1 if bad else 0
        if stuck >= STUCK_ROUNDS:  # the fit will lose clearance: no more rounds for it
            break
        if not bad and not sharp and moved < 1e-4:
            break
    return p


def _stiffen(p: FloatArray, lam_r: FloatArray, kappa_max: float | None, spacing_m: float) -> bool:
    """Where the points ``p`` bend more sharply than 0.95 × ``kappa_max`` (the circle through each point and
    its neighbours), make the bending terms within 0.3 m stiffer (× 3, in place), so that the next solve
    spreads the turn over more length: the curvature bound of a car. True if any did."""
    if kappa_max is None:
        return False
    over = np.flatnonzero(menger_curvature(p) > 0.95 * kappa_max)
    if not len(over):
        return False
    w = max(1, round(0.3 / spacing_m))
    mark = np.zeros(len(lam_r) + 3, dtype=np.int64)  # +1 where a window of 2w + 1 points opens, −1 past it
    np.add.at(mark, np.maximum(over - w, 0), 1)
    np.add.at(mark, np.minimum(over + w + 1, len(mark) - 1), -1)
    hit = np.cumsum(mark)[:-1] > 0
    lam_r[hit[1:-1]] *= 3.0
    return True


def smooth_segment(
    xy: FloatArray, task: SmoothingTask, params: SmootherParams, raw: FloatArray | None = None
) -> tuple[FloatArray, str]:
    """The smoothed points of one segment and what happened (``applied`` or why it was refused).

    ``xy`` is the (pruned) plan, ``raw`` the search's (cars fall back to it); each point's floor is
    min(the plan's clearance there, the target). Robots that turn on the spot (no ``kappa_max``) get the
    least-squares smoother (module doc), with half and a quarter of the smoothing length if a check fails
    and the plan held round colliding poses (:func:`_least_squares`). Cars get the same least-squares fit
    of the pruned plan with the end headings held, over a length scale of one turning radius, accepted
    when it keeps the curvature limit, every floor and the footprint free; else :func:`heading_smoothed`
    (:func:`_heading_fits`).
    """
    q = resample(xy, params.spacing_m)
    if len(q) < 5:
        return q, "applied (too short to smooth)"
    if task.kappa_max is None:
        p, why = _least_squares(q, xy, task, params, (1.0, 0.5, 0.25))
        return (p, why) if p is not None else (q, why)
    p, why = heading_fits(xy, q, task, params, raw)
    wiggle = weave_count(p) if not why.startswith("refused") else math.inf
    if wiggle <= 1:
        return p, why
    fit = SmootherParams(params.spacing_m, min(2.0, 1.0 / task.kappa_max), params.obstacle_weight,
                         max(params.max_rounds, CAR_FIT_ROUNDS))  # fmt: skip
    ls, _ = _least_squares(q, xy, task, fit, (1.0, 0.5), holds=False)
    if ls is not None and weave_count(ls) < wiggle:
        p, why, wiggle = ls, "applied (least squares)", weave_count(ls)
    for scale in WIDER_WINDOWS:  # the lattice's weave left: average the heading over more length
        if wiggle <= 1:
            break
        wide, how = heading_fits(xy, q, task, params, raw, (scale,))
        if not how.startswith("refused") and weave_count(wide) < wiggle:
            p, why, wiggle = wide, how, weave_count(wide)
    return p, why


def _least_squares(
    q: FloatArray, xy: FloatArray, task: SmoothingTask, params: SmootherParams, scales: tuple[float, ...],
    holds: bool = True,
) -> tuple[FloatArray | None, str]:  # fmt: skip
    """The least-squares smoother (module doc) of the resampled plan ``q`` (of the polyline ``xy``) at each
    of ``scales`` × the smoothing length in turn until one passes the checks (None and why not if none
    does); ``holds``: where the footprint meets an obstacle, hold the plan round those poses and solve
    again (up to twice per scale)."""
    layer, ds, n = task.layer, params.spacing_m, len(q)
    d0 = layer.clearance_at(q)
    fixed = np.zeros(n, dtype=bool)
    fixed[0] = fixed[-1] = True
    if task.fix_heading:  # the end points' neighbours on the plan's end arcs: heading and curvature kept
        q, gap = q.copy(), float(np.hypot(*(q[1] - q[0])))
        q[1], q[-2] = on_end_arc(xy, gap, False), on_end_arc(xy, gap, True)
        fixed[1] = fixed[-2] = True
    floor = np.minimum(d0, floor_cap_m(task)) - clearance_tolerance_m(layer)
    why = ""
    for scale in scales:
        lam = (scale * params.smoothing_length_m / ds) ** 4
        held = fixed.copy()
        for attempt in range(3 if holds else 1):
            p = _rounds(q, held, floor, task, params, lam)
            lost = (layer.clearance_at(p) < floor).any()
            if task.kappa_max is not None:  # strong bending terms let points slide along the curve
                p = resample_smooth(p, ds)
            why = "refused: a smoothed point lost clearance" if lost else points_ok(p, task)
            if not why:
                note = "" if scale == 1.0 else f" (smoothing length ×{scale:g})"
                note += f", {int((held & ~fixed).sum())} points held" if attempt else ""
                return p, "applied" + note
            if "footprint" not in why:
                break
            # hold the plan (which the search checked) round the poses that collide, and solve again
            bad = colliding_poses(Path(p), task)
            if not len(bad):
                break
            w = max(1, round(0.3 / ds))
            for i in bad:
                held[max(0, i - w) : i + w + 1] = True
    return None, why


def drivable_sequence(
    seq: PathSequence, task: SmoothingTask, params: SmootherParams | None = None
) -> tuple[PathSequence, dict[str, Any]]:
    """Post-process every segment of a raw plan (module doc) and say what was done.

    Returns:
        ``(sequence, info)``: the new sequence (same segments, directions and cusps) and ``info`` with
        ``smoothing`` ("applied", or which segments kept the pruned / raw geometry and why), ``pruned_points``
        and ``raw_points``.
    """
    if not isinstance(seq, PathSequence):
        raise ConfigError(f"drivable_sequence expects a PathSequence, got {type(seq).__name__}")
    line_checks.ready()  # the cross-sections' kernel loaded once (a planner's `ready` plans reach it here)
    car_smoothing.ready()
    params = params or SmootherParams()
    layer = task.layer
    raw_all = np.vstack([np.asarray(s.xy) for s in seq])
    cap = floor_cap_m(task)
    out, notes, detail = [], [], []
    pruned_pts = 0
    for k, seg in enumerate(seq):
        raw = np.asarray(seg.xy)
        base = (
            prune(raw, layer, cap, task.cost_weight, task.keep_ends_m, task.max_turn_rad)
            if task.prune
            else raw
        )
        pruned_pts += len(base)
        seg_task = replace(task, floor=ClearanceFloor.of_raw(seg, task))
        pts, how = smooth_segment(base, seg_task, params, raw)
        detail.append(how)
        path = Path(pts, forward=seg.forward, frame=seg.frame) if how.startswith("applied") else None
        if path is None:  # the pruned geometry if it passes the checks, else the raw one
            notes.append(f"segment {k}: {how}")
            path = Path(resample(base, params.spacing_m), forward=seg.forward, frame=seg.frame)
            if path_ok(path, seg_task):
                path = raw_fallback(seg, seg_task, params)
        out.append(path)
    info = {
        "smoothing": "applied" if not notes else "; ".join(notes),
        "raw_points": len(raw_all),
        "pruned_points": pruned_pts,
        "smoothing_segments": detail,
    }
    return PathSequence(out), info
