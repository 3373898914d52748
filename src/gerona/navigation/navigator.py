"""`Navigator`: the library's facade — follow a path, or navigate to a goal (plan, follow, supervise,
replan, recover) — as a state machine stepped by the caller, the simulator or the ROS bridge
(original-framework §8, §11).

``step(obs, t)`` returns a `NavOutput`: the command for this cycle, the feedback events of the cycle, and the
task's one final `NavResult` on the cycle it ends. Differences from the original (original-framework §11), on
purpose: replanning also covers a failed *planning* attempt (the original gave up at once), every attempt's
reason is kept, statuses are never lost on the way up, and blocked progress is never silent (below).

States::

    IDLE → PLANNING → [ROTATING_START] → FOLLOWING → [ALIGNING_GOAL] → SUCCESS → IDLE
                 ↑                           │ blocked
                 └──────── RECOVERING ◄──────┘ (or a final status)

* ROTATING_START: a robot that can turn on the spot (differential, skid-steer, omni) and faces more than
  ``options.start_rotation_threshold_rad`` away from the path's heading turns on the spot first (after
  every new plan, and at the start of a ``follow_path``). A robot that turns about a pivot off its
  reference point (a skid-steered robot's ICR, `rotation_pivot_x`) does so beyond
  ``recovery.rotate_to_path_rad`` already: converging onto the path from a heading error swings its body
  about that pivot just as a turn does, and only the turn is checked. With no room to turn, a navigate
  task plans a manoeuvre from its pose (the kinematic planner, `MANOEUVRE_OPTION`: its motions and turns
  on the spot checked with the footprint about the pivot) and follows that; a ``follow_path`` task, or one
  whose manoeuvre plan failed, follows at once. A car-like robot relies on its plan: the kinematic planner
  plans from its start pose with reverse allowed.
* blocked (while FOLLOWING): the collision box held the robot for ``options.obstacle_stop_s``, the path
  advanced less than ``progress_min_m`` in ``no_progress_timeout_s``, or a supervisor / the avoider's abort
  ended the attempt with OBSTACLE or TIMEOUT. A ``Feedback.BLOCKED`` event says why. With
  ``failure_mode="replan"`` the next behaviour of ``options.recovery.sequence`` runs (RECOVERING:
  `gerona.navigation.recovery`, one ``Feedback.RECOVERY`` event as it starts, one as it ends), then the
  Navigator plans again with the obstacles sensed meanwhile; a plan that fails during recovery is blocked
  progress too; a behaviour other than ``wait`` that failed where the last plan failed (it could not move
  the robot) is followed by the next behaviour, not by a plan that would see what that plan saw. When
  ``rounds`` passes of the sequence or ``timeout_s`` are used up the task ends
  ``NavStatus.BLOCKED`` ("stuck after recovery"). With ``failure_mode="abort"`` (and for ``follow_path``)
  a block ends the task at once: the follower's status (OBSTACLE, TIMEOUT) or BLOCKED.
* ALIGNING_GOAL: at the goal position a robot that can turn on the spot turns to the goal's heading
  (within ``goal_heading_tolerance_rad``); a skid-steered robot, which turns about its ICR, is sent to
  where that turn ends on the goal. A car-like robot ends with its plan's final heading. Every result of
  a navigate task carries ``final_heading_error_rad``.

Planning runs synchronously inside one ``step`` with its own time budget, at most once per
``replan_period_s`` (a plan after a recovery at once); the command rate is the caller's (every ``step``
produces a command).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from gerona.core import Feedback, NavStatus
from gerona.errors import ConfigError
from gerona.geometry import Pose2D, wrap_angle
from gerona.navigation.follower import Follower
from gerona.navigation.motion import can_turn_in_place, rotation_pivot_x
from gerona.navigation.options import NavigatorOptions
from gerona.navigation.plan import MANOEUVRE_OPTION, PlanFn, planner_function
from gerona.navigation.progress import (
    ObstacleMemory,
    ProgressMonitor,
    blocker_points,
    planning_observation,
    same_way,
)
from gerona.navigation.recovery import (
    NO_ROOM_REASON,
    Behaviour,
    Outcome,
    RecoveryContext,
    make_behaviour,
)
from gerona.navigation.retrace import MIN_RETRACE_M, Trail
from gerona.navigation.start import split_legs
from gerona.navigation.start_and_goal import NO_MANOEUVRE_SAME_M, NO_MANOEUVRE_SAME_RAD, StartAndGoal
from gerona.navigation.status import Attempt, NavEvent, NavResult, Recovery
from gerona.navigation.task import (
    AVOIDER_STOP_REASON,
    BLOCKING_STATUSES,
    MAX_MANOEUVRES,
    ODOMETRY_WATCHDOG_S,
    START_REPLAN_M,
    FollowerOptions,
    NavOutput,
)
from gerona.navigation.task import TaskState as _State
from gerona.observation import Observation
from gerona.path import PathSequence
from gerona.robots import Command, RobotModel, stop_command
from gerona.safety.collision_box import CollisionAvoider as CollisionBox


class Navigator(StartAndGoal):
    """Plan + follow + supervise + replan + recover (module docstring).

    ``follower`` does the path following; ``plan`` is a callable ``plan(start, goal, options, obs) ->
    PlanResult`` (see :func:`planner_function` for the usual one on an occupancy grid; None: only
    ``follow_path`` is available). ``num_replan_attempts``: replans after failed attempts with
    ``failure_mode="replan"`` (the original's default 5; recoveries have their own budget).
    ``watchdog_timeout_s``: a pose source that does not advance (same time stamp, or no observation) for
    longer stops the robot and ends the task with ``OTHER_ERROR``. ``task_timeout_s``: a task that takes
    longer ends with ``TIMEOUT``. ``options``: start rotation, goal heading, blocked detection and the
    recovery sequence (`NavigatorOptions`). ``grid``: the static map (an `OccupancyGrid`, None: none), which
    the rotations and the back-up check besides the sensed cloud.
    """

    def __init__(
        self,
        robot: RobotModel,
        follower: Follower,
        *,
        plan: PlanFn | None = None,
        num_replan_attempts: int = 5,
        replan_period_s: float = 0.5,
        watchdog_timeout_s: float = ODOMETRY_WATCHDOG_S,
        task_timeout_s: float = math.inf,
        control_dt: float = 0.02,
        options: NavigatorOptions | None = None,
        grid: Any = None,
    ) -> None:
        if num_replan_attempts < 0:
            raise ConfigError(f"num_replan_attempts must be >= 0, got {num_replan_attempts}")
        if options is not None and not isinstance(options, NavigatorOptions):
            raise ConfigError(f"options must be a NavigatorOptions, got {type(options).__name__}")
        self.robot = robot
        self.follower = follower
        self._plan = plan
        self.num_replan_attempts = num_replan_attempts
        self.replan_period_s = replan_period_s
        self.watchdog_timeout_s = watchdog_timeout_s
        self.task_timeout_s = task_timeout_s
        self.control_dt = control_dt
        self.options = options or NavigatorOptions()
        if follower.narrow_speed is None:  # the follower's own limit, if it has one, else the navigator's
            follower.narrow_speed = self.options.narrow_speed
        self.grid = grid
        if grid is not None and isinstance(follower.avoider, CollisionBox):  # it sees the map when reversing
            follower.avoider.set_map(grid)
        self._stop = stop_command(robot.kinematics)
        self._state = _State.IDLE
        self._goal: Pose2D | None = None
        self._path: PathSequence | None = None
        self._options = FollowerOptions()
        self._planner_options: dict[str, Any] = {}
        self._failure_mode = "abort"
        self._attempts: list[Attempt] = []
        self._pending: list[NavEvent] = []
        self._last_obs_t: float | None = None
        self._last_good_t: float | None = None
        self._last_pose: Pose2D | None = None
        self._last_obs: Observation | None = None
        self._task_start: float | None = None
        self._last_plan_t = -math.inf
        self._last_cmd: Command = self._stop
        self._memory = ObstacleMemory(self.options.recovery.memory_s)
        self._trail = Trail(rotation_pivot_x(robot), self.options.recovery.retrace_distance_m)
        self._reset_task_state()
        self.result: NavResult | None = None

    def _reset_task_state(self) -> None:
        self._monitor: ProgressMonitor | None = None
        self._behaviour: Behaviour | None = None
        self._behaviour_t0 = 0.0
        self._recoveries: list[Recovery] = []
        self._replans = 0
        self._episode_t0: float | None = None  # first block of the current blocked episode
        self._episode_used = 0  # recoveries used in it
        self._episode_goal_m = math.inf  # distance to the goal at the episode's first block
        self._next_recovery = 0  # index into the sequence (round-robin)
        self._start_pending = False  # follow_path: decide on the start rotation at the first step
        self._approaches = 0  # goal approaches made
        self._turned_for_plan = False  # the start rotation moved the robot off its path: planned again
        self._start_turns = 0  # start rotations made again after such a plan (`_turn_again`)
        self._manoeuvre = 0  # manoeuvre plans asked for (no room to turn at the start): at most one a plan
        self._no_manoeuvre_at: Pose2D | None = None  # where the last manoeuvre plan found none
        self._plan_extra: dict[str, Any] = {}  # options of the next plan only (the manoeuvre request)
        self._legs: list[PathSequence] = []  # the legs of the plan still to follow after the current one
        self._manoeuvre_plan = False  # the current plan is a manoeuvre
        self._blockers = np.zeros((0, 2))  # world points that stopped the robot in this blocked episode
        self._blocked_path: PathSequence | None = None  # the path the robot was blocked on
        self._same_way_followed = False  # a replan of the blocked way was followed in this episode
        self._failed_plan: tuple[Pose2D, str] | None = None  # where the last plan failed, and why

    # -- tasks -------------------------------------------------------------------------------------
    @property
    def active(self) -> bool:
        return self._state is not _State.IDLE

    @property
    def state(self) -> str:
        return self._state.value

    @property
    def current_path(self) -> PathSequence | None:
        """The path of the running (or last) task: the one being followed, replaced at each new plan
        (`Feedback.PATH_READY`); None before the first."""
        return self._path

    @property
    def recoveries(self) -> tuple[Recovery, ...]:
        """The recovery behaviours used by the running (or last) task."""
        return tuple(self._recoveries)

    def _preempt(self, t: float | None) -> None:
        if self.active:
            tt = t if t is not None else (self._last_obs_t or 0.0)
            self._pending.append(NavEvent(tt, Feedback.PREEMPTED, "preempted by a new task"))
            self.result = self._result(NavStatus.ABORTED, "preempted by a new task", tt)

    def follow_path(self, path: PathSequence, options: FollowerOptions | None = None) -> None:
        """Start following ``path`` (preempts a running task)."""
        self._preempt(None)
        self._begin(options)
        self._goal = None
        self._path = path
        self._failure_mode = "abort"
        self._state = _State.ROTATING_START
        self._start_pending = True
        self.follower.start(path, velocity_mps=self._options.velocity_mps)
        self._pending.append(NavEvent(self._last_obs_t or 0.0, Feedback.PATH_READY, "path given"))

    def navigate_to(
        self,
        goal: Pose2D,
        *,
        planner_options: dict[str, Any] | None = None,
        follower_options: FollowerOptions | None = None,
        failure_mode: str = "abort",
    ) -> None:
        """Plan to ``goal`` and follow it; ``failure_mode``: ``"abort"`` or ``"replan"`` (replans and
        recoveries). Preempts a running task."""
        if self._plan is None:
            raise ConfigError("navigate_to needs a planner: build the Navigator with plan=...")
        if failure_mode not in ("abort", "replan"):
            raise ConfigError(f"failure_mode must be 'abort' or 'replan', got {failure_mode!r}")
        self._preempt(None)
        self._begin(follower_options)
        self._goal = goal
        self._planner_options = dict(planner_options or {})
        self._failure_mode = failure_mode
        self._state = _State.PLANNING
        self._last_plan_t = -math.inf

    def cancel(self, t: float | None = None) -> NavResult | None:
        """Stop the running task; its result is ``ABORTED`` ("cancelled")."""
        if not self.active:
            return None
        tt = t if t is not None else (self._last_obs_t or 0.0)
        self._pending.append(NavEvent(tt, Feedback.CANCELLED, "cancelled"))
        return self._finish(NavStatus.ABORTED, "cancelled", tt)

    def _begin(self, options: FollowerOptions | None) -> None:
        self._options = options or FollowerOptions()
        self._attempts = []
        self._task_start = None  # (``result`` keeps the last ended task's result, a preempted one too)
        self._reset_task_state()
        if self._options.init_mode == "stop":
            self._last_cmd = self._stop

    def _heading_error(self) -> float | None:
        if self._goal is None or self._last_pose is None:
            return None
        return abs(wrap_angle(self._goal.yaw - self._last_pose.yaw))

    def _result(self, status: NavStatus, reason: str, t: float) -> NavResult:
        return NavResult(
            status, reason, t, tuple(self._attempts), tuple(self._recoveries), self._heading_error()
        )

    def _finish(self, status: NavStatus, reason: str, t: float) -> NavResult:
        self.follower.stop()
        self._state = _State.IDLE
        self._behaviour = None
        self._last_cmd = self._stop
        self.result = self._result(status, reason, t)
        return self.result

    def _end(self, status: NavStatus, reason: str, t: float, events: list[NavEvent]) -> NavOutput:
        return NavOutput(self._stop, events, self._finish(status, reason, t))

    # -- the cycle ---------------------------------------------------------------------------------
    def step(self, obs: Observation | None, t: float) -> NavOutput:
        """One cycle at time ``t`` (s) with the latest observation (None: nothing new arrived)."""
        events, self._pending = self._pending, []
        if not self.active:
            return NavOutput(self._stop, events)
        if self._task_start is None:
            self._task_start = t
        # odometry watchdog: the pose must advance in time
        fresh = obs is not None and (self._last_obs_t is None or obs.t > self._last_obs_t)
        if fresh:
            assert obs is not None
            self._last_obs_t = obs.t
            self._last_good_t = t
        elif self._last_good_t is None:
            self._last_good_t = t
        if t - (self._last_good_t or t) > self.watchdog_timeout_s:
            reason = (
                f"odometry stale for {t - (self._last_good_t or t):.2f} s (> {self.watchdog_timeout_s} s)"
            )
            events.append(NavEvent(t, Feedback.WATCHDOG, reason))
            return self._end(NavStatus.OTHER_ERROR, reason, t, events)
        if obs is None:
            return NavOutput(self._stop, events)
        self._last_pose, self._last_obs = obs.pose, obs
        self._memory.add(obs, t)
        if self._behaviour is None or self._behaviour.name != "retrace":  # a retrace drives the trail back
            self._trail.add(obs.pose)
        if t - self._task_start > self.task_timeout_s:
            return self._end(NavStatus.TIMEOUT, f"task took longer than {self.task_timeout_s:g} s", t, events)
        if self._state is _State.PLANNING:
            return self._planning_step(obs, t, events)
        if self._state is _State.FOLLOWING:
            return self._following_step(obs, t, events)
        if self._state is _State.ROTATING_START and self._start_pending:
            self._start_pending = False
            assert self._path is not None
            self._start_path(self._path, obs, t, events)
            if self._state is _State.FOLLOWING:
                return self._following_step(obs, t, events)
        return self._behaviour_step(obs, t, events)

    # -- planning ------------------------------------------------------------------------------------
    def _planning_obs(self, obs: Observation, t: float) -> Observation:
        """The observation the planner marks (`planning_observation`; in a blocked episode only)."""
        if self._episode_t0 is None:
            return obs
        return planning_observation(obs, self._memory.points(t), self._blockers, self.robot.footprint.radius)

    def _planning_step(self, obs: Observation, t: float, events: list[NavEvent]) -> NavOutput:
        hold = self._last_cmd if self._options.init_mode == "continue" else self._stop
        if t - self._last_plan_t < self.replan_period_s:
            return NavOutput(hold, events)
        self._last_plan_t = t
        assert self._plan is not None and self._goal is not None
        extra, self._plan_extra = self._plan_extra, {}
        self._manoeuvre_plan = bool(extra)
        opts = {**self._planner_options, **extra}
        res = self._plan(obs.pose, self._goal, opts, self._planning_obs(obs, t))
        if extra and not (res.ok and res.path is not None) and self._path is not None:
            # no manoeuvre found: the turn the path needs does not fit, so the path is not followed either
            events.append(NavEvent(t, Feedback.ROTATING, f"no manoeuvre: {res.reason}"))
            self._no_manoeuvre_at = obs.pose
            return self._unturned(obs, t, events, f"no manoeuvre: {res.reason}")
        index = len(self._attempts)
        if res.ok and res.path is None:  # the planner's goal test holds at the start
            reason = res.reason or "already at the goal"
            self._attempts.append(Attempt(index, "success", NavStatus.SUCCESS, f"planning: {reason}", 0.0))
            return self._arrived(obs, t, events, f"already at the goal ({reason})")
        if not res.ok or res.path is None:
            reason = res.reason or "planning failed"
            status = res.status.value
            self._attempts.append(Attempt(index, status, None, f"planning: {reason}"))
            self._failed_plan = (obs.pose, f"{status}: {reason}")
            if self._episode_t0 is not None:  # planning again after a recovery: still blocked
                return self._blocked(t, f"no path around the obstacle: {reason}", events, after_plan=True)
            return self._failed(t, NavStatus.NO_PATH_FOUND, f"no path found: {reason}", events)
        self._failed_plan = None
        path: PathSequence = self._icr_compensated(res.path, obs, t)
        self._attempts.append(Attempt(index, "success", None, "planned", path.total_length))
        last = self._recoveries[-1].behaviour if self._recoveries and self._episode_t0 is not None else ""
        blocked = self._blocked_path
        if last in ("replan", "retrace") and blocked is not None and same_way(path, blocked):
            if self._same_way_followed:  # the replan changed nothing again: the next recovery step
                why = "the new plan takes the way that was blocked"
                return self._blocked(t, why, events, after_plan=True)
            self._same_way_followed = True  # once: what blocked it may have gone
        self._legs = [path]
        if can_turn_in_place(self.robot):  # a turn on the spot between two segments: a leg each
            self._legs = split_legs(path, self.options.recovery.rotate_to_path_rad)
        self._next_leg(obs, t, events)
        return NavOutput(hold, events)

    def _next_leg(self, obs: Observation, t: float, events: list[NavEvent]) -> None:
        """Start the next leg of the plan (its turn on the spot first, `_start_path`)."""
        path = self._legs.pop(0)
        self._path = path
        events.append(
            NavEvent(
                t,
                Feedback.PATH_READY,
                f"path of {path.total_length:.1f} m",
                {"length_m": path.total_length, "segments": len(path), "legs_left": len(self._legs)},
            )
        )
        self._start_follower(path)
        self._start_path(path, obs, t, events)

    def _start_follower(self, path: PathSequence) -> None:
        """Start the follower on ``path``: a navigate task ends following within the goal tolerance."""
        tol = self.options.goal_tolerance_m if self._goal is not None else None
        self.follower.start(path, velocity_mps=self._options.velocity_mps, goal_tolerance_m=tol)

    def _follow(self, path: PathSequence, t: float, *, restart: bool) -> None:
        if restart:  # after a rotation: the follower's supervisors and controller start afresh
            self._start_follower(path)
        o = self.options
        self._monitor = ProgressMonitor(
            path,
            t,
            obstacle_stop_s=o.obstacle_stop_s,
            no_progress_s=o.no_progress_timeout_s,
            progress_min_m=o.progress_min_m,
        )
        self._state = _State.FOLLOWING

    # -- following -----------------------------------------------------------------------------------
    def _following_step(self, obs: Observation, t: float, events: list[NavEvent]) -> NavOutput:
        st = self.follower.step(obs, self.control_dt)
        events.extend(st.events)
        self._last_cmd = st.command
        state = self.follower.state
        if not st.done and self._goal is not None and state is not None and self.follower.at_goal(state):
            # within the goal tolerance at the end of the path: the speed law's goal term would only crawl on
            self.follower.stop()
            self._set_follow_status(NavStatus.SUCCESS, "reached the end of the path")
            return self._arrived(obs, t, events, "reached the end of the path")
        if not st.done:
            assert self._monitor is not None
            obstacle = st.reason == AVOIDER_STOP_REASON or any(e.kind is Feedback.OBSTACLE for e in st.events)
            why = self._monitor.update(obs, t, obstacle=obstacle)
            if why is not None:
                return self._blocked(t, why, events)
            reset_m = self.options.recovery.reset_distance_m
            moving_again = self._monitor.travelled_m >= reset_m and self._goal_distance(obs) <= (
                self._episode_goal_m - reset_m
            )  # progress towards the goal, not a detour round it (move_base's oscillation reset)
            if self._episode_t0 is not None and moving_again:  # a later block gets the whole sequence
                self._episode_t0, self._episode_used, self._next_recovery = None, 0, 0
                self._blockers, self._blocked_path, self._same_way_followed = np.zeros((0, 2)), None, False
                self._episode_goal_m = math.inf
            return NavOutput(st.command, events)
        status = st.status or NavStatus.OTHER_ERROR
        self._set_follow_status(status, st.reason)
        if status is NavStatus.SUCCESS:
            return self._arrived(obs, t, events, st.reason or "goal reached")
        if status is NavStatus.ABORTED and self._goal is not None and can_turn_in_place(self.robot):
            d = math.hypot(self._goal.x - obs.pose.x, self._goal.y - obs.pose.y)
            at_end = state is not None and state.distance_to_goal_m <= self.follower.end_distance_m
            if at_end and d <= self.options.goal_approach_max_m:  # came to the end of the path beside it
                return self._arrived(obs, t, events, st.reason)
        if status in BLOCKING_STATUSES:
            return self._blocked(t, st.reason, events, status=status)
        return self._failed(t, status, st.reason, events)

    def _set_follow_status(self, status: NavStatus, reason: str) -> None:
        if self._attempts:
            last = self._attempts[-1]
            self._attempts[-1] = Attempt(last.index, last.plan_status, status, reason, last.path_length_m)

    def _failed(self, t: float, status: NavStatus, reason: str, events: list[NavEvent]) -> NavOutput:
        """An attempt failed: replan if allowed and attempts remain, else end with ``status``."""
        replan = self._failure_mode == "replan" and self._goal is not None
        if replan and self._replans < self.num_replan_attempts:
            self._replans += 1
            events.append(NavEvent(t, Feedback.REPLAN, f"attempt {len(self._attempts)} failed: {reason}"))
            self._state = _State.PLANNING
            return NavOutput(self._stop, events)
        if replan:
            events.append(NavEvent(t, Feedback.REPLAN_FAILED, f"all {len(self._attempts)} attempts failed"))
        return self._end(status, reason, t, events)

    # -- blocked progress and recovery ---------------------------------------------------------------
    def _blocked(
        self,
        t: float,
        reason: str,
        events: list[NavEvent],
        *,
        status: NavStatus | None = None,
        after_plan: bool = False,
    ) -> NavOutput:
        """Progress is blocked: say so, then run the next recovery behaviour, or end the task."""
        self.follower.stop()
        events.append(NavEvent(t, Feedback.BLOCKED, reason))
        if status is None and not after_plan:
            self._set_follow_status(NavStatus.BLOCKED, reason)
        if not after_plan and self._last_obs is not None and self._path is not None:
            ctx = self._context()  # what stopped it is marked into the next plans (`blocker_points`)
            found = blocker_points(self._last_obs, self.robot.footprint, forward=ctx.forward)
            self._blockers = np.concatenate((self._blockers, found))
            self._blocked_path = self._path
        rec = self.options.recovery
        if not (rec.enabled and self._failure_mode == "replan" and self._goal is not None):
            return self._end(status or NavStatus.BLOCKED, reason, t, events)
        if self._episode_t0 is None:
            self._episode_t0 = t
            self._episode_goal_m = self._goal_distance(None)
        name = self._next_behaviour(skip_replan=after_plan)
        if name is None or t - self._episode_t0 > rec.timeout_s:
            used = len(self._recoveries)
            events.append(NavEvent(t, Feedback.REPLAN_FAILED, f"stuck after {used} recoveries"))
            return self._end(NavStatus.BLOCKED, f"stuck after recovery ({used} used): {reason}", t, events)
        behaviour = make_behaviour(name, self._context())
        self._run(_State.RECOVERING, behaviour, t)
        self._manoeuvre = 0  # the plan after it may ask for a manoeuvre again
        n, total = self._episode_used, rec.max_recoveries
        events.append(
            NavEvent(t, Feedback.RECOVERY, f"recovering: {name} ({n}/{total}): {reason}",
                     {"behaviour": name, "outcome": "started", "index": n})
        )  # fmt: skip
        return NavOutput(self._stop, events)

    def _failed_here(self, pose: Pose2D) -> bool:
        """The last plan failed from (nearly) ``pose`` (within the manoeuvre check's 5 cm and 0.1 rad)."""
        f = self._failed_plan
        if f is None or math.hypot(pose.x - f[0].x, pose.y - f[0].y) >= NO_MANOEUVRE_SAME_M:
            return False
        return abs(wrap_angle(pose.yaw - f[0].yaw)) < NO_MANOEUVRE_SAME_RAD

    def _goal_distance(self, obs: Observation | None) -> float:
        """Distance (m) from the robot (``obs``, else the last pose seen) to the goal; inf without one."""
        pose = obs.pose if obs is not None else self._last_pose
        if self._goal is None or pose is None:
            return math.inf
        return math.hypot(self._goal.x - pose.x, self._goal.y - pose.y)

    def _next_behaviour(self, *, skip_replan: bool) -> str | None:
        """The next behaviour of the round-robin that applies (a rotation needs a robot that turns on the
        spot; a replan right after a failed plan is skipped); None when the budget is used up."""
        rec = self.options.recovery
        while self._episode_used < rec.max_recoveries:
            name = rec.sequence[self._next_recovery % len(rec.sequence)]
            self._next_recovery += 1
            if self._inapplicable(name, skip_replan):
                if all(self._inapplicable(s, skip_replan) for s in rec.sequence):
                    return None
                continue
            self._episode_used += 1
            return name
        return None

    def _inapplicable(self, name: str, skip_replan: bool) -> bool:
        return ((name == "rotate" and not can_turn_in_place(self.robot)) or (name == "replan" and skip_replan)
                or (name == "retrace" and self._trail.driven_m < MIN_RETRACE_M))  # fmt: skip

    def _context(self) -> RecoveryContext:
        forward = True
        if self._path is not None:
            seg = self._monitor.segment_index if self._monitor is not None else 0
            forward = self._path[min(seg, len(self._path) - 1)].forward
        mem = self._memory.points(self._last_obs_t or 0.0) if self._last_obs_t is not None else None
        return RecoveryContext(self.robot, self.options, memory_xy=mem, grid=self.grid, forward=forward,
                               trail=self._trail, avoider=self.follower.avoider)

    def _run(self, state: _State, behaviour: Behaviour, t: float) -> None:
        self._state, self._behaviour, self._behaviour_t0 = state, behaviour, t

    def _behaviour_step(self, obs: Observation, t: float, events: list[NavEvent]) -> NavOutput:
        """ROTATING_START, RECOVERING, ALIGNING_GOAL: step the behaviour; on its end go on."""
        b = self._behaviour
        assert b is not None
        out = b.step(obs, t)
        if not out.done:
            return NavOutput(out.command, events)
        self._behaviour = None
        if self._state is _State.ROTATING_START:
            what = "given up" if out.status is Outcome.FAILED else "done"
            details = {"outcome": out.status.value}
            events.append(NavEvent(t, Feedback.ROTATING, f"start rotation {what}: {out.reason}", details))
            assert self._path is not None
            if out.reason == NO_ROOM_REASON and self._goal is not None and self._manoeuvre < MAX_MANOEUVRES \
                    and not self._manoeuvre_failed_here(obs.pose):  # fmt: skip
                self._manoeuvre += 1  # plan a manoeuvre from this pose
                self._plan_extra = {MANOEUVRE_OPTION: True}
                self._state, self._last_plan_t = _State.PLANNING, -math.inf
                return NavOutput(self._stop, events)
            if out.reason == NO_ROOM_REASON:
                why = "no manoeuvre from this pose" if self._goal is not None else "a path to follow, no goal"
                return self._unturned(obs, t, events, why)
            off = self._path[0].distance_to(obs.pose.x, obs.pose.y)
            if self._goal is not None and off > START_REPLAN_M and not self._turned_for_plan:
                # a skid-steered robot turned about its ICR and left the path's start: plan from here
                self._turned_for_plan = True
                self._state, self._last_plan_t = _State.PLANNING, -math.inf
                return NavOutput(self._stop, events)
            self._follow(self._path, t, restart=True)
            return NavOutput(self._stop, events)
        if self._state is _State.ALIGNING_GOAL:
            return self._goal_step_done(out, obs, t, events)
        # RECOVERING: record it, then plan again at once
        self._recoveries.append(Recovery(self._behaviour_t0, b.name, out.status.value, out.reason))
        events.append(
            NavEvent(t, Feedback.RECOVERY, f"{b.name} {out.status.value}: {out.reason}",
                     {"behaviour": b.name, "outcome": out.status.value})
        )  # fmt: skip
        if out.status is Outcome.FAILED and b.name != "wait" and self._failed_here(obs.pose):
            # the behaviour could not move the robot from where the last plan failed: the next one
            assert self._failed_plan is not None
            why = f"no path around the obstacle: {self._failed_plan[1]} (the robot did not move)"
            return self._blocked(t, why, events, after_plan=True)
        self._state = _State.PLANNING
        self._last_plan_t = -math.inf
        return NavOutput(self._stop, events)


__all__ = ["FollowerOptions", "NavOutput", "Navigator", "PlanFn", "planner_function"]
