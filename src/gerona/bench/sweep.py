"""``gerona sweep SPEC.yaml``: a grid of scenarios × controllers × speeds × seeds, run at scale.

A spec (YAML, validated by :class:`SweepSpec`) names the grid::

    name: skid_steer_speeds
    scenarios: [summit_vinyl_lemniscate, my_scenario.yaml]   # built-in names or files (relative to the spec)
    controllers:                                             # registry names, or entries with a label
      - kinematic_hbz
      - {label: HBZ-diff, name: kinematic_hbz, changes: {robot: {controller_icr: differential}}}
    speeds: [0.5, 1.0, 2.0]                                  # commanded speeds v_n, m/s
    seeds: 3                                                 # 0, 1, 2 (or a list)
    engine: builtin                                          # or mujoco (optional)
    duration_s: 60                                           # optional, every cell
    overrides: {terrain: grass}                              # Scenario.with_overrides keys, every cell
    changes: {sensors: {pose_source: {mode: odometry}}}      # deep scenario changes, every cell

Each cell is one :class:`~gerona.bench.jobs.Job`, run by :func:`gerona.bench.jobs.run_jobs` (local
processes by default, a Dask LocalCluster with ``scheduler="local"``, a Dask cluster by address). Every
finished cell is appended at once to a journal (``OUT.partial.jsonl``); at the end the output table
(``.parquet`` with pyarrow, or ``.csv``) holds the grid's rows and the journal is removed. A sweep is
resumable: a cell is not run again when the output table or the journal holds a row of it without an
error whose ``cell_hash`` matches: a hash of everything that determines the cell's result (the resolved
scenario as canonical JSON, the contents of the path and map files it reads, the gerona version). A row
of the cell made with another spec (another duration, other controller parameters, a changed scenario
file) is stale: the cell runs again, and the summary (``stale``, and a warning on stderr) says how many;
rows of cells outside the grid are left out of the output (``dropped``). ``cell`` (scenario | controller |
speed | seed | engine) names the cell for people. The summary is the mean over seeds per scenario ×
controller × speed (:func:`gerona.bench.tables.aggregate`).
"""

from __future__ import annotations

import csv
import json
import math
import sys
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, ValidationError, field_validator, model_validator

from gerona.bench.fingerprint import cell_fingerprint, file_digests
from gerona.bench.jobs import Job, job_scenario, run_jobs
from gerona.bench.tables import aggregate
from gerona.config_file import format_validation_error, is_file, read_yaml_mapping
from gerona.core import RunStatus
from gerona.core.models import StrictModel
from gerona.errors import ConfigError, GeronaError
from gerona.input_limits import MAX_SWEEP_CELLS

__all__ = [
    "METRICS",
    "SUMMARY_COLUMNS",
    "ControllerEntry",
    "SweepSpec",
    "SweepSpecError",
    "cell_fingerprint",
    "cell_key",
    "load_sweep_spec",
    "plot_error_vs_speed",
    "read_table",
    "run_sweep",
    "sweep_jobs",
    "write_table",
]

METRICS = (
    "mean_speed_mps",
    "max_speed_mps",
    "mean_abs_error_m",
    "max_error_m",
    "laps",
    "progress",
    "wall_time_s",
)
SUMMARY_COLUMNS = (
    ("scenario", "scenario", 1.0, -1),
    ("controller", "controller", 1.0, -1),
    ("speed", "v_n [m/s]", 1.0, 2),
    ("runs", "runs", 1.0, -1),
    ("completed", "completed", 1.0, -1),
    ("mean_speed_mps", "v_mean [m/s]", 1.0, 2),
    ("mean_abs_error_m", "mean |e| [cm]", 100.0, 1),
    ("max_error_m", "max e [cm]", 100.0, 1),
    ("errors", "errors", 1.0, -1),
)
TABLE_SUFFIXES = (".parquet", ".csv")


class SweepSpecError(ConfigError):
    """A sweep spec is invalid (the message names the file, the field and the value)."""


class ControllerEntry(StrictModel):
    """A controller of the grid: registry ``name``, table ``label`` (default: the name), ``params`` of the
    controller, deep scenario ``changes`` for this controller only (e.g. the ICR model it assumes)."""

    name: str
    label: str | None = None
    params: dict[str, Any] = Field(default_factory=dict)
    changes: dict[str, Any] = Field(default_factory=dict)

    @property
    def key(self) -> str:
        return self.label or self.name


