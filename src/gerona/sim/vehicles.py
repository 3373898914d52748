"""The *true* vehicles the simulator integrates (not the controllers' models).

Every vehicle keeps its pose (x, y, yaw) in the world frame, its actuator states, and its actual body
velocity (vx, vy, omega). ``command`` sets actuator targets (what the base driver does with a command);
``integrate`` advances one physics step. Scalar ``math`` only: this is the simulator's hot loop.

Skid-steer / differential (thesis §4.3): the body command (v, ω) goes through the base driver's
*nominal* differential model to track speeds (eq. 4.2 with x_ICR = 0, α = 1), is saturated at the track
limit V_m, lagged and rate-limited per track, and the terrain's *true* ICR model (eq. 4.3) turns the
actual track speeds into body motion, lateral slip v_y = −x_ICR·ω included; eq. (4.8) integrates it.
"""

from __future__ import annotations

import math

from gerona.errors import ConfigError
from gerona.robots import (
    AckermannCommand,
    BiSteerCommand,
    Command,
    ICRParams,
    Kinematics,
    OmniCommand,
    RobotModel,
    TrackCommand,
    VelocityCommand,
)
from gerona.sim.actuators import ActuatorConfig, clamp, lag_factor


class TrueVehicle:
    """Common state of every simulated vehicle."""

    __slots__ = (
        "_dist_a",
        "_dist_b",
        "_fault_left",
        "_fault_right",
        "act",
        "omega",
        "robot",
        "vx",
        "vy",
        "x",
        "y",
        "yaw",
    )

    def __init__(self, robot: RobotModel, act: ActuatorConfig) -> None:
        self.robot = robot
        self.act = act
        self.x = self.y = self.yaw = 0.0
        self.vx = self.vy = self.omega = 0.0
        self._dist_a = 0.0  # terrain disturbance inputs, set by the simulator each control cycle
        self._dist_b = 0.0
        self._fault_left = 1.0  # actuator fault factors (1 = healthy, 0 = dead)
        self._fault_right = 1.0

    def reset(self, x: float, y: float, yaw: float) -> None:
        self.x, self.y, self.yaw = x, y, yaw
        self.vx = self.vy = self.omega = 0.0
        self._dist_a = self._dist_b = 0.0
        self._fault_left = self._fault_right = 1.0
        self._reset_actuators()

    def _reset_actuators(self) -> None:
        raise NotImplementedError

    def set_disturbance(self, a: float, b: float) -> None:
        """Terrain roughness inputs (dimensionless, zero-mean); their meaning is per vehicle."""
        self._dist_a = a
        self._dist_b = b

    def set_fault(self, left: float, right: float) -> None:
        """Actuator health factors in [0, 1] (left/right track or drive; both the same for others)."""
        self._fault_left = left
        self._fault_right = right

    def command(self, cmd: Command) -> None:
        raise NotImplementedError

    def integrate(self, dt: float) -> None:
        raise NotImplementedError

    def _advance_pose(self, dt: float) -> None:
        """Midpoint integration of the body velocity (eq. 4.4 / 4.8)."""
        h = self.yaw + 0.5 * self.omega * dt
        c, s = math.cos(h), math.sin(h)
        vx, vy = self.vx, self.vy
        self.x += (vx * c - vy * s) * dt
        self.y += (vx * s + vy * c) * dt
        y = self.yaw + self.omega * dt
        if y > math.pi:
            y -= 2.0 * math.pi
        elif y <= -math.pi:
            y += 2.0 * math.pi
        self.yaw = y

    def wheel_speeds(self) -> tuple[float, ...]:
        """The actual wheel/track speeds an encoder would measure (before noise)."""
        return ()

    def steer_angles(self) -> tuple[float, ...]:
        return ()


