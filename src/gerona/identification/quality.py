"""The quality of an identified ICR set: the residuals of the fit and the error of an open-loop prediction
of a held-out stretch of the log.

:func:`predict_path` integrates the ICR model (eqs. 4.1, 4.3) from the logged track speeds, starting at a
measured pose, with the midpoint heading of each interval (eq. 4.8), as the fit's objective does;
:func:`holdout_report` compares it with the measured poses of the held-out stretch (the maximum position
and heading error over it are the figures that say whether the set predicts the robot).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from gerona.identification.icr_objective import (
    CHECKPOINTS,
    DEFAULT_HEADING_WEIGHT_M,
    DEFAULT_WINDOW_STEP_S,
    DriveSamples,
    _WindowObjective,
    body_velocities,
)
from gerona.robots import ICRParams


def predict_path(
    params: ICRParams,
    t: np.ndarray,
    v_left: np.ndarray,
    v_right: np.ndarray,
    start: tuple[float, float, float],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The poses ``(x, y, yaw)`` (m, m, rad; yaw unwrapped) the ICR model ``params`` predicts at the
    times ``t`` from the pose ``start`` at ``t[0]`` and the track speeds (m/s; trapezoid over each
    interval)."""
    dt = np.diff(t)
    vl = 0.5 * (v_left[1:] + v_left[:-1])
    vr = 0.5 * (v_right[1:] + v_right[:-1])
    v_x, v_y, omega = body_velocities(params.as_tuple(), vl, vr)
    x0, y0, yaw0 = start
    yaw = np.concatenate(([yaw0], yaw0 + np.cumsum(omega * dt)))
    mid = yaw[:-1] + 0.5 * omega * dt
    x = np.concatenate(([x0], x0 + np.cumsum((v_x * np.cos(mid) - v_y * np.sin(mid)) * dt)))
    y = np.concatenate(([y0], y0 + np.cumsum((v_x * np.sin(mid) + v_y * np.cos(mid)) * dt)))
    return x, y, yaw


@dataclass(frozen=True)
class Holdout:
    """The prediction of a held-out stretch: its times (s), the measured and the predicted poses, the
    errors per sample (m, rad) and their summary (:meth:`to_dict`)."""

    t: np.ndarray
    measured: tuple[np.ndarray, np.ndarray, np.ndarray]
    predicted: tuple[np.ndarray, np.ndarray, np.ndarray]
    position_error_m: np.ndarray
    heading_error_rad: np.ndarray

    def to_dict(self) -> dict[str, Any]:
        mx, my, myaw = self.measured
        return {
            "start_s": float(self.t[0]),
            "duration_s": float(self.t[-1] - self.t[0]),
            "distance_m": float(np.sum(np.hypot(np.diff(mx), np.diff(my)))),
            "turned_rad": float(np.sum(np.abs(np.diff(myaw)))),
            "max_position_m": float(np.max(self.position_error_m)),
            "max_heading_rad": float(np.max(self.heading_error_rad)),
            "final_position_m": float(self.position_error_m[-1]),
            "final_heading_rad": float(self.heading_error_rad[-1]),
        }


def holdout_report(params: ICRParams, samples: DriveSamples) -> Holdout:
    """Predict the stretch open loop from its first measured pose and compare (module docstring)."""
    t, x, y, yaw, v_left, v_right = samples
    yaw_u = np.unwrap(yaw)
    px, py, pyaw = predict_path(params, t, v_left, v_right, (float(x[0]), float(y[0]), float(yaw_u[0])))
    e_pos = np.hypot(px - x, py - y)
    e_yaw = np.abs((pyaw - yaw_u + math.pi) % (2.0 * math.pi) - math.pi)
    return Holdout(t, (x, y, yaw_u), (px, py, pyaw), e_pos, e_yaw)


def fit_residuals(
    params: ICRParams, samples: DriveSamples, *, horizon_s: float, window_mask: np.ndarray | None = None
) -> dict[str, float]:
    """The residuals of the fitted windows at the horizon: RMS, 95th percentile and maximum of the
    position (m) and heading (rad) error."""
    obj = _WindowObjective(
        samples,
        horizon_s=horizon_s,
        heading_weight_m=DEFAULT_HEADING_WEIGHT_M,
        window_step_s=DEFAULT_WINDOW_STEP_S,
        window_mask=window_mask,
    )
    e_x, e_y, e_yaw = obj.errors(np.asarray(params.as_tuple())[:, None])
    last = len(CHECKPOINTS) - 1
    pos = np.hypot(e_x[0, :, last], e_y[0, :, last])
    head = np.abs(e_yaw[0, :, last])
    return {
        "horizon_s": horizon_s,
        "windows": int(pos.size),
        "rms_position_m": float(np.sqrt(np.mean(pos * pos))),
        "p95_position_m": float(np.percentile(pos, 95)),
        "max_position_m": float(np.max(pos)),
        "rms_heading_rad": float(np.sqrt(np.mean(head * head))),
        "p95_heading_rad": float(np.percentile(head, 95)),
        "max_heading_rad": float(np.max(head)),
    }


__all__ = ["Holdout", "fit_residuals", "holdout_report", "predict_path"]
