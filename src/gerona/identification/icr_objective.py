"""The pieces of the ICR identification (:mod:`gerona.identification.identify`, thesis §4.3.1): the settings'
defaults, validation of logs and settings, the windowed objective and the linear initial estimate.

The objective (in the spirit of Mandow et al. 2007)
    Every ``window_step_s`` a window starts at a logged pose ``(x_k, y_k, yaw_k)``; the ICR model (eq. 4.3
    for the body velocity, eq. 4.8 for its integration, midpoint rule, track speeds averaged over each
    sampling interval) predicts the pose ``horizon_s`` later and at three intermediate checkpoints.
    The cost is the mean over windows and checkpoints of ``|Δp|² + (L·Δyaw)²``, with the displacement
    error ``Δp`` (m) in the frame of the window's start pose and ``L = heading_weight_m`` (m/rad).

    It is vectorised without a loop over windows: the model is dead-reckoned *once* along the whole log
    from a zero pose (cumulative heading ``Ω_i`` and position ``P_i``); the prediction of the window
    starting at ``k`` is that same curve moved rigidly onto the logged pose ``k``:
    ``yaw_j = yaw_k + Ω_j − Ω_k`` and, in the frame of pose ``k``, ``p_j − p_k = R(−Ω_k)(P_j − P_k)``.
    One evaluation is O(number of samples) numpy work, whatever the number of windows, and the whole
    population of a generation is evaluated in one call (``vectorized=True``).

Identifiability
    Eq. (4.3) is ``v_x = a1 V_l + a2 V_r``, ``ω = b1 V_l + b2 V_r``, ``v_y = −x_icr ω`` with
    ``a1 = α_l y_r/den``, ``a2 = −α_r y_l/den``, ``b1 = α_l/den``, ``b2 = −α_r/den``, ``den = y_r − y_l``;
    the map ``(y_l, y_r, α_l, α_r) ↔ (a1, a2, b1, b2)`` is one-to-one (``y_r = a1/b1``, ``y_l = a2/b2``,
    ``α_l = b1·den``, ``α_r = −b2·den``). All five parameters are thus identifiable from poses if the track
    speeds ``(V_l, V_r)`` are not proportional over the log, i.e. the robot drove several curvatures; a log
    whose track-speed matrix is (nearly) rank one is refused.
    :func:`gerona.identification.excitation.excitation_scenario` drives a lemniscate, whose curvature sweeps
    from 0 to ``±3/a`` both ways.

Initial estimate
    :func:`linear_icr_estimate` solves the same model by linear least squares on body velocities
    finite-differenced over ``span_s`` (chord displacement rotated by the mid heading), with ``ω`` from
    the fitted ``b1, b2`` as the regressor of ``v_y`` (the noisy differenced yaw rate would bias
    ``x_icr`` towards zero). It is fast but sensitive to pose noise; it seeds the evolutionary search
    (``x0``) and is reported alongside (``method="linear"`` returns it alone).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np

from gerona.errors import ConfigError, GeronaError
from gerona.robots import ICRParams

#: The identified parameters, in this order everywhere (thesis eqs. 4.59–4.62).
PARAM_NAMES = ("x_icr", "y_icr_l", "y_icr_r", "alpha_l", "alpha_r")
#: Search bounds (m, m, m, –, –): any wheeled base up to ≈ 4 m wide; alpha within ICRParams' (0, 1.5].
DEFAULT_BOUNDS: tuple[tuple[float, float], ...] = (
    (-1.0, 1.0),
    (0.05, 2.0),
    (-2.0, -0.05),
    (0.3, 1.5),
    (0.3, 1.5),
)
#: Prediction horizon of a window, s: long enough that the lateral slip ``x_icr·ω·t`` and the
#: heading change stand well above the pose noise, short enough that terrain slip does not accumulate.
DEFAULT_HORIZON_S = 1.0
#: Spacing of the window starts, s: windows overlap, so every sample is not needed.
DEFAULT_WINDOW_STEP_S = 0.1
#: Weight of the heading error in the cost, m/rad (1 rad of heading error counts like 0.5 m).
DEFAULT_HEADING_WEIGHT_M = 0.5
#: Checkpoints of a window, as fractions of the horizon.
CHECKPOINTS = (0.25, 0.5, 0.75, 1.0)
MIN_SAMPLES = 100
MIN_WINDOWS = 50
#: Smallest ratio of the singular values of the [V_l, V_r] matrix: below it the robot "never turned".
MIN_EXCITATION = 0.05


# ---------------------------------------------------------------------------------- validation
def _as_array(name: str, values: Any) -> np.ndarray:
    if values is None:
        raise ConfigError(f"{name}: missing (the log has no {name})")
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: not numeric") from None
    if arr.ndim != 1:
        raise ConfigError(f"{name}: must be a 1-D array, got shape {arr.shape}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise ConfigError(
            f"{name}: {bad.size} non-finite value(s), the first at sample {bad[0]} ({arr[bad[0]]}); "
            "remove or interpolate them before identifying"
        )
    return arr


def _check_log(
    t: Any, x: Any, y: Any, yaw: Any, v_left: Any, v_right: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    arrays = [
        _as_array(n, v)
        for n, v in (("t", t), ("x", x), ("y", y), ("yaw", yaw), ("v_left", v_left), ("v_right", v_right))
    ]
    n = arrays[0].size
    for name, arr in zip(("x", "y", "yaw", "v_left", "v_right"), arrays[1:], strict=True):
        if arr.size != n:
            raise ConfigError(f"{name}: {arr.size} samples but t has {n}; the log's columns must be equal")
    if n < MIN_SAMPLES:
        raise ConfigError(f"t: {n} samples, at least {MIN_SAMPLES} are needed to identify the ICR model")
    dt = np.diff(arrays[0])
    bad = np.flatnonzero(dt <= 0.0)
    if bad.size:
        k = int(bad[0])
        raise ConfigError(
            f"t: not strictly increasing at sample {k + 1} ({arrays[0][k]:.6g} s then "
            f"{arrays[0][k + 1]:.6g} s)"
        )
    vl, vr = arrays[4], arrays[5]
    if max(float(np.max(np.abs(vl))), float(np.max(np.abs(vr)))) < 0.05:
        raise ConfigError("v_left, v_right: the robot never moved (track speeds below 0.05 m/s)")
    sv = np.linalg.svd(np.column_stack((vl, vr)), compute_uv=False)
    if sv[1] < MIN_EXCITATION * sv[0]:
        raise ConfigError(
            f"v_left, v_right: the robot never turned (or always on one curvature): the track speeds are "
            f"nearly proportional (singular value ratio {sv[1] / sv[0]:.3f} < {MIN_EXCITATION}), so the ICR "
            "parameters are not identifiable; drive curves of several curvatures, e.g. "
            "gerona.identification.identify.excitation_scenario()"
        )
    return arrays[0], arrays[1], arrays[2], arrays[3], vl, vr


def _check_bounds(bounds: Sequence[Sequence[float]]) -> tuple[tuple[float, float], ...]:
    try:
        pairs = tuple((float(lo), float(hi)) for lo, hi in bounds)
    except (TypeError, ValueError):
        raise ConfigError(f"bounds: expected 5 (low, high) pairs for {PARAM_NAMES}, got {bounds!r}") from None
    if len(pairs) != len(PARAM_NAMES):
        raise ConfigError(f"bounds: expected {len(PARAM_NAMES)} (low, high) pairs, got {len(pairs)}")
    for name, (lo, hi) in zip(PARAM_NAMES, pairs, strict=True):
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ConfigError(f"bounds.{name}: need finite low < high, got ({lo}, {hi})")
    (_, _), (yl_lo, _), (_, yr_hi), (al_lo, al_hi), (ar_lo, ar_hi) = pairs
    if yl_lo <= 0.0:
        raise ConfigError(f"bounds.y_icr_l: must stay > 0 (left ICR left of the robot), got low {yl_lo}")
    if yr_hi >= 0.0:
        raise ConfigError(f"bounds.y_icr_r: must stay < 0 (right ICR right of the robot), got high {yr_hi}")
    for name, lo, hi in (("alpha_l", al_lo, al_hi), ("alpha_r", ar_lo, ar_hi)):
        if lo <= 0.0 or hi > 1.5:
            raise ConfigError(f"bounds.{name}: must lie in (0, 1.5], got ({lo}, {hi})")
    return pairs


def _positive(name: str, value: float) -> float:
    if isinstance(value, bool) or not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
        raise ConfigError(f"{name}: must be a positive finite number, got {value!r}")
    return float(value)


def _positive_int(name: str, value: int, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ConfigError(f"{name}: must be an integer >= {minimum}, got {value!r}")
    return value


# ---------------------------------------------------------------------------------- the model
def body_velocities(
    params: Sequence[Any], v_left: np.ndarray, v_right: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Body velocities ``(v_x, v_y, ω)`` (m/s, m/s, rad/s) of the track speeds for the ICR set ``params``
    = ``(x_icr, y_icr_l, y_icr_r, alpha_l, alpha_r)`` (floats, or arrays that broadcast against the
    speeds): eqs. (4.1), (4.3)."""
    x_icr, y_l, y_r, a_l, a_r = params
    den = y_r - y_l  # < 0 for a valid set
    al = a_l * v_left
    ar = a_r * v_right
    v_x = (al * y_r - ar * y_l) / den  # eq. (4.3)
    omega = (al - ar) / den
    v_y = -x_icr * omega  # eq. (4.1)
    return v_x, v_y, omega


