"""The Markdown and the PNG figures of ``gerona report`` (`gerona.bench.report` computes what they show).

`write` puts the Markdown at ``md_path`` and the figures in the directory ``<md_path stem>/`` next to it;
every file is written to a temporary name and renamed, so an interrupted report leaves no partial file.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from gerona.bench.fidelity import TABLE_4_1, VEHICLES
from gerona.bench.report_catalog import QUANTITIES
from gerona.sim.vehicle_model import DEFAULT_EFFECTS

_CONFIGS = ("HBZ", "SLP", "PBR")
_SENS_CONFIGS = ("HBZ", "SLP", "PBR", "SLP (gerona)", "PBR (gerona)")


def _fmt(value: Any, key: str, unit: str | None = None) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    if isinstance(value, list | tuple):  # a bound ("<"/">", value)
        return f"{value[0]} {_fmt(value[1], key)}"
    scale = QUANTITIES[key][2] if key in QUANTITIES else 1.0
    v = float(value) * scale
    if key in ("mean_abs_error_m", "max_error_m", "mean_error_m", "std_error_m"):
        return f"{v:.1f}"
    if key == "laps" or key == "collisions":
        return f"{v:.2f}" if v != round(v) else f"{v:.0f}"
    if key.endswith("_pct"):
        return f"{v:.0f}"
    return f"{v:.2f}"


def _unit(row: dict[str, Any]) -> str:
    if row["quantity"].endswith("_pct"):
        return "%"
    if row["quantity"] in ("mean_error_m", "std_error_m"):
        return "cm"
    if row["quantity"] == "distance_m":
        return "m"
    return row["unit"]


def _dev(row: dict[str, Any]) -> str:
    if row.get("bound_met") is not None:
        return "bound met" if row["bound_met"] else "**bound not met**"
    d = row.get("deviation_pct")
    return "—" if d is None else f"{d:+.0f} %"


def _table(rows: Iterable[dict[str, Any]], extra: bool = True) -> list[str]:
    lines = [
        "| experiment | v_n [m/s] | quantity | thesis | gerona | deviation | reason |",
        "|---|---|---|---|---|---|---|",
    ]
    last = None
    for r in rows:
        unit = _unit(r)
        reason = r.get("reason", "")
        if last is not None and last[0] == r["experiment"] and last[1] == reason:
            reason = "″" if reason else ""  # as above
        last = (r["experiment"], r.get("reason", ""))
        q = f"{r['label']} [{unit}]" if unit else r["label"]
        vn = f"{r['v_n']:.2f}" if extra and r.get("v_n") is not None else "—"
        status = ""
        if r.get("lost"):
            status = f" ({r['lost']} of {r['runs']} lost the path)"
        elif r.get("completed") is not None and r.get("runs") and r["completed"] < r["runs"]:
            status = f" ({r['runs'] - r['completed']} of {r['runs']} did not finish)"
        lines.append(
            f"| {r['title']}{status} | {vn} | {q} | {_fmt(r['thesis'], r['quantity'])} | "
            f"{_fmt(r['ours'], r['quantity'])} | {_dev(r)} | {reason} |"
        )
    return lines


def _sensitivity_table(sens: list[dict[str, Any]]) -> list[str]:
    head = (
        "| vehicle model | "
        + " | ".join(f"{c}: v̄ [m/s] / mean e [cm] / max e [cm]" for c in _SENS_CONFIGS)
        + " |"
    )
    lines = [head, "|---|" + "---|" * len(_SENS_CONFIGS)]
    thesis = " | ".join(
        f"{t[0]:.2f} / {100 * t[2]:.0f} / {100 * t[3]:.0f}"
        for t in (TABLE_4_1[c.split(" (")[0]] for c in _SENS_CONFIGS)
    )
    lines.append(f"| **thesis (Table 4.1)** | {thesis} |")
    for v in VEHICLES:
        cells = []
        for c in _SENS_CONFIGS:
            r = next((x for x in sens if x["vehicle"] == v and x["config"] == c), None)
            if r is None:
                cells.append("—")
                continue
            lost = "" if r["completed"] == r["runs"] else f" ({r['runs'] - r['completed']} unfinished)"
            v_mean, e_mean, e_max = r["mean_speed_mps"], 100 * r["mean_abs_error_m"], 100 * r["max_error_m"]
            cells.append(f"{v_mean:.2f} / {e_mean:.1f} / {e_max:.0f}{lost}")
        lines.append(f"| {v} | " + " | ".join(cells) + " |")
    return lines


def _atomic_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def _savefig(fig: Any, path: Path) -> Path:
    tmp = path.with_name(path.stem + ".tmp.png")
    fig.savefig(tmp, dpi=110, bbox_inches="tight")
    os.replace(tmp, path)
    return path


def figures(result: dict[str, Any], out_dir: Path) -> list[Path]:
    """The report's figures: sensitivity bars, error against speed on grass (Fig. 4.10), the RMP 440's
    speed profiles at v_n 3.5 and 6 m/s (Fig. 4.26 g, h)."""
    import matplotlib

    matplotlib.use("Agg")
    out_dir.mkdir(parents=True, exist_ok=True)
    files = [_sensitivity_figure(result["sensitivity"], out_dir)]
    if result["sweep"]:
        files.append(_sweep_figure(result["sweep"], out_dir))
    files.append(_uneven_speed_figure(out_dir))
    return files


def _sensitivity_figure(sens: list[dict[str, Any]], out_dir: Path) -> Path:
    """Mean and max error per vehicle model and configuration on the grass field, against Table 4.1."""
    import matplotlib.pyplot as plt
    import numpy as np

    vehicles = [v for v in VEHICLES if any(r["vehicle"] == v for r in sens)]
    fig, axes = plt.subplots(1, 3, figsize=(13, 4), sharey=False)
    for ax, c in zip(axes, _CONFIGS, strict=True):
        mean = [
            next((100 * r["mean_abs_error_m"] for r in sens if r["vehicle"] == v and r["config"] == c), 0)
            for v in vehicles
        ]
        mx = [
            next((100 * r["max_error_m"] for r in sens if r["vehicle"] == v and r["config"] == c), 0)
            for v in vehicles
        ]
        x = np.arange(len(vehicles))
        ax.bar(x - 0.2, mean, 0.4, label="mean error")
        ax.bar(x + 0.2, mx, 0.4, label="max error")
        t = TABLE_4_1[c]
        ax.axhline(100 * t[2], color="tab:blue", ls="--", lw=0.8, label="thesis mean")
        ax.axhline(100 * t[3], color="tab:orange", ls="--", lw=0.8, label="thesis max")
        ax.set_xticks(x, [v.split(" (")[0] for v in vehicles], rotation=40, ha="right", fontsize=7)
        ax.set_title(f"{c} on the grass field (Table 4.1)", fontsize=9)
        ax.set_ylabel("lateral error [cm]")
        ax.grid(True, axis="y", alpha=0.3)
    axes[0].legend(fontsize=7)
    path = _savefig(fig, out_dir / "sensitivity.png")
    plt.close(fig)
    return path


def _sweep_figure(sweep: list[dict[str, Any]], out_dir: Path) -> Path:
    """Error against mean speed on the grass field per configuration (Fig. 4.10), Table 4.1 marked."""
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    for c, colour in zip(_CONFIGS, ("tab:green", "tab:blue", "tab:red"), strict=True):
        pts = sorted((r for r in sweep if r["config"] == c), key=lambda r: r["speed"])
        if not pts:
            continue
        v = [r["mean_speed_mps"] for r in pts]
        ax.plot(v, [100 * r["mean_abs_error_m"] for r in pts], "o-", color=colour, label=f"{c} mean")
        ax.plot(v, [100 * r["max_error_m"] for r in pts], "s--", color=colour, alpha=0.5, label=f"{c} max")
        t = TABLE_4_1[c]
        ax.plot([t[0]], [100 * t[2]], "*", ms=12, color=colour, mec="k", label=f"{c} thesis mean")
        ax.plot([t[0]], [100 * t[3]], "P", ms=10, color=colour, mec="k", label=f"{c} thesis max")
    ax.set_yscale("log")
    ax.set_xlabel("mean speed [m/s]")
    ax.set_ylabel("lateral error [cm]")
    ax.set_title("grass field: error against speed (thesis Fig. 4.10), markers: Table 4.1", fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6, ncol=3)
    path = _savefig(fig, out_dir / "grass_error_vs_speed.png")
    plt.close(fig)
    return path


def _uneven_speed_figure(out_dir: Path) -> Path:
    """The RMP 440's speed on the uneven lemniscate at v_n 3.5 and 6 m/s (HBZ; Fig. 4.26 g, h)."""
    import matplotlib.pyplot as plt
    import numpy as np

    from gerona.bench.fidelity import config
    from gerona.sim.runner import resolve_scenario, simulate

    fig, ax = plt.subplots(figsize=(8, 3.5))
    for v_n, colour in ((3.5, "tab:blue"), (6.0, "tab:red")):
        scn = resolve_scenario("rmp440_uneven_lemniscate")
        scn = scn.with_overrides(controller=config("HBZ"), speed=v_n, seed=0)
        tr = simulate(scn).trajectory
        m = float(np.mean(tr["speed"]))
        ax.plot(tr["t"], tr["speed"], lw=0.7, color=colour, label=f"v_n = {v_n:g} m/s: mean {m:.2f} m/s")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("speed [m/s]")
    ax.set_title(
        "RMP 440, uneven lemniscate, HBZ (thesis Fig. 4.26 g, h: means 3.12 and 3.19 m/s)", fontsize=9
    )
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    path = _savefig(fig, out_dir / "rmp440_uneven_speed.png")
    plt.close(fig)
    return path


