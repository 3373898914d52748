"""The two ends of a navigator task: the start turn onto a new path (ROTATING_START, with the moved path
end for a turn about a pivot) and the arrival at the goal (ALIGNING_GOAL, the goal tolerances). They are
methods of `gerona.navigation.navigator.Navigator` (its module docstring describes the states), kept here
so that the state machine's module stays small; they read and write the navigator's task state.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from gerona.core import Feedback, NavStatus
from gerona.geometry import Pose2D, wrap_angle
from gerona.navigation.goal import GoalApproach
from gerona.navigation.motion import can_turn_in_place, rotation_pivot_x
from gerona.navigation.plan import MANOEUVRE_OPTION
from gerona.navigation.recovery import NO_ROOM_REASON, BehaviourStep, Outcome, Rotate
from gerona.navigation.start import end_heading, path_heading, pivot_path_heading
from gerona.navigation.status import NavEvent
from gerona.navigation.tail import shifted_tail
from gerona.navigation.task import MAX_GOAL_APPROACHES, MAX_MANOEUVRES, NavOutput
from gerona.navigation.task import TaskState as _State
from gerona.observation import Observation
from gerona.path import PathSequence

if TYPE_CHECKING:
    from gerona.navigation.follower import Follower
    from gerona.navigation.options import NavigatorOptions
    from gerona.navigation.recovery import Behaviour, RecoveryContext
    from gerona.robots import Command, RobotModel

#: A pose within this distance (m) and heading (rad) of one from which a manoeuvre plan found none does not
#: ask for another.
NO_MANOEUVRE_SAME_M = 0.05
NO_MANOEUVRE_SAME_RAD = 0.1
#: Heading error (rad) up to which a robot with no room for its start turn follows the path unturned (in
#: tb3_sandbox the Summit XL, 2.26 and 2.01 rad off, followed anyway and its converging turn swung it into
#: the wall within 0.6 s).
FOLLOW_UNTURNED_MAX_RAD = 0.5 * math.pi
#: Start rotations made again after the plan that follows a start rotation about a pivot (`_turn_again`).
MAX_START_TURNS = 2
#: Such a turn is made beyond this many start-rotation tolerances of heading error.
START_TURN_AGAIN_TOLERANCES = 2.0


class StartAndGoal:
    """The navigator's start-turn and goal-arrival steps (a base class of `Navigator`, which owns the state
    and the methods declared here for the type checker)."""

    robot: RobotModel
    follower: Follower
    options: NavigatorOptions
    grid: Any
    _goal: Pose2D | None
    _path: PathSequence | None
    _stop: Command
    _state: _State
    _last_plan_t: float
    _episode_t0: float | None
    _legs: list[PathSequence]
    _plan_extra: dict[str, Any]
    _turned_for_plan: bool
    _manoeuvre_plan: bool
    _manoeuvre: int
    _approaches: int
    _start_turns: int
    _no_manoeuvre_at: Pose2D | None

    if TYPE_CHECKING:

        def _follow(self, path: PathSequence, t: float, *, restart: bool) -> None: ...
        def _run(self, state: _State, behaviour: Behaviour, t: float) -> None: ...
        def _context(self) -> RecoveryContext: ...
        def _blocked(self, t: float, reason: str, events: list[NavEvent]) -> NavOutput: ...
        def _end(self, status: NavStatus, reason: str, t: float, events: list[NavEvent]) -> NavOutput: ...
        def _failed(self, t: float, status: NavStatus, reason: str, events: list[NavEvent]) -> NavOutput: ...
        def _next_leg(self, obs: Observation, t: float, events: list[NavEvent]) -> None: ...

    def _icr_compensated(self, path: PathSequence, obs: Observation, t: float) -> PathSequence:
        """A skid-steered robot's path with its end moved for the turn at the goal
        (`gerona.navigation.tail.shifted_tail`); the path itself where none is needed or the moved end
        would come closer to the map (the goal approach then makes the rest of the move)."""
        px, o, goal = rotation_pivot_x(self.robot), self.options, self._goal
        if px == 0.0 or goal is None or not o.align_goal_heading:
            return path
        clearance = None
        if self.grid is not None:
            from gerona.planning.inflation import InflationParams, inflation_layer

            layer = inflation_layer(self.grid, InflationParams(0.0, 0.0, unknown="lethal"))  # cached per grid
            clearance = layer.clearance_at
        from gerona.planning.cost_options import robot_radii

        moved = shifted_tail(path, goal, px, o.goal_heading_tolerance_rad, clearance_m=clearance,
                             inscribed_radius_m=robot_radii(self.robot)[0])  # fmt: skip
        return path if moved is None else moved

    def _start_path(
        self, path: PathSequence, obs: Observation, t: float, events: list[NavEvent]
    ) -> None:
        """Turn on the spot to the path's heading first, if the robot can and is far off it; else follow."""
        o = self.options
        turned, self._turned_for_plan = self._turned_for_plan, False
        turned = turned and not self._manoeuvre_plan  # a manoeuvre's first turn is part of its plan
        again = self._turn_again(turned)
        if o.start_rotation and can_turn_in_place(self.robot) and (not turned or again):
            if self._manoeuvre_plan:  # planned for the pivot: turn to the heading the plan starts with
                heading = end_heading(path[0], True)
            else:
                px = rotation_pivot_x(self.robot)
                heading = pivot_path_heading(path, obs.pose, o.heading_lookahead_m, px)
            err = wrap_angle(heading - obs.pose.yaw)
            recovering = self._episode_t0 is not None  # next to an obstacle: do not turn while driving
            swings = rotation_pivot_x(self.robot) != 0.0  # converging swings the body about the pivot
            thr = o.recovery.rotate_to_path_rad if recovering or swings else o.start_rotation_threshold_rad
            if again:
                thr = START_TURN_AGAIN_TOLERANCES * o.start_rotation_tolerance_rad
            if abs(err) > min(thr, o.start_rotation_threshold_rad):
                self._start_turns += int(turned)
                self._run(
                    _State.ROTATING_START,
                    Rotate(self._context(), target_yaw=heading, tolerance_rad=o.start_rotation_tolerance_rad,
                           timeout_s=o.recovery.rotate_timeout_s, tight=True),
                    t,
                )  # fmt: skip
                reason = f"turning on the spot by {err:.2f} rad to the path's heading"
                events.append(NavEvent(t, Feedback.ROTATING, reason, {"heading_error_rad": err}))
                return
        self._follow(path, t, restart=False)

    def _turn_again(self, turned: bool) -> bool:
        """After a start rotation about a pivot off the reference point and the plan from where it left the
        robot: whether that plan's start may be turned to again (its heading differs from the one turned
        to, and converging would swing the body sideways by x_ICR times the error next to what made the
        robot turn on the spot); at most `MAX_START_TURNS` such turns a task start."""
        if not turned:
            self._start_turns = 0
            return False
        return rotation_pivot_x(self.robot) != 0.0 and self._start_turns < MAX_START_TURNS

    def _manoeuvre_failed_here(self, pose: Pose2D) -> bool:
        """A manoeuvre plan found none from (nearly) this pose already: asking again only spends the
        planner's time budget."""
        p = self._no_manoeuvre_at
        if p is None:
            return False
        return math.hypot(pose.x - p.x, pose.y - p.y) < NO_MANOEUVRE_SAME_M and abs(
            wrap_angle(pose.yaw - p.yaw)) < NO_MANOEUVRE_SAME_RAD  # fmt: skip

    def _unturned(self, obs: Observation, t: float, events: list[NavEvent], why: str) -> NavOutput:
        """The turn to the path's heading does not fit, not even with the tight check. Within
        `FOLLOW_UNTURNED_MAX_RAD` of it the path is followed (the controller converges, the collision box
        watches); farther off, following would swing the body round through what the turn was refused for:
        blocked progress (recovery, or a named failure), never the path."""
        assert self._path is not None
        heading = path_heading(self._path, obs.pose, self.options.heading_lookahead_m)
        err = wrap_angle(heading - obs.pose.yaw)
        if abs(err) <= FOLLOW_UNTURNED_MAX_RAD:
            self._follow(self._path, t, restart=True)
            return NavOutput(self._stop, events)
        return self._blocked(t, f"{NO_ROOM_REASON} to the path's heading, {err:.2f} rad off ({why})", events)

    def _goal_errors(self, pose: Pose2D) -> tuple[float, float]:
        """(distance m, |heading error| rad) of ``pose`` from the goal."""
        g = self._goal
        assert g is not None
        return math.hypot(g.x - pose.x, g.y - pose.y), abs(wrap_angle(g.yaw - pose.yaw))

    def _at_goal(self, pose: Pose2D) -> bool:
        """Within the goal tolerance (and, for a robot that turns on the spot, the heading tolerance)."""
        d, e = self._goal_errors(pose)
        o = self.options
        turns = o.align_goal_heading and can_turn_in_place(self.robot)
        return d <= o.goal_tolerance_m and (not turns or e <= o.goal_heading_tolerance_rad)

    def _arrived(
        self, obs: Observation, t: float, events: list[NavEvent], reason: str
    ) -> NavOutput:
        """At the end of the path: a robot that turns on the spot makes the last move onto the goal pose
        (`GoalApproach`); the task succeeds only within the goal tolerances."""
        if self._goal is None:
            return self._end(NavStatus.SUCCESS, reason, t, events)
        self.follower.stop()
        if self._legs:  # the end of a leg: turn and follow the next one
            self._next_leg(obs, t, events)
            return NavOutput(self._stop, events)
        if self._at_goal(obs.pose):
            return self._end(NavStatus.SUCCESS, self._success_reason(obs.pose, reason), t, events)
        d, e = self._goal_errors(obs.pose)
        o = self.options
        if not can_turn_in_place(self.robot):  # a car: plan again from here (a manoeuvre)
            why = f"ended {d:.2f} m from the goal (goal tolerance {o.goal_tolerance_m:g} m)"
            return self._failed(t, NavStatus.ABORTED, why, events)
        if self._approaches >= MAX_GOAL_APPROACHES:
            why = f"stopped {d:.2f} m and {e:.2f} rad from the goal after {self._approaches} approaches"
            return self._end(NavStatus.ABORTED, why, t, events)
        self._approaches += 1
        approach = GoalApproach(
            self._context(),
            self._goal,
            tolerance_m=o.goal_tolerance_m,
            yaw_tolerance_rad=0.5 * o.goal_heading_tolerance_rad if o.align_goal_heading else None,
            speed_mps=o.goal_approach_speed_mps,
            timeout_s=o.recovery.rotate_timeout_s,
        )  # (half the heading tolerance: the stop after the turn adds a little)
        self._run(_State.ALIGNING_GOAL, approach, t)
        err = wrap_angle(self._goal.yaw - obs.pose.yaw)
        why = f"making the last move onto the goal pose ({d:.2f} m, {err:.2f} rad)"
        details = {"heading_error_rad": err, "distance_m": d, "drive_m": approach.drive_m(obs.pose)}
        events.append(NavEvent(t, Feedback.ALIGNING, why, details))
        return NavOutput(self._stop, events)

    def _success_reason(self, pose: Pose2D, reason: str) -> str:
        d, e = self._goal_errors(pose)
        o = self.options
        tol = o.goal_tolerance_m
        where = f"{reason}: {d:.2f} m from the goal (tolerance {tol:g} m)"
        return f"{where}, heading {e:.2f} rad off" if can_turn_in_place(self.robot) else where

    def _goal_step_done(
        self, out: BehaviourStep, obs: Observation, t: float, events: list[NavEvent]
    ) -> NavOutput:
        """The goal approach ended: success within the tolerances, else another approach or the end."""
        if self._at_goal(obs.pose):
            return self._end(NavStatus.SUCCESS, self._success_reason(obs.pose, "reached the goal"), t, events)
        d, e = self._goal_errors(obs.pose)
        if out.status is Outcome.FAILED and self._manoeuvre < MAX_MANOEUVRES:
            self._manoeuvre += 1  # no room for the turns or the drive at the goal: a manoeuvre onto its pose
            self._plan_extra = {MANOEUVRE_OPTION: True}
            self._state, self._last_plan_t = _State.PLANNING, -math.inf
            return NavOutput(self._stop, events)
        if out.status is Outcome.FAILED:
            return self._blocked(t, f"the last move onto the goal failed: {out.reason}", events)
        return self._arrived(obs, t, events, f"{d:.2f} m and {e:.2f} rad from the goal after the last move")