# ---------------------------------------------------------------------------------- the objective
class DriveSamples(NamedTuple):
    """A drive's samples (N,) each: time (s), the measured pose (m, m, rad) and the track speeds (m/s)."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    v_left: np.ndarray
    v_right: np.ndarray


class _WindowObjective:
    """The windowed pose-prediction cost of the module docstring, for a population of parameter sets."""

    def __init__(
        self,
        samples: DriveSamples,
        *,
        horizon_s: float,
        heading_weight_m: float,
        window_step_s: float,
        window_mask: np.ndarray | None = None,
    ) -> None:
        t, x, y, yaw, v_left, v_right = samples
        self.nfev = 0  # parameter sets evaluated
        t = t - t[0]  # keeps absolute (e.g. Unix) time stamps precise in the comparisons below
        self.dt = np.diff(t)
        # track speeds over each sampling interval (trapezoid: the speeds move between two samples)
        self.vl = 0.5 * (v_left[1:] + v_left[:-1])
        self.vr = 0.5 * (v_right[1:] + v_right[:-1])
        self.weight = heading_weight_m
        eps = 1e-9  # s, tolerance of the time comparisons
        last_start = t[-1] - horizon_s
        k = np.unique(np.searchsorted(t, np.arange(0.0, last_start + eps, window_step_s) - eps))
        k = k[t[k] <= last_start + eps]  # window starts: the first sample at or after each grid time
        if window_mask is not None:
            k = k[window_mask[k]]  # only the windows selected (e.g. those that excite the model)
        self.n_windows = int(k.size)
        if window_mask is not None and self.n_windows < MIN_WINDOWS:
            raise ConfigError(
                f"window_mask: {self.n_windows} windows of {horizon_s:g} s selected, at least {MIN_WINDOWS} "
                "are needed; record more turning or shorten the horizon"
            )
        if self.n_windows < MIN_WINDOWS:
            raise ConfigError(
                f"horizon_s: the log ({t[-1] - t[0]:.3g} s) holds {self.n_windows} windows of "
                f"{horizon_s:g} s, at least {MIN_WINDOWS} are needed; record longer or shorten the horizon"
            )
        fr = np.asarray(CHECKPOINTS)
        targets = t[k, None] + fr[None, :] * horizon_s  # (n_windows, n_checkpoints), s
        j = np.minimum(np.searchsorted(t, targets - eps), t.size - 1)  # first sample at/after the target
        self.k, self.j = k, j
        yaw_u = np.unwrap(yaw)
        c, s = np.cos(yaw[k])[:, None], np.sin(yaw[k])[:, None]
        dx, dy = x[j] - x[k, None], y[j] - y[k, None]
        self.meas_dx = c * dx + s * dy  # measured displacement in the window's start frame, m
        self.meas_dy = -s * dx + c * dy
        self.meas_dyaw = yaw_u[j] - yaw_u[k, None]  # rad

    def errors(self, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Prediction errors ``(e_x, e_y, e_yaw)`` of shape (S, n_windows, n_checkpoints) for the
        parameter sets ``theta`` of shape (5, S); m, m, rad."""
        v_x, v_y, omega = body_velocities(tuple(row[:, None] for row in theta), self.vl, self.vr)
        wdt = omega * self.dt
        n_s = theta.shape[1]
        big_omega = np.zeros((n_s, self.dt.size + 1))
        np.cumsum(wdt, axis=1, out=big_omega[:, 1:])
        mid = big_omega[:, :-1] + 0.5 * wdt  # midpoint heading of each interval, eq. (4.8)
        c, s = np.cos(mid), np.sin(mid)
        px = np.zeros_like(big_omega)
        py = np.zeros_like(big_omega)
        np.cumsum((v_x * c - v_y * s) * self.dt, axis=1, out=px[:, 1:])
        np.cumsum((v_x * s + v_y * c) * self.dt, axis=1, out=py[:, 1:])
        k, j = self.k, self.j
        ok = big_omega[:, k, None]
        ck, sk = np.cos(ok), np.sin(ok)
        dpx = px[:, j] - px[:, k, None]
        dpy = py[:, j] - py[:, k, None]
        e_x = self.meas_dx - (ck * dpx + sk * dpy)
        e_y = self.meas_dy - (-sk * dpx + ck * dpy)
        e_yaw = self.meas_dyaw - (big_omega[:, j] - ok)
        e_yaw = (e_yaw + math.pi) % (2.0 * math.pi) - math.pi
        return e_x, e_y, e_yaw

    def __call__(self, theta: np.ndarray) -> np.ndarray | float:
        """Cost (m²) of ``theta``: shape (5,) → float, (5, S) → (S,)."""
        single = theta.ndim == 1
        th = theta[:, None] if single else theta
        self.nfev += th.shape[1]
        e_x, e_y, e_yaw = self.errors(th)
        cost = np.mean(e_x * e_x + e_y * e_y + (self.weight * e_yaw) ** 2, axis=(1, 2))
        return float(cost[0]) if single else cost

    def rms(self, params: ICRParams) -> tuple[float, float]:
        """RMS position (m) and heading (rad) error at the end of the windows for ``params``."""
        e_x, e_y, e_yaw = self.errors(np.asarray(params.as_tuple())[:, None])
        ex, ey, eyaw = e_x[0, :, -1], e_y[0, :, -1], e_yaw[0, :, -1]
        return float(np.sqrt(np.mean(ex * ex + ey * ey))), float(np.sqrt(np.mean(eyaw * eyaw)))


