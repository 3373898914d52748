"""Person following with the occlusion-aware speed limit: a pedestrian stepping out from behind a box."""

from __future__ import annotations

from typing import Any

from gerona.sim.follow import follow
from gerona.sim.scenario import parse_scenario


def _scenario(*, occlusion: bool) -> Any:
    # the bin of jogger_park_pedestrians beside a straight path; a pedestrian crosses 2 m beyond it, timed
    # to step out of its shadow when the robot, 2 m behind the jogger at 2.5 m/s, is about 2 m from its lane
    pedestrian = {
        "type": "circle",
        "radius": 0.3,
        "motion": {
            "type": "crossing", "points": [[40, -3.5], [40, 3.5]], "speed_mps": 1.3, "start_delay_s": 15.0
        },
    }
    data: dict[str, Any] = {
        "name": "occluded_crossing",
        "robot": {"preset": "summit_xl", "controller_icr": "grass"},
        "terrain": "grass",
        "path": {"generator": "straight", "params": {"length_m": 80.0}},
        "controller": "kinematic_hbz_tt",
        "speed": 2.9,
        "target": {"legs": [{"speed_mps": 2.5, "duration_s": 40.0}], "detector": {"miss_probability": 0.0}},
        "following": {"desired_distance_m": 2.0, "occlusion": {"enabled": occlusion}},
        "obstacles": [{"type": "box", "x": 38.0, "y": -1.4, "length": 1.5, "width": 0.6}, pedestrian],
        "sensors": {"lidar": {"range_max_m": 12.0, "fov_deg": 270, "resolution_deg": 1.0, "rate_hz": 10}},
        "sim": {"duration_s": 22.0},
    }
    return parse_scenario(data)


def test_a_pedestrian_stepping_out_behind_a_box_is_not_hit_with_the_occlusion_limit() -> None:
    without = follow(_scenario(occlusion=False))
    assert without.summary["collisions"] == 1  # seen 0.3 s late, braked for, stopped in its lane
    run = follow(_scenario(occlusion=True))
    assert run.summary["collisions"] == 0
    assert run.summary["status"] == "completed"
    tr = run.trajectory
    beside = (tr["x"] > 34.0) & (tr["x"] < 38.0)
    assert tr["speed"][beside].min() < 2.0  # it slowed beside the box
    assert run.summary["mean_speed_mps"] > 1.8  # and only there
