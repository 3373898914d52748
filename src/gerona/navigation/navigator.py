"""`Navigator`: the library's facade — follow a path, or navigate to a goal (plan, follow, supervise,
replan) — as a state machine stepped by the caller, the simulator or the ROS bridge (spec §8, §11).

``step(obs, t)`` returns a `NavOutput`: the command for this cycle, the feedback events of the cycle, and the
task's one final `NavResult` on the cycle it ends. Differences from the original (spec §11), on purpose:
replanning also covers a failed *planning* attempt (the original gave up at once), every attempt's reason
is kept, and statuses are never lost on the way up.

States: IDLE → PLANNING → FOLLOWING → (SUCCESS | replan → PLANNING | final status) → IDLE.
Planning runs synchronously inside one ``step`` with its own time budget, at most once per
``replan_period_s``; the command rate is the caller's (every ``step`` produces a command).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from gerona.errors import ConfigError
from gerona.geometry import Pose2D
from gerona.navigation.follower import Follower
from gerona.navigation.status import Attempt, Feedback, NavEvent, NavResult, NavStatus
from gerona.observation import Observation
from gerona.path import PathSequence
from gerona.robots import Command, RobotModel, stop_command


class _State(StrEnum):
    IDLE = "idle"
    PLANNING = "planning"
    FOLLOWING = "following"


@dataclass(frozen=True)
class FollowerOptions:
    """Per-task options: ``init_mode`` ``"stop"`` (brake before a new task) or ``"continue"`` (no braking),
    ``velocity_mps`` (desired speed; None = the controller's), ``abort_if_obstacle_ahead``."""

    init_mode: str = "stop"
    velocity_mps: float | None = None
    abort_if_obstacle_ahead: bool = False

    def __post_init__(self) -> None:
        if self.init_mode not in ("stop", "continue"):
            raise ConfigError(
                f"follower_options.init_mode must be 'stop' or 'continue', got {self.init_mode!r}"
            )
        if self.velocity_mps is not None and not (math.isfinite(self.velocity_mps) and self.velocity_mps > 0):
            raise ConfigError(f"follower_options.velocity_mps must be > 0, got {self.velocity_mps}")


@dataclass
class NavOutput:
    """One cycle's output: the command, the cycle's events, and the final result if the task ended."""

    command: Command
    events: list[NavEvent] = field(default_factory=list)
    result: NavResult | None = None


PlanFn = Callable[[Pose2D, Pose2D, dict[str, Any], Observation], Any]


class Navigator:
    """Plan + follow + supervise + replan (module docstring).

    ``follower`` does the path following; ``plan`` is a callable ``plan(start, goal, options, obs) ->
    PlanResult`` (see :func:`planner_function` for the usual one on an occupancy grid; None: only
    ``follow_path`` is available). ``num_replan_attempts``: attempts after the first with
    ``failure_mode="replan"`` (the original's default 5). ``watchdog_timeout_s``: a pose source that does
    not advance (same time stamp, or no observation) for longer stops the robot and ends the task with
    ``OTHER_ERROR``. ``task_timeout_s``: a task that takes longer ends with ``TIMEOUT``.
    """

    def __init__(
        self,
        robot: RobotModel,
        follower: Follower,
        *,
        plan: PlanFn | None = None,
        num_replan_attempts: int = 5,
        replan_period_s: float = 0.5,
        watchdog_timeout_s: float = 0.5,
        task_timeout_s: float = math.inf,
        control_dt: float = 0.02,
    ) -> None:
        if num_replan_attempts < 0:
            raise ConfigError(f"num_replan_attempts must be >= 0, got {num_replan_attempts}")
        self.robot = robot
        self.follower = follower
        self._plan = plan
        self.num_replan_attempts = num_replan_attempts
        self.replan_period_s = replan_period_s
        self.watchdog_timeout_s = watchdog_timeout_s
        self.task_timeout_s = task_timeout_s
        self.control_dt = control_dt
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
        self._task_start: float | None = None
        self._last_plan_t = -math.inf
        self._last_cmd: Command = self._stop
        self.result: NavResult | None = None

    # -- tasks -------------------------------------------------------------------------------------
    @property
    def active(self) -> bool:
        return self._state is not _State.IDLE

    @property
    def state(self) -> str:
        return self._state.value

    def _preempt(self, t: float | None) -> None:
        if self.active:
            tt = t if t is not None else (self._last_obs_t or 0.0)
            self._pending.append(NavEvent(tt, Feedback.PREEMPTED, "preempted by a new task"))
            self.result = NavResult(NavStatus.ABORTED, "preempted by a new task", tt, tuple(self._attempts))

    def follow_path(self, path: PathSequence, options: FollowerOptions | None = None) -> None:
        """Start following ``path`` (preempts a running task)."""
        self._preempt(None)
        self._begin(options)
        self._goal = None
        self._path = path
        self._failure_mode = "abort"
        self._state = _State.FOLLOWING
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
        """Plan to ``goal`` and follow it; ``failure_mode``: ``"abort"`` or ``"replan"``. Preempts a task."""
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
        if self._options.init_mode == "stop":
            self._last_cmd = self._stop

    def _finish(self, status: NavStatus, reason: str, t: float) -> NavResult:
        self.follower.stop()
        self._state = _State.IDLE
        self._last_cmd = self._stop
        self.result = NavResult(status, reason, t, tuple(self._attempts))
        return self.result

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
            return NavOutput(self._stop, events, self._finish(NavStatus.OTHER_ERROR, reason, t))
        if obs is None:
            return NavOutput(self._stop, events)
        if t - self._task_start > self.task_timeout_s:
            reason = f"task took longer than {self.task_timeout_s:g} s"
            return NavOutput(self._stop, events, self._finish(NavStatus.TIMEOUT, reason, t))
        if self._state is _State.PLANNING:
            return self._planning_step(obs, t, events)
        return self._following_step(obs, t, events)

    def _planning_step(self, obs: Observation, t: float, events: list[NavEvent]) -> NavOutput:
        hold = self._last_cmd if self._options.init_mode == "continue" else self._stop
        if t - self._last_plan_t < self.replan_period_s:
            return NavOutput(hold, events)
        self._last_plan_t = t
        assert self._plan is not None and self._goal is not None
        res = self._plan(obs.pose, self._goal, self._planner_options, obs)
        index = len(self._attempts)
        if getattr(res, "ok", False) and res.path is None:  # the planner's goal test holds at the start
            reason = getattr(res, "reason", "") or "already at the goal"
            self._attempts.append(Attempt(index, "success", NavStatus.SUCCESS, f"planning: {reason}", 0.0))
            return NavOutput(
                self._stop, events, self._finish(NavStatus.SUCCESS, f"already at the goal ({reason})", t)
            )
        if not getattr(res, "ok", False) or res.path is None:
            reason = getattr(res, "reason", "") or "planning failed"
            status = getattr(getattr(res, "status", None), "value", "failed")
            self._attempts.append(Attempt(index, status, None, f"planning: {reason}"))
            return self._failed(t, NavStatus.NO_PATH_FOUND, f"no path found: {reason}", events)
        path: PathSequence = res.path
        self._path = path
        self._attempts.append(Attempt(index, "success", None, "planned", path.total_length))
        events.append(
            NavEvent(
                t,
                Feedback.PATH_READY,
                f"path of {path.total_length:.1f} m",
                {"length_m": path.total_length, "segments": len(path)},
            )
        )
        self.follower.start(path, velocity_mps=self._options.velocity_mps)
        self._state = _State.FOLLOWING
        return NavOutput(hold, events)

    def _following_step(self, obs: Observation, t: float, events: list[NavEvent]) -> NavOutput:
        st = self.follower.step(obs, self.control_dt)
        events.extend(st.events)
        self._last_cmd = st.command
        if not st.done:
            return NavOutput(st.command, events)
        status = st.status or NavStatus.OTHER_ERROR
        if self._attempts:
            last = self._attempts[-1]
            self._attempts[-1] = Attempt(last.index, last.plan_status, status, st.reason, last.path_length_m)
        if status is NavStatus.SUCCESS:
            return NavOutput(
                self._stop, events, self._finish(NavStatus.SUCCESS, st.reason or "goal reached", t)
            )
        return self._failed(t, status, st.reason, events)

    def _failed(self, t: float, status: NavStatus, reason: str, events: list[NavEvent]) -> NavOutput:
        """An attempt failed: replan if allowed and attempts remain, else end with ``status``."""
        if (
            self._failure_mode == "replan"
            and self._goal is not None
            and len(self._attempts) <= self.num_replan_attempts
        ):
            events.append(NavEvent(t, Feedback.REPLAN, f"attempt {len(self._attempts)} failed: {reason}"))
            self._state = _State.PLANNING
            return NavOutput(self._stop, events)
        if self._failure_mode == "replan" and self._goal is not None:
            events.append(NavEvent(t, Feedback.REPLAN_FAILED, f"all {len(self._attempts)} attempts failed"))
        return NavOutput(self._stop, events, self._finish(status, reason, t))


def planner_function(
    planner: Any,
    *,
    grid: Any = None,
    robot: RobotModel | None = None,
    mark_obstacles: bool = True,
    request_defaults: dict[str, Any] | None = None,
) -> PlanFn:
    """The usual ``plan`` callable of a Navigator: ``planner`` (a `gerona.planning.Planner`) on ``grid``, with
    the current obstacle cloud marked into a copy of the grid first (``mark_obstacles``)."""
    from gerona.planning import PlanRequest

    defaults = dict(request_defaults or {})

    def plan(start: Pose2D, goal: Pose2D, options: dict[str, Any], obs: Observation) -> Any:
        g = grid
        if g is not None and mark_obstacles and len(obs.obstacles):
            from gerona.geometry import transform_points
            from gerona.planning.costmap import mark_points

            g = mark_points(g, transform_points(obs.obstacles, obs.pose))
        kw = {**defaults, **options}
        req_opts = kw.pop("options", {})
        req = PlanRequest(start=start, goal=goal, grid=g, robot=robot, options=req_opts, **kw)
        return planner.plan(req)

    return plan
