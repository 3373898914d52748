"""Regulated pure pursuit (Macenski et al., 2023; Nav2's ``RegulatedPurePursuitController``) for every
kinematics.

One cycle, for the virtual forward vehicle (on a reverse segment the robot turned by π, the rule of every
controller here):

- **look-ahead** L: ``lookahead_time_s`` times the measured speed, within [``min_lookahead_m``,
  ``max_lookahead_m``] (adaptive pure pursuit; ``use_velocity_scaled_lookahead=False``: the constant
  ``lookahead_dist_m``). The carrot is the first point of the segment beyond the robot's projection at
  Euclidean distance L from the robot (interpolated on the chord that crosses the circle), or the
  segment's end when that lies closer; its curvature κ = 2 y_c / (x_c² + y_c²) in the robot frame.
- **rotate to heading** (robots that turn on the spot: differential, skid-steer, omni): while the carrot
  lies more than ``rotate_to_heading_min_angle_rad`` off the heading, turn on the spot at
  ``rotate_to_heading_angular_vel_rps``, within ``max_angular_accel_rps2`` of the last commanded yaw rate
  (Nav2: of the measured one, which on a skid-steered base that slips turns at a fraction of the command:
  the command then never grew beyond one step above the measurement, ≈ 0.12 rad/s for the Summit XL on
  grass) and slow enough to stop at the heading (ω ≤ √(2·accel·|angle|)).
- **regulations** of the speed v_n: curvature (below the radius ``regulated_min_radius_m`` the speed is
  scaled by radius / that radius), proximity (a cloud point nearer to the footprint than
  ``cost_scaling_dist_m`` scales it by ``cost_scaling_gain``·distance / that distance; Nav2 derives the
  distance from the costmap's inflation, here it is measured from the cloud to the footprint's bounding
  box), both at least ``regulated_min_speed_mps``; then approach to the segment's end (within
  ``approach_velocity_scaling_dist_m`` of path length left, scaled by the Euclidean distance to the end
  over that distance, at least ``min_approach_linear_velocity_mps``). ω = v·κ.
- **collision check of the arc ahead**: the footprint (its bounding box) is moved along the arc the
  command (v, ω) drives, in steps of ``collision_step_m`` (Nav2: one costmap cell), for
  ``max_allowed_time_to_collision_s`` but no farther than the carrot; a cloud point inside it at any
  step (or inside it now) stops the robot with status OBSTACLE.

Commands: differential and skid-steer (v, ω); omni (v, 0, ω) (as a unicycle, Nav2's advice: RPP does not
use the lateral freedom); Ackermann δ = atan(l κ) (rear-axle reference, eq. 6.10), bi-steer ±atan(l κ / 2)
on the axles (eq. 6.11); reversing negates v (and the steering angles, as `gerona.control.pure_pursuit`).
At the segment's end (the projection at or past it) the command is a stop, whoever decides that the goal
is reached. Scalar ``math`` per cycle; numpy only over a non-empty cloud.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from gerona.control.base import SEGMENT_END_TOLERANCE_M, Controller, ControlOutput
from gerona.control.registry import register
from gerona.core import ControlStatus
from gerona.observation import Observation
from gerona.path import Path, Projection
from gerona.robots import AckermannCommand, BiSteerCommand, Kinematics, OmniCommand, VelocityCommand

_TURN_ON_THE_SPOT = frozenset({Kinematics.DIFFERENTIAL, Kinematics.SKID_STEER, Kinematics.OMNI})


@dataclass(frozen=True, slots=True)
class RegulatedPurePursuitParams:
    """Nav2's parameters (the names without the ROS prefixes, SI units); defaults are Nav2's except where
    noted (gerona's robots run at up to 3 m/s where Nav2's defaults assume 0.5 m/s).

    - ``use_velocity_scaled_lookahead`` (True; Nav2 False), ``lookahead_time_s`` (0.8 s; Nav2 1.5),
      ``min_lookahead_m`` (0.4 m; Nav2 0.3), ``max_lookahead_m`` (3.0 m; Nav2 0.9), ``lookahead_dist_m``
      (0.6 m, when not velocity scaled).
    - ``use_rotate_to_heading`` (True), ``rotate_to_heading_min_angle_rad`` (0.785),
      ``rotate_to_heading_angular_vel_rps`` (1.8), ``max_angular_accel_rps2`` (3.2).
    - ``use_regulated_linear_velocity_scaling`` (True), ``regulated_min_radius_m`` (0.9),
      ``regulated_min_speed_mps`` (0.25).
    - ``use_cost_regulated_linear_velocity_scaling`` (True; Nav2 False, where its costmap is everywhere
      near walls), ``cost_scaling_dist_m`` (0.6 m; Nav2 0.3), ``cost_scaling_gain`` (1.0).
    - ``approach_velocity_scaling_dist_m`` (1.0 m), ``min_approach_linear_velocity_mps`` (0.05).
    - ``use_collision_detection`` (True), ``max_allowed_time_to_collision_s`` (1.0 s),
      ``collision_step_m`` (0.05 m).
    """

    use_velocity_scaled_lookahead: bool = True
    lookahead_time_s: float = 0.8
    min_lookahead_m: float = 0.4
    max_lookahead_m: float = 3.0
    lookahead_dist_m: float = 0.6
    use_rotate_to_heading: bool = True
    rotate_to_heading_min_angle_rad: float = 0.785
    rotate_to_heading_angular_vel_rps: float = 1.8
    max_angular_accel_rps2: float = 3.2
    use_regulated_linear_velocity_scaling: bool = True
    regulated_min_radius_m: float = 0.9
    regulated_min_speed_mps: float = 0.25
    use_cost_regulated_linear_velocity_scaling: bool = True
    cost_scaling_dist_m: float = 0.6
    cost_scaling_gain: float = 1.0
    approach_velocity_scaling_dist_m: float = 1.0
    min_approach_linear_velocity_mps: float = 0.05
    use_collision_detection: bool = True
    max_allowed_time_to_collision_s: float = 1.0
    collision_step_m: float = 0.05

    def __post_init__(self) -> None:
        for name in (
            "lookahead_time_s",
            "min_lookahead_m",
            "lookahead_dist_m",
            "rotate_to_heading_angular_vel_rps",
            "max_angular_accel_rps2",
            "regulated_min_radius_m",
            "cost_scaling_dist_m",
            "cost_scaling_gain",
            "approach_velocity_scaling_dist_m",
            "max_allowed_time_to_collision_s",
            "collision_step_m",
        ):
            v = getattr(self, name)
            if not v > 0:
                raise ValueError(f"{name} must be > 0, got {v}")
        for name in ("regulated_min_speed_mps", "min_approach_linear_velocity_mps"):
            v = getattr(self, name)
            if not v >= 0:
                raise ValueError(f"{name} must be >= 0, got {v}")
        if not self.max_lookahead_m >= self.min_lookahead_m:
            raise ValueError(
                f"max_lookahead_m ({self.max_lookahead_m}) must be >= min_lookahead_m "
                f"({self.min_lookahead_m})"
            )
        if not 0.0 < self.rotate_to_heading_min_angle_rad < math.pi:
            raise ValueError(
                "rotate_to_heading_min_angle_rad must be in (0, pi), got "
                f"{self.rotate_to_heading_min_angle_rad}"
            )
        if self.collision_step_m < 1e-3:
            raise ValueError(f"collision_step_m must be >= 1 mm, got {self.collision_step_m}")


def footprint_box(vertices: np.ndarray) -> tuple[float, float, float, float]:
    """The footprint's bounding box (x_min, x_max, y_min, y_max) in the body frame (m)."""
    return (
        float(vertices[:, 0].min()),
        float(vertices[:, 0].max()),
        float(vertices[:, 1].min()),
        float(vertices[:, 1].max()),
    )


