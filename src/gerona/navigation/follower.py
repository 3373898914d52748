"""`Follower`: one path-following task — controller, optional local planner, collision avoider and
supervisors, stepped once per control cycle (the original's path_follower cycle, original-framework §8.4).

Per step: supervisors (may end the task), the local planner (its own replanning period; the controller
follows the local path), the controller, the obstacle speed factor of eq. (5.2) on top of the
controller's own speed law, and the collision avoider as the last line (stop + ``OBSTACLE``). The
statuses are returned directly (the original lost them, original-framework §8.4 quirk). The steps after
the supervisors are public and shared with person following (`gerona.following.system`): `plan_local`,
`use_path`, `drive` (controller, then `guard`: eq. (5.2), a caller's ``speed_limit``, the avoider); `drive`
returns the controller's end of path without acting on it — `step` ends the task there.

With a local planner: at :meth:`Follower.start` the planner's velocity is set to the controller's desired
speed (the original: "planner velocity := goal velocity", original-framework §8.4; without it the planner
sized its steps for its default 1 m/s); and on every new local path the controller is told how much of the
global path lies beyond its end, so that the goal term of its speed law (eq. 3.8) brakes for the real goal,
not for the end of each 2–4 m local path (≈ 11 % of the speed at 2.5 m/s; `Controller.set_goal_beyond`).

The result is the follower's decision, not the controller's (the original's REACHED_GOAL came from the
controller's projection reaching the last sample, original-framework §3). The follower projects the robot onto
the global path itself every cycle; its first projection is where the robot started on the path. The task
succeeds when the robot has *driven* the path: from that start it came to the end of the last segment
(the remaining arc length at most ``end_distance_m``) and stands within ``goal_tolerance_m`` (Euclidean)
of the path's end point. "Came to the end" is, without a local planner, the controller's
``END_OF_PATH`` (its projection within 5 cm of the end or past it; the controller then commands stops);
with a local planner, the remaining arc length of the global path. Without a local planner or
supervisors the controller projects onto the same path, with the same rule, in the same cycle: the
follower then reads that projection (`Controller.last_projection`) instead of projecting twice. So a
closed path (start and end
coincide) is driven a whole lap, and a robot beside or past the end point does not succeed: at the end of
the path outside the tolerance the task ends ``ABORTED`` with the reason ("started past the end of the
path, …" when the robot never progressed along it, else "came to the end of the path … m from its end
point").
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

from gerona.control import Controller
from gerona.control.base import SEGMENT_END_TOLERANCE_M
from gerona.control.speed import nearest_obstacle, obstacle_factor
from gerona.control.speed_clearance import NarrowSpeedParams, fastest_point_speed, narrow_speed_cap
from gerona.core import ControlStatus, Feedback, LocalPlanStatus, NavStatus
from gerona.errors import ConfigError
from gerona.navigation.held_stop import HeldStop
from gerona.navigation.status import NavEvent
from gerona.observation import Observation
from gerona.path import PathSequence, Projection
from gerona.path.sequence_projector import SequenceProjector
from gerona.protocols import CollisionAvoider, LocalPlanner, Supervisor
from gerona.robots import Command, OmniCommand, RobotModel, TrackCommand, VelocityCommand, stop_command

#: supervisor event kinds → the task's final status
SUPERVISOR_STATUS = {
    "path_lost": NavStatus.LOST_PATH,
    "obstacle_on_path": NavStatus.OBSTACLE,
    "waypoint_timeout": NavStatus.TIMEOUT,
}


@dataclass
class FollowStep:
    """What one step produced: the command, whether the task is over (and how), and its events."""

    command: Command
    done: bool = False
    status: NavStatus | None = None
    reason: str = ""
    events: list[NavEvent] = field(default_factory=list)


class Drive(NamedTuple):
    """One drive of the shared cycle (`Follower.drive`): the command, the controller's status and reason,
    and whether the collision avoider stopped the robot (``blocked``)."""

    command: Command
    status: ControlStatus
    reason: str = ""
    blocked: bool = False


class LocalStep(NamedTuple):
    """One call of the local planner (`Follower.plan_local`): its path (None: none this cycle), whether it
    is at the end of its global path, and why it has no path ("" otherwise)."""

    path: PathSequence | None
    goal_reached: bool = False
    reason: str = ""


#: a speed limit of the caller's on the command (after eq. (5.2)'s obstacle factor, before the avoider)
SpeedLimit = Callable[[Command, Observation], Command]
OBSTACLE_REASON = "obstacle in the collision box"

#: The smallest default goal tolerance (m): the original's ``goal_tolerance`` (original-framework §9.1).
MIN_GOAL_TOLERANCE_M = 0.15
SUCCESS_REASON = "reached the goal"


def default_goal_tolerance(robot: RobotModel) -> float:
    """The default goal tolerance of a robot (m): half its footprint's width, so that the path's end point
    lies under the robot, and at least `MIN_GOAL_TOLERANCE_M`."""
    return max(MIN_GOAL_TOLERANCE_M, 0.5 * float(robot.footprint.width))


class PathState(NamedTuple):
    """What supervisors see: the global path, the active global segment, progress along the sequence (m),
    the arc length left to its end (m), where the robot started on it (``start_s_m``, the arc length of the
    first projection) and the straight-line distance to the path's end point (m). Immutable (a named
    tuple: one is made per control cycle)."""

    path: PathSequence
    segment_index: int
    s_total: float
    distance_to_goal_m: float
    start_s_m: float = 0.0
    end_point_distance_m: float = math.inf

    @property
    def progress_m(self) -> float:
        """Arc length driven along the path since the first projection (m; < 0 if the robot went back)."""
        return self.s_total - self.start_s_m


def scale_command(cmd: Command, f: float) -> Command:
    """A command slowed by factor f ∈ [0, 1], keeping its curvature (v and ω together)."""
    if f >= 1.0:
        return cmd
    if isinstance(cmd, VelocityCommand):
        return VelocityCommand(cmd.v * f, cmd.omega * f)
    if isinstance(cmd, TrackCommand):
        return TrackCommand(cmd.v_left * f, cmd.v_right * f)
    if isinstance(cmd, OmniCommand):
        return OmniCommand(cmd.vx * f, cmd.vy * f, cmd.omega * f)
    return cmd._replace(v=cmd.v * f)  # steered: speed only


def command_speed(cmd: Command, rho_m: float) -> float:
    """The speed (m/s) of the fastest footprint point under ``cmd`` (``rho_m``: the farthest corner's
    distance from the reference point); a track command: the faster track's."""
    if isinstance(cmd, VelocityCommand):
        return fastest_point_speed(cmd.v, cmd.omega, rho_m)
    if isinstance(cmd, TrackCommand):
        return max(abs(cmd.v_left), abs(cmd.v_right))
    if isinstance(cmd, OmniCommand):
        return fastest_point_speed(math.hypot(cmd.vx, cmd.vy), cmd.omega, rho_m)
    return abs(float(getattr(cmd, "v", 0.0)))


