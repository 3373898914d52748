"""Ways out of a start pose close to an obstacle, for the kinematic planner's search.

A robot that stopped by a post (a stop of the collision box, an obstacle seen late) often stands with its
footprint a few millimetres from it: inside the clearance margin the search keeps, and closer than the
growth its motion checks give each sample pose (half the sample spacing all round, ≈ 3 cm), so the search
saw an invalid start, or none of its motions from the start as free, although the footprint itself is
free and could drive or turn away (the bench's reachability test joined start and goal). As Nav2 lets a
plan leave the inflated zone, the search adds **escape motions** from such a start: straight steps forward
and (if reverse is allowed) backward of :data:`ESCAPE_STRAIGHTS_M`, and for a robot that turns on the spot
the turns of :data:`ESCAPE_TURNS_RAD`, each checked for the **bare** footprint (no margin) with pieces that
start short where the start's clearance is small and double in length away from it (:func:`motion_free`:
each piece's sample pose grown to cover its piece, so the check stays conservative and exact in the
limit), and kept only where it ends at a pose free with the search's margin; the search goes on from
there as usual. A plan that leaves its start by an escape is not smoothed: at millimetres from a post the
escape must be driven as it was checked (the smoother bent one by 3°, and the robot hit the post).
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np

from gerona.planning.footprint_check import FootprintChecker, arc_displacement

#: Lengths (m) of the straight escape motions from a tight start (each way).
ESCAPE_STRAIGHTS_M = (0.05, 0.1, 0.2, 0.35, 0.5)
#: Angles (rad) of the escape turns on the spot from a tight start (each way; robots that turn on the spot).
ESCAPE_TURNS_RAD = tuple(math.radians(a) for a in (10.0, 20.0, 45.0, 90.0))
#: The smallest clearance (m) the pieces of an escape check start from (a start touching the map).
MIN_CLEARANCE_M = 1e-4


def pose_clearance(checker: FootprintChecker, x: float, y: float, yaw: float, upto_m: float = 0.3) -> float:
    """The footprint's clearance (m) at pose (x, y, yaw) (local frame) to the blocked cells, found to
    ≈ 0.1 mm up to ``upto_m`` (bisection on the exact test's growth); −1 where the pose collides."""
    if not checker.pose_free_exact(x, y, yaw):
        return -1.0
    if checker.pose_free_exact(x, y, yaw, upto_m):
        return upto_m
    lo, hi = 0.0, upto_m
    while hi - lo > 1e-4:
        mid = 0.5 * (lo + hi)
        if checker.pose_free_exact(x, y, yaw, mid):
            lo = mid
        else:
            hi = mid
    return lo


def _pieces(total: float, first: float, step: float) -> Iterator[tuple[float, float]]:
    """Pieces (a, b) of [0, total]: the first ``first`` long, each next one twice the last, at most
    ``step``."""
    a, ds = 0.0, max(first, 1e-9)
    while a < total - 1e-12:
        b = min(total, a + ds)
        yield a, b
        a, ds = b, min(2.0 * ds, step)


def motion_free(
    checker: FootprintChecker, pose: tuple[float, float, float], kappa: float, sigma_m: float,
    angle_rad: float, clearance_m: float, step_m: float,
) -> bool:  # fmt: skip
    """Whether the motion from ``pose`` (local frame) — the arc of curvature ``kappa`` and signed length
    ``sigma_m``, or (``angle_rad`` ≠ 0) the turn on the spot by that angle — is free: pieces starting
    short enough that the first one's growth is half the start's ``clearance_m``, doubling up to
    ``step_m`` (of corner travel in a turn), each checked at its middle pose grown to cover it."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    rho = checker.rho_max
    clear = max(clearance_m, MIN_CLEARANCE_M)
    if angle_rad != 0.0:
        sign = 1.0 if angle_rad > 0 else -1.0
        for a, b in _pieces(abs(angle_rad), clear / max(rho, 1e-9), step_m / max(rho, 1e-9)):
            if not checker.pose_free(x, y, th + sign * 0.5 * (a + b), 0.5 * (b - a) * rho):
                return False
        return True
    if kappa == 0.0:  # a straight motion sweeps the box stretched along its axis: exact
        return checker.straight_free_exact(x, y, th, sigma_m)
    sign = 1.0 if sigma_m > 0 else -1.0
    factor = 1.0 + abs(kappa) * rho
    for a, b in _pieces(abs(sigma_m), clear / factor, step_m):
        dx, dy, dth = arc_displacement(kappa, sign * 0.5 * (a + b))
        if not checker.pose_free(x + c * dx - s * dy, y + s * dx + c * dy, th + dth, 0.5 * (b - a) * factor):
            return False
    return True


def escape_motions(reverse: bool, turns: bool) -> list[tuple[int, float, float]]:
    """(direction, signed length m, turn rad) of the escape motions (module docstring)."""
    out = [(1, d, 0.0) for d in ESCAPE_STRAIGHTS_M]
    if reverse:
        out += [(-1, -d, 0.0) for d in ESCAPE_STRAIGHTS_M]
    if turns:
        out += [(0, 0.0, sign * a) for a in ESCAPE_TURNS_RAD for sign in (1.0, -1.0)]
    return out


def output_samples(sigma_m: float, angle_rad: float, path_step_m: float) -> tuple[np.ndarray, ...]:
    """Body-frame (dx, dy, dθ) samples of an escape motion at most ``path_step_m`` apart."""
    if angle_rad != 0.0:
        return np.zeros(1), np.zeros(1), np.array([angle_rad])
    n = max(1, math.ceil(abs(sigma_m) / path_step_m - 1e-9))
    t = sigma_m * np.arange(1, n + 1) / n
    return t, np.zeros(n), np.zeros(n)


__all__ = [
    "ESCAPE_STRAIGHTS_M",
    "ESCAPE_TURNS_RAD",
    "escape_motions",
    "motion_free",
    "output_samples",
    "pose_clearance",
    "start_escape",
]


def start_escape(
    checker: FootprintChecker, bare: FootprintChecker, start: tuple[float, float, float], inflate_m: float
) -> tuple[FootprintChecker, bool] | None:
    """(``bare``, whether ``start`` lies inside the margin of ``checker``) where the search should add
    escape motions from ``start`` (local frame): its footprint is free (``bare``, the footprint without
    the margin) but not with the margin, or not with the growth ``inflate_m`` of the search's motion
    checks on top of it; None where it is roomy enough, or collides even without the margin."""
    if checker.pose_free(*start, inflate_m):
        return None
    if checker.pose_free_exact(*start):
        return bare, False
    return (bare, True) if bare.pose_free_exact(*start) else None