class SkidSteerVehicle(TrueVehicle):
    """Differential or skid-steered base: nominal driver model in, true ICR model out (module doc)."""

    __slots__ = (
        "_a_max",
        "_coef",
        "_k",
        "_tau",
        "_true",
        "_v_hi",
        "_v_lo",
        "_vm",
        "_w",
        "_w_hi",
        "tl",
        "tr",
        "v_left",
        "v_right",
    )

    def __init__(self, robot: RobotModel, act: ActuatorConfig, true_icr: ICRParams) -> None:
        super().__init__(robot, act)
        self.set_true_icr(true_icr)
        self._w = robot.half_track_m
        self._vm = robot.limits.max_track_speed_mps
        self._a_max = robot.limits.max_accel_mps2
        self._v_hi = robot.limits.max_speed_mps
        self._v_lo = -robot.limits.reverse_speed_mps
        self._w_hi = robot.limits.max_yaw_rate_rps
        self._tau = robot.actuator_time_constant_s if act.time_constant_s is None else act.time_constant_s
        self._k = -1.0  # lag factor, computed for the first dt
        self.v_left = self.v_right = self.tl = self.tr = 0.0

    def set_true_icr(self, true_icr: ICRParams) -> None:
        """Change the terrain under the robot: the true ICR set of eq. (4.3) from now on (terrain patches)."""
        self._true = true_icr
        den = true_icr.y_icr_r - true_icr.y_icr_l
        self._coef = (
            true_icr.alpha_l * true_icr.y_icr_r / den,
            -true_icr.alpha_r * true_icr.y_icr_l / den,
            true_icr.alpha_l / den,
            -true_icr.alpha_r / den,
            true_icr.x_icr,
        )

    def _reset_actuators(self) -> None:
        self.v_left = self.v_right = self.tl = self.tr = 0.0

    def command(self, cmd: Command) -> None:
        if type(cmd) is VelocityCommand:
            v, w = cmd.v, cmd.omega
            v_hi, v_lo, w_hi = self._v_hi, self._v_lo, self._w_hi
            v = v_lo if v < v_lo else (v_hi if v > v_hi else v)
            w = -w_hi if w < -w_hi else (w_hi if w > w_hi else w)
            tl = v - self._w * w  # eq. (4.2), nominal differential model
            tr = v + self._w * w
        elif isinstance(cmd, TrackCommand):
            tl, tr = cmd.v_left, cmd.v_right
        else:
            raise ConfigError(f"a {self.robot.kinematics.value} robot cannot take {type(cmd).__name__}")
        vm = self._vm
        m = max(abs(tl), abs(tr))
        if m > vm:
            if self.act.saturation == "scale":
                f = vm / m
                tl *= f
                tr *= f
            else:
                tl = clamp(tl, -vm, vm)
                tr = clamp(tr, -vm, vm)
        self.tl, self.tr = tl, tr

    def integrate(self, dt: float) -> None:
        k = self._k
        if k < 0.0:
            k = self._k = lag_factor(dt, self._tau)
        dmax = self._a_max * dt
        d = (self.tl * self._fault_left - self.v_left) * k
        self.v_left += dmax if d > dmax else (-dmax if d < -dmax else d)
        d = (self.tr * self._fault_right - self.v_right) * k
        self.v_right += dmax if d > dmax else (-dmax if d < -dmax else d)
        # terrain roughness: zero-mean slip of each track (multiplicative)
        vl = self.v_left * (1.0 + self._dist_a)
        vr = self.v_right * (1.0 + self._dist_b)
        # eq. (4.3) as v_x = a1·V_l + a2·V_r, ω = b1·V_l + b2·V_r with the true ICR set's coefficients
        a1, a2, b1, b2, x_icr = self._coef
        vx = a1 * vl + a2 * vr
        w = b1 * vl + b2 * vr
        vy = -x_icr * w  # eq. (4.1)
        self.vx, self.vy, self.omega = vx, vy, w
        # midpoint integration of eq. (4.8), written out: this is the hottest loop of the simulator
        h = self.yaw + 0.5 * w * dt
        c, s = math.cos(h), math.sin(h)
        self.x += (vx * c - vy * s) * dt
        self.y += (vx * s + vy * c) * dt
        yaw = self.yaw + w * dt
        if yaw > math.pi:
            yaw -= 2.0 * math.pi
        elif yaw <= -math.pi:
            yaw += 2.0 * math.pi
        self.yaw = yaw

    def wheel_speeds(self) -> tuple[float, ...]:
        return (self.v_left, self.v_right)


