"""Footprint-versus-point-cloud queries: collision within a margin, clearance, and swept arcs.

Build one :class:`CloudChecker` per obstacle cloud (per control cycle), then ask it any number of
questions about a footprint polygon placed at a pose ``(x, y, yaw)``::

    checker = CloudChecker(obs.obstacles)                 # N×2, here the robot frame
    checker.collides(robot.footprint, 0.0, 0.0, 0.0, margin_m=0.1)
    checker.distance(robot.footprint, 1.0, 0.0, 0.0)      # m, 0.0 if a point is inside
    checker.collides_swept(robot.footprint, 0.0, 0.0, 0.0, kappa=0.5, length_m=2.0, margin_m=0.05)

Frames: the checker transforms nothing; poses are given in the frame of the cloud. An
:class:`~gerona.observation.Observation` cloud is in the **robot frame**, where the robot stands at
``(0, 0, 0)``; a cloud transformed into the world frame takes world poses. ``frame`` only labels the cloud.

Geometry is exact: a point collides with a footprint within ``margin_m`` iff it lies inside the polygon
(even-odd rule) or its point-to-segment distance to the boundary is ≤ ``margin_m`` (``margin_m`` grows the
polygon with rounded corners: the Minkowski sum with a disc). The spatial index only proposes candidates.
This is the thesis's obstacle distance "taking into account the dimensions of the robot, plus an
additional static safety area" (thesis §5.3.2); the speed-scaled front area is the collision box of
:mod:`gerona.safety.collision_box`.

Swept footprints follow a constant-curvature arc from the start pose (curvature ``kappa`` in 1/m, > 0
turning left; signed arc length ``length_m``, < 0 driving backwards). Poses are sampled at the spacing
``ds = 2·margin_m / v_max`` (:func:`sweep_spacing`), where ``v_max = max over vertices |(1 − κ·y_b, κ·x_b)|``
is the largest distance a footprint point moves per metre of arc (constant along the arc, largest at a
vertex). Any pose of the arc is within ds/2 of a sample, so every point of the continuous sweep lies within
``margin_m`` of a sampled footprint: the sampled test with ``margin_m`` never misses a point of the exact
sweep, and never reports one farther than ``margin_m`` from it.

Index: a uniform grid hash (points sorted by cell, row-major, so the cells of one grid row of a query box
are one contiguous slice, plus a summed-area table of the cell counts; the default) or
``scipy.spatial.cKDTree`` (``backend="kdtree"``). ``benchmarks/collision.py`` measures both on clouds of
500, 2,000 and 10,000 points (CPU µs per call on the project machine, 2,000 points, Summit XL footprint;
lidar-like outline scene / uniform scene): build ≈ 250 grid vs ≈ 450–540 tree; ``collides`` 19 / 21 vs
31 / 34; ``distance`` 99 / 28 vs 149 / 38; ``collides_swept`` (2 m arc, margin 0.05 m) 126 / 146 vs
144 / 170; ``distance_swept`` 244 / 161 vs 380 / 183. The grid wins every figure (the tree's per-call
overhead alone is ~15 µs), so it is the default. Points are held as complex numbers ``x + iy`` (a frame
change is one multiplication); single-pose queries with few candidates run in scalar python, which beats
numpy's per-call overhead on small arrays.
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal, overload

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from gerona.errors import ConfigError
from gerona.polygon import Edge as _Edge
from gerona.polygon import point_polygon as _point_polygon
from gerona.robots.footprint import Footprint

__all__ = ["BACKENDS", "CloudChecker", "FootprintShape", "sweep_poses", "sweep_spacing"]

#: Spatial index implementations of :class:`CloudChecker`.
BACKENDS = ("grid", "kdtree")

#: Default grid cell size (m): about a footprint's half size, so a query touches 2–4 grid rows.
DEFAULT_CELL_M = 0.3
#: The grid never has more cells than this many per point (coarser cells for sparse, wide clouds).
_CELLS_PER_POINT = 8
_MIN_CELLS = 4096
#: Up to this many candidates a single-pose query runs in scalar python (numpy costs 1–2 µs per call on
#: small arrays here, which dominates for the few points near one footprint).
_SCALAR_MAX = 40
#: A sweep samples at most this many poses (ConfigError beyond: margin_m / tol_m tiny for length_m).
MAX_SWEEP_POSES = 200_000
#: (cloud point, pose) pairs a sweep measures at once (the poses in chunks, so memory stays bounded).
_PAIR_CHUNK = 1 << 20

_Pairs = tuple[np.ndarray, np.ndarray, np.ndarray]  # pose index, body-frame point (complex), box gap (m)
_Box = tuple[float, float, float, float]  # x0, y0, x1, y1 (m)
Candidates = np.ndarray | list[complex]  # points x + iy: an array, or a short python list (scalar path)


@dataclass(frozen=True, eq=False)
class FootprintShape:
    """A footprint polygon prepared for the queries (body frame, m). Build with :meth:`of`.

    ``is_box``: the polygon is its own axis-aligned bounding box (every rectangle preset); then the
    distance to the box is the exact clearance and the edge loop is skipped.
    """

    footprint: Footprint
    vx: np.ndarray = field(repr=False)
    vy: np.ndarray = field(repr=False)
    ex: np.ndarray = field(repr=False)
    ey: np.ndarray = field(repr=False)
    inv_l2: np.ndarray = field(repr=False)
    slope: np.ndarray = field(repr=False)  # ex/ey (0 for horizontal edges), for the even-odd test
    edges: tuple[_Edge, ...] = field(repr=False)  # the same edges as python floats
    xmin: float
    xmax: float
    ymin: float
    ymax: float
    is_box: bool
    #: Centre (m, x + iy) and half length / half width (m) of the body-frame bounding box.
    box_center: complex = field(init=False)
    box_half: tuple[float, float] = field(init=False)
    vz: np.ndarray = field(init=False, repr=False)  # the vertices as x + iy

    @classmethod
    def of(cls, footprint: Footprint | FootprintShape) -> FootprintShape:
        """The prepared shape of ``footprint`` (memoised per footprint object)."""
        if isinstance(footprint, FootprintShape):
            return footprint
        hit = _SHAPES.get(id(footprint))
        if hit is not None and hit.footprint is footprint:
            return hit
        v = np.asarray(footprint.vertices, dtype=float)
        e = np.roll(v, -1, axis=0) - v
        l2 = np.einsum("ij,ij->i", e, e)
        inv_l2 = np.where(l2 > 0.0, 1.0 / np.where(l2 > 0.0, l2, 1.0), 0.0)
        lo, hi = v.min(axis=0), v.max(axis=0)
        on_x = np.isclose(v[:, 0], lo[0], atol=1e-12) | np.isclose(v[:, 0], hi[0], atol=1e-12)
        on_y = np.isclose(v[:, 1], lo[1], atol=1e-12) | np.isclose(v[:, 1], hi[1], atol=1e-12)
        shape = cls(
            footprint=footprint,
            vx=v[:, 0].copy(),
            vy=v[:, 1].copy(),
            ex=e[:, 0].copy(),
            ey=e[:, 1].copy(),
            inv_l2=inv_l2,
            slope=np.where(e[:, 1] != 0.0, e[:, 0] / np.where(e[:, 1] != 0.0, e[:, 1], 1.0), 0.0),
            edges=tuple(
                (float(a[0]), float(a[1]), float(d[0]), float(d[1]), float(k))
                for a, d, k in zip(v, e, inv_l2, strict=True)
            ),
            xmin=float(lo[0]),
            xmax=float(hi[0]),
            ymin=float(lo[1]),
            ymax=float(hi[1]),
            is_box=len(v) == 4 and bool(np.all(on_x & on_y)),
        )
        if len(_SHAPES) >= 64:
            _SHAPES.clear()
        _SHAPES[id(footprint)] = shape
        return shape

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "box_center", complex(0.5 * (self.xmin + self.xmax), 0.5 * (self.ymin + self.ymax))
        )
        object.__setattr__(self, "box_half", (0.5 * (self.xmax - self.xmin), 0.5 * (self.ymax - self.ymin)))
        object.__setattr__(self, "vz", self.vx + 1j * self.vy)

    def max_point_speed(self, kappa: float) -> float:
        """Largest speed of a footprint point per metre of arc on an arc of curvature ``kappa`` (-)."""
        return max(math.hypot(1.0 - kappa * e[1], kappa * e[0]) for e in self.edges)

    def box_gap(self, q: np.ndarray) -> np.ndarray:
        """Distance (m) of body-frame points ``q`` (complex) to the body bounding box, 0 inside.

        A lower bound on the distance to the polygon, exact for a box.
        """
        hx, hy = self.box_half
        r = q - self.box_center
        return np.hypot(np.maximum(np.abs(r.real) - hx, 0.0), np.maximum(np.abs(r.imag) - hy, 0.0))

    def clearance2(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Body-frame points ``q`` (complex): inside the polygon (even-odd rule), squared distance (m²)
        to its boundary."""
        qx, qy = q.real[:, None], q.imag[:, None]
        wx = qx - self.vx
        wy = qy - self.vy
        cross = ((self.vy > qy) != ((self.vy + self.ey) > qy)) & (wx < wy * self.slope)
        inside = (np.count_nonzero(cross, axis=1) & 1).astype(bool)
        t = np.clip((wx * self.ex + wy * self.ey) * self.inv_l2, 0.0, 1.0)
        dx = wx - t * self.ex
        dy = wy - t * self.ey
        return inside, np.min(dx * dx + dy * dy, axis=1)


