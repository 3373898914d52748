"""Pure pursuit (thesis §6.4.2, eqs. 6.18–6.20) for Ackermann, bi-steerable, differential and skid robots.

The look-ahead point lies ``l_ah`` of arc length ahead of the projection; nearer than that to the end of a
segment it is the end point itself (the robot pursues the point it must reach: a point beyond it on the
last tangent left a lateral offset there uncorrected — 0.22–0.23 m at a bi-steer goal — since the pursuit
arc towards a point ``l_ah`` away halves an offset only over about ``l_ah``), and past the end (the
projection at the end point) it is on the last tangent beyond it. α is its bearing in the (virtual) vehicle
frame and r = l_ah/(2 sin α) the pursuit arc (eq. 6.18), with l_ah the actual distance to the point.
Ackermann: φ = atan(2 l sin α / l_ah) (6.19); bi-steer: φ = atan(l sin α / l_ah) on the front axle and −φ on
the rear (6.20); unicycles turn the arc into a yaw rate ω = v · 2 sin α / l_ah.

Reverse driving treats the robot as a forward vehicle with heading θ + π: for Ackermann the steering
angle changes sign (the original's ``wrap(π + δ)`` is not a steering angle), bi-steer swaps the axles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from gerona.control.base import Controller, ControlOutput
from gerona.control.registry import register
from gerona.geometry import wrap_angle
from gerona.observation import Observation
from gerona.path import Path, Projection
from gerona.robots import AckermannCommand, BiSteerCommand, Kinematics, VelocityCommand

#: Within this arc length (m) of a segment's end the look-ahead point is on the last tangent beyond it.
END_POINT_MARGIN_M = 0.01


@dataclass(frozen=True, slots=True)
class PurePursuitParams:
    """- ``lookahead_factor`` (s): l_ah = factor · min(v_des, v_measured) (original: factor · v_des; 0.8
      Ackermann, 1.2 bi-steer).
    - ``lookahead_min_m``: floor on l_ah (equations §7.5; the original bi-steer uses 0.4 m).
    - ``factor_steering_angle``: gain on the steering angle (original 1.0)."""

    lookahead_factor: float = 0.8
    lookahead_min_m: float = 0.4
    factor_steering_angle: float = 1.0

    def __post_init__(self) -> None:
        if not (self.lookahead_factor > 0 and self.lookahead_min_m > 0 and self.factor_steering_angle > 0):
            raise ValueError("lookahead_factor, lookahead_min_m and factor_steering_angle must be > 0")


class _PurePursuit(Controller[PurePursuitParams]):
    family = "pure_pursuit"
    Params = PurePursuitParams

    def _bearing(
        self, obs: Observation, proj: Projection, segment: Path, l_target: float
    ) -> tuple[float, float]:
        """Bearing α (rad) and distance l_ah (m) of the look-ahead point for the virtual forward robot."""
        s_goal = proj.s + l_target
        if s_goal <= segment.length:
            px, py, _, _ = segment.point_at(s_goal)
        elif proj.s < segment.length - END_POINT_MARGIN_M:  # the end point itself (module docstring)
            px, py, _, _ = segment.point_at(segment.length)
        else:
            ex, ey, th, _ = segment.point_at(segment.length)
            over = s_goal - segment.length
            px, py = ex + over * math.cos(th), ey + over * math.sin(th)
        pose = obs.pose
        dx, dy = px - pose.x, py - pose.y
        heading = pose.yaw if segment.forward else pose.yaw + math.pi
        alpha = wrap_angle(math.atan2(dy, dx) - heading)
        return alpha, max(math.hypot(dx, dy), 1e-6)

    def _speed(self, obs: Observation, proj: Projection, segment: Path) -> float:
        v = self.desired_speed_mps * self.speed_factor(obs, proj, segment)
        return v if segment.forward else -v

    def _lookahead(self, obs: Observation) -> float:
        """l_ah = factor · v (the measured speed, at most the desired one: a robot that a speed limit keeps
        slow looks no farther ahead than it drives), at least ``lookahead_min_m``."""
        p: PurePursuitParams = self.params
        v = min(self.desired_speed_mps, obs.twist.speed)
        return max(p.lookahead_factor * v, p.lookahead_min_m)


@register
class BiSteerPurePursuit(_PurePursuit):
    """Bi-steer pure pursuit, eq. (6.20): front axle φ, rear axle −φ."""

    name = "2steer_purepursuit"
    supports = frozenset({Kinematics.BI_STEER})

    def compute(self, obs: Observation, proj: Projection, segment: Path, dt: float) -> ControlOutput:
        alpha, l_ah = self._bearing(obs, proj, segment, self._lookahead(obs))
        phi = math.atan2(self.robot.wheelbase_m * math.sin(alpha), l_ah) * self.params.factor_steering_angle
        front, rear = (phi, -phi) if segment.forward else (-phi, phi)
        return ControlOutput(
            BiSteerCommand(self._speed(obs, proj, segment), front, rear), debug={"alpha": alpha}
        )


@register
class AckermannPurePursuit(_PurePursuit):
    """Ackermann pure pursuit, eq. (6.19); reference point at the rear axle.

    As in the original ("A (B)" in original-framework §15) it also drives a bi-steerable robot; there it uses
    the bi-steer geometry of eq. (6.20), i.e. it behaves as ``2steer_purepursuit`` with this class's
    parameters.
    """

    name = "ackermann_purepursuit"
    supports = frozenset({Kinematics.ACKERMANN, Kinematics.BI_STEER})

    def compute(self, obs: Observation, proj: Projection, segment: Path, dt: float) -> ControlOutput:
        if self.robot.kinematics is Kinematics.BI_STEER:
            return BiSteerPurePursuit.compute(self, obs, proj, segment, dt)  # type: ignore[arg-type]
        alpha, l_ah = self._bearing(obs, proj, segment, self._lookahead(obs))
        # fold: a point behind the car is steered towards with the sharpest turn on its side
        if alpha > math.pi / 2:
            alpha = math.pi - alpha
        elif alpha < -math.pi / 2:
            alpha = -math.pi - alpha
        phi = (
            math.atan2(2.0 * self.robot.wheelbase_m * math.sin(alpha), l_ah)
            * self.params.factor_steering_angle
        )
        if not segment.forward:
            phi = -phi
        return ControlOutput(AckermannCommand(self._speed(obs, proj, segment), phi), debug={"alpha": alpha})


@register
class UnicyclePurePursuit(_PurePursuit):
    """Pure pursuit for differential / skid-steered robots: ω = v · 2 sin α / l_ah (curvature of eq. 6.18)."""

    name = "unicycle_purepursuit"
    supports = frozenset({Kinematics.DIFFERENTIAL, Kinematics.SKID_STEER})
    steers_icr_axis = True

    def compute(self, obs: Observation, proj: Projection, segment: Path, dt: float) -> ControlOutput:
        alpha, l_ah = self._bearing(obs, proj, segment, self._lookahead(obs))
        v = self._speed(obs, proj, segment)
        omega = abs(v) * 2.0 * math.sin(alpha) / l_ah
        w_max = self.robot.limits.max_yaw_rate_rps
        omega = max(-w_max, min(w_max, omega))
        return ControlOutput(VelocityCommand(v, omega), debug={"alpha": alpha})
