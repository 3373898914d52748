"""Runs of ``gerona bench navigate`` that the collision box blocked: the depot's Ackermann car with Stanley
(seed 0, query 2) was stopped beside a mapped pillar its plan passes (the original's box, 0.1 m wider
than the car each side and swung 0.25 m to the inside of the turn), recovered eight times and ended
``blocked`` ("the collision box stopped the robot for 1.5 s"). With the box the footprint's sweep along
the commanded arc it reaches the goal without a recovery."""

from gerona.bench.jobs import Job
from gerona.bench.navigate import MAX_DRIVEN_RATIO, run_navigate_job

DEPOT_ACKERMANN_Q2 = {
    "map": "depot",
    "map_label": "depot",
    "robot": "ackermann",
    "controller": "stanley",
    "seed": 0,
    "query": 2,
    "start": [12.258782781030128, 11.793158946117494, 0.2605085298868297],
    "goal": [15.814985594526869, 11.221134361059883, -2.9636549119444626],
    "distance_m": 3.601914848609343,
}


def test_the_depot_ackermann_run_the_box_blocked_reaches_its_goal() -> None:
    row = run_navigate_job(Job("depot", {}, dict(DEPOT_ACKERMANN_Q2)))
    assert row["reached_goal"] and row["collisions"] == 0, row["reason"]
    assert row["status"] == "success" and row["recoveries"] == 0
    assert row["driven_ratio"] <= MAX_DRIVEN_RATIO