#: Prepared shapes by footprint id (a bounded memo; the footprint is kept so its id cannot be reused).
_SHAPES: dict[int, FootprintShape] = {}
#: A footprint, or one prepared with :meth:`FootprintShape.of` (both are accepted by every query).
FootprintLike = Footprint | FootprintShape


def sweep_spacing(shape: FootprintLike, kappa: float, margin_m: float) -> float:
    """Arc-length spacing (m) of sampled poses that lets no point slip between samples within ``margin_m``.

    ``ds = 2·margin_m / v_max`` with ``v_max`` = :meth:`FootprintShape.max_point_speed`: a body point moves
    at most ``ds/2 · v_max = margin_m`` between a pose on the arc and the nearest sample.
    """
    return 2.0 * margin_m / FootprintShape.of(shape).max_point_speed(kappa)


def sweep_poses(
    x: float, y: float, yaw: float, *, kappa: float, length_m: float, spacing_m: float
) -> np.ndarray:
    """Poses (M×3: x, y, yaw) along a constant-curvature arc, both ends included, spacing ≤ ``spacing_m``.

    ``kappa`` 1/m (> 0 left), ``length_m`` the signed arc length (< 0: backwards along the same circle).
    """
    t, _ = _arc(x, y, yaw, kappa, length_m, spacing_m)
    return np.column_stack([t.real, t.imag, yaw + kappa * np.linspace(0.0, length_m, len(t))])


