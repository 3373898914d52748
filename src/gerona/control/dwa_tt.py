"""Person following with the Dynamic Window Approach: ``dynamic_window_tt`` (thesis §5.6, eqs. 5.7–5.14).

The search of :mod:`gerona.control.dwa` (window, rollouts, clearance, admissibility, objective) is kept;
two of its inputs change:

- **The goal** of the heading term of eq. (5.14) is the tracked person (``Observation.target``), at the
  position predicted for the end of the horizon, q_p + v_T·T (v_T the person's velocity, T =
  ``horizon_s``): Δθ = wrap(bearing of that point from each rollout's predicted pose at T − ωT). The
  person's *current* position would lie behind the robot's predicted position of a fast rollout (at
  2 m/s and T = 1 s a rollout ends on a person 2 m ahead), where the bearing flips and the heading term
  rewards turning away.
- **The speed bound** of V_s (eq. 5.13): the path follower's v_n·ξ is replaced by the distance-keeping
  speed of :mod:`gerona.control.potential_field_tt` — v = clamp((1 + ĉ) v_T·u + k_d (d − l), 0, v_n), d
  the distance to the person, l = ``des_dist_m`` (2 m), the person's speed along the line of sight fed
  forward with an adapted gain ĉ (it learns the tracks' slip) — and the velocity term v_fact·v makes the
  DWA drive at the top of the window below it. Obstacles still constrain the search as in the path
  follower (V_a, and rollouts free over the horizon); with no admissible velocity it brakes at the
  window limit (status OBSTACLE).

Why the person and not the path: the caller replans the path to the person only every cycle or so and
it ends at the person; with the robot l behind, the path point l before the person (the other natural
goal) is the robot's own position, whose bearing is undefined, and a stale path lags a walking person.
The person is what the robot must face; the DWA's clearance term, not the goal, keeps it off the
obstacles (the person's own points are removed from the cloud by the caller). ``aim="path"`` keeps the
path follower's goal on the path (``target``/``lookahead_m`` of the parent's parameters) for a caller
whose planner routes round obstacles.

As in the potential field version: v ≥ 0 (it never backs off); at d ≤ l − ``margin_m`` a stop with
status OKAY and the reason "too close to the target"; a lost target gives OKAY, a stop and the reason
"target lost"; the exponential factor (3.10) is off by default (``exp_speed``). Replanning (``set_path``)
keeps the window centred on the last command instead of re-centring it on the measured velocity. Not in
reverse; differential and skid-steered robots as :class:`~gerona.control.dwa.DynamicWindow`.

Limits (the DWA's own, see :mod:`gerona.control.dwa`): it is myopic; a box square across the way whose
corners are out of the window's reach makes it brake in front of the box rather than swerve (measured:
the differential robot goes round a 0.6 m box, the Summit XL, with its 0.58 m collision radius, stops in
front of it). The path follower's ``max_ang_vel`` (0.5 rad/s) and ``lin_dec`` (0.5 m/s²) are kept: at a
jogger's 2.5 m/s they allow a 5 m turning radius at least and ask for 6.25 m of free arc, so in the
``jogger_park_loop`` scenario the robot slows at the first corner and loses the person (measured); raise
both for fast following. The straight-line gap dips at corners as in the potential field version.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from gerona.control.base import ControlOutput
from gerona.control.dwa import DynamicWindow, DynamicWindowParams
from gerona.control.potential_field_tt import TargetFollowing, validate_following
from gerona.control.registry import register
from gerona.core import ControlStatus
from gerona.observation import Observation
from gerona.path import Path, PathSequence, Projection
from gerona.robots import RobotModel

_AIMS = ("person", "path")


@dataclass(frozen=True, slots=True)
class DynamicWindowTTParams(DynamicWindowParams):
    """The DWA parameters (:class:`~gerona.control.dwa.DynamicWindowParams`) and the person following:

    - ``des_dist_m`` (l, m, 2.0): desired distance to the person (HBZ-TT's ``des_dist``).
    - ``k_dist`` (k_d, 1/s, 1.0): gain on the distance error (HBZ-TT's ``k_l``).
    - ``k_adapt`` (k_a, 1/m², 0.2): adaptation gain of the feed-forward correction ĉ (0 = off).
    - ``margin_m`` (m, 0.5): never closer than l − margin (a stop); 0 ≤ margin < l.
    - ``velocity_filter_s`` (s, 0.2): low-pass time constant of the person's velocity estimated from
      positions when ``Observation.target_velocity`` is None.
    - ``exp_speed`` (False): multiply the speed bound by the exponential factor (3.10) of the path.
    - ``aim``: ``"person"`` (default; the person predicted at T) or ``"path"`` (the path follower's goal).
    """

    des_dist_m: float = 2.0
    k_dist: float = 1.0
    k_adapt: float = 0.2
    margin_m: float = 0.5
    velocity_filter_s: float = 0.2
    exp_speed: bool = False
    aim: str = "person"

    def __post_init__(self) -> None:
        DynamicWindowParams.__post_init__(self)  # zero-argument super() fails in a slotted dataclass
        validate_following(self)
        if self.aim not in _AIMS:
            raise ValueError(f"aim must be one of {_AIMS}, got {self.aim!r}")


@register
class DynamicWindowTT(DynamicWindow):
    """The DWA with the person as the goal and a distance-keeping speed bound (module doc)."""

    name = "dynamic_window_tt"
    family = "dwa_tt"
    supports_reverse = False
    target_tracking = True
    gap_param = "des_dist_m"
    uses_local_planner = False
    Params = DynamicWindowTTParams
    params: DynamicWindowTTParams

    def __init__(self, robot: RobotModel, params: Any | None = None, *, speed_law: Any | None = None) -> None:
        super().__init__(robot, params, speed_law=speed_law)
        self._following = TargetFollowing(self.params)
        self._aim_r = (0.0, 0.0)  # the goal in the robot frame (m)
        self._v_factor = 0.0

    def set_path(self, path: PathSequence) -> None:
        """Follow ``path`` (replanned to the person); the window stays centred on the last command."""
        last = self._v_cmd, self._w_cmd
        super().set_path(path)
        self._v_cmd, self._w_cmd = last

    def reset(self) -> None:
        self._following.reset()
        self._v_cmd, self._w_cmd = None, 0.0
        super().reset()

    # -- the path follower's hooks, redirected to the person -------------------------------------------
    def speed_factor(self, obs: Observation, proj: Projection, segment: Path) -> float:
        """v/v_n with v the distance-keeping speed of this cycle (the DWA bounds V_s by v_n times it)."""
        return self._v_factor

    def _targets(
        self, obs: Observation, proj: Projection, segment: Path, v: np.ndarray, fwd: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        """The heading term's goal in the robot frame: the person predicted at T (or the path's goal)."""
        if self.params.aim == "path":
            return super()._targets(obs, proj, segment, v, fwd)
        return np.array([self._aim_r[0]]), np.array([self._aim_r[1]])

    # -- the control step ------------------------------------------------------------------------------
    def _halt(self, status: ControlStatus, reason: str, debug: dict[str, float]) -> ControlOutput:
        self._v_cmd, self._w_cmd = 0.0, 0.0  # the next window starts from the stop just commanded
        self.last_choice = None
        return ControlOutput(self._stop, status, reason, debug)

    def compute(self, obs: Observation, proj: Projection, segment: Path, dt: float) -> ControlOutput:
        p: DynamicWindowTTParams = self.params
        st = self._following.measure(obs)
        if st is None:
            return self._halt(ControlStatus.OKAY, "target lost", {})
        debug = {"distance": st.distance_m, "e_d": st.distance_m - p.des_dist_m, "v_los": st.v_los_mps}
        if st.distance_m <= self._following.l_min_m:
            return self._halt(ControlStatus.OKAY, "too close to the target", {**debug, "v_follow": 0.0})
        v_n = self.desired_speed_mps
        v = self._following.speed(st, v_n, dt)
        if p.exp_speed:
            v *= super().speed_factor(obs, proj, segment)
        self._v_factor = v / v_n
        t_h = p.horizon_s
        self._aim_r = obs.pose.to_local(st.x + st.vx * t_h, st.y + st.vy * t_h)
        out = super().compute(obs, proj, segment, dt)
        debug.update(v_follow=v, gain=self._following.gain)
        return out._replace(debug={**out.debug, **debug})
