"""The thesis's path-following experiments (chapter 4) with the numbers it reports, for ``gerona report``.

Each `Experiment` is one run set-up (scenario, controller configuration of `gerona.bench.fidelity`,
commanded speed, scenario changes) with the thesis's figures for it (SI units: m/s, m) and what we know of
any difference (``reasons``, per quantity or for the whole row). Where the thesis gives a mean speed but
not the commanded one, the commanded speed is chosen and the row says so.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

#: quantity key → (label, unit, scale from SI to the unit)
QUANTITIES: dict[str, tuple[str, str, float]] = {
    "mean_speed_mps": ("mean speed", "m/s", 1.0),
    "max_speed_mps": ("max speed", "m/s", 1.0),
    "mean_abs_error_m": ("mean error", "cm", 100.0),
    "max_error_m": ("max error", "cm", 100.0),
    "mean_error_m": ("mean signed error", "cm", 100.0),
    "std_error_m": ("error std", "cm", 100.0),
    "laps": ("laps", "", 1.0),
    "collisions": ("collisions", "", 1.0),
    "distance_m": ("distance", "m", 1.0),
}


@dataclass(frozen=True)
class Experiment:
    """One row group of the report: a set-up, the thesis's figures and the known reasons for differences.

    ``thesis`` maps a quantity of `QUANTITIES` to the thesis's value, or to ``(">", value)`` /
    ``("<", value)`` where the thesis gives a bound ("above 1 m"). ``quick``: part of ``--quick``.
    """

    id: str
    section: str
    title: str
    scenario: str
    config: str
    speed: float
    thesis: dict[str, Any]
    source: str
    changes: dict[str, Any] = field(default_factory=dict)
    reasons: dict[str, str] = field(default_factory=dict)
    quick: bool = True


_GRASS_ICR = [0.28, 0.39, -0.49, 0.9, 0.91]  # eq. (4.59)
_CORNERS = (
    "the field path's corner radius is not in the thesis: gerona's has 1 m corners, which HBZ's (4.33), "
    "without look-ahead, enters at ≈ 2.3 m/s"
)
_POSE = (
    "no pose-estimation error in simulation (ground truth); the thesis's came from pillar triangulation "
    "with a laser scanner (§4.9.1), whose error is in its figures"
)
_CLAMP = (
    "the original's default yaw-rate clamp 0.8 rad/s: ω = v·κ exceeds it in the corners, the robot runs "
    "wide and swings back (the thesis's 'critical oscillations')"
)

_RMP_CLAMP = (
    "through the RMP 440's nominal model (track 0.71 m, ICR spread 1.44 m) the original's 0.8 rad/s clamp "
    "lets it turn at ≤ 0.38 rad/s, a radius ≥ 5 m at 2 m/s (the oval's curves: 2.7 m); the thesis's RMP runs "
    "evidently used a larger limit, not reported (gerona's SLP comes close to the thesis there)"
)

#: Table 4.1's figures of the original laws (the rows of gerona's defaults are compared with them too)
_T41_FIGURES: dict[str, dict[str, Any]] = {
    "SLP": {"mean_speed_mps": 1.55, "max_speed_mps": 2.25, "mean_abs_error_m": 0.56, "max_error_m": 1.83},
    "PBR": {"mean_speed_mps": 1.94, "max_speed_mps": 2.29, "mean_abs_error_m": 0.83, "max_error_m": 3.61},
}


def _t41(row_id: str, what: str, config: str, reasons: dict[str, str]) -> Experiment:
    """A row of Table 4.1 (the grass field at 2 m/s) of ``config``, against the figures of its law."""
    figures = _T41_FIGURES[config.split()[0]]
    return Experiment(row_id, "Table 4.1", f"grass field, {what}", "summit_grass_field", config, 2.0, figures,
                      "Table 4.1", reasons=reasons)  # fmt: skip


def _t42(icr_set: str, v_mps: float, v_max_mps: float, e_m: float, e_max_m: float) -> Experiment:
    """A row of Table 4.2: HBZ on the vinyl lemniscate at 2 m/s with the controller's ICR set ``icr_set``;
    the thesis's mean and top speed, mean and largest error."""
    figures = {"mean_speed_mps": v_mps, "max_speed_mps": v_max_mps,
               "mean_abs_error_m": e_m, "max_error_m": e_max_m}  # fmt: skip
    return Experiment(f"t42_{icr_set}", "Table 4.2", f"vinyl lemniscate, HBZ with the {icr_set} set",
                      "summit_vinyl_lemniscate", "HBZ", 2.0, figures, "Table 4.2",
                      changes={"robot": {"controller_icr": icr_set}}, reasons={"*": _POSE})  # fmt: skip


