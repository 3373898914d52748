"""Convex polygons of a few vertices, compiled: the hull of a point set, the part of a polygon ahead of a
line through the origin, and which points lie strictly inside.

These run in every control step of a navigating robot (the collision box's sweep is the hull of each two
consecutive footprint poses, cut at the reference point, then tested against the obstacle cloud) and in the
local planner's safety shapes, where the interpreted versions took half of a simulated run's time. The
results are the interpreted algorithms' own: Andrew's monotone chain over the points rounded to 12 decimals
(duplicates removed), counter-clockwise from the lowest-x (then lowest-y) point, collinear points dropped;
one Sutherland–Hodgman pass for the cut.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Decimals the hull rounds the points to before removing duplicates (vertices equal up to float noise).
HULL_DECIMALS = 12


@njit(cache=True, nogil=True)
def _cross(ox: float, oy: float, ax: float, ay: float, bx: float, by: float) -> float:
    return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)


@njit(cache=True, nogil=True)
def _hull(pts: np.ndarray) -> np.ndarray:
    """Monotone chain over the rows of ``pts`` (N×2, already rounded)."""
    n = pts.shape[0]
    by_y = np.argsort(pts[:, 1], kind="mergesort")
    order = by_y[np.argsort(pts[by_y, 0], kind="mergesort")]  # lexicographic (x, then y), stable
    xs = np.empty(n)
    ys = np.empty(n)
    m = 0
    for k in range(n):
        x, y = pts[order[k], 0], pts[order[k], 1]
        if m == 0 or x != xs[m - 1] or y != ys[m - 1]:
            xs[m], ys[m] = x, y
            m += 1
    if m <= 2:
        out = np.empty((m, 2))
        out[:, 0], out[:, 1] = xs[:m], ys[:m]
        return out
    hx = np.empty(2 * m)
    hy = np.empty(2 * m)
    h = 0
    for k in range(m):  # lower chain
        while h >= 2 and _cross(hx[h - 2], hy[h - 2], hx[h - 1], hy[h - 1], xs[k], ys[k]) <= 0.0:
            h -= 1
        hx[h], hy[h] = xs[k], ys[k]
        h += 1
    lower = h
    for k in range(m - 2, -1, -1):  # upper chain, from the last point back to the first
        while h > lower and _cross(hx[h - 2], hy[h - 2], hx[h - 1], hy[h - 1], xs[k], ys[k]) <= 0.0:
            h -= 1
        hx[h], hy[h] = xs[k], ys[k]
        h += 1
    out = np.empty((h - 1, 2))  # the first point closes the chain: not repeated
    out[:, 0], out[:, 1] = hx[: h - 1], hy[: h - 1]
    return out


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Convex hull (counter-clockwise, M×2, no repeated first vertex) of N×2 points (module docstring);
    fewer than three distinct points come back sorted."""
    pts = np.round(np.ascontiguousarray(points, dtype=float).reshape(-1, 2), HULL_DECIMALS)
    return _hull(pts)


@njit(cache=True, nogil=True)
def _clip(poly: np.ndarray, ux: float, uy: float) -> np.ndarray:
    n = poly.shape[0]
    d = poly[:, 0] * ux + poly[:, 1] * uy
    ox = np.empty(2 * n)
    oy = np.empty(2 * n)
    m = 0
    for i in range(n):
        j = (i + 1) % n
        if d[i] >= 0.0:
            ox[m], oy[m] = poly[i, 0], poly[i, 1]
            m += 1
        if (d[i] >= 0.0) != (d[j] >= 0.0):
            t = d[i] / (d[i] - d[j])
            ox[m] = poly[i, 0] + (poly[j, 0] - poly[i, 0]) * t
            oy[m] = poly[i, 1] + (poly[j, 1] - poly[i, 1]) * t
            m += 1
    keep = np.zeros(m, dtype=np.bool_)  # no zero-length edges (the inside test divides by none, but skips)
    for i in range(m):
        p = (i - 1) % m
        keep[i] = np.hypot(ox[i] - ox[p], oy[i] - oy[p]) > 1e-9
    k = int(keep.sum())
    if k == 0:
        out = np.empty((min(m, 1), 2))
        if m:
            out[0, 0], out[0, 1] = ox[0], oy[0]
        return out
    out = np.empty((k, 2))
    r = 0
    for i in range(m):
        if keep[i]:
            out[r, 0], out[r, 1] = ox[i], oy[i]
            r += 1
    return out


