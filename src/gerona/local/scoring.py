"""Measurements, constraints and scorers of the high-speed local planner (thesis §5.3.2,
original-framework §6.1).

Each node is associated with the nearest point of the global path (thesis Fig. 5.6) and with the nearest
obstacle point. All functions here work on whole batches of candidate nodes at once (numpy arrays).

Measurements:

- :class:`PathWindow` — distance d2p (m) to the global path, the arc length s of the nearest point (for the
  heuristic h = length − s) and the path tangent there; a windowed search around the parent's nearest
  segment, like the original's window (original-framework §6.1, "d2p"), so that a self-crossing path is not
  confused.
- :class:`ObstacleField` — the obstacle distance d2o (m). *Thesis* (§5.3.2, eq. 5.1 text): "the distance
  to the nearest obstacle is computed taking into account the dimensions of the robot, plus an additional
  static safety area around the robot, and a dynamic front safety area, scaled with the current speed" —
  the default here: d2o = distance from the *safety polygon* (convex hull of the footprint, grown by the
  static margin, swept forward by the speed-scaled front length) to the nearest cloud point; 0 when a
  point lies inside; exact below 0.3 m (so the constraint is exact), an upper bound above. *As
  implemented* (``obstacle_distance="point"``): the plain distance from the node's reference point to
  the nearest point.

Constraints (original-framework §6.1): Dis2Path d2p ≤ D (×``corridor_obstacle_factor`` where d2o ≤
``near_m``); Dis2Obst d2o > 0 (footprint mode) or d2o > ``safety_distance_forward`` (point mode).

Scorers (weight × raw value, a zero weight drops the scorer):

======================== ===================================== ==============================
scorer                   raw value                             thesis §5.3.2 criterion
======================== ===================================== ==============================
distance_to_path         d2p                                   distance to the global path
delta_distance_to_path   d2p − d2p_parent (signed)             its change w.r.t. the parent
curvature                |κ|                                   curvature in the node
delta_curvature          |κ − κ_parent| (original: signed)     curvature change
level                    max_depth − level                     (the original's tree-level term)
distance_to_obstacles    J_obs of eq. (5.1)                    pose of the nearest obstacle
======================== ===================================== ==============================

Eq. (5.1) as equations §4 reads it: J_obs = cos α·(1 − |cos(β/2)|)·(e^{k/d_min} − 1)
for d_min < ``near_m`` and |α| ≤ π/2, else 0; α = bearing of the nearest obstacle point, β = bearing of
the nearest global-path point, both from the node's heading (β = π/2 for a node on the path, the limit of
the perpendicular foot; the original's ang(0) = 0 would make it depend on the world heading); k = ``ef``.
In footprint mode the exponential is taken at d_min + ``obstacle_cost_offset_m`` (see the planner's
module notes: the bare clearance vanishes at the constraint boundary). The original multiplies by
(1 + cos a_po) as well, a_po = path tangent at the nearest path point − direction to the obstacle
(``original_obstacle_cost``). κ is the rear-axle curvature 1/R of the arc arriving at the node.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from gerona.convex import convex_hull
from gerona.local.tree import Batch
from gerona.path import Path

#: Exponent cap of e^{k/d_min} (keeps the cost finite and ordered when d_min → 0, equations §7.7).
MAX_EXPONENT = 50.0
#: Spacing (m) of the resampled global-path window.
PATH_WINDOW_DS_M = 0.05


# ---------------------------------------------------------------------------------------------- path
class PathWindow:
    """The part of a global path near the robot, resampled uniformly every ~5 cm, for batch queries.

    Args:
        path: the global path (one forward segment), in the world frame.
        s_lo, s_hi: arc-length window (m), clamped to [0, length].
    """

    def __init__(self, path: Path, s_lo: float, s_hi: float) -> None:
        length = path.length
        s_lo = min(max(s_lo, 0.0), length)
        s_hi = min(max(s_hi, s_lo), length)
        n = max(2, math.ceil((s_hi - s_lo) / PATH_WINDOW_DS_M) + 1)
        s = np.linspace(s_lo, s_hi, n) if s_hi > s_lo else np.array([max(0.0, s_lo - 1e-3), s_lo])
        x = np.interp(s, path.s, path.x)
        y = np.interp(s, path.s, path.y)
        self.length = length
        self.s_lo = float(s[0])
        self.ds = float(s[1] - s[0])
        dx, dy = np.diff(x), np.diff(y)
        len2 = dx * dx + dy * dy
        inv = np.where(len2 > 0.0, 1.0 / np.maximum(len2, 1e-18), 0.0)
        #: per segment: start x, y, direction x, y, 1/|d|², start s, length in s, tangent (one gather/query)
        self.table = np.column_stack((x[:-1], y[:-1], dx, dy, inv, s[:-1], np.diff(s), np.arctan2(dy, dx)))
        self.nseg = n - 1
        self._offsets: dict[int, np.ndarray] = {}

    def index_of(self, s: float) -> int:
        """Window segment holding arc length ``s`` (m)."""
        return int(min(max((s - self.s_lo) // self.ds, 0), self.nseg - 1))

    def nearest(
        self, px: np.ndarray, py: np.ndarray, hint: np.ndarray, half_width: int
    ) -> tuple[np.ndarray, ...]:
        """Nearest path point of each (px, py) among the segments hint ± half_width.

        Returns ``(d2p m, s m, x m, y m, tangent rad, segment index)``, arrays like ``px``.
        """
        if half_width >= self.nseg:
            # every segment: the same candidates without the (P, 2·half_width + 1) table that a huge step
            # (half_width ~ step / ds, e.g. 30 000 at 10⁴ m/s) would build
            cand = np.broadcast_to(np.arange(self.nseg), (len(px), self.nseg))
        else:
            offs = self._offsets.get(half_width)
            if offs is None:
                offs = self._offsets[half_width] = np.arange(-half_width, half_width + 1)
            cand = np.minimum(np.maximum(hint[:, None] + offs, 0), self.nseg - 1)
        g = self.table[cand]  # (P, W, 8)
        dx, dy = g[..., 2], g[..., 3]
        rx, ry = px[:, None] - g[..., 0], py[:, None] - g[..., 1]
        t = np.minimum(np.maximum((rx * dx + ry * dy) * g[..., 4], 0.0), 1.0)
        ex, ey = rx - t * dx, ry - t * dy
        d2 = ex * ex + ey * ey
        j = np.argmin(d2, axis=1)
        r = np.arange(len(px))
        gj = g[r, j]  # (P, 8)
        tj = t[r, j]
        return (
            np.sqrt(d2[r, j]), gj[:, 5] + tj * gj[:, 6], gj[:, 0] + tj * gj[:, 2], gj[:, 1] + tj * gj[:, 3],
            gj[:, 7], cand[r, j],
        )  # fmt: skip


# ---------------------------------------------------------------------------------------------- obstacles
class SafetyShape:
    """A convex polygon in the body frame (m, counter-clockwise) with what the distance queries need.

    ``centre`` (the bounding-box centre) and ``circumradius`` bound the polygon; an axis-aligned rectangle
    (every rectangular footprint, with or without margin and front sweep) takes a closed-form distance.
    """

    def __init__(self, vertices: np.ndarray) -> None:
        v = convex_hull(np.asarray(vertices, dtype=float))
        if len(v) < 3:
            raise ValueError(f"a safety shape needs a polygon of >= 3 vertices, got {len(v)}")
        self.vertices = v
        lo, hi = v.min(axis=0), v.max(axis=0)
        self.centre = 0.5 * (lo + hi)
        self.half = 0.5 * (hi - lo)
        self.circumradius = float(np.max(np.hypot(*(v - self.centre).T)))
        e = np.roll(v, -1, axis=0) - v
        self.is_box = len(v) == 4 and bool(np.all((np.abs(e[:, 0]) < 1e-12) | (np.abs(e[:, 1]) < 1e-12)))
        self._ax, self._ay = v[:, 0], v[:, 1]
        self._ex, self._ey = e[:, 0], e[:, 1]
        self._inv = 1.0 / (e[:, 0] ** 2 + e[:, 1] ** 2)

    def distance(self, qx: np.ndarray, qy: np.ndarray) -> np.ndarray:
        """Distance (m) from body-frame points (any array shape) to the polygon, 0 inside or on it."""
        return self.distance_from_centre(qx - self.centre[0], qy - self.centre[1])

    def distance_from_centre(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """:meth:`distance` for points given relative to ``centre`` (body axes)."""
        if self.is_box:
            return np.hypot(
                np.maximum(np.abs(u) - self.half[0], 0.0), np.maximum(np.abs(v) - self.half[1], 0.0)
            )
        rx = u[..., None] - (self._ax - self.centre[0])
        ry = v[..., None] - (self._ay - self.centre[1])
        t = np.minimum(np.maximum((rx * self._ex + ry * self._ey) * self._inv, 0.0), 1.0)
        dx, dy = rx - t * self._ex, ry - t * self._ey
        d = np.sqrt((dx * dx + dy * dy).min(axis=-1))
        inside = ((self._ex * ry - self._ey * rx) >= 0.0).all(axis=-1)
        return np.where(inside, 0.0, d)


class ObstacleField:
    """The obstacle cloud (world frame) with a KD-tree, queried for whole batches of poses at once.

    The KD-tree holds the cloud thinned to one point per ``voxel_m`` cell (every kept point is a real
    point, every dropped one lies within δ = voxel_m·√2 of a kept one): a nearest-neighbour query near a
    dense lidar return is then ~2.5× cheaper. Exact distances use the full cloud.

    Args:
        cloud: (N, 2) obstacle points, world frame (m).
        near_m: distances ≥ this need not be exact (no cost, no wider corridor): queries stop there.
        exact_below_m: clearances below this are exact (brute force over the nearby points).
        voxel_m: thinning cell of the KD-tree (m); 0 keeps every point.
    """

    def __init__(
        self, cloud: np.ndarray, *, near_m: float, exact_below_m: float = 0.3, voxel_m: float = 0.05
    ) -> None:
        self.cloud = np.ascontiguousarray(cloud, dtype=float).reshape(-1, 2)
        self.near_m = float(near_m)
        self.exact_below_m = float(exact_below_m)
        reps = self.cloud
        self.delta = 0.0
        if voxel_m > 0.0 and len(reps) > 1:
            cell = np.floor(reps / voxel_m).astype(np.int64)
            cell -= cell.min(axis=0)
            _, first = np.unique(cell[:, 0] * (int(cell[:, 1].max()) + 1) + cell[:, 1], return_index=True)
            reps = reps[np.sort(first)]
            self.delta = voxel_m * math.sqrt(2.0)
        self.tree = cKDTree(reps) if len(reps) else None
        self._reps = reps
        self._cx, self._cy = self.cloud[:, 0].copy(), self.cloud[:, 1].copy()
        self._rx, self._ry = reps[:, 0].copy(), reps[:, 1].copy()
        # index N (a "missing" KD-tree neighbour) maps to a far-away point
        self._padded = np.vstack((reps, [[1e12, 1e12]]))

    @property
    def empty(self) -> bool:
        return self.tree is None

    def point_distance(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Plain distance (m) from each point to the nearest (thinned) cloud point, and that point (the
        original's plain point distance, within δ)."""
        if self.tree is None:
            return np.full(len(x), np.inf), np.full((len(x), 2), np.nan)
        d, i = self.tree.query(np.column_stack((x, y)), distance_upper_bound=self.near_m)
        nop = self._padded[i]
        nop[~np.isfinite(d)] = np.nan
        return np.asarray(d), nop

    def clearance(
        self, x: np.ndarray, y: np.ndarray, th: np.ndarray, shape: SafetyShape
    ) -> tuple[np.ndarray, np.ndarray]:
        """Distance (m) from ``shape`` placed at each pose (x, y m, th rad) to the cloud; 0 if a point is
        inside or on it. Returns ``(d, nearest point (P, 2), NaN where nothing is within near_m)``.

        Stage 1 (every pose, one KD query): the nearest kept point q of the polygon centre gives the lower
        bound |q − centre| − R_circ − δ and the exact polygon distance of q (an upper bound, usually exact).
        Stage 2 (poses whose lower bound is below ``exact_below_m``): the minimum over every kept point
        within R_circ + exact_below_m of the centre (numpy brute force over a local subset, poses in spatial
        chunks) — within δ of the exact value. Stage 3 (poses left within δ of 0): the same over every
        point. So the sign of the obstacle constraint is exact, values below ``exact_below_m`` are within
        δ (exact below δ), above it an upper bound within R_circ − R_in; ≥ near_m means "far".
        """
        p = len(x)
        if self.tree is None or p == 0:
            return np.full(p, np.inf), np.full((p, 2), np.nan)
        c, s = np.cos(th), np.sin(th)
        cx, cy = float(shape.centre[0]), float(shape.centre[1])
        if cy == 0.0:  # every symmetric footprint
            gx, gy = x + c * cx, y + s * cx
        else:
            gx, gy = x + c * cx - s * cy, y + s * cx + c * cy
        r, i = self.tree.query(
            np.column_stack((gx, gy)), distance_upper_bound=self.near_m + shape.circumradius
        )
        nop = self._padded[i]
        rx, ry = nop[:, 0] - gx, nop[:, 1] - gy
        d = shape.distance_from_centre(c * rx + s * ry, c * ry - s * rx)
        lower = r - shape.circumradius - self.delta
        close = np.flatnonzero(lower < self.exact_below_m)
        if close.size:  # stage 2 over the kept points: within δ of the exact value
            self._brute(close, gx, gy, c, s, shape, d, nop, self._rx, self._ry, self._reps)
            if self.delta > 0.0:  # stage 3 over every point, where δ could flip the constraint's sign
                sign = close[d[close] <= self.delta]
                if sign.size:
                    self._brute(sign, gx, gy, c, s, shape, d, nop, self._cx, self._cy, self.cloud)
        far = np.asarray(r) == np.inf
        if far.any():  # nothing within near_m (+ the polygon): d is already huge, mark the point unknown
            d[far] = np.inf
            nop[far] = np.nan
        return d, nop

    def clearance_lower(self, x: np.ndarray, y: np.ndarray, th: np.ndarray, shape: SafetyShape) -> np.ndarray:
        """Lower bounds (m) of :meth:`clearance`'s true values: exact up to δ, within δ below
        ``exact_below_m``, at least ``exact_below_m`` − δ above it."""
        d, _ = self.clearance(x, y, th, shape)
        return np.where(d <= self.delta, d, np.minimum(d, self.exact_below_m) - self.delta)

    def _brute(
        self,
        sel: np.ndarray,
        gx: np.ndarray,
        gy: np.ndarray,
        c: np.ndarray,
        s: np.ndarray,
        shape: SafetyShape,
        d: np.ndarray,
        nop: np.ndarray,
        px: np.ndarray,
        py: np.ndarray,
        pts: np.ndarray,
        chunk: int = 128,
    ) -> None:
        """Exact minimum over the points (px, py) near the poses ``sel`` (polygon centres gx, gy), written
        into d / nop where it is lower: a numpy brute force over the points in each chunk's bounding box."""
        reach = shape.circumradius + self.exact_below_m + self.delta
        sel = sel[np.argsort(gx[sel], kind="stable")]  # spatial chunks keep the subsets small
        for k in range(0, sel.size, chunk):
            part = sel[k : k + chunk]
            sx, sy = gx[part], gy[part]
            m = np.flatnonzero(
                (px > sx.min() - reach)
                & (px < sx.max() + reach)
                & (py > sy.min() - reach)
                & (py < sy.max() + reach)
            )
            if m.size == 0:
                continue
            cs, ss = c[part][:, None], s[part][:, None]
            ux, uy = px[m][None, :] - sx[:, None], py[m][None, :] - sy[:, None]
            dd = shape.distance_from_centre(cs * ux + ss * uy, cs * uy - ss * ux)
            j = np.argmin(dd, axis=1)
            dj = dd[np.arange(part.size), j]
            better = dj < d[part]
            d[part[better]] = dj[better]
            nop[part[better]] = pts[m[j[better]]]


