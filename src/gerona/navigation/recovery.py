"""Recovery behaviours of the Navigator (as Nav2's spin / back-up / wait behaviours and move_base's
recovery behaviours): each a small class with one interface, ``step(obs, t) -> BehaviourStep(command,
done, status, reason)``, stepped once per control cycle until ``done``.

* `Replan`: stop; done once the robot stands still (the Navigator then plans with the sensed obstacles).
* `Rotate`: turn on the spot — by an angle (a look round) or to a heading (the start and goal rotations).
  The swept footprint is checked first against the cloud, the remembered points and the map (the other
  direction is tried when the short one is blocked) and, while turning, against each new cloud.
* `BackUp`: reverse straight, only as far as the swept footprint stays free (checked at the start with
  the map and the remembered points, the lidar may not see behind, and every cycle with the cloud).
* `Wait`: stand still until a timeout, or until the footprint swept straight ahead is free.
* `Retrace` (`gerona.navigation.retrace`): drive the recently driven poses back, through the collision
  box, until the footprint has room again (out of a tight spot the way the robot came in).

A behaviour that cannot act ends at once with ``status`` FAILED and a reason (the Navigator counts it and
goes on with the next one); none of them ever commands a motion it has not checked.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from enum import StrEnum
from typing import Any, NamedTuple

import numpy as np

from gerona.errors import ConfigError
from gerona.geometry import wrap_angle
from gerona.navigation.motion import (
    MIN_MARGIN_M,
    TIGHT_CLEARANCE_M,
    Surroundings,
    can_turn_in_place,
    is_still,
    rotation_reach_m,
    spin_command,
    straight_command,
    yaw_rate_towards,
)
from gerona.navigation.options import NavigatorOptions
from gerona.observation import Observation
from gerona.protocols import CollisionAvoider
from gerona.robots import Command, RobotModel, stop_command

#: Angle (rad) of rotation checked ahead against each new cloud while turning.
ROTATION_CHECK_AHEAD_RAD = 0.5
#: How often a `Rotate` plans its turn again where a move that made room ended off the pose it checked.
MAX_TURN_REPLANS = 1
#: The reason of a `Rotate` that found no room to turn (the Navigator then plans a manoeuvre).
NO_ROOM_REASON = "no room to turn on the spot"
#: How long (s) `Replan` waits for the robot to stand still before it plans anyway.
STOP_TIMEOUT_S = 3.0


class Outcome(StrEnum):
    RUNNING = "running"
    SUCCEEDED = "succeeded"
    FAILED = "failed"


class BehaviourStep(NamedTuple):
    """One cycle of a behaviour: the command, whether it is over, how it went, and why."""

    command: Command
    done: bool = False
    status: Outcome = Outcome.RUNNING
    reason: str = ""


@dataclass
class RecoveryContext:
    """What a behaviour knows: the robot, the options, the remembered obstacle points (world frame), the
    static map (None: none), whether the path ahead is driven forwards, and for a retrace the driven trail
    and the collision avoider."""

    robot: RobotModel
    options: NavigatorOptions
    memory_xy: np.ndarray | None = None
    grid: Any = None
    forward: bool = True
    trail: Any = None  # the driven poses (`gerona.navigation.retrace.Trail`), None: not recorded
    avoider: CollisionAvoider | None = None  # the follower's collision box, which a retrace drives through

    def surroundings(self, obs: Observation, reach_m: float) -> Surroundings:
        """The check before a motion within ``reach_m``: the cloud, the remembered points and the map."""
        return Surroundings(
            self.robot,
            obs,
            clearance_m=self.options.clearance_m,
            reach_m=reach_m,
            memory_xy=self.memory_xy,
            grid=self.grid,
        )

    def tight_surroundings(self, obs: Observation, reach_m: float) -> Surroundings:
        """The tight check (`TIGHT_CLEARANCE_M`, the map's cells as squares, the points the map explains
        left to it): for a turn the usual margin refuses where the plan was checked with the footprint's own
        outline; None without a map."""
        return Surroundings(self.robot, obs, clearance_m=TIGHT_CLEARANCE_M, reach_m=reach_m,
                            memory_xy=self.memory_xy, grid=self.grid, exact_map=True)  # fmt: skip

    def watch(
        self, obs: Observation, reach_m: float, planned_margin_m: float, *, exact: bool = False
    ) -> Surroundings:
        """The check of each new cloud while a motion runs: 0.4 × the margin it was planned with (it keeps
        half of that between its checked poses), so only a new obstacle stops it; ``exact``: a motion
        checked tightly, so the points the map explains are left out (the map was checked at the start)."""
        m = max(0.4 * planned_margin_m, MIN_MARGIN_M)
        explained = self.grid if exact else None
        return Surroundings(self.robot, obs, clearance_m=m, reach_m=reach_m, adapt=False,
                            explained_by=explained)  # fmt: skip


class Behaviour(ABC):
    """A recovery (or start / goal) behaviour: ``step`` until ``done`` (module docstring)."""

    name: str = ""

    def __init__(self, ctx: RecoveryContext) -> None:
        self.ctx = ctx
        self.robot = ctx.robot
        self._stop = stop_command(ctx.robot.kinematics)
        self._t0: float | None = None

    def _end(self, status: Outcome, reason: str) -> BehaviourStep:
        return BehaviourStep(self._stop, True, status, reason)

    def step(self, obs: Observation, t: float) -> BehaviourStep:
        if self._t0 is None:
            self._t0 = t
            first = self._start(obs, t)
            if first is not None:
                return first
        return self._step(obs, t, t - self._t0)

    def _start(self, obs: Observation, t: float) -> BehaviourStep | None:
        """The first cycle's checks; a step to end at once, or None to go on."""
        return None

    @abstractmethod
    def _step(self, obs: Observation, t: float, elapsed_s: float) -> BehaviourStep: ...


