"""`build_engine(scenario, robot, world)`: the simulation engine of a run — the built-in `Simulator` or
the MuJoCo engine — with every engine-level field of the scenario.

What the engine takes from a scenario: ``sim.engine`` (``builtin`` / ``mujoco``), ``sim.control_rate_hz``,
``sim.sim_rate_hz``, ``sim.stop_on_collision``, ``terrain`` (its name checked against the robot's terrains,
roughness, correlation), ``sim.vehicle_model`` / ``sim.vehicle_effects`` (`vehicle_fidelity`),
``terrain_patches`` (the built-in engine; MuJoCo has one ground and refuses them
by name), ``actuators``, ``faults``, ``sensors.lidar``, ``sensors.pose_source`` and ``seed``; the ``world``
(static obstacles, movers — the person of a following run among them —, the map's cells) is built by the
caller (`gerona.sim.build.build_world`). On MuJoCo the static obstacles are bodies of the model, the map's
cells and the movers are collision checks and lidar returns (`gerona.sim.engine_mujoco`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from gerona.errors import ConfigError, GeronaError
from gerona.robots import RobotModel
from gerona.robots.terrain import check_terrain
from gerona.sim.faults import ActuatorFault, CommandDropout, Fault, LocalizationJump
from gerona.sim.named import named
from gerona.sim.scenario import Scenario
from gerona.sim.simulator import Simulator
from gerona.sim.vehicle_model import VehicleFidelity
from gerona.sim.world import World

if TYPE_CHECKING:
    from gerona.sim.mujoco.simulator import MujocoSimulator

    Engine = Simulator | MujocoSimulator
else:
    Engine = Any

__all__ = [
    "Engine",
    "build_engine",
    "build_faults",
    "check_terrains",
    "vehicle_fidelity",
]


def check_terrains(scn: Scenario, robot: RobotModel) -> None:
    """The scenario's terrain and every patch's are terrains of ``robot`` (ConfigError naming the field)."""
    check_terrain(robot, scn.terrain.name)
    for i, patch in enumerate(scn.terrain_patches):
        check_terrain(robot, patch.terrain, field=f"terrain_patches.{i}.terrain")


def vehicle_fidelity(scn: Scenario) -> VehicleFidelity:
    """The scenario's vehicle model (``sim.vehicle_model``, ``sim.vehicle_effects``) for the engine."""
    return VehicleFidelity.of(scn.sim.vehicle_model, scn.sim.vehicle_effects)


def build_faults(scn: Scenario) -> tuple[Fault, ...]:
    """The scenario's ``faults`` (errors name ``faults.<i>``)."""
    out: list[Fault] = []
    for i, f in enumerate(scn.faults):
        try:
            if f.type == "localization_jump":
                assert f.t_s is not None
                out.append(LocalizationJump(f.t_s, f.dx_m, f.dy_m, f.dyaw_rad, f.ramp_s))
            elif f.type == "actuator":
                assert f.t_start_s is not None
                out.append(ActuatorFault(f.t_start_s, f.t_end_s, f.side, f.factor))
            else:
                assert f.t_start_s is not None
                out.append(CommandDropout(f.t_start_s, f.t_end_s))
        except GeronaError as exc:
            raise ConfigError(f"faults.{i}: {exc}") from None
    return tuple(out)


@named
def build_engine(scn: Scenario, robot: RobotModel, world: World) -> Engine:
    """The engine of ``scn`` for ``robot`` in ``world`` (module docstring); ConfigError naming the field
    (the message starts with the scenario's source), EngineUnavailableError without the mujoco package."""
    check_terrains(scn, robot)
    mujoco = scn.sim.engine == "mujoco"
    if mujoco and scn.terrain_patches:
        raise ConfigError("terrain_patches: the mujoco engine has one ground; use the builtin engine")
    common: dict[str, Any] = {
        "world": world,
        "terrain": scn.terrain,
        "control_rate_hz": scn.sim.control_rate_hz,
        "sim_rate_hz": scn.sim.sim_rate_hz,
        "actuators": scn.actuators,
        "pose_source": scn.sensors.pose_source,
        "lidar": scn.sensors.lidar,
        "faults": build_faults(scn),
        "stop_on_collision": scn.sim.stop_on_collision,
        "seed": scn.seed,
        "fidelity": vehicle_fidelity(scn),
    }
    if mujoco:
        from gerona.sim.engine_mujoco import mujoco_engine

        return mujoco_engine(robot, **common)
    return Simulator(robot, terrain_patches=tuple(scn.terrain_patches), **common)
