"""``gerona bench …``: the thesis's experiments re-run in the simulator, as tables (and plots)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from gerona.cli.common import lazy_progress, out_console, print_json, user_errors

bench_app = typer.Typer(no_args_is_help=True, help="Re-run the thesis's experiments in simulation.")

JsonOpt = Annotated[bool, typer.Option("--json", help="Print exactly one JSON object (rows under 'rows').")]
WorkersOpt = Annotated[int | None, typer.Option(help="Parallel processes (default: all cores).")]
SchedulerOpt = Annotated[
    str | None,
    typer.Option(
        help="'local' for a Dask LocalCluster, or a Dask scheduler address (default: local processes)."
    ),
]


@bench_app.command("generic")
def generic(
    seeds: Annotated[int, typer.Option(min=1, help="Seeded runs per cell.")] = 5,
    workers: WorkersOpt = None,
    scheduler: SchedulerOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """Thesis Tables 3.1–3.3: orthexp with the speed law vs the original constant-speed approach (U-curve)."""
    from gerona.bench import generic as g
    from gerona.bench.jobs import default_scheduler
    from gerona.bench.tables import render

    with (
        user_errors(),
        default_scheduler(scheduler),
        lazy_progress("bench generic", enabled=not as_json) as progress,
    ):
        res = g.run(seeds=seeds, workers=workers, progress=progress)
    if as_json:
        print_json({k: v for k, v in res.items() if k != "runs"})
        return
    out_console.print(
        render(
            "Tables 3.1–3.3 in simulation: old (constant speed) vs proposed (eq. 3.10)",
            res["rows"],
            g.COLUMNS,
        )
    )


@bench_app.command("skid-steer")
def skid_steer(
    seeds: Annotated[int, typer.Option(min=1, help="Seeded runs per cell.")] = 1,
    workers: WorkersOpt = None,
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Write the error-vs-speed figures here.")
    ] = None,
    quick: Annotated[bool, typer.Option(help="Fewer speeds (for a smoke test).")] = False,
    scheduler: SchedulerOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """Thesis §4.9: HBZ vs SLP vs PBR over commanded speeds (Summit XL, RMP 440), Tables 4.1 and 4.2."""
    from gerona.bench import skid_steer as sk
    from gerona.bench.jobs import default_scheduler
    from gerona.bench.tables import render

    with (
        user_errors(),
        default_scheduler(scheduler),
        lazy_progress("bench skid-steer", enabled=not as_json) as progress,
    ):
        res = sk.run(seeds=seeds, workers=workers, progress=progress, quick=quick)
        plots = sk.plot(res, plot) if plot is not None else []
    res["plots"] = [str(p) for p in plots]
    if as_json:
        print_json({k: v for k, v in res.items() if k != "runs"})
        return
    for title, key, cols in sk.TABLES:
        out_console.print(render(title, res[key], cols))
    for p in plots:
        out_console.print(f"wrote {p}")


@bench_app.command("physics")
def physics(
    seeds: Annotated[int, typer.Option(min=1, help="Seeded runs per cell.")] = 1,
    workers: WorkersOpt = None,
    scheduler: SchedulerOpt = None,
    plot: Annotated[
        Path | None, typer.Option("--plot", help="Write the error-vs-speed figures here.")
    ] = None,
    quick: Annotated[bool, typer.Option(help="Three speeds, one lap (for a smoke test).")] = False,
    field: Annotated[bool, typer.Option(help="Also the 160 m grass field path.")] = False,
    as_json: JsonOpt = False,
) -> None:
    """Thesis §4.3.1 + §4.9 on MuJoCo: HBZ (identified / differential ICR) vs SLP vs PBR over speeds.

    Identifies the Summit XL's ICR set from an excitation run in MuJoCo, follows the vinyl lemniscate with
    the four algorithms at commanded speeds up to the robot's limit, and compares the ranking with the
    built-in simulator's."""
    from gerona.bench import physics as ph
    from gerona.bench.tables import render

    with user_errors(), lazy_progress("bench physics", enabled=not as_json) as progress:
        res = ph.run(
            seeds=seeds, workers=workers, scheduler=scheduler, progress=progress, quick=quick, field=field
        )
        plots = ph.plot(res, plot) if plot is not None else []
    res["plots"] = [str(p) for p in plots]
    if as_json:
        print_json({k: v for k, v in res.items() if k != "runs"})
        return
    for title, key, cols in ph.TABLES:
        out_console.print(render(title, res[key], cols))
    for scn, same in res["same_ranking"].items():
        verdict = "the same as" if same else "different from"
        out_console.print(f"{scn}: MuJoCo's ranking is {verdict} the built-in simulator's", highlight=False)
    for p in plots:
        out_console.print(f"wrote {p}")


@bench_app.command("follow")
def follow_bench(
    seeds: Annotated[int, typer.Option(min=1, help="Seeded runs per scenario and method.")] = 3,
    long_seeds: Annotated[
        int, typer.Option(min=0, help="Seeded runs of the 1.8 km jogger_long_run (0 = leave it out).")
    ] = 1,
    workers: WorkersOpt = None,
    as_json: JsonOpt = False,
) -> None:
    """Thesis §5.7.2: HBZ-TT (global + local planner) vs OFC, PFM-TT and DWA-TT on the jogger scenarios."""
    from gerona.bench import follow as fb
    from gerona.bench.tables import render

    scenarios = fb.SCENARIOS if long_seeds else tuple(s for s in fb.SCENARIOS if s != "jogger_long_run")
    with user_errors(), lazy_progress("bench follow", enabled=not as_json) as progress:
        res = fb.run(
            seeds=seeds,
            long_seeds=long_seeds or None,
            scenarios=scenarios,
            workers=workers,
            progress=progress,
        )
    if as_json:
        print_json({k: v for k, v in res.items() if k != "runs"})
        return
    out_console.print(
        render("person following (§5.7.2 in simulation), mean over seeds", res["rows"], fb.COLUMNS)
    )


@bench_app.command("avoidance")
def avoidance(
    seeds: Annotated[int, typer.Option(min=1, help="Random obstacle fields per method.")] = 20,
    workers: WorkersOpt = None,
    plot: Annotated[Path | None, typer.Option("--plot", help="Write the Fig. 5.10-like figure here.")] = None,
    as_json: JsonOpt = False,
) -> None:
    """Thesis §5.7.1: local planner + HBZ vs DWA vs potential field, the oval with boxes and random fields."""
    from gerona.bench import avoidance as av
    from gerona.bench.tables import render

    with user_errors(), lazy_progress("bench avoidance", enabled=not as_json) as progress:
        res = av.run(seeds=seeds, workers=workers, progress=progress)
        res["plots"] = [str(p) for p in av.plot(plot)] if plot is not None else []
    if as_json:
        print_json({k: v for k, v in res.items() if k != "runs"})
        return
    out_console.print(
        render(
            "§5.7.1 in simulation: the 99.15 m oval ×3 with three boxes (v_n per method: column v_n)",
            res["rows"],
            av.OVAL_COLUMNS,
        )
    )
    out_console.print(
        render(
            f"{seeds} seeded random obstacle fields (40 m path, 6 boxes; v_n per method)",
            res["fields"],
            av.FIELD_COLUMNS,
        )
    )


def register(app: typer.Typer) -> None:
    app.add_typer(bench_app, name="bench")
