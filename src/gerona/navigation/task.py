"""The navigator's task types: its states, the per-task options, one cycle's output, and its limits."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

from gerona.core import NavStatus
from gerona.errors import ConfigError
from gerona.navigation.status import NavEvent, NavResult
from gerona.robots import Command

__all__ = [
    "AVOIDER_STOP_REASON",
    "BLOCKING_STATUSES",
    "MAX_GOAL_APPROACHES",
    "MAX_MANOEUVRES",
    "ODOMETRY_WATCHDOG_S",
    "START_REPLAN_M",
    "FollowerOptions",
    "NavOutput",
    "TaskState",
]

#: Follower statuses that mean "progress stopped" (the avoider's abort, path lookout, waypoint timeout).
BLOCKING_STATUSES = (NavStatus.OBSTACLE, NavStatus.TIMEOUT)
#: The follower's reason on every cycle its collision avoider holds the robot.
AVOIDER_STOP_REASON = "obstacle in the collision box"
#: A start rotation that leaves the robot farther than this (m) from its path (a skid-steered robot turns
#: about its ICR) is followed by a new plan from where it stands (no second start rotation).
START_REPLAN_M = 0.15
#: Manoeuvre plans (`MANOEUVRE_OPTION`) a task may ask for at its start or after a recovery.
MAX_MANOEUVRES = 2
#: Goal approaches (`gerona.navigation.goal.GoalApproach`) a task may make before it ends.
MAX_GOAL_APPROACHES = 3


#: The odometry watchdog (s): a pose source that does not advance for longer stops the robot and ends the
#: task. One default for the simulator's navigator and ``gerona ros-node``
#: (``navigation.watchdog_timeout_s``): longer than the node's tf timeout (``frames.tf_timeout_s``, 0.5 s),
#: so that a dead localisation is reported as such first; the simulator's pose source advances every
#: cycle, so there it never fires.
ODOMETRY_WATCHDOG_S = 1.0


class TaskState(StrEnum):
    """The navigator's states (`gerona.navigation.navigator` module doc)."""

    IDLE = "idle"
    PLANNING = "planning"
    ROTATING_START = "rotating_start"
    FOLLOWING = "following"
    RECOVERING = "recovering"
    ALIGNING_GOAL = "aligning_goal"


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
