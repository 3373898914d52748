"""`benchmarks/planning_scale.py` judges every real map of a run: each target per map, the worst map in the
headline, and a failed plan is never a fast one."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path
from typing import Any

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "planning_scale.py"


def _script() -> Any:
    spec = importlib.util.spec_from_file_location("planning_scale", SCRIPT)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)  # definitions only: the run is behind main()
    return mod


def _row(
    name: str, planner: str, corner: float, mid: float, ok_mid: int = 2, queries: int = 2
) -> dict[str, Any]:
    return {
        "map": name,
        "cells": 10**6,
        "resolution_m": 0.05,
        "planner": planner,
        "robot": "summit_xl",
        "corner": {"median_ms": corner, "median_wall_ms": corner, "success": 1, "queries": 1},
        "mid": {"median_ms": mid, "median_wall_ms": mid, "success": ok_mid, "queries": queries},
    }


def _replan(name: str, ms: float, corner: bool = False) -> dict[str, Any]:
    return {
        "map": name,
        "corner": corner,
        "total_ms": ms,
        "total_wall_ms": ms,
        "layer_ms": 1.0,
        "fresh_plan_ms": ms,
        "exact_repair_ms": ms,
        "replan_bound": None,
        "within_bound": True,
    }


def test_every_map_is_judged_and_the_worst_named() -> None:
    ps = _script()
    doc = {
        "real_maps": [
            _row("a.yaml", "grid", 30.0, 20.0),
            _row("a.yaml", "kinematic", 60.0, 40.0),
            _row("b.yaml", "grid", 90.0, math.nan, ok_mid=0, queries=0),
        ],  # no mid queries
        "replans": [_replan("a.yaml", 8.0), _replan("a.yaml", 12.0, corner=True), _replan("b.yaml", 25.0)],
    }
    maps = ps.map_figures(doc)
    checks = ps.checks(
        {
            "maps": maps,
            "replans_within_bound": True,
            "replan_worst_cost_ratio": 1.0,
            "replan_detours": 0,
            "exact_repairs_exact": True,
        }
    )
    plan = checks["real_map_plan_ms"]
    assert plan["map"] == "b.yaml" and plan["worst_median_ms"] == 90.0  # judged on its corner plan
    assert plan["per_map"] == {"a.yaml": 60.0, "b.yaml": 90.0} and plan["ok"]
    assert checks["grid_plan_ms"]["map"] == "b.yaml" and checks["grid_plan_ms"]["corner_ms"] == 90.0
    replan = checks["replan_ms"]
    assert replan["map"] == "b.yaml" and replan["median_ms"] == 25.0 and not replan["ok"]
    assert replan["per_map"]["a.yaml"] == {"median_ms": 10.0, "worst_ms": 12.0}


def test_a_failed_plan_fails_the_plan_target() -> None:
    ps = _script()
    doc = {
        "real_maps": [_row("a.yaml", "grid", 30.0, 20.0), _row("a.yaml", "kinematic", 5.0, 5.0, ok_mid=1)],
        "replans": [],
    }
    checks = ps.checks({"maps": ps.map_figures(doc)})
    assert not checks["real_map_plan_ms"]["ok"] and checks["real_map_plan_ms"]["failed_plans"] == 1
    assert checks["grid_plan_ms"]["ok"] and checks["grid_plan_ms"]["failed_plans"] == 0
