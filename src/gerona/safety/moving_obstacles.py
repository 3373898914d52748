"""Moving obstacles in the obstacle cloud: clustered, tracked from scan to scan, and predicted ahead.

The thesis's system treats every cloud point as static (§5.8 names "explicit modelling of moving obstacles
and predicting their motion" as the extension); a pedestrian who crosses the robot's way at 1 m/s is then
seen in the collision box only when it is too late to stop from 2.5 m/s. :class:`MovingObstacleTracker`
adds that extension in its simplest form:

1. **Clusters.** Each new scan (world frame) is binned on a grid of ``cell_m`` and split into 8-connected
   components (`scipy.ndimage.label`). Clusters wider than ``max_extent_m`` (walls, hedges, parked cars)
   are static by definition and are not tracked.
2. **Tracks.** Each cluster is associated with the nearest track centroid predicted to the scan's time
   within ``gate_m`` (greedy, nearest first); the velocity is the finite difference of the centroids,
   low-passed with time constant ``velocity_tau_s``. Unassociated tracks are kept for ``keep_s``.
3. **Movers.** A track seen ``min_hits`` times whose speed exceeds ``min_speed_mps`` is a mover. A static
   object's centroid wanders as the robot sees it from other sides (≈ 0.1–0.3 m/s for a 1 m tree passed at
   2.5 m/s): the speed threshold (0.7 m/s, four scans) sits above that and below a walking person
   (1–1.5 m/s). Measured on ``jogger_park_loop`` (no pedestrians, seeds 0/1): mean |gap error| 0.32 /
   0.27 m with the tracker, 0.46 / 0.33 m with 0.5 m/s and three scans (false movers slow the robot).
4. **Prediction.** :meth:`predicted_points` returns each mover's points shifted along its velocity every
   ``step_s`` up to ``horizon_s`` (constant velocity). The caller adds them to the cloud it plans and
   checks against: the global planner then routes round where the pedestrian will be, and the collision
   box stops the robot before a pedestrian walks into its way.

Limits (measured, ``tests/following``: a pedestrian crossing a straight run 1.3 m/s, the robot at 2.2 m/s,
start delays 9–11.5 s in 0.5 s steps): with the prediction one collision in six crossings, without it three;
at one delay the prediction made it worse — the robot stopped for the predicted pedestrian, who then walked
into its side (a simulated pedestrian does not yield). A policy that weighs braking against passing first
would need the robot's own predicted motion in the test (a velocity-obstacle check), not done here.

Frames and units: world frame (m, s). Pure numpy/scipy; a scan of a few hundred points costs ≈ 0.2 ms.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy import ndimage, sparse
from scipy.sparse import csgraph
from scipy.spatial import cKDTree

from gerona.errors import ConfigError

__all__ = ["MovingObstacleParams", "MovingObstacleTracker", "ObstacleTrack"]

#: Above this many cells of the grid over a scan's bounding box, clusters come from the occupied cells only.
DENSE_MAX_CELLS = 1 << 22
#: Up to this many (cluster, track) pairs are all gated; more are first culled with a KD-tree.
_ALL_PAIRS_MAX = 4096


@dataclass(frozen=True)
class MovingObstacleParams:
    """Parameters of :class:`MovingObstacleTracker` (module doc)."""

    cell_m: float = 0.25
    max_extent_m: float = 1.2
    gate_m: float = 0.8
    velocity_tau_s: float = 0.3
    min_hits: int = 4
    min_speed_mps: float = 0.7
    keep_s: float = 0.5
    horizon_s: float = 1.5
    step_s: float = 0.25

    def __post_init__(self) -> None:
        for name in ("cell_m", "max_extent_m", "gate_m", "velocity_tau_s", "horizon_s", "step_s"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ConfigError(f"moving obstacles: {name} must be a positive number, got {v!r}")
        for name in ("min_speed_mps", "keep_s"):
            v = getattr(self, name)
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"moving obstacles: {name} must be a non-negative number, got {v!r}")
        if not (isinstance(self.min_hits, int) and self.min_hits >= 1):
            raise ConfigError(f"moving obstacles: min_hits must be an integer ≥ 1, got {self.min_hits!r}")


@dataclass
class ObstacleTrack:
    """One tracked cluster: centroid (m), velocity (m/s), its last points (world), hits, last time (s)."""

    cx: float
    cy: float
    t: float
    points: np.ndarray
    vx: float = 0.0
    vy: float = 0.0
    hits: int = 1
    track_id: int = 0

    @property
    def speed(self) -> float:
        return math.hypot(self.vx, self.vy)


class MovingObstacleTracker:
    """Cluster, track and predict the moving obstacles of a world-frame cloud (module doc)."""

    def __init__(self, params: MovingObstacleParams | None = None) -> None:
        self.params = params if params is not None else MovingObstacleParams()
        self.reset()

    def reset(self) -> None:
        self.tracks: list[ObstacleTrack] = []
        self._next_id = 0
        self._t = -math.inf

    # ------------------------------------------------------------------ clustering
    def clusters(self, cloud: np.ndarray) -> list[np.ndarray]:
        """The clusters (lists of points) of ``cloud`` no wider than ``max_extent_m``: the 8-connected
        components of the occupied ``cell_m`` cells (`scipy.ndimage.label` on the grid over the cloud's
        bounding box; above :data:`DENSE_MAX_CELLS` cells — a far point: 30 km away asked for 107 GiB —
        the same components and numbering from the occupied cells alone, :func:`_sparse_labels`)."""
        p = self.params
        if len(cloud) == 0:
            return []
        lo = cloud.min(axis=0)
        idx = np.floor((cloud - lo) / p.cell_m).astype(np.int64)
        shape = (int(idx[:, 1].max()) + 1, int(idx[:, 0].max()) + 1)
        if shape[0] * shape[1] <= DENSE_MAX_CELLS:
            occ = np.zeros(shape, dtype=bool)
            occ[idx[:, 1], idx[:, 0]] = True
            labels, n = ndimage.label(occ, structure=np.ones((3, 3), dtype=bool))
            lab = labels[idx[:, 1], idx[:, 0]]
        else:
            lab, n = _sparse_labels(idx)
        if n == 0:
            return []
        order = np.argsort(lab, kind="stable")
        bounds = np.searchsorted(lab[order], np.arange(1, n + 2))
        out = []
        for k in range(n):
            pts = cloud[order[bounds[k] : bounds[k + 1]]]
            ext = pts.max(axis=0) - pts.min(axis=0)
            if math.hypot(float(ext[0]), float(ext[1])) <= p.max_extent_m:
                out.append(pts)
        return out

    # ------------------------------------------------------------------ tracking
    def update(self, t: float, cloud_world: np.ndarray) -> list[ObstacleTrack]:
        """Take a new scan at time ``t`` (s); returns the current tracks."""
        p = self.params
        cloud = np.asarray(cloud_world, dtype=float).reshape(-1, 2)
        clusters = self.clusters(cloud)
        self._t = t
        self.tracks = [tr for tr in self.tracks if t - tr.t <= p.keep_s]
        cents = [(float(c[:, 0].mean()), float(c[:, 1].mean())) for c in clusters]
        pred = [(tr.cx + tr.vx * (t - tr.t), tr.cy + tr.vy * (t - tr.t)) for tr in self.tracks]
        if len(cents) * len(pred) <= _ALL_PAIRS_MAX:
            near: Any = [range(len(pred))] * len(cents)
        else:  # candidates from a KD-tree (a scan of a thousand small clusters: a million pairs, 0.6 s)
            near = cKDTree(np.array(pred)).query_ball_point(np.array(cents), p.gate_m * (1.0 + 1e-9) + 1e-9)
        pairs = []
        for i, (cx, cy) in enumerate(cents):
            for j in near[i]:
                d = math.hypot(cx - pred[j][0], cy - pred[j][1])
                if d <= p.gate_m:
                    pairs.append((d, i, j))
        pairs.sort()
        used_c: set[int] = set()
        used_t: set[int] = set()
        for _, i, j in pairs:
            if i in used_c or j in used_t:
                continue
            used_c.add(i)
            used_t.add(j)
            tr = self.tracks[j]
            dt = t - tr.t
            cx, cy = cents[i]
            if dt > 0.0:
                a = 1.0 - math.exp(-dt / p.velocity_tau_s) if tr.hits > 1 else 1.0
                tr.vx += a * ((cx - tr.cx) / dt - tr.vx)
                tr.vy += a * ((cy - tr.cy) / dt - tr.vy)
            tr.cx, tr.cy, tr.t, tr.points = cx, cy, t, clusters[i]
            tr.hits += 1
        for i, (cx, cy) in enumerate(cents):
            if i not in used_c:
                self.tracks.append(ObstacleTrack(cx, cy, t, clusters[i], track_id=self._next_id))
                self._next_id += 1
        return self.tracks

    def movers(self) -> list[ObstacleTrack]:
        p = self.params
        return [tr for tr in self.tracks if tr.hits >= p.min_hits and tr.speed >= p.min_speed_mps]

    def tentative(self) -> list[ObstacleTrack]:
        """The tracks not yet confirmed as movers that already move: seen on 2 … ``min_hits`` − 1 scans
        (a velocity needs two), faster than ``min_speed_mps`` (`gerona.safety.crossing` slows for them)."""
        p = self.params
        return [tr for tr in self.tracks if 2 <= tr.hits < p.min_hits and tr.speed >= p.min_speed_mps]

    def predicted_by_track(self, t: float) -> dict[int, np.ndarray]:
        """Each mover's points shifted along its velocity every ``step_s`` up to ``horizon_s`` ahead of
        ``t`` (world frame), by track id."""
        p = self.params
        taus = np.arange(p.step_s, p.horizon_s + 1e-9, p.step_s)
        out = {}
        for tr in self.movers():
            v = np.array([tr.vx, tr.vy])
            base = tr.points + v * (t - tr.t)
            out[tr.track_id] = np.vstack([base + v * tau for tau in taus])
        return out

    def predicted_points(self, t: float) -> np.ndarray:
        """Every mover's points shifted along its velocity every ``step_s`` up to ``horizon_s`` ahead of
        ``t`` (world frame, N×2; empty when nothing moves)."""
        out = list(self.predicted_by_track(t).values())
        return np.vstack(out) if out else np.zeros((0, 2))


def _sparse_labels(idx: np.ndarray) -> tuple[np.ndarray, int]:
    """Labels 1…n of the points' cells ``idx`` (N×2 ix, iy) by 8-connected component, numbered as
    `scipy.ndimage.label` numbers them on the dense grid (raster order of each component's first cell),
    from the occupied cells alone: their KD-tree gives the neighbours (Chebyshev distance 1)."""
    cells, inverse = np.unique(idx[:, ::-1], axis=0, return_inverse=True)  # raster order: row, then column
    n_cells = len(cells)
    pairs = cKDTree(cells.astype(float)).query_pairs(1.0, p=math.inf, output_type="ndarray")
    graph = sparse.coo_matrix(
        (np.ones(len(pairs), dtype=np.int8), (pairs[:, 0], pairs[:, 1])), shape=(n_cells, n_cells)
    )
    n, comp = csgraph.connected_components(graph, directed=False)
    first = np.full(n, n_cells, dtype=np.int64)  # each component's first cell in raster order
    np.minimum.at(first, comp, np.arange(n_cells))
    rank = np.empty(n, dtype=np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(1, n + 1)
    return rank[comp[inverse.reshape(-1)]], int(n)
