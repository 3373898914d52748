"""Brake or pass (gap acceptance) for pedestrians in view: never come to rest in a crossing pedestrian's lane.

A tracked pedestrian (`gerona.safety.moving_obstacles`) walking across the path ahead and the robot driving
along it each occupy the crossing for a time window. From the pedestrian's position and velocity (constant
velocity, as the tracker predicts) and the robot's path and speed (robot frame, from the robot):

1. **The pedestrian's window.** Its centre c + u·τ, τ ∈ [0, ``horizon_s``], is *in the robot's swath* while
   it is nearer the path than w/2 + r_p + ``lateral_margin_m`` (w the footprint's width, r_p
   ``pedestrian_radius_m``); the first and last such τ are [τ_in, τ_out] (τ_out = ∞ when it is still in
   the swath at the horizon), its lane along the path [s_lo, s_hi] is the arc its centre projects to
   there, widened by r_p.
2. **The robot's window.** Its front (x_f ahead of the reference point) reaches s_lo at t_in and its rear
   (x_r behind) leaves s_hi at t_out, from its measured speed, accelerating at its limit up to the speed it
   was commanded last (`travel_time_s`).
3. **The decision** (each cycle anew; nothing is latched, so a pedestrian who walks away, walks along the
   path or is past releases the robot at once):

   - no window, or the pedestrian walks along the path (its speed across the path is less than
     ``parallel_ratio`` of its speed along it: head-on and overtaking walkers are the planner's and the
     collision box's), or the pedestrian leaves the swath ``pass_margin_s`` before the robot's front
     arrives: **clear**, no limit;
   - the robot's rear leaves the lane ``pass_margin_s`` before the pedestrian arrives (t_out +
     ``pass_margin_s`` ≤ τ_in): **pass** — no limit, and the caller leaves that pedestrian's predicted
     positions out of the cloud the collision box checks (they lie on the path where the robot will have
     been: the box would otherwise stop the robot in front of, or in, the lane);
   - the robot's front is already in the lane (s_lo ≤ x_f), or it can no longer stop before it (its
     stopping distance from the measured speed is beyond the stop line) and it still clears the lane
     before the pedestrian arrives (t_out < τ_in): **pass** (stopping there would leave it in the lane);
   - otherwise **yield**: the speed is limited to the stopping law v_stop(s_stop) of
     `gerona.safety.occlusion.stopping_speed` with s_stop = s_lo − x_f − ``stop_margin_m``, so the
     whole footprint comes to rest ``stop_margin_m`` outside the lane (0 once at that line: it waits
     there while the conflict lasts).

   ``pass_margin_s`` (1.0 s) is a post-encroachment time: the time between the first road user leaving a
   conflict area and the second arriving (Allen, Shin & Cooper, "Analysis of traffic conflicts and
   collisions", Transportation Research Record 667, 1978); values below 1 s are the usual threshold of a
   serious conflict in the surrogate-safety literature (e.g. Peesapati, Hunter & Rodgers, "Evaluation of
   post-encroachment time as surrogate for opposing left-turn crashes", TRR 2386, 2013).

4. **Unconfirmed movers.** A tentative track (seen on 2 … ``min_hits`` − 1 scans, already moving faster
   than the tracker's mover threshold) has a position but not yet a velocity to trust: two or three
   centroids of a pedestrian stepping out from behind an obstacle move along with the part of its body
   that comes into view (measured on ``jogger_park_pedestrians``, seed 0: a pedestrian walking across the
   path at 1.3 m/s was estimated at (−0.99, 0.64) m/s on its second scan, (−0.57, 0.83) on its fourth).
   So its heading is not used: if it is nearer the swath than a pedestrian walks (``walk_speed_mps``,
   1.5 m/s: Knoblauch et al. 1996, `gerona.safety.occlusion`) while the robot could still stop, with the
   latency it may still need until confirmation, (``min_hits`` − hits)·``scan_period_s``, added to the
   reaction time, the robot *slows* to the stopping law's speed for a lane beginning at the track's
   nearest point ahead, never below ``precaution_min_speed_mps`` (1.5 m/s: from it the Summit XL stops
   within 1.0 m; the floor of `gerona.safety.occlusion`): a few scans are not trusted with a stop, but the
   robot starts braking up to 0.2 s before confirmation instead of after it.

The latency T of a confirmed pedestrian is the collision box's (``reaction_s`` None:
`CollisionAvoider.latency`, two control cycles and the actuator lag); a the robot's deceleration limit.
Only forward commands are limited. Frames and units: robot frame, m, s.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from gerona.errors import ConfigError
from gerona.robots.model import RobotModel
from gerona.safety.collision_box import CollisionAvoider
from gerona.safety.occlusion import PathAhead, stopping_speed

__all__ = ["CrossingLimit", "CrossingParams", "CrossingRule", "Pedestrian", "travel_time_s"]

#: the decisions of the rule (module doc, 3.–4.)
ACTIONS = ("clear", "pass", "yield", "precaution")


@dataclass(frozen=True)
class CrossingParams:
    """Settings of the brake-or-pass rule (`gerona.safety.crossing` module doc).

    - ``enabled``: apply it (on by default).
    - ``pedestrian_radius_m`` (m): r_p (0.3).
    - ``lateral_margin_m`` (m): added to the swath's half width (0.2).
    - ``pass_margin_s`` (s): the post-encroachment time a pass keeps (1.0; module doc, 3.).
    - ``stop_margin_m`` (m): how far outside the lane the front comes to rest (0.3).
    - ``horizon_s`` (s): how far ahead the windows are looked for (4.0).
    - ``step_s`` (s): the sampling of τ (0.05).
    - ``parallel_ratio``: a pedestrian whose speed across the path is below this fraction of its speed along
      it walks along the path, not across it (0.5: a heading within 27° of the path).
    - ``reaction_s`` (s): from seeing a confirmed pedestrian to braking; None = the collision box's latency.
    - ``decel_mps2``, ``accel_mps2`` (m/s²): braking and accelerating; None = the robot's limits.
    - ``scan_period_s`` (s): the lidar's period, for a tentative track's time to confirmation (0.1).
    - ``walk_speed_mps`` (m/s): how fast a tentative track may walk towards the swath (1.5).
    - ``precaution_min_speed_mps`` (m/s): tentative tracks never slow the robot below this (1.5).
    """

    enabled: bool = True
    pedestrian_radius_m: float = 0.3
    lateral_margin_m: float = 0.2
    pass_margin_s: float = 1.0
    stop_margin_m: float = 0.3
    horizon_s: float = 4.0
    step_s: float = 0.05
    parallel_ratio: float = 0.5
    reaction_s: float | None = None
    decel_mps2: float | None = None
    accel_mps2: float | None = None
    scan_period_s: float = 0.1
    precaution_min_speed_mps: float = 1.5
    walk_speed_mps: float = 1.5

    def __post_init__(self) -> None:
        if not isinstance(self.enabled, bool):
            raise ConfigError(f"following.crossing.enabled must be true or false, got {self.enabled!r}")
        positive = (
            "pedestrian_radius_m", "horizon_s", "step_s", "scan_period_s", "decel_mps2", "accel_mps2",
            "walk_speed_mps",
        )  # fmt: skip
        nonneg = (
            "lateral_margin_m", "pass_margin_s", "stop_margin_m", "parallel_ratio", "reaction_s",
            "precaution_min_speed_mps",
        )  # fmt: skip
        optional = ("reaction_s", "decel_mps2", "accel_mps2")
        for name in positive + nonneg:
            v = getattr(self, name)
            if v is None and name in optional:
                continue
            what = "positive" if name in positive else "non-negative"
            number = isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            if not (number and (v > 0 if name in positive else v >= 0)):
                raise ConfigError(f"following.crossing.{name} must be a {what} number, got {v!r}")


class Pedestrian(NamedTuple):
    """A tracked mover as the rule sees it (robot frame): its points (K×2), velocity (m/s), track id and
    the number of scans it was seen on."""

    points: np.ndarray
    velocity: tuple[float, float]
    track_id: int = 0
    hits: int = 0


class CrossingLimit(NamedTuple):
    """One cycle's result: the speed limit (m/s, inf = none), the track ids passed (their predictions are
    left out of the collision box's cloud), and the decision per track, (id, action) (module doc, 3.–4.)."""

    speed_mps: float
    passed: frozenset[int] = frozenset()
    actions: tuple[tuple[int, str], ...] = ()


