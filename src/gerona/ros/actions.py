"""The ``navigate_to_goal`` and ``follow_path`` actions of ``gerona ros-node`` (the original's path_msgs
NavigateToGoal / FollowPath, generated at runtime: `gerona.ros.convert.runtime_messages`): the servers,
goal messages → Navigator tasks, and results / feedback back to the action client.

The servers only queue goal and cancel handles (``enqueue(key, handle)``); the node's control loop turns
them into tasks with `action_task` and answers with `send_result` / `send_feedback` / `reject`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from gerona.errors import ConfigError
from gerona.navigation import FollowerOptions, NavEvent, NavResult, NavStatus
from gerona.path import Path, PathSequence
from gerona.ros.bridge import Bridge, Task

#: Inbox keys of the two actions (a cancel request is ``<key>/cancel``).
ACTION_KEYS = ("navigate_to_goal", "follow_path")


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


def start_servers(names: dict[str, str], enqueue: Callable[[str, Any], None]) -> dict[str, Any]:
    """An actionlib server per non-empty name of ``names`` (``navigate_to_goal`` / ``follow_path`` → topic);
    a goal is queued as ``(key, handle)``, a cancel request as ``(key + "/cancel", handle)``."""
    import actionlib

    from gerona.ros.convert import runtime_messages

    msgs = runtime_messages()
    specs = {"navigate_to_goal": msgs.NavigateToGoalAction, "follow_path": msgs.FollowPathAction}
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


def action_task(key: str, handle: Any, bridge: Bridge, init_mode: str) -> tuple[Task | None, dict[str, Any]]:
    """Start the task of an action goal on ``bridge`` and accept it; returns the task it preempted and the
    ``accepted`` status payload.

    Raises:
        ConfigError: a goal the node cannot do (not a pose goal, a frame it cannot use, a bad path).
    """
    from gerona.ros.convert import pose_stamped_to_pose

    g = handle.get_goal()
    frame = bridge.frame or "map"
    if key == "navigate_to_goal":
        if int(g.goal.type) != 0:
            raise ConfigError("navigate_to_goal: only pose goals (GOAL_TYPE_POSE) are supported")
        goal = pose_stamped_to_pose(g.goal.pose, default_frame=frame)
        old = bridge.navigate_to(
            goal,
            Task(key, handle=handle),
            planner_options=planner_options_from_msg(g.planner_options, bridge.stack.planner_name),
            follower_options=follower_options_from_msg(g.follower_options, init_mode),
            failure_mode="replan" if int(g.failure_mode) == 1 else "abort",
        )
        info: dict[str, Any] = {"source": key, "goal": list(goal.as_tuple())}
    else:
        seq = sequence_from_msg(g.path, frame)
        old = bridge.follow_path(
            seq, Task(key, handle=handle), follower_options_from_msg(g.follower_options, init_mode)
        )
        info = {"source": key, "path_length_m": seq.total_length}
    handle.set_accepted()
    return old, info


def send_result(task: Task, result: NavResult, warn: Callable[..., None]) -> None:
    """The action result of an ended task (nothing for a topic task): succeeded, canceled or aborted."""
    if task.handle is None:
        return
    from gerona.ros.convert import FOLLOW_RESULT_CODE, NAV_RESULT_CODE, runtime_messages

    msgs = runtime_messages()
    if task.source == "navigate_to_goal":
        r = msgs.NavigateToGoalResult()
        r.reached_goal = result.reached_goal
        r.status = NAV_RESULT_CODE[result.status]
    else:
        r = msgs.FollowPathResult()
        r.status = FOLLOW_RESULT_CODE[result.status]
    h = task.handle
    try:
        if result.reason == "cancelled":
            h.set_canceled(r, result.reason)
        elif result.status is NavStatus.SUCCESS:
            h.set_succeeded(r, result.reason)
        else:
            h.set_aborted(r, result.reason)
    except Exception as exc:
        warn("gerona ros-node: could not send the action result: %s", exc)


def send_feedback(task: Task | None, ev: NavEvent, debug: Callable[..., None]) -> None:
    """A Navigator event as action feedback, if the task is an action's and the event has a code."""
    if task is None or task.handle is None:
        return
    from gerona.ros.convert import FOLLOW_FEEDBACK_CODE, NAV_FEEDBACK_CODE, runtime_messages

    msgs = runtime_messages()
    if task.source == "navigate_to_goal":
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


def reject(handle: Any, reason: str, debug: Callable[..., None]) -> None:
    """Reject an action goal the node refused."""
    try:
        handle.set_rejected(None, reason)
    except Exception as exc:
        debug("could not reject the goal: %s", exc)


__all__ = [
    "ACTION_KEYS",
    "action_task",
    "follower_options_from_msg",
    "planner_options_from_msg",
    "reject",
    "send_feedback",
    "send_result",
    "sequence_from_msg",
    "start_servers",
]
