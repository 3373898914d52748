"""``gerona follow SCENARIO``: person following in the simulator (thesis §5.2, Fig. 5.2).

Registered by ``follow.register(app)``. ``--json`` prints exactly one JSON object: the run's figures
(`gerona.sim.follow` module doc) plus ``plots``. Exit status 0 for a run without collision, 1 when the robot
collided, 2 for bad input.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from gerona.cli.common import lazy_progress, out_console, print_json, user_errors

JsonOpt = Annotated[bool, typer.Option("--json", help="Print exactly one JSON object on stdout.")]

_ROWS = (
    ("status", "status", "", None),
    ("controller", "controller", "", None),
    ("local_planner", "local planner", "", None),
    ("duration_s", "duration (simulated)", " s", 1),
    ("distance_m", "distance driven", " m", 1),
    ("target_distance_m", "person's distance", " m", 1),
    ("mean_speed_mps", "mean speed (robot / person)", " m/s", 2),
    ("desired_distance_m", "desired gap", " m", 2),
    ("mean_abs_gap_error_m", "gap error mean / max", " m", 2),
    ("min_gap_m", "closest to the person", " m", 2),
    ("collisions", "collisions", "", None),
    ("min_clearance_m", "min clearance (not the person)", " m", 2),
    ("time_lost_s", "time with the person lost", " s", 1),
    ("detection_rate", "detection rate", "", 2),
    ("wall_time_s", "wall time", " s", 1),
)


def _fmt(v: Any, unit: str, nd: int | None) -> str:
    if isinstance(v, float) and nd is not None:
        return f"{v:.{nd}f}{unit}"
    return f"{v}{unit}"


def print_summary(s: dict[str, Any]) -> None:
    from rich.table import Table

    t = Table(title=f"person following: {s['scenario']}", show_header=False)
    for key, label, unit, nd in _ROWS:
        v = s.get(key)
        if key == "mean_speed_mps":
            text = f"{s['mean_speed_mps']:.2f} / {s['target_mean_speed_mps']:.2f} m/s"
        elif key == "mean_abs_gap_error_m":
            text = f"{_fmt(s['mean_abs_gap_error_m'], '', 2)} / {_fmt(s['max_abs_gap_error_m'], ' m', 2)}"
        else:
            text = _fmt(v, unit, nd)
        t.add_row(label, text)
    out_console.print(t)
    for p in s.get("plots", []):
        out_console.print(f"wrote {p}")


def register(app: typer.Typer) -> None:
    @app.command()
    def follow(
        scenario: Annotated[
            str,
            typer.Argument(help="A built-in scenario (jogger_park_loop, ...) or a YAML file with target:."),
        ],
        controller: Annotated[
            str | None, typer.Option(help="Target-tracking controller (kinematic_hbz_tt, ofc, ...).")
        ] = None,
        speed: Annotated[float | None, typer.Option(help="Top following speed v_n in m/s.")] = None,
        seed: Annotated[int | None, typer.Option(help="Random seed (same seed, same result).")] = None,
        duration: Annotated[float | None, typer.Option(help="Simulated time limit in s.")] = None,
        local_planner: Annotated[
            bool | None,
            typer.Option(
                "--local-planner/--no-local-planner",
                help="Keep or drop the scenario's local planner (default: kept for HBZ-TT only).",
            ),
        ] = None,
        as_json: JsonOpt = False,
        record: Annotated[
            Path | None, typer.Option("--record", help="Write an MCAP run log (Foxglove; `gerona plot`).")
        ] = None,
        plot: Annotated[
            Path | None, typer.Option("--plot", help="Write the figure (PNG) into this folder.")
        ] = None,
    ) -> None:
        """Follow a simulated person: tracking, replanning, local planning, a target-tracking controller."""
        from gerona.sim.follow import follow as run_follow

        with user_errors():
            with lazy_progress("following", enabled=not as_json) as progress:
                run = run_follow(
                    scenario,
                    controller=controller,
                    seed=seed,
                    duration_s=duration,
                    speed=speed,
                    local_planner=local_planner,
                    progress=progress,
                    record=record,
                )
            plots: list[str] = []
            if plot is not None:
                from gerona.viz.follow_plot import plot_follow

                plots.append(str(plot_follow(run, plot / f"{run.scenario.name}_follow.png")))
        summary = {**run.summary, "plots": plots}
        if as_json:
            print_json(summary)
        else:
            print_summary(summary)
        if summary["collisions"]:
            raise typer.Exit(1)
