"""The YAML scenario format, validated with pydantic; errors name the file, the field and the value.

A scenario says which robot drives which path on which terrain with which controller, and what the
simulator adds (obstacles, sensors, actuators, faults). See ``docs/scenarios.md`` and the built-in files
in ``gerona/scenarios/``.
"""

from __future__ import annotations

import math
from pathlib import Path as FsPath
from typing import Annotated, Any, Literal

from pydantic import (
    BeforeValidator,
    Field,
    PrivateAttr,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)

from gerona.config_file import format_validation_error, kind, read_yaml_mapping
from gerona.core.models import StrictModel
from gerona.errors import ConfigError
from gerona.input_limits import (
    MAX_CONTROL_CYCLES,
    MAX_CONTROL_RATE_HZ,
    MAX_LIST_ITEMS,
    MAX_OBSTACLES,
    MAX_PATH_POINTS,
    MAX_PHYSICS_STEPS,
    MAX_SIM_RATE_HZ,
)
from gerona.param_types import ParamError
from gerona.robots.description import FootprintSpec, resolve_robot_path
from gerona.sim import scenario_checks as checks
from gerona.sim.components import (
    ActuatorConfig,
    DetectorParams,
    LidarConfig,
    PoseSourceConfig,
    Terrain,
    TerrainPatch,
)
from gerona.sim.scenario_types import (
    MUJOCO_MIN_PHYSICS_HZ,
    Finite,
    NonNeg,
    Number,
    Point,
    PoseSpec,
    Positive,
    PositiveNumber,
    _integer,
)
from gerona.sim.scenario_world import (
    ConstantVelocityMotionSpec,
    CrossingMotionSpec,
    MapSpec,
    MotionSpec,
    ObstacleSpec,
    WaypointsMotionSpec,
)

__all__ = [
    "ActuatorConfig",
    "AvoiderSpec",
    "ConstantVelocityMotionSpec",
    "ControllerSpec",
    "CrossingMotionSpec",
    "DetectorParams",
    "FaultSpec",
    "FootprintSpec",
    "LidarConfig",
    "LimitsSpec",
    "LocalPlannerSpec",
    "MapSpec",
    "MotionSpec",
    "ObstacleSpec",
    "PaceLegSpec",
    "PathSpec",
    "PoseSpec",
    "RobotSpec",
    "Scenario",
    "SensorsSpec",
    "SimSpec",
    "TargetSpec",
    "TerrainPatch",
    "WaypointsMotionSpec",
    "load_scenario",
    "parse_scenario",
]


class LimitsSpec(StrictModel):
    max_speed_mps: Positive | None = None
    max_reverse_speed_mps: Positive | None = None
    max_yaw_rate_rps: Positive | None = None
    max_accel_mps2: Positive | None = None
    max_decel_mps2: Positive | None = None
    max_track_speed_mps: Positive | None = None
    max_steer_rad: Positive | None = None
    max_steer_rate_rps: Positive | None = None
    max_yaw_accel_rps2: Positive | None = None


class RobotSpec(StrictModel):
    """A robot and the fields to override. ``preset``: a preset name or a robot description file (a
    ``.yaml`` path, relative to the scenario file; `gerona.robots.description`). ``controller_icr`` is
    the ICR model the *controller* assumes: a terrain name of the robot, ``differential`` (ideal), or five
    numbers (x, y_l, y_r, α_l, α_r)."""

    preset: str = "summit_xl"
    limits: LimitsSpec | None = None
    footprint: FootprintSpec | None = None
    track_width_m: Positive | None = None
    wheelbase_m: Positive | None = None
    actuator_time_constant_s: NonNeg | None = None
    steer_time_constant_s: NonNeg | None = None
    controller_icr: str | tuple[Finite, Finite, Finite, Positive, Positive] | None = None

    @field_validator("preset")
    @classmethod
    def _preset(cls, v: str) -> str:
        from gerona.robots.presets import PRESETS

        if v not in PRESETS and not v.lower().endswith((".yaml", ".yml")):
            raise ValueError(
                f"unknown robot preset {v!r}; choose one of {', '.join(sorted(PRESETS))}, or give a robot "
                "description file (.yaml)"
            )
        return v

    @field_validator("controller_icr", mode="before")
    @classmethod
    def _icr(cls, v: Any) -> Any:
        if v is None or isinstance(v, str):
            return v
        if isinstance(v, list | tuple) and len(v) == 5:
            return v
        raise ValueError(
            "expected a terrain name of the preset, 'differential', or five numbers "
            f"(x_icr, y_icr_l, y_icr_r, alpha_l, alpha_r), got {kind(v)}"
        )


