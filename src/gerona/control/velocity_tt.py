"""``velocity_TT``: the original's holonomic target-tracking controller (original-framework §4.21).

Not in the thesis; the spec is the reference. For an omnidirectional robot and a target T (``obs.target``,
world frame; robot frame ``T_r``):

    e    = |T − q| − d_dest                                   (distance error, m)
    f(e) = tanh e  (e ≥ 0),   tan(e (π/2)^|e|)  (e < 0)
    u    = clamp(v_T · h + f(e) · max(s_min, e · s_dist), ±v_n)
    ω    = tanh(k_ang τ) · ω_max,   τ the bearing of the target;  |τ| > π/2 ⇒ u = 0

with v_T the target velocity, h the robot's heading (cos θ, sin θ), s_min = ``min_scale_fact``,
s_dist = ``dist_scale_fact`` and v_n the controller's desired speed. Near obstacles the command is the
potential-field force instead: with the cloud points p (robot frame) whose clearance ε = |p| − r_robot is
below ``dist_thresh`` (ρ_0),

    F_att = k_att T_r,   F_rep = mean_p k_rep (1/ε − 1/ρ_0)(1/ε²)(−p/ρ_0)
    (v_x, v_y) = F_att + F_rep  (its norm clamped to v_n)

else (v_x, v_y) = (u, 0). Registered as ``velocity_tt`` (family ``velocity_tt``), omni only; its law never
reports the original's REACHED_GOAL. A lost target gives OKAY, a stop and the reason "target lost".

Choices, where the spec leaves room or the original is fragile:

- The target comes from ``Observation.target`` (the original: odometry, the path end or a TF frame,
  ``input_type``); ``target_source="path_end"`` uses the end of the followed path instead. The target
  velocity is ``Observation.target_velocity``, else Σdisplacement/Σtime over the last
  ``number_target_poses`` target poses (the original's estimate).
- The feed-forward v_T · h uses the heading *direction*; the original multiplies v_T with the robot's
  point (1, 0) transformed into the fixed frame, a position (spec quirk), which makes the speed depend
  on where the robot is.
- "Obstacles present" means points within ``dist_thresh`` of the robot's outline: a lidar always sees
  something (walls), and the force mode would then replace target following everywhere. Points within
  ``target_exclusion_m`` of the target are not obstacles (the lidar sees the person being followed;
  0 = the original).
- ε is floored at 1 cm (a point inside the robot's radius), and the tan argument of f is kept inside
  (−π/2, π/2) (it reaches −π/2 at e = −1 m, possible only when d_dest ≥ 1 m).
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np

from gerona.control.base import Controller, ControlOutput
from gerona.control.registry import register
from gerona.core import ControlStatus
from gerona.geometry import Pose2D
from gerona.observation import Observation
from gerona.path import Path, Projection
from gerona.robots import Kinematics, OmniCommand, RobotModel

_TARGET_SOURCES = ("observation", "path_end")
_TAN_MAX = 0.5 * math.pi - 1e-3
_EPS_MIN_M = 0.01


@dataclass(frozen=True, slots=True)
class VelocityTTParams:
    """Defaults are the original's (original-framework §4.21).

    - ``dist_thresh`` (ρ_0, m): influence distance of obstacle points beyond the robot radius (0.5).
    - ``krep`` (m³/s), ``katt`` (1/s): repulsive and attractive gains (0.1, 0.2).
    - ``number_target_poses``: poses in the target-velocity history (3).
    - ``robot_radius`` (m): subtracted from the point distances (0.25).
    - ``dest_distance`` (d_dest, m): desired distance to the target (0.3).
    - ``min_scale_fact`` (m/s per unit f), ``dist_scale_fact`` (1/s per unit f): the speed scale
      max(s_min, e·s_dist) (0.1, 100).
    - ``max_angular_velocity`` (ω_max, rad/s): 0.8; ``kangular`` (k_ang, 1/rad): 3.0.
    - ``target_exclusion_m`` (m): cloud points this close to the target are ignored (0.4; module doc).
    - ``target_source``: "observation" (``obs.target``) or "path_end" (module doc).
    """

    dist_thresh: float = 0.5
    krep: float = 0.1
    katt: float = 0.2
    number_target_poses: int = 3
    robot_radius: float = 0.25
    dest_distance: float = 0.3
    min_scale_fact: float = 0.1
    dist_scale_fact: float = 100.0
    max_angular_velocity: float = 0.8
    kangular: float = 3.0
    target_exclusion_m: float = 0.4
    target_source: str = "observation"

    def __post_init__(self) -> None:
        for name in ("dist_thresh", "max_angular_velocity", "kangular"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        for name in ("krep", "katt", "robot_radius", "dest_distance", "min_scale_fact", "dist_scale_fact"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        if not self.target_exclusion_m >= 0:
            raise ValueError(f"target_exclusion_m must be >= 0 m, got {self.target_exclusion_m}")
        n = self.number_target_poses
        if isinstance(n, bool) or not isinstance(n, int) or n < 2:
            raise ValueError(f"number_target_poses must be an integer >= 2, got {n!r}")
        if self.target_source not in _TARGET_SOURCES:
            raise ValueError(f"target_source must be one of {_TARGET_SOURCES}, got {self.target_source!r}")


def distance_shaping(e: float) -> float:
    """f(e) = tanh e for e ≥ 0, tan(e (π/2)^|e|) for e < 0 (argument kept inside ±(π/2 − 1e-3))."""
    if e >= 0.0:
        return math.tanh(e)
    a = e * (0.5 * math.pi) ** (-e)
    return math.tan(a if a > -_TAN_MAX else -_TAN_MAX)


def repulsive_force(
    cloud: np.ndarray, *, robot_radius: float, dist_thresh: float, krep: float
) -> tuple[float, float, int]:
    """Mean repulsive force (robot frame) of the points with clearance < ``dist_thresh``, and their count."""
    if cloud.shape[0] == 0:
        return 0.0, 0.0, 0
    d = np.hypot(cloud[:, 0], cloud[:, 1])
    eps = d - robot_radius
    near = eps < dist_thresh
    n = int(np.count_nonzero(near))
    if n == 0:
        return 0.0, 0.0, 0
    e = np.maximum(eps[near], _EPS_MIN_M)
    mag = krep * (1.0 / e - 1.0 / dist_thresh) / (e * e) / dist_thresh
    pts = cloud[near]
    return float(np.mean(-mag * pts[:, 0])), float(np.mean(-mag * pts[:, 1])), n


@register
class VelocityTT(Controller[VelocityTTParams]):
    """The original's holonomic target tracker (module doc)."""

    name = "velocity_tt"
    family = "velocity_tt"
    supports = frozenset({Kinematics.OMNI})
    supports_reverse = False
    target_tracking = True
    gap_param = "dest_distance"
    uses_local_planner = False
    Params = VelocityTTParams

    def __init__(self, robot: RobotModel, params: Any | None = None, *, speed_law: Any | None = None) -> None:
        super().__init__(robot, params, speed_law=speed_law)
        p: VelocityTTParams = self.params
        self._history: deque[tuple[float, float, float]] = deque(maxlen=p.number_target_poses)
        self._w_max = min(p.max_angular_velocity, robot.limits.max_yaw_rate_rps)

    def reset(self) -> None:
        self._history.clear()
        super().reset()

    def _target(self, obs: Observation) -> Pose2D | None:
        if self.params.target_source == "observation":
            return obs.target
        seq = self.path
        assert seq is not None
        last = seq[len(seq) - 1]
        return Pose2D(float(last.x[-1]), float(last.y[-1]), 0.0)

    def _target_velocity(self, obs: Observation, target: Pose2D) -> tuple[float, float]:
        if obs.target_velocity is not None and self.params.target_source == "observation":
            return obs.target_velocity
        h = self._history
        if not h or obs.t > h[-1][0]:
            h.append((obs.t, target.x, target.y))
        t0, x0, y0 = h[0]
        t1, x1, y1 = h[-1]
        if t1 - t0 <= 0.0:
            return 0.0, 0.0
        return (x1 - x0) / (t1 - t0), (y1 - y0) / (t1 - t0)

    def compute(self, obs: Observation, proj: Projection, segment: Path, dt: float) -> ControlOutput:
        p: VelocityTTParams = self.params
        target = self._target(obs)
        if target is None:
            self._history.clear()
            return ControlOutput(self._stop, ControlStatus.OKAY, "target lost")
        pose = obs.pose
        tvx, tvy = self._target_velocity(obs, target)
        trx, try_ = pose.to_local(target.x, target.y)
        e = math.hypot(trx, try_) - p.dest_distance
        rel = tvx * math.cos(pose.yaw) + tvy * math.sin(pose.yaw)
        scale = e * p.dist_scale_fact
        v_n = min(self.desired_speed_mps, self.robot.limits.max_speed_mps)
        u = rel + distance_shaping(e) * (scale if scale > p.min_scale_fact else p.min_scale_fact)
        u = v_n if u > v_n else (-v_n if u < -v_n else u)
        tau = math.atan2(try_, trx)
        omega = math.tanh(p.kangular * tau) * self._w_max
        if abs(tau) > 0.5 * math.pi:
            u = 0.0
        cloud = obs.obstacles
        n_rep = 0
        if cloud.shape[0]:
            if p.target_exclusion_m > 0.0:
                dx, dy = cloud[:, 0] - trx, cloud[:, 1] - try_
                cloud = cloud[dx * dx + dy * dy > p.target_exclusion_m * p.target_exclusion_m]
            fx, fy, n_rep = repulsive_force(
                cloud, robot_radius=p.robot_radius, dist_thresh=p.dist_thresh, krep=p.krep
            )
        if n_rep:
            vx, vy = p.katt * trx + fx, p.katt * try_ + fy
            norm = math.hypot(vx, vy)
            if norm > v_n:
                vx, vy = vx * v_n / norm, vy * v_n / norm
        else:
            vx, vy = u, 0.0
        return ControlOutput(
            OmniCommand(vx, vy, omega),
            debug={"e": e, "u": u, "tau": tau, "rel": rel, "repulsive_points": float(n_rep)},
        )
