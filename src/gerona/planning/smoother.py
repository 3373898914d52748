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
   round (``scipy.linalg.solveh_banded``). **Cars** instead get their heading averaged over a window
   (:func:`heading_smoothed`: clothoid-like transitions, the curvature never above the plan's largest), the
   plan kept where a point would lose clearance.
3. **Checks**: every point keeps its floor — min(the plan's clearance there, the target), at least ¾ of a
   cell, less a tolerance of a fifth of a cell (at most 1 cm, :func:`clearance_tolerance_m`: below what the
   distance field resolves) — so a smoothed path never comes closer to an obstacle than the raw plan where
   that was closer than the target; the curvature (the path's own spline, what a controller reads) stays
   within ``kappa_max``; the footprint, posed along the tangent every half cell, stays free (when a checker
   is given). Failing checks retry with less smoothing, then the pruned (or raw) geometry is kept; the
   outcome is reported.

The yaws of the result are the tangents of the smoothed geometry (``Path.theta``), not of the raw poses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage
from scipy.interpolate import CubicSpline
from scipy.linalg import solveh_banded

from gerona.errors import ConfigError
from gerona.path import Path, PathSequence
from gerona.planning.footprint_check import dense_poses
from gerona.planning.inflation import InflationLayer
from gerona.planning.line_checks import line_clearance_cost

FloatArray = NDArray[np.float64]


def _positive(name: str, v: Any) -> None:
    if not (isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) and v > 0):
        raise ConfigError(f"smoother: {name} must be a positive number, got {v!r}")


@dataclass(frozen=True)
class SmootherParams:
    """Settings of the post-processor (the planners' ``smoother_*`` options map here).

    Attributes:
        spacing_m: point spacing of the result (m).
        smoothing_length_m: ℓ, the length scale of the bending term (m): λ = (ℓ/spacing)⁴; features shorter
            than about 2πℓ are smoothed out (corners become curves of radius ≈ ℓ where there is room).
        obstacle_weight: β, the weight of the push away from obstacles relative to the plan term.
        max_rounds: solve rounds at most.
    """

    spacing_m: float = 0.1
    smoothing_length_m: float = 0.6
    obstacle_weight: float = 4.0
    max_rounds: int = 25

    def __post_init__(self) -> None:
        for name in ("spacing_m", "smoothing_length_m", "obstacle_weight"):
            _positive(name, getattr(self, name))
        if not (isinstance(self.max_rounds, int) and self.max_rounds >= 1):
            raise ConfigError(f"smoother: max_rounds must be an integer ≥ 1, got {self.max_rounds!r}")


@dataclass(frozen=True)
class SmoothingTask:
    """What the post-processor needs to know about the robot and the plan.

    Attributes:
        layer: the inflation layer planned on (clearances, costs).
        clearance_target_m: keep at least this clearance (m, from the path point) where the plan did.
        centre_clearance_m: pull the path across to this clearance where it has less, or to the middle
            of a narrower cross-section (None: ``clearance_target_m``).
        kappa_max: largest |κ| (1/m) of the result, None for no limit (robots that turn on the spot).
        fix_heading: hold the heading at every segment end (car-like robots: start, goal and cusps).
        prune: shorten the plan by line of sight first (grid plans, unicycle lattice plans).
        keep_ends_m: pruning keeps this much of the plan at each segment end as it is.
        max_turn_rad: pruning never makes a corner sharper than this (None: any).
        cost_weight: w of the planner's objective length + w·∫cost ds (used by pruning).
        pose_free: ``pose_free(x, y, yaw, inflate_m) -> bool`` over arrays (a footprint checker's
            ``poses_free`` in world coordinates), or None.
    """

    layer: InflationLayer
    clearance_target_m: float
    centre_clearance_m: float | None = None
    kappa_max: float | None = None
    fix_heading: bool = False
    prune: bool = False
    keep_ends_m: float = 0.0
    max_turn_rad: float | None = None
    cost_weight: float = 0.0
    pose_free: Any = None


# ---------------------------------------------------------------------- helpers
def resample(xy: FloatArray, spacing_m: float) -> FloatArray:
    """Points every ``spacing_m`` of arc length along the polyline (equal spacing, ends kept)."""
    d = np.hypot(*np.diff(xy, axis=0).T)
    s = np.concatenate(([0.0], np.cumsum(d)))
    n = max(2, math.ceil(s[-1] / spacing_m - 1e-9) + 1)
    t = np.linspace(0.0, s[-1], n)
    return np.column_stack((np.interp(t, s, xy[:, 0]), np.interp(t, s, xy[:, 1])))


def resample_smooth(xy: FloatArray, spacing_m: float) -> FloatArray:
    """Points every ``spacing_m`` of (chord) length along the cubic spline through the polyline's points
    (ends kept): unlike :func:`resample`, the new points stay on the smooth curve, so its curvature is not
    disturbed by chord corners."""
    s = _arc(xy)
    keep = np.concatenate(([True], np.diff(s) > 1e-9))
    xy, s = xy[keep], s[keep]
    if len(xy) < 4:
        return resample(xy, spacing_m)
    n = max(2, math.ceil(s[-1] / spacing_m - 1e-9) + 1)
    return np.asarray(CubicSpline(s, xy, axis=0, bc_type="natural")(np.linspace(0.0, s[-1], n)))


def menger_curvature(xy: FloatArray) -> FloatArray:
    """|κ| (1/m) at each point from the circle through it and its neighbours (0 at the ends)."""
    out = np.zeros(len(xy))
    if len(xy) < 3:
        return out
    a, b, c = xy[:-2], xy[1:-1], xy[2:]
    ab, bc, ca = (np.hypot(*(q - r).T) for q, r in ((b, a), (c, b), (a, c)))
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    den = ab * bc * ca
    out[1:-1] = np.where(den > 1e-15, 2.0 * np.abs(cross) / np.maximum(den, 1e-300), 0.0)
    return out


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
        s = _arc(xy)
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
    d = layer.clearance_at(xy)
    seg = np.hypot(*np.diff(xy, axis=0).T)
    cost = layer.cost_at(xy)
    cum = np.concatenate(([0.0], np.cumsum(seg * (1.0 + cost_weight * cost[1:]))))
    step = 0.5 * layer.resolution
    cos_max = math.cos(max_turn_rad) if max_turn_rad is not None else -2.0

    def ok(i: int, j: int, span_min: float, into: FloatArray | None) -> bool:
        if j == i + 1:
            return True
        v = xy[j] - xy[i]
        length = math.hypot(*v)
        if into is not None and cos_max > -1.0:
            norm = math.hypot(*into) * length
            if norm > 1e-12 and float(into @ v) / norm < cos_max:
                return False
        dmin, cmean = line_clearance_cost(layer, xy[i], xy[j], step)
        if dmin < min(span_min, floor_cap_m) - 1e-9:
            return False
        return length * (1.0 + cost_weight * cmean) <= cum[j] - cum[i] + 1e-9

    out = [0]
    i, into = 0, incoming
    while i < n - 1:
        run_min = np.minimum.accumulate(d[i:])
        best, k = i + 1, 1
        while i + 2 * k < n and ok(i, i + 2 * k, float(run_min[2 * k]), into):  # gallop
            best, k = i + 2 * k, 2 * k
        lo, hi = best, min(n - 1, i + 2 * k)
        if hi > lo and ok(i, hi, float(run_min[hi - i]), into):
            lo = hi
        while hi - lo > 1:  # bisect between the last good and the first bad
            mid = (lo + hi) // 2
            if ok(i, mid, float(run_min[mid - i]), into):
                lo = mid
            else:
                hi = mid
        into = xy[lo] - xy[i]
        i = lo
        out.append(i)
    return xy[out]


def centred(p: FloatArray, layer: InflationLayer, low_m: float, high_m: float) -> FloatArray:
    """Where each point of a polyline should be across the path (on its normal, within the free
    cross-section up to ``high_m`` each side): in a cross-section narrower than 2 × ``high_m`` (a door, a
    corridor) its middle (the clearance maximum); in a wider one the nearest point with a clearance of
    ``low_m`` (the point itself if it has that)."""
    tang = np.gradient(p, axis=0)
    tang /= np.maximum(np.hypot(tang[:, 0], tang[:, 1]), 1e-12)[:, None]
    normal = np.column_stack((-tang[:, 1], tang[:, 0]))
    h = 0.5 * layer.resolution
    m = max(1, math.ceil(high_m / h))
    offs = np.arange(-m, m + 1) * h  # column m is the point itself
    pts = p[:, None, :] + offs[None, :, None] * normal[:, None, :]
    d = layer.clearance_at(pts.reshape(-1, 2)).reshape(len(p), -1)
    open_ = d > h  # the free cross-section: from the point outwards until an obstacle
    right = np.cumprod(open_[:, m::-1], axis=1)[:, ::-1].astype(bool)
    left = np.cumprod(open_[:, m:], axis=1).astype(bool)
    free = np.concatenate((right[:, :-1], left), axis=1)
    best = np.where(free, d, -np.inf)
    narrow = best.max(axis=1) < high_m
    ok = free & (d >= low_m)
    pick = np.where(
        ~narrow & ok.any(axis=1),
        np.argmin(np.where(ok, np.abs(offs)[None, :], np.inf), axis=1),
        np.argmax(best, axis=1),
    )
    pick = np.where(free[:, m], pick, m)  # a point already in an obstacle stays (its floor pushes it)
    return p + offs[pick][:, None] * normal


def _solve(q: FloatArray, t: FloatArray, alpha: FloatArray, beta: FloatArray, lam: FloatArray) -> FloatArray:
    """argmin Σ αᵢ|pᵢ − qᵢ|² + βᵢ|pᵢ − tᵢ|² + Σ_r λ_r |p_r − 2p_{r+1} + p_{r+2}|² (banded SPD system)."""
    n = len(q)
    ab = np.zeros((3, n))
    ab[2] = alpha + beta
    ab[2, :-2] += lam
    ab[2, 1:-1] += 4.0 * lam
    ab[2, 2:] += lam
    ab[1, 1:-1] += -2.0 * lam
    ab[1, 2:] += -2.0 * lam
    ab[0, 2:] += lam
    rhs = alpha[:, None] * q + beta[:, None] * t
    return solveh_banded(ab, rhs, check_finite=False)


# ---------------------------------------------------------------------- one segment
def _end_arc(a: FloatArray, b: FloatArray, c: FloatArray) -> tuple[FloatArray, float]:
    """(unit tangent at ``a``, signed curvature) of the circle through a, b, c (a line if collinear)."""
    u, v = b - a, c - a
    chord = u / max(math.hypot(*u), 1e-12)
    cross = u[0] * v[1] - u[1] * v[0]
    den = math.hypot(*u) * math.hypot(*v) * math.hypot(*(c - b))
    if den < 1e-15:
        return chord, 0.0
    kappa = 2.0 * cross / den
    half = 0.5 * kappa * math.hypot(*u)  # the chord a→b turns by half the arc angle from a's tangent
    cs, sn = math.cos(-half), math.sin(-half)
    return np.array([cs * chord[0] - sn * chord[1], sn * chord[0] + cs * chord[1]]), kappa


def end_tangents(xy: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Unit tangents (in the driving order) at the first and the last point of a polyline sampled from a
    smooth curve: those of the circle through the three end points (exact on sampled arcs)."""
    if len(xy) < 3:
        t = (xy[-1] - xy[0]) / max(math.hypot(*(xy[-1] - xy[0])), 1e-12)
        return t, t
    return _end_arc(xy[0], xy[1], xy[2])[0], -_end_arc(xy[-1], xy[-2], xy[-3])[0]


def _on_end_arc(xy: FloatArray, ds: float, last: bool) -> FloatArray:
    """The point ``ds`` of arc length from the first (or the last) point along its end circle."""
    pts = xy[::-1] if last else xy
    if len(pts) < 3:
        t = (pts[1] - pts[0]) / max(math.hypot(*(pts[1] - pts[0])), 1e-12)
        return pts[0] + ds * t
    t, k = _end_arc(pts[0], pts[1], pts[2])
    a = k * ds
    chord = ds if abs(a) < 1e-9 else 2.0 * math.sin(0.5 * a) / k
    cs, sn = math.cos(0.5 * a), math.sin(0.5 * a)
    return pts[0] + chord * np.array([cs * t[0] - sn * t[1], sn * t[0] + cs * t[1]])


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
    Pulls are forces spread by the bending term, so the result stays smooth (no point is pinned)."""
    layer, n, tol = task.layer, len(q), clearance_tolerance_m(task.layer)
    big = 1e6 * max(1.0, lam)
    idx = np.arange(n)
    ends = np.minimum(idx, n - 1 - idx)
    alpha = np.where(fixed, big, 1.0)
    reach = np.minimum(1.0, (ends * params.spacing_m / 0.5) ** 2) * params.obstacle_weight
    strength = np.full(n, params.obstacle_weight)
    lam_r = np.full(n - 2, lam)
    centre = task.centre_clearance_m if task.centre_clearance_m is not None else task.clearance_target_m
    p = q.copy()
    for _ in range(params.max_rounds):
        d = layer.clearance_at(p)
        back = (d < floor + tol) & ~fixed
        pull = ~back & ~fixed & (reach > 0) & (d < centre - tol)
        t = p.copy()
        beta = np.zeros(n)
        if back.any():
            g = layer.clearance_gradient(p[back])
            t[back] = p[back] + (floor[back] + 2.0 * tol - d[back])[:, None] * g
            beta[back] = strength[back]
        if pull.any():
            aim = centred(p, layer, task.clearance_target_m, centre)
            pull &= np.hypot(*(aim - p).T) > tol
            t[pull] = aim[pull]
            beta[pull] = 6.0 * reach[pull]
        new = _solve(q, t, alpha, beta, lam_r)
        bad = (layer.clearance_at(new) < floor) & ~fixed
        strength[bad] = np.minimum(strength[bad] * 4.0, big)
        moved = float(np.abs(new - p).max())
        p = new
        sharp = _stiffen(p, lam_r, task.kappa_max, params.spacing_m)
        if not bad.any() and not sharp and moved < 1e-4:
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
    hit = np.zeros(len(lam_r) + 2, dtype=bool)
    for i in over:
        hit[max(0, i - w) : i + w + 1] = True
    lam_r[hit[1:-1]] *= 3.0
    return True


def heading_smoothed(
    xy: FloatArray,
    window_m: float,
    spacing_m: float,
    passes: int = 3,
    hold_at: FloatArray | None = None,
    narrow_at: FloatArray | None = None,
) -> FloatArray:
    """A curvature-continuous version of a car's plan with the same end poses (clothoid-like transitions).

    The heading θ(s) is averaged over ``window_m`` of arc length ``passes`` times (a box filter repeated:
    nearly Gaussian, it removes a lattice's steering zig-zag; the window shrinks to nothing at the ends, so
    the end headings and curvatures stay); the positions are integrated from it, and the small end offset
    is spread with a smootherstep (zero slope and second derivative at both ends, so the end headings and
    curvatures stay). Each pass makes the
    curvature a window mean of the one before: continuous, and never larger in magnitude than the plan's
    largest (up to the tiny curvature of the end correction). Points every ``spacing_m`` (the last gap
    equal), exactly on the integrated curve. ``hold_at``: arc lengths (fractions of the total) where the
    window shrinks to nothing as at the ends (the plan is kept there, e.g. where it passes an obstacle
    close). ``narrow_at``: arc lengths (fractions of the total) where the window is halved (each repeated
    entry within a quarter window halves it again) and from where it grows by half the distance: a corner
    there is cut less, and the curvature stays continuous."""
    d = np.diff(xy, axis=0)
    lengths = np.hypot(d[:, 0], d[:, 1])
    ok = lengths > 1e-9
    d, lengths = d[ok], lengths[ok]
    nodes = np.concatenate(([0.0], np.cumsum(lengths)))
    total = float(nodes[-1])
    chord = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    t0, t1 = end_tangents(xy)
    th0 = chord[0] + math.remainder(math.atan2(t0[1], t0[0]) - chord[0], 2 * math.pi)
    th1 = chord[-1] + math.remainder(math.atan2(t1[1], t1[0]) - chord[-1], 2 * math.pi)
    knots = np.concatenate(([0.0], 0.5 * (nodes[:-1] + nodes[1:]), [total]))
    heads = np.concatenate(([th0], chord, [th1]))
    n_out = max(2, math.ceil(total / spacing_m - 1e-9) + 1)
    fine = 4 * (n_out - 1) + 1
    u = np.linspace(0.0, total, fine)
    theta = np.interp(u, knots, heads)
    half = np.minimum(0.5 * window_m, np.minimum(u, total - u))
    if narrow_at is not None and len(narrow_at):
        at = np.asarray(narrow_at) * total
        # k entries within a quarter window of each other: the window there 2^-k as wide, growing by half
        # the distance from it (so that no wider window nearby reaches over the place)
        count = (np.abs(at[:, None] - at[None, :]) <= 0.25 * window_m).sum(axis=1)
        cap = (0.5 ** count)[None, :] * 0.5 * window_m + 0.5 * np.abs(u[:, None] - at[None, :])
        half = np.minimum(half, cap.min(axis=1))
    if hold_at is not None and len(hold_at):
        near = np.min(np.abs(u[:, None] - np.asarray(hold_at)[None, :] * total), axis=1)
        half = np.minimum(half, 0.5 * near)
    theta = _box_passes(theta, u, half, passes)
    mid = 0.5 * (theta[1:] + theta[:-1])
    step = np.diff(u)
    moves = np.column_stack((step * np.cos(mid), step * np.sin(mid)))
    p = np.vstack((xy[:1], xy[0] + np.cumsum(moves, axis=0)))
    t = u / total
    p += (t * t * t * (10.0 - 15.0 * t + 6.0 * t * t))[:, None] * (xy[-1] - p[-1])
    return p[::4]


def _box_passes(v: FloatArray, u: FloatArray, half: FloatArray, passes: int) -> FloatArray:
    """``v`` (sampled at increasing ``u``) averaged ``passes`` times over [u − half, u + half] (the mean of
    the linear interpolant; points with no width keep their value)."""
    a, b = u - half, u + half
    wide = b - a > 1e-9
    du = np.diff(u)
    for _ in range(passes):
        integral = np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * du)))
        mean = v.copy()
        mean[wide] = (np.interp(b[wide], u, integral) - np.interp(a[wide], u, integral)) / (b - a)[wide]
        v = mean
    return v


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
    p, why = _heading_fits(xy, q, task, params, raw)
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
        wide, how = _heading_fits(xy, q, task, params, raw, (scale,))
        if not how.startswith("refused") and weave_count(wide) < wiggle:
            p, why, wiggle = wide, how, weave_count(wide)
    return p, why


