"""Run many simulations in parallel: on the local cores, or on a Dask cluster, with progress callbacks.

:func:`run_jobs` is the one runner of every benchmark and of ``gerona sweep``. ``scheduler`` chooses where
the jobs run:

- ``None`` (default): local processes (``concurrent.futures``), ``workers`` of them (default: all
  cores) — unless the environment variable ``GERONA_SCHEDULER`` names a scheduler, which then applies to
  every benchmark (``GERONA_SCHEDULER=tcp://host:8786 gerona bench skid-steer``);
- ``"local"``: a ``dask.distributed.LocalCluster`` of ``workers`` processes with one thread each;
- an address (``tcp://host:8786``): that Dask cluster (``dask.distributed.Client(address)``).

Dask needs the ``scale`` extra (``pip install 'gerona[scale]'``); without it a Dask scheduler raises a
ConfigError naming the install command.
"""

from __future__ import annotations

import logging
import os
import traceback
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

from gerona.config_file import deep_merge
from gerona.core import Feedback, RunStatus
from gerona.errors import ConfigError, GeronaError

#: Environment variable naming the default scheduler of run_jobs ("local" or a Dask address).
SCHEDULER_ENV = "GERONA_SCHEDULER"
#: Seconds to wait for a remote Dask scheduler before giving up.
CONNECT_TIMEOUT_S = 20.0

ResultFn = Callable[[int, dict[str, Any]], None]


@dataclass(frozen=True)
class Job:
    """One run: a scenario (built-in name or file), overrides for `gerona.simulate`, and labels."""

    scenario: str
    overrides: dict[str, Any] = field(default_factory=dict)
    labels: dict[str, Any] = field(default_factory=dict)
    scenario_changes: dict[str, Any] = field(default_factory=dict)  # deep changes to the scenario's data


_merge = deep_merge  # the name gerona.bench.sweep imports


def job_scenario(job: Job) -> Any:
    """The validated `Scenario` of a job (scenario changes and overrides applied); raises ConfigError."""
    from gerona.sim.runner import resolve_scenario
    from gerona.sim.scenario import parse_scenario

    scn = resolve_scenario(job.scenario)
    if job.scenario_changes:
        scn = parse_scenario(_merge(scn.model_dump(), job.scenario_changes), source=job.scenario)
    return scn.with_overrides(**job.overrides) if job.overrides else scn


def run_job(job: Job) -> dict[str, Any]:
    """Run one job and return its labels plus the run's metrics (a plain, picklable dict)."""
    from gerona.sim.runner import simulate

    scn = job_scenario(job)
    res = simulate(scn)
    row = dict(job.labels)
    row.update(res.metrics.to_dict())
    row["scenario"] = scn.name
    row["obstacle_stops"] = sum(1 for e in res.events if e.get("type") == Feedback.OBSTACLE)
    return row


def run_job_recorded(job: Job) -> dict[str, Any]:
    """`run_job`, but a failing run gives a row (labels, ``status="error"``, ``reason``), not an error."""
    try:
        return run_job(job)
    except Exception as exc:  # a sweep records every failure and goes on
        row = dict(job.labels)
        row.setdefault("scenario", job.scenario)
        msg = str(exc) if isinstance(exc, GeronaError) else traceback.format_exception_only(exc)[-1].strip()
        row.update(status=RunStatus.ERROR.value, reason=msg, completed=False)
        return row


@contextmanager
def dask_client(scheduler: str, workers: int | None) -> Iterator[Any]:
    """A ``dask.distributed.Client``: on a new LocalCluster (``scheduler="local"``: ``workers`` processes,
    one thread each) or connected to ``scheduler`` (an address). Closed (with its cluster) on exit.

    Raises:
        ConfigError: dask.distributed is not installed, or the scheduler cannot be reached.
    """
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise ConfigError(
            f"scheduler {scheduler!r}: Dask is not installed; pip install 'gerona[scale]'"
        ) from None
    if scheduler == "local":
        n = workers or os.cpu_count() or 1
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
        client = Client(cluster)
        try:
            yield client
        finally:
            client.close()
            cluster.close()
        return
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ConfigError(f"scheduler {scheduler!r}: cannot connect to the Dask scheduler ({exc})") from None
    try:
        yield client
    finally:
        client.close()


