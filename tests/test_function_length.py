"""No function in ``src/gerona`` is longer than 80 lines: long functions are split into named steps."""

from __future__ import annotations

import ast
from pathlib import Path

import gerona

LIMIT = 80
SRC = Path(gerona.__file__).parent


def long_functions(root: Path, limit: int = LIMIT) -> list[str]:
    """``file:line name (n lines)`` of every function or method in ``root`` longer than ``limit`` lines."""
    out = []
    for path in sorted(root.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = (node.end_lineno or node.lineno) - node.lineno + 1
                if n > limit:
                    out.append(f"{path.relative_to(root)}:{node.lineno} {node.name} ({n} lines)")
    return out


def test_no_function_over_the_limit() -> None:
    assert long_functions(SRC) == []


def test_the_scan_finds_a_long_function(tmp_path: Path) -> None:
    body = "\n".join(f"    x{i} = {i}" for i in range(LIMIT))
    (tmp_path / "m.py").write_text(f"def short():\n    return 1\n\n\ndef long():\n{body}\n    return 0\n")
    assert long_functions(tmp_path) == [f"m.py:5 long ({LIMIT + 2} lines)"]
