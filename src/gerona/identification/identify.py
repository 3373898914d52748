"""Offline identification of the skid-steer ICR parameters from a driven log (thesis §4.3.1).

The thesis identified ``(x_icr, y_icr_l, y_icr_r, alpha_l, alpha_r)`` of the Summit XL per terrain offline
with an evolutionary algorithm, as Mandow et al. (2007) did: drive the robot with varied track speeds,
log its pose and its track speeds, and search the parameters whose kinematic model, integrated from the
logged track speeds, best reproduces the logged poses. :func:`identify_icr` does that with
:func:`scipy.optimize.differential_evolution` (seeded, deterministic, polished with L-BFGS-B).

The objective, the identifiability of the five parameters and the linear initial estimate are described
in :mod:`gerona.identification.icr_objective` (which holds them); the excitation runs that produce a suitable
log, in :mod:`gerona.identification.excitation`. Every public name of those two modules is re-exported here.

Reference: A. Mandow, J. L. Martínez, J. Morales, J. L. Blanco, A. García-Cerezo, J. González,
"Experimental kinematics for wheeled skid-steer mobile robots", IROS 2007.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from scipy.optimize import differential_evolution

from gerona.errors import ConfigError
from gerona.identification.excitation import (
    DEFAULT_ROUGHNESS,
    ENCODER_NOISE_MPS,
    EXCITATION_ROUGHNESS,
    excitation_metadata,
    excitation_scenario,
    record_excitation,
)
from gerona.identification.icr_objective import (
    CHECKPOINTS,
    DEFAULT_BOUNDS,
    DEFAULT_HEADING_WEIGHT_M,
    DEFAULT_HORIZON_S,
    DEFAULT_WINDOW_STEP_S,
    MIN_EXCITATION,
    MIN_SAMPLES,
    MIN_WINDOWS,
    PARAM_NAMES,
    DriveSamples,
    _check_bounds,
    _check_log,
    _linear,
    _positive,
    _positive_int,
    _WindowObjective,
    linear_icr_estimate,
)
from gerona.robots import ICRParams

METHODS = ("differential_evolution", "linear")


@dataclass(frozen=True, slots=True)
class IdentificationResult:
    """The identified ICR parameters and the diagnostics of the fit.

    ``rms_position_m`` / ``rms_heading_rad``: RMS error of the predicted pose at the end of the windows
    (after ``horizon_s``), for ``params``; ``linear_*`` the same for the linear least-squares estimate
    ``linear`` (None when it was not a valid ICR set). ``cost`` is the objective (m²) at ``params``;
    ``nfev`` the objective evaluations (population members, polish included), ``nit`` the generations,
    ``wall_time_s`` the time of the whole identification.
    """

    params: ICRParams
    linear: ICRParams | None
    rms_position_m: float
    rms_heading_rad: float
    linear_rms_position_m: float | None
    linear_rms_heading_rad: float | None
    cost: float
    n_samples: int
    n_windows: int
    horizon_s: float
    method: str
    seed: int
    nfev: int
    nit: int
    wall_time_s: float
    success: bool
    message: str

    def to_dict(self) -> dict[str, Any]:
        """A flat JSON-ready dict: the five parameters by name, the fit errors, the diagnostics and
        ``linear`` (the linear estimate's parameters and fit errors, or None)."""
        d: dict[str, Any] = dict(zip(PARAM_NAMES, self.params.as_tuple(), strict=True))
        d.update(
            rms_position_m=self.rms_position_m,
            rms_heading_rad=self.rms_heading_rad,
            cost=self.cost,
            n_samples=self.n_samples,
            n_windows=self.n_windows,
            horizon_s=self.horizon_s,
            method=self.method,
            seed=self.seed,
            nfev=self.nfev,
            nit=self.nit,
            wall_time_s=self.wall_time_s,
            success=self.success,
            message=self.message,
        )
        lin: dict[str, float | None] | None = None
        if self.linear is not None:
            lin = dict(zip(PARAM_NAMES, self.linear.as_tuple(), strict=True))
            lin.update(rms_position_m=self.linear_rms_position_m, rms_heading_rad=self.linear_rms_heading_rad)
        d["linear"] = lin
        return d


# ---------------------------------------------------------------------------------- identification
def identify_icr(
    t: Any,
    x: Any,
    y: Any,
    yaw: Any,
    v_left: Any,
    v_right: Any,
    *,
    bounds: Sequence[Sequence[float]] = DEFAULT_BOUNDS,
    seed: int = 0,
    method: str = "differential_evolution",
    horizon_s: float = DEFAULT_HORIZON_S,
    heading_weight_m: float = DEFAULT_HEADING_WEIGHT_M,
    window_step_s: float = DEFAULT_WINDOW_STEP_S,
    popsize: int = 10,
    maxiter: int = 200,
    tol: float = 1e-3,
    polish: bool = True,
    window_mask: Any = None,
) -> IdentificationResult:
    """Identify the ICR parameters ``(x_icr, y_icr_l, y_icr_r, alpha_l, alpha_r)`` from a log (§4.3.1).

    Args:
        t: sample times, s, strictly increasing (any rate; 50 Hz in the simulator).
        x, y, yaw: the logged pose per sample, m, m, rad (world frame; yaw may wrap at ±π).
        v_left, v_right: the logged track speeds per sample, m/s (encoders).
        bounds: (low, high) per parameter in ``PARAM_NAMES`` order; default :data:`DEFAULT_BOUNDS`.
            ``y_icr_l`` must stay > 0, ``y_icr_r`` < 0, the alphas in (0, 1.5].
        seed: seed of the evolutionary search (same data and seed, same result).
        method: ``"differential_evolution"`` (default) or ``"linear"`` (the least-squares estimate only).
        horizon_s: prediction horizon of each window, s (default 1 s).
        heading_weight_m: weight of the heading error in the cost, m/rad (default 0.5).
        window_step_s: spacing of the window starts, s (default 0.1 s; at most one per sample).
        popsize: population size multiplier of differential evolution (``popsize × 5`` members).
        maxiter: maximum number of generations.
        tol: relative convergence tolerance of differential evolution.
        polish: finish with L-BFGS-B from the best member (default on).
        window_mask: None (every window) or a boolean per sample: the windows that start at a sample
            where it is True are fitted, the others left out (e.g. standstill and straight driving,
            `gerona.identification.windows`); at least ``MIN_WINDOWS`` must remain.

    Returns:
        An :class:`IdentificationResult` (frozen) with the parameters, the linear estimate and the fit
        errors at the horizon.

    Raises:
        ConfigError: fewer than ``MIN_SAMPLES`` samples, non-finite values, unequal lengths, non-monotonic
            ``t``, missing track speeds, a robot that never moved or never turned (not identifiable), a
            log shorter than ``MIN_WINDOWS`` windows, bad bounds, method or settings; also when
            ``method="linear"`` gives no valid ICR set.
    """
    wall0 = time.perf_counter()
    horizon_s, heading_weight_m, window_step_s, popsize, maxiter, tol = _check_settings(
        method, seed, horizon_s, heading_weight_m, window_step_s, popsize, maxiter, tol
    )
    box = _check_bounds(bounds)
    samples = DriveSamples(*_check_log(t, x, y, yaw, v_left, v_right))
    mask = _window_mask(window_mask, samples.t)
    objective = _WindowObjective(samples, horizon_s=horizon_s, heading_weight_m=heading_weight_m,
                                 window_step_s=window_step_s, window_mask=mask)  # fmt: skip
    linear = _linear(*samples, span_s=min(0.2, 0.5 * horizon_s))
    lin_rms = objective.rms(linear) if linear is not None else (None, None)
    if method == "linear":
        fit = _fit_linear(objective, linear)
    else:
        fit = _fit_evolution(objective, box, linear, seed, popsize, maxiter, tol, polish)
    rms_p, rms_h = objective.rms(fit.params)
    return IdentificationResult(
        fit.params, linear, rms_p, rms_h, lin_rms[0], lin_rms[1], fit.cost, int(samples.t.size),
        objective.n_windows, horizon_s, method, int(seed), fit.nfev, fit.nit, time.perf_counter() - wall0,
        fit.success, fit.message,
    )  # fmt: skip


def _check_settings(
    method: str, seed: Any, horizon_s: float, heading_weight_m: float, window_step_s: float, popsize: int,
    maxiter: int, tol: float,
) -> tuple[float, float, float, int, int, float]:  # fmt: skip
    """`identify_icr`'s settings, checked (ConfigError naming the setting): the horizon, heading weight,
    window step, population size, generations and tolerance."""
    if method not in METHODS:
        raise ConfigError(f"method: unknown {method!r}; choose one of {', '.join(METHODS)}")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise ConfigError(f"seed: must be an integer >= 0, got {seed!r}")
    return (
        _positive("horizon_s", horizon_s),
        _positive("heading_weight_m", heading_weight_m),
        _positive("window_step_s", window_step_s),
        _positive_int("popsize", popsize, 2),
        _positive_int("maxiter", maxiter),
        _positive("tol", tol),
    )


def _window_mask(window_mask: Any, t: np.ndarray) -> np.ndarray | None:
    """The windows to fit, one boolean per sample (None: all)."""
    if window_mask is None:
        return None
    mask = np.asarray(window_mask, dtype=bool)
    if mask.shape != t.shape:
        raise ConfigError(f"window_mask: {mask.size} values for {t.size} samples")
    return mask


class _Search(NamedTuple):
    """The outcome of a search: the parameters, the objective there, evaluations, generations, status."""

    params: ICRParams
    cost: float
    nfev: int
    nit: int
    success: bool
    message: str


def _fit_linear(objective: _WindowObjective, linear: ICRParams | None) -> _Search:
    """``method="linear"``: the least-squares estimate, which must be a valid ICR set."""
    if linear is None:
        raise ConfigError(
            "method: the linear least-squares estimate is not a valid ICR set for this log (too noisy "
            "or poorly excited); use method='differential_evolution'"
        )
    cost = float(objective(np.asarray(linear.as_tuple())))
    return _Search(linear, cost, 0, 0, True, "linear least squares")


def _fit_evolution(
    objective: _WindowObjective, box: tuple[tuple[float, float], ...], linear: ICRParams | None, seed: int,
    popsize: int, maxiter: int, tol: float, polish: bool,
) -> _Search:  # fmt: skip
    """Differential evolution over ``box``, started from the linear estimate (clipped into it) if valid."""
    x0 = None
    if linear is not None:
        lo, hi = np.array(box).T
        x0 = np.clip(np.asarray(linear.as_tuple()), lo, hi)
    res = differential_evolution(
        objective,  # type: ignore[arg-type]  # scipy-stubs: a vectorized objective returns an array
        box,  # type: ignore[arg-type]  # scipy-stubs: no sequence of (min, max) pairs (SciPy takes one)
        rng=int(seed),
        popsize=popsize,
        maxiter=maxiter,
        tol=tol,
        polish=polish,
        x0=x0,
        vectorized=True,
        updating="deferred",
    )
    params = ICRParams(*(float(v) for v in res.x))
    return _Search(params, float(res.fun), objective.nfev, int(res.nit), bool(res.success), str(res.message))

__all__ = [
    "CHECKPOINTS",
    "DEFAULT_BOUNDS",
    "DEFAULT_HEADING_WEIGHT_M",
    "DEFAULT_HORIZON_S",
    "DEFAULT_ROUGHNESS",
    "DEFAULT_WINDOW_STEP_S",
    "ENCODER_NOISE_MPS",
    "EXCITATION_ROUGHNESS",
    "METHODS",
    "MIN_EXCITATION",
    "MIN_SAMPLES",
    "MIN_WINDOWS",
    "PARAM_NAMES",
    "IdentificationResult",
    "excitation_metadata",
    "excitation_scenario",
    "identify_icr",
    "linear_icr_estimate",
    "record_excitation",
]