#: §4.9.2's figures of the original laws on the RMP 440's oval (gerona's rows are compared with them too)
_RMP_OVAL_FIGURES: dict[str, dict[str, Any]] = {
    "SLP": {"mean_speed_mps": 1.53, "mean_abs_error_m": 0.384, "max_error_m": 1.3},
    "PBR": {"mean_speed_mps": 1.98, "mean_abs_error_m": 0.394, "max_error_m": 1.29},
}


def _rmp_oval(row_id: str, what: str, config: str, reasons: dict[str, str] | None = None) -> Experiment:
    """A row of §4.9.2 (the RMP 440's grass/dirt oval, v_n chosen: 2 m/s) of ``config``."""
    return Experiment(row_id, "§4.9.2 grass/dirt oval", f"RMP 440 oval, {what}, v_n chosen",
                      "rmp440_grass_dirt_oval", config, 2.0, _RMP_OVAL_FIGURES[config.split()[0]],
                      "§4.9.2, Fig. 4.18", reasons=reasons or {})  # fmt: skip



def _rmp_lemniscate(what: str, law: str, figures: dict[str, Any]) -> Experiment:
    """An original law's row of §4.9.2 on the RMP 440's grass/dirt lemniscate at 1.75 m/s (its clamp)."""
    return Experiment(f"rmp_lem_{law.lower()}", "§4.9.2 grass/dirt lemniscate", f"RMP 440 lemniscate, {what}",
                      "rmp440_grass_dirt_lemniscate", law, 1.75, figures, "§4.9.2, Fig. 4.21",
                      reasons={"*": _RMP_CLAMP}, quick=False)  # fmt: skip

