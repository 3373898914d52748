"""The exact Euclidean distance of every cell of a window to the nearest of a few marked cells (numba): the
distance transform of `gerona.planning.inflation.InflationLayer.with_points`' window.

Two separable passes (Felzenszwalb & Huttenlocher 2012, "Distance transforms of sampled functions"): per
column the squared distance to the nearest marked cell in it, then per row the lower envelope of the
parabolas (x − q)² + f(q) over the columns that hold one. Squared distances are integers, exact in float64,
so each cell's distance is the square root of the same integer as ``scipy.ndimage.distance_transform_edt``'s
(the values are equal to the last bit); ≈ 3 × faster on the warehouse's 3 m window (it was most of a
sensed-obstacle update's time).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def _column_pass(hh: int, ww: int, ys: np.ndarray, xs: np.ndarray) -> np.ndarray:
    """(hh, ww): the squared distance (cells²) to the nearest marked cell of the same column (inf if none)."""
    site = np.zeros((hh, ww), dtype=np.bool_)
    for j in range(ys.shape[0]):
        site[ys[j], xs[j]] = True
    col = np.full((hh, ww), np.inf)
    for x in range(ww):
        last = -1
        for y in range(hh):
            if site[y, x]:
                last = y
            if last >= 0:
                col[y, x] = float((y - last) * (y - last))
        last = -1
        for y in range(hh - 1, -1, -1):
            if site[y, x]:
                last = y
            if last >= 0:
                d = float((last - y) * (last - y))
                if d < col[y, x]:
                    col[y, x] = d
    return col


@njit(cache=True, nogil=True)
def marked_distances(hh: int, ww: int, ys: np.ndarray, xs: np.ndarray) -> np.ndarray:
    """(hh, ww) float64: the Euclidean distance (cells) from each cell of an hh × ww window to the nearest of
    the marked cells (``ys``, ``xs``; at least one): what ``distance_transform_edt`` gives for the window
    that is True everywhere but there."""
    col = _column_pass(hh, ww, ys, xs)
    out = np.empty((hh, ww))
    v = np.empty(ww, dtype=np.int64)
    z = np.empty(ww + 1)
    for y in range(hh):
        k = -1
        for q in range(ww):
            f = col[y, q]
            if f == np.inf:
                continue
            if k < 0:
                k = 0
                v[0], z[0], z[1] = q, -np.inf, np.inf
                continue
            while True:  # z[0] = −inf: k stays ≥ 0
                p = v[k]
                s = ((f + q * q) - (col[y, p] + p * p)) / (2.0 * (q - p))
                if s <= z[k]:
                    k -= 1
                else:
                    break
            k += 1
            v[k], z[k], z[k + 1] = q, s, np.inf
        k = 0
        for q in range(ww):
            while z[k + 1] < q:
                k += 1
            p = v[k]
            out[y, q] = math.sqrt(float((q - p) * (q - p)) + col[y, p])
    return out


_READY: list[bool] = []


def ready() -> None:
    """Load (or compile) the kernel once per process (with the first layer built, so that a sensed-obstacle
    update never waits for it)."""
    if _READY:
        return
    marked_distances(2, 2, np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64))
    _READY.append(True)
