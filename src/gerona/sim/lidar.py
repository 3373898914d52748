"""A planar lidar-like range sensor simulated by vectorised ray casting against a :class:`World`.

Frames (REP-103): the sensor sits at ``(mount_x_m, mount_y_m)`` in the robot's body frame, looking
along the robot's x axis; beam angles are measured counter-clockwise from that axis. :meth:`Lidar.scan`
returns ranges (m; REP-117: ``+inf`` for no return within range, ``-inf`` for a surface nearer than
``range_min_m``); :meth:`Lidar.points` returns the hit points in the ROBOT frame (x forward, y left),
i.e. the obstacle cloud of an :class:`~gerona.observation.Observation`, and keeps the scan's ranges as
:attr:`Lidar.last_scan` (what a run log writes on ``/scan``).

All N beams are intersected with all M primitives (edges of boxes and polygons, circles) of the world
at once as N×M numpy arrays; the nearest hit wins, so occlusion is exact.
"""

from __future__ import annotations

import math

import numpy as np

from gerona.errors import ConfigError
from gerona.sim.components import LidarConfig
from gerona.sim.world import World

__all__ = ["Lidar", "LidarConfig"]

_TWO_PI = 2.0 * math.pi
_WINDOW_EPS = 1e-9  # angular windows are widened by this (in cosine), the exact test decides at rims