class Follower:
    """Follow a `PathSequence` with ``controller``; see the module docstring for the cycle.

    ``obstacle_k_o`` (m) is the k_o of eq. (5.2) (0 disables the factor). ``goal_tolerance_m`` (m) is the
    Euclidean distance to the path's end point within which the task succeeds (None: half the robot's
    footprint width, at least 0.15 m; `default_goal_tolerance`); ``end_distance_m`` (m) the arc length left
    on the global path below which a run with a local planner counts as at the end (the controller then
    only sees local paths). The module docstring gives the success rule.
    """

    def __init__(
        self,
        robot: RobotModel,
        controller: Controller,
        *,
        local_planner: LocalPlanner | None = None,
        avoider: CollisionAvoider | None = None,
        supervisors: tuple[Supervisor, ...] = (),
        obstacle_k_o: float = 0.0,
        abort_if_obstacle_ahead: bool = False,
        goal_tolerance_m: float | None = None,
        end_distance_m: float = 0.15,
    ) -> None:
        if goal_tolerance_m is None:
            goal_tolerance_m = default_goal_tolerance(robot)
        for name, v in (("goal_tolerance_m", goal_tolerance_m), ("end_distance_m", end_distance_m)):
            if not (math.isfinite(v) and v > 0.0):
                raise ConfigError(f"follower {name} must be a positive number of m, got {v!r}")
        self.robot = robot
        self.controller = controller
        self.local_planner = local_planner
        self.avoider = avoider
        #: the avoider with its stops held until the body stands still (`gerona.navigation.held_stop`)
        self._latch = HeldStop(avoider) if avoider is not None else None
        self.supervisors = tuple(supervisors)
        self.obstacle_k_o = obstacle_k_o
        #: The narrow-passage speed limit (`gerona.control.speed_clearance`; None: off), after eq. (5.2).
        self.narrow_speed: NarrowSpeedParams | None = None
        self.abort_if_obstacle_ahead = abort_if_obstacle_ahead
        self.goal_tolerance_m = float(goal_tolerance_m)
        self._own_tolerance_m: float | None = None
        self.end_distance_m = float(end_distance_m)
        self._stop = stop_command(robot.kinematics)
        self.path: PathSequence | None = None
        self.local_path: PathSequence | None = None
        self._proj: SequenceProjector | None = None
        self._offsets: list[float] = [0.0]
        self._end_xy = (0.0, 0.0)
        self._start_s: float | None = None
        self._past_the_end = False
        self._obstacle_reported = False
        self.running = False
        #: The last progress along the global path (None before the first step of a task) and the robot's
        #: projection onto the active global segment it was computed from.
        self.state: PathState | None = None
        self.projection: Projection | None = None

    # -- lifecycle ---------------------------------------------------------------------------------
    def start(
        self, path: PathSequence, *, velocity_mps: float | None = None, goal_tolerance_m: float | None = None
    ) -> None:
        """Begin following ``path`` (a new task; supervisors and planners are reset); ``goal_tolerance_m``
        (m): the task's goal tolerance (None: the follower's own)."""
        self.path = path
        self.running = True
        if self._own_tolerance_m is None:
            self._own_tolerance_m = self.goal_tolerance_m
        self.goal_tolerance_m = self._own_tolerance_m if goal_tolerance_m is None else float(goal_tolerance_m)
        if velocity_mps is not None:
            self.controller.set_desired_speed(velocity_mps)
        ctl = self.controller  # the controller's own segment rule (it ends a segment before a cusp later)
        self._proj = SequenceProjector(path, segment_end_tolerance_m=ctl.segment_end_tolerance_m,
                                       cusp_end_tolerance_m=ctl.cusp_end_tolerance_m)  # fmt: skip
        self._offsets = self._proj.offsets
        end = path[len(path) - 1]
        self._end_xy = (float(end.x[-1]), float(end.y[-1]))
        self._start_s = None
        # the controller projects onto this very path with the base's rule (module docstring)
        self._reuse = (
            self.local_planner is None
            and not self.supervisors
            and type(self.controller).step is Controller.step
        )
        self.reset()
        for sup in self.supervisors:
            sup.reset(path)
        if self.local_planner is not None:
            self.local_planner.set_global_path(path)
            self.tell_planner_speed()
        else:
            self.controller.set_path(path)

    def reset(self) -> None:
        """Forget the cycle's state (progress, local path, the obstacle report); the path task, the
        controller and the planners are left as they are."""
        self.state = None
        self.projection = None
        self._obstacle_reported = False
        if self._latch is not None:
            self._latch.reset()
        self.local_path = None

    def stop(self) -> None:
        self.running = False

    def _goal_beyond(self, local: PathSequence, state: PathState) -> None:
        """Tell the controller how far the goal lies beyond the end of the local path: its speed law's goal
        term (eq. 3.8) otherwise takes the end of every 2–4 m local path for the goal and brakes for it."""
        self.controller.set_goal_beyond(max(0.0, state.distance_to_goal_m - local.total_length))

    # -- the cycle ---------------------------------------------------------------------------------
    def _progress(self, obs: Observation) -> PathState:
        """Project the robot onto the global path (the controller's segment rule: a segment is done within
        5 cm of its end or past it); the first projection of a task is where the robot started on it."""
        assert self._proj is not None
        p = obs.pose
        proj = self._proj.update(p.x, p.y, p.yaw)
        return self._record(obs, proj, self._proj.index)

    def _record(self, obs: Observation, proj: Projection, seg: int) -> PathState:
        """The progress of projection ``proj`` on global segment ``seg``."""
        assert self.path is not None
        p = obs.pose
        s_total = self._offsets[seg] + proj.s
        if self._start_s is None:
            self._start_s = s_total
        ex, ey = self._end_xy
        if proj.at_end:  # beyond the end point along the path's last tangent, or on it
            th = proj.theta_t
            self._past_the_end = (p.x - ex) * math.cos(th) + (p.y - ey) * math.sin(th) > 0.0
        else:
            self._past_the_end = False
        state = PathState(
            self.path,
            seg,
            s_total,
            self._offsets[-1] - s_total,
            self._start_s,
            math.hypot(p.x - ex, p.y - ey),
        )
        self.state, self.projection = state, proj
        return state

    # -- the task's result -------------------------------------------------------------------------
    def at_goal(self, state: PathState) -> bool:
        """The success rule (module docstring): at the end of the path and within the goal tolerance."""
        return (
            state.distance_to_goal_m <= self.end_distance_m
            and state.end_point_distance_m <= self.goal_tolerance_m
        )

    def _end_of_path(self, state: PathState, events: list[NavEvent]) -> FollowStep:
        """The robot came to the end of the path: success within the goal tolerance, else ABORTED."""
        self.running = False
        no_progress = state.progress_m <= SEGMENT_END_TOLERANCE_M
        if self.at_goal(state):
            reason = "already at the end of the path" if no_progress else SUCCESS_REASON
            return FollowStep(self._stop, True, NavStatus.SUCCESS, reason, events)
        d, tol = state.end_point_distance_m, self.goal_tolerance_m
        off = f"{d:.2f} m from its end point (goal tolerance {tol:.2f} m)"
        if no_progress:
            reason = f"started {'past' if self._past_the_end else 'at'} the end of the path, {off}"
        else:
            reason = f"came to the end of the path {off}"
        return FollowStep(self._stop, True, NavStatus.ABORTED, reason, events)

    def step(self, obs: Observation, dt: float) -> FollowStep:
        """One control cycle of the task (module docstring): supervisors, the local planner, then `drive`;
        the controller's end of path ends the task."""
        if not self.running or self.path is None:
            return FollowStep(self._stop, True, NavStatus.OTHER_ERROR, "no path to follow")
        events: list[NavEvent] = []
        reuse = self._reuse
        state = None if reuse else self._progress(obs)
        for sup in self.supervisors:
            ev = sup.check(obs.t, obs, state)
            if ev is not None:
                kind, reason = ev.kind, ev.reason
                status = SUPERVISOR_STATUS.get(kind, NavStatus.ABORTED)
                events.append(NavEvent(obs.t, Feedback.SUPERVISOR, reason, {"supervisor": kind}))
                self.running = False
                return FollowStep(self._stop, True, status, reason, events)
        if self.local_planner is not None:
            # the controller only sees local paths: the end is where the global path ends
            assert state is not None
            if state.distance_to_goal_m <= self.end_distance_m and (
                self.at_goal(state) or state.distance_to_goal_m <= SEGMENT_END_TOLERANCE_M
            ):
                return self._end_of_path(state, events)
            local = self.plan_local(obs, events)
            if local.goal_reached:
                return self._end_of_path(state, events)
            if local.path is None:
                return FollowStep(self._stop, False, None, local.reason, events)
            if local.path is not self.local_path:
                self.local_path = local.path
                self.use_path(local.path)
                self._goal_beyond(local.path, state)
        out = self.drive(obs, dt, events)
        if state is None:
            ctrl = self.controller
            proj = ctrl.last_projection
            state = self._progress(obs) if proj is None else self._record(obs, proj, ctrl.segment_index)
        if out.status is ControlStatus.END_OF_PATH:
            if self.local_planner is None:
                return self._end_of_path(state, events)
            return FollowStep(self._stop, False, None, "end of the local path", events)
        if out.status is ControlStatus.ERROR:
            self.running = False
            return FollowStep(self._stop, True, NavStatus.OTHER_ERROR, out.reason, events)
        if out.blocked:
            if self.abort_if_obstacle_ahead:
                self.running = False
                return FollowStep(self._stop, True, NavStatus.OBSTACLE, "obstacle ahead", events)
            return FollowStep(out.command, False, None, OBSTACLE_REASON, events)
        return FollowStep(out.command, False, None, "", events)

    # -- the shared cycle: local plan → path → controller → obstacle factor → avoider -------------------
    # (`step` and person following, `gerona.following.system`, both drive with these; what the end of
    # the controller's path means is the caller's decision)
    def use_path(self, path: PathSequence) -> None:
        """Give the controller ``path`` to follow, keeping its desired speed."""
        speed = self.controller.desired_speed_mps
        self.controller.set_path(path)
        self.controller.set_desired_speed(speed)

    def tell_planner_speed(self) -> None:
        """The local planner sizes its steps for the controller's desired speed (the original: "planner
        velocity := goal velocity", original-framework §8.4; without it the planner sized its steps for its
        default 1 m/s)."""
        set_velocity = getattr(self.local_planner, "set_velocity", None)
        if set_velocity is not None:
            set_velocity(self.controller.desired_speed_mps)

    def plan_local(self, obs: Observation, events: list[NavEvent]) -> LocalStep:
        """One call of the local planner: its path, whether it is at the end of its global path, or why it
        has no path (then a ``no_local_plan`` event is added to ``events``)."""
        assert self.local_planner is not None, "called only with a local planner"
        res = self.local_planner.plan(obs, obs.t)
        if getattr(res, "status", None) is LocalPlanStatus.GOAL_REACHED:
            return LocalStep(None, True)
        found: Any = getattr(res, "path", res)  # a LocalPlanResult, or a path from a plain local planner
        if found is None:
            reason = getattr(res, "reason", "") or "no collision-free local path"
            events.append(NavEvent(obs.t, Feedback.NO_LOCAL_PLAN, reason))
            return LocalStep(None, False, reason)
        return LocalStep(found)

    def drive(
        self, obs: Observation, dt: float, events: list[NavEvent], *, speed_limit: SpeedLimit | None = None
    ) -> Drive:
        """The controller's step on its current path, then `guard`. At the controller's end of path and on
        its error the stop is returned at once (status ``END_OF_PATH`` / ``ERROR``): the caller decides what
        that means (the task's end for `step`, "hold" for person following)."""
        out = self.controller.step(obs, dt)
        if out.status is ControlStatus.ERROR:
            return Drive(self._stop, out.status, out.reason or "controller error")
        if out.status is ControlStatus.END_OF_PATH:
            return Drive(self._stop, out.status, out.reason)
        return self.guard(out.command, obs, events, status=out.status, reason=out.reason,
                          speed_limit=speed_limit)  # fmt: skip

    def _narrow(self, cmd: Command, obs: Observation) -> Command:
        """``cmd`` slowed to the narrow-passage speed cap (`gerona.control.speed_clearance`)."""
        p = self.narrow_speed
        assert p is not None
        seg = self.controller.active_segment
        fp = self.robot.footprint
        cap, _ = narrow_speed_cap(p, obs.obstacles, fp.vertices, reverse=seg is not None and not seg.forward,
                                  desired_mps=self.controller.desired_speed_mps)  # fmt: skip
        fast = command_speed(cmd, float(fp.radius))
        return scale_command(cmd, cap / fast) if fast > cap else cmd

    def guard(
        self,
        command: Command,
        obs: Observation,
        events: list[NavEvent],
        *,
        status: ControlStatus = ControlStatus.OKAY,
        reason: str = "",
        speed_limit: SpeedLimit | None = None,
    ) -> Drive:
        """``command`` through the speed limits — the obstacle factor of eq. (5.2) (``obstacle_k_o``), the
        narrow-passage limit (``narrow_speed``), then ``speed_limit`` (the caller's own) — and the collision
        avoider as the last line; an ``obstacle`` event when the avoider starts holding the robot.
        ``status`` and ``reason``: the controller's.

        The avoider's stop is held until the body stands still (`gerona.navigation.held_stop`)."""
        cmd = command
        if self.obstacle_k_o > 0.0 and len(obs.obstacles):
            d, bearing = nearest_obstacle(obs.obstacles)
            seg = self.controller.active_segment
            reverse = seg is not None and not seg.forward  # an obstacle "ahead" is behind the robot
            f = obstacle_factor(self.obstacle_k_o, d, bearing - math.pi if reverse else bearing)
            cmd = scale_command(cmd, f)
        if self.narrow_speed is not None and self.narrow_speed.enabled and len(obs.obstacles):
            cmd = self._narrow(cmd, obs)
        if speed_limit is not None:
            cmd = speed_limit(cmd, obs)
        if self._latch is None:
            return Drive(cmd, status, reason)
        cmd, avoided = self._latch.filter(cmd, obs, self.robot)
        if avoided is not ControlStatus.OBSTACLE:
            self._obstacle_reported = False
            return Drive(cmd, status, reason)
        if not self._obstacle_reported:
            events.append(NavEvent(obs.t, Feedback.OBSTACLE, OBSTACLE_REASON))
            self._obstacle_reported = True
        return Drive(cmd, status, reason, blocked=True)
