"""The MuJoCo engine with what its model does not hold: a map's occupied cells and moving obstacles.

The MJCF model (`gerona.sim.mujoco.models`) has the world's static shapes as bodies: the tyres touch them,
the lidar's rays hit them. A map's cells (thousands of them) and the movers (the person of a following
run, pedestrians) are not bodies; `MujocoEngine` adds them the way the built-in engine has them: the
footprint is tested against them after every control step (a contact counts and latches as a body
contact does), and the lidar's beams return the nearer of the MuJoCo ray cast and the built-in engine's
ray cast against them (noise drawn once per beam). ``clearance()`` includes them too. A world without
either gets the plain `MujocoSimulator`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from gerona.observation import Observation
from gerona.robots import Command, RobotModel
from gerona.sim.lidar import Lidar, LidarConfig
from gerona.sim.mujoco.simulator import MujocoSimulator
from gerona.sim.noise import spawn_generators
from gerona.sim.world import World

__all__ = ["CombinedLidar", "MujocoEngine", "mujoco_engine"]

#: Offset of the seed of the noise on the beams the extra obstacles return (the lidar's own: seed + 7919).
EXTRA_LIDAR_SEED = 15_485_863


def mujoco_engine(robot: RobotModel, *, world: World, **kwargs: Any) -> MujocoSimulator:
    """`MujocoEngine` when ``world`` has a map or movers, else the plain `MujocoSimulator`."""
    if world.grid_layer is not None or world.has_movers:
        return MujocoEngine(robot, world=world, **kwargs)
    return MujocoSimulator(robot, world=world, **kwargs)


class CombinedLidar:
    """The MuJoCo lidar ``base`` plus the built-in ray cast ``extra`` (noise-free) of the obstacles the
    model lacks; same interface (``config``, ``angles``, ``scan``, ``points``, ``last_scan``)."""

    def __init__(self, base: Any, extra: Lidar, rng: np.random.Generator, clock: Callable[[], float]) -> None:
        self._base = base
        self._extra = extra
        self._rng = rng
        self._clock = clock
        self.last_scan: np.ndarray | None = None

    @property
    def config(self) -> LidarConfig:
        return self._base.config

    @property
    def angles(self) -> np.ndarray:
        return self._base.angles

    def scan(self, x: float, y: float, yaw: float) -> np.ndarray:
        """Ranges (N,) in m (REP-117 ``inf`` / ``-inf``), the nearer return of both casts per beam."""
        r = self._base.scan(x, y, yaw)
        e = self._extra.scan(x, y, yaw, self._clock())
        nearer = e < r
        if nearer.any():
            r = np.where(nearer, e, r)
            cfg = self.config
            noisy = nearer & np.isfinite(r)
            k = int(np.count_nonzero(noisy))
            if k and cfg.noise_std_m > 0.0:
                r[noisy] = np.clip(r[noisy] + self._rng.normal(0.0, cfg.noise_std_m, size=k), cfg.range_min_m,
                                   cfg.range_max_m)  # fmt: skip
        return r

    def points(self, x: float, y: float, yaw: float) -> np.ndarray:
        """One scan as hit points (K, 2) in the robot frame; its ranges kept as ``last_scan``."""
        self.last_scan = self.scan(x, y, yaw)
        return self._extra.to_points(self.last_scan)


class MujocoEngine(MujocoSimulator):
    """`MujocoSimulator` plus the map's cells and the movers of ``world`` (module docstring)."""

    def __init__(self, robot: RobotModel, *, world: World, **kwargs: Any) -> None:
        #: the obstacles the model lacks: the map's cells and the movers
        self._extras = World((), movers=world.movers, grid=world.grid_layer)
        self._combined: CombinedLidar | None = None
        super().__init__(robot, world=world, **kwargs)

    # the MuJoCo engine makes its lidar at every reset: keep it inside the combined one
    @property  # type: ignore[override]
    def lidar(self) -> CombinedLidar | None:
        return self._combined

    @lidar.setter
    def lidar(self, base: Any) -> None:
        if base is None:
            self._combined = None
            return
        cfg = base.config.model_copy(update={"noise_std_m": 0.0})
        (rng,) = spawn_generators(self.seed + EXTRA_LIDAR_SEED, 1)
        extra = Lidar(cfg, self._extras, rng=rng)
        self._combined = CombinedLidar(base, extra, rng, lambda: self.t)

    def step(self, command: Command) -> Observation:
        """`MujocoSimulator.step`, then the footprint against the map's cells and the movers."""
        was_in, count = self.in_collision, self.collision_count
        obs = super().step(command)
        v = self.vehicle
        if self._extras.collides_at(self.robot.footprint, v.x, v.y, v.yaw, self.t):
            if not was_in and self.collision_count == count:
                self.collision_count += 1  # a new contact (a body contact this step counted already)
            self.collided = self.in_collision = True
        return obs

    def clearance(self, horizon_m: float = 5.0) -> float:
        """Distance (m) from the footprint to the nearest obstacle, map cells and movers included."""
        v = self.vehicle
        return self.world.clearance_at(self.robot.footprint, v.x, v.y, v.yaw, self.t, horizon_m=horizon_m)
