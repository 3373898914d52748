"""The actions of ``gerona ros-node``: ``move_base`` (move_base_msgs/MoveBaseAction, as move_base serves it)
and ``navigate_to_goal`` / ``follow_path`` (the original's path_msgs NavigateToGoal / FollowPath, installed
by ``scripts/install-ros.sh``: `gerona.ros.convert.project_messages`): the servers, goal messages →
Navigator tasks, and results / feedback back to the action client.

The servers only queue goal and cancel handles (``enqueue(key, handle)``); the node's control loop turns
them into tasks with `action_task` and answers with `send_result` / `send_feedback` / `reject`.

Terminal states, as move_base's (`goal_state`, the one mapping): SUCCEEDED when the task succeeded;
PREEMPTED when it was cancelled (``<action>/cancel``) or replaced by a new goal (an action goal, a
``move_base_simple/goal`` or a topic task); ABORTED for every other end (no path found, an obstacle, stuck
after recovery, lost path, timeout, stale odometry or tf); REJECTED, at once, for a goal the node cannot
take (a frame tf cannot transform, a NaN / infinite pose, an unsupported goal type).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from enum import StrEnum
from typing import Any

import numpy as np

from gerona.core import Feedback, NavStatus
from gerona.errors import ConfigError
from gerona.navigation import FollowerOptions, NavEvent, NavResult
from gerona.path import Path, PathSequence
from gerona.ros.bridge import Bridge, Task, TaskSource

#: Inbox keys of the actions (a cancel request is ``<key>/cancel``).
ACTION_KEYS = (TaskSource.MOVE_BASE, TaskSource.NAVIGATE_TO_GOAL, TaskSource.FOLLOW_PATH)


class GoalState(StrEnum):
    """The actionlib terminal state of an action goal (`goal_state`)."""

    SUCCEEDED = "succeeded"
    PREEMPTED = "preempted"
    ABORTED = "aborted"


class EndedBy(StrEnum):
    """How a task ended: by itself (its result), a cancel request, or a new task taking over."""

    RESULT = "result"
    CANCEL = "cancel"
    PREEMPT = "preempt"


def goal_state(result: NavResult, ended_by: EndedBy) -> GoalState:
    """The actionlib terminal state of a task that ended. Every status other than success aborts, so new
    failure statuses need no change here."""
    if ended_by is not EndedBy.RESULT:
        return GoalState.PREEMPTED
    return GoalState.SUCCEEDED if result.status is NavStatus.SUCCESS else GoalState.ABORTED


def planner_options_from_msg(opts: Any, planner_name: str) -> dict[str, Any]:
    """path_msgs/PlannerOptions → the Navigator's ``planner_options`` (zero fields mean "default")."""
    out: dict[str, Any] = {}
    if opts.max_search_duration > 0:
        out["time_budget_s"] = float(opts.max_search_duration)
    if opts.goal_dist_threshold > 0:
        out["goal_tolerance_m"] = float(opts.goal_dist_threshold)
    if opts.goal_angle_threshold_degree > 0:
        out["goal_tolerance_rad"] = math.radians(opts.goal_angle_threshold_degree)
    if opts.allow_forward and not opts.allow_backward:
        out["allow_reverse"] = False
    if opts.grow_obstacles and opts.obstacle_growth_radius > 0 and planner_name == "grid":
        out["options"] = {"inflate_m": float(opts.obstacle_growth_radius)}
    return out


def follower_options_from_msg(opts: Any, init_default: str) -> FollowerOptions:
    """path_msgs/FollowerOptions → `FollowerOptions` (velocity 0 = the configured speed)."""
    mode = {0: "stop", 1: "continue"}.get(int(opts.init_mode), init_default)
    v = float(opts.velocity)
    return FollowerOptions(init_mode=mode, velocity_mps=v if v > 0 and math.isfinite(v) else None)