class SweepSpec(StrictModel):
    """The grid of a sweep (see the module docstring for the YAML form)."""

    name: str = "sweep"
    description: str = ""
    scenarios: Annotated[list[str], Field(min_length=1)]
    controllers: Annotated[list[ControllerEntry], Field(min_length=1)]
    speeds: Annotated[list[Annotated[float, Field(gt=0, allow_inf_nan=False)]], Field(min_length=1)]
    seeds: list[Annotated[int, Field(ge=0, lt=2**63)]] = Field(default_factory=lambda: [0])
    engine: Literal["builtin", "mujoco"] | None = None
    duration_s: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None
    overrides: dict[str, Any] = Field(default_factory=dict)
    changes: dict[str, Any] = Field(default_factory=dict)
    base_dir: str | None = Field(default=None, exclude=True)

    @field_validator("controllers", mode="before")
    @classmethod
    def _names(cls, v: Any) -> Any:
        return [{"name": c} if isinstance(c, str) else c for c in v] if isinstance(v, list) else v

    @field_validator("seeds", mode="before")
    @classmethod
    def _seed_count(cls, v: Any) -> Any:
        if isinstance(v, int) and not isinstance(v, bool):
            if not 1 <= v <= MAX_SWEEP_CELLS:
                raise ValueError(f"a seed count must be in 1..MAX_SWEEP_CELLS = {MAX_SWEEP_CELLS}, got {v}")
            return list(range(v))
        return v

    @model_validator(mode="after")
    def _unique(self) -> SweepSpec:
        if self.n_cells > MAX_SWEEP_CELLS:
            raise ValueError(
                f"the grid has {self.n_cells} cells (scenarios × controllers × speeds × seeds), more than "
                f"the limit MAX_SWEEP_CELLS = {MAX_SWEEP_CELLS}"
            )
        for field_name, values in (
            ("controllers", [c.key for c in self.controllers]),
            ("scenarios", self.scenarios),
            ("speeds", self.speeds),
            ("seeds", self.seeds),
        ):
            dup = sorted(str(v) for v, n in Counter(values).items() if n > 1)
            if dup:
                raise ValueError(f"{field_name}: duplicate entries {', '.join(dup)} (labels must be unique)")
        bad = sorted(set(self.overrides) & {"controller", "speed", "seed", "engine", "duration_s"})
        if bad:
            raise ValueError(f"overrides: {', '.join(bad)} are set by the grid or the spec's own fields")
        return self

    @property
    def n_cells(self) -> int:
        return len(self.scenarios) * len(self.controllers) * len(self.speeds) * len(self.seeds)

    def scenario_ref(self, ref: str) -> str:
        """A scenario reference as a job takes it: files relative to the spec's folder."""
        from gerona.sim.library import is_builtin

        if is_builtin(ref) or self.base_dir is None or Path(ref).is_absolute():
            return ref
        p = Path(self.base_dir) / ref
        try:
            exists = p.exists()
        except (OSError, ValueError):  # not a possible file name
            exists = False
        return str(p) if exists or Path(ref).suffix in (".yaml", ".yml") else ref


def parse_sweep_spec(data: Any, *, source: str = "sweep spec", base_dir: str | None = None) -> SweepSpec:
    """Validate a mapping into a `SweepSpec`; raises SweepSpecError naming the fields and values."""
    if not isinstance(data, dict):
        raise SweepSpecError(f"{source}: a sweep spec must be a mapping, got {type(data).__name__}")
    try:
        return SweepSpec.model_validate({**data, "base_dir": base_dir})
    except ValidationError as exc:
        raise SweepSpecError(format_validation_error(exc, source, "sweep spec")) from None
    except RecursionError:
        raise SweepSpecError(f"{source}: invalid sweep spec: nested too deeply") from None


def load_sweep_spec(file: str | Path) -> SweepSpec:
    """Load and validate a sweep spec YAML file (scenario files in it are relative to it).

    Raises:
        SweepSpecError: the file is missing, a directory, empty, binary, not UTF-8, not YAML or not a
            mapping, or a field is invalid; the message starts with the file name.
    """
    p = Path(file)
    data = read_yaml_mapping(p, "sweep spec", error=SweepSpecError)
    return parse_sweep_spec(data, source=str(p), base_dir=str(p.parent.resolve()))