class Replan(Behaviour):
    """Stop; done when the robot stands still (or after `STOP_TIMEOUT_S`): the Navigator plans next."""

    name = "replan"

    def _step(self, obs: Observation, t: float, elapsed_s: float) -> BehaviourStep:
        if is_still(obs) or elapsed_s >= STOP_TIMEOUT_S:
            return self._end(Outcome.SUCCEEDED, "stopped: planning again with the sensed obstacles")
        return BehaviourStep(self._stop)


class StraightMotion:
    """Drive straight a signed distance (m; < 0 reverse) at up to ``speed_mps``, slowing over the last
    10 cm; every new cloud is checked for the rest of the way. ``step`` gives the command, or None when
    it arrived; ``blocked`` says why it stopped early."""

    def __init__(self, robot: RobotModel, ctx: RecoveryContext, obs: Observation, distance_m: float,
                 speed_mps: float, margin_m: float, *, exact: bool = False) -> None:  # fmt: skip
        self.robot, self.ctx, self.distance_m, self.speed_mps = robot, ctx, distance_m, speed_mps
        self.margin_m, self.exact = margin_m, exact  # the margin the way was checked with, and how
        self.x0, self.y0 = obs.pose.x, obs.pose.y
        self.moved = 0.0
        self.blocked = ""
        self._last_cloud: Any = obs.obstacles

    def step(self, obs: Observation) -> Command | None:
        self.moved = math.hypot(obs.pose.x - self.x0, obs.pose.y - self.y0)
        left = abs(self.distance_m) - self.moved
        if left <= 0.01:
            return None
        if obs.obstacles is not self._last_cloud:
            self._last_cloud = obs.obstacles
            reach = left + self.robot.footprint.radius + self.ctx.options.clearance_m + 0.2
            around = self.ctx.watch(obs, reach, self.margin_m, exact=self.exact)
            if around.free_length(math.copysign(left, self.distance_m)) < left - 0.02:
                where = "behind" if self.distance_m < 0 else "ahead"
                self.blocked = f"an obstacle {where} after {self.moved:.2f} m"
                return None
        v = min(self.speed_mps, max(0.03, 1.5 * left))
        return straight_command(self.robot, math.copysign(v, self.distance_m))


