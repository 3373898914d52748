"""Settings of the Navigator's start, goal, blocked-progress and recovery behaviour (frozen, validated).

`NavigatorOptions` holds the start rotation, the goal heading and the blocked-progress detection;
`RecoveryOptions` the recovery sequence (the scenario's ``navigator: {recovery: {...}}``). Both are built
from a scenario's ``navigator:`` mapping with :func:`navigator_options`; unknown keys and out-of-range
values raise `ConfigError` naming the field and the value.

Defaults and why:

* start: a robot that can turn on the spot turns to the path's heading first when it is more than
  ``start_rotation_threshold_rad`` = 60° off (below that the path-following controllers converge without
  swinging wide); the rotation ends within ``start_rotation_tolerance_rad`` = 0.05 rad (the controller
  takes the rest; the collision box points along the heading, and a larger rest swings it by ~0.1 m per
  metre ahead onto obstacles the planned path passes by). The path's heading is the bearing to the path
  point ``heading_lookahead_m`` = 0.8 m ahead (robust to the cell staircase of a grid plan).
* goal: a navigate-to-goal task succeeds only where the robot stands within ``goal_tolerance_m`` = 0.2 m of
  the goal position (Nav2's ``xy_goal_tolerance`` is 0.25 m) and, for a robot that can turn on the spot,
  within ``goal_heading_tolerance_rad`` = 0.1 rad of its heading (car-like robots report the error of their
  planned final heading). Following ends there; a robot that can turn on the spot then makes the last
  move itself (`gerona.navigation.goal`): it turns about its pivot towards where the pivot must be, drives
  straight there at up to ``goal_approach_speed_mps`` = 0.3 m/s (at most ``goal_approach_max_m`` = 1.5 m;
  a path that ends farther from the goal is planned again) and turns to the goal heading.
* rotation: at most ``rotate_speed_rps`` = 1.0 rad/s (and the robot's yaw-rate limit), braking at
  ``rotate_accel_rps2`` = 2 rad/s²; the swept footprint keeps ``clearance_m`` = 0.05 m from every sensed
  point and map cell; where it would not, the robot first drives straight back (or ahead) by the least
  distance, up to ``rotate_make_room_m`` = 1 m, from where it does (a skid-steered robot turns about its
  ICR, 0.28 m ahead of the Summit XL's centre), else the rotation is not started.
* blocked: the collision box holding the robot for ``obstacle_stop_s`` = 1.5 s, or less than
  ``progress_min_m`` = 0.1 m of progress along the path in ``no_progress_timeout_s`` = 10 s (move_base's
  oscillation / Nav2's progress checker: 0.5 m in 10 s, here slower robots are allowed).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from gerona.control.speed_clearance import NarrowSpeedParams
from gerona.errors import ConfigError

#: The recovery behaviours by name (gerona.navigation.recovery).
RECOVERY_BEHAVIOURS = ("replan", "rotate", "retrace", "backup", "wait")


def _number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _check(owner: str, obj: Any, positive: tuple[str, ...], non_negative: tuple[str, ...] = ()) -> None:
    for name in positive:
        v = getattr(obj, name)
        if not (_number(v) and v > 0):
            raise ConfigError(f"{owner}.{name} must be a positive number, got {v!r}")
    for name in non_negative:
        v = getattr(obj, name)
        if not (_number(v) and v >= 0):
            raise ConfigError(f"{owner}.{name} must be a non-negative number, got {v!r}")


@dataclass(frozen=True)
class RecoveryOptions:
    """The recovery sequence (as Nav2's recovery behaviour tree / move_base's recovery behaviours).

    Each time progress is blocked the next behaviour of ``sequence`` runs (round-robin), then the robot
    plans again and follows; after ``rounds`` passes through the sequence, or ``timeout_s`` after it was
    first blocked, the next block ends the task (``NavStatus.BLOCKED``, "stuck after recovery"). Real
    progress starts the count afresh (a new obstacle later on the way gets the whole sequence again):
    ``reset_distance_m`` along a path *and* that much nearer the goal than at the episode's first block
    (driving round and round a goal walled in by unmapped obstacles is no progress). Defaults:
    ``sequence`` replan, rotate, retrace, backup, wait; ``rounds`` 2;
    ``timeout_s`` 90.

    - ``replan``: stop, then plan again with the sensed obstacles (the cloud of the last ``memory_s`` = 10 s,
      marked into the planning grid; the planner inflates it by the footprint).
    - ``rotate``: turn on the spot by ``rotate_angle_rad`` (2π: a full look round, so a lidar with a blind
      sector sees all round) within ``rotate_timeout_s`` = 20 s; skipped by robots that cannot.
    - ``retrace``: drive the poses driven in the last ``retrace_distance_m`` = 2 m back (in reverse order, at
      ``retrace_speed_mps`` = 0.1 m/s, through the collision box) until the footprint keeps
      ``retrace_clearance_m`` = 0.05 m (the planner's smaller footprint margin) from the map and the sensed
      points and the rings round what stopped it are far enough to be marked into the next plan
      (`gerona.navigation.retrace`): out of a tight spot the robot cannot plan from or turn in, the way it
      came in. It follows a failed rotation, so it runs where the robot can neither plan nor turn.
    - ``backup``: reverse ``backup_distance_m`` = 0.3 m straight at ``backup_speed_mps`` = 0.15 m/s, only
      as far as the space behind is free (sensed points and the map), within ``backup_timeout_s`` (None:
      2·distance/speed + 2 s).
    - ``wait``: stand still up to ``wait_s`` = 5 s (a moving obstacle may pass); it ends early once the
      footprint swept ``wait_clear_m`` = 1.0 m ahead is free.
    - after a recovery, a robot that can turn on the spot turns to the new path's heading when it is more
      than ``rotate_to_path_rad`` = 0.3 rad off (not only beyond the start threshold): it stands close to
      an obstacle, and turning while driving would sweep its collision box over it.
    - ``enabled`` False: a blocked robot ends the task at once (no recovery).
    """

    enabled: bool = True
    sequence: tuple[str, ...] = RECOVERY_BEHAVIOURS
    rounds: int = 2
    timeout_s: float = 90.0
    reset_distance_m: float = 1.0
    memory_s: float = 10.0
    rotate_angle_rad: float = 2.0 * math.pi
    rotate_timeout_s: float = 20.0
    backup_distance_m: float = 0.3
    backup_speed_mps: float = 0.15
    backup_timeout_s: float | None = None
    wait_s: float = 5.0
    wait_clear_m: float = 1.0
    rotate_to_path_rad: float = 0.3
    retrace_distance_m: float = 2.0
    retrace_speed_mps: float = 0.1
    retrace_clearance_m: float = 0.05

    def __post_init__(self) -> None:
        w = "navigator.recovery"
        if not isinstance(self.enabled, bool):
            raise ConfigError(f"{w}.enabled must be true or false, got {self.enabled!r}")
        seq = self.sequence
        if isinstance(seq, str) or not isinstance(seq, tuple | list) or not seq:
            raise ConfigError(
                f"{w}.sequence must be a non-empty list of {list(RECOVERY_BEHAVIOURS)}, got {seq!r}"
            )
        bad = [s for s in seq if s not in RECOVERY_BEHAVIOURS]
        if bad:
            raise ConfigError(f"{w}.sequence: unknown behaviour(s) {bad}; valid: {list(RECOVERY_BEHAVIOURS)}")
        object.__setattr__(self, "sequence", tuple(seq))
        if not (isinstance(self.rounds, int) and not isinstance(self.rounds, bool) and self.rounds >= 1):
            raise ConfigError(f"{w}.rounds must be an integer >= 1, got {self.rounds!r}")
        _check(
            w,
            self,
            ("timeout_s", "rotate_angle_rad", "rotate_timeout_s", "backup_speed_mps", "wait_s",
             "rotate_to_path_rad", "retrace_distance_m", "retrace_speed_mps"),
            ("reset_distance_m", "memory_s", "backup_distance_m", "wait_clear_m", "retrace_clearance_m"),
        )
        bt = self.backup_timeout_s
        if bt is not None and not (_number(bt) and bt > 0):
            raise ConfigError(f"{w}.backup_timeout_s must be a positive number or null, got {bt!r}")

    @property
    def max_recoveries(self) -> int:
        """Recoveries a blocked episode may use: ``rounds`` × the sequence's length (0 when disabled)."""
        return self.rounds * len(self.sequence) if self.enabled else 0

    @property
    def backup_time_limit_s(self) -> float:
        if self.backup_timeout_s is not None:
            return self.backup_timeout_s
        return 2.0 * self.backup_distance_m / self.backup_speed_mps + 2.0


@dataclass(frozen=True)
class NavigatorOptions:
    """Start rotation, goal heading and blocked-progress detection (module docstring for the defaults);
    ``recovery`` the recovery sequence. ``start_rotation`` / ``align_goal_heading`` False switch the
    start rotation and the rotation at the goal off. ``narrow_speed``: the narrow-passage speed limit of
    the follower (`gerona.control.speed_clearance`; ``null`` in a scenario switches it off): between posts
    or through a door that leaves the footprint a few centimetres the robot slows so that its tracking
    error stays well below them."""

    start_rotation: bool = True
    start_rotation_threshold_rad: float = math.radians(60.0)
    start_rotation_tolerance_rad: float = 0.05
    heading_lookahead_m: float = 0.8
    align_goal_heading: bool = True
    goal_tolerance_m: float = 0.2
    goal_heading_tolerance_rad: float = 0.1
    goal_approach_speed_mps: float = 0.3
    goal_approach_max_m: float = 1.5
    rotate_speed_rps: float = 1.0
    rotate_accel_rps2: float = 2.0
    rotate_make_room_m: float = 1.0
    clearance_m: float = 0.05
    obstacle_stop_s: float = 1.5
    no_progress_timeout_s: float = 10.0
    progress_min_m: float = 0.1
    recovery: RecoveryOptions = field(default_factory=RecoveryOptions)
    narrow_speed: NarrowSpeedParams | None = field(default_factory=NarrowSpeedParams)

    def __post_init__(self) -> None:
        w = "navigator"
        for name in ("start_rotation", "align_goal_heading"):
            if not isinstance(getattr(self, name), bool):
                raise ConfigError(f"{w}.{name} must be true or false, got {getattr(self, name)!r}")
        _check(
            w,
            self,
            (
                "start_rotation_tolerance_rad",
                "heading_lookahead_m",
                "goal_tolerance_m",
                "goal_heading_tolerance_rad",
                "goal_approach_speed_mps",
                "goal_approach_max_m",
                "rotate_speed_rps",
                "rotate_accel_rps2",
                "clearance_m",
                "obstacle_stop_s",
                "no_progress_timeout_s",
                "progress_min_m",
            ),
            ("start_rotation_threshold_rad", "rotate_make_room_m"),
        )
        thr, tol = self.start_rotation_threshold_rad, self.start_rotation_tolerance_rad
        if thr > math.pi:
            raise ConfigError(f"{w}.start_rotation_threshold_rad must be in [0, π], got {thr!r}")
        if self.start_rotation and tol >= thr:
            raise ConfigError(
                f"{w}.start_rotation_tolerance_rad ({tol}) must be below start_rotation_threshold_rad ({thr})"
            )
        if self.narrow_speed is not None and not isinstance(self.narrow_speed, NarrowSpeedParams):
            raise ConfigError(f"{w}.narrow_speed must be a NarrowSpeedParams, got {self.narrow_speed!r}")
        if not isinstance(self.recovery, RecoveryOptions):
            raise ConfigError(f"{w}.recovery must be a RecoveryOptions, got {type(self.recovery).__name__}")


def _build(cls: type, values: Any, where: str) -> Any:
    if not isinstance(values, dict):
        raise ConfigError(f"{where} must be a mapping, got {values!r}")
    names = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(values) - names)
    if unknown:
        raise ConfigError(f"{where}: unknown field(s) {unknown}; valid: {sorted(names)}")
    try:
        return cls(**values)
    except TypeError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def navigator_options(values: dict[str, Any] | None) -> NavigatorOptions:
    """`NavigatorOptions` from a scenario's ``navigator:`` mapping (``recovery:`` nested; lists for
    ``sequence``). Raises ConfigError naming the field for unknown keys and bad values."""
    d = dict(values or {})
    rec = d.pop("recovery", None)
    if rec is not None:
        if isinstance(rec, dict) and isinstance(rec.get("sequence"), list):
            rec = {**rec, "sequence": tuple(rec["sequence"])}
        d["recovery"] = _build(RecoveryOptions, rec, "navigator.recovery")
    if "narrow_speed" in d and d["narrow_speed"] is not None:
        d["narrow_speed"] = _build(NarrowSpeedParams, d["narrow_speed"], "navigator.narrow_speed")
    return _build(NavigatorOptions, d, "navigator")


__all__ = ["RECOVERY_BEHAVIOURS", "NavigatorOptions", "RecoveryOptions", "navigator_options"]