def weave_count(xy: FloatArray) -> int:
    """The most curvature sign changes (where |κ| > 0.05 1/m, `gerona.planning.metrics`) in any 2 m of the
    path through ``xy``, its first and last half metre (where cusps are) left out."""
    from gerona.planning.metrics import CUSP_MARGIN_M, WINDOW_M, sign_change_positions

    path = Path(xy)
    if path.n < 3:
        return 0
    pos = np.asarray(sign_change_positions(path.s, path.kappa, CUSP_MARGIN_M, path.length - CUSP_MARGIN_M))
    if not len(pos):
        return 0
    return int((np.searchsorted(pos, pos + WINDOW_M, side="left") - np.arange(len(pos))).max())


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
        q[1], q[-2] = _on_end_arc(xy, gap, False), _on_end_arc(xy, gap, True)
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
            why = "refused: a smoothed point lost clearance" if lost else _path_ok(Path(p), task)
            if not why:
                note = "" if scale == 1.0 else f" (smoothing length ×{scale:g})"
                note += f", {int((held & ~fixed).sum())} points held" if attempt else ""
                return p, "applied" + note
            if "footprint" not in why:
                break
            # hold the plan (which the search checked) round the poses that collide, and solve again
            bad = _colliding(Path(p), task)
            if not len(bad):
                break
            w = max(1, round(0.3 / ds))
            for i in bad:
                held[max(0, i - w) : i + w + 1] = True
    return None, why