class Rotate(Behaviour):
    """Turn on the spot by ``angle_rad`` (signed; its sign is the preferred direction) or to the heading
    ``target_yaw`` (the shorter way first), until within ``tolerance_rad``; ``timeout_s`` ends it.

    Where there is no room to turn, the robot first drives straight back or ahead by the least distance
    (0.1 m steps, up to ``options.rotate_make_room_m``) from where the turn is free — a skid-steered
    robot turns about its ICR, |x_icr| ahead of its centre, and needs room ahead for it. ``tight``: where
    that finds none, the same search with the tight check (`RecoveryContext.tight_surroundings`; the
    start turn of a plan that was checked with the footprint's outline)."""

    name = "rotate"

    def __init__(
        self,
        ctx: RecoveryContext,
        *,
        angle_rad: float | None = None,
        target_yaw: float | None = None,
        tolerance_rad: float = 0.1,
        timeout_s: float = 20.0,
        tight: bool = False,
    ) -> None:
        super().__init__(ctx)
        self.tight = tight
        self.exact = False  # the turn was found with the tight check
        if (angle_rad is None) == (target_yaw is None):
            raise ConfigError("Rotate needs exactly one of angle_rad and target_yaw")
        self.angle_rad, self.target_yaw = angle_rad, target_yaw
        self.tolerance_rad, self.timeout_s = tolerance_rad, timeout_s
        self._total = 0.0  # signed angle to turn (rad)
        self._turned = 0.0
        self._last_yaw = 0.0
        self._last_cloud: Any = None
        self._shift: StraightMotion | None = None
        self._shifted_m = 0.0
        self._margin = ctx.options.clearance_m  # the margin the turn was checked with
        self._planned: tuple[float, float] | None = None  # where the turn was checked (x, y)
        self._replans = 0  # turns planned again after a move that made room ended off the checked pose

    def _plan(self, obs: Observation) -> tuple[float, float] | None:
        """(shift m, angle rad) of the least shift from where a turn is free, or None."""
        if self.target_yaw is not None:
            short = wrap_angle(self.target_yaw - obs.pose.yaw)
            angles: tuple[float, ...] = (short, short - math.copysign(2.0 * math.pi, short))
        else:
            assert self.angle_rad is not None
            angles = (self.angle_rad, -self.angle_rad)
        o = self.ctx.options
        reach = rotation_reach_m(self.robot) + o.clearance_m + 0.2 + o.rotate_make_room_m
        found = self._search(self.ctx.surroundings(obs, reach), angles)
        if found is None and self.tight and self.ctx.grid is not None:
            found = self._search(self.ctx.tight_surroundings(obs, reach), angles)
            self.exact = found is not None
        return found

    def _search(self, around: Surroundings, angles: tuple[float, ...]) -> tuple[float, float] | None:
        o = self.ctx.options
        self._margin = around.min_margin_m
        n = math.floor(o.rotate_make_room_m / 0.1 + 1e-9)
        shifts = [0.0] + [d for k in range(1, n + 1) for d in (-0.1 * k, 0.1 * k)]
        free_back, free_ahead = around.free_length(-o.rotate_make_room_m - 0.05), None
        for d in shifts:
            if d < 0 and free_back < -d + 0.02:
                continue
            if d > 0:
                if free_ahead is None:
                    free_ahead = around.free_length(o.rotate_make_room_m + 0.05)
                if free_ahead < d + 0.02:
                    continue
            for angle in angles:
                if around.rotation_free(angle, x0=d):
                    return d, angle
        return None

    def _turn_free_here(self, obs: Observation) -> bool:
        """Whether the planned turn is free from where the move that made room really ended. The move ends
        within a centimetre of its length, but a skid-steered body may drift sideways on the way (the
        bookstore map, RMP 440, seed 0, query 2208: 2.6 cm beside and 2.4 cm short of the checked pose
        after 0.78 m; its rear corner then met a shelf in the turn, and the checks while it turns look at
        the cloud only). The turn from a pose e off the checked one sweeps the checked sweep moved by e, so
        it is checked again, with the map, keeping the margin it was planned with less e (at least
        `MIN_MARGIN_M`): a turn that kept its margin passes, one that the drift brought into an obstacle
        does not (the turn is then planned once more from there, `MAX_TURN_REPLANS`)."""
        assert self._planned is not None, "a planned pose after the move"
        err = math.hypot(obs.pose.x - self._planned[0], obs.pose.y - self._planned[1])
        o = self.ctx.options
        reach = rotation_reach_m(self.robot) + o.clearance_m + 0.2
        margin = max(MIN_MARGIN_M, self._margin - err)
        c = self.ctx
        around = Surroundings(self.robot, obs, clearance_m=margin, reach_m=reach, memory_xy=c.memory_xy,
                              grid=c.grid, exact_map=self.exact)  # fmt: skip
        return around.rotation_free(self._total)

    def _start(self, obs: Observation, t: float) -> BehaviourStep | None:
        if not can_turn_in_place(self.robot):
            return self._end(Outcome.FAILED, f"a {self.robot.kinematics.value} robot cannot turn on the spot")
        tol = self.tolerance_rad
        if self.target_yaw is not None and abs(wrap_angle(self.target_yaw - obs.pose.yaw)) <= tol:
            return self._end(Outcome.SUCCEEDED, f"heading within {self.tolerance_rad:g} rad")
        if not self._begin(obs):
            return self._end(Outcome.FAILED, NO_ROOM_REASON)
        return None

    def _begin(self, obs: Observation) -> bool:
        """Plan the turn from here (`_plan`) and start the move that makes room for it; False if none."""
        plan = self._plan(obs)
        if plan is None:
            return False
        shift, self._total = plan
        p = obs.pose
        self._planned = (p.x + shift * math.cos(p.yaw), p.y + shift * math.sin(p.yaw))
        if shift != 0.0:
            speed = self.ctx.options.recovery.backup_speed_mps
            self._shift = StraightMotion(
                self.robot, self.ctx, obs, shift, speed, self._margin, exact=self.exact
            )
        self._last_yaw = obs.pose.yaw
        return True

    def _step(self, obs: Observation, t: float, elapsed_s: float) -> BehaviourStep:
        if elapsed_s > self.timeout_s:
            return self._end(Outcome.FAILED, f"turned only {self._turned:.2f} of {self._total:.2f} rad in "
                                             f"{self.timeout_s:g} s")  # fmt: skip
        if self._shift is not None:  # first make room
            cmd = self._shift.step(obs)
            if cmd is not None:
                return BehaviourStep(cmd)
            if self._shift.blocked:
                return self._end(Outcome.FAILED, f"no room to turn: {self._shift.blocked}")
            self._shifted_m, self._shift = self._shifted_m + self._shift.moved, None
            if not self._turn_free_here(obs):  # the turn checked again where the move really ended
                self._replans += 1  # planned once more from here (a move that corrects the drift), else ended
                if self._replans > MAX_TURN_REPLANS or not self._begin(obs):
                    return self._end(Outcome.FAILED, NO_ROOM_REASON)
                return BehaviourStep(self._stop)
        self._turned += wrap_angle(obs.pose.yaw - self._last_yaw)
        self._last_yaw = obs.pose.yaw
        remaining = self._total - self._turned
        if abs(remaining) <= self.tolerance_rad:
            moved = f" after moving {self._shifted_m:.2f} m to make room" if self._shifted_m else ""
            return self._end(Outcome.SUCCEEDED, f"turned {self._turned:.2f} rad on the spot{moved}")
        if obs.obstacles is not self._last_cloud:  # a new cloud: is the next part of the turn still free?
            self._last_cloud = obs.obstacles
            ahead = math.copysign(min(abs(remaining), ROTATION_CHECK_AHEAD_RAD), remaining)
            reach = rotation_reach_m(self.robot) + self.ctx.options.clearance_m + 0.2
            if not self.ctx.watch(obs, reach, self._margin, exact=self.exact).rotation_free(ahead):
                why = f"an obstacle came close after turning {self._turned:.2f} rad"
                return self._end(Outcome.FAILED, why)
        o = self.ctx.options
        w_max = min(o.rotate_speed_rps, self.robot.limits.max_yaw_rate_rps)
        w = yaw_rate_towards(remaining, w_max, o.rotate_accel_rps2)
        return BehaviourStep(spin_command(self.robot, w))


