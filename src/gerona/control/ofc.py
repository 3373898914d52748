"""OFC, the Object Following Controller (thesis §6.4.5; Olmedo et al. 2014, Leigh et al. 2015;
original-framework §4.14).

A reactive PID follower that ignores the path. With the tracked object M and the fixed goal G
(``goal_x``, ``goal_y``) = (2, 0) m in the robot frame, the difference vector r = M − G is driven to zero
by two independent PID controllers: the linear speed from the magnitude |r|, the yaw rate from its
angle θ_r = atan2(r_y, r_x):

    v = PID_lin(e_lin),  ω = PID_ang(e_ang),  PID(e) = k_p e + k_i ∫e dt + k_d ė

with the original's discrete form (integral += e·T_a, derivative (e − e_prev)/T_a, T_a = max(1e-3, dt),
derivative 0 in the first cycle), v clamped to [0, v_n] (v_n the controller's desired speed: the top
following speed) and ω to ±``max_angular_velocity``. Registered as ``ofc`` (family ``ofc``) for
differential and skid-steered robots (``VelocityCommand``) and omni robots (``OmniCommand(v, 0, ω)``:
the same unicycle motion); it never reverses.

Choices, where the thesis / original would not follow a person safely (each behind a parameter; all
three False/0 give the original's law):

- ``signed_error`` (default True): e_lin = |r| if r_x ≥ 0 else −|r|, and e_ang = atan2(r_y, |r_x|). With
  the thesis's |r| a person *closer* than the goal is a positive error, so the robot drives on into
  them, and θ_r ≈ ±π spins it round; signed, it stops (v ≥ 0) and turns towards the side the person is
  on. The two forms agree while the person is farther than the goal.
- ``feedforward`` (default True): v = v_M + PID_lin, with v_M the person's velocity along the robot's
  heading (``Observation.target_velocity``, or a filtered difference of target positions). A pure PI
  on the distance carries the person's speed in its integral (v = k_i ∫e); when the person stops, that
  integral keeps the robot going: after an abrupt stop from 2 m/s (Summit XL, default gains) it ends
  0.37 m from the person. With the feed-forward the integral only trims, and the robot stops about its
  braking distance short of the goal (1.23 m from the person in the same run; 1.85 m after a 1 m/s²
  stop from 1 m/s on the differential robot).
- ``anti_windup`` (default True): the integral is not updated while the output is saturated in the
  direction of the error (conditional integration).
- ``still_speed_mps`` (default 0 = off; original 1e-3): below this person speed the command is zero
  and the PIDs are reset. The original returns REACHED_GOAL there (also at start-up); we return OKAY
  with a stop and the reason "target not moving": a person who stops has not ended the task (our
  controllers report only the end of their path, ``END_OF_PATH``, never a goal).

A lost target (``obs.target`` None) gives OKAY, a stop and the reason "target lost"; the PIDs reset.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from gerona.control.base import Controller, ControlOutput
from gerona.control.registry import register
from gerona.core import ControlStatus
from gerona.observation import Observation
from gerona.path import Path, Projection
from gerona.robots import Kinematics, OmniCommand, RobotModel, VelocityCommand
from gerona.tracking import FiniteDifferenceVelocity


@dataclass(frozen=True, slots=True)
class OFCParams:
    """Defaults are the original's (original-framework §4.14).

    - ``kp_lin`` (1/s), ``ki_lin`` (1/s²), ``kd_lin`` (–): PID on the distance error (1.0, 0.1, 0.1).
    - ``kp_ang`` (1/s), ``ki_ang`` (1/s²), ``kd_ang`` (–): PID on the angle error (1.0, 0.1, 0.1).
    - ``goal_x``, ``goal_y`` (m): the goal G in the robot frame (2.0, 0.0); goal_x > 0.
    - ``max_angular_velocity`` (rad/s): clamp on ω (0.5; also the robot's limit).
    - ``signed_error``, ``feedforward``, ``anti_windup``, ``still_speed_mps`` (m/s): module doc.
    - ``velocity_filter_s`` (s): time constant of the target velocity estimated from positions (0.2).
    - ``velocity_from_icr``: command the chosen (v, ω) through the robot's ICR model (eq. 4.2), as the
      DWA's option of the same name (a skid-steered base otherwise turns at a fraction of ω: ≈ 0.48 for
      the Summit XL on grass); off, as the original.
    """

    kp_lin: float = 1.0
    ki_lin: float = 0.1
    kd_lin: float = 0.1
    kp_ang: float = 1.0
    ki_ang: float = 0.1
    kd_ang: float = 0.1
    goal_x: float = 2.0
    goal_y: float = 0.0
    max_angular_velocity: float = 0.5
    signed_error: bool = True
    feedforward: bool = True
    anti_windup: bool = True
    still_speed_mps: float = 0.0
    velocity_filter_s: float = 0.2
    velocity_from_icr: bool = False

    def __post_init__(self) -> None:
        for name in (
            "kp_lin",
            "ki_lin",
            "kd_lin",
            "kp_ang",
            "ki_ang",
            "kd_ang",
            "still_speed_mps",
            "velocity_filter_s",
        ):
            v = getattr(self, name)
            if not v >= 0:
                raise ValueError(f"{name} must be >= 0, got {v}")
        if not self.goal_x > 0:
            raise ValueError(f"goal_x must be > 0 m (the goal lies ahead of the robot), got {self.goal_x}")
        if not self.max_angular_velocity > 0:
            raise ValueError(f"max_angular_velocity must be > 0 rad/s, got {self.max_angular_velocity}")


class PID:
    """The original's discrete PID (original-framework §4.14) with optional conditional-integration
    anti-windup."""

    __slots__ = ("integral", "kd", "ki", "kp", "prev")

    def __init__(self, kp: float, ki: float, kd: float) -> None:
        self.kp, self.ki, self.kd = kp, ki, kd
        self.reset()

    def reset(self) -> None:
        self.integral = 0.0
        self.prev: float | None = None

    def step(
        self, e: float, ta: float, lo: float, hi: float, *, bias: float = 0.0, anti_windup: bool
    ) -> float:
        """bias + k_p e + k_i ∫e + k_d ė, clamped to [lo, hi]; ``ta`` the cycle time (s)."""
        d = 0.0 if self.prev is None else (e - self.prev) / ta
        self.prev = e
        i_new = self.integral + e * ta
        out = bias + self.kp * e + self.ki * i_new + self.kd * d
        if out > hi:
            out = hi
            if not (anti_windup and e > 0.0):
                self.integral = i_new
        elif out < lo:
            out = lo
            if not (anti_windup and e < 0.0):
                self.integral = i_new
        else:
            self.integral = i_new
        return out


def ofc_errors(mx: float, my: float, gx: float, gy: float, *, signed: bool) -> tuple[float, float]:
    """(e_lin m, e_ang rad) of the difference vector r = M − G (robot frame; module doc)."""
    rx, ry = mx - gx, my - gy
    dist = math.hypot(rx, ry)
    if not signed:
        return dist, math.atan2(ry, rx)
    return (dist if rx >= 0.0 else -dist), math.atan2(ry, abs(rx))


@register
class OFC(Controller[OFCParams]):
    """The object-following PID controller (module doc)."""

    name = "ofc"
    family = "ofc"
    supports = frozenset({Kinematics.DIFFERENTIAL, Kinematics.SKID_STEER, Kinematics.OMNI})
    supports_reverse = False
    target_tracking = True
    gap_param = "goal_x"
    uses_local_planner = False
    Params = OFCParams

    def __init__(self, robot: RobotModel, params: Any | None = None, *, speed_law: Any | None = None) -> None:
        super().__init__(robot, params, speed_law=speed_law)
        p: OFCParams = self.params
        self._lin = PID(p.kp_lin, p.ki_lin, p.kd_lin)
        self._ang = PID(p.kp_ang, p.ki_ang, p.kd_ang)
        self._vel = FiniteDifferenceVelocity(p.velocity_filter_s)
        self._w_max = min(p.max_angular_velocity, robot.limits.max_yaw_rate_rps)
        self._omni = robot.kinematics is Kinematics.OMNI
        icr = robot.icr
        use = p.velocity_from_icr and not self._omni and icr is not None and icr != robot.nominal_icr
        self._icr = icr if use else None

    def _reset_state(self) -> None:
        self._lin.reset()
        self._ang.reset()

    def reset(self) -> None:
        self._reset_state()
        self._vel.reset()
        super().reset()

    def _command(self, v: float, omega: float) -> Any:
        if self._omni:
            return OmniCommand(v, 0.0, omega)
        if self._icr is not None:  # the tread speeds of eq. (4.2), as the base's nominal model reads them
            vl, vr = self._icr.track_speeds(v, omega)
            return VelocityCommand(0.5 * (vl + vr), (vr - vl) / (2.0 * self.robot.half_track_m))
        return VelocityCommand(v, omega)

    def compute(self, obs: Observation, proj: Projection, segment: Path, dt: float) -> ControlOutput:
        p: OFCParams = self.params
        target = obs.target
        if target is None:
            self._reset_state()
            self._vel.reset()
            return ControlOutput(self._stop, ControlStatus.OKAY, "target lost")
        pose = obs.pose
        mx, my = pose.to_local(target.x, target.y)
        if obs.target_velocity is not None:
            tvx, tvy = obs.target_velocity
        else:
            tvx, tvy = self._vel.update(obs.t, target.x, target.y)
        if p.still_speed_mps > 0.0 and math.hypot(tvx, tvy) < p.still_speed_mps:
            self._reset_state()
            return ControlOutput(self._stop, ControlStatus.OKAY, "target not moving")
        e_lin, e_ang = ofc_errors(mx, my, p.goal_x, p.goal_y, signed=p.signed_error)
        ta = dt if dt > 1e-3 else 1e-3
        v_ff = tvx * math.cos(pose.yaw) + tvy * math.sin(pose.yaw) if p.feedforward else 0.0
        v_top = min(self.desired_speed_mps, self.robot.limits.max_speed_mps)
        v = self._lin.step(e_lin, ta, 0.0, v_top, bias=v_ff, anti_windup=p.anti_windup)
        w = self._ang.step(e_ang, ta, -self._w_max, self._w_max, anti_windup=p.anti_windup)
        return ControlOutput(
            self._command(v, w),
            debug={"e_lin": e_lin, "e_ang": e_ang, "v_ff": v_ff, "m_x": mx, "m_y": my},
        )
