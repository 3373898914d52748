"""The last-line collision filter: a box ahead of the robot that grows with speed (original-framework §5).

Usage, once per control cycle after the controller and the speed law::

    avoider = CollisionAvoider()                                 # or CollisionAvoider({"growth": "original"})
    command, status = avoider.filter(command, obs, robot)        # status OKAY or OBSTACLE
    command, status = avoider.filter(command, obs, robot, goal_distance_m=d_g)  # box clipped near the goal

If any point of ``obs.obstacles`` (N×2, **robot frame**) lies strictly inside the box for the command's
speed and direction, the command becomes a stop (speed 0; the steering angle of a steered robot is kept,
as in the original, unless ``keep_direction=False``) and the status is ``ControlStatus.OBSTACLE``;
otherwise the command passes unchanged with ``ControlStatus.OKAY``. An empty cloud is never a collision.
:meth:`CollisionAvoider.box` returns the polygon (robot frame) for plots and tests.

The box (original-framework §5, steps 2–4). ``v`` is the command speed (signed), ``course`` its direction
(steering angle for Ackermann, the direction of the centre's velocity for bi-steer and omni, 0 for unicycle
robots).

* Original length: ``interp = max(0, v − v_min) / max(v_sat − v_min, 0.001)`` with the signed speed
  (reverse ⇒ min_length); ``L = min_length + (max_length − min_length)·min(1, velocity_factor·interp)``;
  near the goal (straight distance ``g`` to the segment end) ``L > g ⇒ L = g + 0.2``; ``L = max(L,
  crit_length)``.
* **Omnidrive** shape: the rectangle (0, ±w/2)–(L, ±w/2) rotated by the course. **Ackermann** shape:
  p = (0, w/2), q = (0, −w/2), the inner corner pushed out by ``enlarge·sin(course)``, r/s = p/q + dir·L·
  (cos, sin)(course) with dir = −1 when reversing.

Growth with speed (``growth="braking"``, the default). With the original defaults (L ≤ 1.0 m measured from
the reference point, w = 0.5 m) the box is shorter than the stopping distance of the thesis robots at
their top speeds: the Summit XL at 3 m/s needs 1.5 m of braking at 3 m/s² plus its 0.37 m front
overhang; the RMP 440 at 8 m/s needs 12.8 m at 2.5 m/s². A box shorter than that stops the robot *in*
the obstacle. So the braking growth makes the box at least::

    L ≥ x_front + v·t_lat + v²/(2·a) + stop_margin

with ``v = max(|v_cmd|, |v_measured|)``, ``a`` the robot's deceleration limit (``Limits.decel_mps2``),
``x_front`` the footprint's extent from the reference point along the course, and the latency ``t_lat``
by default ``2·control_period + actuator_time_constant``: the box is checked once per cycle, so a point
can be up to one cycle's travel inside it when it is first seen; the stop takes effect one cycle later;
and a first-order actuator lag τ stops at most v·τ later than an ideal deceleration. The box is also at
least as wide as the footprint (the original's 0.5 m is narrower than the Summit XL and the RMP 440).
The near-goal clipping applies to the original length only, never to the braking floor. With the braking
growth the box of a steered robot's command (Ackermann, bi-steer) and of a differential robot's (which
does not slip) is the footprint's own sweep along the commanded arc (`gerona.safety.swept_box`: no wider
than the robot, curving with it, as convex pieces), so a plan checked collision-free with the same
footprint is not stopped beside the obstacles it passes (the rectangle swung a car's inner side out with
the steering angle; the straight 0.5 m rectangle of the 0.4 m wide differential preset, pointing off a
curve through a 0.7 m gap between tb3_sandbox's pillars, stopped it beside them: 26, 28 and 24 of 30 goals
with pure pursuit, orthexp and input scaling, 29, 30 and 30 with the sweep). An omni robot does not slip
either: its command's sweep is the body's translation and rotation under (v_x, v_y, ω) (the straight
rectangle along the course stopped the 0.52 m disc beside tb3_sandbox's pillars; orthexp, seed 0: 24 of
30 goals with it, 6 of the 6 failed queries reached with the sweep). A command that does not translate
(a turn on the spot, a stop) keeps the rectangle at least as wide as the footprint. Skid-steer commands
keep that rectangle along the course: their body does not follow the commanded arc closely enough for
the sweep (HBZ holds a skid-steered body off the tangent, and the ICR slips; measured:
the Summit XL with HBZ, depot query 22 of seed 0, reaches its goal with the rectangle and hits a pillar at
t = 8.3 s with the sweep, with or without the ICR's sideways slip in the swept twist). The original box,
unchanged, is ``growth="original"``.

The swing of a skid-steered body. A skid-steered body turns about its ICR, x_ICR ahead of the centre
(0.28 m on the Summit XL), so its rear swings out sideways at |ω|·(x_ICR + rear overhang): beside and
behind the box ahead of the reference point, and in the lidar's blind sector (the Summit XL's rear corners
lie at ±140°, its lidar sees ±135°). With the braking growth a skid-steer command therefore also gets the
whole footprint's sweep (`swept_box.body_sweep`, not cut at the reference point) along the ICR model's
body twist of the command (`swept_box.icr_twist`, with the centre's slip −x_ICR·ω) and along the measured
twist, until its fastest vertex has moved its stopping distance plus ``swing_margin_m``
(:meth:`CollisionAvoider.swing_pieces`); the cloud and the corners of the mapped cells within reach (a
cell's edge is where the body touches) are checked against it, and the body's vertices along the way
against the mapped cells (a corner entering a cell through its side), in either driving direction, except the
points under the body where it stands (a contact, or the lidar's noise beside an obstacle a centimetre or
two away, which no stop avoids: they stopped the Summit XL driving straight past a pillar 2 cm away every
few tenths of a second). The swing's margin is small (3 cm, against the front's 10 cm): beside the body
the sweep reaches out only by the swing's sideways share of the travel, and its map check is exact to
the cell. Measured on tb3_sandbox, seed 0: all 10 collisions of the Summit XL (HBZ 5, PBR 1, pure
pursuit 4) were a rear corner swung into a pillar while turning in a gap (at 121–140° from the heading);
with the swing none (the robot stops).

The mapped cells. The box sees the lidar cloud, and a lidar has blind sectors (behind the robot on the
presets). :meth:`CollisionAvoider.set_map` (the navigator calls it with its static map) adds the map's
occupied cells (their centres) within the box's reach to the cloud while the command backs up
(`CollisionAvoider.backs_up`), so a reversing robot does not drive into a mapped pillar it cannot see
(tb3_sandbox, bi-steer pure pursuit, seed 0, query 630: it reversed through a pillar gap into a pillar
behind it). ``obs.pose`` is then the pose in the map frame. Forward commands check the cloud only. The
mapped cells are checked against the footprint's sweep over its stopping distance plus half a cell (a cell
centre to its edge), not against the original's length (0.5 m behind the reference point when reversing):
the planner keeps its plans' footprint 5 cm from the mapped cells (`planning.footprint_plan`), and the
original length stopped a planned reverse manoeuvre of the Ackermann preset to a cusp 0.41 m short of the
pillar it saw (tb3_sandbox, pure pursuit and Stanley, seed 0, queries 398 and 832: blocked after 8
recoveries; both reached with no recovery with the sweep). The cloud keeps the whole box.

The measured arc. A steered robot's wheels turn at a limited rate (the bi-steer preset: 1.7 rad/s), so
just after a cusp, or when the command swings the steering, the body still drives the arc of its old
steering: the sweep along the commanded arc alone does not cover where it goes. When the measured body
twist (``obs.twist``) moves the commanded way, the box is the union of the sweeps along both arcs.

Fixes of the original: reversing unicycle / bi-steer / omni commands get a box behind the robot (the
original's omnidrive detector always pointed along the course of a forward command); out-of-range
parameters raise ``ConfigError`` instead of being clamped at load; the external-error input and the TF
lookups (original-framework §5, steps 1, 5) do not exist here (the cloud is already in the robot frame).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from gerona.convex import any_point_inside, convex_hull, points_in_convex_polygon
from gerona.core import ControlStatus
from gerona.errors import ConfigError
from gerona.geometry import inverse_transform_points, transform_points
from gerona.observation import Observation
from gerona.robots.kinematics import (
    AckermannCommand,
    BiSteerCommand,
    Command,
    Kinematics,
    OmniCommand,
    TrackCommand,
    VelocityCommand,
    stop_command,
)
from gerona.robots.model import RobotModel
from gerona.safety.swept_box import (
    body_sweep,
    command_twist,
    icr_twist,
    swept_pieces,
    vertex_speed,
    vertex_tracks,
)

__all__ = ["GROWTHS", "SHAPES", "CollisionAvoider", "CollisionBoxParams"]

#: Box shapes: the original's two detectors, or chosen by the robot's kinematics (Ackermann ⇒ ackermann).
SHAPES = ("auto", "omnidrive", "ackermann")
#: How the box length grows with speed.
GROWTHS = ("braking", "original")


@dataclass(frozen=True)
class CollisionBoxParams:
    """Collision-box parameters (original namespace ``~collision_avoider/collision_box/``,
    original-framework §5).

    Original parameters and defaults:

    - ``width_m`` 0.5: box width w (m). With ``growth="braking"`` at least the footprint's width.
    - ``min_length_m`` 0.5, ``max_length_m`` 1.0: box length (m, from the reference point) at and above
      the saturation speed; ``crit_length_m`` 0.3: the length never goes below it (m).
    - ``velocity_factor`` 1.0: scales the speed interpolation (-).
    - ``velocity_saturation_mps`` −1.0: speed of the maximum length (m/s); ≤ 0 ⇒ ``max_velocity_mps``.
    - ``min_velocity_mps`` 0.4, ``max_velocity_mps`` 2.0: the follower's ``~min_velocity`` and
      ``~max_velocity`` (original-framework §9.1), v_min and the default v_sat of the interpolation.
    - ``enlarge_m`` 0.5: Ackermann inner-side widening e (m), applied as e·sin(course).
    - ``goal_extra_m`` 0.2: near the goal the length becomes g + this (m).

    Additions (not in the original):

    - ``shape``: ``"auto"`` (default: ackermann for Ackermann robots, omnidrive otherwise),
      ``"omnidrive"`` or ``"ackermann"``.
    - ``growth``: ``"braking"`` (default: at least the stopping distance, see the module docstring) or
      ``"original"`` (the original formula only, and the original width).
    - ``latency_s``: reaction time t_lat (s) of the braking growth; None (default) ⇒
      ``2·control_period_s + robot.actuator_time_constant_s``.
    - ``control_period_s`` 0.02: the follower's cycle (50 Hz, original-framework §0) (s).
    - ``stop_margin_m`` 0.1: distance (m) the braking growth keeps between the stopped robot and the point.
    - ``swing_margin_m`` 0.03: the travel (m) beyond its stopping distance of the fastest vertex of a
      skid-steered body's whole sweep (module docstring, "the swing of a skid-steered body").
    - ``keep_direction`` True: the stop keeps the steering angle of a steered robot (original-framework §5
      step 7, "direction kept"); False returns :func:`~gerona.robots.kinematics.stop_command`.

    Raises:
        ConfigError: a value out of range (the original clamps min/crit/max lengths at load instead).
    """

    width_m: float = 0.5
    min_length_m: float = 0.5
    crit_length_m: float = 0.3
    max_length_m: float = 1.0
    velocity_factor: float = 1.0
    velocity_saturation_mps: float = -1.0
    min_velocity_mps: float = 0.4
    max_velocity_mps: float = 2.0
    enlarge_m: float = 0.5
    goal_extra_m: float = 0.2
    shape: str = "auto"
    growth: str = "braking"
    latency_s: float | None = None
    control_period_s: float = 0.02
    stop_margin_m: float = 0.1
    swing_margin_m: float = 0.03
    keep_direction: bool = True

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, float | int) and not isinstance(v, bool) and not math.isfinite(v):
                raise ConfigError(f"collision_box.{f.name} must be finite, got {v}")
        for name in ("width_m", "min_length_m", "crit_length_m", "max_length_m", "control_period_s"):
            if not getattr(self, name) > 0.0:
                raise ConfigError(f"collision_box.{name} must be > 0, got {getattr(self, name)}")
        margins = ("enlarge_m", "goal_extra_m", "stop_margin_m", "swing_margin_m")
        for name in ("velocity_factor", "min_velocity_mps", *margins):
            if getattr(self, name) < 0.0:
                raise ConfigError(f"collision_box.{name} must be >= 0, got {getattr(self, name)}")
        if self.max_length_m < self.min_length_m:
            raise ConfigError(
                f"collision_box.max_length_m ({self.max_length_m}) must be >= "
                f"min_length_m ({self.min_length_m})"
            )
        if self.min_length_m < self.crit_length_m:
            raise ConfigError(
                f"collision_box.min_length_m ({self.min_length_m}) must be >= "
                f"crit_length_m ({self.crit_length_m})"
            )
        if self.max_velocity_mps < self.min_velocity_mps:
            raise ConfigError(
                f"collision_box.max_velocity_mps ({self.max_velocity_mps}) must be >= min_velocity_mps "
                f"({self.min_velocity_mps})"
            )
        if self.latency_s is not None and not (math.isfinite(self.latency_s) and self.latency_s >= 0.0):
            raise ConfigError(f"collision_box.latency_s must be None or >= 0, got {self.latency_s}")
        if self.shape not in SHAPES:
            raise ConfigError(f"collision_box.shape must be one of {list(SHAPES)}, got {self.shape!r}")
        if self.growth not in GROWTHS:
            raise ConfigError(f"collision_box.growth must be one of {list(GROWTHS)}, got {self.growth!r}")

    @classmethod
    def from_dict(cls, values: dict[str, Any] | None) -> CollisionBoxParams:
        """Build from a dict; unknown keys raise ConfigError listing the valid ones."""
        values = dict(values or {})
        names = sorted(f.name for f in dataclasses.fields(cls))
        unknown = sorted(set(values) - set(names))
        if unknown:
            raise ConfigError(f"unknown collision_box parameter(s) {unknown}; valid: {names}")
        return cls(**values)


def command_motion(command: Command, robot: RobotModel) -> tuple[float, float]:
    """(signed speed m/s, course rad) of a command, as the original's MoveCommand (original-framework §5 step
    2).

    Unicycle and track commands: (v, 0); Ackermann: (v, steering angle); bi-steer: (v, direction of the
    centre's velocity, atan((tan δf + tan δr)/2)); omni: (|(vx, vy)|, atan2(vy, vx)).
    """
    if isinstance(command, VelocityCommand):
        return command.v, 0.0
    if isinstance(command, TrackCommand):
        return 0.5 * (command.v_left + command.v_right), 0.0
    if isinstance(command, AckermannCommand):
        return command.v, command.steer
    if isinstance(command, BiSteerCommand):
        return command.v, math.atan(0.5 * (math.tan(command.steer_front) + math.tan(command.steer_rear)))
    if isinstance(command, OmniCommand):
        speed = math.hypot(command.vx, command.vy)
        return speed, (math.atan2(command.vy, command.vx) if speed > 0.0 else 0.0)
    raise ConfigError(f"collision avoider: unsupported command type {type(command).__name__}")


class CollisionAvoider:
    """The speed-dependent collision box as a last-line command filter (original-framework §5).

    Args:
        params: :class:`CollisionBoxParams`, a dict of its fields, or None for the defaults.

    Attributes:
        last_pieces: the convex pieces (robot frame, M×2 each, m) of the box of the last :meth:`filter`
            call (`box_pieces`, then a skid-steered body's `swing_pieces`), empty before.
        last_box: robot-frame convex polygon (M×2, m; the pieces' outline) of the last :meth:`filter`
            call, None before.
    """

    def __init__(self, params: CollisionBoxParams | dict[str, Any] | None = None) -> None:
        if params is None:
            params = CollisionBoxParams()
        elif isinstance(params, dict):
            params = CollisionBoxParams.from_dict(params)
        elif not isinstance(params, CollisionBoxParams):
            raise ConfigError(
                f"collision avoider params must be CollisionBoxParams or a dict, got {params!r}"
            )
        self.params: CollisionBoxParams = params
        self.last_pieces: list[np.ndarray] = []
        self._last_box: np.ndarray | None = None  # the outline of last_pieces, made when first asked for
        self._map_xy: np.ndarray = np.zeros((0, 2))
        self._map_tree: cKDTree | None = None
        self._grid: Any = None  # the map of `set_map` (an OccupancyGrid) and its occupied cells
        self._occupied = np.zeros((0, 0), dtype=bool)
        self._map_margin_m = 0.0
        self._corner_offsets = np.zeros((4, 2))
        self._body_hull: tuple[np.ndarray | None, np.ndarray] = (None, np.zeros((0, 2)))

    def set_map(self, grid: Any) -> None:
        """Also check the static map's occupied cells (their centres, map frame; ``grid`` an
        `OccupancyGrid`, None: no map) while the robot backs up (module docstring, "the mapped cells");
        ``obs.pose`` is then the robot's pose in the map frame."""
        if grid is None:
            self._map_xy, self._map_tree = np.zeros((0, 2)), None
            self._grid, self._occupied = None, np.zeros((0, 0), dtype=bool)
            return
        self._grid, self._occupied = grid, np.asarray(grid.occupied_mask(), dtype=bool)
        self._map_margin_m = 0.5 * float(grid.resolution)
        h, yaw = self._map_margin_m, float(grid.origin.yaw)
        rot = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
        self._corner_offsets = np.array([[h, h], [-h, h], [-h, -h], [h, -h]]) @ rot.T
        iy, ix = np.nonzero(grid.occupied_mask())
        self._map_xy = grid.cells_to_world(ix, iy)
        self._map_tree = cKDTree(self._map_xy) if len(self._map_xy) else None

    def _mapped_points(
        self, obs: Observation, pieces: list[np.ndarray], *, corners: bool = False
    ) -> np.ndarray:
        """The mapped occupied cells within reach of the box (robot frame, N×2): their centres, or with
        ``corners`` their four corners each (a cell's edge, not its centre, is where the body touches)."""
        if self._map_tree is None:
            return np.zeros((0, 2))
        reach = max(float(np.max(np.hypot(b[:, 0], b[:, 1]))) for b in pieces) + self._map_margin_m * 1.5
        idx = self._map_tree.query_ball_point((obs.pose.x, obs.pose.y), reach)
        if not len(idx):
            return np.zeros((0, 2))
        xy = self._map_xy[np.asarray(idx, dtype=int)]
        if corners:
            xy = (xy[:, None, :] + self._corner_offsets[None, :, :]).reshape(-1, 2)
        return inverse_transform_points(xy, obs.pose)

    def shape_for(self, robot: RobotModel) -> str:
        """The box shape used for ``robot`` (``"omnidrive"`` or ``"ackermann"``)."""
        if self.params.shape != "auto":
            return self.params.shape
        return "ackermann" if robot.kinematics is Kinematics.ACKERMANN else "omnidrive"

    def latency(self, robot: RobotModel) -> float:
        """Reaction time t_lat (s) of the braking growth."""
        p = self.params
        return (
            p.latency_s
            if p.latency_s is not None
            else 2.0 * p.control_period_s + robot.actuator_time_constant_s
        )

    def stopping_distance(self, speed_mps: float, robot: RobotModel) -> float:
        """Distance (m) travelled from first seeing a point to standstill: v·t_lat + v²/(2a)."""
        v = abs(speed_mps)
        a = robot.limits.decel_mps2
        return v * self.latency(robot) + (0.0 if math.isinf(a) else v * v / (2.0 * a))

    def original_length(self, speed_mps: float, *, goal_distance_m: float | None = None) -> float:
        """The original's box length (m) for the signed command speed (original-framework §5 step 3)."""
        p = self.params
        v_sat = p.velocity_saturation_mps if p.velocity_saturation_mps > 0.0 else p.max_velocity_mps
        interp = max(0.0, speed_mps - p.min_velocity_mps) / max(v_sat - p.min_velocity_mps, 0.001)
        length = p.min_length_m + (p.max_length_m - p.min_length_m) * min(1.0, p.velocity_factor * interp)
        if goal_distance_m is not None and length > goal_distance_m:
            length = goal_distance_m + p.goal_extra_m
        return max(length, p.crit_length_m)

    @staticmethod
    def follows_arc(command: Command, robot: RobotModel) -> bool:
        """Whether the body follows the commanded arc closely enough for the box to be the footprint's sweep
        along it (module docstring): a steered robot's command, a differential robot's and an omni robot's
        (no slip: the body moves with the commanded (v_x, v_y, ω))."""
        if isinstance(command, AckermannCommand | BiSteerCommand | OmniCommand):
            return True
        return isinstance(command, VelocityCommand) and robot.kinematics is Kinematics.DIFFERENTIAL

    @staticmethod
    def backs_up(command: Command, robot: RobotModel) -> bool:
        """Whether the command moves the reference point backwards along the body axis (a reverse speed;
        an omni velocity pointing into the rear half-plane)."""
        v, course = command_motion(command, robot)
        if isinstance(command, OmniCommand):
            return v > 0.0 and math.cos(course) < 0.0
        return v < 0.0

    @property
    def last_box(self) -> np.ndarray | None:
        """The outline (convex M×2 polygon, robot frame, m) of `last_pieces`; None before a filter call."""
        if self._last_box is None and self.last_pieces:
            p = self.last_pieces
            self._last_box = p[0] if len(p) == 1 else convex_hull(np.vstack(p))
        return self._last_box

    def box(
        self, command: Command, obs: Observation, robot: RobotModel, *, goal_distance_m: float | None = None
    ) -> np.ndarray:
        """The collision box (convex M×2 polygon, robot frame, m) for ``command`` given the measured speed:
        the outline of `box_pieces`."""
        pieces = self.box_pieces(command, obs, robot, goal_distance_m=goal_distance_m)
        return pieces[0] if len(pieces) == 1 else convex_hull(np.vstack(pieces))

    @staticmethod
    def _clip_direction(shape: str, direction: float, c: float, s: float) -> tuple[float, float]:
        """Where the box starts: the line through the reference point across the body axis (a car's box
        and a unicycle's), across the course (omnidrive shape: the course already turned for reverse)."""
        return (c, s) if shape == "omnidrive" else (direction, 0.0)

    def map_pieces(
        self, command: Command, obs: Observation, robot: RobotModel, *, goal_distance_m: float | None = None
    ) -> list[np.ndarray]:
        """The box the mapped cells are checked against (module docstring, "the mapped cells"): with the
        braking growth the footprint's sweep over its stopping distance plus half a map cell (the cell
        centre to its edge), without the original's length; with ``growth="original"`` the box itself."""
        if self.params.growth != "braking":
            return self.box_pieces(command, obs, robot, goal_distance_m=goal_distance_m)
        return self.box_pieces(command, obs, robot, margin_m=self._map_margin_m, braking_only=True)

    def box_pieces(
        self,
        command: Command,
        obs: Observation,
        robot: RobotModel,
        *,
        goal_distance_m: float | None = None,
        margin_m: float | None = None,
        braking_only: bool = False,
    ) -> list[np.ndarray]:
        """The collision box for ``command`` as convex polygons (robot frame, m): with the braking growth
        the footprint's sweep along the commanded arc (`gerona.safety.swept_box`), else one polygon.

        ``margin_m``: the distance kept beyond the stopping distance (None: ``stop_margin_m``);
        ``braking_only``: the braking length alone, without the original's (braking growth only)."""
        p = self.params
        stop_margin = p.stop_margin_m if margin_m is None else margin_m
        v, course = command_motion(command, robot)
        shape = self.shape_for(robot)
        direction = -1.0 if v < 0.0 else 1.0
        if shape == "omnidrive" and v < 0.0:  # fix: reverse ⇒ the box behind the robot
            course += math.pi
        c, s = math.cos(course), math.sin(course)
        length = self.original_length(v, goal_distance_m=goal_distance_m)
        width = p.width_m
        if p.growth == "braking":
            ux, uy = (c, s) if shape == "omnidrive" else (direction * c, direction * s)  # driving direction
            verts = robot.footprint.vertices
            front = float(np.max(verts[:, 0] * ux + verts[:, 1] * uy))
            side = verts[:, 1] * ux - verts[:, 0] * uy
            width = max(width, 2.0 * float(np.max(np.abs(side))))
            speed = max(abs(v), obs.twist.speed)
            braking = max(front, 0.0) + self.stopping_distance(speed, robot) + stop_margin
            length = braking if braking_only else max(length, braking)
            if self.follows_arc(command, robot):  # the sweep (module docstring)
                clip = self._clip_direction(shape, direction, c, s)
                twist = command_twist(command, robot)
                pieces = swept_pieces(verts, twist, length, clip)
                if pieces is not None:  # the footprint's own sweep along the commanded arc (`swept_box`)
                    measured = (obs.twist.vx, obs.twist.vy, obs.twist.omega)
                    if measured[0] * twist[0] + measured[1] * twist[1] > 0.0:  # moving the commanded way
                        pieces += swept_pieces(verts, measured, length, clip) or []  # and the arc it is on
                    return pieces
        hw = 0.5 * width
        if shape == "omnidrive":
            local = np.array([[0.0, -hw], [length, -hw], [length, hw], [0.0, hw]])
            return [local @ np.array([[c, s], [-s, c]])]
        py, qy = hw, -hw
        if course > 0.0:
            py += p.enlarge_m * s
        elif course < 0.0:
            qy += p.enlarge_m * s
        dx, dy = direction * length * c, direction * length * s
        return [np.array([[0.0, py], [0.0, qy], [dx, qy + dy], [dx, py + dy]])]

    def swing_pieces(self, command: Command, obs: Observation, robot: RobotModel) -> list[np.ndarray]:
        """The whole footprint's sweep (`body_sweep`, robot frame) along a skid-steered body's commanded twist
        under its ICR model and along its measured twist, until its fastest vertex has moved its stopping
        distance plus ``swing_margin_m`` (module docstring, "the swing of a skid-steered body"); empty for
        other robots and with ``growth="original"``."""
        return self._swing(command, obs, robot)[0]

    def _swing(
        self, command: Command, obs: Observation, robot: RobotModel
    ) -> tuple[list[np.ndarray], list[tuple[float, float, float]], float]:
        """(`swing_pieces`, their twists — the measured one and the command's under the ICR model —, the
        travel of the fastest vertex); nothing for other robots and with ``growth="original"``."""
        if self.params.growth != "braking" or robot.kinematics is not Kinematics.SKID_STEER:
            return [], [], 0.0
        twists = [(obs.twist.vx, obs.twist.vy, obs.twist.omega)]
        commanded = icr_twist(command, robot)
        if commanded is not None:
            twists.append(commanded)
        verts = robot.footprint.vertices
        travel = self.stopping_distance(max(vertex_speed(verts, tw) for tw in twists), robot)
        travel += self.params.swing_margin_m
        return [piece for tw in twists for piece in (body_sweep(verts, tw, travel) or [])], twists, travel

    def _swing_hits(
        self,
        obs: Observation,
        robot: RobotModel,
        swing: list[np.ndarray],
        twists: list[tuple[float, float, float]],
        travel: float,
    ) -> bool:
        """Whether a cloud point or a mapped cell's corner within reach lies inside the ``swing`` pieces
        and outside the footprint where it stands (a point under the body is a contact or the lidar's
        noise beside it, which no stop avoids: at 2 cm beside a pillar the noise stopped the Summit XL
        driving straight every few tenths of a second), or a vertex of the body enters a mapped cell on
        the way (`_vertex_enters_cell`)."""
        verts = robot.footprint.vertices
        if self._body_hull[0] is not verts:  # the footprint's hull, once per footprint
            self._body_hull = (verts, convex_hull(verts))
        hull = self._body_hull[1]
        sets = [obs.obstacles]
        if self._map_tree is not None:
            sets.append(self._mapped_points(obs, swing, corners=True))
            if self._vertex_enters_cell(obs, robot, twists, travel):
                return True
        for pts in sets:
            pts = np.asarray(pts, dtype=float).reshape(-1, 2)
            if len(pts):
                beside = pts[~points_in_convex_polygon(pts, hull)]
                if len(beside) and any_point_inside(beside, swing):
                    return True
        return False

    def filter(
        self, command: Command, obs: Observation, robot: RobotModel, *, goal_distance_m: float | None = None
    ) -> tuple[Command, ControlStatus]:
        """``(stop, OBSTACLE)`` if a cloud point is strictly inside the box (one of its pieces), else
        ``(command, OKAY)``.

        ``goal_distance_m``: straight distance (m) from the robot to the end of the current path segment,
        which shortens the original length near the goal; None = no clipping.
        """
        cloud = obs.obstacles
        pieces = self.box_pieces(command, obs, robot, goal_distance_m=goal_distance_m)
        swing, twists, travel = self._swing(command, obs, robot)
        self.last_pieces, self._last_box = pieces + swing, None
        if any_point_inside(cloud, pieces) or (swing and self._swing_hits(obs, robot, swing, twists, travel)):
            return self.stop(command, robot), ControlStatus.OBSTACLE
        if self._map_tree is not None and self.backs_up(command, robot):
            map_pieces = self.map_pieces(command, obs, robot, goal_distance_m=goal_distance_m)
            mapped = self._mapped_points(obs, map_pieces)
            if len(mapped) and any_point_inside(mapped, map_pieces):
                return self.stop(command, robot), ControlStatus.OBSTACLE
        return command, ControlStatus.OKAY

    def _vertex_enters_cell(
        self, obs: Observation, robot: RobotModel, twists: list[tuple[float, float, float]], travel: float
    ) -> bool:
        """Whether a vertex of the footprint, on its way along one of the swing's ``twists`` until the
        fastest vertex has moved ``travel`` (a pose every half cell of its way), enters an occupied mapped
        cell it is not in where it stands. A corner swung into the side of a cell between two of the
        cell's corners touches the cell (the simulator's contact: a body point in an occupied cell) while
        none of those corners lies inside the sweep, so the corner check alone lets the command through
        until the cell's corners are reached, up to a cell deep (tests/safety/test_skid_swing.py). A
        vertex already in an occupied cell (a contact, or a map a little off) does not count."""
        grid = self._grid
        if grid is None:
            return False
        step = 0.5 * float(grid.resolution)
        for tw in twists:
            tracks = vertex_tracks(robot.footprint.vertices, tw, travel, step)
            if tracks is None:
                continue
            n_poses, n_verts = tracks.shape[:2]
            world = transform_points(tracks.reshape(-1, 2), obs.pose)
            cells = grid.world_to_cells(world)
            ix, iy = cells[:, 0], cells[:, 1]
            inside = (ix >= 0) & (ix < grid.width) & (iy >= 0) & (iy < grid.height)
            flat = np.zeros(len(world), dtype=bool)
            flat[inside] = self._occupied[iy[inside], ix[inside]]
            occupied = flat.reshape(n_poses, n_verts)
            if (occupied[1:] & ~occupied[0]).any():
                return True
        return False

    def stop(self, command: Command, robot: RobotModel) -> Command:
        """The stop that replaces ``command`` (speed 0; a steered robot keeps its steering with
        ``keep_direction``)."""
        if self.params.keep_direction:
            if isinstance(command, AckermannCommand):
                return AckermannCommand(0.0, command.steer)
            if isinstance(command, BiSteerCommand):
                return BiSteerCommand(0.0, command.steer_front, command.steer_rear)
        return stop_command(robot.kinematics)
