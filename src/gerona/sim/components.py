"""The models of the simulated components that a scenario and the engines share: one frozen, validated
pydantic model each, used as it is by the scenario (`gerona.sim.scenario`, its YAML blocks ``terrain:``,
``terrain_patches:``, ``sensors.pose_source:``, ``sensors.lidar:``, ``actuators:`` and
``target.detector:``) and by the runtime objects (`Simulator`, `MujocoSimulator`, `Lidar`,
`PersonDetector`).

A bad value is a `ParamError` naming the field and the value, inside a scenario with the scenario's path
(``terrain.roughness: …``), built directly (``Terrain(roughness=2)``) with the field's (``roughness: …``).
Angles a user writes are in degrees where the field says ``_deg``; the radians the code uses are
properties (``fov_rad``, ``resolution_rad``).
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import BeforeValidator, Field, ValidationError, model_validator

from gerona.config_file import short_repr
from gerona.core.models import StrictModel
from gerona.input_limits import MAX_CONTROL_RATE_HZ, MAX_LIDAR_BEAMS
from gerona.param_types import ParamError
from gerona.sim.scenario_types import Finite, NonNeg, Positive, PositiveNumber, _integer

#: A scan or detection rate (Hz): positive, at most the control rate's limit.
Rate = Annotated[PositiveNumber, Field(le=MAX_CONTROL_RATE_HZ)]
#: A field of view (°), in (0, 360].
FieldOfView = Annotated[Positive, Field(le=360)]


class _Component(StrictModel):
    """A component model whose construction raises `ParamError` (the first refused field and its value)."""

    def __init__(self, **data: Any) -> None:
        try:
            super().__init__(**data)
        except ValidationError as exc:
            errors = exc.errors()
            e = errors[0]
            loc = [str(p) for p in e["loc"]]
            more = f"; and {len(errors) - 1} more" if len(errors) > 1 else ""
            err = (e.get("ctx") or {}).get("error")
            if isinstance(err, ParamError):  # a check across fields names its field itself
                raise ParamError(".".join([*loc, err.param]), f"{err.detail}{more}") from None
            msg = e["msg"].removeprefix("Value error, ")
            if e["type"] == "extra_forbidden":
                msg = "unknown field"
            shown = "" if e["type"] == "missing" else f" (got {short_repr(e.get('input'))})"
            raise ParamError(".".join(loc) or type(self).__name__, f"{msg}{shown}{more}") from None


class Terrain(_Component):
    """A terrain: ``name`` (a terrain of the robot, `gerona.robots.terrain.terrain_names`, checked when the
    run is built) selects the robot's true ICR set; ``roughness`` is the std of the seeded, exponentially
    correlated (``correlation_s``) slip disturbance on each track / drive (dimensionless, e.g. 0.05 = 5 %
    speed noise)."""

    name: str = "flat"
    roughness: Annotated[NonNeg, Field(lt=1)] = 0.0
    correlation_s: Positive = 0.3

    def __init__(
        self, name: str = "flat", roughness: float = 0.0, correlation_s: float = 0.3, **unknown: Any
    ) -> None:
        # positional as the engines' callers write it; an unknown key is refused by name (ParamError)
        super().__init__(name=name, roughness=roughness, correlation_s=correlation_s, **unknown)


class PoseSourceConfig(_Component):
    """Where the controller's pose comes from.

    ``mode="ground_truth"``: the true pose. ``mode="odometry"``: the true pose seen through an offset
    that drifts with distance travelled (``drift_xy_m_per_sqrt_m``, ``drift_yaw_rad_per_sqrt_m``), plus
    white noise (``noise_xy_m``, ``noise_yaw_rad``). Localisation jumps (faults) act in both modes.
    ``encoder_noise_mps`` and ``gyro_noise_rps`` are the std of the measured wheel speeds and yaw rate.
    """

    mode: Literal["ground_truth", "odometry"] = "ground_truth"
    noise_xy_m: NonNeg = 0.0
    noise_yaw_rad: NonNeg = 0.0
    drift_xy_m_per_sqrt_m: NonNeg = 0.0
    drift_yaw_rad_per_sqrt_m: NonNeg = 0.0
    encoder_noise_mps: NonNeg = 0.01
    gyro_noise_rps: NonNeg = 0.005


class TerrainPatch(_Component):
    """An axis-aligned rectangle (world frame, m) whose ground is ``terrain`` (a terrain of the robot,
    checked when the run is built): while the robot's reference point is inside, the true vehicle uses that
    terrain's ICR set."""

    terrain: str
    x_min: Finite
    x_max: Finite
    y_min: Finite
    y_max: Finite

    def __init__(
        self, terrain: str, x_min: float, x_max: float, y_min: float, y_max: float, **unknown: Any
    ) -> None:
        super().__init__(terrain=terrain, x_min=x_min, x_max=x_max, y_min=y_min, y_max=y_max, **unknown)

    @model_validator(mode="after")
    def _ordered(self) -> TerrainPatch:
        if not self.x_min < self.x_max:
            raise ParamError("x_max", f"must exceed x_min ({self.x_min:g}), got {self.x_max:g}")
        if not self.y_min < self.y_max:
            raise ParamError("y_max", f"must exceed y_min ({self.y_min:g}), got {self.y_max:g}")
        return self

    def contains(self, x: float, y: float) -> bool:
        return self.x_min <= x <= self.x_max and self.y_min <= y <= self.y_max


