"""Person following with HBZ: ``kinematic_hbz_tt`` (thesis §5.4.1, eqs. 5.3–5.4; original-framework §4.11).

The lateral law is the kinematic HBZ law of :mod:`gerona.control.hbz` (eq. 4.15 with the controller's
virtual point s), following the path from the robot to the person that the caller replans as the person
moves. The *speed* comes from the person-following law:

    e_p = Δs − l,  Δs = s_p − s                                            (5.3)
    v_x = (v_p − x_ICR ω sin θ_e − k_1 x_e − l̇ + k_e e_p) / cos θ_e        (5.4)

s_p is the person's projection onto the path (arc length; beyond the path's end or before its start it
is extended along the end tangents, so a person who walked past the end of a path planned 0.5 s ago
still counts), s the virtual point's arc length, l the desired curvilinear gap (``des_dist``, 2 m),
v_p the person's speed along the path (``Observation.target_velocity`` projected onto the path tangent
at s_p, or, when that is None, a low-passed finite difference of successive target positions), k_1 the
γ of (4.15) and k_e the original's ``k_l``. With (5.4) the gap error obeys ė_p = −k_e e_p. ω is the
measured yaw rate (as the original), l is constant (l̇ = 0). The obstacle factor (5.2) is applied by the
caller (`gerona.navigation.Follower`), not here.

Combination with (4.33) — the NOTE on (5.4), equations §4. The thesis sets V_m := v_x and passes it through
(4.33). In the small-error branch (4.33) returns α V_m/(1 + |y c|) < V_m, so the robot lags: on a
straight path the steady gap error is e_p = v_p(1/α − 1)/k_e (0.22 m at 2 m/s with the grass set,
α_l = 0.9). We implement its REC: v = min(v_x of (5.4), v of (4.33) with V_m = the hardware
maximum). This keeps (5.4)'s exact tracking whenever it is feasible and never exceeds the scheme's
saturation-aware speed (the large-error branch while the robot is off the path, the outer-tread limit
on curves). ``chain_433=True`` is the thesis's chaining (V_m := v_x through 4.33).

Guards and limits:

- cos θ_e is floored at cos θ_max (``theta_e_max``, equations §7.4), v_x is clamped to [0, v_n] (v_n the
  controller's desired speed: the top following speed, as the original's min(v_d, v_n)); while
  |θ_e| ≥ θ_max or cos u < c_min the (4.33) cap takes its slow large-error branch (equations §7.4).
- Never closer than l − ``margin_m``: v = 0 while Δs or the straight-line distance to the person is at
  most l − margin (the robot can only stop, it does not back off). When the person stops, (5.4) brings
  the robot to rest l behind (v_x = k_e e_p → 0); for an abrupt stop the gap shrinks by the robot's
  braking distance v²/(2a), so l must exceed it plus the margin at the following speed.
- A lost target (``obs.target`` None) is not an error: the controller returns status OKAY with a stop
  command and the reason "target lost"; the robot brakes, the virtual point keeps pace with it (ṡ of
  (4.15) with the measured speed), and following resumes when the target returns.
- Replanning: ``set_path`` may be called every cycle. It keeps s continuous: the virtual point's world
  position on the old path is re-projected onto the new one (a windowed climb from the new start, a
  few µs), and the turn-around hysteresis state is kept; the person's projector is rebuilt for the new
  path's last segment. Nothing else is recomputed (the path's sample lists are built on the first step).
- The exponential factor (3.10) is off by default (``exp_speed=False``: the thesis restrains (5.4)
  only by (5.2)); the original multiplies by it, whose goal term K_g/d_g always slows the robot on a
  path that ends at the person.

Differences from the original (original-framework §4.11): the thesis's Δs = s_p − s on the followed path
instead of the remaining length of a separately kept global path; v_p from the tracker (or a filtered
difference of positions) instead of a ring of speed samples capped at v_n; no switch of the gap to
1.0 m when the target stands still for 3 s (it would contradict "never closer than l − margin"); one
parameter namespace (the original's lateral law reads ``kinematic_hbz``'s).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from gerona.control.base import ControlOutput
from gerona.control.hbz import HBZParams, _HBZBase
from gerona.control.registry import register
from gerona.core import ControlStatus
from gerona.geometry import Pose2D
from gerona.observation import Observation
from gerona.path import Path, PathSequence, Projection, Projector
from gerona.robots import RobotModel
from gerona.tracking import FiniteDifferenceVelocity


@dataclass(frozen=True, slots=True)
class HBZTTParams(HBZParams):
    """The kinematic HBZ parameters (:class:`~gerona.control.hbz.HBZParams`) and the person-following law:

    - ``des_dist`` (l, m): desired curvilinear gap to the person (original 2.0).
    - ``k_l`` (k_e of eq. 5.4, 1/s): gain on the gap error (original 1.0).
    - ``margin_m`` (m): never closer than l − margin (0.5); 0 ≤ margin < l.
    - ``theta_e_max`` (θ_max, rad, in (0, π/2)): cos θ_e floor of (5.4) and the large-heading branch
      (equations §7.4: ≈ 1.3).
    - ``chain_433``: the thesis's V_m := v_x through (4.33) (lags, see the module doc); False = REC min().
    - ``v_max`` (V_m of the REC cap, m/s): None = the robot's track-speed limit.
    - ``velocity_filter_s`` (s): low-pass time constant of the target velocity estimated from positions
      when ``Observation.target_velocity`` is None (0.2).
    - ``exp_speed``: multiply by the exponential factor (3.10) as the original; default False (thesis).
    """

    exp_speed: bool = False
    des_dist: float = 2.0
    k_l: float = 1.0
    margin_m: float = 0.5
    theta_e_max: float = 1.3
    chain_433: bool = False
    v_max: float | None = None
    velocity_filter_s: float = 0.2

    def __post_init__(self) -> None:
        HBZParams.__post_init__(self)  # zero-argument super() does not work in a slotted dataclass
        if not self.des_dist > 0:
            raise ValueError(f"des_dist must be > 0 m, got {self.des_dist}")
        if not self.k_l > 0:
            raise ValueError(f"k_l must be > 0 1/s, got {self.k_l}")
        if not 0.0 <= self.margin_m < self.des_dist:
            raise ValueError(f"margin_m must be in [0, des_dist = {self.des_dist}) m, got {self.margin_m}")
        if not 0.0 < self.theta_e_max < math.pi / 2.0:
            raise ValueError(f"theta_e_max must be in (0, pi/2) rad, got {self.theta_e_max}")
        if self.v_max is not None and not self.v_max > 0:
            raise ValueError(f"v_max must be > 0 m/s or None, got {self.v_max}")
        if not self.velocity_filter_s >= 0:
            raise ValueError(f"velocity_filter_s must be >= 0 s, got {self.velocity_filter_s}")


def person_following_speed(
    *,
    v_p: float,
    e_p: float,
    x_e: float,
    theta_e: float,
    omega: float,
    x_icr: float,
    gamma: float,
    k_e: float,
    l_dot: float = 0.0,
    cos_floor: float = math.cos(1.3),
) -> float:
    """Eq. (5.4): v_x = (v_p − x_ICR ω sin θ_e − k_1 x_e − l̇ + k_e e_p)/cos θ_e (m/s, unclamped), with cos θ_e
    floored at ``cos_floor`` (equations §7.4). ``gamma`` is k_1 ≡ γ of (4.15)."""
    num = v_p - x_icr * omega * math.sin(theta_e) - gamma * x_e - l_dot + k_e * e_p
    return num / max(math.cos(theta_e), cos_floor)


def _arc_position(proj: Projection, length: float, x: float, y: float) -> float:
    """Arc length of a point's projection, extended along the end tangents beyond either end (m)."""
    s = proj.s
    if proj.at_end or s <= 0.0:
        th = proj.theta_t
        along = (x - proj.x) * math.cos(th) + (y - proj.y) * math.sin(th)
        if s <= 0.0 and along < 0.0:
            return along
        if s >= length and along > 0.0:
            return length + along
    return s


