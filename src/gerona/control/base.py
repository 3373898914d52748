"""The controller interface: small and uniform (compare Nav2's ``nav2_core::Controller``).

A controller is built for one `RobotModel` with a frozen parameter dataclass, given a `PathSequence`
with :meth:`Controller.set_path`, and stepped with :meth:`Controller.step` once per control cycle.
``step`` never sleeps, prints or reads files. When it cannot act safely it commands a stop and says why.
"""

from __future__ import annotations

import dataclasses
import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from types import MappingProxyType
from typing import Any, ClassVar, Generic, NamedTuple, TypeVar

from gerona.control.speed import FAR_M, ExpSpeedParams, exp_factor, nearest_obstacle
from gerona.core import ControlStatus, make_params
from gerona.errors import ConfigError
from gerona.geometry import Pose2D
from gerona.observation import Observation
from gerona.param_types import ParamError
from gerona.path import Path, PathSequence, Projection, Projector
from gerona.path.pivot import pivot_segment
from gerona.path.sequence_projector import end_tolerance_m
from gerona.robots import Command, ICRParams, Kinematics, RobotModel, VelocityCommand, stop_command
from gerona.robots.saturation import command_limiter

_NO_DEBUG: Mapping[str, float] = MappingProxyType({})
#: A segment counts as driven when the projection is this close (m) to its end, or past it (the original
#: needed the last sample index exactly). The follower and the run metrics use the same rule.
SEGMENT_END_TOLERANCE_M = 0.05
END_OF_PATH_REASON = "at the end of the path"
#: A segment that ends in a cusp counts as driven this close (m) to its end (or past it).
CUSP_END_TOLERANCE_M = 0.02
#: Deceleration (m/s², at most half the robot's limit) of the speed cap before a cusp.
CUSP_DECEL_MPS2 = 1.0


class ControlOutput(NamedTuple):
    """A command with the status that produced it, the reason for a stop, and debug values (immutable)."""

    command: Command
    status: ControlStatus = ControlStatus.OKAY
    reason: str = ""
    debug: Mapping[str, float] = _NO_DEBUG


def validate_params(params: Any, *, field: str | None = None) -> None:
    """Reject non-finite numeric parameters (unknown fields are refused by the dataclass itself); the
    message names ``field.<name>`` (or ``Params.<name>`` without a field) and the value."""
    owner = field or type(params).__qualname__
    for f in dataclasses.fields(params):
        v = getattr(params, f.name)
        if isinstance(v, float | int) and not isinstance(v, bool) and not math.isfinite(v):
            raise ParamError(f"{owner}.{f.name}", f"must be finite, got {v}")


def icr_axis_model(robot: RobotModel) -> ICRParams | None:
    """The ICR model a unicycle law on ``robot`` corrects for (`Controller.steers_icr_axis`): the robot's
    controller ICR set for a skid-steered robot, None otherwise (nothing to correct)."""
    if robot.kinematics is not Kinematics.SKID_STEER or robot.icr is None:
        return None
    return robot.icr


#: The parameter dataclass of a controller (its ``Params``): ``Controller[StanleyParams]``.
P = TypeVar("P")


