"""Compiled queries of an occupancy grid (numba): `GridLayer.ray_ranges`'s sampling, ray by ray, and the
smallest distance-field value under a footprint's sample points (`GridLayer.collides` and `clearance`, which
run every simulation step).

Each ray is sampled at the ranges ``r`` (every half cell); the first sample whose cell is occupied ends it,
so a ray stops at its first hit instead of every ray testing all its samples (≈ 320 per 8 m ray at 5 cm
cells). The arithmetic is the numpy version's, term for term (the directions' cos/sin are computed by
numpy and passed in), so the ranges are the same.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def first_hits(  # type: ignore[no-untyped-def]
    occ, ox, oy, c, s, res, x, y, cos_a, sin_a, r, back_m
):
    """Per ray: ``r[k] - back_m`` of its first sample ``k`` in an occupied cell of ``occ`` (the grid's
    origin ``(ox, oy)``, its rotation ``(c, s)``, cell size ``res``), inf if none."""
    h, w = occ.shape
    n = cos_a.shape[0]
    out = np.full(n, np.inf)
    for i in range(n):
        ca, sa = cos_a[i], sin_a[i]
        for k in range(r.shape[0]):
            dx = (x + ca * r[k]) - ox
            dy = (y + sa * r[k]) - oy
            ix = math.floor((c * dx + s * dy) / res)
            iy = math.floor((-s * dx + c * dy) / res)
            if 0 <= ix < w and 0 <= iy < h and occ[iy, ix]:
                out[i] = r[k] - back_m
                break
    return out


@njit(cache=True, nogil=True)
def min_under(  # type: ignore[no-untyped-def]
    field, ox, oy, c, s, res, x, y, cy, sy, px, py
):
    """The smallest value of ``field`` over the cells of the body-frame points (``px``, ``py``) posed at
    (``x``, ``y``) with heading cos/sin (``cy``, ``sy``) — the points off the grid left out (inf if all are);
    the grid as in `first_hits`. Stops at 0 (a point in an occupied cell of a distance field)."""
    h, w = field.shape
    best = np.inf
    for k in range(px.shape[0]):
        dx = (x + cy * px[k] - sy * py[k]) - ox
        dy = (y + sy * px[k] + cy * py[k]) - oy
        ix = math.floor((c * dx + s * dy) / res)
        iy = math.floor((-s * dx + c * dy) / res)
        if 0 <= ix < w and 0 <= iy < h:
            v = field[iy, ix]
            if v < best:
                best = v
                if best <= 0.0:
                    break
    return best