class BackUp(Behaviour):
    """Reverse straight ``distance_m`` at ``speed_mps``, as far as the space behind is free."""

    name = "backup"

    def __init__(self, ctx: RecoveryContext) -> None:
        super().__init__(ctx)
        r = ctx.options.recovery
        self.distance_m, self.speed_mps = r.backup_distance_m, r.backup_speed_mps
        self.timeout_s = r.backup_time_limit_s
        self._drive: StraightMotion | None = None

    def _start(self, obs: Observation, t: float) -> BehaviourStep | None:
        reach = self.distance_m + self.robot.footprint.radius + self.ctx.options.clearance_m + 0.2
        around = self.ctx.surroundings(obs, reach)
        free = around.free_length(-self.distance_m)
        allowed = min(self.distance_m, free - 0.02)
        if allowed < 0.05:
            return self._end(Outcome.FAILED, f"no free space behind (free {max(free, 0.0):.2f} m)")
        self._drive = StraightMotion(self.robot, self.ctx, obs, -allowed, self.speed_mps, around.min_margin_m)
        return None

    def _step(self, obs: Observation, t: float, elapsed_s: float) -> BehaviourStep:
        d = self._drive
        assert d is not None
        cmd = d.step(obs) if elapsed_s <= self.timeout_s else None
        if cmd is not None:
            return BehaviourStep(cmd)
        ok = Outcome.SUCCEEDED if d.moved >= 0.05 else Outcome.FAILED
        if d.blocked:
            return self._end(ok, f"backed up {d.moved:.2f} m: {d.blocked}")
        if elapsed_s > self.timeout_s:
            why = f"backed up {d.moved:.2f} of {abs(d.distance_m):.2f} m in {self.timeout_s:g} s"
            return self._end(ok, why)
        return self._end(Outcome.SUCCEEDED, f"backed up {d.moved:.2f} m")