def _heading_fits(
    xy: FloatArray, q: FloatArray, task: SmoothingTask, params: SmootherParams, raw: FloatArray | None,
    scales: tuple[float, ...] = (1.0, 0.5, 0.25, 0.05),
) -> tuple[FloatArray, str]:  # fmt: skip
    """A car's plan smoothed in the heading (:func:`heading_smoothed`) over a window of 3 turning radii
    (1–4 m) × each of ``scales`` in turn until one passes the checks: on the pruned plan ``xy`` with the
    first two, then on the ``raw`` one with all, the plan kept (raw) or the window narrowed (pruned) where a
    point would lose clearance; ``q`` (the resampled plan) and why if none passes."""
    why = ""
    window = min(4.0, max(1.0, 3.0 / task.kappa_max)) if task.kappa_max else 1.0
    # the last try, a window of a few centimetres, leaves the plan where it is but for its curvature jumps
    plans = [(xy, scale) for scale in scales]
    if raw is not None and raw is not xy:  # the pruned plan (less smoothing if need be), then the search's
        plans = plans[:2] + [(raw, scale) for scale in scales]
    for plan, scale in plans:
        pruned = plan is not raw or raw is None
        p, lost, hold, narrow = _heading_fit(plan, scale * window, task, params, pruned)
        if lost:
            why = "refused: a smoothed point lost clearance"
            continue
        why = _path_ok(Path(p), task)
        if not why:
            note = "" if scale == 1.0 else f" (window ×{scale:g})"
            note += f" (the plan kept at {hold} points)" if hold else ""
            note += f" (the window narrowed at {narrow} places)" if narrow else ""
            return p, "applied" + note + (" (on the unpruned plan)" if plan is raw and raw is not xy else "")
    return q, why