def box_distance(cloud: np.ndarray, box: tuple[float, float, float, float]) -> float:
    """The distance (m) of the nearest point of ``cloud`` (N×2, m) from the box, 0 inside it."""
    x0, x1, y0, y1 = box
    dx = np.maximum(np.maximum(x0 - cloud[:, 0], cloud[:, 0] - x1), 0.0)
    dy = np.maximum(np.maximum(y0 - cloud[:, 1], cloud[:, 1] - y1), 0.0)
    return float(np.sqrt(np.min(dx * dx + dy * dy)))


def arc_collides(
    cloud: np.ndarray,
    box: tuple[float, float, float, float],
    v: float,
    w: float,
    *,
    step_m: float,
    time_s: float,
    distance_m: float,
) -> bool:
    """Whether a point of ``cloud`` (N×2, robot frame) lies inside the footprint box now or at any pose
    of the arc driven at (v m/s, ω rad/s) every ``step_m`` of travel (every ``step_m`` of the box's swept
    corner when turning on the spot), for ``time_s`` but no farther than ``distance_m`` from the start."""
    x0, x1, y0, y1 = box
    r = max(math.hypot(x0, y0), math.hypot(x0, y1), math.hypot(x1, y0), math.hypot(x1, y1))
    if abs(v) < 0.01 and abs(w) > 0.01:
        dt = step_m / (r * abs(w))
    elif abs(v) >= 1e-6:
        dt = step_m / abs(v)
    else:
        dt = time_s  # standing still: only the pose now
    n = max(0, min(int(time_s / dt), 10_000))
    t = np.arange(n + 1) * dt
    th = w * t
    if abs(w) > 1e-9:
        px, py = v * np.sin(th) / w, v * (1.0 - np.cos(th)) / w
    else:
        px, py = v * t, np.zeros_like(t)
    keep = np.hypot(px, py) <= max(distance_m, 0.0)
    keep[0] = True
    px, py, th = px[keep], py[keep], th[keep]
    reach = float(np.max(np.hypot(px, py))) + r
    near = cloud[np.hypot(cloud[:, 0], cloud[:, 1]) <= reach]
    if not len(near):
        return False
    c, s = np.cos(th)[:, None], np.sin(th)[:, None]
    qx = near[None, :, 0] - px[:, None]
    qy = near[None, :, 1] - py[:, None]
    bx, by = c * qx + s * qy, c * qy - s * qx  # the points in each pose's body frame
    inside = (bx >= x0) & (bx <= x1) & (by >= y0) & (by <= y1)
    return bool(inside.any())


