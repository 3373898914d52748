"""``gerona identify`` of a robot's ROS log (``.bag``, ``.mcap``, ``.db3`` or a bag folder), or of a MuJoCo
drive recorded as one: read it with a topic mapping, fit, and report the excitation, the fit residuals and
the held-out stretch (`gerona.cli.identify` has the command and its options)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from gerona.cli.common import lazy_progress, print_json, print_out
from gerona.cli.identify import IDENTIFY_KEYS, ROBOT_SUFFIXES, FitOptions, print_identification
from gerona.cli.outputs import Outputs
from gerona.errors import ConfigError


def identify_ros_log(
    log: Path,
    fit: FitOptions,
    *,
    as_json: bool,
    terrain: str | None,
    out: Path | None,
    topics: Path | None,
    topic_options: dict[str, Any],
    holdout_s: float | None,
    plot: Path | None,
    record: tuple[str, str] | None = None,
) -> None:
    """``gerona identify`` of a ROS log (`gerona.cli.identify.identify_command`); with ``record`` = (robot,
    terrain), the log is first recorded from MuJoCo into ``log`` (`gerona.identification.synthetic`)."""
    from gerona.identification.fit import DEFAULT_HOLDOUT_S, identify_log
    from gerona.identification.identify import DEFAULT_HORIZON_S
    from gerona.identification.robot_file import write_icr_terrain
    from gerona.io.atomic import safe_stem

    if fit.seed < 0:
        raise ConfigError(f"--seed: must be >= 0, got {fit.seed}")
    if out is not None and terrain is None:
        raise ConfigError("--out: give --terrain NAME, the terrain the identified set is written under")
    figure = f"{safe_stem(log.stem)}_identify.png"
    with Outputs() as outs:
        out_tmp = outs.file("--out", out, ROBOT_SUFFIXES)
        plot_file = plot is not None and plot.suffix.lower() == ".png"
        plot_tmp = outs.file("--plot", plot, (".png",)) if plot_file else None
        folder = None if plot_file else outs.folder("--plot", plot, names=(figure,))
        mapping, data = _read(log, outs, fit.seed, topics, topic_options, record)
        ident = identify_log(
            data,
            holdout_s=DEFAULT_HOLDOUT_S if holdout_s is None else holdout_s,
            horizon_s=DEFAULT_HORIZON_S if fit.horizon is None else fit.horizon,
            seed=fit.seed,
            method=fit.method,
            maxiter=fit.maxiter,
            popsize=fit.popsize,
        )
        if out_tmp is not None:
            assert out is not None and terrain is not None
            write_icr_terrain(out, terrain, ident.result.params, ident.provenance(), staging=out_tmp)
        if plot_tmp is not None or folder is not None:
            from gerona.viz.identify_plot import plot_identification

            if plot_tmp is not None:
                plot_identification(ident, plot_tmp)
            elif folder is not None:
                folder.written([plot_identification(ident, folder.dir / figure)])
        files = outs.commit()
    summary: dict[str, Any] = {"log": str(log), "pose": data.pose_type, "pose_columns": [mapping.pose.topic]}
    summary.update(ident.result.to_dict())
    summary.update(ident.to_dict())
    summary.update(true_icr=None, relative_error=None, encoder_noise_mps=0.0, metadata={}, terrain=terrain,
                   files=[str(f) for f in files])  # fmt: skip
    summary = {k: summary.get(k) for k in IDENTIFY_KEYS}
    if as_json:
        print_json(summary)
        return
    print_identification(summary)
    _print_quality(summary)


def _read(
    log: Path, outs: Outputs, seed: int, topics: Path | None, topic_options: dict[str, Any],
    record: tuple[str, str] | None,
) -> tuple[Any, Any]:  # fmt: skip
    """The topic mapping and the log's data: read from ``log``, or (``record``) a MuJoCo drive written
    there first (staged in ``outs``)."""
    from gerona.identification.logs import read_log
    from gerona.identification.mapping import load_mapping

    if record is None:
        mapping = load_mapping(topics, topic_options)
        return mapping, read_log(log, mapping)
    from gerona.identification.synthetic import drive_mapping, record_drive, write_log

    log_tmp = outs.file("--out", log, (".bag", ".mcap"))
    assert log_tmp is not None
    with lazy_progress(f"MuJoCo drive ({record[0]}, {record[1]})"):
        drive = record_drive(record[0], record[1], seed=seed)
    mapping = drive_mapping(drive)
    return mapping, read_log(write_log(drive, log_tmp), mapping, name=str(log))


def _print_quality(summary: dict[str, Any]) -> None:
    ex, res, ho = summary["excitation"], summary["residuals"], summary["holdout"]
    print_out(
        f"excitation: {ex['exciting_s']:.1f} s of turning windows ({ex['left_turn_s']:.1f} s left, "
        f"{ex['right_turn_s']:.1f} s right; radii {', '.join(ex['radius_bins_m'])}; speeds "
        f"{', '.join(ex['speed_bins_mps'])}); {ex['still_s']:.1f} s still and {ex['straight_s']:.1f} s "
        "straight left out"
    )
    print_out(
        f"fit residuals after {res['horizon_s']:g} s: {res['rms_position_m'] * 100:.2f} cm RMS, "
        f"{res['max_position_m'] * 100:.2f} cm max; {math.degrees(res['rms_heading_rad']):.2f}° RMS, "
        f"{math.degrees(res['max_heading_rad']):.2f}° max"
    )
    if ho is not None:
        print_out(
            f"held-out final {ho['duration_s']:.1f} s ({ho['distance_m']:.2f} m, turned "
            f"{math.degrees(ho['turned_rad']):.0f}°), predicted open loop: max error "
            f"{ho['max_position_m'] * 100:.2f} cm, {ho['max_heading_rad']:.4f} rad"
        )


__all__ = ["identify_ros_log"]
