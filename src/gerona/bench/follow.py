"""``gerona bench follow``: person following (thesis §5.7.2) in simulation — the built-in jogger scenarios,
seeded, several runs each, for HBZ-TT (with the global and local planners, the thesis's system of
Fig. 5.2), OFC, the potential field and the DWA in target mode (reactive: they follow the global path to
the person without the local planner). Every method runs with the same detector, tracker, lidar, global
replanning, obstacle factor (5.2), brake-or-pass rule for tracked pedestrians (`gerona.safety.crossing`)
and last-line collision avoider; giving way (`gerona.following.give_way`) and the occlusion-aware speed limit
(`gerona.safety.occlusion`) are opt-in (``following: {occlusion: {enabled: true}}`` in a scenario) and off
here (docs/vehicle-model.md says what they cost).

Figures per run: `gerona.sim.follow` module doc; the table averages them over the seeds (collisions
summed; "ran to the end" counts the runs not ended by a collision — the figures of a run that ended early
cover only its first seconds).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from gerona.bench.jobs import Job, job_scenario, run_jobs
from gerona.bench.tables import aggregate
from gerona.core import RunStatus

#: method → (controller, its parameters); each controller declares whether it follows the local planner's
#: paths (`Controller.uses_local_planner`: HBZ-TT does, the reactive methods follow the global path). As in
#: `gerona bench avoidance`, the reactive methods command the Summit XL through its ICR model
#: (``velocity_from_icr``: its base otherwise turns at ≈ 0.48 of the commanded rate), and OFC and the DWA get
#: the robot's turn and braking abilities (ω ≤ 1.5 rad/s, DWA braking 3 m/s²). With the original settings
#: (0.5 rad/s, 0.5 m/s², plain (v, ω)) all three lose the jogger at the first corners of the park loop
#: (measured: time lost 44–118 s of 160).
METHODS: dict[str, tuple[str, dict[str, Any]]] = {
    "HBZ-TT": ("kinematic_hbz_tt", {}),
    "OFC": ("ofc", {"max_angular_velocity": 1.5, "velocity_from_icr": True}),
    "PFM-TT": ("potential_field_tt", {"velocity_from_icr": True}),
    "DWA-TT": ("dynamic_window_tt", {"max_ang_vel": 1.5, "lin_dec": 3.0, "velocity_from_icr": True}),
}
SCENARIOS = ("jogger_park_loop", "jogger_park_pedestrians", "jogger_long_run")
METRICS = (
    "mean_abs_gap_error_m",
    "max_abs_gap_error_m",
    "mean_speed_mps",
    "target_mean_speed_mps",
    "min_clearance_m",
    "min_gap_m",
    "time_lost_s",
    "distance_m",
)
COLUMNS = (
    ("scenario", "scenario", 1.0, -1),
    ("method", "method", 1.0, -1),
    ("runs", "runs", 1.0, -1),
    ("completed", "ran to the end", 1.0, -1),
    ("mean_abs_gap_error_m", "mean |gap err| [m]", 1.0, 2),
    ("max_abs_gap_error_m", "max |gap err| [m]", 1.0, 2),
    ("mean_speed_mps", "mean speed [m/s]", 1.0, 2),
    ("target_mean_speed_mps", "person [m/s]", 1.0, 2),
    ("collisions", "collisions", 1.0, -1),
    ("min_clearance_m", "min clearance [m]", 1.0, 2),
    ("min_gap_m", "min gap [m]", 1.0, 2),
    ("time_lost_s", "lost [s]", 1.0, 1),
)


def run_follow_job(job: Job) -> dict[str, Any]:
    """One person-following run: its labels plus the run's figures (a plain, picklable dict)."""
    from gerona.sim.follow import follow

    method = job.labels["method"]
    ctrl, params = METHODS[method]
    scn = job_scenario(job).with_overrides(controller=ctrl, controller_params=params)
    run = follow(scn)
    row = dict(job.labels)
    row.update({k: v for k, v in run.summary.items() if not isinstance(v, dict)})
    row["completed"] = run.summary["status"] == RunStatus.COMPLETED
    return row


#: ``--quick``: one seed per scenario and method, each run cut to this simulated time (s).
QUICK_DURATION_S = 30.0


def jobs(
    *,
    seeds: int,
    scenarios: tuple[str, ...] = SCENARIOS,
    long_seeds: int | None = None,
    duration_s: float | None = None,
) -> list[Job]:
    """The runs: scenario × method × seed (``long_seeds`` of ``jogger_long_run``); ``duration_s`` cuts
    every run to that simulated time."""
    out = []
    extra = {"duration_s": duration_s} if duration_s is not None else {}
    for scenario in scenarios:
        n = seeds if scenario != "jogger_long_run" or long_seeds is None else long_seeds
        for method in METHODS:
            for seed in range(n):
                out.append(
                    Job(
                        scenario,
                        {"seed": seed, **extra},
                        {"scenario": scenario, "method": method, "seed": seed},
                    )
                )
    return out


def plan(
    *, seeds: int = 3, long_seeds: int | None = 1, scenarios: tuple[str, ...] = SCENARIOS, quick: bool = False
) -> list[Job]:
    """The jobs of `run` with these settings (``quick``: one seed each, :data:`QUICK_DURATION_S` runs)."""
    if quick:
        long = 1 if long_seeds else None
        return jobs(seeds=1, scenarios=scenarios, long_seeds=long, duration_s=QUICK_DURATION_S)
    return jobs(seeds=seeds, scenarios=scenarios, long_seeds=long_seeds)


def run(
    *,
    seeds: int = 3,
    long_seeds: int | None = 1,
    scenarios: tuple[str, ...] = SCENARIOS,
    workers: int | None = None,
    progress: Callable[[float], None] | None = None,
    scheduler: str | None = None,
    quick: bool = False,
) -> dict[str, Any]:
    """Run the benchmark; ``rows``: the table (mean over seeds per scenario and method), ``runs``: every
    run. ``quick``: one seed per scenario and method, every run cut to :data:`QUICK_DURATION_S`, the same
    table."""
    todo = plan(seeds=seeds, long_seeds=long_seeds, scenarios=scenarios, quick=quick)
    runs = run_jobs(todo, workers=workers, progress=progress, scheduler=scheduler, fn=run_follow_job)
    rows = aggregate(runs, ("scenario", "method"), METRICS)
    if quick:
        seeds, long_seeds = 1, 1 if long_seeds else None
    return {
        "benchmark": "follow",
        "seeds": seeds,
        "long_seeds": long_seeds,
        "quick": quick,
        "rows": rows,
        "runs": runs,
    }