_INTRO = """Generated by `gerona report{quick}` ({seeds} seed(s) per set-up; wall time {wall:.0f} s, CPU time
{cpu:.0f} s). Every figure is measured in the built-in simulator with its default vehicle model
(`{effects}`, see `docs/vehicle-model.md`). "gerona" is the mean over the seeds; a max error is the mean of
each seed's maximum. The controllers run as the thesis ran them (`gerona.bench.fidelity`): HBZ with the
thesis's parameters and (4.33) alone; SLP and PBR with the original framework's defaults (yaw-rate clamp
0.8 rad/s, the launch file's speed-law gains, PBR's original law), and beside them gerona's own SLP and PBR.
Where the thesis gives a mean speed but not the commanded one, the row's v_n was chosen (its title says so).
"""


def _differences(rows: list[dict[str, Any]]) -> list[str]:
    """Per experiment of the thesis's own configurations, the quantities that miss a bound or differ by
    more than 25 %, with the reasons."""
    out = ["## Where we still differ from the thesis", ""]
    groups: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        if "gerona" in r.get("config", "") or "gerona" in r["title"]:
            continue
        d = r.get("deviation_pct")
        if r.get("bound_met") is False or (d is not None and abs(d) > 25.0):
            groups.setdefault(f"{r['section']}: {r['title']}", []).append(r)
    for name, rs in groups.items():
        parts = ", ".join(
            f"{r['label']} {_fmt(r['thesis'], r['quantity'])} → {_fmt(r['ours'], r['quantity'])} {_unit(r)}"
            for r in rs
        )
        why = "; ".join(dict.fromkeys(r.get("reason") or "not explained" for r in rs))
        out.append(f"- **{name}**: {parts}. {why}.")
    return [*out, ""]


