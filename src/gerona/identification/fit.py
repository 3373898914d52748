"""Identifying the ICR set of a read log (thesis §4.3.1): hold out its final stretch, select the windows
that excite the model in the rest, fit (:func:`gerona.identification.identify.identify_icr` on those
windows), then report the residuals of the fit and the open-loop prediction error on the held-out
stretch."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from gerona.errors import ConfigError, LogError
from gerona.identification.identify import DEFAULT_HORIZON_S, IdentificationResult, identify_icr
from gerona.identification.logs import LogData
from gerona.identification.quality import Holdout, fit_residuals, holdout_report
from gerona.identification.windows import Excitation, select_windows

DEFAULT_HOLDOUT_S = 5.0


@dataclass(frozen=True)
class LogIdentification:
    """The identified set of a log and its quality report: ``fit`` the samples fitted, ``holdout`` the
    prediction of the held-out stretch (None without one)."""

    log: LogData
    fit: LogData
    result: IdentificationResult
    excitation: Excitation
    residuals: dict[str, float]
    holdout: Holdout | None

    def provenance(self) -> dict[str, Any]:
        """Where the set comes from: the log's file name and date, its topics, what was fitted and how
        well it predicts (for the robot description file)."""
        from gerona import __version__

        m = self.log.mapping
        tracks = (
            {"joint_states": m.joints.topic, "left": list(m.joints.left), "right": list(m.joints.right)}
            if m.joints is not None
            else {"left": m.wheels.left, "right": m.wheels.right}  # type: ignore[union-attr]
        )
        out: dict[str, Any] = {
            "log": self.log.source.rstrip("/").rsplit("/", 1)[-1],
            "date": self.log.date,
            "pose_topic": m.pose.topic,
            "tracks": tracks,
            "duration_s": round(self.log.duration_s, 3),
            "fitted_s": round(self.fit.duration_s, 3),
            "windows": self.result.n_windows,
            "rms_position_m": round(self.residuals["rms_position_m"], 5),
            "rms_heading_rad": round(self.residuals["rms_heading_rad"], 5),
            "method": self.result.method,
            "gerona": __version__,
        }
        if self.holdout is not None:
            h = self.holdout.to_dict()
            out["holdout_s"] = round(h["duration_s"], 3)
            out["holdout_max_position_m"] = round(h["max_position_m"], 5)
            out["holdout_max_heading_rad"] = round(h["max_heading_rad"], 5)
        return out

    def to_dict(self) -> dict[str, Any]:
        """The keys ``gerona identify`` adds for a ROS log: ``topics``, ``start_time``, ``duration_s``,
        ``excitation``, ``residuals``, ``holdout``."""
        m = self.log.mapping
        return {
            "start_time": self.log.date,
            "duration_s": self.log.duration_s,
            "topics": {"mapping": m.model_dump(exclude_none=True), "messages": self.log.messages},
            "excitation": self.excitation.to_dict(),
            "residuals": self.residuals,
            "holdout": None if self.holdout is None else self.holdout.to_dict(),
        }


def identify_log(
    log: LogData,
    *,
    holdout_s: float = DEFAULT_HOLDOUT_S,
    horizon_s: float = DEFAULT_HORIZON_S,
    seed: int = 0,
    method: str = "differential_evolution",
    maxiter: int = 200,
    popsize: int = 10,
) -> LogIdentification:
    """Fit the ICR set to ``log`` except its final ``holdout_s`` seconds (0: none), on the windows that
    excite the model, and predict the held-out stretch with it.

    Raises:
        ConfigError: a bad ``holdout_s`` (negative, or more than half the log) or fit settings.
        LogError: too little excitation (what is missing is named), a gap in the held-out stretch.
    """
    if not (math.isfinite(holdout_s) and holdout_s >= 0.0):
        raise ConfigError(f"--holdout-s: must be >= 0 s, got {holdout_s}")
    if holdout_s > 0.5 * log.duration_s:
        raise ConfigError(
            f"--holdout-s: {holdout_s:g} s is more than half of the log ({log.duration_s:.3g} s)"
        )
    t_end = log.t[-1] - holdout_s
    fit = log.slice(log.t < t_end - 1e-9) if holdout_s > 0 else log
    exc = select_windows(fit.t, fit.x, fit.y, fit.yaw, fit.valid, horizon_s=horizon_s, source=log.source)
    result = identify_icr(
        fit.t,
        fit.x,
        fit.y,
        fit.yaw,
        fit.v_left,
        fit.v_right,
        seed=seed,
        method=method,
        horizon_s=horizon_s,
        maxiter=maxiter,
        popsize=popsize,
        window_mask=exc.mask,
    )
    residuals = fit_residuals(result.params, fit.samples, horizon_s=horizon_s, window_mask=exc.mask)
    holdout = None
    if holdout_s > 0:
        held = log.slice(log.t >= t_end - 1e-9)
        if not np.all(held.valid):
            raise LogError(
                f"{log.source}: the held-out final {holdout_s:g} s have a gap in a stream; hold out less "
                "or record without gaps"
            )
        holdout = holdout_report(result.params, held.samples)
    return LogIdentification(log, fit, result, exc, residuals, holdout)


__all__ = ["DEFAULT_HOLDOUT_S", "LogIdentification", "identify_log"]
