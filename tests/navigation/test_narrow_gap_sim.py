"""The Summit XL with HBZ through a 0.7 m gap between two posts (4.5 cm a side), in the simulator on a map:
it reaches the goal without touching and drives the gap slowly (the narrow-passage speed limit; the old
navigator drove it at 0.78 m/s); a gap it cannot pass ends with a named status, never a collision."""

from pathlib import Path

import numpy as np

from gerona.bench.navigate import scenario_data
from gerona.geometry import Pose2D
from gerona.planning import OccupancyGrid, save_map
from gerona.robots import get_preset
from gerona.sim.navigate import navigate
from gerona.sim.scenario import parse_scenario

RES = 0.05
POST_M = 0.35
CX, CY = 3.5, 2.0  # the gap's centre


def gap_map(folder: Path, gap_m: float) -> Path:
    """A walled 7 m × 4 m room cut in two at x = 3.5 m by a wall with one opening: two 0.35 m posts with
    ``gap_m`` between them (the wall beyond the posts closed)."""
    occ = np.zeros((80, 140), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    n = round(POST_M / RES)
    i0 = round((CX - POST_M / 2) / RES)
    lo, hi = round((CY - gap_m / 2) / RES), round((CY + gap_m / 2) / RES)
    occ[:lo, i0 : i0 + n] = True
    occ[hi:, i0 : i0 + n] = True
    f = folder / "gap.yaml"
    save_map(OccupancyGrid.from_array(occ, RES), f)
    return f


def run_gap(folder: Path, gap_m: float, duration_s: float = 60.0):  # type: ignore[no-untyped-def]
    start, goal = (1.2, 1.0, 0.6), Pose2D(5.8, 3.0, 0.6)
    data = scenario_data(str(gap_map(folder, gap_m)), "summit_xl", "hbz", start, 5.0, 0)
    data["sim"] = {"duration_s": duration_s}
    return navigate(parse_scenario(data, source="gap"), goal, time_budget_s=10.0)


def test_the_summit_xl_passes_a_gap_of_4_5_cm_a_side_slowly_without_touching(tmp_path: Path) -> None:
    run = run_gap(tmp_path, 0.70)
    s = run.summary
    assert s["collisions"] == 0 and s["reached_goal"], s["reason"]
    tr = run.trajectory
    # the body between the posts: its centre within half its length of the posts' x-extent
    half = float(np.max(np.abs(get_preset("summit_xl").footprint.vertices[:, 0])))
    in_gap = (tr["x"] > CX - POST_M / 2 - half) & (tr["x"] < CX + POST_M / 2 + half)
    assert in_gap.any()
    assert float(np.max(np.abs(tr["speed"][in_gap]))) < 0.35  # old: 0.78 m/s between the posts


def test_a_gap_narrower_than_the_robot_ends_with_a_named_status_and_no_collision(tmp_path: Path) -> None:
    run = run_gap(tmp_path, 0.55, duration_s=40.0)
    s = run.summary
    assert s["collisions"] == 0
    assert not s["reached_goal"] and s["status"] not in ("success", "collision", "timeout"), s["status"]
    assert s["reason"]
