"""Terrain patches: the true ICR set under the robot changes where the ground does."""

from __future__ import annotations

import pytest

from gerona.errors import ConfigError
from gerona.geometry import Pose2D
from gerona.robots import VelocityCommand, get_preset
from gerona.sim import Simulator, Terrain
from gerona.sim.simulator import TerrainPatch


def _drive(patches: tuple[TerrainPatch, ...]) -> tuple[list[str], float]:
    robot = get_preset("summit_xl")
    sim = Simulator(robot, terrain=Terrain("grass"), terrain_patches=patches)
    sim.reset(pose=Pose2D(0.0, 0.0, 0.0))
    seen = [sim.terrain_now]
    for _ in range(300):  # 6 s at 1 m/s along +x, turning gently
        sim.step(VelocityCommand(1.0, 0.3))
        if sim.terrain_now != seen[-1]:
            seen.append(sim.terrain_now)
    return seen, sim.vehicle.yaw


def test_the_true_icr_set_follows_the_patch_under_the_robot() -> None:
    patch = TerrainPatch("vinyl", 1.0, 3.0, -5.0, 5.0)
    seen, yaw_patched = _drive((patch,))
    assert seen == ["grass", "vinyl", "grass"]
    _, yaw_plain = _drive(())
    # the same command turns the robot differently while on vinyl (measured: 0.041 rad after 6 s)
    assert abs(yaw_patched - yaw_plain) > 0.02


def test_a_patch_with_an_unknown_terrain_is_refused_by_name() -> None:
    with pytest.raises(ConfigError, match=r"terrain_patches\.0\.terrain: 'ice'"):
        Simulator(get_preset("summit_xl"), terrain_patches=(TerrainPatch("ice", 0.0, 1.0, 0.0, 1.0),))
    with pytest.raises(ConfigError, match="terrain_patches"):
        Simulator(get_preset("omni"), terrain_patches=(TerrainPatch("grass", 0.0, 1.0, 0.0, 1.0),))