def cell_key(scenario: str, controller: str, speed: float, seed: int, engine: str) -> str:
    """The resume key of one cell."""
    return f"{scenario}|{controller}|{speed:g}|{seed}|{engine}"


def sweep_jobs(spec: SweepSpec) -> list[Job]:
    """One job per cell, in grid order (scenario, controller, speed, seed)."""
    from gerona.bench.jobs import _merge

    engine = spec.engine or "builtin"
    out = []
    for scn in spec.scenarios:
        ref = spec.scenario_ref(scn)
        for c in spec.controllers:
            changes = _merge(spec.changes, c.changes)
            for v in spec.speeds:
                for seed in spec.seeds:
                    overrides: dict[str, Any] = {
                        **spec.overrides,
                        "controller": c.name,
                        "speed": v,
                        "seed": seed,
                    }
                    if c.params:
                        overrides["controller_params"] = c.params
                    if spec.duration_s is not None:
                        overrides["duration_s"] = spec.duration_s
                    if spec.engine is not None:
                        overrides["engine"] = spec.engine
                    labels = {
                        "cell": cell_key(scn, c.key, v, seed, engine),
                        "scenario_ref": scn,
                        "controller": c.key,
                        "controller_name": c.name,
                        "speed": v,
                        "seed": seed,
                        "engine": engine,
                    }
                    out.append(Job(ref, overrides, labels, scenario_changes=changes))
    return out


def check_jobs(spec: SweepSpec, jobs: list[Job], *, source: str = "sweep spec") -> dict[str, str]:
    """Build the scenario and the controller of every scenario × controller pair once, before running:
    an unknown scenario, a bad override, a controller that does not fit the robot or a speed above the
    robot's limit fails here, named. Returns each cell's `cell_fingerprint` (by ``cell``)."""
    from gerona.sim.build import build_controller, build_robot, check_speed

    per_pair = len(spec.speeds) * len(spec.seeds)
    prints: dict[str, str] = {}
    for k in range(0, len(jobs), per_pair):
        job = jobs[k]
        try:
            scn = job_scenario(job)
            robot = build_robot(scn.robot)
            build_controller(scn, robot)
            for v in spec.speeds:
                check_speed(scn.model_copy(update={"speed": v}), robot)
            files = file_digests(scn)
        except GeronaError as exc:
            raise SweepSpecError(
                f"{source}: scenario {job.labels['scenario_ref']!r} × controller "
                f"{job.labels['controller']!r}: {exc}"
            ) from None
        data = scn.model_dump(mode="json")
        for j in jobs[k : k + per_pair]:
            cell = {**data, "speed": j.labels["speed"], "seed": j.labels["seed"]}
            prints[j.labels["cell"]] = cell_fingerprint(cell, files)
    return prints


# ---------------------------------------------------------------------------------- the table
def _suffix(path: Path) -> str:
    s = path.suffix.lower()
    if s not in TABLE_SUFFIXES:
        raise ConfigError(f"--out {path}: the results table must end in {' or '.join(TABLE_SUFFIXES)}")
    return s


def _columns(rows: list[dict[str, Any]]) -> list[str]:
    cols: dict[str, None] = {}
    for r in rows:
        cols.update(dict.fromkeys(r))
    return list(cols)


def _csv_value(text: str) -> Any:
    if text == "":
        return None
    if text in ("True", "False"):
        return text == "True"
    for conv in (int, float):
        try:
            return conv(text)
        except ValueError:
            pass
    return text


