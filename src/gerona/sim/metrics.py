"""The thesis's measures of a run, from ground truth (§3.5, §4.9 tables): lateral error max / mean /
standard deviation, speed max / mean, plus completion, collisions, clearance, duration and wall time."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from gerona.control.base import CUSP_END_TOLERANCE_M, SEGMENT_END_TOLERANCE_M
from gerona.core import RunStatus
from gerona.path import PathSequence
from gerona.path.sequence_projector import SequenceProjector


@dataclass(frozen=True)
class Metrics:
    """Figures of one run. Errors are the ground-truth signed lateral distance to the path (left +)."""

    status: str
    completed: bool
    progress: float  # fraction of the path's arc length driven, from the start projection on: 0..1
    laps: float  # progress × number of laps of a lap path (1 for open paths)
    collisions: int
    min_clearance_m: float
    max_error_m: float
    mean_error_m: float
    mean_abs_error_m: float
    std_error_m: float
    rms_error_m: float
    max_speed_mps: float
    mean_speed_mps: float
    path_length_m: float
    distance_m: float
    duration_s: float
    steps: int
    physics_steps: int
    wall_time_s: float
    reason: str = ""
    start_s_m: float = 0.0  # arc length of the robot's start projection (where it started on the path)

    def to_dict(self) -> dict[str, object]:
        d = asdict(self)
        for k, v in d.items():
            if isinstance(v, float) and not math.isfinite(v):
                d[k] = None  # JSON has no inf / NaN
        return d


class ErrorTracker:
    """Ground-truth projection on a `PathSequence`: signed lateral error and progress, per control cycle.

    Independent of the controller's own projection (which uses the pose source, maybe odometry); the
    segment rule is the follower's and the controllers' (`gerona.path.sequence_projector`).
    """

    def __init__(
        self,
        path: PathSequence,
        *,
        segment_end_tolerance_m: float = SEGMENT_END_TOLERANCE_M,
        cusp_end_tolerance_m: float = CUSP_END_TOLERANCE_M,
    ) -> None:
        self.path = path
        self._seq = SequenceProjector(
            path, segment_end_tolerance_m=segment_end_tolerance_m, cusp_end_tolerance_m=cusp_end_tolerance_m
        )
        #: arc length at which each segment starts in the whole sequence (plus the total at the end)
        self.offsets: list[float] = self._seq.offsets
        self.reset()

    def reset(self) -> None:
        self._seq.reset()
        self.index = 0
        self.s_total = 0.0
        self.at_end = False  # the last projection is at (or past) the end of the last segment

    def update(self, x: float, y: float, yaw: float) -> float:
        """Signed lateral error (m) of the true pose; advances to the next segment at a segment's end."""
        seq = self._seq
        proj = seq.update(x, y, yaw)
        self.index = seq.index
        self.s_total = seq.offsets[seq.index] + proj.s
        self.at_end = proj.at_end and seq.index + 1 == len(self.path)
        return proj.lateral_error


def compute_metrics(
    *,
    status: RunStatus,
    reason: str,
    t: np.ndarray,
    error: np.ndarray,
    speed: np.ndarray,
    end_s_m: float,
    path_length_m: float,
    laps_total: float,
    collisions: int,
    min_clearance_m: float,
    distance_m: float,
    steps: int,
    physics_steps: int,
    wall_time_s: float,
    start_s_m: float = 0.0,
) -> Metrics:
    """Summarise a run's arrays into `Metrics`. ``start_s_m`` and ``end_s_m`` are the arc lengths of the
    robot's first and last ground-truth projections on the path: ``progress`` is the part of the path
    driven between them (a completed run drove to the end: ``path_length_m``)."""
    e = np.asarray(error, dtype=float)
    v = np.asarray(speed, dtype=float)
    has = e.size > 0
    end = path_length_m if status is RunStatus.COMPLETED else end_s_m
    driven = min(max(end - start_s_m, 0.0), path_length_m)
    progress = driven / path_length_m if path_length_m > 0 else 0.0
    return Metrics(
        status=status.value,
        completed=status is RunStatus.COMPLETED,
        progress=progress,
        laps=progress * laps_total,
        collisions=int(collisions),
        min_clearance_m=float(min_clearance_m),
        max_error_m=float(np.max(np.abs(e))) if has else 0.0,
        mean_error_m=float(np.mean(e)) if has else 0.0,
        mean_abs_error_m=float(np.mean(np.abs(e))) if has else 0.0,
        std_error_m=float(np.std(e)) if has else 0.0,
        rms_error_m=float(np.sqrt(np.mean(e * e))) if has else 0.0,
        max_speed_mps=float(np.max(np.abs(v))) if v.size else 0.0,
        mean_speed_mps=float(np.mean(np.abs(v))) if v.size else 0.0,
        path_length_m=float(path_length_m),
        distance_m=float(distance_m),
        duration_s=float(t[-1]) if t.size else 0.0,
        steps=int(steps),
        physics_steps=int(physics_steps),
        wall_time_s=float(wall_time_s),
        reason=reason,
        start_s_m=float(start_s_m),
    )