def _heading_fit(
    plan: FloatArray, window_m: float, task: SmoothingTask, params: SmootherParams, pruned: bool
) -> tuple[FloatArray, bool, int, int]:
    """One :func:`heading_smoothed` fit of ``plan`` with local repairs where a point loses clearance
    against its floor (the smallest of the plan within 0.3 m of arc length of the point at the same
    fraction of the length: the two curves are not parametrised alike): a pruned plan's window narrowed
    round the worst point of each run (:data:`CAR_REPAIR_ROUNDS`), a raw plan kept at those points (4
    rounds, while they are at most 5 %). Returns (points, whether some point still lost clearance, points
    held, places narrowed)."""
    layer, ds = task.layer, params.spacing_m
    even = resample(plan, ds)
    run = ndimage.minimum_filter1d(
        np.minimum(layer.clearance_at(even), floor_cap_m(task)) - clearance_tolerance_m(layer),
        2 * round(0.3 / ds) + 1,
    )
    hold: list[float] = []
    narrow: list[float] = []
    lost = np.zeros(0, dtype=np.int64)
    for _ in range(CAR_REPAIR_ROUNDS if pruned else 4):
        p = heading_smoothed(plan, window_m, ds, hold_at=np.asarray(hold), narrow_at=np.asarray(narrow))
        frac = _arc(p) / max(float(_arc(p)[-1]), 1e-9)
        floor = run[np.clip(np.round(frac * (len(even) - 1)).astype(np.int64), 0, len(even) - 1)]
        short = floor - layer.clearance_at(p)
        lost = np.flatnonzero(short > 0)
        if not len(lost):
            break
        if pruned:  # cut the corners there less: the window narrowed round the worst point of each run
            runs = np.split(lost, np.flatnonzero(np.diff(lost) > 1) + 1)
            narrow += [float(frac[r[np.argmax(short[r])]]) for r in runs]
            continue
        if len(lost) > 0.05 * len(p):
            break
        hold += frac[lost].tolist()
    return p, bool(len(lost)), len(hold), len(narrow)


