"""`SequenceProjector`: the per-cycle projection of a robot onto a `PathSequence`, one segment after the
other — the segment rule the controllers, the follower and the ground-truth metrics share.

A segment is done when the projection is at its end or within ``segment_end_tolerance_m`` of it (the
callers pass the controllers' 5 cm, `gerona.control.base.SEGMENT_END_TOLERANCE_M`), or within
``cusp_end_tolerance_m`` (the controllers' 2 cm, `gerona.control.base.CUSP_END_TOLERANCE_M`, if given) while a
cusp — a later segment of the other direction — lies ahead (`end_tolerance_m`, the rule of the controllers'
base too); the projector then moves on to the next segment (and projects there in the same call) until the
last one. ``s_total`` is the arc length along the whole sequence.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from gerona.path.projection import Projection, Projector

if TYPE_CHECKING:
    from gerona.path.sequence import PathSequence


def end_tolerance_m(
    path: PathSequence, index: int, segment_end_tolerance_m: float, cusp_end_tolerance_m: float | None
) -> float:
    """Segment ``index``'s end tolerance (module docstring): ``segment_end_tolerance_m``, or the tighter
    ``cusp_end_tolerance_m`` while a cusp (a later segment of the other direction) lies ahead. The one rule
    of the controllers' base (`gerona.control.base`) and of the projector."""
    segs = path.segments
    if cusp_end_tolerance_m is None or all(nxt.forward == segs[index].forward for nxt in segs[index + 1 :]):
        return segment_end_tolerance_m
    return min(segment_end_tolerance_m, cusp_end_tolerance_m)


class SequenceProjector:
    """Project poses onto ``path`` segment by segment (module docstring).

    Attributes:
        index: the active segment.
        offsets: the arc length at which each segment starts (plus the total at the end).
        projection: the last projection onto the active segment (None before the first update).
    """

    def __init__(
        self, path: PathSequence, *, segment_end_tolerance_m: float, cusp_end_tolerance_m: float | None = None
    ) -> None:
        self.path = path
        self.tolerance_m = segment_end_tolerance_m
        #: per segment: its end tolerance (the tighter one while a cusp lies ahead)
        self._tolerances = [
            end_tolerance_m(path, i, segment_end_tolerance_m, cusp_end_tolerance_m) for i in range(len(path))
        ]
        offsets = [0.0]
        for seg in path:
            offsets.append(offsets[-1] + seg.length)
        self.offsets = offsets
        self.reset()

    def reset(self) -> None:
        """Back to the first segment, nothing projected yet."""
        self.index = 0
        self._proj = Projector(self.path[0])
        self.projection: Projection | None = None

    def update(self, x: float, y: float, yaw: float) -> Projection:
        """The projection of (x, y, yaw) onto the active segment, after moving past every finished one."""
        proj = self._proj.update(x, y, yaw)
        last = len(self.path) - 1
        while (proj.at_end or proj.distance_to_end <= self._tolerances[self.index]) and self.index < last:
            self.index += 1
            self._proj = Projector(self.path[self.index])
            proj = self._proj.update(x, y, yaw)
        self.projection = proj
        return proj

    def s_total_of(self, proj: Projection, index: int) -> float:
        """The arc length along the whole sequence of ``proj`` on segment ``index`` (m)."""
        return self.offsets[index] + proj.s

    @property
    def s_total(self) -> float:
        """The arc length along the whole sequence of the last projection (m; 0 before the first)."""
        p = self.projection
        return 0.0 if p is None else self.offsets[self.index] + p.s

    @property
    def at_end(self) -> bool:
        """The last projection is at (or past) the end of the last segment."""
        p = self.projection
        return p is not None and p.at_end and self.index == len(self.path) - 1


__all__ = ["SequenceProjector", "end_tolerance_m"]
