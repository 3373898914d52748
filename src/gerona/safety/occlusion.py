"""An occlusion-aware speed limit: slow down beside an edge a pedestrian may step out from.

A lidar sees nothing behind an obstacle. A pedestrian hidden there (a "phantom": the worst case of what
the robot cannot see) who steps out into the robot's path is seen, confirmed by the moving-obstacle tracker
and braked for only after a latency; if the robot then cannot stop before the pedestrian's crossing line,
it stops *in* it. The rule (the occlusion rule of Shalev-Shwartz, Shammah & Shashua, "On a formal model
of safe and scalable self-driving cars", arXiv:1708.06374, 2017, §3.8: drive so that the robot can brake
before hitting a road user who appears from an occlusion at a bounded speed; the "phantom" road users at
the edge of the visible area of Tas & Stiller, "Limited visibility and uncertainty aware motion planning
for automated driving", IEEE IV 2018, and Naumann et al., "Safe but not overcautious motion planning
under occlusions and limited sensor range", IEEE IV 2019) limits the speed so that the robot can stop
before every such line.

From the **sensed cloud only** (robot frame; no map, no script):

1. **Occluding edges.** The points sorted by bearing from the sensor; between two neighbours farther
   apart than a pedestrian's diameter (``2·pedestrian_radius_m``: a person fits there), the nearer one is
   an occluding edge — behind it the lidar cannot see, beside it it can — and both are when their ranges
   differ by less than that (an opening between two objects). An edge counts only on an occluder at least
   ``min_occluder_width_m`` wide (the run of neighbouring points it ends): nobody hides behind a thin post.
2. **The phantom's crossing line.** Each edge is projected onto the path ahead (the path the controller
   follows, robot frame, from the robot): arc s_e, lateral distance d_e. A hidden pedestrian is at least
   its radius inside the shadow, so it reaches the robot's corridor (half width w/2) after walking
   g = max(0, d_e − w/2) and it occupies the path from ``s_e − pedestrian_radius_m`` on; the robot's front
   (x_front ahead of the reference point) must stop ``stop_margin_m`` before that:
   s_c = s_e − r_p − x_front − stop_margin_m.
3. **Which edges matter.** An edge farther from the corridor than a pedestrian walks while the robot stops,
   g > v_p·(T + v/a), is left alone: a pedestrian who steps out there is in view longer than the robot
   needs to stop (the moving-obstacle prediction and the collision box take it), as is an edge whose
   crossing line is already under or behind the robot's front (s_c ≤ 0).
4. **The stopping law.** With T = ``detect_latency_s`` + ``reaction_s`` and a the deceleration limit, the
   robot stops from v within v·T + v²/(2a); the largest v that stops within s_c is

       v_stop(s_c) = a·(√(T² + 2·s_c/a) − T),

   never below ``min_speed_mps`` (1.5 m/s, from which the Summit XL stops within 1.0 m: the law goes to 0
   at the line, and the tangent point of a round tree passed close runs ahead of the robot all along it;
   measured on ``jogger_long_run``, seed 0, with an earlier form of 5.: with a floor of 1.0 m/s each such
   tree cost ≈ 3 m of the gap to the jogger and the jogger was lost after 50 s, with 1.5 m/s it was not).
   The limit is the smallest v_stop over the edges that matter; it only lowers a forward command's speed.

The latency T: the tracker confirms a mover on its ``min_hits``-th scan (`gerona.safety.moving_obstacles`:
4 scans at 10 Hz, ``detect_latency_s`` 0.3 s after the first); the collision box then stops the command
within its own latency (``reaction_s``, None: `CollisionAvoider.latency` — two control cycles and the
actuator lag, 0.12 s for the Summit XL).

Pedestrians in view (tracked movers) are not this module's: `gerona.safety.crossing` decides to brake or
to pass for them.

Walking speed: 1.5 m/s, the mean crossing speed of pedestrians aged 14–64 measured at 16 crosswalks
(Knoblauch, Pietrucha & Nitzburg, "Field studies of pedestrian walking speed and start-up time",
Transportation Research Record 1538, 1996: 1.51 m/s; 1.25 m/s for those over 65).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from gerona.errors import ConfigError
from gerona.robots.model import RobotModel
from gerona.safety.collision_box import CollisionAvoider

__all__ = [
    "OcclusionLimit",
    "OcclusionParams",
    "OcclusionSpeedLimit",
    "PathAhead",
    "occluding_edges",
    "stopping_speed",
]


@dataclass(frozen=True)
class OcclusionParams:
    """Settings of the occlusion-aware speed limit (`gerona.safety.occlusion` module doc).

    - ``enabled``: apply the limit (off by default: on the bench it costs the reactive methods the jogger of
      the long run, `docs/vehicle-model.md`).
    - ``walk_speed_mps`` (m/s): the hidden pedestrian's speed v_p (1.5: Knoblauch et al. 1996, module doc).
    - ``pedestrian_radius_m`` (m): the pedestrian's radius r_p (0.3); two neighbouring returns farther apart
      than 2·r_p leave room for one.
    - ``min_occluder_width_m`` (m): narrower occluders hide nobody (0.3, a person's chest depth).
    - ``detect_latency_s`` (s): from the first return of a pedestrian who stepped out to the tracker's
      confirmation (0.3: the three more scans of `min_hits` at 10 Hz).
    - ``reaction_s`` (s): from confirmation to braking; None = the collision box's latency.
    - ``decel_mps2`` (m/s²): the braking deceleration a; None = the robot's deceleration limit.
    - ``stop_margin_m`` (m): the gap left before the pedestrian's crossing line (0.1).
    - ``min_speed_mps`` (m/s): the edges' limit never goes below this speed (1.5; module doc, 4.).
    """

    enabled: bool = False
    walk_speed_mps: float = 1.5
    pedestrian_radius_m: float = 0.3
    min_occluder_width_m: float = 0.3
    detect_latency_s: float = 0.3
    reaction_s: float | None = None
    decel_mps2: float | None = None
    stop_margin_m: float = 0.1
    min_speed_mps: float = 1.5

    def __post_init__(self) -> None:
        if not isinstance(self.enabled, bool):
            raise ConfigError(f"following.occlusion.enabled must be true or false, got {self.enabled!r}")
        for name in ("walk_speed_mps", "pedestrian_radius_m", "decel_mps2"):
            v = getattr(self, name)
            if v is None and name == "decel_mps2":
                continue
            if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
                raise ConfigError(f"following.occlusion.{name} must be a positive number, got {v!r}")
        nonneg = ("min_occluder_width_m", "detect_latency_s", "reaction_s", "stop_margin_m", "min_speed_mps")
        for name in nonneg:
            v = getattr(self, name)
            if v is None and name == "reaction_s":
                continue
            if not (isinstance(v, int | float) and math.isfinite(v) and v >= 0):
                raise ConfigError(f"following.occlusion.{name} must be a non-negative number, got {v!r}")


def stopping_speed(distance_m: float, latency_s: float, decel_mps2: float) -> float:
    """The largest speed (m/s) from which the robot stops within ``distance_m``: v·T + v²/(2a) = s
    solved for v (module doc, 4.); 0 for s ≤ 0."""
    if distance_m <= 0.0:
        return 0.0
    if math.isinf(decel_mps2):
        return math.inf if latency_s <= 0.0 else distance_m / latency_s
    a, t = decel_mps2, latency_s
    return a * (math.sqrt(t * t + 2.0 * distance_m / a) - t)


def occluding_edges(
    cloud: np.ndarray, *, min_gap_m: float, min_width_m: float, sensor_xy: tuple[float, float] = (0.0, 0.0)
) -> np.ndarray:
    """The occluding edges (K×2, the cloud's frame) of a point cloud seen from ``sensor_xy`` (module doc, 1.).

    Neighbours by bearing farther apart than ``min_gap_m`` break the cloud into runs (one occluder each);
    at a break the nearer point is an edge, both when their ranges differ by less than ``min_gap_m``; an edge
    of a run narrower than ``min_width_m`` (end to end) is dropped. A full circle of returns wraps around.
    """
    pts = np.asarray(cloud, dtype=float).reshape(-1, 2)
    n = len(pts)
    if n < 2:
        return np.zeros((0, 2))
    rel = pts - np.asarray(sensor_xy, dtype=float)
    order = np.argsort(np.arctan2(rel[:, 1], rel[:, 0]), kind="stable")
    p = pts[order]
    r = np.hypot(rel[order, 0], rel[order, 1])
    nxt = np.roll(np.arange(n), -1)  # the neighbour at the next bearing (the last wraps to the first)
    gap = np.hypot(*(p[nxt] - p).T)
    breaks = np.flatnonzero(gap > min_gap_m)  # a break between i and nxt[i]
    if not len(breaks):
        return np.zeros((0, 2))
    # runs between breaks: run k starts after breaks[k-1] and ends at breaks[k] (cyclically)
    starts = (breaks + 1) % n
    ends = np.roll(breaks, -1)
    width = np.hypot(*(p[ends] - p[starts]).T)
    wide_end = dict(zip(ends.tolist(), (width >= min_width_m).tolist(), strict=True))
    wide_start = dict(zip(starts.tolist(), (width >= min_width_m).tolist(), strict=True))
    found: list[int] = []
    for i in breaks.tolist():
        j = int(nxt[i])
        dr = r[j] - r[i]
        if dr > -min_gap_m and wide_end[i]:  # i is the nearer (or as near): the end of its run
            found.append(i)
        if dr < min_gap_m and wide_start[j]:
            found.append(j)
    return p[sorted(set(found))]


class OcclusionLimit(NamedTuple):
    """One cycle's limit: the speed (m/s, inf = none) and the edge that set it (robot frame; None)."""

    speed_mps: float
    edge_xy: tuple[float, float] | None = None
    crossing_m: float = math.inf  # s_c of that edge


class OcclusionSpeedLimit:
    """The occlusion-aware speed limit for ``robot`` (module doc); ``avoider``, a `CollisionAvoider`,
    supplies the reaction time when ``params.reaction_s`` is None (the default collision box's otherwise)."""

    def __init__(self, params: OcclusionParams, robot: RobotModel, *, avoider: object | None = None) -> None:
        self.params = p = params
        fp = robot.footprint
        self.half_width_m = 0.5 * fp.width
        self.front_m = float(np.max(fp.vertices[:, 0]))
        box = avoider if isinstance(avoider, CollisionAvoider) else CollisionAvoider()
        self.reaction_s = p.reaction_s if p.reaction_s is not None else box.latency(robot)
        self.latency_s = p.detect_latency_s + self.reaction_s
        self.decel_mps2 = p.decel_mps2 if p.decel_mps2 is not None else robot.limits.decel_mps2

    def limit(self, speed_mps: float, cloud: np.ndarray, path_xy: np.ndarray | None) -> OcclusionLimit:
        """The speed limit for a command of ``speed_mps`` (forward; others are not limited), the sensed
        ``cloud`` (N×2, robot frame) and the path ahead ``path_xy`` (M×2, robot frame, from the robot)."""
        p = self.params
        if not p.enabled or speed_mps <= 0.0 or path_xy is None or len(path_xy) < 2:
            return OcclusionLimit(math.inf)
        return self._edges_limit(speed_mps, cloud, PathAhead(path_xy))

    def _edges_limit(self, speed_mps: float, cloud: np.ndarray, path: PathAhead) -> OcclusionLimit:
        p = self.params
        best = OcclusionLimit(math.inf)
        if len(cloud) < 2:
            return best
        edges = occluding_edges(
            cloud, min_gap_m=2.0 * p.pedestrian_radius_m, min_width_m=p.min_occluder_width_m
        )
        if not len(edges):
            return best
        a, t = self.decel_mps2, self.latency_s
        band = p.walk_speed_mps * (t + (0.0 if math.isinf(a) else speed_mps / a))
        reach = _stopping_distance(speed_mps, t, a)
        s_e, d_e = path.project(edges)
        s_c = s_e - (self.front_m + p.pedestrian_radius_m + p.stop_margin_m)
        gap = np.maximum(0.0, d_e - self.half_width_m)
        for k in np.flatnonzero((gap <= band) & (s_c > 0.0) & (s_c < reach)).tolist():
            # in the pedestrian's reach, ahead of the front, nearer than the stopping distance
            v = max(p.min_speed_mps, stopping_speed(float(s_c[k]), t, a))
            if v < best.speed_mps:
                best = OcclusionLimit(v, (float(edges[k, 0]), float(edges[k, 1])), float(s_c[k]))
        return best


def _stopping_distance(speed_mps: float, latency_s: float, decel_mps2: float) -> float:
    return speed_mps * latency_s + (0.0 if math.isinf(decel_mps2) else speed_mps**2 / (2.0 * decel_mps2))


class PathAhead:
    """The path ahead (M×2, robot frame): the arc length and distance of points projected onto it."""

    def __init__(self, xy: np.ndarray) -> None:
        self.xy = xy = np.asarray(xy, dtype=float)
        self.seg = xy[1:] - xy[:-1]
        self.len2 = np.maximum(np.einsum("ij,ij->i", self.seg, self.seg), 1e-18)
        self.s0 = np.concatenate(([0.0], np.cumsum(np.sqrt(self.len2))))[:-1]

    def _nearest(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        a, seg = self.xy[:-1], self.seg
        rel_x = pts[:, None, 0] - a[None, :, 0]
        rel_y = pts[:, None, 1] - a[None, :, 1]
        t = np.clip((rel_x * seg[:, 0] + rel_y * seg[:, 1]) / self.len2, 0.0, 1.0)
        d = np.hypot(rel_x - t * seg[:, 0], rel_y - t * seg[:, 1])
        k = np.argmin(d, axis=1)
        rows = np.arange(len(pts))
        return k, t[rows, k], d[rows, k]

    def project(self, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Arc length (m, from the robot) and distance (m) of each point's nearest path point."""
        k, t, d = self._nearest(pts)
        return self.s0[k] + t * np.sqrt(self.len2[k]), d

    def foot(self, pt: np.ndarray) -> tuple[float, float]:
        """The nearest path point to ``pt``."""
        k, t, _ = self._nearest(pt.reshape(1, 2))
        x, y = self.xy[k[0]] + t[0] * self.seg[k[0]]
        return float(x), float(y)

    def tangent(self, pt: np.ndarray) -> tuple[float, float]:
        """The unit direction of the path at its nearest point to ``pt``."""
        k, _, _ = self._nearest(pt.reshape(1, 2))
        tx, ty = self.seg[k[0]] / math.sqrt(self.len2[k[0]])
        return float(tx), float(ty)
