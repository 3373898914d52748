"""The grid planner's reference plan for the kept-field tests: the same request planned without a kept
cost-to-goal field (the reverse A* of `gerona.planning.grid_search`), the kept fields left as they are."""

from __future__ import annotations

import pytest

from gerona.planning import PlanRequest
from gerona.planning import grid_astar as ga
from gerona.planning.grid_astar import GridPlanner


def reference(planner: GridPlanner, req: PlanRequest, monkeypatch: pytest.MonkeyPatch) -> object:
    """``req`` planned by ``planner`` as a search from nothing: the optimum to compare a replan with."""
    with monkeypatch.context() as m:
        m.setattr(GridPlanner, "_field_search", staticmethod(lambda *a, **k: None))
        ga._HINTS.clear()
        out = planner.plan(req)
        ga._HINTS.clear()
    return out
