"""The built-in simulator: true vehicle, terrain, actuators, pose source, sensors, collisions.

Gymnasium habit: ``reset(pose=..., seed=...)`` returns the first `Observation`; ``step(command)``
applies a command for one control period (``sim_rate_hz / control_rate_hz`` physics sub-steps) and
returns the next observation. Same seed, same result, bit for bit.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from gerona.errors import ConfigError
from gerona.geometry import Pose2D, Twist2D, pose_unchecked
from gerona.input_limits import MAX_CONTROL_RATE_HZ, MAX_SIM_RATE_HZ
from gerona.observation import EMPTY_CLOUD, Observation
from gerona.robots import ACCEPTED_COMMANDS, Command, RobotModel, stop_command
from gerona.robots.terrain import check_terrain
from gerona.sim.components import ActuatorConfig, LidarConfig, PoseSourceConfig, Terrain, TerrainPatch
from gerona.sim.faults import ActuatorFault, CommandDropout, Fault, LocalizationJump
from gerona.sim.lidar import Lidar
from gerona.sim.noise import PairedOrnsteinUhlenbeck, SpeedPairedDisturbance, spawn_generators, spawn_streams
from gerona.sim.pose_source import PoseSourceMixin
from gerona.sim.skid_fidelity import FidelitySkidSteerVehicle, true_vehicle
from gerona.sim.vehicle_model import VehicleFidelity, terrain_contact
from gerona.sim.world import World


def check_rates(control_rate_hz: float, sim_rate_hz: float) -> None:
    """The checks on an engine's control and physics rates (Hz) that every engine makes (ConfigError):
    0 < control rate ≤ `MAX_CONTROL_RATE_HZ`, control rate ≤ physics rate ≤ `MAX_SIM_RATE_HZ`."""
    if not (math.isfinite(control_rate_hz) and 0 < control_rate_hz <= MAX_CONTROL_RATE_HZ):
        raise ConfigError(
            f"sim.control_rate_hz must be > 0 and at most MAX_CONTROL_RATE_HZ = {MAX_CONTROL_RATE_HZ:g} Hz, "
            f"got {control_rate_hz}"
        )
    if not (math.isfinite(sim_rate_hz) and sim_rate_hz >= control_rate_hz):
        raise ConfigError(
            f"sim.sim_rate_hz ({sim_rate_hz:g} Hz) must be >= sim.control_rate_hz ({control_rate_hz:g} Hz)"
        )
    if sim_rate_hz > MAX_SIM_RATE_HZ:
        raise ConfigError(
            f"sim.sim_rate_hz must be at most MAX_SIM_RATE_HZ = {MAX_SIM_RATE_HZ:g} Hz, got {sim_rate_hz:g}"
        )


class _EngineBase(PoseSourceMixin):
    """What the simulation engines (the built-in `Simulator`, the MuJoCo ``MujocoSimulator``) share: the
    constructor's common state, the command check, dropouts, delay and actuator-fault factors, and the
    per-run counters. An engine sets ``vehicle`` and implements ``_apply_actuator_faults``."""

    def _init_engine(
        self,
        robot: RobotModel,
        *,
        world: World | None,
        terrain: Terrain | None,
        control_rate_hz: float,
        substeps: int,
        actuators: ActuatorConfig | None,
        pose_source: PoseSourceConfig | None,
        lidar: LidarConfig | None,
        faults: tuple[Fault, ...],
        stop_on_collision: bool,
        seed: int,
    ) -> None:
        """The constructor arguments every engine keeps (rates checked by `check_rates` first)."""
        self.robot = robot
        self.world = world if world is not None else World(())
        self.terrain = terrain if terrain is not None else Terrain()
        check_terrain(robot, self.terrain.name)
        self.control_dt = 1.0 / control_rate_hz
        self.substeps = substeps
        self.sim_dt = self.control_dt / self.substeps
        self.actuators = actuators if actuators is not None else ActuatorConfig()
        self.pose_source = pose_source if pose_source is not None else PoseSourceConfig()
        self.lidar_config = lidar
        self.faults = tuple(faults)
        self.stop_on_collision = stop_on_collision
        self.seed = seed
        self._allowed = ACCEPTED_COMMANDS[robot.kinematics]
        self._stop = stop_command(robot.kinematics)
        self._jumps = sorted((f for f in self.faults if isinstance(f, LocalizationJump)), key=lambda f: f.t_s)
        self._act_faults = [f for f in self.faults if isinstance(f, ActuatorFault)]
        self._dropouts = [f for f in self.faults if isinstance(f, CommandDropout)]
        self._odometry = self.pose_source.mode == "odometry"
        #: False when the pose source is the plain truth (no drift, no noise, no jumps): a fast path
        self._pose_offsets = self._odometry or bool(self._jumps)

    def _reset_counters(self) -> None:
        """A reset's clock, collision counters, pose-source offsets and command delay line."""
        self.t = 0.0
        self.cycles = 0
        self.physics_steps = 0
        self.in_collision = False
        self.collision_count = 0
        self.collided = False  # any contact so far
        self._off_x = self._off_y = self._off_yaw = 0.0  # pose-source drift (odometry)
        self._jump_x = self._jump_y = self._jump_yaw = 0.0  # pose-source offset of localisation jumps
        self._delay: deque[Command] = deque([self._stop] * self.actuators.delay_cycles)
        self.last_applied: Command = self._stop

    def _refuse(self, command: object) -> None:
        raise ConfigError(
            f"a {self.robot.kinematics.value} robot takes {[c.__name__ for c in self._allowed]}, "
            f"got {type(command).__name__}"
        )

    def _through_faults_and_delay(self, command: Command) -> Command:
        """Command dropouts, the command delay and actuator faults."""
        t = self.t
        if self._dropouts and any(d.t_start_s <= t < d.t_end_s for d in self._dropouts):
            command = self._stop
        if self._delay:
            self._delay.append(command)
            command = self._delay.popleft()
        if self._act_faults:
            self._apply_actuator_faults(t)
        return command

    def _apply_actuator_faults(self, t: float) -> None:
        raise NotImplementedError

    def _fault_factors(self, t: float) -> tuple[float, float]:
        """(left, right) drive factors of the actuator faults active at time t (s): the smallest wins."""
        fl = fr = 1.0
        for f in self._act_faults:
            if f.t_start_s <= t < f.t_end_s:
                if f.side in ("left", "both"):
                    fl = min(fl, f.factor)
                if f.side in ("right", "both"):
                    fr = min(fr, f.factor)
        return fl, fr