def sequence_from_msg(msg: Any, default_frame: str) -> PathSequence:
    """path_msgs/PathSequence → `PathSequence`: each DirectionalPath is one segment driven as its
    ``forward`` flag says (the poses' orientations are not needed)."""
    frame = msg.header.frame_id or default_frame
    segs = []
    for k, dp in enumerate(msg.paths):
        xy = [(p.pose.position.x, p.pose.position.y) for p in dp.poses]
        if len(xy) < 2:
            raise ConfigError(f"path.paths[{k}] has {len(xy)} pose(s); a segment needs two")
        segs.append(Path(np.asarray(xy, dtype=float), forward=bool(dp.forward), frame=frame))
    if not segs:
        raise ConfigError("path: the PathSequence has no segments")
    return PathSequence(segs)


def action_specs() -> dict[TaskSource, Any]:
    """Action key → its actionlib spec (the ``…Action`` message class)."""
    from move_base_msgs.msg import MoveBaseAction

    from gerona.ros.convert import project_messages

    msgs = project_messages()
    return {
        TaskSource.MOVE_BASE: MoveBaseAction,
        TaskSource.NAVIGATE_TO_GOAL: msgs.NavigateToGoalAction,
        TaskSource.FOLLOW_PATH: msgs.FollowPathAction,
    }


def start_servers(names: dict[TaskSource, str], enqueue: Callable[[str, Any], None]) -> dict[str, Any]:
    """An actionlib server per non-empty name of ``names`` (action key → its name); a goal is queued as
    ``(key, handle)``, a cancel request as ``(key + "/cancel", handle)``."""
    import actionlib

    specs = action_specs()
    servers: dict[str, Any] = {}
    for key in ACTION_KEYS:
        name = names.get(key)
        if not name:
            continue

        def on_goal(handle: Any, key: str = key) -> None:
            enqueue(key, handle)

        def on_cancel(handle: Any, key: str = key) -> None:
            enqueue(key + "/cancel", handle)

        server = actionlib.ActionServer(name, specs[key], on_goal, on_cancel, auto_start=False)
        server.start()
        servers[key] = server
    return servers


def move_base_goal(msg: Any, goal_id: str, stamp: Any) -> Any:
    """A move_base_msgs/MoveBaseActionGoal of a PoseStamped (what move_base does with a
    ``move_base_simple/goal``: it becomes a goal of its own action)."""
    from move_base_msgs.msg import MoveBaseActionGoal

    g = MoveBaseActionGoal()
    g.header.stamp = stamp
    g.goal_id.stamp = stamp
    g.goal_id.id = goal_id
    g.goal.target_pose = msg
    return g


def action_task(
    key: TaskSource, handle: Any, bridge: Bridge, init_mode: str
) -> tuple[Task | None, dict[str, Any]]:
    """Start the task of an action goal on ``bridge`` and accept it; returns the task it preempted and the
    ``accepted`` status payload.

    Raises:
        ConfigError: a goal the node cannot do (not a pose goal, a frame it cannot use, a bad path).
    """
    from gerona.ros.convert import pose_stamped_to_pose

    g = handle.get_goal()
    frame = bridge.working_frame()
    if key is TaskSource.MOVE_BASE:
        goal = pose_stamped_to_pose(g.target_pose, default_frame=frame)
        task = Task(key, handle=handle)
        old = bridge.navigate_to(goal, task)
        info: dict[str, Any] = {"source": key, "goal": list(task.goal.as_tuple()) if task.goal else None}
    elif key is TaskSource.NAVIGATE_TO_GOAL:
        if int(g.goal.type) != 0:
            raise ConfigError("navigate_to_goal: only pose goals (GOAL_TYPE_POSE) are supported")
        goal = pose_stamped_to_pose(g.goal.pose, default_frame=frame)
        task = Task(key, handle=handle)
        old = bridge.navigate_to(
            goal,
            task,
            planner_options=planner_options_from_msg(g.planner_options, bridge.stack.planner_name),
            follower_options=follower_options_from_msg(g.follower_options, init_mode),
            failure_mode="replan" if int(g.failure_mode) == 1 else "abort",
        )
        info = {"source": key, "goal": list(task.goal.as_tuple()) if task.goal else None}
    else:
        seq = sequence_from_msg(g.path, frame)
        old = bridge.follow_path(
            seq, Task(key, handle=handle), follower_options_from_msg(g.follower_options, init_mode)
        )
        info = {"source": key, "path_length_m": seq.total_length}
    handle.set_accepted()
    return old, info


