"""MJCF models of the MuJoCo back-end: a four-wheel skid-steer, a differential robot, an Ackermann car.

The models are generated from a :class:`~gerona.robots.RobotModel` (track width, wheelbase, footprint,
limits, actuator time constant) and a :class:`BodySpec` (mass, wheel radius, …; the values the robot
presets do not carry, see :data:`BODY_SPECS` and their ``assumptions``). Frames (REP-103): the free body
``base`` has its origin at the robot's reference point (the geometric centre for skid-steer and
differential robots, the rear-axle centre for Ackermann, as in the built-in simulator) at wheel-axle
height, x forward, y left.

Wheels are cylinders on hinge joints, each driven by a ``<velocity>`` actuator (a stiff velocity servo,
gain ``kv``) whose torque is limited (``forcerange``) to what the motor of the preset can deliver; the
skid-steer's tyres slide laterally when it turns, which is what produces the ICR expansion of thesis
§4.3 — nothing in the model prescribes it. Terrain presets (:data:`TERRAINS`) set the tyre–ground
friction (MuJoCo's sliding, torsional and rolling coefficients) and the contact softness.

MuJoCo takes the larger of two geoms' coefficients: the floor carries the terrain's sliding friction
and no torsional or rolling friction, the tyres carry all three (the torsional one scaled to their
width), so that each robot's tyres get their own.

Geom groups: 0 the floor, 1 the scene's obstacles (what the lidar sees), 2 the robot.
Contact bits: the robot (``contype=2, conaffinity=1``) touches the floor and obstacles
(``contype=1, conaffinity=2``) but not itself; obstacles never touch the floor.

Reference: MuJoCo XML reference, https://mujoco.readthedocs.io/en/stable/XMLreference.html
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from gerona.errors import ConfigError
from gerona.robots import Kinematics, RobotModel
from gerona.sim.vehicle_model import TERRAIN_CONTACT
from gerona.sim.world import BoxObstacle, CircleObstacle, PolygonObstacle, World

__all__ = [
    "BODY_SPECS",
    "GROUP_OBSTACLES",
    "GROUP_ROBOT",
    "OBSTACLE_HEIGHT_M",
    "SUPPORTED_KINEMATICS",
    "TERRAINS",
    "BodySpec",
    "MjcfModel",
    "TerrainFriction",
    "body_spec",
    "build_mjcf",
    "terrain_friction",
]

GRAVITY_MPS2 = 9.81
GROUP_FLOOR = 0
GROUP_OBSTACLES = 1
GROUP_ROBOT = 2
#: Height of the obstacle prisms (m): taller than any robot, so the lidar's horizontal beams meet them.
OBSTACLE_HEIGHT_M = 1.0
#: Thickness (m) of the walls a polygon obstacle is made of (MuJoCo collides convex geoms only).
POLYGON_WALL_M = 0.02
#: Tyre width (m) the terrains' torsional coefficients are given for.
TORSIONAL_REFERENCE_WIDTH_M = 0.1
SUPPORTED_KINEMATICS = (Kinematics.SKID_STEER, Kinematics.DIFFERENTIAL, Kinematics.ACKERMANN)


@dataclass(frozen=True, slots=True)
class TerrainFriction:
    """Tyre–ground contact of a terrain preset.

    - ``sliding``: Coulomb friction coefficient μ (–), the same lengthwise and crosswise.
    - ``torsional``: MuJoCo's torsional coefficient (m) for a 0.1 m wide tyre: resisting torque =
      torsional · normal force; a tyre of width w gets ``torsional · w / 0.1`` (its contact patch).
    - ``rolling``: rolling resistance coefficient (m).
    - ``timeconst_s``: contact time constant (``solref``, s): larger is softer (grass gives way).
    """

    name: str
    sliding: float
    torsional: float
    rolling: float
    timeconst_s: float
    description: str = ""

    def __post_init__(self) -> None:
        for n in ("sliding", "torsional", "rolling", "timeconst_s"):
            v = getattr(self, n)
            if not (math.isfinite(v) and v >= 0.0):
                raise ConfigError(f"terrain {self.name!r}: {n} must be >= 0, got {v}")
        if self.sliding <= 0.0 or self.timeconst_s <= 0.0:
            raise ConfigError(f"terrain {self.name!r}: sliding and timeconst_s must be > 0")


#: Friction settings per terrain name: the sliding coefficient μ is the vehicle model's
#: (`gerona.sim.vehicle_model.TERRAIN_CONTACT`, with its sources; a robot file's own ``contact`` on the
#: terrain replaces it in `build_mjcf`), so that both engines have the same grip;
#: torsional and rolling resistance and the contact softness are assumed (the thesis gives none). Every
#: name of gerona.robots.terrain.SURFACES appears, so every scenario runs on either engine.
def _mu(name: str) -> float:
    return TERRAIN_CONTACT[name].friction


TERRAINS: dict[str, TerrainFriction] = {
    t.name: t
    for t in (
        TerrainFriction("flat", _mu("flat"), 0.02, 0.0005, 0.02, "generic hard floor"),
        TerrainFriction("lab", _mu("flat"), 0.02, 0.0005, 0.02, "laboratory floor: as flat"),
        TerrainFriction("asphalt", _mu("asphalt"), 0.03, 0.0005, 0.02, "dry asphalt: stiff"),
        TerrainFriction("macadam", _mu("macadam"), 0.03, 0.001, 0.025, "macadam: crushed stones"),
        TerrainFriction("vinyl", _mu("vinyl"), 0.01, 0.0003, 0.02, "indoor vinyl floor: smooth, stiff"),
        TerrainFriction("grass", _mu("grass"), 0.05, 0.004, 0.05, "grass: soft, high turning resistance"),
        TerrainFriction("grass_dirt", _mu("grass_dirt"), 0.04, 0.003, 0.04, "grass and dirt"),
        TerrainFriction("asphalt_gravel", _mu("asphalt_gravel"), 0.03, 0.002, 0.03, "asphalt with gravel"),
        TerrainFriction("uneven", _mu("uneven"), 0.05, 0.005, 0.05, "uneven high grass"),
        TerrainFriction("wet_grass", _mu("wet_grass"), 0.05, 0.004, 0.05, "wet grass: low grip"),
    )
}


def terrain_friction(name: str) -> TerrainFriction:
    """The friction preset of a terrain; raises ConfigError listing the known names."""
    try:
        return TERRAINS[name]
    except KeyError:
        raise ConfigError(
            f"terrain.name: the mujoco engine has no friction preset {name!r}; "
            f"choose one of {sorted(TERRAINS)}"
        ) from None


@dataclass(frozen=True, slots=True)
class BodySpec:
    """Physical values of a robot that its `RobotModel` does not carry (SI units).

    ``wheelbase_m``: front–rear axle distance of a skid-steer (Ackermann robots use the model's);
    ``com_x_m``: centre of mass ahead of the reference point; ``com_height_m``: above the ground;
    ``motor_torque_nm``: torque limit of each driven wheel (None: sized from the mass, the acceleration
    limit and the grip, see :func:`wheel_torque_limit`); ``servo_kv``: gain of the wheel velocity
    servos (N·m·s/rad); ``tyre_deflection_m``: static deflection of a tyre under its share of the
    weight and ``tyre_damping_ratio`` its damping (each wheel hangs on a vertical spring–damper slide:
    the tyre's compliance keeps all wheels on the ground while the robot skids; a rigid four-wheel
    chassis hops when it turns and loses most of its turning traction).
    """

    mass_kg: float
    wheel_radius_m: float
    wheel_width_m: float
    wheel_mass_kg: float
    wheelbase_m: float | None = None
    com_x_m: float = 0.0
    com_height_m: float = 0.15
    chassis_height_m: float = 0.2
    motor_torque_nm: float | None = None
    servo_kv: float = 20.0
    tyre_deflection_m: float = 0.01
    tyre_damping_ratio: float = 0.5
    assumptions: tuple[str, ...] = field(default=())


#: Per robot preset. Values are assumptions where the thesis gives none (listed per entry).
BODY_SPECS: dict[str, BodySpec] = {
    "summit_xl": BodySpec(
        mass_kg=50.0,
        wheel_radius_m=0.117,
        wheel_width_m=0.1,
        wheel_mass_kg=2.0,
        wheelbase_m=0.458,
        com_x_m=0.02,
        com_height_m=0.17,
        servo_kv=30.0,
        assumptions=(
            "Summit XL: 50 kg (thesis ≈ 50 kg), wheel radius 0.117 m, wheelbase 0.458 m (manufacturer's "
            "data), centre of mass 2 cm ahead of the centre, 0.17 m high",
        ),
    ),
    "rmp440": BodySpec(
        mass_kg=150.0,
        wheel_radius_m=0.27,
        wheel_width_m=0.15,
        wheel_mass_kg=6.0,
        wheelbase_m=0.62,
        com_x_m=0.03,
        com_height_m=0.35,
        chassis_height_m=0.35,
        servo_kv=120.0,
        assumptions=("RMP 440: 150 kg, wheel radius 0.27 m, wheelbase 0.62 m",),
    ),
    "differential": BodySpec(
        mass_kg=12.0,
        wheel_radius_m=0.08,
        wheel_width_m=0.03,
        wheel_mass_kg=0.4,
        com_height_m=0.12,
        chassis_height_m=0.15,
        servo_kv=15.0,
        assumptions=("generic differential robot: 12 kg, wheel radius 0.08 m, two frictionless casters",),
    ),
    "ackermann": BodySpec(
        mass_kg=5.0,
        wheel_radius_m=0.05,
        wheel_width_m=0.04,
        wheel_mass_kg=0.15,
        com_x_m=0.17,
        com_height_m=0.08,
        chassis_height_m=0.1,
        servo_kv=3.0,
        assumptions=("car-like robot: 5 kg, wheel radius 0.05 m, centre of mass mid-wheelbase",),
    ),
}


def body_spec(robot: RobotModel) -> BodySpec:
    """The body values of a robot: its preset's entry, else a generic one scaled from the footprint."""
    if robot.name in BODY_SPECS:
        return BODY_SPECS[robot.name]
    fp = robot.footprint
    length = float(fp.vertices[:, 0].max() - fp.vertices[:, 0].min())
    width = float(fp.vertices[:, 1].max() - fp.vertices[:, 1].min())
    r = max(0.03, 0.15 * min(length, width))
    return BodySpec(
        mass_kg=max(2.0, 60.0 * length * width),
        wheel_radius_m=r,
        wheel_width_m=0.25 * r,
        wheel_mass_kg=0.5,
        com_x_m=0.5 * robot.wheelbase_m if robot.kinematics is Kinematics.ACKERMANN else 0.0,
        com_height_m=r + 0.05,
        assumptions=(f"{robot.name}: body values scaled from the footprint (no BODY_SPECS entry)",),
    )


def wheel_torque_limit(robot: RobotModel, spec: BodySpec, n_driven: int) -> float:
    """Torque limit (N·m) of each driven wheel.

    ``spec.motor_torque_nm`` if given; otherwise enough to reach the preset's acceleration limit on flat
    ground and to make a fully loaded wheel slip on the grippiest terrain (μ = 1, skid-steer turning on
    the spot needs it), with a 25 % margin: ``1.25 · r · max(m·a_max, μ·m·g) / n_driven``.
    """
    if spec.motor_torque_nm is not None:
        return spec.motor_torque_nm
    a = robot.limits.max_accel_mps2 if math.isfinite(robot.limits.max_accel_mps2) else 3.0
    own = [c.friction for c in robot.terrain_contact.values()]  # a robot file's own contacts
    mu_max = max([t.sliding for t in TERRAINS.values()] + own)
    force = max(spec.mass_kg * a, mu_max * spec.mass_kg * GRAVITY_MPS2)
    return 1.25 * spec.wheel_radius_m * force / n_driven


@dataclass(frozen=True)
class MjcfModel:
    """A generated model: the MJCF text and the names the simulator needs.

    ``left_wheels`` / ``right_wheels``: driven wheel joints (skid-steer, differential); ``rear_wheels``
    (left, right) and ``steer_joints`` (left, right) for Ackermann; ``actuators``: wheel velocity servos
    in ``ctrl`` order, then the steering position servos; ``obstacle_geoms``: the scene's geoms (one or
    more per World obstacle); ``z0_m``: height of the base origin above the ground at rest.
    """

    xml: str
    kinematics: Kinematics
    wheel_radius_m: float
    half_track_m: float
    wheelbase_m: float
    torque_limit_nm: float
    z0_m: float
    left_wheels: tuple[str, ...] = ()
    right_wheels: tuple[str, ...] = ()
    rear_wheels: tuple[str, ...] = ()
    steer_joints: tuple[str, ...] = ()
    actuators: tuple[str, ...] = ()
    obstacle_geoms: tuple[str, ...] = ()
    lidar_height_m: float = 0.3
    assumptions: tuple[str, ...] = ()


def _f(*vals: float) -> str:
    return " ".join(f"{v:.6g}" for v in vals)


def _box_inertia(m: float, a: float, b: float, c: float) -> tuple[float, float, float]:
    return (m * (b * b + c * c) / 12.0, m * (a * a + c * c) / 12.0, m * (a * a + b * b) / 12.0)


def _obstacle_geoms(world: World) -> tuple[list[str], list[str]]:
    """MJCF geoms of the world's obstacles (prisms of height OBSTACLE_HEIGHT_M) and their names."""
    h = 0.5 * OBSTACLE_HEIGHT_M
    xml, names = [], []
    common = f'contype="1" conaffinity="2" group="{GROUP_OBSTACLES}" rgba="0.75 0.45 0.3 1"'
    for i, o in enumerate(world.obstacles):
        if isinstance(o, CircleObstacle):
            n = f"obstacle{i}"
            xml.append(
                f'<geom name="{n}" type="cylinder" size="{_f(o.radius, h)}" '
                f'pos="{_f(o.x, o.y, h)}" {common}/>'
            )
            names.append(n)
        elif isinstance(o, BoxObstacle):
            n = f"obstacle{i}"
            xml.append(
                f'<geom name="{n}" type="box" size="{_f(0.5 * o.length, 0.5 * o.width, h)}" '
                f'pos="{_f(o.x, o.y, h)}" euler="0 0 {o.yaw:.9g}" {common}/>'
            )
            names.append(n)
        elif isinstance(o, PolygonObstacle):
            pts = o.vertices
            for k, (ax, ay) in enumerate(pts):
                bx, by = pts[(k + 1) % len(pts)]
                length = math.hypot(bx - ax, by - ay)
                if length < 1e-9:
                    continue
                n = f"obstacle{i}_{k}"
                xml.append(
                    f'<geom name="{n}" type="box" size="{_f(0.5 * length, 0.5 * POLYGON_WALL_M, h)}" '
                    f'pos="{_f(0.5 * (ax + bx), 0.5 * (ay + by), h)}" '
                    f'euler="0 0 {math.atan2(by - ay, bx - ax):.9g}" {common}/>'
                )
                names.append(n)
        else:  # pragma: no cover - World only holds the three kinds
            raise ConfigError(f"obstacles.{i}: the mujoco engine cannot model {type(o).__name__}")
    return xml, names


def tyre_spring(spec: BodySpec, n_wheels: int) -> tuple[float, float]:
    """Stiffness (N/m) and damping (N·s/m) of a tyre's vertical compliance: its share of the weight
    deflects it by ``tyre_deflection_m``; damping ``2 ζ √(k m)`` with that share of the mass."""
    m_corner = spec.mass_kg / n_wheels
    k = m_corner * GRAVITY_MPS2 / spec.tyre_deflection_m
    return k, 2.0 * spec.tyre_damping_ratio * math.sqrt(k * m_corner)


def _wheel(
    name: str,
    pos: tuple[float, float, float],
    spec: BodySpec,
    fr: TerrainFriction,
    spring: tuple[float, float],
) -> str:
    """A driven or passive wheel body: a vertical tyre spring (slide), a hinge about y and a cylinder
    whose axis is the body's y."""
    r, w, m = spec.wheel_radius_m, spec.wheel_width_m, spec.wheel_mass_kg
    torsional = fr.torsional * w / TORSIONAL_REFERENCE_WIDTH_M
    i_axis = 0.5 * m * r * r
    i_side = m * (3 * r * r + w * w) / 12.0
    travel = 4.0 * spec.tyre_deflection_m
    return (
        f'<body name="{name}" pos="{_f(*pos)}">'
        f'<joint name="tyre_{name}" type="slide" axis="0 0 1" stiffness="{spring[0]:.6g}" '
        f'damping="{spring[1]:.6g}" range="{_f(-travel, travel)}"/>'
        f'<joint name="{name}" type="hinge" axis="0 1 0" damping="0.01" armature="0.01"/>'
        f'<inertial pos="0 0 0" mass="{m:.6g}" diaginertia="{_f(i_side, i_axis, i_side)}"/>'
        f'<geom name="{name}" type="cylinder" size="{_f(r, 0.5 * w)}" euler="1.5707963 0 0" '
        f'contype="2" conaffinity="1" group="{GROUP_ROBOT}" condim="4" '
        f'friction="{_f(fr.sliding, torsional, fr.rolling)}" solref="{fr.timeconst_s:.6g} 1" '
        f'rgba="0.15 0.15 0.15 1"/>'
        "</body>"
    )


def build_mjcf(
    robot: RobotModel,
    *,
    terrain: str = "flat",
    world: World | None = None,
    timestep_s: float = 0.002,
) -> MjcfModel:
    """The MJCF model of ``robot`` on ``terrain`` among ``world``'s obstacles.

    Args:
        robot: a skid-steered, differential or Ackermann robot model (after scenario overrides).
        terrain: a :data:`TERRAINS` name (friction and contact softness of floor and tyres).
        world: the static obstacles (circles → cylinders, boxes → boxes, polygons → thin walls).
        timestep_s: physics step (s); the simulator passes ``1 / physics rate``.

    Raises:
        ConfigError: an unsupported kinematics, an unknown terrain or a non-positive time step.
    """
    if robot.kinematics not in SUPPORTED_KINEMATICS:
        raise ConfigError(
            f"robot: the mujoco engine models {', '.join(k.value for k in SUPPORTED_KINEMATICS)} robots, "
            f"not {robot.kinematics.value} ({robot.name})"
        )
    if not (math.isfinite(timestep_s) and timestep_s > 0):
        raise ConfigError(f"timestep_s must be > 0, got {timestep_s}")
    fr = terrain_friction(terrain)
    own = robot.terrain_contact.get(terrain)
    if own is not None:  # the robot file's own contact on this terrain
        fr = replace(fr, sliding=own.friction)
    spec = body_spec(robot)
    world = world if world is not None else World(())
    obstacles, obstacle_names = _obstacle_geoms(world)
    r = spec.wheel_radius_m
    k = robot.kinematics
    chassis = _Chassis.of(robot, spec)
    parts = chassis.geoms(spec)
    wheels = _wheels(robot, spec, fr, chassis)
    parts += wheels.parts
    half_track = chassis.half_track_m
    wheelbase = wheels.wheelbase_m
    left, right, rear, steer = wheels.left, wheels.right, wheels.rear, wheels.steer
    torque = wheel_torque_limit(robot, spec, wheels.n_driven)
    actuators, act_names = _actuators(spec, torque, wheels)
    z0 = r
    xml = _mjcf_text(robot, timestep_s, fr, "".join(obstacles), z0, "".join(parts), "".join(actuators))
    return MjcfModel(
        xml=xml,
        kinematics=k,
        wheel_radius_m=r,
        half_track_m=half_track,
        wheelbase_m=wheelbase,
        torque_limit_nm=torque,
        z0_m=z0,
        left_wheels=tuple(left),
        right_wheels=tuple(right),
        rear_wheels=tuple(rear),
        steer_joints=tuple(steer),
        actuators=tuple(act_names),
        obstacle_geoms=tuple(obstacle_names),
        lidar_height_m=z0 + 0.1,
        assumptions=spec.assumptions,
    )


@dataclass(frozen=True)
class _Chassis:
    """The chassis slab from the footprint: its extent along x, half its width, the wheels' half track."""

    x_lo: float
    x_hi: float
    y_half: float
    half_track_m: float

    @classmethod
    def of(cls, robot: RobotModel, spec: BodySpec) -> _Chassis:
        fp = robot.footprint.vertices
        x_lo, x_hi = float(fp[:, 0].min()), float(fp[:, 0].max())
        y_half = 0.5 * float(fp[:, 1].max() - fp[:, 1].min())
        if robot.kinematics is Kinematics.ACKERMANN:
            # the car's wheels sit inside its footprint: the track follows the footprint width
            half_track = max(0.05, y_half - 0.6 * spec.wheel_width_m)
        else:
            half_track = robot.half_track_m
        return cls(x_lo, x_hi, y_half, half_track)

    @property
    def length_m(self) -> float:
        return self.x_hi - self.x_lo

    def geoms(self, spec: BodySpec) -> list[str]:
        """The chassis' inertial, its box (above the wheels' lowest point, clear of the ground), the lidar
        site."""
        r = spec.wheel_radius_m
        chassis_l = self.length_m
        chassis_cx = 0.5 * (self.x_hi + self.x_lo)
        ch = spec.chassis_height_m
        clearance = 0.35 * r
        chassis_z = -r + clearance + 0.5 * ch
        chassis_mass = spec.mass_kg - 4 * spec.wheel_mass_kg
        com = (spec.com_x_m, 0.0, spec.com_height_m - r)
        inertia = _box_inertia(chassis_mass, chassis_l, 2 * self.y_half, ch)
        return [
            f'<inertial pos="{_f(*com)}" mass="{chassis_mass:.6g}" diaginertia="{_f(*inertia)}"/>',
            f'<geom name="chassis" type="box" size="{_f(0.5 * chassis_l, self.y_half, 0.5 * ch)}" '
            f'pos="{_f(chassis_cx, 0.0, chassis_z)}" contype="2" conaffinity="1" group="{GROUP_ROBOT}" '
            f'mass="0" rgba="0.85 0.55 0.1 1"/>',
            '<site name="lidar" pos="0 0 0.1" size="0.02"/>',
        ]


@dataclass
class _Wheels:
    """The wheels' bodies and geoms (``parts``), the joint names by role, the wheelbase and the number of
    driven wheels."""

    parts: list[str] = field(default_factory=list)
    left: list[str] = field(default_factory=list)
    right: list[str] = field(default_factory=list)
    rear: list[str] = field(default_factory=list)
    steer: list[str] = field(default_factory=list)
    wheelbase_m: float = 0.0
    n_driven: int = 4


def _wheels(robot: RobotModel, spec: BodySpec, fr: TerrainFriction, chassis: _Chassis) -> _Wheels:
    """The wheels of a skid-steered (four driven), differential (two driven, two ball casters) or Ackermann
    (driven rear axle at the reference point, steered front wheels) robot."""
    k = robot.kinematics
    r = spec.wheel_radius_m
    half_track = chassis.half_track_m
    spring = tyre_spring(spec, 2 if k is Kinematics.DIFFERENTIAL else 4)
    w = _Wheels()
    if k is Kinematics.SKID_STEER:
        half_base = 0.5 * (spec.wheelbase_m or 0.6 * chassis.length_m)
        for side, ys, names in (("l", half_track, w.left), ("r", -half_track, w.right)):
            for end, xs in (("f", half_base), ("r", -half_base)):
                n = f"wheel_{end}{side}"
                w.parts.append(_wheel(n, (xs, ys, 0.0), spec, fr, spring))
                names.append(n)
        w.wheelbase_m = 2 * half_base
    elif k is Kinematics.DIFFERENTIAL:
        w.n_driven = 2
        for side, ys, names in (("l", half_track, w.left), ("r", -half_track, w.right)):
            n = f"wheel_{side}"
            w.parts.append(_wheel(n, (0.0, ys, 0.0), spec, fr, spring))
            names.append(n)
        rc = 0.3 * r
        # the casters touch the ground once the tyres carry the robot's weight (deflected): they only
        # keep it from tipping and carry no load
        caster_z = -(r - spec.tyre_deflection_m - rc)
        for end, xs in (("front", chassis.x_hi - rc - 0.01), ("rear", chassis.x_lo + rc + 0.01)):
            # frictionless ball casters (priority: their condim and friction win the contact)
            w.parts.append(
                f'<geom name="caster_{end}" type="sphere" size="{rc:.6g}" pos="{_f(xs, 0.0, caster_z)}" '
                f'contype="2" conaffinity="1" group="{GROUP_ROBOT}" condim="1" priority="1" mass="0.1" '
                f'rgba="0.6 0.6 0.6 1"/>'
            )
        w.wheelbase_m = robot.wheelbase_m
    else:  # Ackermann: reference point at the rear axle, steered front wheels
        w.n_driven = 2
        w.wheelbase_m = wheelbase = robot.wheelbase_m
        for side, ys in (("l", half_track), ("r", -half_track)):
            n = f"wheel_r{side}"
            w.parts.append(_wheel(n, (0.0, ys, 0.0), spec, fr, spring))
            w.rear.append(n)
        for side, ys in (("l", half_track), ("r", -half_track)):
            n = f"steer_f{side}"
            wheel = _wheel(f"wheel_f{side}", (0.0, 0.0, 0.0), spec, fr, spring)
            w.parts.append(
                f'<body name="{n}" pos="{_f(wheelbase, ys, 0.0)}">'
                f'<joint name="{n}" type="hinge" axis="0 0 1" range="{_f(-1.2, 1.2)}" damping="0.5" '
                f'armature="0.005"/>'
                f'<inertial pos="0 0 0" mass="0.05" diaginertia="1e-4 1e-4 1e-4"/>{wheel}</body>'
            )
            w.steer.append(n)
    return w


def _actuators(spec: BodySpec, torque: float, wheels: _Wheels) -> tuple[list[str], list[str]]:
    """Velocity servos on the driven wheels, then position servos on the steering joints; their names in
    ``ctrl`` order."""
    actuators: list[str] = []
    names: list[str] = []
    for n in (*wheels.left, *wheels.right, *wheels.rear):
        actuators.append(
            f'<velocity name="{n}" joint="{n}" kv="{spec.servo_kv:.6g}" forcerange="{_f(-torque, torque)}"/>'
        )
        names.append(n)
    for n in wheels.steer:
        actuators.append(f'<position name="{n}" joint="{n}" kp="{20.0 * spec.mass_kg:.6g}" dampratio="1"/>')
        names.append(n)
    return actuators, names


def _mjcf_text(
    robot: RobotModel, timestep_s: float, fr: TerrainFriction, obstacles: str, z0: float, body: str,
    actuators: str,
) -> str:  # fmt: skip
    """The MJCF document: options, the floor with the terrain's friction, the obstacles, the robot."""
    return f"""<mujoco model="gerona_{robot.name}">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{timestep_s:.9g}" integrator="implicitfast" cone="elliptic"
    gravity="0 0 -{GRAVITY_MPS2}"/>
  <visual><global offwidth="1280" offheight="960"/><quality shadowsize="2048"/></visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.42 0.5 0.42" rgb2="0.36 0.44 0.36"
      width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true" reflectance="0.05"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0 0 20" dir="0 0 -1" directional="true" diffuse="0.8 0.8 0.8"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid" contype="1" conaffinity="2"
      group="{GROUP_FLOOR}" condim="4" friction="{_f(fr.sliding, 0.0, 0.0)}"
      solref="{fr.timeconst_s:.6g} 1"/>
    {obstacles}
    <body name="base" pos="0 0 {z0:.6g}"><freejoint name="base"/>{body}</body>
  </worldbody>
  <actuator>{actuators}</actuator>
</mujoco>
"""