class AckermannVehicle(TrueVehicle):
    """Car-like vehicle, reference point at the rear axle (thesis eq. 6.10: tan φ = l/r)."""

    __slots__ = ("_k", "_ks", "speed", "steer", "t_speed", "t_steer")

    def __init__(self, robot: RobotModel, act: ActuatorConfig) -> None:
        super().__init__(robot, act)
        self._k = self._ks = -1.0
        self.speed = self.steer = self.t_speed = self.t_steer = 0.0

    def _reset_actuators(self) -> None:
        self.speed = self.steer = self.t_speed = self.t_steer = 0.0

    def command(self, cmd: Command) -> None:
        if not isinstance(cmd, AckermannCommand):
            raise ConfigError(f"an ackermann robot cannot take {type(cmd).__name__}")
        lim = self.robot.limits
        self.t_speed = clamp(cmd.v, -lim.reverse_speed_mps, lim.max_speed_mps)
        self.t_steer = clamp(cmd.steer, -lim.max_steer_rad, lim.max_steer_rad)

    def _lags(self, dt: float) -> tuple[float, float]:
        if self._k < 0.0:
            r = self.robot
            tau = r.actuator_time_constant_s if self.act.time_constant_s is None else self.act.time_constant_s
            taus = (
                r.steer_time_constant_s
                if self.act.steer_time_constant_s is None
                else (self.act.steer_time_constant_s)
            )
            self._k = lag_factor(dt, tau)
            self._ks = lag_factor(dt, taus)
        return self._k, self._ks

    def _speed_step(self, dt: float, k: float) -> None:
        lim = self.robot.limits
        dmax = lim.max_accel_mps2 * dt
        d = (self.t_speed * self._fault_left - self.speed) * k
        self.speed += dmax if d > dmax else (-dmax if d < -dmax else d)

    def integrate(self, dt: float) -> None:
        k, ks = self._lags(dt)
        self._speed_step(dt, k)
        smax = self.robot.limits.max_steer_rate_rps * dt
        d = (self.t_steer - self.steer) * ks
        self.steer += smax if d > smax else (-smax if d < -smax else d)
        v = self.speed * (1.0 + self._dist_a)
        self.vx = v
        self.vy = 0.0
        self.omega = v * math.tan(self.steer) / self.robot.wheelbase_m + self._dist_b * abs(v)
        self._advance_pose(dt)

    def wheel_speeds(self) -> tuple[float, ...]:
        return (self.speed,)

    def steer_angles(self) -> tuple[float, ...]:
        return (self.steer,)


class BiSteerVehicle(AckermannVehicle):
    """Both axles steer; reference point midway between the axles (thesis eq. 6.11)."""

    __slots__ = ("steer_r", "t_steer_r")

    def __init__(self, robot: RobotModel, act: ActuatorConfig) -> None:
        super().__init__(robot, act)
        self.steer_r = self.t_steer_r = 0.0

    def _reset_actuators(self) -> None:
        super()._reset_actuators()
        self.steer_r = self.t_steer_r = 0.0

    def command(self, cmd: Command) -> None:
        if not isinstance(cmd, BiSteerCommand):
            raise ConfigError(f"a bi_steer robot cannot take {type(cmd).__name__}")
        lim = self.robot.limits
        self.t_speed = clamp(cmd.v, -lim.reverse_speed_mps, lim.max_speed_mps)
        self.t_steer = clamp(cmd.steer_front, -lim.max_steer_rad, lim.max_steer_rad)
        self.t_steer_r = clamp(cmd.steer_rear, -lim.max_steer_rad, lim.max_steer_rad)

    def integrate(self, dt: float) -> None:
        k, ks = self._lags(dt)
        self._speed_step(dt, k)
        smax = self.robot.limits.max_steer_rate_rps * dt
        d = (self.t_steer - self.steer) * ks
        self.steer += smax if d > smax else (-smax if d < -smax else d)
        d = (self.t_steer_r - self.steer_r) * ks
        self.steer_r += smax if d > smax else (-smax if d < -smax else d)
        v = self.speed * (1.0 + self._dist_a)
        tf, tr = math.tan(self.steer), math.tan(self.steer_r)
        beta = math.atan(0.5 * (tf + tr))  # side-slip angle of the centre point
        self.vx = v * math.cos(beta)
        self.vy = v * math.sin(beta)
        self.omega = v * math.cos(beta) * (tf - tr) / self.robot.wheelbase_m + self._dist_b * abs(v)
        self._advance_pose(dt)

    def wheel_speeds(self) -> tuple[float, ...]:
        return (self.speed,)

    def steer_angles(self) -> tuple[float, ...]:
        return (self.steer, self.steer_r)


