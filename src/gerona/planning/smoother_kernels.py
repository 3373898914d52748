"""Compiled steps of a smoothing round (numba) for `gerona.planning.smoother._rounds`.

A round of the least-squares smoother looks at every point of the polyline: its clearance, whether it is
below its floor (pushed back along the distance gradient) or short of the centring clearance (pulled across
the path to `gerona.planning.smoother.centred`'s pick), then, after the banded solve, which points of the
new polyline lost their floor and how far the points moved. :func:`round_targets` and
:func:`round_check` do that with the arithmetic of the numpy expressions they replace —
`InflationLayer.clearance_at` and `InflationLayer.clearance_gradient` (the bilinear distance field of
`gerona.planning.line_checks`), the tangent and normal of `centred` — in the same order, so a round gives
the same numbers, bit for bit, in two calls instead of some forty numpy operations on a few hundred points.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from gerona.planning.line_checks import _clearance, cross_section_picks


@njit(cache=True, nogil=True)
def round_targets(
    dist: np.ndarray, obst: np.ndarray, ox: float, oy: float, c: float, s: float, res: float,
    p: np.ndarray, fixed: np.ndarray, floor: np.ndarray, tol: float, centre: float, low: float,
    reach: np.ndarray, strength: np.ndarray, t: np.ndarray, beta: np.ndarray,
) -> None:  # fmt: skip
    """The targets ``t`` (N, 2) and weights ``beta`` (N) of one round for the points ``p`` (N, 2): a point
    below ``floor + tol`` (not ``fixed``) is pushed along the clearance gradient to ``floor + 2 tol`` with
    its ``strength``; a point short of ``centre − tol`` with ``reach`` > 0 is pulled to its cross-section
    pick (``low``: the clearance target, ``centre``: the centring clearance) with 6 × ``reach`` when the pick
    lies farther than ``tol``; every other point keeps t = p, β = 0."""
    n = p.shape[0]
    h = 0.5 * res
    pulled = np.empty(n, dtype=np.int64)
    k = 0
    for i in range(n):
        px, py = p[i, 0], p[i, 1]
        t[i, 0], t[i, 1] = px, py
        beta[i] = 0.0
        if fixed[i]:
            continue
        d = _clearance(dist, obst, ox, oy, c, s, res, px, py)
        if d < floor[i] + tol:
            d0 = min(_clearance(dist, obst, ox, oy, c, s, res, px + h * c, py + h * s), 1e6)
            d1 = min(_clearance(dist, obst, ox, oy, c, s, res, px - h * c, py - h * s), 1e6)
            d2 = min(_clearance(dist, obst, ox, oy, c, s, res, px - h * s, py + h * c), 1e6)
            d3 = min(_clearance(dist, obst, ox, oy, c, s, res, px + h * s, py - h * c), 1e6)
            gu, gv = (d0 - d1) / (2 * h), (d2 - d3) / (2 * h)
            gx, gy = gu * c + gv * -s, gu * s + gv * c
            push = floor[i] + 2.0 * tol - d
            t[i, 0], t[i, 1] = px + push * gx, py + push * gy
            beta[i] = strength[i]
        elif reach[i] > 0 and d < centre - tol:
            pulled[k] = i
            k += 1
    if k == 0 or n < 2:
        return
    pts, normal = np.empty((k, 2)), np.empty((k, 2))
    for j in range(k):
        i = pulled[j]
        lo, hi = max(i - 1, 0), min(i + 1, n - 1)
        div = 2.0 if 0 < i < n - 1 else 1.0
        tx, ty = (p[hi, 0] - p[lo, 0]) / div, (p[hi, 1] - p[lo, 1]) / div
        norm = max(math.hypot(tx, ty), 1e-12)
        tx, ty = tx / norm, ty / norm
        pts[j, 0], pts[j, 1] = p[i, 0], p[i, 1]
        normal[j, 0], normal[j, 1] = -ty, tx
    m = max(1, math.ceil(centre / h))
    sub = np.empty(k, dtype=np.int64)
    cross_section_picks(dist, obst, ox, oy, c, s, res, pts, normal, h, m, low, centre, sub)
    for j in range(k):
        i = pulled[j]
        off = float(sub[j] - m) * h
        ax, ay = p[i, 0] + off * normal[j, 0], p[i, 1] + off * normal[j, 1]
        if math.hypot(ax - p[i, 0], ay - p[i, 1]) > tol:
            t[i, 0], t[i, 1] = ax, ay
            beta[i] = 6.0 * reach[i]


@njit(cache=True, nogil=True)
def round_check(
    dist: np.ndarray, obst: np.ndarray, ox: float, oy: float, c: float, s: float, res: float,
    new: np.ndarray, p: np.ndarray, fixed: np.ndarray, floor: np.ndarray, strength: np.ndarray, big: float,
) -> tuple[bool, float]:  # fmt: skip
    """After a solve: whether a point of ``new`` (not ``fixed``) lies below its ``floor`` (its ``strength``
    × 4, at most ``big``, in place) and the largest coordinate change from ``p``."""
    bad = False
    moved = 0.0
    for i in range(new.shape[0]):
        if not fixed[i] and _clearance(dist, obst, ox, oy, c, s, res, new[i, 0], new[i, 1]) < floor[i]:
            strength[i] = min(strength[i] * 4.0, big)
            bad = True
        moved = max(moved, abs(new[i, 0] - p[i, 0]), abs(new[i, 1] - p[i, 1]))
    return bad, moved


_READY: list[bool] = []


def ready() -> None:
    """Load (or compile) the kernels once per process for the layers' array types (read-only and
    writable), before a plan's time runs."""
    if _READY:
        return
    n = 3
    p = np.array([[0.5, 0.5], [1.0, 1.0], [1.5, 1.5]])
    fixed, vals = np.zeros(n, dtype=bool), np.zeros(n)
    for writable in (False, True):
        dist, obst = np.ones((2, 2)), np.zeros((2, 2), dtype=bool)
        dist.flags.writeable = obst.flags.writeable = writable
        round_targets(dist, obst, 0.0, 0.0, 1.0, 0.0, 1.0, p, fixed, vals, 0.01, 0.5, 0.3, np.ones(n),
                      np.ones(n), np.empty((n, 2)), np.empty(n))  # fmt: skip
        round_check(dist, obst, 0.0, 0.0, 1.0, 0.0, 1.0, p, p, fixed, vals, np.ones(n), 1e6)
    _READY.append(True)
