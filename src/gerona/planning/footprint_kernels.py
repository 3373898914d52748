"""Compiled pose checks of `gerona.planning.footprint_check.FootprintChecker` (numba).

The levels of that module's doc, with the arithmetic (and its order) of the Python checks they replaced,
so that every answer is theirs: the circumscribed disc and the two rows of covering discs against the
clearance lower bound (:func:`_discs_prove_free`), the certain-collision test of the inner discs
(:func:`_certain_collision`), then the exact separating-axis test of the rectangle against the blocked
cells under it. One call checks every sample pose of a motion (an arc, a turn on the spot, a shot's
poses), where the Python loop paid ≈ 16 µs a pose.

The checker's constants travel in one float array ``geo`` (:data:`GEO`: the names of its entries).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: The entries of ``geo``, in order.
GEO = (
    "cx", "cy", "r_box", "r_cover", "r_cover2", "inner_limit", "clear_inv_res", "clear_w", "clear_h", "hl",
    "hw", "res", "size_x", "size_y",
)  # fmt: skip
_READY: list[bool] = []


@njit(cache=True, nogil=True)
def _look(clear: np.ndarray, geo: np.ndarray, px: float, py: float) -> float:
    """The clearance lower bound (m) at the local point (px, py) — the point's disc already placed —, or
    −inf outside the field (as ``FootprintChecker.clearance``)."""
    inv, w, h = geo[6], geo[7], geo[8]
    fx = px * inv + 1.0
    fy = py * inv + 1.0
    if 0.0 <= fx < w and 0.0 <= fy < h:
        return clear[int(fy) * int(w) + int(fx)]
    return -math.inf


@njit(cache=True, nogil=True)
def _discs_free(
    clear: np.ndarray, geo: np.ndarray, discs: np.ndarray, r: float, x: float, y: float, c: float, s: float
) -> bool:
    inv, w, h = geo[6], geo[7], geo[8]
    iw = int(w)
    for k in range(discs.shape[0]):
        ox, oy = discs[k, 0], discs[k, 1]
        fx = (x + c * ox - s * oy) * inv + 1.0
        fy = (y + s * ox + c * oy) * inv + 1.0
        if not (0.0 <= fx < w and 0.0 <= fy < h and clear[int(fy) * iw + int(fx)] >= r):
            return False
    return True


@njit(cache=True, nogil=True)
def _discs_prove_free(
    clear: np.ndarray, geo: np.ndarray, cover: np.ndarray, cover2: np.ndarray, x: float, y: float, c: float,
    s: float, inflate: float,
) -> bool:  # fmt: skip
    """The disc levels: the circumscribed disc, or either row of covering discs, clear of every blocked
    cell (the footprint grown by ``inflate`` at (x, y) with heading cos ``c``, sin ``s``)."""
    if _look(clear, geo, x + c * geo[0] - s * geo[1], y + s * geo[0] + c * geo[1]) >= geo[2] + inflate:
        return True
    return _discs_free(clear, geo, cover, geo[3] + inflate, x, y, c, s) or _discs_free(
        clear, geo, cover2, geo[4] + inflate, x, y, c, s
    )


@njit(cache=True, nogil=True)
def _certain_collision(
    clear: np.ndarray, geo: np.ndarray, inner: np.ndarray, x: float, y: float, c: float, s: float
) -> bool:
    """A blocked point within one of the box's inner discs (the clearance's upper bound below its
    radius): the pose collides whatever the exact test says."""
    inv, w, h, limit = geo[6], geo[7], geo[8], geo[5]
    iw = int(w)
    for k in range(inner.shape[0]):
        ox, oy = inner[k, 0], inner[k, 1]
        fx = (x + c * ox - s * oy) * inv + 1.0
        fy = (y + s * ox + c * oy) * inv + 1.0
        if 0.0 <= fx < w and 0.0 <= fy < h and clear[int(fy) * iw + int(fx)] < limit:
            return True
    return False


@njit(cache=True, nogil=True)
def pose_free_exact(
    blocked: np.ndarray, geo: np.ndarray, x: float, y: float, yaw: float, inflate: float
) -> bool:
    """``FootprintChecker.pose_free_exact``: no blocked cell square meets the rectangle grown by
    ``inflate``, which lies inside the grid (separating axes, touching = collision)."""
    c, s = math.cos(yaw), math.sin(yaw)
    cx, cy, hl, hw, res = geo[0], geo[1], geo[9] + inflate, geo[10] + inflate, geo[11]
    bx, by = x + c * cx - s * cy, y + s * cx + c * cy
    ex = hl * abs(c) + hw * abs(s)
    ey = hl * abs(s) + hw * abs(c)
    if not (bx - ex >= 0.0 and by - ey >= 0.0 and bx + ex <= geo[12] and by + ey <= geo[13]):
        return False  # off the grid (or not a number)
    height, width = blocked.shape
    i0, i1 = max(0, math.floor((bx - ex) / res)), min(width, math.floor((bx + ex) / res) + 1)
    j0, j1 = max(0, math.floor((by - ey) / res)), min(height, math.floor((by + ey) / res) + 1)
    sq = 0.5 * res * (abs(c) + abs(s))
    fi0, fj0 = i0 + 0.5, j0 + 0.5
    for j in range(j0, j1):
        for i in range(i0, i1):
            if blocked[j, i]:
                qx = ((i - i0) + fi0) * res - bx
                qy = ((j - j0) + fj0) * res - by
                if abs(c * qx + s * qy) <= hl + sq and abs(c * qy - s * qx) <= hw + sq:
                    return False
    return True


@njit(cache=True, nogil=True)
def pose_free(
    clear: np.ndarray, blocked: np.ndarray, geo: np.ndarray, cover: np.ndarray, cover2: np.ndarray,
    inner: np.ndarray, x: float, y: float, yaw: float, inflate: float,
) -> bool:  # fmt: skip
    """``FootprintChecker.pose_free``: the footprint grown by ``inflate`` at the local pose overlaps no
    blocked cell (discs, certain collision, then the exact test)."""
    c, s = math.cos(yaw), math.sin(yaw)
    if _discs_prove_free(clear, geo, cover, cover2, x, y, c, s, inflate):
        return True
    if _certain_collision(clear, geo, inner, x, y, c, s):
        return False
    return pose_free_exact(blocked, geo, x, y, yaw, inflate)


@njit(cache=True, nogil=True)
def samples_free(
    clear: np.ndarray, blocked: np.ndarray, geo: np.ndarray, cover: np.ndarray, cover2: np.ndarray,
    inner: np.ndarray, x: float, y: float, yaw: float, samples: np.ndarray, inflate: float, beyond: float,
    half: float,
) -> bool:  # fmt: skip
    """Every sample pose (rows dx, dy, dθ in the body frame of the local pose (x, y, yaw)) free, in order,
    as :func:`pose_free` grown by ``inflate``; samples with |dθ| + ``half`` ≤ ``beyond`` are skipped (the
    part of a turn known to be free; −inf checks them all)."""
    c, s = math.cos(yaw), math.sin(yaw)
    for k in range(samples.shape[0]):
        dx, dy, dth = samples[k, 0], samples[k, 1], samples[k, 2]
        if not abs(dth) + half > beyond:
            continue
        if not pose_free(clear, blocked, geo, cover, cover2, inner, x + c * dx - s * dy, y + s * dx + c * dy,
                         yaw + dth, inflate):  # fmt: skip
            return False
    return True


@njit(cache=True, nogil=True)
def poses_free(
    clear: np.ndarray, blocked: np.ndarray, geo: np.ndarray, cover: np.ndarray, cover2: np.ndarray,
    inner: np.ndarray, xs: np.ndarray, ys: np.ndarray, yaws: np.ndarray, inflate: float,
) -> bool:  # fmt: skip
    """``FootprintChecker.poses_free``: every pose free. A certain collision of any pose first; then the
    poses no disc level proves free, by the exact test, spread-out poses first (a collision is usually
    found early)."""
    n = xs.shape[0]
    for p in range(n):
        if _certain_collision(clear, geo, inner, xs[p], ys[p], math.cos(yaws[p]), math.sin(yaws[p])):
            return False
    todo = np.empty(n, dtype=np.int64)
    m = 0
    for p in range(n):
        c, s = math.cos(yaws[p]), math.sin(yaws[p])
        if not _discs_prove_free(clear, geo, cover, cover2, xs[p], ys[p], c, s, inflate):
            todo[m] = p
            m += 1
    if m == 0:
        return True
    order = np.argsort((np.arange(m) * 7919) % m, kind="mergesort")
    for k in order:
        p = todo[k]
        if not pose_free_exact(blocked, geo, xs[p], ys[p], yaws[p], inflate):
            return False
    return True


@njit(cache=True, nogil=True)
def free_turns(
    blocked: np.ndarray, ccw: np.ndarray, cw: np.ndarray, res: float, reach: float, dr: float, da: float,
    size_x: float, size_y: float, x: float, y: float, yaw: float,
) -> tuple[float, float]:  # fmt: skip
    """``TurnTable.free_turns``: (left, right) turn (rad) the footprint at (x, y, yaw) may make on the spot —
    the smallest table entry (``ccw``, ``cw`` by radial and bearing bin) over the blocked cells within
    ``reach``, less a bearing bin ``da``; (0, 0) within ``reach`` of the grid's edge, (inf, inf) with no
    blocked cell within reach. The arithmetic of the numpy version, cell by cell."""
    if x - reach < 0.0 or y - reach < 0.0 or x + reach > size_x or y + reach > size_y:
        return 0.0, 0.0
    i0, i1 = math.floor((x - reach) / res), math.floor((x + reach) / res) + 1
    j0, j1 = math.floor((y - reach) / res), math.floor((y + reach) / res) + 1
    h, w = blocked.shape
    nb = ccw.shape[1]
    two_pi = 2.0 * math.pi
    left, right = np.inf, np.inf
    near = False
    for j in range(j0, min(j1, h)):
        for i in range(i0, min(i1, w)):
            if not blocked[j, i]:
                continue
            dx, dy = (float(i - i0) + (i0 + 0.5)) * res - x, (float(j - j0) + (j0 + 0.5)) * res - y
            r = math.hypot(dx, dy)
            if not r < reach - dr:
                continue
            near = True
            ri = int(r / dr)
            ai = min(int(((math.atan2(dy, dx) - yaw) % two_pi) / da), nb - 1)
            left, right = min(left, ccw[ri, ai]), min(right, cw[ri, ai])
    if not near:
        return np.inf, np.inf
    return max(0.0, left - da), max(0.0, right - da)


def ready() -> None:
    """Load (or compile) the kernels once per process, before a plan's time runs."""
    if _READY:
        return
    clear, blocked, geo = np.zeros(4), np.zeros((2, 2), dtype=bool), np.ones(len(GEO))
    discs, samples = np.zeros((1, 2)), np.zeros((1, 3))
    pose_free(clear, blocked, geo, discs, discs, discs, 0.5, 0.5, 0.0, 0.0)
    pose_free_exact(blocked, geo, 0.5, 0.5, 0.0, 0.0)
    samples_free(clear, blocked, geo, discs, discs, discs, 0.5, 0.5, 0.0, samples, 0.0, -math.inf, 0.0)
    one = np.zeros(1)
    poses_free(clear, blocked, geo, discs, discs, discs, one, one, one, 0.0)
    table = np.zeros((2, 4))
    free_turns(blocked, table, table, 1.0, 0.5, 0.25, 1.0, 2.0, 2.0, 1.0, 1.0, 0.0)
    _READY.append(True)