# ---------------------------------------------------------------------------------- linear estimate
def _params_from_linear(a1: float, a2: float, b1: float, b2: float, x_icr: float) -> ICRParams | None:
    """Invert eq. (4.3)'s linear form (module docstring); None if the result is not a valid ICR set."""
    if abs(b1) < 1e-9 or abs(b2) < 1e-9:
        return None
    y_r, y_l = a1 / b1, a2 / b2
    den = y_r - y_l
    try:
        return ICRParams(x_icr, y_l, y_r, b1 * den, -b2 * den)
    except GeronaError:
        return None


def linear_icr_estimate(
    t: Any, x: Any, y: Any, yaw: Any, v_left: Any, v_right: Any, *, span_s: float = 0.2
) -> ICRParams | None:
    """Linear least-squares ICR estimate from finite-differenced body velocities (module docstring).

    Body velocities are taken over spans of ``span_s`` (s, default 0.2: longer spans average the pose
    noise, shorter ones the chord error): ``v = R(−yaw_mid)(p(t+span) − p(t))/span`` and
    ``ω = Δyaw/span``, regressed on the track speeds averaged over the same span (eq. 4.3):
    ``v_x ~ [V_l, V_r]``, ``ω ~ [V_l, V_r]``, then ``v_y ~ −x_icr·ω̂`` with ``ω̂`` the fitted yaw rate.

    Returns:
        The estimate, or None if it is not a valid ICR set (e.g. ``y_icr_l <= y_icr_r`` or an alpha
        outside (0, 1.5]: the data are too noisy or poorly excited for the linear estimate).

    Raises:
        ConfigError: bad data (see :func:`identify_icr`) or a non-positive ``span_s``.
    """
    span_s = _positive("span_s", span_s)
    t, x, y, yaw, vl, vr = _check_log(t, x, y, yaw, v_left, v_right)
    return _linear(t, x, y, yaw, vl, vr, span_s)


