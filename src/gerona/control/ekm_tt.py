"""``ekm_TT``: the original's target-tracking law for differential drives (original-framework §4.19).

Not in the thesis, and despite its name it shares nothing with the EKM path law (:mod:`gerona.control.ekm`)
but the parameter namespace, whose values it does not read: it is a hard-coded point-following law. With
the target (x_t, y_t) in the robot frame and its bearing φ_t:

    x_e = x_t − d cos φ_t              (= (|T| − d) cos φ_t: the distance error seen along the robot's axis)
    ω   = tanh((1.5 + 50 φ_t²) φ_t)
    u   = 2 tanh((0.1 + 0.5 x_e²) x_e / 2)
    |u| < 0.001 ⇒ u = 0,  |ω| < 0.001 ⇒ ω = 0

with d = 1.8 m. The constants are parameters here (defaults = the original's). The cubic gain is weak near
the goal (0.05/s for small x_e), so the robot lags a moving target — about 1.25 m more than d at 1 m/s —
and creeps the last decimetres towards a target that stopped. It backs away from a target nearer than d.
Registered as ``ekm_tt`` (family ``ekm_tt``: the ``ekm`` family name keeps resolving to the path law),
differential drive only, its law never reports the original's REACHED_GOAL; a lost target gives OKAY,
a stop and the reason "target lost".

Choices, where the spec is fragile:

- The target is ``Observation.target`` every cycle (``target_source="observation"``, default), or the end
  of the followed path (``"path_end"``, the original's source). The original transforms the path end into
  the robot frame *once*, at ``setPath``, so its command is constant until the next path; we transform it
  every cycle.
- φ_t is the target's bearing, atan2(y_t, x_t). The original's φ_t = −atan2(y_t, x_t) turns a REP-103
  robot away from the target (original-framework §4.19: its target-frame convention is unknown).
- u and ω are clamped to the robot's limits (the original does not clamp).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from gerona.control.base import Controller, ControlOutput
from gerona.control.registry import register
from gerona.core import ControlStatus
from gerona.observation import Observation
from gerona.path import Path, Projection
from gerona.robots import Kinematics, VelocityCommand

_TARGET_SOURCES = ("observation", "path_end")


@dataclass(frozen=True, slots=True)
class EKMTTParams:
    """The original's hard-coded constants (original-framework §4.19).

    - ``dest_distance`` (d, m): desired distance to the target (1.8).
    - ``k_w0`` (1/s per rad), ``k_w2`` (1/s per rad³): ω = tanh((k_w0 + k_w2 φ²) φ) rad/s (1.5, 50; the
      tanh caps ω at 1 rad/s, as the original).
    - ``u_max`` (m/s), ``k_u0`` (1/s), ``k_u2`` (1/(m²s)): u = u_max tanh((k_u0 + k_u2 x_e²) x_e / u_max)
      (2.0, 0.1, 0.5).
    - ``deadband`` (m/s and rad/s): smaller |u|, |ω| are zeroed (0.001).
    - ``target_source``: "observation" or "path_end" (module doc).
    """

    dest_distance: float = 1.8
    k_w0: float = 1.5
    k_w2: float = 50.0
    u_max: float = 2.0
    k_u0: float = 0.1
    k_u2: float = 0.5
    deadband: float = 1e-3
    target_source: str = "observation"

    def __post_init__(self) -> None:
        for name in ("dest_distance", "k_w0", "u_max", "k_u0"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        for name in ("k_w2", "k_u2", "deadband"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        if self.target_source not in _TARGET_SOURCES:
            raise ValueError(f"target_source must be one of {_TARGET_SOURCES}, got {self.target_source!r}")


def ekm_tt_law(x_t: float, y_t: float, p: EKMTTParams) -> tuple[float, float]:
    """(u m/s, ω rad/s) for the target at (x_t, y_t) in the robot frame (original-framework §4.19, bearing
    sign fixed)."""
    phi = math.atan2(y_t, x_t)
    x_e = x_t - p.dest_distance * math.cos(phi)
    omega = math.tanh((p.k_w0 + p.k_w2 * phi * phi) * phi)
    u = p.u_max * math.tanh((p.k_u0 + p.k_u2 * x_e * x_e) * x_e / p.u_max)
    if abs(u) < p.deadband:
        u = 0.0
    if abs(omega) < p.deadband:
        omega = 0.0
    return u, omega


@register
class EKMTT(Controller[EKMTTParams]):
    """The original's ekm_TT point follower (module doc)."""

    name = "ekm_tt"
    family = "ekm_tt"
    supports = frozenset({Kinematics.DIFFERENTIAL})
    supports_reverse = False
    target_tracking = True
    gap_param = "dest_distance"
    uses_local_planner = False
    Params = EKMTTParams

    def compute(self, obs: Observation, proj: Projection, segment: Path, dt: float) -> ControlOutput:
        p: EKMTTParams = self.params
        pose = obs.pose
        if p.target_source == "observation":
            if obs.target is None:
                return ControlOutput(self._stop, ControlStatus.OKAY, "target lost")
            tx, ty = obs.target.x, obs.target.y
        else:
            seq = self.path
            assert seq is not None
            last = seq[len(seq) - 1]
            tx, ty = float(last.x[-1]), float(last.y[-1])
        x_t, y_t = pose.to_local(tx, ty)
        u, omega = ekm_tt_law(x_t, y_t, p)
        lim = self.robot.limits
        u = max(-lim.reverse_speed_mps, min(lim.max_speed_mps, u))
        omega = max(-lim.max_yaw_rate_rps, min(lim.max_yaw_rate_rps, omega))
        return ControlOutput(VelocityCommand(u, omega), debug={"x_t": x_t, "y_t": y_t})