class PathSpec(StrictModel):
    """Exactly one of ``generator`` (with ``params``), ``file``, ``points`` or ``segments``."""

    generator: Literal["lemniscate", "u_curve", "oval", "rectangle_field", "circle", "straight"] | None = None
    params: dict[str, Any] = Field(default_factory=dict)
    file: Annotated[str, Field(min_length=1)] | None = None
    points: Annotated[list[Point], Field(min_length=2, max_length=MAX_PATH_POINTS)] | None = None
    segments: Annotated[list[list[Finite]], Field(min_length=1, max_length=MAX_LIST_ITEMS)] | None = None
    start: PoseSpec | None = None
    reverse: bool = False  # drive every segment in the opposite direction (backwards)

    @field_validator("params")
    @classmethod
    def _generator_params(cls, v: dict[str, Any], info: ValidationInfo) -> dict[str, Any]:
        generator = info.data.get("generator")
        if generator is None:
            if v:
                raise ValueError(f"params are the generator's: give a generator, or remove {', '.join(v)}")
            return v
        return checks.check_generator_params(generator, v)

    @model_validator(mode="after")
    def _one_source(self) -> PathSpec:
        given = [k for k in ("generator", "file", "points", "segments") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(
                f"give exactly one of generator, file, points, segments (got {', '.join(given) or 'none'})"
            )
        if self.segments is not None:
            n = checks.segment_samples(self.segments)
            if n > MAX_PATH_POINTS:
                raise ParamError(
                    "segments",
                    f"these segments would have about {n:.3g} samples, more than the limit "
                    f"MAX_PATH_POINTS = {MAX_PATH_POINTS}",
                )
        return self


#: The controller of a scenario or a ros-node configuration that names none: the orthogonal-exponential
#: family, which has an implementation for every kinematics (differential, skid-steer, Ackermann,
#: bi-steer, omni), so that the default works on any robot.
DEFAULT_CONTROLLER = "orthexp"


class ControllerSpec(StrictModel):
    """``name``: a registered or family name; ``params``: its parameters (checked when the run is built,
    where the robot's kinematics pick the implementation); ``speed_law``: `ExpSpeedParams` fields."""

    name: Annotated[str, Field(min_length=1)] = DEFAULT_CONTROLLER
    params: dict[str, Any] = Field(default_factory=dict)
    speed_law: dict[str, Any] = Field(default_factory=dict)

    @field_validator("speed_law")
    @classmethod
    def _speed_law(cls, v: dict[str, Any]) -> dict[str, Any]:
        return dict(checks.check_speed_law(v))


class SensorsSpec(StrictModel):
    lidar: LidarConfig | None = None
    pose_source: PoseSourceConfig = Field(default_factory=PoseSourceConfig)


class FaultSpec(StrictModel):
    """``localization_jump`` (t_s, dx_m, dy_m, dyaw_rad, ramp_s), ``actuator`` (t_start_s, t_end_s, side,
    factor), ``dropout`` (t_start_s, t_end_s)."""

    type: Literal["localization_jump", "actuator", "dropout"]
    t_s: NonNeg | None = None
    dx_m: Finite = 0.0
    dy_m: Finite = 0.0
    dyaw_rad: Finite = 0.0
    ramp_s: NonNeg = 0.0
    t_start_s: NonNeg | None = None
    t_end_s: Annotated[Number, Field(gt=0)] = math.inf
    side: Literal["left", "right", "both"] = "both"
    factor: Annotated[Number, Field(ge=0, le=1)] = 0.0

    @model_validator(mode="after")
    def _fields(self) -> FaultSpec:
        if self.type == "localization_jump" and self.t_s is None:
            raise ValueError("a localization_jump needs t_s")
        if self.type in ("actuator", "dropout") and self.t_start_s is None:
            raise ValueError(f"a {self.type} fault needs t_start_s")
        if self.type == "dropout" and not math.isfinite(self.t_end_s):
            raise ValueError("a dropout needs a finite t_end_s")
        return self


class AvoiderSpec(StrictModel):
    """The last-line collision avoider (growing collision box, original-framework §5); ``params`` as
    `gerona.safety.collision_box.CollisionBoxParams`. ``abort``: end the run at the first stop."""

    enabled: bool = True
    params: dict[str, Any] = Field(default_factory=dict)
    abort: bool = False

    @field_validator("params")
    @classmethod
    def _params(cls, v: dict[str, Any]) -> dict[str, Any]:
        return dict(checks.check_avoider(v))


class LocalPlannerSpec(StrictModel):
    """The high-speed local planner (thesis §5.3): ``name`` a variant, ``params`` its parameters, and
    ``k_o`` (m) of the obstacle speed factor eq. (5.2) on top of the controller's speed law."""

    name: str = "astar_restructured"
    params: dict[str, Any] = Field(default_factory=dict)
    k_o: NonNeg = 0.3

    @model_validator(mode="before")
    @classmethod
    def _check(cls, data: Any) -> Any:
        if isinstance(data, dict) and isinstance(data.get("params", {}), dict):
            name = data.get("name", "astar_restructured")
            if isinstance(name, str):
                return {**data, "params": checks.check_local_planner(name, data.get("params", {}))}
        return data


class SimSpec(StrictModel):
    """``engine``: ``builtin`` (the ICR simulator) or ``mujoco`` (multibody physics, the optional
    ``gerona[mujoco]`` extra; physics then runs at ``max(sim_rate_hz, 500)`` Hz). ``vehicle_model``:
    ``fidelity`` (the skid-steer effects of `gerona.sim.vehicle_model`, ``vehicle_effects`` a subset of
    them, default ``actuator_chain`` and ``speed_roughness``) or ``kinematic`` (the plain identified ICR
    model).
    ``max_error_m``: the lateral error that ends a run as lost (and the farthest start from the path);
    ``goal_tolerance_m``: how near the path's end point the robot must come for the run to complete (None:
    half the robot's width, at least 0.15 m; `gerona.navigation.follower.default_goal_tolerance`).
    ``log_start_time_s``: the absolute time (s since 1970-01-01 UTC) of the run's t = 0 in its MCAP log
    (``--record``); default 2000-01-01T00:00:00Z (`gerona.io.topics.DEFAULT_START_TIME_S`)."""

    control_rate_hz: Annotated[PositiveNumber, Field(le=MAX_CONTROL_RATE_HZ)] = 50.0
    sim_rate_hz: Annotated[PositiveNumber, Field(le=MAX_SIM_RATE_HZ)] = 200.0
    duration_s: PositiveNumber = 600.0
    stop_on_collision: bool = True
    max_error_m: Positive = 10.0
    goal_tolerance_m: Positive | None = None
    engine: Literal["builtin", "mujoco"] = "builtin"
    log_start_time_s: Annotated[float, Field(ge=0, le=2_000_000_000, allow_inf_nan=False)] = 946_684_800.0
    vehicle_model: Literal["fidelity", "kinematic"] = "fidelity"
    vehicle_effects: list[Literal["actuator_chain", "icr_shift", "traction", "speed_roughness"]] | None = None

    @model_validator(mode="after")
    def _rates(self) -> SimSpec:
        """Physics at least as fast as control; at most `MAX_CONTROL_CYCLES` and `MAX_PHYSICS_STEPS`."""
        if self.sim_rate_hz < self.control_rate_hz:
            raise ParamError(
                "sim_rate_hz",
                f"{self.sim_rate_hz:g} Hz must be >= sim.control_rate_hz ({self.control_rate_hz:g} Hz)",
            )
        cycles = self.duration_s * self.control_rate_hz
        if cycles > MAX_CONTROL_CYCLES:
            raise ParamError(
                "duration_s",
                f"{self.duration_s:g} s at sim.control_rate_hz {self.control_rate_hz:g} Hz is {cycles:.3g} "
                f"control cycles, more than the limit MAX_CONTROL_CYCLES = {MAX_CONTROL_CYCLES}",
            )
        physics_hz = self.sim_rate_hz
        if self.engine == "mujoco":
            physics_hz = max(physics_hz, MUJOCO_MIN_PHYSICS_HZ)
        steps = self.duration_s * physics_hz
        if steps > MAX_PHYSICS_STEPS:
            raise ParamError(
                "duration_s",
                f"{self.duration_s:g} s at {physics_hz:g} Hz physics (sim.sim_rate_hz) is {steps:.3g} "
                f"physics steps, more than the limit MAX_PHYSICS_STEPS = {MAX_PHYSICS_STEPS}",
            )
        return self

    @model_validator(mode="after")
    def _effects(self) -> SimSpec:
        if self.vehicle_model == "kinematic" and self.vehicle_effects:
            raise ValueError("vehicle_effects: the kinematic vehicle model has no effects to choose")
        return self


class PaceLegSpec(StrictModel):
    """One leg of a person's pace programme: ``speed_mps`` for ``duration_s`` or ``distance_m`` (exactly
    one); speed 0 with a duration is a stop; ``turn_back`` reverses the direction along the route first."""

    speed_mps: NonNeg
    duration_s: Positive | None = None
    distance_m: Positive | None = None
    turn_back: bool = False
    accel_mps2: Positive | None = None  # None: the target's accel_mps2

    @model_validator(mode="after")
    def _one_extent(self) -> PaceLegSpec:
        if (self.duration_s is None) == (self.distance_m is None):
            raise ValueError("a pace leg needs exactly one of duration_s and distance_m")
        if self.distance_m is not None and self.speed_mps == 0:
            raise ValueError("a leg with speed_mps 0 never covers distance_m: give duration_s (a stop)")
        return self


class TargetSpec(StrictModel):
    """The person to follow (``gerona follow``): a route (default: the scenario's ``path``), a pace
    programme, the person's radius, and the detector and tracker that see them."""

    route: PathSpec | None = None
    loop: bool = False
    legs: Annotated[list[PaceLegSpec], Field(min_length=1, max_length=MAX_LIST_ITEMS)]
    repeat: bool = False
    accel_mps2: Positive = 1.5
    radius_m: Positive = 0.25
    start_s: NonNeg = 0.0
    start_delay_s: NonNeg = 0.0
    detector: DetectorParams = Field(default_factory=DetectorParams)
    tracker: dict[str, Any] = Field(default_factory=dict)

    @field_validator("tracker")
    @classmethod
    def _tracker(cls, v: dict[str, Any]) -> dict[str, Any]:
        return dict(checks.check_tracker(v))


class Scenario(StrictModel):
    """A complete, validated scenario. Build with :func:`load_scenario` or ``Scenario.model_validate``."""

    name: str = "scenario"  # a plain file stem: it names output files
    description: str = ""
    robot: RobotSpec = Field(default_factory=RobotSpec)
    terrain: Terrain = Field(default_factory=Terrain)
    path: PathSpec | None = None  # required by `gerona run`; `gerona navigate` plans its own
    map: MapSpec | None = None
    start: PoseSpec | None = None
    controller: ControllerSpec = Field(default_factory=ControllerSpec)
    speed: PositiveNumber = 1.0  # at most the robot's limits.max_speed_mps (checked when the run is built)
    obstacles: Annotated[list[ObstacleSpec], Field(max_length=MAX_OBSTACLES)] = Field(default_factory=list)
    sensors: SensorsSpec = Field(default_factory=SensorsSpec)
    actuators: ActuatorConfig = Field(default_factory=ActuatorConfig)
    faults: Annotated[list[FaultSpec], Field(max_length=MAX_LIST_ITEMS)] = Field(default_factory=list)
    sim: SimSpec = Field(default_factory=SimSpec)
    supervisors: list[dict[str, Any]] = Field(default_factory=list)
    collision_avoider: AvoiderSpec | None = None
    local_planner: LocalPlannerSpec | None = None
    target: TargetSpec | None = None  # person following (`gerona follow`)
    following: dict[str, Any] = Field(default_factory=dict)  # gerona.following.FollowingParams
    navigator: dict[str, Any] = Field(default_factory=dict)  # gerona.navigation.navigator_options
    terrain_patches: Annotated[list[TerrainPatch], Field(max_length=MAX_LIST_ITEMS)] = Field(
        default_factory=list
    )
    seed: Annotated[int, BeforeValidator(_integer), Field(ge=0, lt=2**63)] = 0
    base_dir: str | None = Field(default=None, exclude=True)
    _source: str | None = PrivateAttr(default=None)

    @property
    def source(self) -> str:
        """Where the scenario came from, the start of its error messages: the file, or its name."""
        return self._source or self.name

    @field_validator("name")
    @classmethod
    def _name(cls, v: str) -> str:
        return checks.check_name(v)

    @field_validator("following")
    @classmethod
    def _following(cls, v: dict[str, Any]) -> dict[str, Any]:
        return dict(checks.check_following(v))

    @field_validator("supervisors")
    @classmethod
    def _supervisors(cls, v: list[dict[str, Any]]) -> list[dict[str, Any]]:
        return checks.check_supervisors(v)

    @model_validator(mode="before")
    @classmethod
    def _robot_file(cls, data: Any) -> Any:
        """``robot: NAME_OR_FILE`` is ``robot: {preset: NAME_OR_FILE}``; a relative robot file is made
        absolute against the scenario's folder (so that copies and overrides of the scenario keep it)."""
        if not isinstance(data, dict):
            return data
        robot = data.get("robot")
        if isinstance(robot, str):
            robot = {"preset": robot}
        if isinstance(robot, dict) and isinstance(robot.get("preset"), str):
            robot = {**robot, "preset": resolve_robot_path(robot["preset"], data.get("base_dir"))}
        return data if robot is None else {**data, "robot": robot}

    @field_validator("terrain", mode="before")
    @classmethod
    def _terrain_str(cls, v: Any) -> Any:
        return {"name": v} if isinstance(v, str) else v

    @field_validator("controller", mode="before")
    @classmethod
    def _controller_str(cls, v: Any) -> Any:
        return {"name": v} if isinstance(v, str) else v

    def with_overrides(self, **changes: Any) -> Scenario:
        """A re-validated copy. Shortcuts (`OVERRIDE_SHORTCUTS`): ``controller=NAME`` (resets its params),
        ``controller_params={...}`` (merged into them), ``terrain=NAME``, ``duration_s=T`` and
        ``engine="builtin"|"mujoco"`` (both in ``sim:``); any other key is a top-level field
        (``speed=V``, ``seed=N``, ``robot={...}``, …) and replaces it. None leaves a field as it is.
        Every value is validated like the YAML field it sets; unknown names are refused, listing the
        valid ones."""
        data = self.model_dump(exclude_none=False)
        data["base_dir"] = self.base_dir
        source = f"{self.source} (with overrides)"
        valid = sorted({*OVERRIDE_SHORTCUTS, *(n for n in Scenario.model_fields if n != "base_dir")})
        unknown = sorted(k for k in changes if k not in valid)
        if unknown:
            raise ConfigError(
                f"{source}: unknown scenario override(s) {', '.join(unknown)}; valid: {', '.join(valid)}"
            )
        # a controller name resets its params: apply it before controller_params, whatever the order
        for key, value in sorted(changes.items(), key=lambda kv: kv[0] != "controller"):
            if value is None:
                continue
            if key == "controller" and isinstance(value, str):
                data["controller"] = {
                    "name": value,
                    "params": {},
                    "speed_law": data["controller"]["speed_law"],
                }
            elif key == "controller_params":
                if not isinstance(value, dict):
                    raise ConfigError(
                        f"{source}: controller_params: expected a mapping of parameter names to values, "
                        f"got {kind(value)}"
                    )
                data["controller"]["params"] = {**data["controller"]["params"], **value}
            elif key == "terrain" and isinstance(value, str):
                data["terrain"]["name"] = value
            elif key in ("duration_s", "engine"):
                data["sim"][key] = value
            else:
                data[key] = value
        return parse_scenario(data, source=source, origin=self._source)


#: The `Scenario.with_overrides` names that are not top-level fields (or set a part of one).
OVERRIDE_SHORTCUTS = ("controller", "controller_params", "terrain", "duration_s", "engine")


def parse_scenario(data: Any, *, source: str = "scenario", origin: str | None = None) -> Scenario:
    """Validate a mapping into a `Scenario`; raises ConfigError naming ``source``, the fields and values.
    ``origin`` (default: ``source``) is kept as the scenario's `Scenario.source`."""
    if not isinstance(data, dict):
        raise ConfigError(f"{source}: a scenario must be a mapping, got {kind(data)}")
    try:
        scn = Scenario.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(exc, source, "scenario")) from None
    except RecursionError:
        raise ConfigError(f"{source}: invalid scenario: nested too deeply") from None
    scn._source = origin if origin is not None else source
    return scn


def load_scenario(file: str | FsPath) -> Scenario:
    """Load and validate a YAML scenario file (relative path files in it are relative to the file).

    Raises:
        ConfigError: the file is missing, a directory, empty, binary, not UTF-8, not YAML or not a mapping,
            or a field is invalid; the message starts with the file name.
    """
    p = FsPath(file)
    data = read_yaml_mapping(p, "scenario")
    return parse_scenario({**data, "base_dir": str(p.parent.resolve())}, source=str(p))
