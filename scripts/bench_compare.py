"""Compare every benchmark's figures between two source trees: run ``gerona bench <x> --quick --json`` for
each bench (generic, skid-steer, physics when MuJoCo is importable, follow, avoidance, navigate) and
``gerona demo --json`` in both trees, and report per bench whether every figure is identical, ignoring
wall-time and timing keys; a differing figure is listed with its dotted key and both values.

A tree is a directory (a checkout holding ``src/gerona``), a git revision of this repository (exported with
``git archive`` into a temporary directory; the repository is not touched), or a ``.json`` file written by
``--save`` (the results of an earlier run, so that one side need not run again).

    PYTHONPATH=src python scripts/bench_compare.py --base cb5d0b0 --head . --json
    PYTHONPATH=src python scripts/bench_compare.py --base cb5d0b0 --save base.json --only-base
    PYTHONPATH=src python scripts/bench_compare.py --base base.json --head .

Exit status: 0 when every bench is identical, 1 when a figure differs or a bench failed, 2 on bad usage.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import math
import os
import re
import subprocess
import sys
import tarfile
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
BENCHES = ("generic", "skid-steer", "physics", "follow", "avoidance", "navigate")
DEMO = "demo"
#: Keys whose values are measured wall time (they differ from run to run): a key matching one of these
#: (its last dotted part) is not compared.
TIMING_KEYS = (
    r".*wall.*",
    r".*elapsed.*",
    r".*timing.*",
    r".*runtime.*",
    r".*cpu.*",
    r".*_ms",
    r".*_ms_.*",
    r"(plan|step|compute|solve|build|process)_time.*",
    r".*steps_per_s",  # a simulator's throughput
    r"seconds",
    r"duration_wall_s",
    r"workers",
)


# ---------------------------------------------------------------------------------------------- diff logic
def flatten(obj: Any, prefix: str = "") -> Iterator[tuple[str, Any]]:
    """The leaves of a JSON value as (dotted key, value); list items are keyed by their index."""
    if isinstance(obj, dict):
        if not obj and prefix:
            yield prefix, {}
        for k, v in obj.items():
            yield from flatten(v, f"{prefix}.{k}" if prefix else str(k))
    elif isinstance(obj, list):
        if not obj and prefix:
            yield prefix, []
        for i, v in enumerate(obj):
            yield from flatten(v, f"{prefix}[{i}]")
    else:
        yield prefix, obj


def is_timing_key(key: str, patterns: Sequence[str] = TIMING_KEYS) -> bool:
    """True if a dotted part of the key (list indices dropped) matches one of ``patterns`` in full: a
    timing key, or a figure inside a timing block."""
    parts = [re.sub(r"(\[\d+\])+$", "", part) for part in key.split(".")]
    return any(re.fullmatch(p, part) for part in parts for p in patterns)


#: The temporary folder a command ran in (it names the figures a command writes): compared as one name.
_RUN_DIR = re.compile(r"bench-compare-[A-Za-z0-9_]+")


def _normalised(value: Any) -> Any:
    return _RUN_DIR.sub("bench-compare-*", value) if isinstance(value, str) else value


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b):
        return True
    return type(a) is type(b) and a == b


def diff_figures(
    base: Any, head: Any, ignore: Sequence[str] = TIMING_KEYS
) -> list[dict[str, Any]]:
    """Every figure that differs between two JSON results: ``{"key", "base", "head"}``, a missing side as
    the string ``"<missing>"``; keys matching ``ignore`` (timing) are skipped. Equal means equal to the
    bit (``1`` and ``1.0`` differ in type and are reported; NaN equals NaN)."""
    a = dict(flatten(base))
    b = dict(flatten(head))
    out: list[dict[str, Any]] = []
    for key in sorted(a.keys() | b.keys()):
        if is_timing_key(key, ignore):
            continue
        va, vb = a.get(key, "<missing>"), b.get(key, "<missing>")
        if key not in a or key not in b or not _same(_normalised(va), _normalised(vb)):
            out.append({"key": key, "base": va, "head": vb})
    return out


def compare(
    base: dict[str, Any], head: dict[str, Any], ignore: Sequence[str] = TIMING_KEYS
) -> dict[str, dict[str, Any]]:
    """Per bench: ``identical`` (bool), ``differences`` (`diff_figures`), ``figures`` (compared leaves),
    ``error`` (a side that failed to run: its message)."""
    report: dict[str, dict[str, Any]] = {}
    for name in sorted(base.keys() | head.keys(), key=_order):
        ra, rb = base.get(name), head.get(name)
        errors = [f"{side}: {r['error']}" for side, r in (("base", ra), ("head", rb))
                  if isinstance(r, dict) and "error" in r]  # fmt: skip
        if ra is None or rb is None:
            errors.append(f"{'base' if ra is None else 'head'}: not run")
        if errors:
            report[name] = {"identical": False, "error": "; ".join(errors), "differences": [], "figures": 0}
            continue
        diffs = diff_figures(ra["result"], rb["result"], ignore)
        n = sum(1 for k, _ in flatten(ra["result"]) if not is_timing_key(k, ignore))
        report[name] = {"identical": not diffs, "differences": diffs, "figures": n}
    return report


def _order(name: str) -> int:
    names = (*BENCHES, DEMO)
    return names.index(name) if name in names else len(names)


# ---------------------------------------------------------------------------------------------- running
def _source_tree(spec: str, tmp: Path) -> Path:
    """The directory holding ``src/gerona`` for a directory or a git revision (exported into ``tmp``)."""
    path = Path(spec)
    if path.is_dir():
        if not (path / "src" / "gerona").is_dir():
            raise SystemExit(f"bench_compare: {spec}: no src/gerona in this directory")
        return path.resolve()
    rev = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--verify", f"{spec}^{{commit}}"],
                         capture_output=True, text=True)  # fmt: skip
    if rev.returncode != 0:
        raise SystemExit(f"bench_compare: {spec!r} is neither a directory, a .json result nor a git revision")
    out = tmp / f"tree-{rev.stdout.strip()[:12]}"
    out.mkdir()
    archive = tmp / "tree.tar"
    sha = rev.stdout.strip()
    subprocess.run(["git", "-C", str(REPO), "archive", "--format=tar", "-o", str(archive), sha], check=True)
    with tarfile.open(archive) as tar:
        tar.extractall(out, filter="data")
    archive.unlink()
    return out


def _command(name: str, plots: Path, workers: int | None) -> list[str]:
    if name == DEMO:
        return ["demo", "--json", "--plot", str(plots)]
    cmd = ["bench", name, "--quick", "--json"]
    return [*cmd, "--workers", str(workers)] if workers else cmd


def run_tree(tree: Path, names: Sequence[str], workers: int | None, log: Any) -> dict[str, Any]:
    """Each bench's JSON result in ``tree`` (``{"result": …}``, or ``{"error": …}`` when it failed)."""
    env = {**os.environ, "PYTHONPATH": str(tree / "src"), "PYTHONHASHSEED": "0"}
    results: dict[str, Any] = {}
    for name in names:
        with tempfile.TemporaryDirectory(prefix="bench-compare-") as cwd:
            cmd = [sys.executable, "-m", "gerona", *_command(name, Path(cwd) / "plots", workers)]
            print(f"[{tree}] {' '.join(cmd[2:])}", file=log, flush=True)
            proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
        if proc.returncode != 0:
            tail = (proc.stderr.strip().splitlines() or ["(no output)"])[-1]
            results[name] = {"error": f"exit {proc.returncode}: {tail}"}
            continue
        try:
            results[name] = {"result": json.loads(proc.stdout)}
        except json.JSONDecodeError as exc:
            results[name] = {"error": f"stdout is not one JSON object ({exc})"}
    return results