def markdown(result: dict[str, Any], figure_dir: str | None) -> str:
    rows = result["rows"]
    out = [
        "# The thesis's experiments (chapters 3–5) in gerona",
        "",
        _INTRO.format(
            quick=" --quick" if result["quick"] else "",
            seeds=result["seeds"],
            wall=result["wall_time_s"],
            cpu=result["cpu_time_s"],
            effects=" + ".join(DEFAULT_EFFECTS),
        ),
        "## The criteria",
        "",
        "| criterion | measured | met |",
        "|---|---|---|",
    ]
    for c in result["checks"]:
        val = f"{c['value']:.3g}" + (f" / {c['value2']:.3g}" if "value2" in c else "")
        out.append(f"| {c['check']} | {val} | {'yes' if c['passed'] else '**no**'} |")
    sections: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        sections.setdefault(r["section"], []).append(r)
    out += ["", "## Chapter 4: high-speed path following of skid-steered robots", ""]
    for name, rs in sections.items():
        if name.startswith(("Table 4", "§4")) and not name.startswith("MuJoCo"):
            out += [f"### {name}", "", *_table(rs), ""]
    out += [
        "### Sensitivity of Table 4.1 to the vehicle model",
        "",
        "The three controllers of Table 4.1 on the grass field at the thesis's commanded speeds (HBZ 2.5, "
        "SLP and PBR 2.0 m/s) under each vehicle model: the old kinematic model, each effect alone, the "
        "default and all effects.",
        "",
        *_sensitivity_table(result["sensitivity"]),
        "",
    ]
    mj = [r for r in rows if r["section"].startswith("MuJoCo")]
    if mj:
        out += [
            "### The cross-check on MuJoCo physics",
            "",
            "Table 4.1 on MuJoCo's Coulomb-friction tyres (the same base driver and terrain roughness; the "
            "ICR shift and the friction limit are MuJoCo's own contact physics).",
            "",
            *_table(mj),
            "",
        ]
    out += [
        "## Chapter 3: the generic approach (Tables 3.1–3.3)",
        "",
        "The U-curve, its planted obstacle and the speed law's gains are reconstructions (the thesis gives "
        "the figures, not the numbers), so absolute errors and speeds differ; what the tables compare is "
        "the old approach against the proposed one. At equal v_n the proposed approach is also a slower "
        "robot; the *matched mean speed* rows run the old approach at the thesis's speed ratio.",
        "",
    ]
    for name, rs in sections.items():
        if name.startswith("Table 3"):
            out += [f"### {name}", "", *_table(rs, extra=False), ""]
    if any(n.startswith("§5") for n in sections):
        out += ["## Chapter 5: obstacle avoidance and person following", ""]
        for name, rs in sections.items():
            if name.startswith("§5"):
                out += [f"### {name}", "", *_table(rs, extra=False), ""]
    out += _differences(rows)
    if figure_dir is not None:
        out += ["## Figures", ""]
        for f in result.get("figures", []):
            out.append(f"![{Path(f).stem}]({figure_dir}/{Path(f).name})")
            out.append("")
    if result.get("errors"):
        out += ["## Runs that failed", ""]
        for e in result["errors"]:
            out.append(f"- {e.get('scenario')}: {e.get('reason')}")
    return "\n".join(out) + "\n"


def write(result: dict[str, Any], md_path: str | Path, *, with_figures: bool = True) -> list[Path]:
    """Write the report (Markdown at ``md_path``, figures in ``<stem>/``); returns the files written."""
    md = Path(md_path)
    md.parent.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    fig_dir = md.parent / md.stem
    if with_figures:
        files = figures(result, fig_dir)
        result["figures"] = [str(f) for f in files]
    _atomic_bytes(md, markdown(result, md.stem if with_figures else None).encode())
    return [md, *files]
