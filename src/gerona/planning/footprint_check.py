"""Conservative collision checks of a box footprint against an occupancy grid, fast enough for a search.

Three levels, cheapest first; each one either proves a pose free or hands over to the next, so that a
colliding pose is never accepted (the last level is exact):

1. a lower bound on the clearance (m) of a point, read from a Euclidean distance field computed once on a
   (possibly 2× coarser) blocked mask: a disc of radius r at p is free if ``clearance(p) ≥ r``. One look-up
   proves a whole motion free in open space (the disc around the box centre that contains every footprint
   the motion sweeps), or a pose (the circumscribed disc of the box);
2. ``n`` discs along the long axis of the box that together cover it;
3. the exact test: the (inflated) rotated rectangle against every blocked cell square near it, by the
   separating-axis theorem (rectangles touching count as a collision).

Coordinates are in the grid's *local* frame (the map origin at (0, 0), x along the map's x axis); the
planner converts poses once. The footprint is the body-frame bounding box of ``Footprint.vertices``
(exact for the rectangle footprints of the car presets, conservative for other polygons).

The clearance bound: with the blocked mask max-pooled to cells of size c and d the distance between the
centre of p's cell and the nearest blocked cell centre, every point of a blocked square is at least
d − c·√2 away from p (triangle inequality, each centre being within c/√2 of its points).
"""

from __future__ import annotations

import math
from array import array
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy import ndimage

from gerona.geometry import Pose2D
from gerona.planning import footprint_kernels as kernels
from gerona.planning.grid import OccupancyGrid
from gerona.robots.footprint import Footprint

_SQRT2 = math.sqrt(2.0)
#: Grids up to this many cells get a distance field at full resolution (a 1000 × 1000 map: ≈ 0.1 s once);
#: larger ones a coarser field (cells of k × k map cells, k = ⌈√(cells / this)⌉).
_FINE_CELLS_MAX = 2_000_000


