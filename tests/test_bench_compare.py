"""The diff logic of ``scripts/bench_compare.py`` (no benchmark is run here)."""

from __future__ import annotations

import importlib.util
import json
import math
import sys
from pathlib import Path
from typing import Any

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "bench_compare.py"


def _module() -> Any:
    spec = importlib.util.spec_from_file_location("bench_compare", SCRIPT)
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules["bench_compare"] = mod
    spec.loader.exec_module(mod)
    return mod


bc = _module()

BASE = {
    "benchmark": "generic",
    "wall_time_s": 12.5,
    "rows": [
        {"robot": "omni", "max_error_m": 0.349, "collisions": 1, "plan_ms_mean": 3.1},
        {"robot": "bi_steer", "max_error_m": 0.216, "collisions": 0, "timing": {"total_s": 1.0}},
    ],
}


def test_identical_figures_with_other_timings_are_identical() -> None:
    head = json.loads(json.dumps(BASE))
    head["wall_time_s"] = 99.0
    head["rows"][0]["plan_ms_mean"] = 7.7
    head["rows"][1]["timing"]["total_s"] = 2.0
    assert bc.diff_figures(BASE, head) == []


def test_a_changed_figure_is_listed_with_both_values() -> None:
    head = json.loads(json.dumps(BASE))
    head["rows"][1]["max_error_m"] = 0.2160000001
    assert bc.diff_figures(BASE, head) == [
        {"key": "rows[1].max_error_m", "base": 0.216, "head": 0.2160000001}
    ]


def test_missing_rows_and_keys_and_types_differ() -> None:
    head = json.loads(json.dumps(BASE))
    head["rows"].append({"robot": "ackermann"})
    del head["benchmark"]
    head["rows"][0]["collisions"] = 1.0  # a count that became a float
    diffs = {d["key"]: (d["base"], d["head"]) for d in bc.diff_figures(BASE, head)}
    assert diffs == {
        "benchmark": ("generic", "<missing>"),
        "rows[0].collisions": (1, 1.0),
        "rows[2].robot": ("<missing>", "ackermann"),
    }


def test_the_folder_a_command_ran_in_is_not_a_difference() -> None:
    base = {"plots": ["/tmp/bench-compare-55k6sz9f/plots/a.png"]}
    head = {"plots": ["/tmp/bench-compare-l7v9okmv/plots/a.png"]}
    assert bc.diff_figures(base, head) == []
    assert bc.diff_figures(base, {"plots": ["/tmp/bench-compare-l7v9okmv/plots/b.png"]})


def test_nan_equals_nan_and_empty_containers_count() -> None:
    assert bc.diff_figures({"a": math.nan, "b": []}, {"a": math.nan, "b": []}) == []
    assert bc.diff_figures({"b": []}, {"b": {}}) == [{"key": "b", "base": [], "head": {}}]


@pytest.mark.parametrize(
    ("key", "timing"),
    [
        ("wall_time_s", True),
        ("rows[3].plan_ms_mean", True),
        ("rows[0].timing.total_s", True),  # a figure inside a timing block
        ("rows[0].timing", True),
        ("cpu_time_s", True),
        ("process_time_s", True),
        ("mujoco_physics_steps_per_s", True),
        ("max_error_m", False),
        ("duration_s", False),  # simulated time is a figure
        ("time_s", False),
    ],
)
def test_timing_keys(key: str, timing: bool) -> None:
    assert bc.is_timing_key(key) is timing


def test_compare_reports_per_bench_and_failed_runs() -> None:
    base = {"generic": {"result": BASE}, "follow": {"result": {"rows": [1]}}, "demo": {"result": {"x": 1}}}
    head = {"generic": {"result": BASE}, "follow": {"error": "exit 2: bad"}, "demo": {"result": {"x": 2}}}
    report = bc.compare(base, head)
    assert list(report) == ["generic", "follow", "demo"]  # the benches' order, the demo last
    assert report["generic"]["identical"] and report["generic"]["figures"] == 7
    assert not report["follow"]["identical"] and report["follow"]["error"] == "head: exit 2: bad"
    assert report["demo"]["differences"] == [{"key": "x", "base": 1, "head": 2}]


def test_an_unknown_bench_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    assert bc.main(["--base", "nowhere.json", "--only", "generic,fast"]) == 2
    assert "unknown bench 'fast'" in capsys.readouterr().err
