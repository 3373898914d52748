"""The clearance of a box footprint at a pose: how far its rectangle is from the nearest blocked cell.

The kinematic planner's cost layer is read at the reference point only: it centres that point in a gap but
does not see that turning there swings the footprint's corners towards the obstacles either side. The
search therefore also charges each motion for the footprint's own clearance at its end pose
(:func:`clearance_penalty`, `gerona.planning.kinematic_params.KinematicParams.footprint_cost_weight`), and
the post-processing keeps it (:func:`path_clearances`).

:func:`box_clearance` is compiled (numba): the distance from the rotated rectangle to the centres of the
blocked cells within ``cap_m`` of it, less half a cell (the edge of a cell square facing the rectangle —
exact for a wall along a side), and to the grid's edge; 0 where the rectangle meets a blocked cell;
``cap_m`` where nothing is that near. It is not a proven bound (the collision checks of
`gerona.planning.footprint_check` are): a soft cost only.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

_READY = False


@njit(cache=True, nogil=True)
def box_clearance(
    blocked: np.ndarray, res: float, x: float, y: float, yaw: float, cx: float, cy: float, hl: float,
    hw: float, cap_m: float,
) -> float:  # fmt: skip
    """The clearance (m, in [0, ``cap_m``]) of the box (body-frame centre (cx, cy), half sizes hl, hw) at pose
    (x, y, yaw) in the grid's local frame (module doc)."""
    h, w = blocked.shape
    c, s = math.cos(yaw), math.sin(yaw)
    bx, by = x + c * cx - s * cy, y + s * cx + c * cy
    ex = hl * abs(c) + hw * abs(s)
    ey = hl * abs(s) + hw * abs(c)
    best = min(cap_m, bx - ex, by - ey, w * res - bx - ex, h * res - by - ey)  # the grid's edge blocks
    if best <= 0.0:
        return 0.0
    reach = best + 0.5 * res
    i0, i1 = max(0, math.floor((bx - ex - reach) / res)), min(w, math.floor((bx + ex + reach) / res) + 1)
    j0, j1 = max(0, math.floor((by - ey - reach) / res)), min(h, math.floor((by + ey + reach) / res) + 1)
    for j in range(j0, j1):
        qy = (j + 0.5) * res - by
        for i in range(i0, i1):
            if not blocked[j, i]:
                continue
            qx = (i + 0.5) * res - bx
            du = max(abs(c * qx + s * qy) - hl, 0.0)
            dv = max(abs(c * qy - s * qx) - hw, 0.0)
            d = math.sqrt(du * du + dv * dv) - 0.5 * res
            if d < best:
                if d <= 0.0:
                    return 0.0
                best = d
    return best


@njit(cache=True, nogil=True)
def boxes_clearance(
    blocked: np.ndarray, res: float, xs: np.ndarray, ys: np.ndarray, yaws: np.ndarray, cx: float, cy: float,
    hl: float, hw: float, cap_m: float, out: np.ndarray,
) -> None:  # fmt: skip
    """:func:`box_clearance` of each pose (xs[k], ys[k], yaws[k]) into ``out``."""
    for k in range(xs.shape[0]):
        out[k] = box_clearance(blocked, res, xs[k], ys[k], yaws[k], cx, cy, hl, hw, cap_m)


def ready() -> None:
    """Load (or compile) the kernels once per process, before a plan's time runs."""
    global _READY
    if _READY:
        return
    for writable in (False, True):
        blocked = np.zeros((4, 4), dtype=bool)
        blocked.flags.writeable = writable
        box_clearance(blocked, 0.1, 0.2, 0.2, 0.0, 0.0, 0.0, 0.05, 0.05, 0.1)
        v = np.zeros(1)
        boxes_clearance(blocked, 0.1, v, v, v, 0.0, 0.0, 0.05, 0.05, 0.1, np.zeros(1))
    _READY = True


def checker_clearances(checker: Any, xs: Any, ys: Any, yaws: Any, cap_m: float) -> np.ndarray:
    """:func:`box_clearance` (m) of the real footprint of ``checker`` (a
    `gerona.planning.footprint_check.FootprintChecker`, its collision margin taken off) at the poses
    (local frame)."""
    ready()
    xs, ys, yaws = (np.ascontiguousarray(a, dtype=np.float64).ravel() for a in (xs, ys, yaws))
    out = np.empty(len(xs))
    m = checker.margin_m
    boxes_clearance(checker.blocked, checker.res, xs, ys, yaws, checker.cx, checker.cy, checker.hl - m,
                    checker.hw - m, float(cap_m), out)  # fmt: skip
    return out


def clearance_penalty(clearance_m: Any, cap_m: float) -> Any:
    """The share of a motion's length the footprint cost charges: max(0, c₀ − clearance) / c₀, c₀ =
    ``cap_m`` (1 where the footprint touches, 0 from c₀ on)."""
    return np.maximum(0.0, cap_m - np.asarray(clearance_m)) / cap_m


def path_clearances(checker: Any, origin: Any, x: Any, y: Any, yaw: Any, cap_m: float) -> np.ndarray:
    """:func:`checker_clearances` of world poses (``origin``: the grid's origin pose)."""
    c, s = math.cos(origin.yaw), math.sin(origin.yaw)
    dx, dy = np.asarray(x, dtype=float) - origin.x, np.asarray(y, dtype=float) - origin.y
    return checker_clearances(checker, c * dx + s * dy, -s * dx + c * dy, np.asarray(yaw) - origin.yaw, cap_m)


def smoothing_options(checker: Any, origin: Any, p: Any) -> dict[str, Any]:
    """The `gerona.planning.smoothing_task.SmoothingTask` options with which the post-processor keeps the
    footprint clearance of a kinematic plan (settings ``p``, grid origin ``origin``): the clearance
    function (:func:`path_clearances` up to 2·c₀) and c₀ (0, none kept, without the search's cost)."""
    ready()
    cap = 2.0 * p.footprint_clearance_m
    return {
        "footprint_clearance": lambda x, y, yaw: path_clearances(checker, origin, x, y, yaw, cap),
        "footprint_clearance_m": p.footprint_clearance_m if p.footprint_cost_weight > 0 else 0.0,
    }


__all__ = [
    "box_clearance",
    "checker_clearances",
    "clearance_penalty",
    "path_clearances",
    "ready",
    "smoothing_options",
]
