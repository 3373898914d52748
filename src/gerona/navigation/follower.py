"""`Follower`: one path-following task — controller, optional local planner, collision avoider and
supervisors, stepped once per control cycle (the original's path_follower cycle, spec §8.4).

Per step: supervisors (may end the task), the local planner (its own replanning period; the controller
follows the local path), the controller, the obstacle speed factor of eq. (5.2) on top of the
controller's own speed law, and the collision avoider as the last line (stop + ``OBSTACLE``). The
statuses are returned directly (the original lost them, spec §8.4 quirk).

With a local planner: at :meth:`Follower.start` the planner's velocity is set to the controller's desired
speed (the original: "planner velocity := goal velocity", spec §8.4; without it the planner sized its
steps for its default 1 m/s); and on every new local path the controller is told how much of the global
path lies beyond its end, so that the goal term of its speed law (eq. 3.8) brakes for the real goal, not
for the end of each 2–4 m local path (≈ 11 % of the speed at 2.5 m/s; `Controller.set_goal_beyond`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from gerona.control import Controller, ControlStatus
from gerona.control.speed import nearest_obstacle, obstacle_factor
from gerona.navigation.status import Feedback, NavEvent, NavStatus
from gerona.observation import Observation
from gerona.path import PathSequence, Projector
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


@dataclass(frozen=True)
class PathState:
    """What supervisors see: the global path, the active global segment, progress along the sequence (m)."""

    path: PathSequence
    segment_index: int
    s_total: float
    distance_to_goal_m: float


def scale_command(cmd: Command, f: float) -> Command:
    """A command slowed by factor f ∈ [0, 1], keeping its curvature (v and ω together)."""
    if f >= 1.0:
        return cmd
    t = type(cmd)
    if t is VelocityCommand:
        return VelocityCommand(cmd.v * f, cmd.omega * f)  # type: ignore[union-attr]
    if t is TrackCommand:
        return TrackCommand(cmd.v_left * f, cmd.v_right * f)  # type: ignore[union-attr]
    if t is OmniCommand:
        return OmniCommand(cmd.vx * f, cmd.vy * f, cmd.omega * f)  # type: ignore[union-attr]
    return cmd._replace(v=cmd.v * f)  # type: ignore[union-attr]  # steered: speed only


class Follower:
    """Follow a `PathSequence` with ``controller``; see the module docstring for the cycle.

    ``obstacle_k_o`` (m) is the k_o of eq. (5.2) (0 disables the factor); ``goal_tolerance_m`` ends the task
    when a local planner is used (the controller then only sees local paths).
    """

    def __init__(
        self,
        robot: RobotModel,
        controller: Controller,
        *,
        local_planner: Any | None = None,
        avoider: Any | None = None,
        supervisors: tuple[Any, ...] = (),
        obstacle_k_o: float = 0.0,
        abort_if_obstacle_ahead: bool = False,
        goal_tolerance_m: float = 0.15,
    ) -> None:
        self.robot = robot
        self.controller = controller
        self.local_planner = local_planner
        self.avoider = avoider
        self.supervisors = tuple(supervisors)
        self.obstacle_k_o = obstacle_k_o
        self.abort_if_obstacle_ahead = abort_if_obstacle_ahead
        self.goal_tolerance_m = goal_tolerance_m
        self._stop = stop_command(robot.kinematics)
        self.path: PathSequence | None = None
        self.local_path: PathSequence | None = None
        self._seg = 0
        self._proj: Projector | None = None
        self._offsets: list[float] = [0.0]
        self._obstacle_reported = False
        self.running = False

    # -- lifecycle ---------------------------------------------------------------------------------
    def start(self, path: PathSequence, *, velocity_mps: float | None = None) -> None:
        """Begin following ``path`` (a new task; supervisors and planners are reset)."""
        self.path = path
        self.running = True
        if velocity_mps is not None:
            self.controller.set_desired_speed(velocity_mps)
        self._seg = 0
        self._proj = Projector(path[0])
        acc = [0.0]
        for seg in path:
            acc.append(acc[-1] + seg.length)
        self._offsets = acc
        self._obstacle_reported = False
        self.local_path = None
        for sup in self.supervisors:
            sup.reset(path)
        if self.local_planner is not None:
            self.local_planner.set_global_path(path)
            set_velocity = getattr(self.local_planner, "set_velocity", None)
            if set_velocity is not None:  # the original: planner velocity := goal velocity (spec §8.4)
                set_velocity(self.controller.desired_speed_mps)
        else:
            self.controller.set_path(path)

    def stop(self) -> None:
        self.running = False

    def _goal_beyond(self, local: PathSequence, state: PathState) -> None:
        """Tell the controller how far the goal lies beyond the end of the local path: its speed law's goal
        term (eq. 3.8) otherwise takes the end of every 2–4 m local path for the goal and brakes for it."""
        self.controller.set_goal_beyond(max(0.0, state.distance_to_goal_m - local.total_length))

    # -- the cycle ---------------------------------------------------------------------------------
    def _progress(self, obs: Observation) -> PathState:
        assert self.path is not None and self._proj is not None
        p = obs.pose
        proj = self._proj.update(p.x, p.y, p.yaw)
        while (proj.at_end or proj.distance_to_end <= 0.05) and self._seg + 1 < len(self.path):
            self._seg += 1
            self._proj = Projector(self.path[self._seg])
            proj = self._proj.update(p.x, p.y, p.yaw)
        s_total = self._offsets[self._seg] + proj.s
        return PathState(self.path, self._seg, s_total, self._offsets[-1] - s_total)

    def step(self, obs: Observation, dt: float) -> FollowStep:
        """One control cycle (module docstring)."""
        if not self.running or self.path is None:
            return FollowStep(self._stop, True, NavStatus.OTHER_ERROR, "no path to follow")
        events: list[NavEvent] = []
        state = self._progress(obs) if (self.supervisors or self.local_planner is not None) else None
        for sup in self.supervisors:
            ev = sup.check(obs.t, obs, state)
            if ev is not None:
                kind = getattr(ev, "kind", "supervisor")
                reason = getattr(ev, "reason", str(ev))
                status = SUPERVISOR_STATUS.get(kind, NavStatus.ABORTED)
                events.append(NavEvent(obs.t, Feedback.SUPERVISOR, reason, {"supervisor": kind}))
                self.running = False
                return FollowStep(self._stop, True, status, reason, events)
        if self.local_planner is not None:
            assert state is not None
            if state.distance_to_goal_m <= self.goal_tolerance_m:
                self.running = False
                return FollowStep(self._stop, True, NavStatus.SUCCESS, "reached the goal", events)
            res = self.local_planner.plan(obs, obs.t)
            if getattr(res, "status", None) == "goal_reached":
                self.running = False
                return FollowStep(self._stop, True, NavStatus.SUCCESS, "reached the goal", events)
            local = getattr(res, "path", res)
            if local is None:
                reason = getattr(res, "reason", "") or "no collision-free local path"
                events.append(NavEvent(obs.t, Feedback.NO_LOCAL_PLAN, reason))
                return FollowStep(self._stop, False, None, reason, events)
            if local is not self.local_path:
                self.local_path = local
                speed = self.controller.desired_speed_mps
                self.controller.set_path(local)
                self.controller.set_desired_speed(speed)
                self._goal_beyond(local, state)
        out = self.controller.step(obs, dt)
        if out.status is ControlStatus.REACHED_GOAL:
            if self.local_planner is None:
                self.running = False
                return FollowStep(self._stop, True, NavStatus.SUCCESS, "reached the goal", events)
            return FollowStep(self._stop, False, None, "end of the local path", events)
        if out.status is ControlStatus.ERROR:
            self.running = False
            return FollowStep(
                self._stop, True, NavStatus.OTHER_ERROR, out.reason or "controller error", events
            )
        cmd = out.command
        if self.obstacle_k_o > 0.0 and len(obs.obstacles):
            d, bearing = nearest_obstacle(obs.obstacles)
            seg = self.controller.active_segment
            reverse = seg is not None and not seg.forward  # an obstacle "ahead" is behind the robot
            f = obstacle_factor(self.obstacle_k_o, d, bearing - math.pi if reverse else bearing)
            cmd = scale_command(cmd, f)
        if self.avoider is not None:
            cmd, status = self.avoider.filter(cmd, obs, self.robot)
            if status is ControlStatus.OBSTACLE:
                if not self._obstacle_reported:
                    events.append(NavEvent(obs.t, Feedback.OBSTACLE, "obstacle in the collision box"))
                    self._obstacle_reported = True
                if self.abort_if_obstacle_ahead:
                    self.running = False
                    return FollowStep(self._stop, True, NavStatus.OBSTACLE, "obstacle ahead", events)
                return FollowStep(cmd, False, None, "obstacle in the collision box", events)
            self._obstacle_reported = False
        return FollowStep(cmd, False, None, "", events)
