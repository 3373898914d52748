"""What the post-processor (:mod:`gerona.planning.smoother`) works with: its settings, the robot and plan it
smooths for, and the geometry and checks its fits share (resampling, end tangents, clearance floors, the
curvature limit and the footprint check of a result)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import CubicSpline

from gerona.errors import ConfigError
from gerona.path import Path
from gerona.planning.footprint_check import dense_poses
from gerona.planning.inflation import InflationLayer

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
        footprint_clearance: ``clearance(x, y, yaw) -> array`` (m) of the footprint at world poses
            (`gerona.planning.footprint_clearance.path_clearances`), or None: with it, a result keeps the
            footprint's clearance of the raw plan where that was below ``footprint_clearance_m``
            (:class:`ClearanceFloor`).
        footprint_clearance_m: c₀, the footprint clearance (m) above which a result may lose some.
        floor: the :class:`ClearanceFloor` of the segment being smoothed (set per segment), or None.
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
    footprint_clearance: Any = None
    footprint_clearance_m: float = 0.0
    floor: ClearanceFloor | None = None


#: Distance (m) within which a smoothed pose takes the smallest footprint clearance of the raw plan's poses
#: as its floor (`ClearanceFloor`).
FLOOR_REACH_M = 0.3
#: How much footprint clearance (m) a smoothed pose may lose against its floor.
FLOOR_TOLERANCE_M = 0.01
#: Smoothed poses compared with the raw plan's at a time (a 60 m segment posed every 1.5 cm is 4000 poses:
#: one 4000 × 4000 distance matrix would take 128 MB).
_FLOOR_BLOCK = 256


@dataclass(frozen=True)
class ClearanceFloor:
    """The footprint clearance a smoothed segment keeps: at each of its poses min(c₀, the smallest clearance
    of the raw plan's poses within :data:`FLOOR_REACH_M`; of all of them where none is that near), less
    :data:`FLOOR_TOLERANCE_M` — so that smoothing never brings the footprint closer to an obstacle than the
    raw plan was where that was closer than c₀ (it may elsewhere, down to c₀)."""

    xy: FloatArray
    clearance_m: FloatArray
    cap_m: float

    @classmethod
    def of_raw(cls, raw: Path, task: SmoothingTask) -> ClearanceFloor | None:
        """The floor of raw segment ``raw`` (posed every half cell on its tangent), None without a clearance
        function or where the raw plan keeps c₀ everywhere."""
        if task.footprint_clearance is None or task.footprint_clearance_m <= 0.0 or raw.n < 2:
            return None
        x, y, yaw, _ = dense_poses(raw, 0.5 * task.layer.resolution)
        clr = np.asarray(task.footprint_clearance(x, y, yaw), dtype=float)
        if float(clr.min()) >= task.footprint_clearance_m:
            return None
        return cls(np.column_stack((x, y)), clr, task.footprint_clearance_m)

    def lost(self, x: FloatArray, y: FloatArray, clearance_m: FloatArray) -> bool:
        """Whether any pose (x, y) with footprint clearance ``clearance_m`` is below its floor."""
        for a in range(0, len(x), _FLOOR_BLOCK):  # blocks of poses: the distance matrix stays small
            xb, yb, cb = x[a : a + _FLOOR_BLOCK], y[a : a + _FLOOR_BLOCK], clearance_m[a : a + _FLOOR_BLOCK]
            d2 = (xb[:, None] - self.xy[None, :, 0]) ** 2 + (yb[:, None] - self.xy[None, :, 1]) ** 2
            near = np.where(d2 <= FLOOR_REACH_M**2, self.clearance_m[None, :], np.inf).min(axis=1)
            floor = np.minimum(np.where(np.isfinite(near), near, self.clearance_m.min()), self.cap_m)
            if bool((cb < floor - FLOOR_TOLERANCE_M).any()):
                return True
        return False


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
    s = arc_lengths(xy)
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


def on_end_arc(xy: FloatArray, ds: float, last: bool) -> FloatArray:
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


def colliding_poses(path: Path, task: SmoothingTask) -> list[int]:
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


def arc_lengths(xy: FloatArray) -> FloatArray:
    return np.concatenate(([0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))))


def points_ok(xy: FloatArray, task: SmoothingTask) -> str:
    """`path_ok` of the path through the points ``xy``; the path (a spline through them) is only built where
    the task has something to check (a curvature limit or a footprint)."""
    if task.kappa_max is None and task.pose_free is None and task.floor is None:
        return ""
    return path_ok(Path(xy), task)


def path_ok(path: Path, task: SmoothingTask) -> str:
    """'' if the path meets the curvature limit, its footprint is free and keeps its clearance floor
    (``task.floor``), else why not."""
    if task.kappa_max is not None and path.n >= 3:
        k = float(np.abs(path.kappa).max())
        if k > task.kappa_max:
            return f"refused: curvature {k:.3f} 1/m exceeds the limit {task.kappa_max:.3f} 1/m"
    if task.pose_free is None and task.floor is None:
        return ""
    x, y, yaw, h = dense_poses(path, 0.5 * task.layer.resolution)  # the poses of both checks
    if task.pose_free is not None and not task.pose_free(x, y, yaw, 0.5 * h):
        return "refused: the footprint meets an obstacle"
    clearance = task.footprint_clearance
    if task.floor is not None and task.floor.lost(x, y, np.asarray(clearance(x, y, yaw), dtype=float)):
        return "refused: the footprint lost clearance"
    return ""