@register
class KinematicHBZTT(_HBZBase):
    """HBZ path following with the person-following speed law (5.3)–(5.4) (module doc)."""

    name = "kinematic_hbz_tt"
    family = "hbz_tt"
    target_tracking = True
    gap_param = "des_dist"
    uses_local_planner = True
    Params = HBZTTParams
    params: HBZTTParams

    def __init__(self, robot: RobotModel, params: Any | None = None, *, speed_law: Any | None = None) -> None:
        super().__init__(robot, params, speed_law=speed_law)
        p: HBZTTParams = self.params
        self._vel = FiniteDifferenceVelocity(p.velocity_filter_s)
        self._target_proj: Projector | None = None
        self._cos_floor = math.cos(p.theta_e_max)
        self._l_min = p.des_dist - p.margin_m
        lim = robot.limits
        self._v_cap = lim.max_track_speed_mps if p.v_max is None else p.v_max

    def set_path(self, path: PathSequence) -> None:
        """Follow ``path`` (e.g. replanned to the person); the virtual point is re-projected onto it."""
        carry = None
        seg = self._segment
        if seg is not None and self._s is not None and not self.done:  # at the path's end: start afresh
            x, y, _, _ = seg.point_at(self._s)
            carry = (x, y, self._turn_hold)
        super().set_path(path)
        self._target_proj = Projector(path[len(path) - 1])
        if carry is not None:
            self._s = Projector(path[0]).update(carry[0], carry[1]).s
            self._turn_hold = carry[2]

    def reset(self) -> None:
        self._s = None  # a reset forgets the virtual point instead of re-projecting it
        self._vel.reset()
        super().reset()

    def _target_motion(self, obs: Observation, target: Pose2D, segment: Path) -> tuple[float, float, float]:
        """(Δs m, v_p m/s, straight-line distance m) of the person (eq. 5.3)."""
        tp = self._target_proj
        assert tp is not None and self._s is not None
        last = tp.path
        proj_t = tp.update(target.x, target.y)
        s_p = _arc_position(proj_t, last.length, target.x, target.y)
        # Δs over the whole sequence: to the active segment's end, the segments after it, back from the end
        delta_s = (segment.length - self._s) + self._remaining_after - (last.length - s_p)
        if obs.target_velocity is not None:
            vx, vy = obs.target_velocity
        else:
            vx, vy = self._vel.update(obs.t, target.x, target.y)
        th = proj_t.theta_t
        v_p = vx * math.cos(th) + vy * math.sin(th)
        pose = obs.pose
        return delta_s, v_p, math.hypot(target.x - pose.x, target.y - pose.y)

    def compute(self, obs: Observation, proj: Projection, segment: Path, dt: float) -> ControlOutput:
        p: HBZTTParams = self.params
        target = obs.target
        if target is None:
            x_e, _, theta_e, _, _, icr = self._errors(obs, proj, segment)
            self._vel.reset()
            # the virtual point keeps pace with the braking robot, so following resumes without a jump
            v_m = obs.twist.vx if segment.forward else -obs.twist.vx
            s_dot = v_m * math.cos(theta_e) + icr.x_icr * obs.twist.omega * math.sin(theta_e) + p.gamma * x_e
            self._advance(max(0.0, s_dot), dt, segment.length)
            return ControlOutput(self._stop, ControlStatus.OKAY, "target lost")
        t = self._terms(obs, proj, segment)
        x_e, _, theta_e, c, _, icr, _, _, u, _, lyap = t
        delta_s, v_p, dist = self._target_motion(obs, target, segment)
        e_p = delta_s - p.des_dist  # eq. (5.3)
        v_54 = person_following_speed(
            v_p=v_p,
            e_p=e_p,
            x_e=x_e,
            theta_e=theta_e,
            omega=obs.twist.omega,
            x_icr=icr.x_icr,
            gamma=p.gamma,
            k_e=p.k_l,
            cos_floor=self._cos_floor,
        )
        v_top = self.desired_speed_mps
        v_54 = 0.0 if not v_54 > 0.0 else (v_top if v_54 > v_top else v_54)  # also maps NaN to 0
        too_close = delta_s <= self._l_min or dist <= self._l_min
        slow = abs(theta_e) >= p.theta_e_max  # (4.33)'s large-error branch (equations §7.4)
        if too_close:
            v = 0.0
        elif p.chain_433:  # the thesis: V_m := v_x through (4.33)
            v = self._scheme_speed(obs, proj, segment, v_54, lyap, c, icr, u, slow)
        else:  # REC: (5.4), at most the scheme's saturation-aware speed with V_m = the hardware maximum
            v = self._scheme_speed(obs, proj, segment, self._v_cap, lyap, c, icr, u, slow, v_54)
        cmd, debug = self._steer(obs, segment, dt, t, v)
        debug.update(e_p=e_p, delta_s=delta_s, v_p=v_p, v_54=v_54, distance=dist)
        return ControlOutput(cmd, reason="too close to the target" if too_close else "", debug=debug)