def clip_ahead(polygon: np.ndarray, direction: tuple[float, float]) -> np.ndarray:
    """The part of a convex polygon (M×2) ahead of the origin along ``direction`` (a unit vector): the
    points p with p·u ≥ 0 (one Sutherland–Hodgman pass; zero-length edges dropped)."""
    poly = np.ascontiguousarray(polygon, dtype=float).reshape(-1, 2)
    return _clip(poly, float(direction[0]), float(direction[1]))


@njit(cache=True, nogil=True)
def _inside(pts: np.ndarray, poly: np.ndarray, first_only: bool) -> np.ndarray:
    n, m = pts.shape[0], poly.shape[0]
    out = np.zeros(n, dtype=np.bool_)
    lox, hix = poly[:, 0].min(), poly[:, 0].max()
    loy, hiy = poly[:, 1].min(), poly[:, 1].max()
    for k in range(n):
        px, py = pts[k, 0], pts[k, 1]
        if not (lox < px < hix and loy < py < hiy):
            continue
        pos = neg = True
        for i in range(m):
            j = (i + 1) % m
            c = (poly[j, 0] - poly[i, 0]) * (py - poly[i, 1]) - (poly[j, 1] - poly[i, 1]) * (px - poly[i, 0])
            pos = pos and c > 0.0
            neg = neg and c < 0.0
            if not (pos or neg):
                break
        if pos or neg:
            out[k] = True
            if first_only:
                break
    return out


def points_in_convex_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Mask of the points (N×2) strictly inside a convex polygon (M×2, either orientation)."""
    pts = np.ascontiguousarray(points, dtype=float).reshape(-1, 2)
    poly = np.ascontiguousarray(polygon, dtype=float).reshape(-1, 2)
    if len(poly) < 3:
        return np.zeros(len(pts), dtype=bool)
    return _inside(pts, poly, False)


@njit(cache=True, nogil=True)
def _pair_pieces(
    xs: np.ndarray, ys: np.ndarray, ux: float, uy: float, cut: bool
) -> tuple[np.ndarray, np.ndarray]:
    n, v = xs.shape
    flat = np.empty((max(n - 1, 0) * 4 * v, 2))
    counts = np.zeros(max(n - 1, 0), dtype=np.int64)
    r = 0
    pair = np.empty((2 * v, 2))
    for k in range(n - 1):
        for i in range(v):
            pair[i, 0], pair[i, 1] = xs[k, i], ys[k, i]
            pair[v + i, 0], pair[v + i, 1] = xs[k + 1, i], ys[k + 1, i]
        piece = _hull(np.round(pair, HULL_DECIMALS))
        if cut:
            piece = _clip(piece, ux, uy)
        counts[k] = piece.shape[0]
        flat[r : r + piece.shape[0]] = piece
        r += piece.shape[0]
    return flat[:r], counts


def hulls_of_consecutive(
    xs: np.ndarray, ys: np.ndarray, direction: tuple[float, float] | None
) -> list[np.ndarray]:
    """The hull of each two consecutive rows of vertex coordinates (``xs``, ``ys``: poses × vertices, the
    same polygon at successive poses), each cut to the part ahead along ``direction`` (`clip_ahead`; None:
    not cut); the pieces of fewer than three vertices left out."""
    xa = np.ascontiguousarray(xs, dtype=float)
    ya = np.ascontiguousarray(ys, dtype=float)
    ux, uy = (0.0, 0.0) if direction is None else (float(direction[0]), float(direction[1]))
    flat, counts = _pair_pieces(xa, ya, ux, uy, direction is not None)
    ends = np.cumsum(counts)
    return [flat[e - c : e] for c, e in zip(counts, ends, strict=True) if c >= 3]


def any_point_inside(points: np.ndarray, polygons: list[np.ndarray]) -> bool:
    """Whether any of the points (N×2) lies strictly inside any of the convex polygons (stops at the
    first)."""
    pts = np.ascontiguousarray(points, dtype=float).reshape(-1, 2)
    if not len(pts):
        return False
    for polygon in polygons:
        poly = np.ascontiguousarray(polygon, dtype=float).reshape(-1, 2)
        if len(poly) >= 3 and _inside(pts, poly, True).any():
            return True
    return False


__all__ = [
    "any_point_inside",
    "clip_ahead",
    "convex_hull",
    "hulls_of_consecutive",
    "points_in_convex_polygon",
]