class OmniVehicle(TrueVehicle):
    """Holonomic base: body velocity (vx, vy, ω) lagged and acceleration-limited per component."""

    __slots__ = ("_k", "t_omega", "t_vx", "t_vy")

    def __init__(self, robot: RobotModel, act: ActuatorConfig) -> None:
        super().__init__(robot, act)
        self._k = -1.0
        self.t_vx = self.t_vy = self.t_omega = 0.0

    def _reset_actuators(self) -> None:
        self.t_vx = self.t_vy = self.t_omega = 0.0

    def command(self, cmd: Command) -> None:
        lim = self.robot.limits
        if isinstance(cmd, OmniCommand):
            vx, vy, w = cmd.vx, cmd.vy, cmd.omega
        elif isinstance(cmd, VelocityCommand):
            vx, vy, w = cmd.v, 0.0, cmd.omega
        else:
            raise ConfigError(f"an omni robot cannot take {type(cmd).__name__}")
        sp = math.hypot(vx, vy)
        if sp > lim.max_speed_mps:
            f = lim.max_speed_mps / sp
            vx *= f
            vy *= f
        self.t_vx, self.t_vy = vx, vy
        self.t_omega = clamp(w, -lim.max_yaw_rate_rps, lim.max_yaw_rate_rps)

    def integrate(self, dt: float) -> None:
        lim = self.robot.limits
        if self._k < 0.0:
            tau = (
                self.robot.actuator_time_constant_s
                if self.act.time_constant_s is None
                else (self.act.time_constant_s)
            )
            self._k = lag_factor(dt, tau)
        k = self._k
        f = self._fault_left
        dmax = lim.max_accel_mps2 * dt
        d = (self.t_vx * f - self.vx) * k
        self.vx += dmax if d > dmax else (-dmax if d < -dmax else d)
        d = (self.t_vy * f - self.vy) * k
        self.vy += dmax if d > dmax else (-dmax if d < -dmax else d)
        wmax = lim.max_yaw_accel_rps2 * dt
        d = (self.t_omega * f - self.omega) * k
        self.omega += wmax if d > wmax else (-wmax if d < -wmax else d)
        vx, vy, w = self.vx, self.vy, self.omega
        # roughness perturbs the realised motion, not the actuator state
        self.vx = vx * (1.0 + self._dist_a)
        self.vy = vy * (1.0 + self._dist_b)
        self._advance_pose(dt)
        self.vx, self.vy, self.omega = vx, vy, w


def make_vehicle(robot: RobotModel, act: ActuatorConfig, *, terrain: str | None) -> TrueVehicle:
    """The true vehicle for a robot on a terrain (skid-steer: the terrain's true ICR set)."""
    k = robot.kinematics
    if k in (Kinematics.SKID_STEER, Kinematics.DIFFERENTIAL):
        true_icr = robot.true_icr(terrain) if k is Kinematics.SKID_STEER else robot.nominal_icr
        if k is Kinematics.DIFFERENTIAL and terrain in robot.icr_by_terrain:
            true_icr = robot.icr_by_terrain[terrain]
        return SkidSteerVehicle(robot, act, true_icr)
    if k is Kinematics.ACKERMANN:
        return AckermannVehicle(robot, act)
    if k is Kinematics.BI_STEER:
        return BiSteerVehicle(robot, act)
    return OmniVehicle(robot, act)