def send_result(
    task: Task, result: NavResult, warn: Callable[..., None], ended_by: EndedBy = EndedBy.RESULT
) -> None:
    """The action result of an ended task (nothing for a topic task), in the state of `goal_state`."""
    if task.handle is None:
        return
    from gerona.ros.convert import FOLLOW_RESULT_CODE, NAV_RESULT_CODE, project_messages

    if task.source is TaskSource.MOVE_BASE:
        from move_base_msgs.msg import MoveBaseResult

        r: Any = MoveBaseResult()
    elif task.source is TaskSource.NAVIGATE_TO_GOAL:
        r = project_messages().NavigateToGoalResult()
        r.reached_goal = result.reached_goal
        r.status = NAV_RESULT_CODE.get(result.status, NAV_RESULT_CODE[NavStatus.OTHER_ERROR])
    else:
        r = project_messages().FollowPathResult()
        r.status = FOLLOW_RESULT_CODE.get(result.status, FOLLOW_RESULT_CODE[NavStatus.OTHER_ERROR])
    h = task.handle
    state = goal_state(result, ended_by)
    try:
        if state is GoalState.PREEMPTED:
            h.set_canceled(r, result.reason)
        elif state is GoalState.SUCCEEDED:
            h.set_succeeded(r, result.reason)
        else:
            h.set_aborted(r, result.reason)
    except Exception as exc:
        warn("gerona ros-node: could not send the action result: %s", exc)


def send_feedback(task: Task | None, ev: NavEvent, debug: Callable[..., None]) -> None:
    """A Navigator event as path_msgs action feedback, if the task is such an action's and the event has
    a code (move_base's feedback is the robot pose: `send_periodic_feedback`)."""
    if task is None or task.handle is None or task.source is TaskSource.MOVE_BASE:
        return
    from gerona.ros.convert import FOLLOW_FEEDBACK_CODE, NAV_FEEDBACK_CODE, project_messages

    msgs = project_messages()
    if task.source is TaskSource.NAVIGATE_TO_GOAL:
        code, fb = NAV_FEEDBACK_CODE.get(ev.kind), msgs.NavigateToGoalFeedback()
    else:
        code, fb = FOLLOW_FEEDBACK_CODE.get(ev.kind), msgs.FollowPathFeedback()
    if code is None:
        return
    fb.status = code
    try:
        task.handle.publish_feedback(fb)
    except Exception as exc:
        debug("feedback not sent: %s", exc)


def send_periodic_feedback(task: Task | None, pose_msg: Any, debug: Callable[..., None]) -> None:
    """The feedback an action sends while its task runs (the node calls it at ``move_base.feedback_rate_hz``):
    move_base's robot pose (``base_position``, a geometry_msgs/PoseStamped), path_msgs' ``MOVING``."""
    if task is None or task.handle is None:
        return
    if task.source is TaskSource.MOVE_BASE:
        from move_base_msgs.msg import MoveBaseFeedback

        fb: Any = MoveBaseFeedback(base_position=pose_msg)
    else:
        from gerona.ros.convert import FOLLOW_FEEDBACK_CODE, NAV_FEEDBACK_CODE, project_messages

        msgs = project_messages()
        if task.source is TaskSource.NAVIGATE_TO_GOAL:
            fb = msgs.NavigateToGoalFeedback(status=NAV_FEEDBACK_CODE[Feedback.MOVING])
        else:
            fb = msgs.FollowPathFeedback(status=FOLLOW_FEEDBACK_CODE[Feedback.MOVING])
    try:
        task.handle.publish_feedback(fb)
    except Exception as exc:
        debug("feedback not sent: %s", exc)


def reject(handle: Any, reason: str, debug: Callable[..., None]) -> None:
    """Reject an action goal the node refused."""
    try:
        handle.set_rejected(None, reason)
    except Exception as exc:
        debug("could not reject the goal: %s", exc)


__all__ = [
    "ACTION_KEYS",
    "EndedBy",
    "GoalState",
    "action_specs",
    "action_task",
    "follower_options_from_msg",
    "goal_state",
    "move_base_goal",
    "planner_options_from_msg",
    "reject",
    "send_feedback",
    "send_periodic_feedback",
    "send_result",
    "sequence_from_msg",
    "start_servers",
]
