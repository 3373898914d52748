"""``gerona identify``: offline ICR identification from a trajectory log (thesis §4.3.1).

``gerona identify LOG [--json] [--pose obs|true] [--seed N] [--horizon S] [--maxiter N]`` reads a CSV or
npz trajectory (:mod:`gerona.io.trajectory`) and fits ``(x_icr, y_icr_l, y_icr_r, alpha_l, alpha_r)``
with :func:`gerona.identification.identify.identify_icr`. ``gerona identify --simulate [--terrain macadam]
[--out LOG.csv]`` first records a noisy excitation run in the simulator (and saves it with ``--out``).
When the log's metadata carries the true ICR set (simulated logs do), the relative errors are shown.

``gerona identify LOG.bag|LOG.mcap|LOG.db3|BAG_DIR --topics MAP.yaml [--pose-topic …] [--holdout-s 5]
[--plot PNG|DIR] [--out ROBOT.yaml --terrain NAME]`` reads a robot's ROS log with a topic mapping
(:mod:`gerona.identification`), fits the windows that excite the model except the final ``--holdout-s``
seconds, and reports the fit residuals and the open-loop prediction error on the held-out stretch;
``--out`` writes the identified set into a robot description file under ``terrains: {NAME: ...}`` with
the log's name and date as provenance (a CSV/npz log can be written the same way).

Registered on the main app by :func:`register`.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, NamedTuple

import numpy as np
import typer
from rich.table import Table

from gerona.cli.common import command, fail, lazy_progress, print_json, print_out, print_table
from gerona.cli.outputs import Outputs
from gerona.errors import ConfigError

#: The keys of ``gerona identify --json`` (a stable contract; more may be added, none removed).
IDENTIFY_KEYS = (
    "log",
    "pose",
    "pose_columns",
    "x_icr",
    "y_icr_l",
    "y_icr_r",
    "alpha_l",
    "alpha_r",
    "rms_position_m",
    "rms_heading_rad",
    "cost",
    "n_samples",
    "n_windows",
    "horizon_s",
    "method",
    "seed",
    "nfev",
    "nit",
    "wall_time_s",
    "success",
    "message",
    "linear",
    "true_icr",
    "relative_error",
    "encoder_noise_mps",
    "metadata",
    "terrain",
    "start_time",
    "duration_s",
    "topics",
    "excitation",
    "residuals",
    "holdout",
    "files",
)
#: Suffixes of a robot description file (``--out`` with a LOG).
ROBOT_SUFFIXES = (".yaml", ".yml")
POSES = ("obs", "true")


def _pose_columns(traj: dict[str, np.ndarray], pose: str, source: str) -> tuple[str, str, str]:
    """The pose columns for ``--pose``: ``obs`` = the pose source (``obs_x, obs_y, obs_yaw``; a log
    without them, e.g. from a real robot, has only its measured ``x, y, yaw``), ``true`` = ``x, y, yaw``."""
    if pose not in POSES:
        raise ConfigError(f"--pose: must be one of {', '.join(POSES)}, got {pose!r}")
    obs = ("obs_x", "obs_y", "obs_yaw")
    plain = ("x", "y", "yaw")
    if pose == "obs" and any(c in traj for c in obs):
        cols = obs
    elif pose == "true" and not all(c in traj for c in plain) and any(c in traj for c in obs):
        raise ConfigError(f"{source}: --pose true needs the columns x, y, yaw (the log has only obs_*)")
    else:
        cols = plain
    missing = [c for c in cols if c not in traj]
    if missing:
        names = ", ".join(repr(m) for m in missing)
        raise ConfigError(
            f"{source}: missing column{'s' if len(missing) > 1 else ''} {names} for --pose {pose} "
            f"(the file has: {', '.join(traj)})"
        )
    return cols


def _true_icr(meta: dict[str, Any], source: str) -> dict[str, float] | None:
    from gerona.identification.identify import PARAM_NAMES

    raw = meta.get("true_icr")
    if raw is None:
        return None
    values: Any = [raw.get(n) for n in PARAM_NAMES] if isinstance(raw, dict) else raw
    ok = isinstance(values, list | tuple) and len(values) == len(PARAM_NAMES)
    ok = ok and all(
        isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in values
    )
    if not ok:
        raise ConfigError(
            f"{source}: metadata true_icr must map {', '.join(PARAM_NAMES)} to numbers (or list five), "
            f"got {raw!r}"
        )
    return dict(zip(PARAM_NAMES, (float(v) for v in values), strict=True))


class FitOptions(NamedTuple):
    """The search's options of ``gerona identify``: seed, horizon (s; None: the default), generations,
    population size multiplier and method."""

    seed: int
    horizon: float | None
    maxiter: int
    popsize: int
    method: str


_BOTH = "give either a LOG file or --simulate, not both (save the simulated log with --out)"


def identify_command(
    log: Path | None,
    *,
    as_json: bool = False,
    pose: str = "obs",
    seed: int = 0,
    horizon: float | None = None,
    maxiter: int = 200,
    popsize: int = 10,
    method: str = "differential_evolution",
    encoder_noise: float = 0.0,
    simulate: bool = False,
    robot: str = "summit_xl",
    terrain: str | None = None,
    duration: float | None = None,
    out: Path | None = None,
    topics: Path | None = None,
    topic_options: dict[str, Any] | None = None,
    holdout_s: float | None = None,
    plot: Path | None = None,
) -> None:
    """Identify the ICR parameters of ``log`` (or of a fresh excitation run with ``simulate``) and print
    them with their fit error: a table, or exactly one JSON object (keys :data:`IDENTIFY_KEYS`).

    ``encoder_noise`` (m/s) adds seeded white noise to the logged track speeds (a simulator log records
    the actual, noise-free track speeds); ``seed`` seeds it and the evolutionary search. A ROS log (a
    ``.bag``, ``.mcap``, ``.db3`` or a bag folder) is read with the mapping of ``topics`` and
    ``topic_options`` (:func:`gerona.identification.mapping.mapping_overrides`) and identified by
    :func:`gerona.identification.fit.identify_log` (``holdout_s``, ``plot``). ``out`` is the simulated
    log with ``simulate``, else a robot description file the set is written into under ``terrain``.
    Bad input exits with status 2 and a one-line reason.
    """
    from gerona.cli.identify_ros import identify_ros_log
    from gerona.identification.logs import is_log_path

    fit = FitOptions(seed, horizon, maxiter, popsize, method)
    if simulate and out is not None and out.suffix.lower() in (".bag", ".mcap"):
        # a MuJoCo drive recorded as a lab's ROS log, then identified from it
        _check_drive(log, out, topics, duration, topic_options, pose, encoder_noise)
        record = (robot, terrain if terrain is not None else "macadam")
        identify_ros_log(out, fit, as_json=as_json, terrain=None, out=None, topics=None, topic_options={},
                         holdout_s=holdout_s, plot=plot, record=record)  # fmt: skip
        return
    if log is not None and is_log_path(log):
        _check_ros_log(simulate, pose, encoder_noise)
        identify_ros_log(log, fit, as_json=as_json, terrain=terrain, out=out, topics=topics,
                         topic_options=topic_options or {}, holdout_s=holdout_s, plot=plot)  # fmt: skip
        return
    ros_options = (("--topics", topics), ("--holdout-s", holdout_s), ("--plot", plot))
    _check_trajectory(log, simulate, out, terrain, fit, encoder_noise, ros_options, topic_options)
    summary = _identify_trajectory(log, fit, pose, encoder_noise, simulate, robot, terrain, duration, out)
    if as_json:
        print_json(summary)
    else:
        print_identification(summary)


def _check_drive(
    log: Path | None, out: Path, topics: Path | None, duration: float | None,
    topic_options: dict[str, Any] | None, pose: str, encoder_noise: float,
) -> None:  # fmt: skip
    """The options a MuJoCo drive (``--simulate --out LOG.bag|.mcap``) refuses."""
    if log is not None:
        fail(_BOTH)
    given = [n for n, v in (("--topics", topics), ("--duration", duration)) if v is not None]
    given += ["the topic options"] if topic_options else []
    given += ["--pose"] if pose != "obs" else []
    given += ["--encoder-noise"] if encoder_noise != 0.0 else []
    if given:
        fail(
            f"{', '.join(given)}: not with --simulate --out {out.suffix} (the MuJoCo drive has its own "
            "plan, topics and sensor noise)"
        )


def _check_ros_log(simulate: bool, pose: str, encoder_noise: float) -> None:
    """The options of a CSV/npz log that a ROS log refuses."""
    if simulate:
        fail(_BOTH)
    if pose != "obs":
        fail("--pose selects the columns of a CSV/npz log; for a ROS log give --pose-topic (or --topics)")
    if encoder_noise != 0.0:
        fail("--encoder-noise applies to CSV/npz logs (a ROS log has its encoders' own noise)")


def _check_trajectory(
    log: Path | None, simulate: bool, out: Path | None, terrain: str | None, fit: FitOptions,
    encoder_noise: float, ros_options: tuple[tuple[str, Any], ...], topic_options: dict[str, Any] | None,
) -> None:  # fmt: skip
    """The options of a CSV/npz log (or a simulated excitation run), in the order they are reported."""
    ros_only = [n for n, v in ros_options if v is not None]
    if topic_options:
        ros_only.append("the topic options")
    if ros_only:
        fail(f"{', '.join(ros_only)}: for ROS logs (.bag, .mcap, .db3 or a bag folder), not CSV/npz logs")
    if simulate and log is not None:
        fail(_BOTH)
    if not simulate and log is None:
        fail("give a LOG file (CSV or npz trajectory), or --simulate to record an excitation run first")
    if out is not None and not simulate and terrain is None:
        raise ConfigError("--out: give --terrain NAME, the terrain the identified set is written under")
    if fit.seed < 0:
        raise ConfigError(f"--seed: must be >= 0, got {fit.seed}")
    if not (math.isfinite(encoder_noise) and encoder_noise >= 0.0):
        raise ConfigError(f"--encoder-noise: must be >= 0 m/s, got {encoder_noise}")


def _identify_trajectory(
    log: Path | None, fit: FitOptions, pose: str, encoder_noise: float, simulate: bool, robot: str,
    terrain: str | None, duration: float | None, out: Path | None,
) -> dict[str, Any]:  # fmt: skip
    """Identify a CSV/npz log, or a simulated excitation run (saved to ``out``); the summary."""
    from gerona.identification.identify import excitation_metadata, record_excitation
    from gerona.io.trajectory import SUFFIXES, read_trajectory, save_trajectory

    sim_terrain = terrain if terrain is not None else "macadam"
    with Outputs() as outs:
        out_tmp = outs.file("--out", out, SUFFIXES if simulate else ROBOT_SUFFIXES)
        if log is None:
            with lazy_progress(f"excitation run ({robot}, {sim_terrain})") as progress:
                traj = record_excitation(robot, sim_terrain, fit.seed, 60.0 if duration is None else duration,
                                         True, progress=progress)  # fmt: skip
            meta = excitation_metadata(robot, sim_terrain, fit.seed, True)
            source = str(out) if out is not None else "(simulated)"
            if out_tmp is not None:
                save_trajectory(traj, out_tmp, metadata=meta)
            terrain = sim_terrain
        else:
            traj, meta = read_trajectory(log, required=("t", "wheel_left", "wheel_right"))
            source = str(log)
        cols = _pose_columns(traj, pose, source)
        true = _true_icr(meta, source)
        result = _fit_trajectory(traj, cols, fit, encoder_noise)
        if log is not None and out_tmp is not None:
            assert out is not None and terrain is not None
            _write_robot_file(out, out_tmp, terrain, result, log)
        files = outs.commit()  # the simulated log is kept only when the identification ran
    summary: dict[str, Any] = {"log": source, "pose": pose, "pose_columns": list(cols), **result.to_dict()}
    summary.update(terrain=terrain, files=[str(f) for f in files], true_icr=true)
    summary["relative_error"] = _relative_errors(summary, true)
    summary.update(encoder_noise_mps=encoder_noise, metadata=meta)
    return {k: summary.get(k) for k in IDENTIFY_KEYS}


def _fit_trajectory(traj: dict[str, np.ndarray], cols: tuple[str, str, str], fit: FitOptions,
                    encoder_noise: float) -> Any:  # fmt: skip
    """`identify_icr` of the log's pose columns ``cols`` and its track speeds (with seeded noise)."""
    from gerona.identification.identify import DEFAULT_HORIZON_S, identify_icr

    v_left, v_right = traj["wheel_left"], traj["wheel_right"]
    if encoder_noise > 0.0:
        rng = np.random.default_rng(np.random.SeedSequence([fit.seed, 0xE1C]))
        v_left = v_left + encoder_noise * rng.standard_normal(v_left.size)
        v_right = v_right + encoder_noise * rng.standard_normal(v_right.size)
    return identify_icr(
        traj["t"], traj[cols[0]], traj[cols[1]], traj[cols[2]], v_left, v_right,
        seed=fit.seed, method=fit.method, horizon_s=DEFAULT_HORIZON_S if fit.horizon is None else fit.horizon,
        maxiter=fit.maxiter, popsize=fit.popsize,
    )  # fmt: skip