class Wait(Behaviour):
    """Stand still for ``wait_s``; done early once the footprint swept ``wait_clear_m`` ahead is free."""

    name = "wait"

    def _step(self, obs: Observation, t: float, elapsed_s: float) -> BehaviourStep:
        r = self.ctx.options.recovery
        if elapsed_s >= r.wait_s:
            return self._end(Outcome.SUCCEEDED, f"waited {elapsed_s:.1f} s")
        if elapsed_s >= 0.5 and r.wait_clear_m > 0:
            length = r.wait_clear_m if self.ctx.forward else -r.wait_clear_m
            reach = r.wait_clear_m + self.robot.footprint.radius + 0.3
            ahead = Surroundings(self.robot, obs, clearance_m=self.ctx.options.clearance_m, reach_m=reach)
            if ahead.free_length(length) >= abs(length):
                return self._end(Outcome.SUCCEEDED, f"the way ahead is free after {elapsed_s:.1f} s")
        return BehaviourStep(self._stop)


def make_behaviour(name: str, ctx: RecoveryContext) -> Behaviour:
    """The recovery behaviour ``name`` (one of `gerona.navigation.options.RECOVERY_BEHAVIOURS`)."""
    r = ctx.options.recovery
    if name == "replan":
        return Replan(ctx)
    if name == "rotate":
        return Rotate(ctx, angle_rad=r.rotate_angle_rad, timeout_s=r.rotate_timeout_s)
    if name == "backup":
        return BackUp(ctx)
    if name == "wait":
        return Wait(ctx)
    if name == "retrace":
        from gerona.navigation.retrace import Retrace  # it builds on this module's Behaviour

        return Retrace(ctx)
    raise ConfigError(f"unknown recovery behaviour {name!r}")


__all__ = [
    "NO_ROOM_REASON",
    "BackUp",
    "Behaviour",
    "BehaviourStep",
    "Outcome",
    "RecoveryContext",
    "Replan",
    "Rotate",
    "Wait",
    "make_behaviour",
]
