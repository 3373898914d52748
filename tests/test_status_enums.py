"""Statuses are compared as enum members (`gerona.core.status`, and the ROS bridge's action states, task
sources and task ends), never as their strings.

The rule, on the syntax tree of each module of `src/gerona`: a comparison (``==``, ``!=``, ``in``) of a
string constant that is the value of a status or feedback enum with an expression that reads a status, an
event kind, an action state, a task's source or how it ended (its source mentions ``status``, ``kind``,
``state``, ``source``, ``ended_by`` or the event key ``"type"``) is refused; write ``status is
ControlStatus.OKAY`` or, on plain data read back from JSON, ``row["status"] == RunStatus.COMPLETED``. In
the tests, a status's ``.value`` is not compared with a string either.
"""

from __future__ import annotations

import ast
import itertools
from pathlib import Path

import pytest

from gerona import core
from gerona.ros.actions import EndedBy, GoalState
from gerona.ros.bridge import StatusKind, TaskSource

SRC = Path(__file__).resolve().parents[1] / "src" / "gerona"
TESTS = Path(__file__).resolve().parent
ENUMS = (
    core.ControlStatus,
    core.PlanStatus,
    core.LocalPlanStatus,
    core.NavStatus,
    core.Feedback,
    core.RunStatus,
    GoalState,
    TaskSource,
    EndedBy,
    StatusKind,
)
VALUES = frozenset(m.value for e in ENUMS for m in e)
READS_STATUS = ("status", "kind", "state", "source", "ended_by", '"type"', "'type'")


def _strings(node: ast.expr) -> list[str]:
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return [node.value]
    if isinstance(node, ast.Tuple | ast.List | ast.Set):
        return [s for e in node.elts for s in _strings(e)]
    return []


def string_comparisons(source: str) -> list[str]:
    """The comparisons of ``source`` that test a status or event kind against a string, one line each."""
    found = []
    for n in ast.walk(ast.parse(source)):
        if not isinstance(n, ast.Compare):
            continue
        operands = [n.left, *n.comparators]
        for op, (a, b) in zip(n.ops, itertools.pairwise(operands), strict=True):
            if not isinstance(op, ast.Eq | ast.NotEq | ast.In | ast.NotIn):
                continue
            for lit, other in ((a, b), (b, a)):
                hits = [s for s in _strings(lit) if s in VALUES]
                text = ast.unparse(other)
                if hits and any(k in text for k in READS_STATUS):
                    found.append(f"{n.lineno}: {ast.unparse(n)}")
    return found


def value_comparisons(source: str) -> list[str]:
    """The comparisons of ``source`` of a status's ``.value`` (``res.status.value == "success"``) with a
    status enum's string."""
    found = []
    for n in ast.walk(ast.parse(source)):
        if not isinstance(n, ast.Compare):
            continue
        operands = [n.left, *n.comparators]
        for a, b in itertools.pairwise(operands):
            for lit, other in ((a, b), (b, a)):
                reads_value = isinstance(other, ast.Attribute) and other.attr == "value"
                if reads_value and any(s in VALUES for s in _strings(lit)):
                    text = ast.unparse(other)
                    if any(k in text for k in READS_STATUS):
                        found.append(f"{n.lineno}: {ast.unparse(n)}")
    return found


def test_no_status_is_compared_as_a_string() -> None:
    files = sorted(SRC.rglob("*.py"))
    found = [f"{p.relative_to(SRC)}:{v}" for p in files for v in string_comparisons(p.read_text())]
    assert found == []


def test_no_test_compares_a_statuss_value_with_a_string() -> None:
    files = sorted(p for p in TESTS.rglob("*.py") if p.name != Path(__file__).name)
    found = [f"{p.relative_to(TESTS)}:{v}" for p in files for v in value_comparisons(p.read_text())]
    assert found == []


@pytest.mark.parametrize(
    "source",
    [
        'if getattr(res, "status", None) == "goal_reached": pass',
        'ok = self.status == "completed"',
        'n = sum(1 for e in events if e.get("type") == "path_ready")',
        'x = ev.kind.value == "path_ready"',
        'y = out.status in ("okay", "obstacle")',
        'if state == "preempted": pass',  # an action state (gerona.ros.actions.GoalState)
        'ok = task.source == "move_base"',  # a task's source (gerona.ros.bridge.TaskSource)
        'if ended_by in ("cancel", "preempt"): pass',  # how a task ended (EndedBy)
    ],
)
def test_the_rule_finds_string_comparisons(source: str) -> None:
    assert string_comparisons(source)


@pytest.mark.parametrize(
    "source",
    ['assert result.status.value == "success", result', 'assert res.status.value == "no_path_found"'],
)
def test_the_test_rule_finds_value_comparisons(source: str) -> None:
    assert value_comparisons(source)
    assert not value_comparisons('assert kin.value == "bi_steer"')  # a kinematics, not a status


def test_the_rule_allows_enum_members_and_other_strings() -> None:
    source = (
        "a = res.status is LocalPlanStatus.GOAL_REACHED\n"
        'b = row["status"] == RunStatus.COMPLETED\n'
        'c = name == "replan"\n'  # a recovery behaviour's name, not a status
    )
    assert string_comparisons(source) == []
