"""Person following and a pedestrian stepping out from behind a box: the occlusion-aware speed limit and the
brake-or-pass rule each keep the robot out of the pedestrian's lane."""

from __future__ import annotations

from typing import Any

from gerona.sim.follow import follow
from gerona.sim.runner import resolve_scenario
from gerona.sim.scenario import parse_scenario


def _scenario(*, occlusion: bool, crossing: bool = False) -> Any:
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
        "following": {
            "desired_distance_m": 2.0, "occlusion": {"enabled": occlusion}, "crossing": {"enabled": crossing}
        },
        "obstacles": [{"type": "box", "x": 38.0, "y": -1.4, "length": 1.5, "width": 0.6}, pedestrian],
        "sensors": {"lidar": {"range_max_m": 12.0, "fov_deg": 270, "resolution_deg": 1.0, "rate_hz": 10}},
        "sim": {"duration_s": 22.0},
    }
    return parse_scenario(data)


def test_a_pedestrian_stepping_out_behind_a_box_is_not_hit_with_the_occlusion_limit() -> None:
    without = follow(_scenario(occlusion=False))  # and without the crossing rule
    assert without.summary["collisions"] == 1  # seen 0.3 s late, braked for, stopped in its lane
    run = follow(_scenario(occlusion=True))
    assert run.summary["collisions"] == 0
    assert run.summary["status"] == "completed"
    tr = run.trajectory
    beside = (tr["x"] > 34.0) & (tr["x"] < 38.0)
    assert tr["speed"][beside].min() < 2.0  # it slowed beside the box
    assert run.summary["mean_speed_mps"] > 1.8  # and only there


def test_the_crossing_rule_stops_the_robot_outside_the_lane_of_the_pedestrian_stepping_out() -> None:
    # jogger_park_pedestrians, seed 0: the pedestrian crossing x = 40 m steps out from behind the bin at
    # t = 21.1 s; without the rule the robot stops at 22.3 s with its front in the lane and is walked into
    def run(crossing: bool) -> Any:
        scn = resolve_scenario("jogger_park_pedestrians").with_overrides(seed=0, duration_s=24.0)
        following = {**scn.following, "crossing": {"enabled": crossing}}
        return follow(scn.model_copy(update={"following": following}))

    assert run(False).summary["collisions"] == 1
    got = run(True)
    assert got.summary["collisions"] == 0
    tr = got.trajectory
    at_rest = (tr["speed"] < 0.05) & (tr["t"] > 21.0) & (tr["x"] > 30.0)
    assert at_rest.any()  # it stopped for the pedestrian (radius 0.3 m) …
    front = tr["x"][at_rest] + 0.365  # the Summit XL's front overhang
    assert float(front.max()) < 40.0 - 0.3  # … with its whole footprint outside the lane