# ---------------------------------------------------------------------------------------------- scorers
def obstacle_cost(
    d_min: np.ndarray,
    cos_a: np.ndarray,
    beta: np.ndarray,
    *,
    k: float,
    near_m: float,
    a_po: np.ndarray | None = None,
    d_offset_m: float = 0.0,
) -> np.ndarray:
    """J_obs of thesis eq. (5.1), cos(β/2) reading (equations §4), vectorised.

    ``d_min`` (m), ``cos_a`` = cos α, ``beta`` (rad), ``k`` (m). Zero for d_min ≥ near_m or |α| > π/2.
    The exponential is evaluated at d_min + ``d_offset_m`` (``LocalPlannerParams.obstacle_cost_offset_m``).
    With ``a_po`` the original's extra factor (1 + cos a_po) is applied (original-framework §6.1).
    """
    active = (d_min < near_m) & (cos_a > 0.0)
    expo = np.minimum(k / np.maximum(d_min + d_offset_m, 1e-9), MAX_EXPONENT)
    j = cos_a * (1.0 - np.abs(np.cos(0.5 * beta))) * np.expm1(expo)
    if a_po is not None:
        j = j * (1.0 + np.cos(a_po))
    return np.where(active, j, 0.0)


@dataclass(frozen=True, slots=True)
class Weights:
    """Scorer weights (0 ⇒ scorer not added); the original's names ``score_weight_<x>``."""

    distance_to_path: float
    delta_distance_to_path: float
    curvature: float
    delta_curvature: float
    level: float
    distance_to_obstacles: float