class Controller(ABC, Generic[P]):
    """Base class of every path-following controller.

    Subclasses set ``name``, ``supports`` and ``Params`` and implement :meth:`compute`. The base class
    handles path bookkeeping: the current segment of the `PathSequence`, the windowed projection, the
    end-of-segment test (switch direction at a cusp, within `CUSP_END_TOLERANCE_M` of it: the speed is
    capped to stop there, `cusp_speed_cap`; at the end of the last segment stop and report
    ``END_OF_PATH`` — the follower decides whether that is a success), and safety: a non-finite command
    is replaced by a stop with status ERROR, and every command is brought within the robot's limits
    (`gerona.robots.saturation.command_limiter`: unicycle and track commands scaled together, keeping the
    curvature).
    """

    name: ClassVar[str]
    family: ClassVar[str] = ""
    supports: ClassVar[frozenset[Kinematics]]
    supports_reverse: ClassVar[bool] = True
    target_tracking: ClassVar[bool] = False
    #: A target-tracking controller's desired-gap parameter: the field of ``Params`` person following sets
    #: to ``following.desired_distance_m`` (None: the law has none).
    gap_param: ClassVar[str | None] = None
    #: A target-tracking controller that follows the local planner's paths in person following by default
    #: (a path-based law, HBZ-TT); the reactive laws follow the global path to the person.
    uses_local_planner: ClassVar[bool] = False
    #: True if the law uses the robot's skid-steer ICR model (HBZ, PBR); False for unicycle laws.
    uses_icr: ClassVar[bool] = False
    #: A unicycle law (``uses_icr`` False) that, on a skid-steered robot, steers the point on its ICR axis
    #: and commands the ICR model's treads (`icr_axis_model`, ``_compute_on_icr_axis``).
    steers_icr_axis: ClassVar[bool] = False
    Params: ClassVar[type[Any]]

    #: Distance to the end of a segment (m) below which the segment counts as done.
    segment_end_tolerance_m: float = SEGMENT_END_TOLERANCE_M
    #: The same for a segment that ends in a cusp (at most ``segment_end_tolerance_m``).
    cusp_end_tolerance_m: float = CUSP_END_TOLERANCE_M

    def __init__(
        self,
        robot: RobotModel,
        params: Any | None = None,
        *,
        speed_law: ExpSpeedParams | dict[str, Any] | None = None,
    ) -> None:
        if robot.kinematics not in self.supports:
            valid = ", ".join(sorted(k.value for k in self.supports))
            raise ConfigError(
                f"controller {self.name!r} does not support {robot.kinematics.value} robots "
                f"(supported: {valid})"
            )
        if params is None:
            params = self.Params()
        elif isinstance(params, dict):
            params = make_params(self.Params, params)
        elif not isinstance(params, self.Params):
            raise ConfigError(f"{self.name}: params must be {self.Params.__qualname__} or a dict")
        validate_params(params)
        if speed_law is None:
            speed_law = ExpSpeedParams()
        elif isinstance(speed_law, dict):
            speed_law = make_params(ExpSpeedParams, speed_law)
        self.speed_law: ExpSpeedParams = speed_law
        self.robot = robot
        self.params: P = params
        self.desired_speed_mps = min(1.0, robot.limits.max_speed_mps)
        self._stop = stop_command(robot.kinematics)
        self._limit_command = command_limiter(robot)
        self._seq: PathSequence | None = None
        self._seg_index = 0
        self._projector: Projector | None = None
        self._axis_icr = icr_axis_model(robot) if self.steers_icr_axis and not self.uses_icr else None
        #: the forward offset (m) of the steered point (0: the reference point)
        self.steer_offset_m = self._axis_icr.x_icr if self._axis_icr is not None else 0.0
        self._steer_projector: Projector | None = None
        self._segment: Path | None = None  # the active segment (None before set_path)
        self._at_end = False  # at the end of the last segment: commanding stops until the next set_path
        self._remaining_after = 0.0
        self._stop_after = 0.0  # the following segments' length up to where the robot stops (`stop_distance`)
        self._cusp_ahead = False
        self._end_tolerance_m = self.segment_end_tolerance_m
        self.goal_beyond_m = 0.0
        self.last_projection: Projection | None = None

    # -- lifecycle ---------------------------------------------------------------------------------
    def set_path(self, path: PathSequence) -> None:
        """Start following ``path`` from its first segment."""
        if not self.supports_reverse and any(not seg.forward for seg in path):
            raise ConfigError(f"controller {self.name!r} cannot drive reverse segments")
        self._seq = path
        self._seg_index = 0
        self._at_end = False
        self.goal_beyond_m = 0.0
        self._start_segment()

    def set_goal_beyond(self, length_m: float) -> None:
        """The goal lies ``length_m`` (m, ≥ 0) beyond the end of the path being followed (a local path
        cut from a longer global one): the goal term of the speed law (eq. 3.8) then brakes for the real
        goal, not for the end of each local path. Reset to 0 by :meth:`set_path`."""
        if not (math.isfinite(length_m) and length_m >= 0):
            raise ConfigError(f"goal_beyond must be a non-negative number of m, got {length_m}")
        self.goal_beyond_m = float(length_m)

    def set_desired_speed(self, v_mps: float) -> None:
        """The nominal speed v_n (m/s, > 0); the speed laws scale it down."""
        if not (math.isfinite(v_mps) and v_mps > 0):
            raise ConfigError(f"desired speed must be a positive number of m/s, got {v_mps}")
        self.desired_speed_mps = float(v_mps)

    def reset(self) -> None:
        if self._seq is not None:
            self.set_path(self._seq)

    @property
    def path(self) -> PathSequence | None:
        return self._seq

    @property
    def active_segment(self) -> Path | None:
        """The segment being followed (None before ``set_path``; the last one at the end of the path)."""
        return self._segment

    @property
    def segment_index(self) -> int:
        return self._seg_index

    @property
    def done(self) -> bool:
        """At the end of the path: the controller commands stops (``END_OF_PATH``) until the next
        ``set_path``. Not a success by itself: see `gerona.navigation.Follower`."""
        return self._at_end

    def _start_segment(self) -> None:
        assert self._seq is not None
        seg = self._seq[self._seg_index]
        self._segment = seg
        self._curv_window = (seg.curvature_window(self.speed_law.look_ahead_dist), seg.s.tolist())
        self._projector = Projector(seg)
        # the steered point is the pivot: it runs along the pivot's path at the heading the plan holds
        self._steer_segment = pivot_segment(seg, self.steer_offset_m) if self.steer_offset_m else seg
        self._steer_projector = Projector(self._steer_segment) if self.steer_offset_m else None
        self._remaining_after = sum(p.length for p in self._seq.segments[self._seg_index + 1 :])
        self._stop_after, self._cusp_ahead = 0.0, False
        for nxt in self._seq.segments[self._seg_index + 1 :]:
            if nxt.forward != seg.forward:  # a cusp: the direction flips there, so the robot stops
                self._cusp_ahead = True
                break
            self._stop_after += nxt.length
        # a cusp is driven to (the speed law crawls onto it); a switch 5 cm early shifted the next segment's
        # start by as much, and a car reversing from there on its tightest arc swung into a pillar
        self._end_tolerance_m = end_tolerance_m(
            self._seq, self._seg_index, self.segment_end_tolerance_m, self.cusp_end_tolerance_m
        )
        self.last_projection = None
        self.on_segment_start(seg)

    def on_segment_start(self, segment: Path) -> None:  # an optional hook: does nothing by default
        """Hook: a new segment (or the first) becomes active; reset per-segment state here."""

    # -- the control step --------------------------------------------------------------------------
    def step(self, obs: Observation, dt: float) -> ControlOutput:
        """One control cycle: project, test the segment end, compute, check the command."""
        seg = self._segment
        if seg is None:
            return ControlOutput(self._stop, ControlStatus.ERROR, "no path set")
        if self._at_end:
            return ControlOutput(self._stop, ControlStatus.END_OF_PATH, END_OF_PATH_REASON)
        pose = obs.pose
        assert self._projector is not None, "set with the segment"
        proj = self._projector.update(pose.x, pose.y, pose.yaw)
        if proj.at_end or proj.distance_to_end <= self._end_tolerance_m:
            nxt = self._next_segment(proj, pose.x, pose.y, pose.yaw)
            if nxt is None:
                return ControlOutput(self._stop, ControlStatus.END_OF_PATH, END_OF_PATH_REASON)
            proj, seg = nxt, self._segment
            assert seg is not None, "the next segment"
        self.last_projection = proj
        if self._axis_icr is None:
            out = self.compute(obs, proj, seg, dt)
        else:
            out = self._compute_on_icr_axis(obs, seg, dt)
        cmd = out.command
        limited = self._limit_command(cmd)  # the same object when finite and within the limits
        if limited is cmd:
            return out
        if limited is None:
            return ControlOutput(self._stop, ControlStatus.ERROR, f"{self.name}: non-finite command")
        return out._replace(command=limited)

    def _compute_on_icr_axis(self, obs: Observation, seg: Any, dt: float) -> ControlOutput:
        """The unicycle law for the point on the ICR axis, the command for the ICR model's treads.

        On a skid-steered robot the reference point slips sideways at v_y = −x_ICR·ω (eq. 4.3); the point
        x_ICR ahead on the body axis does not (its velocity is v_x along the heading), so it moves as the
        unicycle the law was made for: the law gets that point's pose and its projection onto the pivot's
        path (`gerona.path.pivot.pivot_segment`: the segment moved by x_ICR along the heading the body
        holds on it, tangent plus asin(x_ICR·K), the heading a plan's footprint is checked at — steering
        the pivot along the reference point's own path held the body on that path's tangent instead and
        swung its rear outwards in tight turns); the segment's end is still tested at the reference point,
        so the follower's rules are unchanged. Its (v, ω) is sent as
        the `VelocityCommand` whose nominal treads (v ∓ w·ω, w the half track) are the ICR model's treads
        for (v, ω), eq. (4.2), so that the robot turns at ω where the model holds (as HBZ's
        ``velocity_from_icr``).
        """
        if self._steer_projector is None:  # ICRs beside the reference point: it does not slip
            assert self.last_projection is not None
            out = self.compute(obs, self.last_projection, seg, dt)
        else:
            pose = obs.pose
            c, s = math.cos(pose.yaw), math.sin(pose.yaw)
            x, y = pose.x + self.steer_offset_m * c, pose.y + self.steer_offset_m * s
            proj = self._steer_projector.update(x, y, pose.yaw)
            out = self.compute(obs._replace(pose=Pose2D(x, y, pose.yaw)), proj, self._steer_segment, dt)
        cmd = out.command
        if not isinstance(cmd, VelocityCommand):
            return out
        vl, vr = self._axis_icr.track_speeds(cmd.v, cmd.omega)  # type: ignore[union-attr]
        w = self.robot.half_track_m
        return out._replace(command=VelocityCommand(0.5 * (vl + vr), (vr - vl) / (2.0 * w)))

    def _next_segment(self, proj: Projection, x: float, y: float, yaw: float) -> Projection | None:
        """Switch to the next segment(s) at a segment's end (a cusp); None at the end of the last one (the
        controller then stays on it and commands stops)."""
        assert self._seq is not None
        while proj.at_end or proj.distance_to_end <= self._end_tolerance_m:
            if self._seg_index + 1 >= len(self._seq):
                self.last_projection = proj
                self._at_end = True
                return None
            self._seg_index += 1
            self._start_segment()
            assert self._projector is not None, "set with the segment"
            proj = self._projector.update(x, y, yaw)
        return proj

    @abstractmethod
    def compute(self, obs: Observation, proj: Projection, segment: Path, dt: float) -> ControlOutput:
        """The control law for the active segment, given the projection of the robot onto it."""

    def stop_distance(self, proj: Projection) -> float:
        """Arc length (m) from projection ``proj`` on the active segment to where the robot must stop: the
        next cusp (the direction flips there: the original's goal distance is to its subpath's end, and a
        car that reached a cusp at speed overshot it by v²/2a, in reverse, where its lidar is blind), else
        the path's end, or the goal beyond it (`set_goal_beyond`)."""
        beyond = 0.0 if self._cusp_ahead else self.goal_beyond_m
        return proj.distance_to_end + self._stop_after + beyond

    def cusp_speed_cap(self, proj: Projection) -> float:
        """The speed (m/s) from which the robot stops at the next cusp (`stop_distance`) decelerating at
        `CUSP_DECEL_MPS2` (at most half its deceleration limit): √(2·a·d); inf without a cusp ahead."""
        if not self._cusp_ahead:
            return math.inf
        a = min(CUSP_DECEL_MPS2, 0.5 * self.robot.limits.decel_mps2)
        return math.sqrt(2.0 * a * max(self.stop_distance(proj), 0.0))

    def speed_factor(self, obs: Observation, proj: Projection, segment: Path) -> float:
        """The exponential speed factor of eq. (3.10) at the current projection (1 if disabled), and at most
        the fraction of v_n from which the robot stops at the next cusp (`cusp_speed_cap`, law or none)."""
        cap = self.cusp_speed_cap(proj) / self.desired_speed_mps
        f = self._exp_factor(obs, proj, segment)
        return cap if cap < f else f

    def _exp_factor(self, obs: Observation, proj: Projection, segment: Path) -> float:
        p = self.speed_law
        if not p.enabled:
            return 1.0
        cloud = obs.obstacles
        d_o, a_o = nearest_obstacle(cloud) if len(cloud) else (FAR_M, 0.0)
        if segment is self._segment:  # the per-segment table of Path.curvature_lookahead, read inline
            w, s_list = self._curv_window
            i = proj.index
            s0 = s_list[i]
            ci = w[i] + (proj.s - s0) / (s_list[i + 1] - s0) * (w[i + 1] - w[i])
        else:
            ci = segment.curvature_lookahead(proj.index, proj.s, p.look_ahead_dist)
        return exp_factor(
            p,
            ci,
            obs.twist.omega,
            d_o,
            a_o,
            # the goal is the sequence's end, or beyond it (set_goal_beyond); a cusp has `cusp_speed_cap`
            proj.distance_to_end + self._remaining_after + self.goal_beyond_m,
            not segment.forward,
        )

    def stop(self, reason: str, status: ControlStatus = ControlStatus.ERROR) -> ControlOutput:
        return ControlOutput(self._stop, status, reason)
