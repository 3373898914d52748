"""The scenario sections of the world around the robot: obstacles (static and moving), the map and
terrain patches (`gerona.sim.scenario` holds the rest)."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import Field, field_validator, model_validator

from gerona.config_file import parse_float
from gerona.core.models import StrictModel
from gerona.input_limits import MAX_SHAPE_POINTS
from gerona.sim.scenario_types import Finite, NonNeg, Point, Positive


class WaypointsMotionSpec(StrictModel):
    """A mover along ``points`` (at least two, m, world frame) at ``speed_mps``, from the first point at
    t = 0; ``loop``: go round (last point back to the first) for ever, else stop at the last point."""

    type: Literal["waypoints"]
    points: Annotated[list[Point], Field(min_length=2, max_length=MAX_SHAPE_POINTS)]
    speed_mps: Positive
    loop: bool = False

    @model_validator(mode="after")
    def _legs(self) -> WaypointsMotionSpec:
        closing = self.loop and self.points[-1] != self.points[0]
        chain = [*self.points, self.points[0]] if closing else self.points
        for i in range(len(chain) - 1):
            if chain[i] == chain[i + 1]:
                j = (i + 1) % len(self.points)
                raise ValueError(
                    f"points {i} and {j} are the same point {tuple(chain[i])}: a leg needs a length"
                )
        return self


class ConstantVelocityMotionSpec(StrictModel):
    """A mover from the obstacle's (x, y) at t = 0 with the velocity (``vx_mps``, ``vy_mps``)."""

    type: Literal["constant_velocity"]
    vx_mps: Finite = 0.0
    vy_mps: Finite = 0.0


class CrossingMotionSpec(StrictModel):
    """A pedestrian (`gerona.sim.person.crossing_pedestrian`): from ``points[0]`` to ``points[1]`` at
    ``speed_mps`` after ``start_delay_s``, pausing ``pause_s`` at each end and walking back
    (``back_and_forth``), with human accelerations."""

    type: Literal["crossing"]
    points: Annotated[list[Point], Field(min_length=2, max_length=2)]
    speed_mps: Positive = 1.3
    pause_s: NonNeg = 2.0
    start_delay_s: NonNeg = 0.0
    back_and_forth: bool = True


MotionSpec = Annotated[
    WaypointsMotionSpec | ConstantVelocityMotionSpec | CrossingMotionSpec, Field(discriminator="type")
]


class ObstacleSpec(StrictModel):
    """``circle`` (x, y, radius), ``box`` (x, y, length, width, yaw), ``polygon`` (points), or ``planted``:
    a circle placed relative to the path (``at``: ``highest_curvature`` or an arc length in m,
    ``lateral_m``: signed offset, left of the path positive).

    ``motion`` makes a circle or a box move (gerona.sim.movers): ``{type: waypoints, points: [[x, y], ...],
    speed_mps: 1.0, loop: true}`` (then no x, y: it starts at the first point; a box's yaw follows its
    direction of motion) or ``{type: constant_velocity, vx_mps: .., vy_mps: ..}`` (from x, y)."""

    type: Literal["circle", "box", "polygon", "planted"]
    x: Finite | None = None
    y: Finite | None = None
    radius: Positive | None = None
    length: Positive | None = None
    width: Positive | None = None
    yaw: Finite = 0.0
    points: Annotated[list[Point], Field(min_length=3, max_length=MAX_SHAPE_POINTS)] | None = None
    at: str | Finite | None = None
    lateral_m: Finite = 0.0
    motion: MotionSpec | None = None

    @field_validator("at", mode="before")
    @classmethod
    def _at(cls, v: Any) -> Any:
        if v is None or v == "highest_curvature":
            return v
        f = parse_float(v)
        if f is None or not math.isfinite(f):
            raise ValueError(f"expected 'highest_curvature' or an arc length in m, got {v!r}")
        return f

    @model_validator(mode="after")
    def _fields(self) -> ObstacleSpec:
        need = {
            "circle": ("x", "y", "radius"),
            "box": ("x", "y", "length", "width"),
            "polygon": ("points",),
            "planted": ("at", "radius"),
        }[self.type]
        if self.motion is not None:
            if self.type not in ("circle", "box"):
                raise ValueError(f"only circle and box obstacles can move, not a {self.type}")
            if self.motion.type == "crossing" and self.type != "circle":
                raise ValueError("a crossing pedestrian is a circle")
            if self.motion.type in ("waypoints", "crossing"):
                given = [n for n in ("x", "y") if getattr(self, n) is not None]
                if given:
                    raise ValueError(
                        f"a {self.type} with a {self.motion.type} motion starts at its first point: "
                        f"remove {', '.join(given)}"
                    )
                need = tuple(n for n in need if n not in ("x", "y"))
        missing = [n for n in need if getattr(self, n) is None]
        if missing:
            raise ValueError(f"a {self.type} obstacle needs {', '.join(missing)}")
        if isinstance(self.at, str) and self.at != "highest_curvature":
            raise ValueError(f"'at' must be 'highest_curvature' or an arc length in m, got {self.at!r}")
        return self


class MapSpec(StrictModel):
    """A ROS map (map_server YAML + image) whose occupied cells are obstacles for the simulator and the
    map the planners plan on; ``file`` relative to the scenario file (or a built-in map name)."""

    file: Annotated[str, Field(min_length=1)]
    unknown_is_occupied: bool = False