def node_scores(
    w: Weights,
    c: Batch,
    parent_d2p: np.ndarray,
    parent_kappa: np.ndarray,
    *,
    max_depth: int,
    k: float,
    near_m: float,
    signed_delta_curvature: bool,
    original_obstacle_cost: bool,
    d_offset_m: float = 0.0,
) -> np.ndarray:
    """Weighted sum of the scorers for the candidates ``c`` (evaluated field arrays), vectorised."""
    # w₁·d2p + w₂·(d2p − d2p_parent) in one pass
    score = (w.distance_to_path + w.delta_distance_to_path) * c["d2p"]
    if w.delta_distance_to_path:
        score -= w.delta_distance_to_path * parent_d2p
    if w.curvature:
        score += w.curvature * np.abs(c["kappa"])
    if w.delta_curvature:
        dk = c["kappa"] - parent_kappa
        score += w.delta_curvature * (dk if signed_delta_curvature else np.abs(dk))
    if w.level:
        score += w.level * (max_depth - c["level"])
    if w.distance_to_obstacles:
        a_po = c["a_po"] if original_obstacle_cost else None
        score += w.distance_to_obstacles * obstacle_cost(
            c["d2o"], c["cos_a"], c["beta"], k=k, near_m=near_m, a_po=a_po, d_offset_m=d_offset_m
        )
    return score