def _beam_angles(fov_rad: float, resolution_rad: float) -> np.ndarray:
    """Beam angles (rad, sensor frame), symmetric about 0 and always containing the 0 beam."""
    if fov_rad >= _TWO_PI - 1e-9:
        n = max(1, round(_TWO_PI / resolution_rad))
        inc = _TWO_PI / n
        return (np.arange(n) - n // 2) * inc  # [-π, π) for even n, no duplicate beam at ±π
    half = math.floor(0.5 * fov_rad / resolution_rad + 1e-9)
    return np.arange(-half, half + 1) * resolution_rad


class Lidar:
    """A simulated 2-D lidar looking at the obstacles of ``world``, static and moving (a mover is cast
    where it is at the scan's time ``t``, with the same exact occlusion).

    Args:
        config: the sensor parameters.
        world: the obstacles to see (its static primitives are read once, here; the movers' at each scan).
        rng: the generator of the range noise; the scans are deterministic given its seed.
    """

    def __init__(self, config: LidarConfig, world: World, *, rng: np.random.Generator) -> None:
        if not isinstance(config, LidarConfig):
            raise ConfigError(f"Lidar config must be a LidarConfig, got {config!r}")
        self._config = config
        self._world = world
        self._rng = rng
        self._angles = _beam_angles(config.fov_rad, config.resolution_rad)
        self._angles.setflags(write=False)
        self._cos = np.cos(self._angles)
        self._sin = np.sin(self._angles)
        self._cs = np.vstack([self._cos, self._sin])  # 2×N, sensor frame
        edges, circles = world.ray_segments()
        self._edges = np.asarray(edges, dtype=float).reshape(-1, 4)
        self._circles = np.asarray(circles, dtype=float).reshape(-1, 3)
        e = self._edges
        self._edge_vec = e[:, 2:4] - e[:, 0:2]
        self._edge_half = 0.5 * np.hypot(self._edge_vec[:, 0], self._edge_vec[:, 1])
        self._has_movers = world.has_movers
        self._grid = getattr(world, "grid_layer", None)
        self._empty = (
            len(self._edges) == 0 and len(self._circles) == 0 and not self._has_movers and self._grid is None
        )
        #: The ranges of the latest :meth:`points` scan (None before the first).
        self.last_scan: np.ndarray | None = None

    @property
    def config(self) -> LidarConfig:
        return self._config

    @property
    def angles(self) -> np.ndarray:
        """Beam angles (N,), rad, counter-clockwise from the robot's x axis (read-only)."""
        return self._angles

    @property
    def num_beams(self) -> int:
        return len(self._angles)

    def origin(self, x: float, y: float, yaw: float) -> tuple[float, float]:
        """World position (m) of the sensor when the robot is at ``(x, y, yaw)``."""
        c, s = math.cos(yaw), math.sin(yaw)
        mx, my = self._config.mount_x_m, self._config.mount_y_m
        return (x + c * mx - s * my, y + s * mx + c * my)

    def scan(self, x: float, y: float, yaw: float, t: float = 0.0) -> np.ndarray:
        """Ranges (N,) in m, one per :attr:`angles` beam, for the robot at ``(x, y, yaw)`` (m, m, rad) at
        time ``t`` (s; where the world's movers are).

        A beam reads its nearest surface plus Gaussian noise (``noise_std_m``) clipped to
        ``[range_min_m, range_max_m]``. A beam reads ``inf`` (and draws no noise) when it meets no
        surface within ``range_max_m``, and ``-inf`` when its nearest surface is closer than
        ``range_min_m`` (blocked: no valid return, as on a real scanner; REP-117's convention).

        Vectorised over (beam, primitive) pairs: primitives beyond ``range_max_m`` and edges facing away
        from the sensor are dropped; a beam meets a primitive iff its direction lies in the angular window
        the primitive subtends (one N×M comparison of cosines); the range is solved for those pairs only
        and the nearest hit per beam wins, so occlusion is exact. Edges are seen from outside their
        polygon only: a sensor inside a box or polygon sees through it.
        """
        cfg = self._config
        best = np.full(len(self._angles), np.inf)
        if self._empty:
            return best
        ox, oy = self.origin(x, y, yaw)
        c, s = math.cos(yaw), math.sin(yaw)
        d = np.array([[c, -s], [s, c]]) @ self._cs  # 2×N beam directions, world frame (unit)
        r_min, r_max = cfg.range_min_m, cfg.range_max_m

        if len(self._edges):
            self._hit_edges(best, d, ox, oy, self._edges, self._edge_vec, self._edge_half, r_max)
        if len(self._circles):
            self._hit_circles(best, d, ox, oy, self._circles, r_max)
        if self._has_movers:  # the movers where they are at time t (gerona.sim.movers)
            me, mc = self._world.mover_ray_segments(t)
            if len(me):
                mv = me[:, 2:4] - me[:, 0:2]
                self._hit_edges(best, d, ox, oy, me, mv, 0.5 * np.hypot(mv[:, 0], mv[:, 1]), r_max)
            if len(mc):
                self._hit_circles(best, d, ox, oy, mc, r_max)

        if self._grid is not None:  # a map's occupied cells (gerona.sim.grid_world)
            np.minimum(best, self._grid.ray_ranges(ox, oy, yaw, self._angles, r_max), out=best)

        # A beam returns its nearest surface, or nothing if that surface is nearer than range_min
        # (blocked, invalid return: -inf) or farther than range_max (+inf).
        best[best > r_max] = np.inf
        best[best < r_min] = -np.inf
        if cfg.noise_std_m > 0.0:
            hits = np.isfinite(best)
            k = int(np.count_nonzero(hits))
            if k:
                noisy = best[hits] + self._rng.normal(0.0, cfg.noise_std_m, size=k)
                best[hits] = np.clip(noisy, r_min, r_max)
        return best

    def _hit_edges(
        self,
        best: np.ndarray,
        d: np.ndarray,
        ox: float,
        oy: float,
        e: np.ndarray,
        edge_vec: np.ndarray,
        edge_half: np.ndarray,
        r_max: float,
    ) -> None:
        """Lower ``best`` (N,) to the ranges of the edges ``e`` (E, 4) (vectors ``edge_vec``, half lengths
        ``edge_half``) hit by the beams ``d`` (2×N, world frame) from the sensor at (ox, oy)."""
        dx, dy = d[0], d[1]
        ax, ay = e[:, 0] - ox, e[:, 1] - oy  # edge start relative to the sensor
        ex, ey = edge_vec[:, 0], edge_vec[:, 1]
        # Keep edges within range whose outer (right-hand, polygons being CCW) side faces the sensor:
        # a ray from outside enters a polygon through such an edge before any other.
        mx, my = ax + 0.5 * ex, ay + 0.5 * ey
        keep = (ex * ay - ey * ax > 0.0) & (mx * mx + my * my <= (r_max + edge_half) ** 2)
        idx = np.flatnonzero(keep)
        if len(idx):
            ax, ay, ex, ey = ax[idx], ay[idx], ex[idx], ey[idx]
            # Window: the beams within the angle between the unit directions to both ends.
            la, lb = np.hypot(ax, ay), np.hypot(ax + ex, ay + ey)
            nax, nay = ax / la, ay / la
            wx, wy = nax + (ax + ex) / lb, nay + (ay + ey) / lb  # bisector
            lw = np.maximum(np.hypot(wx, wy), 1e-300)
            wx, wy = wx / lw, wy / lw
            beam, j = self._in_windows(d, wx, wy, nax * wx + nay * wy)
            if len(beam):
                # Ray o + t d against the edge line a + u e:  t = (a × e) / (d × e), a relative to o.
                # Inside the window 0 <= u <= 1 holds (up to rounding at the rims), so it is not tested.
                pex, pey = ex[j], ey[j]
                with np.errstate(divide="ignore", invalid="ignore"):
                    t = (ax[j] * pey - ay[j] * pex) / (dx[beam] * pey - dy[beam] * pex)
                hit = t > 0.0
                np.minimum.at(best, beam[hit], t[hit])

    def _hit_circles(
        self, best: np.ndarray, d: np.ndarray, ox: float, oy: float, ci: np.ndarray, r_max: float
    ) -> None:
        """Lower ``best`` (N,) to the ranges of the circles ``ci`` (C, 3) hit by the beams ``d``."""
        dx, dy = d[0], d[1]
        wx, wy = ox - ci[:, 0], oy - ci[:, 1]  # sensor relative to the centres
        d2 = wx * wx + wy * wy
        rad2 = ci[:, 2] ** 2
        # Discs in range, seen from outside (a sensor inside a disc sees through it, as for polygons).
        idx = np.flatnonzero((d2 <= (r_max + ci[:, 2]) ** 2) & (d2 > rad2))
        if len(idx):
            wx, wy, rad2, d2 = wx[idx], wy[idx], rad2[idx], d2[idx]
            dist = np.sqrt(d2)
            # Window: the cosine of half the angle the disc subtends is √(d² − r²) / d.
            beam, j = self._in_windows(d, -wx / dist, -wy / dist, np.sqrt(d2 - rad2) / dist)
            if len(beam):
                # |o + t d − c|² = r²  ⇒  nearest root t = −b − √(b² − q),  b = d·(o − c),
                # q = |o − c|² − r² > 0 (outside). In the window b² >= q up to rounding.
                b = dx[beam] * wx[j] + dy[beam] * wy[j]
                t = -b - np.sqrt(np.maximum(b * b - d2[j] + rad2[j], 0.0))
                hit = t > 0.0
                np.minimum.at(best, beam[hit], t[hit])

    def _in_windows(
        self, d: np.ndarray, ux: np.ndarray, uy: np.ndarray, cos_half: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """(beam, primitive) index pairs whose beam direction (row of ``d``, 2×N) lies in the primitive's
        angular window: centre direction ``(ux, uy)`` (unit) and half width with cosine ``cos_half``.

        The windows are widened by ~1e-9 so that the exact range computation decides at their rims.
        """
        cos_angle = np.column_stack([ux, uy]) @ d  # M×N: primitives outer, beams inner (fast layout)
        flat = np.flatnonzero(cos_angle >= (cos_half - _WINDOW_EPS)[:, None])
        n = d.shape[1]
        prim = flat // n
        return flat - prim * n, prim

    def to_points(self, ranges: np.ndarray) -> np.ndarray:
        """Hit points (K, 2) in the robot frame (m, x forward, y left) of a scan's finite ranges."""
        r = np.asarray(ranges, dtype=float)
        if r.shape != self._angles.shape:
            raise ValueError(f"ranges must have shape {self._angles.shape}, got {r.shape}")
        hits = np.isfinite(r)
        rh = r[hits]
        return np.column_stack(
            [self._config.mount_x_m + rh * self._cos[hits], self._config.mount_y_m + rh * self._sin[hits]]
        )

    def points(self, x: float, y: float, yaw: float, t: float = 0.0) -> np.ndarray:
        """One scan at ``(x, y, yaw)`` as hit points (K, 2) in the ROBOT frame (m, x forward, y left).

        This is the obstacle cloud of an Observation. An empty world gives a (0, 2) array. The scan's
        ranges are kept as :attr:`last_scan`.
        """
        if self._empty:
            self.last_scan = np.full(len(self._angles), np.inf)
            return np.zeros((0, 2))
        self.last_scan = self.scan(x, y, yaw, t)
        return self.to_points(self.last_scan)