def load_or_run(spec: str, names: Sequence[str], workers: int | None, tmp: Path, log: Any) -> dict[str, Any]:
    if spec.endswith(".json") and Path(spec).is_file():
        saved = json.loads(Path(spec).read_text())
        return {k: v for k, v in saved.items() if k in names}
    return run_tree(_source_tree(spec, tmp), names, workers, log)


def default_names() -> list[str]:
    names = [b for b in BENCHES if b != "physics" or importlib.util.find_spec("mujoco") is not None]
    return [*names, DEMO]


# ---------------------------------------------------------------------------------------------- command
def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="bench_compare.py", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("--base", required=True, help="the tree before: a directory, a git revision or a .json")
    p.add_argument("--head", default=str(REPO), help="the tree after (default: this checkout)")
    p.add_argument("--only", default="", help="comma-separated benches (default: all; 'demo' for the demo)")
    p.add_argument("--workers", type=int, default=None, help="--workers for each bench (default: theirs)")
    p.add_argument("--ignore", action="append", default=[], help="a further key pattern not to compare")
    p.add_argument("--save", type=Path, help="write the raw results of both trees to this folder")
    p.add_argument("--only-base", action="store_true", help="run the base tree only (with --save)")
    p.add_argument("--json", action="store_true", help="print exactly one JSON object")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    names = [n.strip() for n in args.only.split(",") if n.strip()] or default_names()
    unknown = [n for n in names if n not in (*BENCHES, DEMO)]
    if unknown:
        print(f"bench_compare: unknown bench {unknown[0]!r} (one of {', '.join((*BENCHES, DEMO))})",
              file=sys.stderr)  # fmt: skip
        return 2
    ignore = (*TIMING_KEYS, *args.ignore)
    with tempfile.TemporaryDirectory(prefix="bench-compare-trees-") as tmp:
        base = load_or_run(args.base, names, args.workers, Path(tmp), sys.stderr)
        if args.save:
            args.save.mkdir(parents=True, exist_ok=True)
            (args.save / "base.json").write_text(json.dumps(base))
        if args.only_base:
            return 0
        head = load_or_run(args.head, names, args.workers, Path(tmp), sys.stderr)
        if args.save:
            (args.save / "head.json").write_text(json.dumps(head))
    report = compare(base, head, ignore)
    ok = all(r["identical"] for r in report.values())
    if args.json:
        print(json.dumps({"base": args.base, "head": args.head, "identical": ok, "benches": report}))
    else:
        for name, r in report.items():
            verdict = "identical" if r["identical"] else r.get("error") or f"{len(r['differences'])} differ"
            print(f"{name:12s} {r['figures']:6d} figures  {verdict}")
            for d in r["differences"][:20]:
                print(f"    {d['key']}: {d['base']!r} -> {d['head']!r}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