@contextmanager
def default_scheduler(scheduler: str | None) -> Iterator[None]:
    """Within the block, ``scheduler`` is the default of every `run_jobs` call (``$GERONA_SCHEDULER``);
    None leaves the default alone. For benchmarks whose ``run`` does not take a scheduler itself."""
    if scheduler is None:
        yield
        return
    old = os.environ.get(SCHEDULER_ENV)
    os.environ[SCHEDULER_ENV] = scheduler
    try:
        yield
    finally:
        if old is None:
            os.environ.pop(SCHEDULER_ENV, None)
        else:
            os.environ[SCHEDULER_ENV] = old


def resolve_scheduler(scheduler: str | None) -> str | None:
    """The scheduler to use: ``scheduler`` if given, else ``$GERONA_SCHEDULER``, else None (local
    processes). An empty string also means local processes."""
    if scheduler is None:
        scheduler = os.environ.get(SCHEDULER_ENV) or None
    return scheduler or None


def run_jobs(
    jobs: Sequence[Job],
    *,
    workers: int | None = None,
    progress: Callable[[float], None] | None = None,
    scheduler: str | None = None,
    on_result: ResultFn | None = None,
    record_errors: bool = False,
    fn: Callable[[Job], dict[str, Any]] | None = None,
) -> list[dict[str, Any]]:
    """Run ``jobs`` and return their rows in job order.

    Args:
        jobs: the runs.
        workers: parallel processes (local processes or LocalCluster workers; default: all cores).
        progress: called with the fraction of jobs done after each one.
        scheduler: None (local processes, or ``$GERONA_SCHEDULER``), ``"local"`` (a Dask LocalCluster)
            or a Dask scheduler address.
        on_result: called as ``on_result(index, row)`` as soon as each job finishes (in completion order),
            e.g. to journal results so that an interrupted sweep can resume.
        record_errors: a failing job gives a ``status="error"`` row instead of stopping everything.
        fn: the function that runs one job (default `run_job`: `gerona.simulate`); a module-level function
            (it is pickled to the worker processes), e.g. `gerona.bench.follow.run_follow_job`.

    Raises:
        ConfigError: a bad scheduler; any error of a job unless ``record_errors``.
    """
    n = len(jobs)
    if fn is None:
        fn = run_job_recorded if record_errors else run_job
    rows: list[dict[str, Any] | None] = [None] * n

    def done(i: int, row: dict[str, Any], count: int) -> None:
        rows[i] = row
        if on_result is not None:
            on_result(i, row)
        if progress:
            progress(count / n)

    sched = resolve_scheduler(scheduler)
    if n == 0:
        return []
    if sched is not None:
        with dask_client(sched, workers) as client:
            from dask.distributed import as_completed as dask_completed

            futures = client.map(fn, list(jobs), pure=False)
            index = {f.key: i for i, f in enumerate(futures)}
            for count, fut in enumerate(dask_completed(futures), start=1):
                done(index[fut.key], fut.result(), count)
                fut.release()
        return [r for r in rows if r is not None]
    workers = workers or os.cpu_count() or 1
    if workers <= 1 or n <= 1:
        for i, job in enumerate(jobs):
            done(i, fn(job), i + 1)
    else:
        with ProcessPoolExecutor(max_workers=min(workers, n)) as pool:
            pending = {pool.submit(fn, job): i for i, job in enumerate(jobs)}
            for count, fut in enumerate(as_completed(pending), start=1):
                done(pending[fut], fut.result(), count)
    return [r for r in rows if r is not None]
