"""`HeldStop`: a collision avoider's stop, held until the robot's body stands still.

A collision box (`gerona.safety.collision_box`) judges each command by the box the body sweeps at its
*current* speed: a slower body sweeps a shorter box. So a box that stopped the robot may let the very next
command through while the body still rolls on towards the obstacle it stopped for, and the robot creeps on
a few centimetres a stop (the bookstore map, RMP 440 with HBZ, seed 0, query 1152: four stops in 1.2 s,
then its rear corner on a shelf). :class:`HeldStop` wraps an avoider: once the avoider stops the robot,
the same stop goes out, as ``OBSTACLE``, until no point of the body moves faster than
:data:`REST_SPEED_MPS` (the measured twist, `gerona.control.speed_clearance.fastest_point_speed`). The
avoider itself stays stateless, as the original's collision box is. Every caller that drives through an
avoider (the path follower's cycle, the retrace recovery) goes through one of these.
"""

from __future__ import annotations

from gerona.control.speed_clearance import fastest_point_speed
from gerona.core import ControlStatus
from gerona.observation import Observation
from gerona.protocols import CollisionAvoider
from gerona.robots import Command, RobotModel

#: A body none of whose points moves faster than this (m/s) stands still: the stop is no longer held.
REST_SPEED_MPS = 0.01


class HeldStop:
    """``avoider``'s filter with its stops held until the body stands still (module doc)."""

    def __init__(self, avoider: CollisionAvoider) -> None:
        self.avoider = avoider
        self._held: Command | None = None

    def reset(self) -> None:
        """Forget a held stop (a new task)."""
        self._held = None

    @property
    def holding(self) -> bool:
        """Whether a stop is being held."""
        return self._held is not None

    def filter(self, command: Command, obs: Observation, robot: RobotModel) -> tuple[Command, ControlStatus]:
        """The avoider's (command, status); its last stop with ``OBSTACLE`` instead while the body still
        rolls after a stop."""
        cmd, status = self.avoider.filter(command, obs, robot)
        if status is ControlStatus.OBSTACLE:
            self._held = cmd
            return cmd, status
        if self._held is not None:
            tw = obs.twist
            if fastest_point_speed(tw.speed, tw.omega, float(robot.footprint.radius)) > REST_SPEED_MPS:
                return self._held, ControlStatus.OBSTACLE
            self._held = None
        return cmd, status


__all__ = ["REST_SPEED_MPS", "HeldStop"]
