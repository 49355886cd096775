"""On a 6-DoF airframe: the Table I scenario scaled to an airframe's speed, every law flown on JSBSim and kinematically.

``sixdof_table1``: the paper's Table I scenario (y = 10 sin(0.05x), start (−100, −20) m, 90°, 5 m/s wind
toward 30°) scaled from 10 m/s to the airframe's airspeed by s = (V/10)² with the gains scaled for dynamic
similarity (:mod:`acvf_design.sixdof.scaling`), flown by every law with its defaults on JSBSim (J3Cub at
25 m/s, light turbulence by default) and on the bank-limited kinematic model from the same start. The
finding is computed from the numbers: which laws settle in both models, whether the kinematic ranking by
settling time survives, and how the steady error grows.

``sixdof_sec6``: the paper's Sec. VI experiment with the reduced-order multirotor
(:mod:`acvf_design.sixdof.multirotor`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from acvf_design.laws import law_names
from acvf_design.sim.scenarios import load_scenario
from acvf_design.sixdof.guided_flight import FlightSetup, fly
from acvf_design.sixdof.multirotor import Multirotor, simulate_multirotor
from acvf_design.studies.registry import StudyResult, register


def table1_setup() -> dict[str, Any]:
    """The shipped Table I scenario, designed for 10 m/s: its path, start (course in degrees) and wind (speed, degrees).

    Returns
    -------
    dict
        ``path``, ``start`` ``(x, y, chi_deg)`` and ``wind`` ``(speed m/s, direction deg)``.

    Examples
    --------
    >>> table1_setup()
    {'path': '10*sin(0.05*x)', 'start': (-100.0, -20.0, 90.0), 'wind': (5.0, 30.0)}
    """
    sc = load_scenario("table1")
    x, y, chi = sc.start
    return {
        "path": sc.path,
        "start": (x, y, round(math.degrees(chi), 9)),
        "wind": (sc.model.wind_speed, round(math.degrees(sc.model.wind_direction), 9)),
    }

#: Horizon of the Table I run on the airframe (s), and the laws its figure draws (the table has every law flown).
DURATION_S = 40.0
FIGURE_LAWS = ("proposed", "nelson", "lqr")
#: Horizon of the Sec. VI experiment (s).
SEC6_DURATION_S = 30.0
#: The metrics compared, kinematic vs 6-DoF.
COMPARED = (
    "settling_time_2m_s",
    "settling_time_5m_s",
    "rms_after_settling_m",
    "max_after_settling_m",
    "rms_final_third_m",
    "max_final_third_m",
    "bank_saturation_fraction",
    "peak_bank_deg",
)


def _spearman(a: Sequence[float], b: Sequence[float]) -> float | None:
    if len(a) < 3:
        return None
    ra, rb = np.argsort(np.argsort(a)), np.argsort(np.argsort(b))
    if np.std(ra) == 0 or np.std(rb) == 0:
        return None
    return float(np.corrcoef(ra, rb)[0, 1])


def carry_over(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """How far the kinematic conclusions carry over, computed from the rows: settling in both, ranking, steady error.

    Parameters
    ----------
    rows
        One row per law of :func:`sixdof_table1` (``kinematic_*`` beside ``sixdof_*`` metrics).

    Returns
    -------
    dict
        The laws settled in both models or in one, the rank correlation of the settling times, the fastest law of each
        model, the settling delays, the steady errors and a ``statement`` built from them.

    Examples
    --------
    >>> row = {"law": "proposed", "kinematic_settling_time_2m_s": 9.0, "sixdof_settling_time_2m_s": 11.0,
    ...        "kinematic_rms_final_third_m": 0.1, "sixdof_rms_final_third_m": 0.6}
    >>> carry_over([row])["statement"]
    '1 of 1 laws settle to ±2 m in both models; the 6-DoF settling time differs from the kinematic one by +2.0 to +2.0 s; the fastest kinematic law (proposed) is also the fastest on the airframe; for those, the steady error (RMS over the last third) is 0.60–0.60 m on the airframe against at most 0.10 m kinematically.'
    """
    both = [r for r in rows if r["kinematic_settling_time_2m_s"] is not None and r["sixdof_settling_time_2m_s"] is not None]
    kin_only = [r["law"] for r in rows if r["kinematic_settling_time_2m_s"] is not None and r["sixdof_settling_time_2m_s"] is None]
    six_only = [r["law"] for r in rows if r["kinematic_settling_time_2m_s"] is None and r["sixdof_settling_time_2m_s"] is not None]
    rho = _spearman([r["kinematic_settling_time_2m_s"] for r in both], [r["sixdof_settling_time_2m_s"] for r in both])
    best_kin = min(both, key=lambda r: r["kinematic_settling_time_2m_s"])["law"] if both else None
    best_six = min(both, key=lambda r: r["sixdof_settling_time_2m_s"])["law"] if both else None
    delays = [r["sixdof_settling_time_2m_s"] - r["kinematic_settling_time_2m_s"] for r in both]
    steady_six = [r["sixdof_rms_final_third_m"] for r in both]
    steady_kin = [r["kinematic_rms_final_third_m"] for r in both]
    parts = [f"{len(both)} of {len(rows)} laws settle to ±2 m in both models"]
    if kin_only:
        parts.append(f"{', '.join(kin_only)} settle kinematically but not on the airframe")
    if six_only:
        parts.append(f"{', '.join(six_only)} settle on the airframe but not kinematically")
    if delays:
        parts.append(f"the 6-DoF settling time differs from the kinematic one by {min(delays):+.1f} to {max(delays):+.1f} s")
    if rho is not None:
        parts.append(f"the ranking by settling time has Spearman ρ = {rho:.2f} between the models")
    if best_kin is not None:
        same = "is also" if best_kin == best_six else f"is not ({best_six} is)"
        parts.append(f"the fastest kinematic law ({best_kin}) {same} the fastest on the airframe")
    if steady_six:
        parts.append(
            f"for those, the steady error (RMS over the last third) is {min(steady_six):.2f}–{max(steady_six):.2f} m on the airframe "
            f"against at most {max(steady_kin):.2f} m kinematically"
        )
    return {
        "settled_both": [r["law"] for r in both],
        "settled_kinematic_only": kin_only,
        "settled_sixdof_only": six_only,
        "spearman_settling": rho,
        "fastest_kinematic": best_kin,
        "fastest_sixdof": best_six,
        "settling_delay_s": {"min": min(delays), "max": max(delays)} if delays else None,
        "steady_rms_sixdof_m": {"min": min(steady_six), "max": max(steady_six)} if steady_six else None,
        "steady_rms_kinematic_max_m": max(steady_kin) if steady_kin else None,
        "statement": "; ".join(parts) + ".",
    }


@register("sixdof_table1")
def sixdof_table1(
    laws: Sequence[str] | None = None,
    aircraft: str = "J3Cub",
    airspeed: float = 25.0,
    duration: float = DURATION_S,
    turbulence: str = "light",
    seed: int = 1,
    dt: float | None = None,
    figure_laws: Sequence[str] | None = FIGURE_LAWS,
) -> StudyResult:
    """Table I scaled to the airframe's speed: every law on JSBSim and kinematically, with the carry-over finding.

    Parameters
    ----------
    laws
        Laws to fly (None: every registered law).
    aircraft
        JSBSim aircraft.
    airspeed
        Airspeed (m/s) the scenario is scaled to.
    duration
        Horizon (s).
    turbulence
        Dryden turbulence level (``"none"``, ``"light"``, ...).
    seed
        Seed of the turbulence.
    dt
        Not used (the kinematic step is the 6-DoF layer's); accepted for the study command line.
    figure_laws
        The laws drawn in the figure (None: every law flown; a law not flown is left out).

    Returns
    -------
    StudyResult
        One row per law (kinematic beside 6-DoF metrics), the carry-over finding and the figure ``sixdof_table1``.

    Examples
    --------
    >>> result = sixdof_table1(laws=["proposed"], duration=2.0, turbulence="none")
    >>> [row["law"] for row in result.rows], result.data["scenario"]["scale"] > 1
    (['proposed'], True)
    """
    del dt  # the kinematic step is the 6-DoF layer's (KINEMATIC_DT); accepted for the study command line
    table1 = table1_setup()
    setup = FlightSetup(
        aircraft=aircraft,
        airspeed=airspeed,
        wind_speed=table1["wind"][0],
        wind_direction=math.radians(table1["wind"][1]),
        duration=duration,
        turbulence=turbulence,
        seed=seed,
    )
    x0, y0, chi_deg = table1["start"]
    rows: list[dict[str, Any]] = []
    runs = []
    for law in laws or law_names():
        r = fly(table1["path"], law, (x0, y0, math.radians(chi_deg)), setup, scale="auto")
        runs.append(r)
        row: dict[str, Any] = {"law": r.law}
        for key in COMPARED:
            row[f"kinematic_{key}"] = getattr(r.kinematic, key)
            row[f"sixdof_{key}"] = getattr(r.sixdof, key)
        for key in ("altitude_excursion_m", "airspeed_excursion_mps", "peak_sideslip_deg"):
            row[f"sixdof_{key}"] = getattr(r.sixdof, key)
        row["wall_time_s"] = r.wall_time_s
        rows.append(row)
    data = {
        "scenario": {**table1, "scaled_path": runs[0].path, "scale": runs[0].scale, "notes": list(runs[0].notes)},
        "setup": setup.to_dict(),
        "rows": rows,
        "carry_over": carry_over(rows),
        "runs": [r.to_dict() for r in runs],
    }
    drawn = [r for r in runs if figure_laws is None or r.law in figure_laws] or runs[:1]
    return StudyResult("sixdof_table1", data, rows, {"sixdof_table1": _figure(drawn)})


def _figure(runs: list[Any]) -> Any:
    import matplotlib.pyplot as plt

    n = len(runs)
    fig, axes = plt.subplots(n, 3, figsize=(15, 3.0 * n), constrained_layout=True, squeeze=False)
    for r, row in zip(runs, axes, strict=True):
        r.plot(row)
    return fig


@register("sixdof_sec6")
def sixdof_sec6(law: str = "proposed", bandwidth: float = 2.0, duration: float = SEC6_DURATION_S, dt: float | None = None) -> StudyResult:
    """The paper's Sec. VI experiment: the law's reference on y = 0.8 sin(πx) at 0.3 m/s, tracked by a multirotor model.

    Parameters
    ----------
    law
        The law generating the reference.
    bandwidth
        Position bandwidth ω_n of the closed-loop multirotor (rad/s).
    duration
        Horizon (s).
    dt
        Step (s); default 0.01.

    Returns
    -------
    StudyResult
        The tracking metrics and the figure ``sixdof_sec6``.

    Examples
    --------
    >>> result = sixdof_sec6(duration=1.0)
    >>> sorted(result.figures)
    ['sixdof_sec6']
    >>> result.close()
    """
    r = simulate_multirotor(law, Multirotor(bandwidth=bandwidth), duration=duration, dt=dt or 0.01)
    return StudyResult("sixdof_sec6", r.to_dict(), [r.to_dict() | {"vehicle": None}], {"sixdof_sec6": r.plot()})


__all__ = ["COMPARED", "DURATION_S", "FIGURE_LAWS", "SEC6_DURATION_S", "carry_over", "sixdof_sec6", "sixdof_table1", "table1_setup"]