def write_table(rows: list[dict[str, Any]], path: str | Path) -> Path:
    """Write rows to ``path`` (``.parquet`` via pyarrow, or ``.csv``) atomically (temp file + rename)."""
    p = Path(path)
    suffix = _suffix(p)
    cols = _columns(rows)
    full = [{c: r.get(c) for c in cols} for r in rows]
    tmp = p.with_name(p.name + ".tmp")
    if suffix == ".parquet":
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            raise ConfigError(
                f"--out {p}: Parquet needs pyarrow (pip install 'gerona[scale]'); or use .csv"
            ) from None
        pq.write_table(pa.Table.from_pylist(full), tmp)
    else:
        with tmp.open("w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=cols)
            w.writeheader()
            for r in full:
                w.writerow({k: "" if v is None else v for k, v in r.items()})
    tmp.replace(p)
    return p


def read_table(path: str | Path) -> list[dict[str, Any]]:
    """The rows of a results table (``.parquet`` or ``.csv``); empty if the file does not exist.

    Raises:
        ConfigError: the file is a directory or not a readable table of that format (named).
    """
    p = Path(path)
    suffix = _suffix(p)
    if not p.exists():
        return []
    if not is_file(p):
        raise ConfigError(f"--out {p}: is not a file")
    try:
        if suffix == ".parquet":
            import pyarrow.parquet as pq

            return [dict(r) for r in pq.read_table(p).to_pylist()]
        with p.open(newline="", encoding="utf-8") as fh:
            return [
                {str(k): _csv_value(v if isinstance(v, str) else "") for k, v in r.items()}
                for r in csv.DictReader(fh)
            ]
    except ImportError:
        raise ConfigError(f"--out {p}: reading Parquet needs pyarrow (pip install 'gerona[scale]')") from None
    except Exception as exc:  # pyarrow's errors have no common base
        msg = " ".join(str(exc).split())[:200]
        raise ConfigError(f"--out {p}: not a readable {suffix[1:]} results table ({msg})") from None


def _journal(out: Path) -> Path:
    return out.with_name(out.name + ".partial.jsonl")


def _read_journal(path: Path) -> list[dict[str, Any]]:
    rows = []
    if is_file(path):
        for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
            try:
                row = json.loads(line)
            except (json.JSONDecodeError, RecursionError):
                continue  # a line cut by an interruption
            if isinstance(row, dict):
                rows.append(row)
    return rows


def _json_safe(row: dict[str, Any]) -> dict[str, Any]:
    return {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in row.items()}


# ---------------------------------------------------------------------------------- the sweep
def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    resume: bool = True,
    progress: Callable[[float], None] | None = None,
    source: str = "sweep spec",
    warn: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Run the cells of ``spec`` not yet in ``out`` and write the grid's rows to ``out``.

    Returns a JSON-ready dict: ``cells`` (grid size), ``ran``, ``skipped`` (already done with this spec),
    ``stale`` (cells whose earlier row was made with another spec: run again), ``dropped`` (rows of the
    file for cells outside the grid, left out of it), ``errors`` (cells whose run failed; retried on the
    next resume), ``wall_time_s``, ``runs_per_s`` (cells run per wall-clock second), ``out``,
    ``scheduler``, ``workers`` and ``rows`` (the summary: mean over seeds per scenario × controller ×
    speed, over the grid's cells). ``warn`` receives a line about stale and dropped rows (default: printed
    on stderr).

    Raises:
        SweepSpecError: a scenario or controller of the grid cannot be built.
        ConfigError: a bad output suffix, a missing pyarrow for Parquet, an unreachable scheduler.
    """
    out_path = Path(out)
    _suffix(out_path)
    journal = _journal(out_path)
    if not resume:
        for f in (out_path, journal):
            f.unlink(missing_ok=True)
    prints = check_jobs(spec, sweep_jobs(spec), source=source)
    jobs = [
        Job(j.scenario, j.overrides, {**j.labels, "cell_hash": prints[j.labels["cell"]]}, j.scenario_changes)
        for j in sweep_jobs(spec)
    ]
    prev = _previous_rows(read_table(out_path) + _read_journal(journal), prints)
    if prev.stale or prev.dropped:
        (warn or (lambda m: print(f"warning: {m}", file=sys.stderr)))(prev.warning(out_path))
    done_rows = prev.done
    finished = {k for k, r in done_rows.items() if r.get("status") != RunStatus.ERROR}
    todo = [j for j in jobs if j.labels["cell"] not in finished]
    wall0 = time.perf_counter()
    with journal.open("a") as fh:

        def record(_: int, row: dict[str, Any]) -> None:
            fh.write(json.dumps(_json_safe(row)) + "\n")
            fh.flush()
            done_rows[str(row["cell"])] = row

        run_jobs(
            todo,
            workers=workers,
            scheduler=scheduler,
            progress=progress,
            on_result=record,
            record_errors=True,
        )
    wall = time.perf_counter() - wall0
    rows = [done_rows[j.labels["cell"]] for j in jobs if j.labels["cell"] in done_rows]  # grid order
    write_table(rows, out_path)
    journal.unlink(missing_ok=True)
    failed = [r for r in rows if r.get("status") == RunStatus.ERROR]
    return {
        "spec": spec.name,
        "out": str(out_path),
        "scheduler": scheduler or "processes",
        "workers": workers,
        "cells": len(jobs),
        "ran": len(todo),
        "skipped": len(jobs) - len(todo),
        "stale": len(prev.stale),
        "dropped": prev.dropped,
        "errors": len(failed),
        "error_reasons": sorted({str(r.get("reason")) for r in failed})[:5],
        "wall_time_s": wall,
        "runs_per_s": len(todo) / wall if todo and wall > 0 else None,
        "rows": summarize(rows),
    }


@dataclass
class _Previous:
    """The rows an earlier run of the sweep left (its table and journal): the latest row of each cell made
    with this spec (``done``), the cells whose rows were made with another (``stale``) and the number of
    rows of cells outside the grid (``dropped``)."""

    done: dict[str, dict[str, Any]]
    stale: set[str]
    dropped: int

    def warning(self, out_path: Path) -> str:
        stale, dropped = self.stale, self.dropped
        return f"{out_path}: " + ", ".join(
            part
            for part in (
                f"{len(stale)} cell(s) had rows made with another spec or gerona version: run again"
                if stale
                else "",
                f"{dropped} row(s) of cells not in this spec: left out of the table" if dropped else "",
            )
            if part
        )


def _previous_rows(previous: list[dict[str, Any]], prints: dict[str, str]) -> _Previous:
    """Sort the earlier rows by the cells' hashes ``prints`` (cell → `cell_hash`)."""
    done_rows: dict[str, dict[str, Any]] = {}
    stale: set[str] = set()
    dropped = 0
    for r in previous:
        cell = None if r.get("cell") is None else str(r["cell"])
        if cell not in prints:
            dropped += cell is not None
        elif r.get("cell_hash") == prints[cell]:
            done_rows[cell] = r  # the latest row of a cell wins
        else:
            stale.add(cell)
    stale -= set(done_rows)
    return _Previous(done_rows, stale, dropped)


def summarize(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Mean over seeds per scenario × controller × speed (error rows counted apart, not averaged)."""
    ok = [r for r in rows if r.get("status") != RunStatus.ERROR]
    table = aggregate(ok, ("scenario", "controller", "speed"), METRICS)
    errors: dict[tuple[Any, ...], int] = {}
    for r in rows:
        if r.get("status") == RunStatus.ERROR:
            key = (r.get("scenario"), r.get("controller"), r.get("speed"))
            errors[key] = errors.get(key, 0) + 1
    for t in table:
        t["errors"] = errors.pop((t["scenario"], t["controller"], t["speed"]), 0)
    for (scn, ctrl, v), n in errors.items():
        table.append(
            {"scenario": scn, "controller": ctrl, "speed": v, "runs": 0, "completed": 0, "errors": n}
        )
    return table


def plot_error_vs_speed(
    rows: list[dict[str, Any]],
    out_dir: str | Path,
    *,
    group: str = "controller",
    panel: str = "scenario",
    prefix: str = "sweep",
    xlabel: str = "commanded speed v_n [m/s]",
) -> list[Path]:
    """Mean |e| (solid) and max e (dashed) against commanded speed, one line pair per ``group`` value,
    one figure per ``panel`` value (thesis Figs. 4.10, 4.19). Returns the PNG files."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = []
    for name in dict.fromkeys(r[panel] for r in rows):
        fig, ax = plt.subplots(figsize=(7, 4))
        for g in dict.fromkeys(r[group] for r in rows if r[panel] == name):
            pts = sorted(
                (
                    r
                    for r in rows
                    if r[panel] == name and r[group] == g and r.get("mean_abs_error_m") is not None
                ),
                key=lambda r: r["speed"],
            )
            if not pts:
                continue
            v = [r["speed"] for r in pts]
            line = ax.plot(v, [100 * r["mean_abs_error_m"] for r in pts], "o-", label=f"{g} mean |e|")[0]
            ax.plot(
                v,
                [100 * r["max_error_m"] for r in pts],
                "s--",
                color=line.get_color(),
                alpha=0.6,
                label=f"{g} max e",
            )
        ax.set_xlabel(xlabel)
        ax.set_ylabel("lateral error [cm]")
        ax.set_yscale("log")
        ax.set_title(f"{name}: error vs speed", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
        safe = "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in str(name))
        f = out / f"{prefix}_{safe}.png"
        fig.savefig(f, dpi=120, bbox_inches="tight")
        plt.close(fig)
        files.append(f)
    return files