def travel_time_s(distance_m: float, v0_mps: float, v_max_mps: float, accel_mps2: float) -> float:
    """The time (s) to travel ``distance_m`` from ``v0_mps``, accelerating at ``accel_mps2`` up to
    ``v_max_mps`` (at least v0) and holding it; 0 for a distance ≤ 0, inf when the speed stays 0."""
    if distance_m <= 0.0:
        return 0.0
    v0 = max(v0_mps, 0.0)
    v1 = max(v_max_mps, v0)
    if v1 <= 0.0:
        return math.inf
    if math.isinf(accel_mps2) or v1 == v0:
        return distance_m / v1
    ramp_t = (v1 - v0) / accel_mps2
    ramp_d = 0.5 * (v0 + v1) * ramp_t
    if distance_m >= ramp_d:
        return ramp_t + (distance_m - ramp_d) / v1
    return (math.sqrt(v0 * v0 + 2.0 * accel_mps2 * distance_m) - v0) / accel_mps2


class CrossingRule:
    """The brake-or-pass rule for ``robot`` (module doc); ``avoider`` supplies the reaction time when
    ``params.reaction_s`` is None; ``min_hits``: the tracker's confirmation count."""

    def __init__(
        self, params: CrossingParams, robot: RobotModel, *, avoider: object | None = None, min_hits: int = 4
    ) -> None:
        self.params = p = params
        verts = robot.footprint.vertices
        self.half_width_m = 0.5 * robot.footprint.width
        self.front_m = float(np.max(verts[:, 0]))
        self.rear_m = float(-np.min(verts[:, 0]))
        box = avoider if isinstance(avoider, CollisionAvoider) else CollisionAvoider()
        self.reaction_s = p.reaction_s if p.reaction_s is not None else box.latency(robot)
        self.decel_mps2 = p.decel_mps2 if p.decel_mps2 is not None else robot.limits.decel_mps2
        self.accel_mps2 = p.accel_mps2 if p.accel_mps2 is not None else robot.limits.max_accel_mps2
        self.min_hits = min_hits
        self._taus = np.arange(0.0, p.horizon_s + 1e-9, p.step_s)

    def limit(
        self,
        path_xy: np.ndarray | None,
        speed_mps: float,
        cruise_mps: float,
        confirmed: Sequence[Pedestrian] = (),
        tentative: Sequence[Pedestrian] = (),
    ) -> CrossingLimit:
        """The limit on the path ahead ``path_xy`` (M×2, robot frame, from the robot) for the measured speed
        ``speed_mps`` and the speed ``cruise_mps`` the robot would drive at, with the tracked movers
        ``confirmed`` and the ``tentative`` tracks (module doc)."""
        if not self.params.enabled or path_xy is None or len(path_xy) < 2:
            return CrossingLimit(math.inf)
        path = PathAhead(path_xy)
        best, passed, actions = math.inf, set(), []
        for peds, tentative_ in ((confirmed, False), (tentative, True)):
            for ped in peds:
                decide = self._precaution if tentative_ else self._decide
                action, v = decide(path, speed_mps, cruise_mps, ped)
                actions.append((ped.track_id, action))
                if action == "pass":
                    passed.add(ped.track_id)
                best = min(best, v)
        return CrossingLimit(best, frozenset(passed), tuple(actions))

    def _stop_distance(self, v0: float, latency_s: float) -> float:
        a = self.decel_mps2
        return v0 * latency_s + (0.0 if math.isinf(a) else v0 * v0 / (2.0 * a))

    def _precaution(self, path: PathAhead, v0: float, cruise: float, ped: Pedestrian) -> tuple[str, float]:
        """A tentative track (module doc, 4.)."""
        p = self.params
        pts = np.asarray(ped.points, dtype=float).reshape(-1, 2)
        if not len(pts):
            return "clear", math.inf
        latency = self.reaction_s + max(0, self.min_hits - ped.hits) * p.scan_period_s
        s, d = path.project(pts)
        s_lo = float(s.min())
        a = self.decel_mps2
        band = p.walk_speed_mps * (latency + (0.0 if math.isinf(a) else v0 / a))
        if s_lo <= self.front_m or float(d.min()) - self.half_width_m > band:
            return "clear", math.inf  # beside or behind the front, or out of a walker's reach
        s_stop = s_lo - self.front_m - p.stop_margin_m
        if s_stop > self._stop_distance(v0, latency):
            return "clear", math.inf  # the robot stops before it from its speed anyway
        v = max(p.precaution_min_speed_mps, stopping_speed(s_stop, latency, a))
        return "precaution", v

    def _decide(self, path: PathAhead, v0: float, cruise: float, ped: Pedestrian) -> tuple[str, float]:
        """A confirmed mover (module doc, 1.–3.)."""
        p = self.params
        pts = np.asarray(ped.points, dtype=float).reshape(-1, 2)
        if not len(pts):
            return "clear", math.inf
        ux, uy = ped.velocity
        centre = pts.mean(axis=0)
        tx, ty = path.tangent(centre)
        along, across = abs(ux * tx + uy * ty), abs(-ux * ty + uy * tx)
        if across < p.parallel_ratio * along:
            return "clear", math.inf  # walking along the path (module doc, 3.)
        track = centre + np.outer(self._taus, (ux, uy))
        s, d = path.project(track)
        inside = d < self.half_width_m + p.pedestrian_radius_m + p.lateral_margin_m
        if not inside.any():
            return "clear", math.inf
        idx = np.flatnonzero(inside)
        tau_in = float(self._taus[idx[0]])
        tau_out = math.inf if idx[-1] == len(self._taus) - 1 else float(self._taus[idx[-1]])
        s_lo = float(s[idx[0]]) - p.pedestrian_radius_m  # where it enters the swath
        s_hi = float(s[idx].max()) + p.pedestrian_radius_m
        a_acc = self.accel_mps2
        t_in = travel_time_s(s_lo - self.front_m, v0, cruise, a_acc)
        t_out = travel_time_s(s_hi + self.rear_m, v0, cruise, a_acc)
        if tau_out + p.pass_margin_s <= t_in:
            return "clear", math.inf  # past the robot's way before the robot gets there
        if t_out + p.pass_margin_s <= tau_in:
            return "pass", math.inf
        s_stop = s_lo - self.front_m - p.stop_margin_m
        stop_dist = self._stop_distance(v0, self.reaction_s)
        if s_lo <= self.front_m or (stop_dist > s_stop + p.stop_margin_m and t_out < tau_in):
            return "pass", math.inf  # in the lane, or unable to stop outside it but out of it in time
        return "yield", stopping_speed(s_stop, self.reaction_s, self.decel_mps2)