def _linear(
    t: np.ndarray,
    x: np.ndarray,
    y: np.ndarray,
    yaw: np.ndarray,
    vl: np.ndarray,
    vr: np.ndarray,
    span_s: float,
) -> ICRParams | None:
    k = np.arange(t.size)
    j = np.searchsorted(t, t + span_s)
    ok = j < t.size
    k, j = k[ok], j[ok]
    if k.size < 10:
        raise ConfigError(f"span_s: {span_s:g} s is too long for a log of {t[-1] - t[0]:.3g} s")
    yaw_u = np.unwrap(yaw)
    span = t[j] - t[k]
    dyaw = yaw_u[j] - yaw_u[k]
    mid = yaw_u[k] + 0.5 * dyaw
    dx, dy = x[j] - x[k], y[j] - y[k]
    v_x = (np.cos(mid) * dx + np.sin(mid) * dy) / span
    v_y = (-np.sin(mid) * dx + np.cos(mid) * dy) / span
    omega = dyaw / span

    def span_mean(v: np.ndarray) -> np.ndarray:  # trapezoid mean of a track speed over [t_k, t_j]
        integral = np.concatenate(([0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * np.diff(t))))
        return (integral[j] - integral[k]) / span

    a_mat = np.column_stack((span_mean(vl), span_mean(vr)))
    (a1, a2), *_ = np.linalg.lstsq(a_mat, v_x, rcond=None)
    (b1, b2), *_ = np.linalg.lstsq(a_mat, omega, rcond=None)
    omega_hat = a_mat @ np.array([b1, b2])
    den = float(omega_hat @ omega_hat)
    x_icr = -float(omega_hat @ v_y) / den if den > 0.0 else 0.0
    return _params_from_linear(float(a1), float(a2), float(b1), float(b2), x_icr)


__all__ = [
    "CHECKPOINTS",
    "DEFAULT_BOUNDS",
    "DEFAULT_HEADING_WEIGHT_M",
    "DEFAULT_HORIZON_S",
    "DEFAULT_WINDOW_STEP_S",
    "MIN_EXCITATION",
    "MIN_SAMPLES",
    "MIN_WINDOWS",
    "PARAM_NAMES",
    "DriveSamples",
    "body_velocities",
    "linear_icr_estimate",
]
