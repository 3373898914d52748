"""Figure of a planned path: the map, forward and reverse segments in two colours, the robot's footprint
drawn along the path about every metre, and the point of smallest clearance (``gerona plan --plot``)."""

from __future__ import annotations

import math
from pathlib import Path as FsPath
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Polygon
from matplotlib.transforms import Affine2D

from gerona.io.atomic import save_figure

FORWARD_COLOUR = "tab:blue"
REVERSE_COLOUR = "tab:orange"


def _draw_grid(ax: Any, grid: Any) -> np.ndarray:
    """The occupancy grid in grey levels (free white, occupied black, unknown grey), rotated origins
    included; row 0 of ``grid.data`` is the lowest y."""
    d = np.asarray(grid.data, dtype=np.float64)
    shade = np.where(d < 0, 0.75, 1.0 - np.clip(d, 0, 100) / 100.0)
    o = grid.origin
    tf = Affine2D().rotate(o.yaw).translate(o.x, o.y) + ax.transData
    w, h = grid.size_m
    img = ax.imshow(
        shade, cmap="gray", vmin=0.0, vmax=1.0, origin="lower", extent=(0, w, 0, h), interpolation="nearest"
    )
    img.set_transform(tf)
    corners = np.array([[0, 0], [w, 0], [w, h], [0, h]], dtype=float)
    c, s = math.cos(o.yaw), math.sin(o.yaw)
    return np.column_stack(
        (o.x + c * corners[:, 0] - s * corners[:, 1], o.y + s * corners[:, 0] + c * corners[:, 1])
    )


def footprint_poses(seq: Any, spacing_m: float = 1.0) -> list[tuple[float, float, float]]:
    """Robot poses (x, y, yaw in the driving orientation) every ``spacing_m`` along each segment, plus
    every segment's end."""
    poses: list[tuple[float, float, float]] = []
    for seg in seq:
        n = max(1, round(seg.length / spacing_m))
        for s in np.linspace(0.0, seg.length, n + 1):
            x, y, theta, _ = seg.point_at(float(s))
            poses.append((x, y, theta if seg.forward else theta + math.pi))
    return poses


def plot_plan(
    result: Any,
    out_file: str | FsPath,
    *,
    grid: Any = None,
    robot: Any = None,
    start: Any = None,
    goal: Any = None,
    spacing_m: float = 1.0,
    title: str | None = None,
) -> FsPath:
    """Write the plan figure to ``out_file`` (PNG) and return its path.

    Args:
        result: a ``PlanResult`` (its path may be None: then only the map, start and goal are drawn).
        grid: the OccupancyGrid planned on, if any.
        robot: a RobotModel whose footprint is drawn every ``spacing_m`` metres of path.
        start, goal: Pose2D markers.
    """
    out = FsPath(out_file)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(figsize=(8, 8))
    try:
        extent: list[np.ndarray] = []  # world points the view must show
        if grid is not None:
            corners = _draw_grid(ax, grid)
            ax.add_patch(Polygon(corners, closed=True, fill=False, ec="0.4", lw=0.8))
            extent.append(corners)
        if result.path is not None:
            extent.extend(_draw_path(ax, result.path, robot, spacing_m))
        metrics = getattr(result, "diagnostics", {}).get("metrics") or {}
        if "min_clearance_at" in metrics:  # where the plan comes closest to an obstacle
            cx, cy = metrics["min_clearance_at"]
            ax.plot([cx], [cy], "x", color="tab:purple", ms=9, mew=2,
                    label=f"min clearance {metrics['min_clearance_m']:.2f} m")  # fmt: skip
        extent.extend(_draw_poses(ax, start, goal))
        ax.set_aspect("equal")
        if extent:
            _fit_view(ax, np.vstack(extent))
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        status = getattr(result, "status", None)
        ax.set_title(
            title
            or f"{result.planner}: {status.value if status is not None else ''}, {result.length_m:.2f} m"
        )
        ax.legend(loc="best", fontsize=8)
        save_figure(fig, out, dpi=110, bbox_inches="tight")
    finally:
        plt.close(fig)
    return out


def _draw_path(ax: Any, seq: Any, robot: Any, spacing_m: float) -> list[np.ndarray]:
    """The path's segments (forward and reverse coloured apart) and, with a robot, its footprint every
    ``spacing_m``; the points drawn (what the view must show)."""
    drawn = [np.asarray(seg.xy) for seg in seq]
    labelled: set[bool] = set()
    for seg in seq:
        colour = FORWARD_COLOUR if seg.forward else REVERSE_COLOUR
        label = None if seg.forward in labelled else ("forward" if seg.forward else "reverse")
        labelled.add(seg.forward)
        ax.plot(seg.x, seg.y, "-", color=colour, lw=2.0, label=label)
    if robot is not None:
        verts = np.asarray(robot.footprint.vertices)
        for x, y, yaw in footprint_poses(seq, spacing_m):
            c, s = math.cos(yaw), math.sin(yaw)
            pts = np.column_stack(
                (x + c * verts[:, 0] - s * verts[:, 1], y + s * verts[:, 0] + c * verts[:, 1])
            )
            ax.add_patch(Polygon(pts, closed=True, fill=False, ec="tab:green", lw=0.8, alpha=0.8))
            drawn.append(pts)
    return drawn


def _draw_poses(ax: Any, start: Any, goal: Any) -> list[np.ndarray]:
    """The start and goal markers with their headings; their points."""
    drawn = []
    for pose, marker, name in ((start, "o", "start"), (goal, "*", "goal")):
        if pose is not None and hasattr(pose, "yaw"):
            ax.plot([pose.x], [pose.y], marker, color="tab:red", ms=10, label=name)
            drawn.append(np.array([[pose.x, pose.y]]))
            ax.arrow(pose.x, pose.y, 0.5 * math.cos(pose.yaw), 0.5 * math.sin(pose.yaw), color="tab:red",
                     width=0.02)  # fmt: skip
    return drawn


def _fit_view(ax: Any, pts: np.ndarray) -> None:
    """Axis limits about ``pts`` (N, 2) with a 5 % margin (at least 5 cm)."""
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.05 * max(float((hi - lo).max()), 1.0)
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