@register
class RegulatedPurePursuit(Controller[RegulatedPurePursuitParams]):
    """Nav2's regulated pure pursuit for every kinematics (module notes)."""

    name = "regulated_pure_pursuit"
    family = "regulated_pure_pursuit"
    supports = frozenset(Kinematics)
    Params = RegulatedPurePursuitParams
    #: Nav2's approach to a segment's end is its own (the approach velocity scaling): its cusps as before
    cusp_end_tolerance_m = SEGMENT_END_TOLERANCE_M

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        kin = self.robot.kinematics
        self._turns_on_spot = kin in _TURN_ON_THE_SPOT
        self._steered, self._bi_steer = kin.is_steered, kin is Kinematics.BI_STEER
        self._omni = kin is Kinematics.OMNI
        self._wheelbase = self.robot.wheelbase_m if kin.is_steered else 0.0
        self._box = footprint_box(self.robot.footprint.vertices)
        x0, x1, y0, y1 = self._box
        self._box_rev = (-x1, -x0, -y1, -y0)  # the footprint of the virtual forward vehicle in reverse
        self._lists: tuple[Any, list[float], list[float], list[float]] | None = None
        self._w_last: float | None = None  # the last commanded yaw rate (rad/s) of this segment

    def on_segment_start(self, segment: Path) -> None:
        self._w_last = None

    def _samples(self, segment: Path) -> tuple[Any, list[float], list[float], list[float]]:
        if self._lists is None or self._lists[0] is not segment:
            self._lists = (segment, segment.s.tolist(), segment.x.tolist(), segment.y.tolist())
        return self._lists

    def lookahead(self, obs: Observation) -> float:
        """The look-ahead distance L (m) for the measured speed."""
        p: RegulatedPurePursuitParams = self.params
        if not p.use_velocity_scaled_lookahead:
            return p.lookahead_dist_m
        vx = obs.twist.vx
        speed = vx if vx >= 0.0 else -vx  # abs(); NaN stays NaN
        la = speed * p.lookahead_time_s if speed < math.inf else p.min_lookahead_m  # finite (NaN fails too)
        lo, hi = p.min_lookahead_m, p.max_lookahead_m
        la = lo if lo > la else la  # max(la, lo), min(·, hi): the builtins' rules (ties keep the first)
        return hi if hi < la else la

    def carrot(self, obs: Observation, proj: Projection, segment: Path, la: float) -> tuple[float, float]:
        """The carrot (world frame, m): the first point beyond the projection at distance ``la`` from the
        robot, on the chord that crosses the circle; the segment's end if it lies within ``la``."""
        if proj.distance >= la:  # farther from the path than L: the nearest path point (Nav2's rule)
            return proj.x, proj.y
        _, s_l, xs, ys = self._samples(segment)
        px, py = obs.pose.x, obs.pose.y
        la2 = la * la
        n = len(s_l)
        # the crossing lies at least L − |e| of arc ahead (the distance grows by at most the arc length)
        ahead = la - proj.distance
        i = bisect.bisect_right(s_l, proj.s + (ahead if ahead > 0.0 else 0.0))
        first = proj.index + 1
        if first > i:
            i = first
        while i > proj.index + 1 and (xs[i - 1] - px) ** 2 + (ys[i - 1] - py) ** 2 >= la2:
            i -= 1  # the sample before must lie inside the circle
        while i < n and (xs[i] - px) ** 2 + (ys[i] - py) ** 2 < la2:
            i += 1
        if i >= n:
            return xs[-1], ys[-1]
        # the chord from sample i − 1 (inside, or the projection) to i (outside) meets the circle once
        if i - 1 > proj.index:
            ax, ay = xs[i - 1], ys[i - 1]
        else:
            ax, ay = proj.x, proj.y
        bx, by = xs[i], ys[i]
        dx, dy = bx - ax, by - ay
        fx, fy = ax - px, ay - py
        a = dx * dx + dy * dy
        if a <= 0.0:
            return bx, by
        b = 2.0 * (fx * dx + fy * dy)
        c = fx * fx + fy * fy - la2
        disc = b * b - 4.0 * a * c
        t = (-b + math.sqrt(disc)) / (2.0 * a) if disc >= 0.0 else 1.0
        t = 0.0 if t < 0.0 else (1.0 if t > 1.0 else t)
        return ax + t * dx, ay + t * dy

    def compute(self, obs: Observation, proj: Projection, segment: Path, dt: float) -> ControlOutput:
        p: RegulatedPurePursuitParams = self.params
        fwd = segment.forward
        if proj.at_end:
            self._w_last = 0.0
            return ControlOutput(self._stop, ControlStatus.OKAY, "at the end of the segment")
        pose = obs.pose
        la = self.lookahead(obs)
        cx, cy = self.carrot(obs, proj, segment, la)
        yaw = pose.yaw if fwd else pose.yaw + math.pi
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = cx - pose.x, cy - pose.y
        xc, yc = c * dx + s * dy, c * dy - s * dx  # the carrot in the virtual vehicle's frame
        d2 = xc * xc + yc * yc
        kappa = 2.0 * yc / d2 if d2 > 1e-12 else 0.0
        angle = math.atan2(yc, xc)
        cloud = obs.obstacles
        n_cloud = len(cloud)
        if not fwd and n_cloud:
            cloud = -cloud
        box = self._box if fwd else self._box_rev
        if (
            p.use_rotate_to_heading
            and self._turns_on_spot
            and abs(angle) > p.rotate_to_heading_min_angle_rad
        ):
            v = 0.0
            w = p.rotate_to_heading_angular_vel_rps if angle > 0.0 else -p.rotate_to_heading_angular_vel_rps
            dw = p.max_angular_accel_rps2 * (dt if dt > 0.0 and math.isfinite(dt) else 0.0)
            w_now = self._w_last
            if w_now is None:
                w_now = obs.twist.omega if math.isfinite(obs.twist.omega) else 0.0
            w = min(max(w, w_now - dw), w_now + dw)
            w_stop = math.sqrt(2.0 * p.max_angular_accel_rps2 * abs(angle))
            if abs(w) > w_stop:
                w = math.copysign(w_stop, w)
        else:
            v = self._regulated_speed(kappa, cloud if n_cloud else None, box, proj, pose.x, pose.y, segment)
            w = v * kappa
        if n_cloud and p.use_collision_detection:
            hit = arc_collides(
                cloud,
                box,
                v,
                w,
                step_m=p.collision_step_m,
                time_s=p.max_allowed_time_to_collision_s,
                distance_m=math.sqrt(d2),
            )
            if hit:
                self._w_last = 0.0
                return ControlOutput(self._stop, ControlStatus.OBSTACLE, "collision ahead on the arc")
        self._w_last = w
        return ControlOutput(self._command(v, w, kappa, fwd), debug={"kappa": kappa, "lookahead": la})

    def _regulated_speed(
        self,
        kappa: float,
        cloud: np.ndarray | None,
        box: tuple[float, float, float, float],
        proj: Projection,
        x: float,
        y: float,
        segment: Path,
    ) -> float:
        """v_n regulated by curvature, proximity (``cloud`` None or empty: none) and the approach to the
        segment's end (module notes). The builtins' min / max are written out as comparisons (their rules:
        ties and NaN keep the first argument), the same numbers, cheaper in a 20 µs budget."""
        p: RegulatedPurePursuitParams = self.params
        v_max = self.desired_speed_mps
        v_curv = v_cost = v_max
        k_abs = kappa if kappa >= 0.0 else -kappa
        if p.use_regulated_linear_velocity_scaling and k_abs > 1e-9:
            radius = 1.0 / k_abs
            if radius < p.regulated_min_radius_m:
                v_curv = v_max * radius / p.regulated_min_radius_m
        if cloud is not None and p.use_cost_regulated_linear_velocity_scaling and len(cloud):
            d = box_distance(cloud, box)
            if d < p.cost_scaling_dist_m:
                v_cost = v_max * p.cost_scaling_gain * d / p.cost_scaling_dist_m
        v = v_cost if v_cost < v_curv else v_curv  # min(v_curv, v_cost)
        v_min = p.regulated_min_speed_mps
        if v_min > v:
            v = v_min
        if proj.distance_to_end < p.approach_velocity_scaling_dist_m:
            _, _, xs, ys = self._samples(segment)
            v_app = v * math.hypot(xs[-1] - x, ys[-1] - y) / p.approach_velocity_scaling_dist_m
            v_low = p.min_approach_linear_velocity_mps
            if v_low > v_app:
                v_app = v_low
            if v_app < v:
                v = v_app
        if v < 0.0:
            v = 0.0
        return v_max if v_max < v else v

    def _command(self, v: float, w: float, kappa: float, fwd: bool) -> Any:
        """The robot's command for the virtual vehicle's (v, ω) on curvature κ (the base brings it within the
        limits, keeping the curvature)."""
        if self._steered:
            wb = self._wheelbase
            if self._bi_steer:
                phi = math.atan(0.5 * wb * kappa)
                return BiSteerCommand(v, phi, -phi) if fwd else BiSteerCommand(-v, -phi, phi)
            delta = math.atan(wb * kappa)
            return AckermannCommand(v, delta) if fwd else AckermannCommand(-v, -delta)
        if self._omni:
            return OmniCommand(v if fwd else -v, 0.0, w)
        return VelocityCommand(v if fwd else -v, w)