class ActuatorConfig(_Component):
    """The actuator chain of the simulated base: the first-order lags of the drive and of the steering
    (None: the robot's), a command delay in control cycles, and how the base driver limits a track command
    above V_m (``scale`` both tracks together, keeping the curvature, equations §7.6, or ``clip`` each)."""

    time_constant_s: NonNeg | None = None
    steer_time_constant_s: NonNeg | None = None
    delay_cycles: Annotated[int, BeforeValidator(_integer), Field(ge=0, le=100)] = 0
    saturation: Literal["scale", "clip"] = "scale"


class LidarConfig(_Component):
    """A 2-D lidar (`gerona.sim.lidar.Lidar`) of at most `MAX_LIDAR_BEAMS` beams (``fov_deg /
    resolution_deg``; ``fov_rad`` and ``resolution_rad`` in radians), the field of view centred on the
    robot's x axis, mounted at (``mount_x_m``, ``mount_y_m``) in the body frame. A hit beyond
    ``range_max_m`` reads ``inf``, a surface nearer than ``range_min_m`` ``-inf`` (REP-117); with a full
    circle the resolution is rounded so that the beams close it evenly."""

    range_max_m: Positive = 10.0
    range_min_m: NonNeg = 0.05
    fov_deg: FieldOfView = 360.0
    resolution_deg: Annotated[Positive, Field(le=45)] = 1.0
    noise_std_m: NonNeg = 0.01
    rate_hz: Rate = 10.0
    mount_x_m: Finite = 0.0
    mount_y_m: Finite = 0.0

    @model_validator(mode="after")
    def _consistent(self) -> LidarConfig:
        if not self.range_max_m > self.range_min_m:
            raise ParamError("range_max_m", f"must exceed range_min_m ({self.range_min_m:g}), got "
                                            f"{self.range_max_m:g}")  # fmt: skip
        if self.resolution_deg > self.fov_deg:
            raise ParamError("resolution_deg", f"must be at most fov_deg ({self.fov_deg:g}°), got "
                                               f"{self.resolution_deg:g}°")  # fmt: skip
        beams = self.fov_deg / self.resolution_deg
        if beams > MAX_LIDAR_BEAMS:
            raise ParamError(
                "resolution_deg",
                f"{self.resolution_deg:g}° over fov_deg {self.fov_deg:g}° is {beams:.0f} beams, more than "
                f"the limit MAX_LIDAR_BEAMS = {MAX_LIDAR_BEAMS}",
            )
        return self

    @property
    def fov_rad(self) -> float:
        """The field of view (rad)."""
        return math.radians(self.fov_deg)

    @property
    def resolution_rad(self) -> float:
        """The angle between beams (rad)."""
        return math.radians(self.resolution_deg)

    @property
    def period_s(self) -> float:
        """Time between scans (s)."""
        return 1.0 / self.rate_hz


class DetectorParams(_Component):
    """The simulated person detector (`gerona.sim.detector.PersonDetector`): position noise per axis
    (reported as the detection's ``std_m``; None when 0), range, field of view centred ahead (``fov_rad`` in
    radians), missed detections, occlusion, its rate, and the sensor's offset ahead of the reference
    point."""

    noise_std_m: NonNeg = 0.05
    range_m: Positive = 12.0
    min_range_m: NonNeg = 0.3
    fov_deg: FieldOfView = 270.0
    miss_probability: Annotated[NonNeg, Field(le=1)] = 0.05
    occlusion: Annotated[bool, Field(strict=True)] = True
    rate_hz: Rate = 10.0
    sensor_offset_x_m: Finite = 0.0

    @model_validator(mode="after")
    def _range(self) -> DetectorParams:
        if not self.range_m > self.min_range_m:
            raise ParamError("range_m", f"must exceed min_range_m ({self.min_range_m:g}), got "
                                        f"{self.range_m:g}")  # fmt: skip
        return self

    @property
    def fov_rad(self) -> float:
        """The field of view (rad)."""
        return math.radians(self.fov_deg)


__all__ = ["ActuatorConfig", "DetectorParams", "LidarConfig", "PoseSourceConfig", "Terrain", "TerrainPatch"]
