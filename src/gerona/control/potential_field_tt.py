"""Person following with the potential field method: ``potential_field_tt`` (thesis §5.5, eqs. 5.5–5.6;
original-framework §4.16).

The attractor q_goal of eq. (5.5) is the tracked person (``Observation.target``, world frame), not a point
on the path; the obstacle cloud (robot frame, the person's own points removed by the caller) repels as in
the path follower (:mod:`gerona.control.potential_field`: F = F_att + F_rep, eq. 5.6, steered along F with
the same per-kinematics laws). The path the caller replans to the person is only bookkeeping here.

Speed (:class:`TargetFollowing`, shared with :mod:`gerona.control.dwa_tt`): the robot keeps
``des_dist_m`` (l, 2 m as HBZ-TT's ``des_dist``) behind the person. With d the straight-line distance
robot → person, e = d − l, u the unit vector along the line of sight and v_T the person's velocity
(``Observation.target_velocity``, else a low-passed difference of successive positions,
`gerona.tracking.FiniteDifferenceVelocity`, as OFC and HBZ-TT):

    v = clamp((1 + ĉ) v_T·u + k_d e, 0, v_n),     dĉ/dt = k_a e v_T·u

the person's speed along the line of sight fed forward plus a proportional term on the distance error.
Driving along u with a base that realises α·v of the command, ė = −α k_d e − α (ĉ − ĉ*) v_T·u with
ĉ* = 1/α − 1, and V = e²/2 + α (ĉ − ĉ*)²/(2 k_a) has V̇ = −α k_d e² ≤ 0: the adapted gain ĉ learns the
tracks' slip (α ≈ 0.9 on grass: without it the Summit XL lags 0.25 m at 2.4 m/s, measured) and leaves no
bias when the person stops (v_T·u = 0; a PI on e keeps its integral: measured with k_i = 0.2/s², the Summit
XL comes to rest 0.36 m short of l after a 1 m/s² stop, 0.24 m here, the rest being the lag of the
velocity estimate and of the actuators). ĉ is only adapted
while |e| < ``margin_m`` and the speed is not clamped (start-up transients are the proportional term's),
and kept in [−0.5, 1]. v_n is the controller's desired speed (the top following speed); v ≥ 0, the robot
never backs off. At d ≤ l − ``margin_m`` the command is a stop with the reason "too close to the target"
(status OKAY: the person coming close is no fault). For an abrupt stop of the person the gap shrinks by
the robot's braking distance, so l must exceed it plus the margin at the following speed (as HBZ-TT).

A lost target (``obs.target`` None) gives status OKAY, a stop and the reason "target lost".

Choices:

- The original's potential_field_TT (original-framework §4.16) puts the attractor on the path sample 2 m
  before the path's end and stops (v_n := 0, until re-initialised) once the remaining length is within 0.1 m
  of 2 m: a bang-bang speed that does not re-start when the person walks on. The person as the attractor and
  the law above follow a moving person continuously.
- |F_att| is capped at k_att·``attractor_dist_m`` (a conic potential beyond that distance, Choset et al.
  2005 §4.1). In the path follower the attractor is always ``attractor_dist_m`` (1 m) away; the person
  is 1.5–10 m away, and the quadratic potential's pull, growing with the distance, then drowns the
  repulsion (measured, person 5.5 m ahead: uncapped, a 0.6 m box whose near edge is 0.1 m beside the
  line of sight stops the Ackermann and bi-steer robots in front of it; capped, every base but the wide
  Summit XL goes round). The direction of F_att, the person's bearing, is unchanged.
- The steering's arc (eq. 6.18) has the chord length |q_person − q|: with no obstacle a unicycle or a car
  drives the arc through the person (pure pursuit on the person).
- Omni robots translate along F at speed v (as the path follower) and turn to face the person
  (ω = k_ω·bearing, clamped to ``max_angular_velocity``): a person follower keeps its sensor on the
  person; the path follower's chord correction (−δ) is a path notion and is not applied.
- The exponential factor (3.10) is off by default (``exp_speed=False``, as HBZ-TT): its goal term K_g/d_g
  always slows the robot on a path that ends at the person; eq. (5.2)'s obstacle factor is applied by
  the caller (`gerona.navigation.Follower`).
- Obstacle safety (``stop_distance_m``): the method steers but never slows for obstacles, and at a local
  minimum (an obstacle square across the way: F_rep anti-parallel to F_att) it drives straight on. A
  cloud point in the corridor along the direction of motion — from the reference point to the
  footprint's front + ``stop_distance_m`` + the braking distance v²/(2·decel) + v·τ (τ the actuator time
  constant, v the measured speed), as wide as the footprint + 5 cm each side (omni: the footprint's
  circumscribed circle, along F) — stops the robot with status OBSTACLE and the reason "obstacle ahead".
  The robot then waits (the method cannot find the way round; a replanned path or a local planner
  must). None turns the guard off.

Not in reverse (``supports_reverse = False``): a person follower drives forward.

Limits: the gap is the straight line, and the robot heads for the person, so it cuts a corner the person
walks round: two points 2 m apart along a path with a 90° corner can be 1.41 m apart, and at jogging speed
the braking distance exceeds the margin (measured in the ``jogger_park_loop`` scenario: least gap 1.28 m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from gerona.control.base import ControlOutput
from gerona.control.potential_field import PotentialField, PotentialFieldParams
from gerona.control.registry import register
from gerona.core import ControlStatus
from gerona.observation import Observation
from gerona.path import Path, Projection
from gerona.robots import Kinematics, OmniCommand, RobotModel
from gerona.tracking import FiniteDifferenceVelocity

#: Lateral margin (m) of the stop corridor beyond the footprint's half width.
_CORRIDOR_SIDE_M = 0.05
#: Bounds of the adapted feed-forward gain correction ĉ (–).
_GAIN_MIN, _GAIN_MAX = -0.5, 1.0


def validate_following(p: Any) -> None:
    """Check the distance-keeping fields shared by the TT parameter classes (raise ValueError)."""
    if not p.des_dist_m > 0:
        raise ValueError(f"des_dist_m must be > 0 m, got {p.des_dist_m}")
    if not p.k_dist > 0:
        raise ValueError(f"k_dist must be > 0 1/s, got {p.k_dist}")
    if not p.k_adapt >= 0:
        raise ValueError(f"k_adapt must be >= 0 1/m², got {p.k_adapt}")
    if not 0.0 <= p.margin_m < p.des_dist_m:
        raise ValueError(f"margin_m must be in [0, des_dist_m = {p.des_dist_m}) m, got {p.margin_m}")
    if not p.velocity_filter_s >= 0:
        raise ValueError(f"velocity_filter_s must be >= 0 s, got {p.velocity_filter_s}")


@dataclass(frozen=True, slots=True)
class PotentialFieldTTParams(PotentialFieldParams):
    """The potential field parameters (:class:`~gerona.control.potential_field.PotentialFieldParams`) and the
    person-following law:

    - ``des_dist_m`` (l, m, 2.0): desired distance to the person (HBZ-TT's ``des_dist``).
    - ``k_dist`` (k_d, 1/s, 1.0): gain on the distance error (HBZ-TT's ``k_l``).
    - ``margin_m`` (m, 0.5): never closer than l − margin (a stop); 0 ≤ margin < l.
    - ``velocity_filter_s`` (s, 0.2): low-pass time constant of the person's velocity estimated from
      positions when ``Observation.target_velocity`` is None.
    - ``exp_speed`` (False): multiply by the exponential factor (3.10) of the path.
    - ``stop_distance_m`` (m, 0.3): length of the stop corridor ahead of the footprint's front (module
      doc); None disables it.
    """

    des_dist_m: float = 2.0
    k_dist: float = 1.0
    k_adapt: float = 0.2
    margin_m: float = 0.5
    velocity_filter_s: float = 0.2
    exp_speed: bool = False
    stop_distance_m: float | None = 0.3

    def __post_init__(self) -> None:
        PotentialFieldParams.__post_init__(self)  # zero-argument super() fails in a slotted dataclass
        validate_following(self)
        if self.stop_distance_m is not None and not self.stop_distance_m > 0:
            raise ValueError(f"stop_distance_m must be > 0 m or None, got {self.stop_distance_m}")


class TargetState(NamedTuple):
    """The person seen from the robot: world position (m), velocity (m/s, world), robot-frame position (m),
    distance d (m) and the velocity's component along the line of sight robot → person (m/s)."""

    x: float
    y: float
    vx: float
    vy: float
    x_r: float
    y_r: float
    distance_m: float
    v_los_mps: float


class TargetFollowing:
    """Distance keeping behind the person: their state from an observation (position, velocity observed or
    estimated, line of sight) and the speed law with its adapted feed-forward gain (module doc)."""

    def __init__(self, p: Any) -> None:
        self.des_dist_m = p.des_dist_m
        self.k_dist = p.k_dist
        self.k_adapt = p.k_adapt
        self.l_min_m = p.des_dist_m - p.margin_m
        self.margin_m = p.margin_m
        self._vel = FiniteDifferenceVelocity(p.velocity_filter_s)
        #: ĉ, the feed-forward gain correction (–): v = (1 + ĉ) v_los + k_d e
        self.gain = 0.0

    def reset(self) -> None:
        self._vel.reset()
        self.gain = 0.0

    def speed(self, st: TargetState, v_top_mps: float, dt: float) -> float:
        """v = clamp((1 + ĉ) v_los + k_d e, 0, v_top) (m/s), e = d − l; then ĉ += k_a e v_los dt unless the
        speed is clamped (ĉ ∈ [−0.5, 1])."""
        e = st.distance_m - self.des_dist_m
        v_los = st.v_los_mps
        v = (1.0 + self.gain) * v_los + self.k_dist * e
        if not v > 0.0:  # also NaN
            return 0.0
        if v >= v_top_mps:
            return v_top_mps
        if 0.0 < dt < 1.0 and abs(e) < self.margin_m:
            c = self.gain + self.k_adapt * e * v_los * dt
            self.gain = _GAIN_MIN if c < _GAIN_MIN else (_GAIN_MAX if c > _GAIN_MAX else c)
        return v

    def measure(self, obs: Observation) -> TargetState | None:
        """The person's state, or None when the target is lost (the velocity estimate restarts)."""
        target = obs.target
        if target is None:
            self.reset()
            return None
        tx, ty = target.x, target.y
        tv = obs.target_velocity
        if tv is not None and math.isfinite(tv[0]) and math.isfinite(tv[1]):
            vx, vy = tv
        else:
            vx, vy = self._vel.update(obs.t, tx, ty)
        pose = obs.pose
        xr, yr = pose.to_local(tx, ty)
        d = math.hypot(xr, yr)
        if d > 1e-9:
            v_los = (vx * (tx - pose.x) + vy * (ty - pose.y)) / d
        else:  # on top of the robot: the line of sight is its heading
            v_los = vx * math.cos(pose.yaw) + vy * math.sin(pose.yaw)
        return TargetState(tx, ty, vx, vy, xr, yr, d, v_los)


def corridor_blocked(
    cloud: np.ndarray, x_front_m: float, half_width_m: float, length_m: float, *, course_rad: float = 0.0
) -> bool:
    """A cloud point (robot frame, m) in the corridor along ``course_rad`` (rad, robot frame; 0 = ahead):
    0 < along ≤ x_front + length and |across| ≤ half_width."""
    if not len(cloud):
        return False
    c, s = math.cos(course_rad), math.sin(course_rad)
    x, y = cloud[:, 0], cloud[:, 1]
    along = c * x + s * y
    across = -s * x + c * y
    return bool(np.any((along > 0.0) & (along <= x_front_m + length_m) & (np.abs(across) <= half_width_m)))


@register
class PotentialFieldTT(PotentialField):
    """The potential field with the person as the attractor and a distance-keeping speed (module doc)."""

    name = "potential_field_tt"
    family = "potential_field_tt"
    supports_reverse = False
    target_tracking = True
    gap_param = "des_dist_m"
    uses_local_planner = False
    Params = PotentialFieldTTParams
    params: PotentialFieldTTParams

    def __init__(self, robot: RobotModel, params: Any | None = None, *, speed_law: Any | None = None) -> None:
        super().__init__(robot, params, speed_law=speed_law)
        p: PotentialFieldTTParams = self.params
        self._following = TargetFollowing(p)
        self._is_omni = robot.kinematics is Kinematics.OMNI
        if self._is_omni:  # it moves in any direction: the circumscribed circle
            self._x_front = robot.footprint.radius
            self._half_width = robot.footprint.radius + _CORRIDOR_SIDE_M
        else:
            verts = robot.footprint.vertices
            self._x_front = float(np.max(verts[:, 0]))
            self._half_width = float(np.max(np.abs(verts[:, 1]))) + _CORRIDOR_SIDE_M
        #: |ω| clamp (rad/s) of the omni robot's rotation towards the person
        self._w_max_tt = min(p.max_angular_velocity, robot.limits.max_yaw_rate_rps)
        self._aim: tuple[float, float] = (0.0, 0.0)
        self._att_cap = p.k_att * p.attractor_dist_m
        lim = robot.limits
        self._decel = lim.decel_mps2
        self._tau = robot.actuator_time_constant_s
        self._v_factor = 0.0

    def reset(self) -> None:
        self._following.reset()
        super().reset()

    def stop_length(self, v_mps: float) -> float:
        """Length (m) of the stop corridor beyond the footprint's front at the measured speed ``v_mps``:
        ``stop_distance_m`` + the braking distance v²/(2·decel) + v·τ (τ the actuator time constant); 0
        without a corridor (``stop_distance_m`` None)."""
        if self.params.stop_distance_m is None:
            return 0.0
        v = v_mps if v_mps > 0.0 else 0.0
        brake = v * v / (2.0 * self._decel) if math.isfinite(self._decel) and self._decel > 0 else 0.0
        return self.params.stop_distance_m + brake + v * self._tau

    # -- the path follower's hooks, redirected to the person -------------------------------------------
    def attractor(self, proj: Projection, segment: Path) -> tuple[float, float]:
        """q_goal (m, world): the person (set by :meth:`compute` before the path follower's law runs)."""
        return self._aim

    def speed_factor(self, obs: Observation, proj: Projection, segment: Path) -> float:
        """v/v_n with v the distance-keeping speed of this cycle (the path follower multiplies v_n by it)."""
        return self._v_factor

    def forces(self, obs: Observation, gx: float, gy: float) -> tuple[float, float, float, float]:
        """F_att of eq. (5.5), its norm capped at k_att·``attractor_dist_m`` (module doc), and F_rep of
        eq. (5.6), in the world frame: (att_x, att_y, rep_x, rep_y)."""
        ax, ay, rx, ry = super().forces(obs, gx, gy)
        cap = self._att_cap
        n = math.hypot(ax, ay)
        if n > cap:
            ax, ay = ax * cap / n, ay * cap / n
        return ax, ay, rx, ry

    # -- the control step ------------------------------------------------------------------------------
    def compute(self, obs: Observation, proj: Projection, segment: Path, dt: float) -> ControlOutput:
        p: PotentialFieldTTParams = self.params
        st = self._following.measure(obs)
        if st is None:
            return ControlOutput(self._stop, ControlStatus.OKAY, "target lost")
        debug = {"distance": st.distance_m, "e_d": st.distance_m - p.des_dist_m, "v_los": st.v_los_mps}
        if st.distance_m <= self._following.l_min_m:
            debug["v"] = 0.0
            return ControlOutput(self._stop, ControlStatus.OKAY, "too close to the target", debug)
        self._aim = (st.x, st.y)
        course = 0.0  # direction of motion in the robot frame: ahead, or along F for an omni robot
        if self._is_omni:
            ax, ay, rx, ry = self.forces(obs, st.x, st.y)
            fx, fy = ax + rx, ay + ry
            course = math.atan2(fy, fx) - obs.pose.yaw if (fx != 0.0 or fy != 0.0) else 0.0
        if p.stop_distance_m is not None:
            length = self.stop_length(math.hypot(obs.twist.vx, obs.twist.vy))
            if corridor_blocked(obs.obstacles, self._x_front, self._half_width, length, course_rad=course):
                debug["v"] = 0.0
                return ControlOutput(self._stop, ControlStatus.OBSTACLE, "obstacle ahead", debug)
        v_n = self.desired_speed_mps
        v = self._following.speed(st, v_n, dt)
        if p.exp_speed:
            v *= super().speed_factor(obs, proj, segment)
        self._v_factor = v / v_n
        debug.update(v=v, gain=self._following.gain)
        if self._is_omni:
            # translate along F at speed v, turn to face the person
            e = math.atan2(st.y_r, st.x_r)
            w_max = self._w_max_tt
            omega = max(-w_max, min(w_max, p.k_omega * e))
            debug.update(course=course, e_theta=e)
            return ControlOutput(OmniCommand(v * math.cos(course), v * math.sin(course), omega), debug=debug)
        out = super().compute(obs, proj, segment, dt)
        return out._replace(debug={**out.debug, **debug})