def _relative_errors(
    summary: dict[str, Any], true: dict[str, float] | None
) -> dict[str, float | None] | None:
    """The identified set's error relative to the true one (None without it; None for a true 0)."""
    from gerona.identification.identify import PARAM_NAMES

    if true is None:
        return None
    return {n: (summary[n] - true[n]) / abs(true[n]) if true[n] != 0.0 else None for n in PARAM_NAMES}


def _write_robot_file(out: Path, staging: Path, terrain: str, result: Any, log: Path) -> None:
    """The identified set of a CSV/npz log into the robot file ``out`` (its name and date as provenance:
    a CSV has no clock of its own, so the file's modification time)."""
    from datetime import UTC, datetime

    from gerona.identification.robot_file import write_icr_terrain

    date = datetime.fromtimestamp(log.stat().st_mtime, UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    provenance = {
        "log": log.name,
        "date": date,
        "samples": result.n_samples,
        "windows": result.n_windows,
        "rms_position_m": round(result.rms_position_m, 5),
        "rms_heading_rad": round(result.rms_heading_rad, 5),
        "method": result.method,
    }
    write_icr_terrain(out, terrain, result.params, provenance, staging=staging)


def print_identification(summary: dict[str, Any]) -> None:
    """The identified set as a table and its fit as lines of text (not with ``--json``)."""
    from gerona.identification.identify import PARAM_NAMES

    units = {"x_icr": "m", "y_icr_l": "m", "y_icr_r": "m", "alpha_l": "", "alpha_r": ""}
    true, rel, lin = summary["true_icr"], summary["relative_error"], summary["linear"]
    t = Table(title=f"ICR identification — {summary['log']}", show_header=True)
    t.add_column("parameter")
    t.add_column("identified", justify="right")
    t.add_column("linear LS", justify="right")
    if true is not None:
        t.add_column("true", justify="right")
        t.add_column("error", justify="right")
    for n in PARAM_NAMES:
        row = [f"{n} ({units[n]})" if units[n] else n, f"{summary[n]:.4f}"]
        row.append("—" if lin is None else f"{lin[n]:.4f}")
        if true is not None:
            r = rel[n]
            row += [f"{true[n]:.4f}", "—" if r is None else f"{r * 100:+.1f} %"]
        t.add_row(*row)
    print_table(t)
    lin_fit = ""
    if lin is not None:
        lin_fit = (
            f" (linear LS: {lin['rms_position_m'] * 100:.2f} cm, {math.degrees(lin['rms_heading_rad']):.2f}°)"
        )
    print_out(
        f"fit error after {summary['horizon_s']:g} s (pose {', '.join(summary['pose_columns'])}): "
        f"{summary['rms_position_m'] * 100:.2f} cm RMS position, "
        f"{math.degrees(summary['rms_heading_rad']):.2f}° RMS heading{lin_fit}"
    )
    print_out(
        f"{summary['method']}: {summary['n_windows']} windows from {summary['n_samples']} samples, "
        f"{summary['nfev']} evaluations in {summary['nit']} generations, {summary['wall_time_s']:.2f} s "
        f"(seed {summary['seed']}): {summary['message']}"
    )


# the options of `gerona identify`
_LogOpt = Annotated[
    Path | None,
    typer.Argument(
        help="A log: CSV/npz trajectory (t, pose, wheel_left/right), or a ROS 1 .bag, ROS 2 bag (folder, "
        ".db3) or .mcap read with --topics / the topic options."
    ),
]
_AsJsonOpt = Annotated[bool, typer.Option("--json", help="Print exactly one JSON object on stdout.")]
_PoseOpt = Annotated[
    str, typer.Option(help="Pose columns: obs (the pose source, obs_*) or true (ground truth x, y, yaw).")
]
_SeedOpt = Annotated[int, typer.Option(help="Seed of the search, the encoder noise and --simulate.")]
_HorizonOpt = Annotated[
    float | None, typer.Option(help="Prediction horizon of each window in s (default 1).")
]
_MaxiterOpt = Annotated[int, typer.Option(help="Maximum generations of differential evolution.")]
_PopsizeOpt = Annotated[int, typer.Option(help="Population size multiplier (× 5 parameters).")]
_MethodOpt = Annotated[str, typer.Option(help="differential_evolution or linear (least squares only).")]
_EncoderNoiseOpt = Annotated[
    float, typer.Option(help="Std (m/s) of seeded noise added to the logged track speeds.")
]
_SimulateOpt = Annotated[
    bool, typer.Option("--simulate", help="Record a noisy excitation run first (instead of LOG).")
]
_RobotOpt = Annotated[str, typer.Option(help="Robot preset of --simulate.")]
_TerrainOpt = Annotated[
    str | None,
    typer.Option(
        help="Terrain of --simulate (its true ICR set; default macadam), or the name the identified set "
        "is written under with --out ROBOT.yaml."
    ),
]
_DurationOpt = Annotated[
    float | None, typer.Option(help="Simulated time of --simulate in s (default 60).")
]
_OutOpt = Annotated[
    Path | None,
    typer.Option(
        help="With --simulate: save its log (.csv/.npz; .bag/.mcap: a MuJoCo drive as a ROS log); with a "
        "LOG: the robot file to write (.yaml)."
    ),
]
_TopicsOpt = Annotated[
    Path | None, typer.Option(help="Topic mapping of a ROS log (YAML: pose, joints or wheels, rate_hz).")
]
_PoseTopicOpt = Annotated[str | None, typer.Option(help="ROS log: the pose topic.")]
_PoseTypeOpt = Annotated[
    str | None, typer.Option(help="ROS log: odom, pose or tf (default: from the topic's type).")
]
_PoseFramesOpt = Annotated[str | None, typer.Option(help="ROS log, pose type tf: PARENT,CHILD.")]
_JointTopicOpt = Annotated[str | None, typer.Option(help="ROS log: the JointState topic.")]
_LeftJointsOpt = Annotated[
    str | None, typer.Option(help="ROS log: left wheel joints, comma-separated.")
]
_RightJointsOpt = Annotated[
    str | None, typer.Option(help="ROS log: right wheel joints, comma-separated.")
]
_WheelRadiusOpt = Annotated[float | None, typer.Option(help="ROS log: wheel radius in m.")]
_LeftTopicOpt = Annotated[str | None, typer.Option(help="ROS log: left wheel-velocity topic.")]
_RightTopicOpt = Annotated[str | None, typer.Option(help="ROS log: right wheel-velocity topic.")]
_WheelUnitOpt = Annotated[str | None, typer.Option(help="ROS log: wheel topics in mps or radps.")]
_RateOpt = Annotated[float | None, typer.Option(help="ROS log: resampling rate in Hz (default 50).")]
_HoldoutSOpt = Annotated[
    float | None, typer.Option(help="ROS log: seconds at the end held out of the fit (default 5).")
]
_PlotOpt = Annotated[
    Path | None,
    typer.Option(help="ROS log: a PNG (or a folder) of the predicted vs measured held-out path."),
]


def identify(
    log: _LogOpt = None,
    as_json: _AsJsonOpt = False,
    pose: _PoseOpt = "obs",
    seed: _SeedOpt = 0,
    horizon: _HorizonOpt = None,
    maxiter: _MaxiterOpt = 200,
    popsize: _PopsizeOpt = 10,
    method: _MethodOpt = "differential_evolution",
    encoder_noise: _EncoderNoiseOpt = 0.0,
    simulate: _SimulateOpt = False,
    robot: _RobotOpt = "summit_xl",
    terrain: _TerrainOpt = None,
    duration: _DurationOpt = None,
    out: _OutOpt = None,
    topics: _TopicsOpt = None,
    pose_topic: _PoseTopicOpt = None,
    pose_type: _PoseTypeOpt = None,
    pose_frames: _PoseFramesOpt = None,
    joint_topic: _JointTopicOpt = None,
    left_joints: _LeftJointsOpt = None,
    right_joints: _RightJointsOpt = None,
    wheel_radius: _WheelRadiusOpt = None,
    left_topic: _LeftTopicOpt = None,
    right_topic: _RightTopicOpt = None,
    wheel_unit: _WheelUnitOpt = None,
    rate: _RateOpt = None,
    holdout_s: _HoldoutSOpt = None,
    plot: _PlotOpt = None,
) -> None:
    """Identify the skid-steer ICR parameters (x_icr, y_icr_l, y_icr_r, alpha_l, alpha_r) from a log."""
    from gerona.identification.mapping import mapping_overrides

    options = mapping_overrides(
        pose_topic=pose_topic,
        pose_type=pose_type,
        pose_frames=pose_frames,
        joint_topic=joint_topic,
        left_joints=left_joints,
        right_joints=right_joints,
        wheel_radius_m=wheel_radius,
        left_topic=left_topic,
        right_topic=right_topic,
        wheel_unit=wheel_unit,
        rate_hz=rate,
    )
    identify_command(
        log,
        as_json=as_json,
        pose=pose,
        seed=seed,
        horizon=horizon,
        maxiter=maxiter,
        popsize=popsize,
        method=method,
        encoder_noise=encoder_noise,
        simulate=simulate,
        robot=robot,
        terrain=terrain,
        duration=duration,
        out=out,
        topics=topics,
        topic_options=options,
        holdout_s=holdout_s,
        plot=plot,
    )


def register(app: typer.Typer) -> None:
    """Add ``gerona identify`` to ``app``."""
    app.command("identify")(command(identify))
