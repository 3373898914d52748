"""Give way: step out of the swath of a person walking at the robot.

A person who walks or runs *at* the robot — the followed person coming back towards it (a turn, a loop
that brings them round to where the robot waits), or a pedestrian walking head-on along its path — is not
stopped for by braking: the robot is already standing, and a person who does not step aside walks into it.
The person is removed from the cloud the collision box checks (`gerona.following.system`, step 2), so
nothing else reacts to them. :func:`give_way_goal` finds the case and the way out (robot frame, m, s):

1. **The swath.** The person at p with velocity u (constant velocity, as the trackers predict) sweeps the
   band of half width r + ``margin_m`` around the line p + u·τ. The robot is *in the way* when it walks
   towards the robot (closing speed −p·u/|p| ≥ ``min_closing_mps``), the closest approach of its centre
   to the robot's reference point comes within ``horizon_s`` (τ* = −p·u/|u|²), and the footprint reaches
   into the band (a footprint vertex nearer the line than r + ``margin_m``, or vertices on both sides).
2. **The way out.** The shortest move that leaves the band: perpendicular to u, to the side of the line
   the reference point is on (the left of u when on it), by the band's half width plus the footprint's
   extent towards the line. The goal is that displacement (robot frame).
:func:`give_way_command` drives to the goal: an omnidirectional robot straight there, a differential or
skid-steered one forward or backward, whichever is nearer its heading, turning towards it (ω = k·e, at
most ``max_yaw_rate_rps``) and slowing its speed by cos e. Steered robots (Ackermann, bi-steer) cannot
step sideways: they hold (and a person who walks into them is a collision the figures count).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gerona.errors import ConfigError
from gerona.robots import Command, Kinematics, RobotModel
from gerona.robots.kinematics import OmniCommand, VelocityCommand

__all__ = ["GiveWayParams", "give_way_command", "give_way_goal", "out_of_track"]


@dataclass(frozen=True)
class GiveWayParams:
    """Settings of giving way (`gerona.following.give_way` module doc).

    - ``enabled``: give way (off by default: measured on
      ``jogger_park_pedestrians`` with it on, HBZ-TT lost the jogger for 67.5 s on seed 2 and PFM-TT for
      127 s on seed 1, `docs/vehicle-model.md`).
    - ``person_radius_m`` (m): r, the person's radius (0.3).
    - ``margin_m`` (m): the clearance kept beyond the person's radius (0.3).
    - ``min_closing_mps`` (m/s): slower approaches are not a person walking at the robot (0.5).
    - ``horizon_s`` (s): the closest approach must come within this time (4.0).
    - ``speed_mps`` (m/s): the speed of the step aside (1.0).
    - ``yaw_gain`` (1/s): k of the turn towards the goal (2.0).
    - ``max_yaw_rate_rps`` (rad/s): the turn's bound (1.5).
    """

    enabled: bool = False
    person_radius_m: float = 0.3
    margin_m: float = 0.3
    min_closing_mps: float = 0.5
    horizon_s: float = 4.0
    speed_mps: float = 1.0
    yaw_gain: float = 2.0
    max_yaw_rate_rps: float = 1.5

    def __post_init__(self) -> None:
        if not isinstance(self.enabled, bool):
            raise ConfigError(f"following.give_way.enabled must be true or false, got {self.enabled!r}")
        for name in ("person_radius_m", "min_closing_mps", "horizon_s", "speed_mps", "yaw_gain",
                     "max_yaw_rate_rps", "margin_m"):  # fmt: skip
            v = getattr(self, name)
            number = isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
            if not (number and (v >= 0 if name == "margin_m" else v > 0)):
                raise ConfigError(f"following.give_way.{name} must be a positive number, got {v!r}")


def give_way_goal(
    robot: RobotModel,
    person_xy: tuple[float, float],
    person_velocity: tuple[float, float],
    params: GiveWayParams,
) -> tuple[float, float] | None:
    """The displacement (robot frame, m) that takes the footprint out of the swath of the person at
    ``person_xy`` walking at ``person_velocity`` (robot frame), or None when the robot is not in their way
    (module doc, 1.–2.)."""
    px, py = person_xy
    ux, uy = person_velocity
    dist = math.hypot(px, py)
    speed2 = ux * ux + uy * uy
    if dist < 1e-9 or speed2 < 1e-12:
        return None
    if -(px * ux + py * uy) / dist < params.min_closing_mps:
        return None
    tau = -(px * ux + py * uy) / speed2
    if not 0.0 < tau <= params.horizon_s:
        return None
    return out_of_track(robot, person_xy, person_velocity, params)


def out_of_track(
    robot: RobotModel,
    point_xy: tuple[float, float],
    direction: tuple[float, float],
    params: GiveWayParams,
) -> tuple[float, float] | None:
    """The displacement (robot frame, m) that takes the footprint out of the band of half width r +
    ``margin_m`` around the line through ``point_xy`` along ``direction`` (robot frame), None when it is
    outside already (module doc, 2.)."""
    px, py = point_xy
    ux, uy = direction
    speed = math.hypot(ux, uy)
    if speed < 1e-9:
        return None
    nx, ny = -uy / speed, ux / speed  # the left of the person's heading
    side = -(px * nx + py * ny)  # the reference point's signed offset from the person's line
    if abs(side) > 1e-9 and side < 0.0:
        nx, ny, side = -nx, -ny, -side
    band = params.person_radius_m + params.margin_m
    verts = robot.footprint.vertices
    offsets = (verts[:, 0] - px) * nx + (verts[:, 1] - py) * ny  # each vertex's offset, robot's side > 0
    nearest = float(np.min(offsets))
    if nearest >= band:
        return None
    shift = band - nearest
    return shift * nx, shift * ny


def give_way_command(
    robot: RobotModel, goal_xy: tuple[float, float], params: GiveWayParams
) -> Command | None:
    """The command towards ``goal_xy`` (robot frame) for ``robot``; None for a steered robot, which cannot
    step aside (module doc)."""
    gx, gy = goal_xy
    dist = math.hypot(gx, gy)
    v = params.speed_mps * min(1.0, dist / 0.2)
    if robot.kinematics is Kinematics.OMNI:
        return OmniCommand(v * gx / max(dist, 1e-9), v * gy / max(dist, 1e-9), 0.0)
    if not robot.kinematics.is_unicycle_like:
        return None
    e = math.atan2(gy, gx)
    sign = 1.0
    if abs(e) > 0.5 * math.pi:  # backwards is nearer the heading
        e = math.atan2(-gy, -gx)
        sign = -1.0
    omega = max(-params.max_yaw_rate_rps, min(params.max_yaw_rate_rps, params.yaw_gain * e))
    return VelocityCommand(sign * v * max(0.0, math.cos(e)), omega)