class Simulator(_EngineBase):
    """One robot in a world of static and moving obstacles. See the module docstring for the lifecycle.

    Movers (``World(..., movers=...)``) are where they are at the end of every physics sub-step for the
    footprint collision test, at the observation's time for the lidar and :meth:`clearance`.
    """

    def __init__(
        self,
        robot: RobotModel,
        *,
        world: World | None = None,
        terrain: Terrain | None = None,
        control_rate_hz: float = 50.0,
        sim_rate_hz: float = 200.0,
        actuators: ActuatorConfig | None = None,
        pose_source: PoseSourceConfig | None = None,
        lidar: LidarConfig | None = None,
        faults: tuple[Fault, ...] = (),
        stop_on_collision: bool = True,
        seed: int = 0,
        terrain_patches: tuple[TerrainPatch, ...] = (),
        fidelity: VehicleFidelity | None = None,
    ) -> None:
        check_rates(control_rate_hz, sim_rate_hz)
        ratio = sim_rate_hz / control_rate_hz
        if abs(ratio - round(ratio)) > 1e-9:
            raise ConfigError(
                f"sim.sim_rate_hz ({sim_rate_hz:g} Hz) must be a whole multiple of sim.control_rate_hz "
                f"({control_rate_hz:g} Hz)"
            )
        self._init_engine(
            robot,
            world=world,
            terrain=terrain,
            control_rate_hz=control_rate_hz,
            substeps=round(ratio),
            actuators=actuators,
            pose_source=pose_source,
            lidar=lidar,
            faults=faults,
            stop_on_collision=stop_on_collision,
            seed=seed,
        )
        #: which effects of the vehicle model apply (`gerona.sim.vehicle_model`; default: all of them)
        self.fidelity = fidelity if fidelity is not None else VehicleFidelity()
        self.vehicle = true_vehicle(robot, self.actuators, terrain=self.terrain.name, fidelity=self.fidelity)
        #: the terrain's roughness belongs to the ground (speed-dependent), see `SpeedPairedDisturbance`
        self._speed_rough = isinstance(self.vehicle, FidelitySkidSteerVehicle) and self.fidelity.has(
            "speed_roughness"
        )
        #: terrain patches: the true ICR set under the robot changes (skid-steer / differential vehicles)
        self.terrain_patches = tuple(terrain_patches)
        if self.terrain_patches and not hasattr(self.vehicle, "set_true_icr"):
            raise ConfigError(
                f"terrain_patches change a skid-steer's ICR set; a {robot.kinematics.value} robot has none"
            )
        for i, patch in enumerate(self.terrain_patches):
            check_terrain(robot, patch.terrain, field=f"terrain_patches.{i}.terrain")
        self.terrain_now = self.terrain.name
        self._footprint = robot.footprint
        self._check_collisions = not self.world.is_empty
        #: moving obstacles: advanced at every physics sub-step (their poses are functions of time)
        self._movers = self.world.has_movers
        if self._movers:
            self._integrate_checked = self._integrate_checked_movers  # type: ignore[method-assign]
        self._rough = self.terrain.roughness > 0.0
        #: no dropouts, no command delay, no actuator faults: the step's fast path
        self._plain = not (self._dropouts or self._act_faults or self.actuators.delay_cycles)
        self._encoder_noise = self.pose_source.encoder_noise_mps
        self._gyro_noise = self.pose_source.gyro_noise_rps
        self.reset(pose=Pose2D(0.0, 0.0, 0.0), seed=seed)

    # -- lifecycle ---------------------------------------------------------------------------------
    def reset(self, *, pose: Pose2D, seed: int | None = None) -> Observation:
        """Place the robot at rest at ``pose`` and re-seed every noise source."""
        if seed is not None:
            self.seed = seed
        s_terrain_a, s_terrain_b, s_odo, s_enc = spawn_streams(self.seed, 4)
        (g_lidar,) = spawn_generators(self.seed + 7919, 1)
        r = self.terrain.roughness
        self._disturbance: PairedOrnsteinUhlenbeck | SpeedPairedDisturbance
        if self._speed_rough:
            v_ref = terrain_contact(self.terrain.name, self.robot).roughness_speed_mps
            self._disturbance = SpeedPairedDisturbance(
                s_terrain_a,
                s_terrain_b,
                sigma=r,
                correlation_m=self.terrain.correlation_s * v_ref,
                reference_speed_mps=v_ref,
                dt_s=self.control_dt,
            )
        else:
            self._disturbance = PairedOrnsteinUhlenbeck(
                s_terrain_a, s_terrain_b, sigma=r, tau_s=self.terrain.correlation_s, dt_s=self.control_dt
            )
        self._odo = s_odo
        self._enc = s_enc
        self.lidar = Lidar(self.lidar_config, self.world, rng=g_lidar) if self.lidar_config else None
        self._lidar_every = (
            max(1, round(1.0 / (self.lidar_config.rate_hz * self.control_dt))) if self.lidar_config else 0
        )
        self._cloud: np.ndarray | None = None
        self.vehicle.reset(pose.x, pose.y, pose.yaw)
        if self.terrain_patches:
            self.terrain_now = ""  # re-read at the start pose
            self._update_terrain()
        self._reset_counters()
        return self.observe()

    # -- stepping ----------------------------------------------------------------------------------
    def step(self, command: Command) -> Observation:
        """Apply ``command`` for one control period and return the next observation."""
        if type(command) not in self._allowed:
            self._refuse(command)
        if not command.is_finite():
            command = self._stop  # never send a NaN command to the base
        if not self._plain:
            command = self._through_faults_and_delay(command)
        if self.collided and self.stop_on_collision:
            command = self._stop  # latched: a robot that hit something stays stopped until reset
        veh = self.vehicle
        veh.command(command)
        self.last_applied = command
        if self._rough:
            if self._speed_rough:
                veh.set_disturbance(*self._disturbance.step(math.hypot(veh.vx, veh.vy)))  # type: ignore[call-arg]
            else:
                veh.set_disturbance(*self._disturbance.step())  # type: ignore[call-arg]
        n = self.substeps
        if self._check_collisions:
            self._integrate_checked(self.sim_dt)
        elif n == 1:
            veh.integrate(self.sim_dt)
        else:
            integrate, dt = veh.integrate, self.sim_dt
            for _ in range(n):
                integrate(dt)
        self.physics_steps += n
        self.cycles += 1
        self.t = self.cycles * self.control_dt
        if self.terrain_patches:
            self._update_terrain()
        if self._pose_offsets:
            self._update_pose_source()
        return self.observe()

    def _update_terrain(self) -> None:
        """The terrain under the robot: the first patch containing it, else the scenario's terrain."""
        veh = self.vehicle
        x, y = veh.x, veh.y
        name = next((p.terrain for p in self.terrain_patches if p.contains(x, y)), self.terrain.name)
        if name != self.terrain_now:
            veh.set_true_icr(self.robot.true_icr(name))
            if isinstance(veh, FidelitySkidSteerVehicle):
                veh.set_contact(terrain_contact(name, self.robot))
            self.terrain_now = name

    def _apply_actuator_faults(self, t: float) -> None:
        self.vehicle.set_fault(*self._fault_factors(t))

    def _integrate_checked(self, dt: float) -> None:
        """Physics sub-steps with a footprint collision test after each one (static obstacles only; a world
        with movers uses :meth:`_integrate_checked_movers` instead)."""
        veh = self.vehicle
        for _ in range(self.substeps):
            px, py, pyaw = veh.x, veh.y, veh.yaw
            veh.integrate(dt)
            hit = self.world.collides(self._footprint, veh.x, veh.y, veh.yaw)
            if hit and not self.in_collision:
                self.collision_count += 1
                self.collided = True
            self.in_collision = hit
            if hit and self.stop_on_collision:
                # the robot stops at the contact: back to the last free pose, at rest
                veh.reset(px, py, pyaw)
                break

    def _integrate_checked_movers(self, dt: float) -> None:
        """:meth:`_integrate_checked` with the movers where they are at the end of each sub-step."""
        veh = self.vehicle
        collides = self.world.collides_at
        t0 = self.cycles * self.control_dt
        for i in range(self.substeps):
            px, py, pyaw = veh.x, veh.y, veh.yaw
            veh.integrate(dt)
            hit = collides(self._footprint, veh.x, veh.y, veh.yaw, t0 + (i + 1) * dt)
            if hit and not self.in_collision:
                self.collision_count += 1
                self.collided = True
            self.in_collision = hit
            if hit and self.stop_on_collision:
                veh.reset(px, py, pyaw)  # a mover pushing a standing robot: it stays where it is
                break

    # -- observation -------------------------------------------------------------------------------

    def observe(self) -> Observation:
        """The observation of the current state (pose source, measured twist, encoders, obstacle cloud)."""
        v = self.vehicle
        en, gn = self._encoder_noise, self._gyro_noise
        wheels = v.wheel_speeds()
        if en > 0.0 and wheels:
            nxt = self._enc.next
            if len(wheels) == 2:
                wheels = (wheels[0] + en * nxt(), wheels[1] + en * nxt())
            else:
                wheels = tuple(w + en * nxt() for w in wheels)
        twist = Twist2D(v.vx, v.vy, v.omega + gn * self._enc.next() if gn > 0.0 else v.omega)
        if self.lidar is not None:
            if self._cloud is None or self.cycles % self._lidar_every == 0:
                self._cloud = self.lidar.points(v.x, v.y, v.yaw, self.t)
            cloud = self._cloud
        else:
            cloud = EMPTY_CLOUD
        pose = pose_unchecked(v.x, v.y, v.yaw, "map") if not self._pose_offsets else self.observed_pose()
        return Observation(self.t, pose, twist, wheels, v.steer_angles(), cloud)

    def clearance(self, horizon_m: float = 5.0) -> float:
        """Distance (m) from the footprint to the nearest obstacle (inf if none within the horizon)."""
        v = self.vehicle
        if self._movers:
            return self.world.clearance_at(self._footprint, v.x, v.y, v.yaw, self.t, horizon_m=horizon_m)
        return self.world.clearance(self._footprint, v.x, v.y, v.yaw, horizon_m=horizon_m)
