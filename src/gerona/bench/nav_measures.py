"""What ``gerona bench navigate`` measures on one navigate-to-goal run (`gerona.sim.navigate.NavigationRun`).

*Driven* is the length of the robot's whole trajectory (every motion: following, turns on the spot, backing
up, recoveries). *Planned* is the part of each plan the robot actually followed — for each planned path,
the arc length from where the robot joined it to where it was when the next plan replaced it (or the run
ended), projected onto it like the follower does — plus the navigator's own moves onto a path or the goal:
the arc the reference point must travel in the turns on the spot it commanded, |x_ICR|·|Δψ| for a
skid-steered robot, which turns about its ICR (`gerona.navigation.motion.rotation_pivot_x`), 0 for the
others; and the straight drive of each last move onto the goal pose (`gerona.navigation.goal.GoalApproach`:
turn, drive the pivot to where the goal pose's pivot is, turn; the ``drive_m`` of its ``aligning`` event).
``driven_ratio`` = driven / planned: 1 for a robot that drives its plans and those moves exactly;
oscillation, loops and detours raise it.

The windows of the turns on the spot come from the navigator's events: a ``rotating`` event with a
``heading_error_rad`` starts the start rotation and one with an ``outcome`` ends it; an ``aligning``
event starts the turn to the goal heading, which lasts to the end of the run; a ``recovery`` event of the
``rotate`` behaviour starts (``outcome: started``) and ends (any other outcome) a recovery rotation.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from gerona.core import Feedback
from gerona.path import PathSequence


def path_windows(events: list[dict[str, Any]], paths: list[PathSequence], t_end: float) -> list[tuple]:
    """(t_from, t_to, path) of every planned path: from its ``path_ready`` event to the next one (or
    ``t_end``)."""
    times = [float(e["t"]) for e in events if e.get("type") == Feedback.PATH_READY]
    times = times[: len(paths)]
    out = []
    for i, (t0, p) in enumerate(zip(times, paths, strict=False)):
        t1 = times[i + 1] if i + 1 < len(times) else t_end
        out.append((t0, t1, p))
    return out


def executed_length_m(path: PathSequence, x: np.ndarray, y: np.ndarray, yaw: np.ndarray) -> float:
    """The arc length of ``path`` the robot drove while at the poses (x, y, yaw) (projected in order, as
    the follower projects: forward from where it joined)."""
    from gerona.sim.metrics import ErrorTracker

    if len(x) == 0:
        return 0.0
    tracker = ErrorTracker(path)
    tracker.update(float(x[0]), float(y[0]), float(yaw[0]))
    s0 = s = tracker.s_total
    for k in range(1, len(x)):
        tracker.update(float(x[k]), float(y[k]), float(yaw[k]))
        s = max(s, tracker.s_total)
    return max(0.0, s - s0)


def turn_windows(events: list[dict[str, Any]], t_end: float) -> list[tuple[float, float]]:
    """The (t_from, t_to) windows of the turns on the spot (module docstring)."""
    out: list[tuple[float, float]] = []
    open_t: float | None = None
    for e in events:
        kind, t = e.get("type"), float(e["t"])
        starts = (kind == Feedback.ROTATING and "heading_error_rad" in e) or kind == Feedback.ALIGNING
        rot = kind == Feedback.RECOVERY and e.get("behaviour") == "rotate"
        starts = starts or (rot and e.get("outcome") == "started")
        ends = (kind == Feedback.ROTATING and "outcome" in e) or (
            rot and e.get("outcome") not in (None, "started")
        )
        if starts and open_t is None:
            open_t = t
        elif ends and open_t is not None:
            out.append((open_t, t))
            open_t = None
    if open_t is not None:
        out.append((open_t, t_end))
    return out


def run_lengths(run: Any, pivot_x_m: float) -> dict[str, float | None]:
    """``driven_m``, ``planned_m`` (executed plans + turn arcs), ``turn_arc_m`` and ``driven_ratio`` of a
    `NavigationRun` (module docstring); ``pivot_x_m`` the robot's turning pivot on its x axis."""
    tr = run.trajectory
    t, x, y, yaw = (np.asarray(tr[k], dtype=float) for k in ("t", "x", "y", "yaw"))
    if len(t) < 2:
        return {"driven_m": 0.0, "planned_m": 0.0, "turn_arc_m": 0.0, "driven_ratio": None}
    driven = float(np.sum(np.hypot(np.diff(x), np.diff(y))))
    t_end = float(t[-1])
    executed = 0.0
    for t0, t1, path in path_windows(run.events, run.paths, t_end):
        sel = (t >= t0) & (t <= t1)
        executed += executed_length_m(path, x[sel], y[sel], yaw[sel])
    dpsi = np.abs(np.diff(np.unwrap(yaw)))
    arc = 0.0
    if pivot_x_m != 0.0:
        for t0, t1 in turn_windows(run.events, t_end):
            sel = (t[1:] > t0) & (t[1:] <= t1)
            arc += abs(pivot_x_m) * float(np.sum(dpsi[sel]))
    approach = sum(float(e.get("drive_m", 0.0)) for e in run.events if e.get("type") == Feedback.ALIGNING)
    planned = executed + arc + approach
    ratio = driven / planned if planned > 1e-6 else None
    return {"driven_m": driven, "planned_m": planned, "turn_arc_m": arc, "driven_ratio": ratio}


def finite_or_none(v: Any) -> float | None:
    """A float, None for None, NaN or ±inf (a JSON-safe figure)."""
    if v is None:
        return None
    f = float(v)
    return f if math.isfinite(f) else None
