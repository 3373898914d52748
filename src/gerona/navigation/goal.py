"""The last move of a navigate-to-goal task for a robot that turns on the spot (differential, skid-steer,
omni): onto the goal pose within the navigator's tolerances (`NavigatorOptions.goal_tolerance_m`,
``goal_heading_tolerance_rad``).

A robot turns on the spot about its pivot (`gerona.navigation.motion.rotation_pivot_x`: the ICR of a
skid-steered robot, |x_ICR| ahead of its reference point; the reference point of the others), so a turn
moves its reference point unless the pivot is where the goal pose's pivot is: c = goal + R(goal yaw)·(x_p, 0).
`GoalApproach` therefore (1) turns about its pivot P to face c (or to face away from it and back up, when c
lies behind), (2) drives straight until P is at c (a straight drive moves P with the body), (3) turns about
c to the goal heading — which puts the reference point on the goal. Each step is checked like the
recovery motions (`gerona.navigation.recovery`: the cloud, the remembered points and the map); steps the
robot does not need (P already at c, the heading already right) are left out.
"""

from __future__ import annotations

import math

from gerona.geometry import Pose2D, wrap_angle
from gerona.navigation.motion import rotation_pivot_x
from gerona.navigation.recovery import (
    Behaviour,
    BehaviourStep,
    Outcome,
    RecoveryContext,
    Rotate,
    StraightMotion,
)
from gerona.observation import Observation

#: Heading tolerance (rad) of the turn towards the pivot's target (1 m driven at 0.05 rad: 5 cm aside).
FACE_TOLERANCE_RAD = 0.05


def pivot_point(pose: Pose2D, pivot_x_m: float) -> tuple[float, float]:
    """Where the robot at ``pose`` turns on the spot: ``pivot_x_m`` ahead of its reference point."""
    return pose.x + pivot_x_m * math.cos(pose.yaw), pose.y + pivot_x_m * math.sin(pose.yaw)


class GoalApproach(Behaviour):
    """Turn, drive straight, turn: onto ``goal`` (module docstring). ``tolerance_m``: the pivot counts as at
    its target within half of it; ``yaw_tolerance_rad``: the final turn's tolerance (None: no final turn);
    ``speed_mps``: the straight drive's top speed; ``timeout_s``: each turn's time limit."""

    name = "goal_approach"

    def __init__(
        self,
        ctx: RecoveryContext,
        goal: Pose2D,
        *,
        tolerance_m: float,
        yaw_tolerance_rad: float | None,
        speed_mps: float,
        timeout_s: float,
    ) -> None:
        super().__init__(ctx)
        self.goal = goal
        self.tolerance_m, self.yaw_tolerance_rad = tolerance_m, yaw_tolerance_rad
        self.speed_mps, self.timeout_s = speed_mps, timeout_s
        self.px = rotation_pivot_x(ctx.robot)
        self.target = pivot_point(goal, self.px)
        self._phase = ""
        self._sub: Rotate | StraightMotion | None = None
        self._sub_t0 = 0.0
        self._driven_m = 0.0

    def drive_m(self, pose: Pose2D) -> float:
        """The straight drive (m) the approach plans from ``pose``: its pivot to the pivot's target (the turn
        towards it keeps the pivot where it is)."""
        return self._offset(pose)[0]

    def _offset(self, pose: Pose2D) -> tuple[float, float]:
        """(distance m, bearing rad) from the robot's pivot to its target."""
        x, y = pivot_point(pose, self.px)
        dx, dy = self.target[0] - x, self.target[1] - y
        return math.hypot(dx, dy), math.atan2(dy, dx)

    def _next(self, obs: Observation, t: float) -> BehaviourStep | None:
        """Start the next step the robot needs; a final step when none is left (or one cannot start)."""
        d, bearing = self._offset(obs.pose)
        if self._phase == "" and d > 0.5 * self.tolerance_m:
            face = bearing if abs(wrap_angle(bearing - obs.pose.yaw)) <= 0.5 * math.pi else bearing + math.pi
            self._phase, self._sub_t0 = "face", t
            self._sub = Rotate(self.ctx, target_yaw=face, tolerance_rad=FACE_TOLERANCE_RAD,
                               timeout_s=self.timeout_s)  # fmt: skip
            return None
        if self._phase == "face":
            along = d * math.cos(bearing - obs.pose.yaw)  # signed: the straight drive that brings P nearest c
            self._phase = "drive"
            if abs(along) > 0.25 * self.tolerance_m:
                reach = abs(along) + self.robot.footprint.radius + self.ctx.options.clearance_m + 0.2
                around = self.ctx.surroundings(obs, reach)
                free = around.free_length(along)
                if free < abs(along) - 0.02:
                    why = f"no room to drive the last {abs(along):.2f} m to the goal (free {free:.2f} m)"
                    return self._end(Outcome.FAILED, why)
                self._sub_t0 = t
                margin = around.min_margin_m
                self._sub = StraightMotion(self.robot, self.ctx, obs, along, self.speed_mps, margin)
                return None
        if self._phase in ("", "face", "drive") and self.yaw_tolerance_rad is not None:
            self._phase = "align"
            if abs(wrap_angle(self.goal.yaw - obs.pose.yaw)) > self.yaw_tolerance_rad:
                self._sub_t0 = t
                self._sub = Rotate(self.ctx, target_yaw=self.goal.yaw, tolerance_rad=self.yaw_tolerance_rad,
                                   timeout_s=self.timeout_s)  # fmt: skip
                return None
        d, _ = self._offset(obs.pose)
        moved = f" after driving {self._driven_m:.2f} m" if self._driven_m else ""
        return self._end(Outcome.SUCCEEDED, f"at the goal pose{moved} (pivot {d:.2f} m from its target)")

    def _start(self, obs: Observation, t: float) -> BehaviourStep | None:
        return self._next(obs, t)

    def _step(self, obs: Observation, t: float, elapsed_s: float) -> BehaviourStep:
        while self._sub is not None:
            sub = self._sub
            if isinstance(sub, StraightMotion):
                in_time = t - self._sub_t0 <= 2.0 * abs(sub.distance_m) / self.speed_mps + 5.0
                cmd = sub.step(obs) if in_time else None
                if cmd is not None:
                    return BehaviourStep(cmd)
                self._driven_m = sub.moved
                self._sub = None
                if sub.blocked:
                    return self._end(Outcome.FAILED, f"driving to the goal: {sub.blocked}")
            else:
                out = sub.step(obs, t)
                if not out.done:
                    return out
                self._sub = None
                if out.status is Outcome.FAILED:
                    return self._end(Outcome.FAILED, f"turning at the goal: {out.reason}")
            end = self._next(obs, t)
            if end is not None:
                return end
        end = self._next(obs, t)
        return end if end is not None else BehaviourStep(self._stop)


__all__ = ["GoalApproach", "pivot_point"]
