"""Compiled straight-line queries of an inflation layer (numba), for the post-processor's line of sight.

:func:`line_clearance_cost` samples a segment as ``gerona.planning.smoother`` does (``n`` = max(2,
⌈length / step⌉ + 1) evenly spaced points, ends included) and returns the smallest clearance and the mean
cost of the samples after the first, with exactly the rules of `InflationLayer.clearance_at` (bilinear in
the distance field, 0 in an obstacle cell, the nearest border cell outside the grid) and
`InflationLayer.cost_at` (the cell's cost, 1 outside the grid) — one call instead of a dozen numpy
operations on a few hundred points.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import njit

if TYPE_CHECKING:
    from gerona.planning.inflation import InflationLayer


@njit(cache=True, nogil=True, inline="always")
def _clearance(
    dist: np.ndarray, obst: np.ndarray, ox: float, oy: float, c: float, s: float, res: float, x: float,
    y: float,
) -> float:  # fmt: skip
    """`InflationLayer.clearance_at` of one world point (see the module doc)."""
    h, w = dist.shape
    dx, dy = x - ox, y - oy
    u = min(max((c * dx + s * dy) / res - 0.5, 0.0), w - 1.0)
    v = min(max((-s * dx + c * dy) / res - 0.5, 0.0), h - 1.0)
    i0 = min(math.floor(u), max(w - 2, 0))
    j0 = min(math.floor(v), max(h - 2, 0))
    i1, j1 = min(i0 + 1, w - 1), min(j0 + 1, h - 1)
    fu, fv = u - i0, v - j0
    top = dist[j0, i0] * (1 - fu) + dist[j0, i1] * fu
    bot = dist[j1, i0] * (1 - fu) + dist[j1, i1] * fu
    d = top * (1 - fv) + bot * fv
    if d != d:
        d = np.inf
    ci = min(max(math.floor(u + 0.5), 0), w - 1)
    cj = min(max(math.floor(v + 0.5), 0), h - 1)
    return 0.0 if obst[cj, ci] else d


@njit(cache=True, nogil=True)
def clearance_points(
    dist: np.ndarray, obst: np.ndarray, ox: float, oy: float, c: float, s: float, res: float,
    xy: np.ndarray, out: np.ndarray,
) -> None:  # fmt: skip
    """`InflationLayer.clearance_at` of (N, 2) world points into ``out``."""
    for k in range(xy.shape[0]):
        out[k] = _clearance(dist, obst, ox, oy, c, s, res, xy[k, 0], xy[k, 1])


@njit(cache=True, nogil=True)
def _line(
    dist: np.ndarray, obst: np.ndarray, cost: np.ndarray, ox: float, oy: float, c: float, s: float,
    res: float, ax: float, ay: float, bx: float, by: float, step: float,
) -> tuple[float, float]:  # fmt: skip
    h, w = dist.shape
    length = math.hypot(bx - ax, by - ay)
    n = max(2, math.ceil(length / step) + 1)
    dmin = np.inf
    csum = 0.0
    for k in range(n):
        t = k / (n - 1)
        x, y = ax + t * (bx - ax), ay + t * (by - ay)
        d = _clearance(dist, obst, ox, oy, c, s, res, x, y)
        if d < dmin:
            dmin = d
        if k > 0:
            dx, dy = x - ox, y - oy
            gx, gy = math.floor((c * dx + s * dy) / res), math.floor((-s * dx + c * dy) / res)
            csum += cost[gy, gx] if 0 <= gx < w and 0 <= gy < h else 1.0
    return dmin, csum / (n - 1)


@njit(cache=True, nogil=True)
def cross_section_picks(
    dist: np.ndarray, obst: np.ndarray, ox: float, oy: float, c: float, s: float, res: float,
    p: np.ndarray, normal: np.ndarray, h: float, m: int, low_m: float, high_m: float, out: np.ndarray,
) -> None:  # fmt: skip
    """For each point i of ``p`` (N, 2) the offset index in 0 … 2m (m: the point itself) of
    `gerona.planning.smoother.centred` on its cross-section of samples p_i + (j − m)·h·n_i: the free
    samples are the run round the point whose clearance exceeds h (none if the point's own does not: it
    stays); in a cross-section whose best clearance is below ``high_m`` the first best, else the nearest
    (the lower index on a tie) with a clearance ≥ ``low_m``, else the first best. Only the samples up to
    the first blocked one each side are looked at (the numpy version looked at all 2m + 1)."""
    buf = np.empty(2 * m + 1)
    for i in range(p.shape[0]):
        px, py, nx, ny = p[i, 0], p[i, 1], normal[i, 0], normal[i, 1]
        buf[m] = _clearance(dist, obst, ox, oy, c, s, res, px, py)
        out[i] = m
        if not buf[m] > h:
            continue
        lo = m
        while lo > 0:
            t = float(lo - 1 - m) * h
            d = _clearance(dist, obst, ox, oy, c, s, res, px + t * nx, py + t * ny)
            if not d > h:
                break
            lo -= 1
            buf[lo] = d
        hi = m
        while hi < 2 * m:
            t = float(hi + 1 - m) * h
            d = _clearance(dist, obst, ox, oy, c, s, res, px + t * nx, py + t * ny)
            if not d > h:
                break
            hi += 1
            buf[hi] = d
        best, best_j, near_j, near = -np.inf, lo, -1, 2 * m + 1
        for j in range(lo, hi + 1):
            d = buf[j]
            if d > best:
                best, best_j = d, j
            if d >= low_m and abs(j - m) < near:
                near, near_j = abs(j - m), j
        out[i] = near_j if best >= high_m and near_j >= 0 else best_j


@njit(cache=True, nogil=True)
def _sight(
    dist: np.ndarray, obst: np.ndarray, cost: np.ndarray, ox: float, oy: float, c: float, s: float,
    res: float, xy: np.ndarray, cum: np.ndarray, i: int, j: int, span_min: float, floor_cap: float,
    cost_weight: float, step: float, cos_max: float, into_x: float, into_y: float, has_into: bool,
) -> bool:  # fmt: skip
    """The straight line from vertex i to vertex j of ``xy`` may replace the vertices between
    (`gerona.planning.smoother.prune`: the turn from the line before, the clearance floor, the cost)."""
    if j == i + 1:
        return True
    vx, vy = xy[j, 0] - xy[i, 0], xy[j, 1] - xy[i, 1]
    length = math.hypot(vx, vy)
    if has_into and cos_max > -1.0:
        norm = math.hypot(into_x, into_y) * length
        if norm > 1e-12 and (into_x * vx + into_y * vy) / norm < cos_max:
            return False
    dmin, cmean = _line(dist, obst, cost, ox, oy, c, s, res, xy[i, 0], xy[i, 1], xy[j, 0], xy[j, 1], step)
    if dmin < min(span_min, floor_cap) - 1e-9:
        return False
    return length * (1.0 + cost_weight * cmean) <= cum[j] - cum[i] + 1e-9


@njit(cache=True, nogil=True)
def prune_chain(
    dist: np.ndarray, obst: np.ndarray, cost: np.ndarray, ox: float, oy: float, c: float, s: float,
    res: float, xy: np.ndarray, d: np.ndarray, cum: np.ndarray, floor_cap: float, cost_weight: float,
    step: float, cos_max: float, into_x: float, into_y: float, has_into: bool,
) -> np.ndarray:  # fmt: skip
    """The indices of the vertices of ``xy`` (N, 2) that `gerona.planning.smoother.prune` keeps (``d`` their
    clearances, ``cum`` the cumulative cost along the polyline): from each kept vertex a gallop (2, 4, 8, …
    vertices on) while the line of sight holds (`_sight`), then a bisection between the last good and the
    first bad vertex; the farthest good one is kept next."""
    n = xy.shape[0]
    out = np.empty(n, dtype=np.int64)
    out[0] = 0
    m = 1
    run_min = np.empty(n)
    i = 0
    while i < n - 1:
        run_min[0] = d[i]
        for t in range(1, n - i):
            run_min[t] = min(run_min[t - 1], d[i + t])
        best, k = i + 1, 1
        while i + 2 * k < n and _sight(dist, obst, cost, ox, oy, c, s, res, xy, cum, i, i + 2 * k,
                                       run_min[2 * k], floor_cap, cost_weight, step, cos_max, into_x, into_y,
                                       has_into):  # fmt: skip
            best, k = i + 2 * k, 2 * k
        lo, hi = best, min(n - 1, i + 2 * k)
        if hi > lo and _sight(dist, obst, cost, ox, oy, c, s, res, xy, cum, i, hi, run_min[hi - i], floor_cap,
                              cost_weight, step, cos_max, into_x, into_y, has_into):  # fmt: skip
            lo = hi
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if _sight(dist, obst, cost, ox, oy, c, s, res, xy, cum, i, mid, run_min[mid - i], floor_cap,
                      cost_weight, step, cos_max, into_x, into_y, has_into):  # fmt: skip
                lo = mid
            else:
                hi = mid
        into_x, into_y, has_into = xy[lo, 0] - xy[i, 0], xy[lo, 1] - xy[i, 1], True
        i = lo
        out[m] = i
        m += 1
    return out[:m]


def line_clearance_cost(
    layer: InflationLayer, a: np.ndarray, b: np.ndarray, step_m: float
) -> tuple[float, float]:
    """(smallest clearance (m), mean cost) of the samples of segment a → b (world m) every ≤ ``step_m``."""
    o = layer.grid.origin
    return _line(
        layer.dist_m, layer.obstacles, layer.cost, o.x, o.y, math.cos(o.yaw), math.sin(o.yaw),
        layer.resolution, float(a[0]), float(a[1]), float(b[0]), float(b[1]), float(step_m),
    )  # fmt: skip


_READY: list[bool] = []


def ready() -> None:
    """Load (or compile) :func:`cross_section_picks` and :func:`prune_chain` once per process for the layers'
    array types (read-only and writable), before a plan's time runs (see
    `gerona.planning.grid_search.ready`)."""
    if _READY:
        return
    pts, out = np.zeros((1, 2)), np.zeros(1, dtype=np.int64)
    line = np.array([[0.5, 0.5], [1.0, 1.0], [1.5, 1.5]])
    for writable in (False, True):
        dist, obst, cost = np.ones((2, 2)), np.zeros((2, 2), dtype=bool), np.zeros((2, 2))
        dist.flags.writeable = obst.flags.writeable = cost.flags.writeable = writable
        cross_section_picks(dist, obst, 0.0, 0.0, 1.0, 0.0, 1.0, pts, pts, 0.5, 1, 0.1, 0.2, out)
        prune_chain(dist, obst, cost, 0.0, 0.0, 1.0, 0.0, 1.0, line, np.ones(3), np.arange(3.0), 0.5, 0.0,
                    0.5, -2.0, 0.0, 0.0, False)  # fmt: skip
    _READY.append(True)
