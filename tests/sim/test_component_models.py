"""One model per simulated component: the scenario's block is the object the runtime uses (no twin class, no
hand mapping, one set of defaults), and a bad value names its field in a scenario and built directly."""

from __future__ import annotations

import copy
import math
from typing import Any

import pytest

from gerona.errors import ConfigError
from gerona.sim import scenario as scenario_module
from gerona.sim.components import ActuatorConfig, DetectorParams, LidarConfig, TerrainPatch
from gerona.sim.pipeline import build_pipeline
from gerona.sim.scenario import parse_scenario

RUN: dict[str, Any] = {
    "robot": {"preset": "summit_xl"},
    "path": {"generator": "straight", "params": {"length_m": 20.0}},
    "controller": "unicycle_purepursuit",
    "sim": {"duration_s": 1.0},
    "sensors": {"lidar": {"fov_deg": 270, "resolution_deg": 0.5, "mount_x_m": 0.3}},
    "actuators": {"delay_cycles": 2},
    "terrain_patches": [{"terrain": "grass", "x_min": 0, "x_max": 5, "y_min": -3, "y_max": 3}],
}
FOLLOW: dict[str, Any] = {
    "robot": {"preset": "summit_xl", "controller_icr": "grass"},
    "path": {"generator": "straight", "params": {"length_m": 60.0}},
    "controller": "kinematic_hbz_tt",
    "speed": 2.0,
    "target": {"legs": [{"speed_mps": 1.5, "duration_s": 30.0}], "detector": {"fov_deg": 180}},
    "following": {"desired_distance_m": 2.0},
    "sim": {"duration_s": 1.0},
}


def test_the_scenario_blocks_are_the_engines_objects() -> None:
    scn = parse_scenario(copy.deepcopy(RUN))
    engine = build_pipeline(scn, "run").engine
    assert isinstance(scn.sensors.lidar, LidarConfig)
    assert engine.lidar_config is scn.sensors.lidar
    assert engine.lidar.config is scn.sensors.lidar
    assert engine.actuators is scn.actuators and isinstance(scn.actuators, ActuatorConfig)
    assert engine.terrain_patches == tuple(scn.terrain_patches)
    assert all(isinstance(p, TerrainPatch) for p in scn.terrain_patches)
    # degrees in the file, radians derived (the same float the engine's beams are spaced by)
    assert scn.sensors.lidar.fov_rad == math.radians(270.0)
    assert engine.lidar.num_beams == 541
    assert engine.lidar.origin(0.0, 0.0, 0.0) == (0.3, 0.0)  # the mount offset is a scenario field


def test_the_detector_of_a_follow_run_is_the_scenarios_block() -> None:
    scn = parse_scenario(copy.deepcopy(FOLLOW))
    agent = build_pipeline(scn, "follow").agent
    assert scn.target is not None
    assert agent.detector.params is scn.target.detector
    assert agent.detector.params.fov_rad == math.radians(180.0)


def test_one_set_of_defaults() -> None:
    data = copy.deepcopy(FOLLOW)
    data["target"].pop("detector")
    scn = parse_scenario({**data, "sensors": {"lidar": {}}})
    assert scn.sensors.lidar == LidarConfig()
    assert scn.target is not None and scn.target.detector == DetectorParams()
    assert scn.actuators == ActuatorConfig()
    for twin in ("LidarSpec", "DetectorSpec", "ActuatorSpec", "TerrainPatchSpec"):
        assert not hasattr(scenario_module, twin)


@pytest.mark.parametrize(
    ("block", "match"),
    [
        ({"sensors": {"lidar": {"fov_deg": 5, "resolution_deg": 10}}},
         r"sensors\.lidar\.resolution_deg: must be at most fov_deg"),
        ({"sensors": {"lidar": {"range_min_m": 2, "range_max_m": 1}}},
         r"sensors\.lidar\.range_max_m: must exceed range_min_m"),
        ({"sensors": {"lidar": {"resolution_deg": 0.001}}},
         r"sensors\.lidar\.resolution_deg: .*MAX_LIDAR_BEAMS"),
        ({"actuators": {"saturation": "soft"}}, r"actuators\.saturation"),
        ({"terrain_patches": [{"terrain": "grass", "x_min": 5, "x_max": 0, "y_min": 0, "y_max": 1}]},
         r"terrain_patches\.0\.x_max: must exceed x_min \(5\), got 0"),
    ],
)  # fmt: skip
def test_a_bad_block_names_its_field_in_the_scenario(block: dict[str, Any], match: str) -> None:
    with pytest.raises(ConfigError, match=match):
        parse_scenario({**copy.deepcopy(RUN), **block})


def test_a_bad_detector_field_names_its_path() -> None:
    data = copy.deepcopy(FOLLOW)
    data["target"]["detector"] = {"range_m": 0.2}
    with pytest.raises(ConfigError, match=r"target\.detector\.range_m: must exceed min_range_m"):
        parse_scenario(data)


def test_built_directly_a_check_across_fields_names_the_field() -> None:
    with pytest.raises(ConfigError, match=r"^range_max_m: must exceed range_min_m"):
        LidarConfig(range_min_m=2.0, range_max_m=1.0)
    with pytest.raises(ConfigError, match=r"^y_max: must exceed y_min"):
        TerrainPatch("grass", 0.0, 1.0, 1.0, 0.0)
    assert TerrainPatch("grass", 0, 5, -3, 3).contains(1.0, 0.0)