class FootprintChecker:
    """Collision checks of a box footprint on one grid (immutable after construction).

    Args:
        grid: the occupancy grid; cells ≥ 50 block, unknown cells block if ``unknown_is_occupied``, and
            everything outside the grid blocks.
        footprint: the robot footprint (body frame, reference point at the origin — the rear axle of a car).
        margin_m: extra clearance kept around the footprint (m, ≥ 0).
        unknown_is_occupied: unknown (−1) cells block (default True).
        clearance_factor: the distance field's cell size in map cells (None: 1 up to 2 million cells,
            then the smallest k that keeps the field within that size).
        distance_m: the (height, width) distance field (m) of exactly this blocked mask at map resolution
            (an inflation layer's ``dist_m`` with the same obstacle rule), reused instead of a new distance
            transform when the field is at map resolution; values must be exact or underestimated.

    Attributes used by the planner's inner loop: ``clear`` (flat ``array('d')``, row-major, clearance
    lower bound in m, padded by one blocked ring), ``clear_inv_res``, ``clear_w``, ``clear_h``; the box
    ``cx``, ``cy`` (centre in the body frame), ``hl``, ``hw`` (half sizes), ``r_box`` (half diagonal),
    ``rho_max`` (largest distance of a box corner from the reference point) and ``r_inscribed`` (largest
    disc about the reference point inside the box; 0 if the point is outside it); ``margin_m`` the margin
    the box was grown by.
    """

    def __init__(
        self,
        grid: OccupancyGrid,
        footprint: Footprint,
        *,
        margin_m: float = 0.0,
        unknown_is_occupied: bool = True,
        clearance_factor: int | None = None,
        distance_m: np.ndarray | None = None,
    ) -> None:
        v = np.asarray(footprint.vertices, dtype=float)
        x0, x1 = float(v[:, 0].min()) - margin_m, float(v[:, 0].max()) + margin_m
        y0, y1 = float(v[:, 1].min()) - margin_m, float(v[:, 1].max()) + margin_m
        self.cx, self.cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        self.hl, self.hw = 0.5 * (x1 - x0), 0.5 * (y1 - y0)
        self.r_box = math.hypot(self.hl, self.hw)
        self.margin_m = float(margin_m)
        self.rho_max = max(math.hypot(px, py) for px in (x0, x1) for py in (y0, y1))
        self.r_inscribed = max(0.0, min(-x0, x1, -y0, y1))
        self.res = float(grid.resolution)
        # C order: the one array layout the compiled checks are loaded for (`footprint_kernels.ready`)
        self.blocked = np.ascontiguousarray(grid.occupied_mask(unknown_is_occupied=unknown_is_occupied))
        self.height, self.width = self.blocked.shape
        self.size_x, self.size_y = self.width * self.res, self.height * self.res
        # Covering discs (body frame centres): one row along the long axis, then two rows (tighter).
        long_is_x = self.hl >= self.hw
        h_long, h_short = (self.hl, self.hw) if long_is_x else (self.hw, self.hl)

        def place(lon: float, lat: float) -> tuple[float, float]:
            return (self.cx + lon, self.cy + lat) if long_is_x else (self.cx + lat, self.cy + lon)

        n = max(1, math.ceil(1.5 * h_long / h_short))
        self.r_cover = math.hypot(h_long / n, h_short)
        self.cover = [place(-h_long + (2 * k + 1) * h_long / n, 0.0) for k in range(n)]
        n2 = max(1, math.ceil(3.0 * h_long / h_short))
        self.r_cover2 = math.hypot(h_long / n2, 0.5 * h_short)
        self.cover2 = [
            place(-h_long + (2 * k + 1) * h_long / n2, lat)
            for k in range(n2)
            for lat in (-0.5 * h_short, 0.5 * h_short)
        ]
        # Discs of radius h_short inside the box (centres on the long axis): a blocked point in one of them
        # is a certain collision.
        span = max(0.0, h_long - h_short)
        m = max(1, math.ceil(span / h_short) + 1)
        self.inner = [place(-span + 2.0 * span * k / (m - 1) if m > 1 else 0.0, 0.0) for k in range(m)]
        self.r_inner = h_short
        self._cover_np, self._cover2_np, self._inner_np = (
            np.array(d) for d in (self.cover, self.cover2, self.inner)
        )
        if clearance_factor is None:
            clearance_factor = max(1, math.ceil(math.sqrt(self.height * self.width / _FINE_CELLS_MAX)))
        k = int(clearance_factor)
        self.clear_res = k * self.res
        hc, wc = -(-self.height // k), -(-self.width // k)
        if k == 1 and distance_m is not None and np.shape(distance_m) == self.blocked.shape:
            # the grid's field, and the blocked ring round it: the distance to the nearest edge
            jj, ii = np.ogrid[0 : self.height + 2, 0 : self.width + 2]
            edge = np.minimum(np.minimum(jj, self.height + 1 - jj), np.minimum(ii, self.width + 1 - ii))
            self.dist_m = edge * self.res
            self.dist_m[1:-1, 1:-1] = np.minimum(self.dist_m[1:-1, 1:-1], distance_m)
        else:
            pooled = np.ones((hc * k, wc * k), dtype=bool)
            pooled[: self.height, : self.width] = self.blocked
            pooled = np.any(pooled.reshape(hc, k, wc, k), axis=(1, 3))
            padded = np.ones((hc + 2, wc + 2), dtype=bool)
            padded[1:-1, 1:-1] = pooled
            #: distance (m) from each coarse cell centre to the nearest blocked coarse cell centre
            self.dist_m = ndimage.distance_transform_edt(~padded) * self.clear_res
        # an array (not a list): built in a few ms even for millions of cells, indexed in ~50 ns
        self.clear_np = (self.dist_m - self.clear_res * _SQRT2).ravel()
        self.clear = array("d", self.clear_np.tobytes())
        self.clear_inv_res = 1.0 / self.clear_res
        self.clear_h, self.clear_w = self.dist_m.shape
        self._turns: TurnTable | None = None
        # the compiled checks' constants (`footprint_kernels.GEO`)
        const = {"inner_limit": self.r_inner - 2.0 * _SQRT2 * self.clear_res, "clear_w": float(self.clear_w),
                 "clear_h": float(self.clear_h)}  # fmt: skip
        self.geo = np.array([const.get(k, getattr(self, k, None)) for k in kernels.GEO], dtype=np.float64)
        kernels.ready()

    def turn_table(self) -> TurnTable:
        """The :class:`TurnTable` of this footprint (built on first use, ≈ 2 ms)."""
        if self._turns is None:
            self._turns = TurnTable(self)
        return self._turns

    @property
    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The arrays the compiled pose checks take first (`gerona.planning.footprint_kernels`: clearance,
        blocked cells, constants, covering discs (one row, two rows), inner discs)."""
        return self.clear_np, self.blocked, self.geo, self._cover_np, self._cover2_np, self._inner_np

    # ------------------------------------------------------------------ level 1: discs
    def clearance(self, x: float, y: float) -> float:
        """A lower bound (m) on the distance from point (x, y) (local frame) to any blocked area
        (negative or −inf near or outside the grid)."""
        fx = x * self.clear_inv_res + 1.0
        fy = y * self.clear_inv_res + 1.0
        if 0.0 <= fx < self.clear_w and 0.0 <= fy < self.clear_h:
            return self.clear[int(fy) * self.clear_w + int(fx)]
        return -math.inf

    def pose_free(self, x: float, y: float, yaw: float, inflate_m: float = 0.0) -> bool:
        """True if the footprint grown by ``inflate_m`` (m) at pose (x, y, yaw) overlaps no blocked cell.

        Tries the circumscribed disc, the covering discs (one row, then two), a certain-collision test
        (a blocked point within the box's inner discs), then the exact rectangle test (compiled:
        `gerona.planning.footprint_kernels.pose_free`).
        """
        return kernels.pose_free(self.clear_np, self.blocked, self.geo, self._cover_np, self._cover2_np,
                                 self._inner_np, float(x), float(y), float(yaw),
                                 float(inflate_m))  # fmt: skip

    # ------------------------------------------------------------------ level 3: exact
    def pose_free_exact(self, x: float, y: float, yaw: float, inflate_m: float = 0.0) -> bool:
        """The exact test: no blocked cell square intersects the rotated rectangle grown by ``inflate_m``,
        and the rectangle lies inside the grid (separating-axis theorem, touching = collision; compiled:
        `gerona.planning.footprint_kernels.pose_free_exact`)."""
        return kernels.pose_free_exact(self.blocked, self.geo, float(x), float(y), float(yaw),
                                       float(inflate_m))  # fmt: skip

    def poses_free(self, xs: np.ndarray, ys: np.ndarray, yaws: np.ndarray, inflate_m: float = 0.0) -> bool:
        """True if every pose is free (as :meth:`pose_free`): a certain collision of any pose ends the test
        at once; then the disc levels of each pose; the rest by the exact test, spread-out poses first (a
        collision is usually found early). Compiled (`gerona.planning.footprint_kernels.poses_free`).
        Coordinates of any number type are checked as floats (one compiled signature per kernel)."""
        xs, ys, yaws = (np.ascontiguousarray(a, dtype=np.float64).reshape(-1) for a in (xs, ys, yaws))
        return kernels.poses_free(self.clear_np, self.blocked, self.geo, self._cover_np, self._cover2_np,
                                  self._inner_np, xs, ys, yaws, float(inflate_m))  # fmt: skip

    # ------------------------------------------------------------------ motions (circular arcs)
    def arc_probe(self, kappa: float, sigma_m: float, step_m: float) -> tuple:
        """What :meth:`arc_free` needs for the arc of curvature ``kappa`` (1/m) and signed length
        ``sigma_m`` (m, < 0 reverse) from the reference pose, checked at poses ≤ ``step_m`` apart:
        ``(bx, by, sweep_r, samples, inflate)`` — the box centre at mid-arc (body frame) and the radius of
        a disc about it that holds every footprint of the motion, the sample poses (dx, dy, dθ) at the
        middles of equal pieces, and the growth that makes each sample cover its piece (half the largest
        displacement of a footprint point along a piece: ds·(1 + |κ|·ρ_max)/2)."""
        m = max(1, math.ceil(abs(sigma_m) / step_m - 1e-9))
        ds = abs(sigma_m) / m
        samples = np.array([arc_displacement(kappa, sigma_m * (k - 0.5) / m) for k in range(1, m + 1)])
        mx, my, mth = arc_displacement(kappa, 0.5 * sigma_m)
        bx = mx + math.cos(mth) * self.cx - math.sin(mth) * self.cy
        by = my + math.sin(mth) * self.cx + math.cos(mth) * self.cy
        # the box centre moves at most |σ|/2·(1 + |κ|·|c|) from its mid-arc position
        sweep = self.r_box + 0.5 * abs(sigma_m) * (1.0 + abs(kappa) * math.hypot(self.cx, self.cy))
        return bx, by, sweep, samples, 0.5 * ds * (1.0 + abs(kappa) * self.rho_max)

    def arc_free(self, x: float, y: float, yaw: float, probe: tuple) -> bool:
        """True if the arc described by ``probe`` (:meth:`arc_probe`) driven from pose (x, y, yaw) sweeps
        no blocked cell: one look-up for the whole motion in open space, else every sample pose."""
        bx, by, sweep, samples, inflate = probe
        c, s = math.cos(yaw), math.sin(yaw)
        if self.clearance(x + c * bx - s * by, y + s * bx + c * by) >= sweep:
            return True
        return kernels.samples_free(self.clear_np, self.blocked, self.geo, self._cover_np, self._cover2_np,
                                    self._inner_np, x, y, yaw, samples, inflate, -math.inf, 0.0)  # fmt: skip

    def turn_free(self, x: float, y: float, yaw: float, probe: tuple, known_free_rad: float) -> bool:
        """True if the turn on the spot of ``probe`` (a rotation probe: samples (0, 0, θ) grown by its
        inflation) from pose (x, y, yaw) sweeps no blocked cell, given that the first ``known_free_rad`` of
        it are free (`TurnTable`): only the samples beyond that are checked."""
        samples, inflate = probe[3], probe[4]
        # a sample covers ± half the spacing: its first angle
        half = abs(samples[0][2]) if len(samples) else 0.0
        return kernels.samples_free(self.clear_np, self.blocked, self.geo, self._cover_np, self._cover2_np,
                                    self._inner_np, x, y, yaw, samples, inflate, known_free_rad,
                                    half)  # fmt: skip


def arc_displacement(kappa: float, sigma_m: float) -> tuple[float, float, float]:
    """Body-frame displacement (dx, dy in m, dθ in rad) of the reference point after the signed arc length
    ``sigma_m`` at curvature ``kappa`` (1/m) (bicycle model about the rear axle: κ = tan δ / wheelbase)."""
    if abs(kappa) < 1e-12:
        return sigma_m, 0.0, 0.0
    a = kappa * sigma_m
    return math.sin(a) / kappa, (1.0 - math.cos(a)) / kappa, a


def world_poses_free(checker: FootprintChecker, origin: Pose2D) -> Any:
    """``poses_free(x, y, yaw, inflate)`` on world poses (the checker works in the grid's frame)."""
    c, s = math.cos(origin.yaw), math.sin(origin.yaw)

    def poses_free(x: np.ndarray, y: np.ndarray, yaw: np.ndarray, inflate_m: float) -> bool:
        """Free at every pose, each grown to cover the way to its neighbours: ``inflate_m`` (half the point
        spacing) plus half its larger heading step times the farthest corner's distance (poses are checked
        in groups of equal growth, rounded up to 5 mm)."""
        dx, dy = np.asarray(x) - origin.x, np.asarray(y) - origin.y
        lx, ly, yaw = c * dx + s * dy, -s * dx + c * dy, np.asarray(yaw) - origin.yaw
        turn = np.abs(np.diff(np.unwrap(yaw))) if len(yaw) > 1 else np.zeros(0)
        side = np.maximum(np.concatenate(([0.0], turn)), np.concatenate((turn, [0.0])))
        grow = np.ceil((inflate_m + 0.5 * side * checker.rho_max) / 0.005) * 0.005
        groups = [grow == v for v in np.unique(grow)]
        return all(checker.poses_free(lx[g], ly[g], yaw[g], float(grow[g][0])) for g in groups)

    return poses_free


def dense_poses(path: Any, step_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """Poses (x, y and the robot's yaw along the path: the tangent, + π on a reversed segment) at most
    ``step_m`` apart along a `gerona.path.Path` (linear in between) and their spacing."""
    n = max(2, math.ceil(path.length / step_m) + 1)
    s = np.linspace(0.0, path.length, n)
    yaw = np.unwrap(path.yaw_along())
    return (
        np.interp(s, path.s, path.x),
        np.interp(s, path.s, path.y),
        np.interp(s, path.s, yaw),
        float(s[1] - s[0]),
    )


def first_collision(
    seq: Any,
    checker: FootprintChecker,
    origin: Pose2D,
    yaw_offsets: Callable[[Any, np.ndarray], np.ndarray] | None = None,
    margin_m: float = 0.0,
    headings: Callable[[Any, np.ndarray], np.ndarray] | None = None,
) -> tuple[float, float] | None:
    """Where the footprint, posed along ``seq`` (a `gerona.path.PathSequence` in the grid's frame; the
    heading of each segment's tangent, every half map cell, each pose grown to cover the way to the next),
    first meets an obstacle: its (x, y) in m, or None if it never does. Turns on the spot between
    segments are not checked (the navigator checks its own turns). ``yaw_offsets(segment, s)``: headings
    (rad) added to the tangent's at arc lengths ``s`` (the heading the robot holds there, for example).
    ``margin_m``: the footprint grown by this much all round (m). ``headings(segment, s)``: the headings
    themselves (rad) at arc lengths ``s``, instead of the tangent's (a plan that carries its body
    headings)."""
    free = world_poses_free(checker, origin)
    for seg in seq:
        if seg.n < 2:
            continue
        x, y, yaw, h = dense_poses(seg, 0.5 * checker.res)
        if headings is not None:
            yaw = np.asarray(headings(seg, np.linspace(0.0, seg.length, len(x))), dtype=float)
        elif yaw_offsets is not None:
            yaw = yaw + yaw_offsets(seg, np.linspace(0.0, seg.length, len(x)))
        grow = 0.5 * h + margin_m
        if free(x, y, yaw, grow):
            continue
        lo, hi = 0, len(x)  # bisect for the first pose (with its neighbours) that collides
        while hi - lo > 1:
            mid = (lo + hi) // 2
            if free(x[: mid + 1], y[: mid + 1], yaw[: mid + 1], grow):
                lo = mid
            else:
                hi = mid
        k = min(hi, len(x) - 1)
        return float(x[k]), float(y[k])
    return None


class TurnTable:
    """How far the footprint of a :class:`FootprintChecker` can turn on the spot about its reference point,
    from one look at the blocked cells round a pose instead of a pose check every few degrees.

    For a point at distance r from the reference point and body-frame bearing α, a turn by ψ > 0 (counter-
    clockwise) moves its bearing to α − ψ; the table holds, per (r, α) bin, the smallest ψ ≥ 0 (and the
    smallest clockwise turn) at which the point lies in the box grown by the cell's half diagonal (a blocked
    cell square meets the box only if its centre lies there), by half a radial bin and by a bearing bin's
    arc (the bins' own slack). :meth:`free_turns` takes the smallest over the blocked cells within reach: a
    turn up to it (less one bearing bin) is free. Conservative: a turn it refuses may still be free (the
    search then checks its poses)."""

    def __init__(self, checker: FootprintChecker, bearing_bins: int = 720) -> None:
        self.checker = checker
        res = checker.res
        self.dr = 0.25 * res
        self.da = 2.0 * math.pi / bearing_bins
        x0, x1 = checker.cx - checker.hl, checker.cx + checker.hl
        y0, y1 = checker.cy - checker.hw, checker.cy + checker.hw
        self.reach = checker.rho_max + res
        g = res / _SQRT2 + 0.5 * self.dr + self.reach * self.da
        self.reach += g
        nr = math.ceil(self.reach / self.dr) + 1
        r = (np.arange(nr) + 0.5) * self.dr
        a = (np.arange(bearing_bins) + 0.5) * self.da
        px, py = r[:, None] * np.cos(a)[None, :], r[:, None] * np.sin(a)[None, :]
        inside = (px >= x0 - g) & (px <= x1 + g) & (py >= y0 - g) & (py <= y1 + g)
        n = bearing_bins
        idx = np.arange(2 * n)[None, :]
        both = np.concatenate((inside, inside), axis=1)
        last = np.maximum.accumulate(np.where(both, idx, -(10**9)), axis=1)[:, n:]
        nxt = np.minimum.accumulate(np.where(both, idx, 10**9)[:, ::-1], axis=1)[:, ::-1][:, :n]
        self.ccw = (np.arange(n, 2 * n)[None, :] - last) * self.da  # ψ until contact turning left
        self.cw = (nxt - np.arange(n)[None, :]) * self.da  # and turning right
        self.ccw[~inside.any(axis=1)] = math.inf
        self.cw[~inside.any(axis=1)] = math.inf

    def free_turns(self, x: float, y: float, yaw: float) -> tuple[float, float]:
        """(left, right): how far (rad, ≥ 0) the footprint at pose (x, y, yaw) (the checker's frame) may
        turn counter-clockwise and clockwise on the spot without meeting a blocked cell; (0, 0) where the
        pose is too near the grid's edge to tell. Compiled
        (`gerona.planning.footprint_kernels.free_turns`)."""
        ch = self.checker
        return kernels.free_turns(ch.blocked, self.ccw, self.cw, ch.res, self.reach, self.dr, self.da,
                                  ch.size_x, ch.size_y, float(x), float(y), float(yaw))  # fmt: skip