def _arc(
    x: float, y: float, yaw: float, kappa: float, length: float, spacing: float
) -> tuple[np.ndarray, np.ndarray]:
    """Sampled arc poses as positions t = x + iy and rotations rot = e^{−i·yaw} (complex arrays)."""
    if not (math.isfinite(kappa) and math.isfinite(length)):
        raise ConfigError(f"sweep kappa and length_m must be finite, got {kappa}, {length}")
    n = max(1, math.ceil(abs(length) / spacing)) if length != 0.0 else 0
    if n > MAX_SWEEP_POSES:
        raise ConfigError(
            f"a sweep of length_m {length} at a pose spacing of {spacing:.3g} m needs {n} poses (at most "
            f"{MAX_SWEEP_POSES}): margin_m / tol_m is too small for that length"
        )
    s = np.arange(n + 1) * (length / n) if n else np.zeros(1)
    e0 = cmath.exp(1j * yaw)
    if abs(kappa) > 1e-9:
        e = np.exp(1j * kappa * s)
        return complex(x, y) + (e0 / (1j * kappa)) * (e - 1.0), (e * e0).conjugate()
    return complex(x, y) + e0 * s, np.full(n + 1, e0.conjugate())


class _PointIndex:
    """A spatial index of a cloud's points: `box` gives the candidates of a query box."""

    z: np.ndarray  # the points, x + iy
    cell: float

    @overload
    def box(
        self, x0: float, y0: float, x1: float, y1: float, *, small: Literal[False] = ...
    ) -> np.ndarray: ...
    @overload
    def box(self, x0: float, y0: float, x1: float, y1: float, *, small: bool) -> Candidates: ...
    def box(self, x0: float, y0: float, x1: float, y1: float, *, small: bool = False) -> Candidates:
        """The points (complex) of the index that may lie in the box [x0, x1] × [y0, y1] (m).

        With ``small``, up to :data:`_SCALAR_MAX` points come back as a python list (for the scalar path).
        """
        return self._candidates(x0, y0, x1, y1, small)

    def _candidates(self, x0: float, y0: float, x1: float, y1: float, small: bool) -> Candidates:
        raise NotImplementedError