#: The heading window (m) of a car's raw fallback (`_raw_fallback`).
RAW_WINDOW_M = 0.3
#: Wider windows (× the usual) of a car's heading fit, tried where the curvature still changes sign more than
#: once in 2 m.
WIDER_WINDOWS = (2.0, 3.0)
#: Solve rounds at least of a car's least-squares fit (each may stiffen the bends above the curvature limit).
CAR_FIT_ROUNDS = 60
#: Rounds of :func:`smooth_segment`'s local repair of a car's pruned plan (the window narrowed where the
#: smoothed path lost clearance) before it tries less smoothing.
CAR_REPAIR_ROUNDS = 8


def _colliding(path: Path, task: SmoothingTask) -> list[int]:
    """Indices of the poses of ``path`` whose footprint (grown by half a gap) meets an obstacle."""
    x, y, yaw, h = dense_poses(path, 0.5 * task.layer.resolution)
    s = np.linspace(0.0, path.length, len(x))
    out: set[int] = set()
    for i in range(len(x)):  # with its neighbours, so that the growth for turning between them counts
        a, b = max(0, i - 1), min(len(x), i + 2)
        if not task.pose_free(x[a:b], y[a:b], yaw[a:b], 0.5 * h):
            out.add(min(path.n - 1, int(np.searchsorted(path.s, s[i]))))
    return sorted(out)


