"""The kinematic search checks the turns on the spot of a node shortest first, each way: a longer turn the
same way as one that met the map is not checked again (it sweeps through the same place), and one beyond
a free turn checks only the poses beyond it (the checks of a turn were the search's main cost between the
posts of tb3_sandbox)."""

import math

import numpy as np

from gerona.geometry import Pose2D
from gerona.planning import OccupancyGrid, make_planner
from gerona.planning.base import PlanRequest
from gerona.planning.footprint_check import FootprintChecker
from gerona.robots import get_preset


def test_a_turn_beyond_one_that_met_the_map_is_not_checked(monkeypatch) -> None:
    # a corridor 0.75 m wide for the 0.73 × 0.61 m Summit XL: it drives along, no turn on the spot fits
    occ = np.zeros((40, 120), dtype=bool)
    occ[:13, :] = True
    occ[28:, :] = True
    grid = OccupancyGrid.from_array(occ, 0.05)
    checked: list[float] = []
    turn_free = FootprintChecker.turn_free

    def counting(self, x, y, yaw, probe, known):
        checked.append(probe[3][-1][2] if len(probe[3]) else 0.0)
        return turn_free(self, x, y, yaw, probe, known)

    monkeypatch.setattr(FootprintChecker, "turn_free", counting)
    req = PlanRequest(start=Pose2D(1.0, 1.0, 0.0), goal=Pose2D(5.0, 1.0, 0.0), grid=grid,
                      robot=get_preset("summit_xl"), options={"smooth": False})  # fmt: skip
    res = make_planner("kinematic").plan(req)
    assert res.ok and res.expansions > 5
    # per node at most one failed check each way (+15° and −15° meet the walls; 45°…180° are skipped)
    assert len(checked) <= 2 * res.diagnostics["expansions"] + 2
    assert not any(abs(a) > math.radians(20.0) for a in checked)