class _Grid(_PointIndex):
    """Uniform grid hash: points sorted by cell (row-major), so one grid row of a box is one slice."""

    def __init__(self, pts: np.ndarray, cell_m: float) -> None:
        self.x0, self.y0 = float(pts[:, 0].min()), float(pts[:, 1].min())
        wx = max(float(pts[:, 0].max()) - self.x0, 1e-9)
        wy = max(float(pts[:, 1].max()) - self.y0, 1e-9)
        budget = max(_MIN_CELLS, _CELLS_PER_POINT * len(pts))
        # cells of the area span/budget, and at least the longer side/budget wide: a flat cloud (points on
        # one line, one of them 10⁷ m away) would otherwise get 0.3 m cells along its length (3·10⁷ cells)
        self.cell = max(cell_m, math.sqrt(wx * wy / budget), max(wx, wy) / budget)
        ix = ((pts[:, 0] - self.x0) / self.cell).astype(np.int64)
        iy = ((pts[:, 1] - self.y0) / self.cell).astype(np.int64)
        self.nx, self.ny = int(ix.max()) + 1, int(iy.max()) + 1
        key = iy * self.nx + ix
        sorted_pts = pts[np.argsort(key, kind="stable")]
        self.z = sorted_pts[:, 0] + 1j * sorted_pts[:, 1]
        self.starts = np.concatenate(([0], np.cumsum(np.bincount(key, minlength=self.nx * self.ny))))
        self._zl: list[complex] | None = None  # the points as a python list, made on first use
        self._sat: np.ndarray | None = None  # summed-area table of the cell counts, made on first use

    def _cells(self, x0: float, y0: float, x1: float, y1: float) -> tuple[int, int, int, int] | None:
        """Cell index ranges i0..i1, j0..j1 of the cells that meet the box (None if none)."""
        c = self.cell
        i0, i1 = max(0, int((x0 - self.x0) // c)), min(self.nx - 1, int((x1 - self.x0) // c))
        j0, j1 = max(0, int((y0 - self.y0) // c)), min(self.ny - 1, int((y1 - self.y0) // c))
        return None if i0 > i1 or j0 > j1 else (i0, i1, j0, j1)

    def count(self, x0: float, y0: float, x1: float, y1: float) -> int:
        """Number of points in the cells that meet the box [x0, x1] × [y0, y1] (m), in O(1)."""
        cells = self._cells(x0, y0, x1, y1)
        if cells is None:
            return 0
        i0, i1, j0, j1 = cells
        sat = self._sat
        if sat is None:
            sat = np.zeros((self.ny + 1, self.nx + 1), dtype=np.int64)
            sat[1:, 1:] = np.diff(self.starts).reshape(self.ny, self.nx).cumsum(0).cumsum(1)
            self._sat = sat
        return int(sat[j1 + 1, i1 + 1] - sat[j0, i1 + 1] - sat[j1 + 1, i0] + sat[j0, i0])

    def _candidates(self, x0: float, y0: float, x1: float, y1: float, small: bool) -> Candidates:
        """The points of every cell that meets the box."""
        cells = self._cells(x0, y0, x1, y1)
        if cells is None:
            return [] if small else self.z[:0]
        i0, i1, j0, j1 = cells
        st, nx = self.starts, self.nx
        if i0 == 0 and i1 == nx - 1:  # whole rows are contiguous too
            ranges = [(st[j0 * nx], st[(j1 + 1) * nx])]
        else:
            ranges = [(st[j * nx + i0], st[j * nx + i1 + 1]) for j in range(j0, j1 + 1)]
        if small and sum(b - a for a, b in ranges) <= _SCALAR_MAX:
            if self._zl is None:
                self._zl = self.z.tolist()
            zl = self._zl
            out: list[complex] = []
            for a, b in ranges:
                out += zl[a:b]
            return out
        z = self.z
        return (
            z[ranges[0][0] : ranges[0][1]]
            if len(ranges) == 1
            else np.concatenate([z[a:b] for a, b in ranges])
        )


class _KDTree(_PointIndex):
    """``scipy.spatial.cKDTree``; a box query asks for the disc around the box."""

    cell = DEFAULT_CELL_M

    def __init__(self, pts: np.ndarray) -> None:
        self.z = pts[:, 0] + 1j * pts[:, 1]
        self.tree = cKDTree(pts)

    def _candidates(self, x0: float, y0: float, x1: float, y1: float, small: bool) -> Candidates:
        r = 0.5 * math.hypot(x1 - x0, y1 - y0)
        idx = self.tree.query_ball_point((0.5 * (x0 + x1), 0.5 * (y0 + y1)), r, return_sorted=False)
        if small and len(idx) <= _SCALAR_MAX:
            return self.z[idx].tolist() if idx else []
        return self.z[idx] if idx else self.z[:0]


class CloudChecker:
    """Exact footprint queries against one obstacle point cloud.

    Args:
        points: N×2 obstacle points (m) in one frame (N may be 0).
        frame: label of the points' frame (``"robot"`` for an Observation cloud); poses use the same frame.
        backend: ``"grid"`` (default, uniform grid hash) or ``"kdtree"`` (scipy cKDTree).
        cell_m: grid cell size (m), default 0.3 (enlarged for wide sparse clouds).

    Raises:
        ConfigError: ``points`` is not N×2 or not finite, unknown ``backend``, or ``cell_m`` ≤ 0.
    """

    def __init__(
        self,
        points: ArrayLike,
        *,
        frame: str = "robot",
        backend: str = "grid",
        cell_m: float = DEFAULT_CELL_M,
    ) -> None:
        pts = np.asarray(points, dtype=float)
        if pts.size == 0:
            pts = np.zeros((0, 2))
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ConfigError(f"CloudChecker points must be an N×2 array, got shape {pts.shape}")
        if not np.isfinite(pts).all():
            raise ConfigError("CloudChecker points must be finite (got NaN or inf)")
        if backend not in BACKENDS:
            raise ConfigError(f"CloudChecker backend must be one of {list(BACKENDS)}, got {backend!r}")
        if not (math.isfinite(cell_m) and cell_m > 0.0):
            raise ConfigError(f"CloudChecker cell_m must be > 0, got {cell_m}")
        self.points = pts
        self.frame = frame
        self.backend = backend
        self._index: _Grid | _KDTree | None = None
        if len(pts):
            self._index = _Grid(pts, cell_m) if backend == "grid" else _KDTree(pts)

    def __len__(self) -> int:
        return len(self.points)

    def __repr__(self) -> str:
        return f"CloudChecker({len(self)} points, frame={self.frame!r}, backend={self.backend!r})"

    # -- one pose -------------------------------------------------------------------------------------
    def collides(
        self, footprint: FootprintLike, x: float, y: float, yaw: float, *, margin_m: float = 0.0
    ) -> bool:
        """True iff a cloud point lies inside the footprint at ``(x, y, yaw)`` or within ``margin_m`` (m)."""
        m = _check_margin(margin_m)
        if self._index is None:
            return False
        shape = FootprintShape.of(footprint)
        t, rot = complex(x, y), cmath.exp(-1j * yaw)
        return self._min_d2(shape, t, rot, self._pose_box(shape, t, rot), m) <= m * m

    def distance(
        self, footprint: FootprintLike, x: float, y: float, yaw: float, *, max_m: float = math.inf
    ) -> float:
        """Distance (m) from the footprint polygon at the pose to the nearest cloud point.

        0.0 if a point is inside (or on) the polygon; ``math.inf`` if the cloud is empty or no point is
        within ``max_m``. Exact (point-to-segment distances of the candidates).
        """
        shape = FootprintShape.of(footprint)
        t, rot = complex(x, y), cmath.exp(-1j * yaw)
        box = self._pose_box(shape, t, rot)
        return self._grow_search(box, lambda h: self._min_d2(shape, t, rot, box, h), max_m)

    # -- swept along an arc ---------------------------------------------------------------------------
    def collides_swept(
        self,
        footprint: FootprintLike,
        x: float,
        y: float,
        yaw: float,
        *,
        kappa: float,
        length_m: float,
        margin_m: float,
    ) -> bool:
        """True iff the footprint swept along the arc touches the cloud (see the module docstring).

        ``margin_m`` > 0 (m) both grows the footprint and sets the pose spacing, so every point of the
        exact sweep is found and none farther than ``margin_m`` from it is reported.
        """
        return self._first_hit_swept(footprint, x, y, yaw, kappa, length_m, margin_m)[0] is not None

    def free_length_swept(
        self,
        footprint: FootprintLike,
        x: float,
        y: float,
        yaw: float,
        *,
        kappa: float,
        length_m: float,
        margin_m: float,
    ) -> float:
        """Unsigned arc length (m) to the first sampled pose that collides within ``margin_m``.

        ``abs(length_m)`` if the whole sweep is free; 0.0 if the start pose already collides. The first
        contact of the footprint grown by ``margin_m`` lies at most one pose spacing earlier.
        """
        k, n = self._first_hit_swept(footprint, x, y, yaw, kappa, length_m, margin_m)
        return abs(length_m) if k is None else abs(length_m) * k / max(1, n - 1)

    def distance_swept(
        self,
        footprint: FootprintLike,
        x: float,
        y: float,
        yaw: float,
        *,
        kappa: float,
        length_m: float,
        tol_m: float = 0.05,
        max_m: float = math.inf,
    ) -> float:
        """Lower bound (m) on the distance from the footprint swept along the arc to the cloud.

        The exact swept clearance lies in ``[result, result + tol_m]``: poses are sampled at the spacing
        :func:`sweep_spacing` gives for ``tol_m`` and the sampled minimum is lowered by the largest point
        displacement between samples. ``math.inf`` if nothing is within ``max_m`` of the sweep.
        """
        shape = FootprintShape.of(footprint)
        tol = _check_margin(tol_m, swept=True)
        t, rot = _arc(x, y, yaw, kappa, length_m, sweep_spacing(shape, kappa, tol))
        lower = 0.0
        if len(t) > 1:
            lower = 0.5 * abs(length_m) / (len(t) - 1) * shape.max_point_speed(kappa)
        box = self._sweep_box(shape, t, rot)
        d = self._grow_search(box, lambda h: self._sweep_min_d2(shape, t, rot, box, h), max_m + lower)
        return max(0.0, d - lower) if d - lower <= max_m else math.inf

    # -- internals ------------------------------------------------------------------------------------
    def _grow_search(self, box: _Box, min_d2: Callable[[float], float], max_m: float) -> float:
        """Nearest distance from ``min_d2(h)``, the min squared distance over the points within h of ``box``.

        ``box`` bounds the footprints; a point farther than h from it is farther than h from them. Grow h
        (doubling, skipping empty boxes by the grid's O(1) count) until a point is found, then ask once
        more up to the best distance found.
        """
        if self._index is None:
            return math.inf
        x0, y0, x1, y1 = box
        count = self._index.count if isinstance(self._index, _Grid) else None
        h = min(self._index.cell, max_m)
        while True:
            if count is None or count(x0 - h, y0 - h, x1 + h, y1 + h):
                d = math.sqrt(min_d2(h))
                if d <= h:
                    return d
                if math.isfinite(d):  # points between h and d have not all been asked for yet
                    d = math.sqrt(min_d2(min(d, max_m)))
                    return d if d <= max_m else math.inf
            if h >= max_m:
                return math.inf
            h = min(2.0 * h, max_m)

    @staticmethod
    def _pose_box(shape: FootprintShape, t: complex, rot: complex) -> _Box:
        """Bounding box (m) of the footprint's body bounding box placed at pose (t, rot = e^{−i·yaw})."""
        hx, hy = shape.box_half
        w = t + shape.box_center / rot
        c, s = abs(rot.real), abs(rot.imag)
        ex, ey = c * hx + s * hy, s * hx + c * hy
        return w.real - ex, w.imag - ey, w.real + ex, w.imag + ey

    @staticmethod
    def _sweep_box(shape: FootprintShape, t: np.ndarray, rot: np.ndarray) -> _Box:
        """Bounding box (m) of every sampled footprint of a sweep."""
        w = t[:, None] + shape.vz / rot[:, None]
        return float(w.real.min()), float(w.imag.min()), float(w.real.max()), float(w.imag.max())

    def _min_d2(self, shape: FootprintShape, t: complex, rot: complex, box: _Box, h: float) -> float:
        """Min squared distance (m²) to the footprint at one pose over the points within ``h`` of its box."""
        assert self._index is not None, "a non-empty cloud"
        cand = self._index.box(box[0] - h, box[1] - h, box[2] + h, box[3] + h, small=True)
        if not isinstance(cand, list):
            ins, d2s = _pair_clearance(shape, _pairs(shape, np.array([t]), np.array([rot]), h, cand))
            return math.inf if not len(d2s) else (0.0 if ins.any() else float(d2s.min()))
        x0, x1, y0, y1 = shape.xmin, shape.xmax, shape.ymin, shape.ymax
        bound, found, edges, is_box = h * h, math.inf, shape.edges, shape.is_box
        for p in cand:
            q = (p - t) * rot
            qx, qy = q.real, q.imag
            ox = x0 - qx if qx < x0 else (qx - x1 if qx > x1 else 0.0)
            oy = y0 - qy if qy < y0 else (qy - y1 if qy > y1 else 0.0)
            d2 = ox * ox + oy * oy
            if d2 > bound:
                continue
            if not is_box:
                inside, d2 = _point_polygon(qx, qy, edges)
                if inside:
                    return 0.0
            if d2 < found:
                if d2 == 0.0:
                    return 0.0
                found = d2
                bound = min(bound, d2)
        return found

    def _first_hit_swept(self, footprint: FootprintLike, *pose_arc: float) -> tuple[int | None, int]:
        """Index of the first sampled pose that touches the cloud within the margin (or None), pose count.

        ``pose_arc`` = x, y, yaw, kappa, length_m, margin_m.
        """
        x, y, yaw, kappa, length_m, margin_m = pose_arc
        shape = FootprintShape.of(footprint)
        m = _check_margin(margin_m, swept=True)
        t, rot = _arc(x, y, yaw, kappa, length_m, sweep_spacing(shape, kappa, m))
        if self._index is None:
            return None, len(t)
        x0, y0, x1, y1 = self._sweep_box(shape, t, rot)
        cand = self._index.box(x0 - m, y0 - m, x1 + m, y1 + m)
        step = _poses_per_chunk(len(cand))
        for k0 in range(0, len(t), step):  # in order: the first chunk with a hit holds the first hit
            pair = _pairs(shape, t[k0 : k0 + step], rot[k0 : k0 + step], m, cand)
            inside, d2 = _pair_clearance(shape, pair)
            hit = inside | (d2 <= m * m)
            if hit.any():
                return k0 + int(pair[0][hit].min()), len(t)
        return None, len(t)

    def _sweep_min_d2(
        self, shape: FootprintShape, t: np.ndarray, rot: np.ndarray, box: _Box, h: float
    ) -> float:
        """Min squared distance (m²) to the sampled footprints over the points within ``h`` of their boxes."""
        assert self._index is not None, "a non-empty cloud"
        cand = self._index.box(box[0] - h, box[1] - h, box[2] + h, box[3] + h)
        best, step = math.inf, _poses_per_chunk(len(cand))
        for k0 in range(0, len(t), step):
            inside, d2 = _pair_clearance(
                shape, _pairs(shape, t[k0 : k0 + step], rot[k0 : k0 + step], h, cand)
            )
            if inside.any():
                return 0.0
            if len(d2):
                best = min(best, float(d2.min()))
        return best


def _poses_per_chunk(n_points: int) -> int:
    """Poses measured at once against ``n_points`` candidates (≤ ``_PAIR_CHUNK`` pairs, at least one)."""
    return max(1, _PAIR_CHUNK // max(1, n_points))


def _pairs(shape: FootprintShape, t: np.ndarray, rot: np.ndarray, reach_m: float, cand: np.ndarray) -> _Pairs:
    """The (point, pose) pairs whose point lies within ``reach_m`` of that pose's footprint bounding box.

    Poses are given as positions ``t`` and rotations ``rot = e^{−i·yaw}`` (complex arrays). Returns the
    pose index of each pair, the point in that pose's body frame, and its distance to the body box.
    """
    q = (cand[:, None] - t) * rot
    gap = shape.box_gap(q)
    ip, ik = np.nonzero(gap <= reach_m)
    return ik, q[ip, ik], gap[ip, ik]


def _pair_clearance(shape: FootprintShape, pair: _Pairs) -> tuple[np.ndarray, np.ndarray]:
    """Inside flags and exact squared distances (m²) to the polygon for the pairs' points."""
    if shape.is_box:
        return pair[2] == 0.0, pair[2] * pair[2]
    return shape.clearance2(pair[1])


def _check_margin(margin_m: float, *, swept: bool = False) -> float:
    if not (math.isfinite(margin_m) and (margin_m > 0.0 if swept else margin_m >= 0.0)):
        need = "> 0" if swept else ">= 0"
        raise ConfigError(f"margin_m must be finite and {need}, got {margin_m}")
    return float(margin_m)