EXPERIMENTS: tuple[Experiment, ...] = (
    # -- Table 4.1: the grass field -------------------------------------------------------------------------
    Experiment(
        "t41_hbz",
        "Table 4.1",
        "grass field, HBZ",
        "summit_grass_field",
        "HBZ",
        2.5,
        {"mean_speed_mps": 2.15, "max_speed_mps": 2.53, "mean_abs_error_m": 0.07, "max_error_m": 0.22},
        "Table 4.1",
        reasons={"max_error_m": _CORNERS},
    ),
    _t41("t41_slp", "SLP (original defaults)", "SLP",
         {"*": _CLAMP, "max_speed_mps": "the simulated base never exceeds v_n"}),
    _t41("t41_pbr", "PBR (original law, defaults)", "PBR", {
        "*": _CLAMP + "; the original law has no curvature feed-forward",
        "mean_speed_mps": "the printed offset puts M on the left track, which drives at v_n",
    }),
    _t41("t41_slp_g", "SLP (gerona's defaults)", "SLP (gerona)",
         {"*": "gerona's SLP turns up to the robot's 3 rad/s: no oscillation"}),
    _t41("t41_pbr_g", "PBR (gerona's defaults)", "PBR (gerona)",
         {"*": "gerona's PBR: 3 rad/s, curvature feed-forward, tread-speed output (REC): stable"}),
    # -- Table 4.2: HBZ on vinyl with three ICR sets ---------------------------------------------------------
    _t42("grass", 1.45, 1.96, 0.049, 0.448),
    _t42("vinyl", 1.34, 1.74, 0.045, 0.156),
    _t42("macadam", 1.41, 1.92, 0.046, 0.342),
    # -- §4.9.1 vinyl and macadam at higher speeds ----------------------------------------------------------
    Experiment(
        "vinyl_hbz_25",
        "§4.9.1 vinyl",
        "vinyl lemniscate, HBZ",
        "summit_vinyl_lemniscate",
        "HBZ",
        2.5,
        {"mean_speed_mps": 1.64, "max_speed_mps": 2.3, "mean_abs_error_m": 0.085, "max_error_m": 0.466},
        "§4.9.1, Fig. 4.12",
        reasons={"*": _POSE},
        quick=False,
    ),
    *(
        Experiment(f"vinyl_{law.lower()}_15", "§4.9.1 vinyl", f"vinyl lemniscate, {law} (original)",
                   "summit_vinyl_lemniscate", law, 1.5, {"max_error_m": (">", 1.0)}, "§4.9.1, Fig. 4.12",
                   quick=False)
        for law in ("SLP", "PBR")
    ),
    Experiment(
        "macadam_hbz_25",
        "§4.9.1 macadam",
        "macadam lemniscate, HBZ",
        "summit_macadam_lemniscate",
        "HBZ",
        2.5,
        {"mean_speed_mps": 1.68, "mean_abs_error_m": 0.183, "max_error_m": 0.951},
        "§4.9.1, Fig. 4.14",
        reasons={"*": "the scenario has the localisation jump of Fig. 4.13e; the thesis's run may not"},
    ),
    Experiment(
        "macadam_pbr_15",
        "§4.9.1 macadam",
        "macadam lemniscate, PBR (original)",
        "summit_macadam_lemniscate",
        "PBR",
        1.5,
        {"mean_speed_mps": 1.48, "mean_abs_error_m": 0.856, "max_error_m": 2.12},
        "§4.9.1, Fig. 4.14",
        reasons={"*": _CLAMP + "; the scenario has the localisation jump of Fig. 4.13e"},
        quick=False,
    ),
    # -- §4.9.2 Segway RMP 440 -------------------------------------------------------------------------------
    _rmp_oval("rmp_oval_slp", "SLP (original)", "SLP", {"*": _RMP_CLAMP}),
    _rmp_oval("rmp_oval_pbr", "PBR (original)", "PBR", {"*": _RMP_CLAMP}),
    _rmp_oval("rmp_oval_slp_g", "SLP (gerona's defaults)", "SLP (gerona)"),
    _rmp_oval("rmp_oval_pbr_g", "PBR (gerona's defaults)", "PBR (gerona)", {
        "*": "gerona's PBR (curvature feed-forward, tread output) is more accurate than the original"
    }),
    Experiment(
        "rmp_oval_hbz",
        "§4.9.2 grass/dirt oval",
        "RMP 440 oval, HBZ, v_n chosen",
        "rmp440_grass_dirt_oval",
        "HBZ",
        2.5,
        {"mean_speed_mps": 2.0, "mean_abs_error_m": 0.131, "max_error_m": 0.5},
        "§4.9.2, Fig. 4.18",
    ),
    _rmp_lemniscate("SLP (original)", "SLP",
                    {"mean_speed_mps": 1.36, "mean_abs_error_m": 0.421, "max_error_m": 1.1}),
    _rmp_lemniscate("PBR (original), v_n chosen", "PBR",
                    {"mean_speed_mps": 1.74, "mean_abs_error_m": 0.459, "max_error_m": 1.3}),
    Experiment(
        "rmp_lem_hbz",
        "§4.9.2 grass/dirt lemniscate",
        "RMP 440 lemniscate, HBZ, v_n chosen",
        "rmp440_grass_dirt_lemniscate",
        "HBZ",
        2.5,
        {"mean_speed_mps": 2.0, "mean_abs_error_m": 0.163},
        "§4.9.2, Fig. 4.22",
        quick=False,
    ),
    Experiment(
        "rmp_summit_params",
        "§4.9.2 robustness",
        "RMP 440 oval, HBZ with the Summit XL's grass set",
        "rmp440_grass_dirt_oval",
        "HBZ",
        1.0,
        {"mean_speed_mps": 0.81, "mean_abs_error_m": 0.059, "max_error_m": 0.193},
        "§4.9.2, Fig. 4.23",
        changes={"robot": {"controller_icr": _GRASS_ICR}},
        reasons={
            "*": (
                "the Summit XL's set (x_ICR 0.28 m) on the RMP 440 (0.6 m): HBZ's side-slip feed-forward "
                "misjudges every curve"
            )
        },
        quick=False,
    ),
    Experiment(
        "rmp_asphalt",
        "§4.9.2 old asphalt",
        "RMP 440 oval on asphalt with gravel, HBZ, v_n chosen",
        "rmp440_grass_dirt_oval",
        "HBZ",
        2.5,
        {"mean_speed_mps": 1.85, "mean_abs_error_m": 0.062, "max_error_m": 0.14},
        "§4.9.2, Fig. 4.27",
        changes={"terrain": {"name": "asphalt_gravel"}},
        reasons={
            "*": (
                "the oval is the grass/dirt one with its roughness (0.05); the asphalt run's path and ground "
                "are not given"
            )
        },
        quick=False,
    ),
    Experiment(
        "uneven_35",
        "§4.9.2 uneven ground",
        "RMP 440 uneven lemniscate, HBZ",
        "rmp440_uneven_lemniscate",
        "HBZ",
        3.5,
        {"mean_speed_mps": 3.12},
        "§4.9.2, Fig. 4.26",
    ),
    Experiment(
        "uneven_6",
        "§4.9.2 uneven ground",
        "RMP 440 uneven lemniscate, HBZ commanded faster than feasible",
        "rmp440_uneven_lemniscate",
        "HBZ",
        6.0,
        {"mean_speed_mps": 3.19, "max_speed_mps": 6.16},
        "§4.9.2, Fig. 4.26",
        reasons={
            "mean_speed_mps": (
                "the thesis's robot spent most of the run in (4.33)'s large-error branch (≈ 3 m/s, "
                "Fig. 4.26h), its errors from the ditch of the real ground; the simulated roughness is not "
                "calibrated to that ground (its slip spectrum is not measured)"
            ),
            "max_speed_mps": "speed from the true body velocity with the terrain's track slip on top",
        },
    ),
)


def experiment(experiment_id: str) -> Experiment:
    for e in EXPERIMENTS:
        if e.id == experiment_id:
            return e
    raise KeyError(experiment_id)