def floor_cap_m(task: SmoothingTask) -> float:
    """The clearance (m) above which a point's floor does not rise: the target, but at least ¾ of a cell
    (so that a point never moves into an obstacle cell even without a target)."""
    return max(task.clearance_target_m, 0.75 * task.layer.resolution)


def clearance_tolerance_m(layer: InflationLayer) -> float:
    """How much clearance (m) a smoothed point may lose against its floor: a fifth of a cell, at most 1 cm —
    below what the distance field itself resolves."""
    return min(0.01, 0.2 * layer.resolution)


def _arc(xy: FloatArray) -> FloatArray:
    return np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))))


def _path_ok(path: Path, task: SmoothingTask) -> str:
    """'' if the path meets the curvature limit and its footprint is free, else why not."""
    if task.kappa_max is not None and path.n >= 3:
        k = float(np.abs(path.kappa).max())
        if k > task.kappa_max:
            return f"refused: curvature {k:.3f} 1/m exceeds the limit {task.kappa_max:.3f} 1/m"
    if task.pose_free is not None:
        x, y, yaw, h = dense_poses(path, 0.5 * task.layer.resolution)
        if not task.pose_free(x, y, yaw, 0.5 * h):
            return "refused: the footprint meets an obstacle"
    return ""


def _raw_fallback(seg: Path, task: SmoothingTask, params: SmootherParams) -> Path:
    """The search's own segment where nothing smoother passed; for a car whose lattice points make the
    path's spline overshoot the curvature limit (arcs of different curvature meet there: up to 1.7 × on
    tb3_sandbox), its heading averaged over a few centimetres instead (:data:`RAW_WINDOW_M`: the curvature
    jumps become ramps, the points stay within millimetres), when that keeps the limit and every
    clearance floor, and the footprint free if the raw segment's is (posed every half cell along it; the
    search checked its own arcs)."""
    if task.kappa_max is None or seg.n < 5 or float(np.abs(seg.kappa).max()) <= task.kappa_max:
        return seg
    raw = np.asarray(seg.xy)
    p, lost, _, _ = _heading_fit(raw, RAW_WINDOW_M, task, params, pruned=False)
    fit = Path(p, forward=seg.forward, frame=seg.frame)
    if lost or float(np.abs(fit.kappa).max()) > task.kappa_max:
        return seg
    if _path_ok(seg, replace(task, kappa_max=None)):  # the raw one fails the dense footprint check too
        return fit
    return fit if not _path_ok(fit, task) else seg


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
        pts, how = smooth_segment(base, task, params, raw)
        detail.append(how)
        path = Path(pts, forward=seg.forward, frame=seg.frame) if how.startswith("applied") else None
        if path is None:  # the pruned geometry if it passes the checks, else the raw one
            notes.append(f"segment {k}: {how}")
            path = Path(resample(base, params.spacing_m), forward=seg.forward, frame=seg.frame)
            if _path_ok(path, task):
                path = _raw_fallback(seg, task, params)
        out.append(path)
    info = {
        "smoothing": "applied" if not notes else "; ".join(notes),
        "raw_points": len(raw_all),
        "pruned_points": pruned_pts,
        "smoothing_segments": detail,
    }
    return PathSequence(out), info
