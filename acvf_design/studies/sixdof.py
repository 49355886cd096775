"""On a 6-DoF airframe: the Table I scenario scaled to an airframe's speed, every law flown on JSBSim and kinematically.

``sixdof_table1``: the paper's Table I scenario (y = 10 sin(0.05x), start (−100, −20) m, 90°, 5 m/s wind
toward 30°) scaled from 10 m/s to the airframe's airspeed by s = (V/10)² with the gains scaled for dynamic
similarity (:mod:`acvf_design.sixdof.scaling`), flown by every law with its defaults on JSBSim (J3Cub at
25 m/s, light turbulence by default), on the bank-limited kinematic model and on the identified model (the
kinematic model with the roll dynamics identified on the airframe, :mod:`acvf_design.sixdof.identification`), all
from the same start. The findings are computed from the numbers: which laws settle in both models, whether
the kinematic ranking by settling time survives, how the steady error grows (:func:`carry_over`), and how
well each model predicts the airframe's settling (:func:`prediction_agreement`: Spearman ρ over every law and
the fraction of the laws settling on the airframe that a model puts within 15 %).

``sixdof_sec6``: the paper's Sec. VI experiment with the reduced-order multirotor
(:mod:`acvf_design.sixdof.multirotor`).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from acvf_design.laws import law_names
from acvf_design.sim.scenarios import load_scenario
from acvf_design.sixdof.guided_flight import FlightSetup, fly, identify_roll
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
        parts.append(f"over those {len(both)} laws the ranking by settling time has Spearman ρ = {rho:.2f} between the kinematic model and the airframe")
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


#: The models whose predictions are held against the airframe.
MODELS = ("kinematic", "predicted")
#: Item 4's targets: rank correlation of settling times, tolerance on a settling time, fraction of laws within it.
RHO_TARGET, WITHIN, FRACTION_TARGET = 0.8, 0.15, 0.8


def flight_row(result: Any) -> dict[str, Any]:
    """One flight as a flat row: ``law``, then ``kinematic_*``, ``predicted_*`` and ``sixdof_*`` metrics and behaviours.

    Parameters
    ----------
    result
        A :class:`~acvf_design.sixdof.outcome.FlightResult` (its kinematic or predicted run may be missing: ``None``).

    Returns
    -------
    dict
        ``law``; ``{model}_{metric}`` for the metrics of :data:`COMPARED`; the airframe's excursions; ``{model}_behaviour``
        (the behaviour's line) and ``{model}_behaviour_kind``; ``wall_time_s``.

    Examples
    --------
    >>> from acvf_design.sixdof.outcome import FlightResult, run_metrics
    >>> t = np.linspace(0.0, 4.0, 5)
    >>> h = {"t": t, "e": np.array([6.0, 3.0, 1.0, 0.5, 0.0]), "bank": np.zeros(5), "saturated": np.zeros(5, bool)}
    >>> r = FlightResult("0*x", "proposed", {}, (0.0, 0.0, 0.0), 1.0, (), FlightSetup(duration=4.0), {}, run_metrics(**h), None, h, None)
    >>> row = flight_row(r)
    >>> row["sixdof_settling_time_2m_s"], row["kinematic_settling_time_2m_s"], row["predicted_peak_bank_deg"]
    (1.5, None, None)
    """
    row: dict[str, Any] = {"law": result.law}
    runs = {"kinematic": result.kinematic, "predicted": result.predicted, "sixdof": result.sixdof}
    for key in COMPARED:
        for name, metrics in runs.items():
            row[f"{name}_{key}"] = None if metrics is None else getattr(metrics, key)
    for key in ("altitude_excursion_m", "airspeed_excursion_mps", "peak_sideslip_deg"):
        row[f"sixdof_{key}"] = getattr(result.sixdof, key)
    for name in runs:
        behaviour = result.behaviour.get(name)
        row[f"{name}_behaviour"] = None if behaviour is None else behaviour.line
        row[f"{name}_behaviour_kind"] = None if behaviour is None else behaviour.kind
    row["wall_time_s"] = result.wall_time_s
    return row


def rank_correlation(model: Sequence[float | None], airframe: Sequence[float | None]) -> float | None:
    """Spearman ρ (``scipy.stats.spearmanr``) of two lists of settling times, a run that never settles ranked last (tied).

    Parameters
    ----------
    model, airframe
        Settling times (s) per law, ``None`` where the run did not settle.

    Returns
    -------
    float or None
        ρ; ``None`` for fewer than three laws or a list whose ranks are all tied.

    Examples
    --------
    >>> rank_correlation([10.0, 20.0, None, 30.0], [12.0, 25.0, None, 28.0])
    1.0
    >>> rank_correlation([10.0, 20.0, 30.0], [None, None, None]) is None
    True
    """
    from scipy.stats import spearmanr

    a = [math.inf if v is None else float(v) for v in model]
    b = [math.inf if v is None else float(v) for v in airframe]
    if len(a) < 3 or len(set(a)) < 2 or len(set(b)) < 2:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rho = float(spearmanr(a, b).statistic)
    return rho if math.isfinite(rho) else None


def model_agreement(rows: Sequence[dict[str, Any]], model: str, band: str = "2m") -> dict[str, Any]:
    """How well ``model``'s settling times predict the airframe's, over the rows (one per law).

    Parameters
    ----------
    rows
        :func:`flight_row` rows.
    model
        ``"kinematic"`` or ``"predicted"``.
    band
        ``"2m"`` or ``"5m"``: the settling band.

    Returns
    -------
    dict
        ``spearman`` (over every law, :func:`rank_correlation`), ``spearman_settled_both`` (over the laws that
        settle on both), ``settled_airframe`` (laws), ``within`` (those the model settles within :data:`WITHIN`
        of the airframe's time), ``fraction_within`` and ``laws``.

    Examples
    --------
    >>> rows = [{"law": "a", "predicted_settling_time_2m_s": 10.0, "sixdof_settling_time_2m_s": 11.0},
    ...         {"law": "b", "predicted_settling_time_2m_s": 20.0, "sixdof_settling_time_2m_s": 30.0},
    ...         {"law": "c", "predicted_settling_time_2m_s": None, "sixdof_settling_time_2m_s": None}]
    >>> m = model_agreement(rows, "predicted")
    >>> m["spearman"], m["within"], m["fraction_within"]
    (1.0, ['a'], 0.5)
    """
    key = f"settling_time_{band}_s"
    pred = [r.get(f"{model}_{key}") for r in rows]
    six = [r.get(f"sixdof_{key}") for r in rows]
    both = [(p, a) for p, a in zip(pred, six, strict=True) if p is not None and a is not None]
    settled = [r for r, a in zip(rows, six, strict=True) if a is not None]
    within = [r["law"] for r, p, a in zip(rows, pred, six, strict=True) if a is not None and p is not None and abs(p - a) <= WITHIN * a]
    return {
        "spearman": rank_correlation(pred, six),
        "spearman_settled_both": rank_correlation([p for p, _ in both], [a for _, a in both]),
        "settled_both": len(both),
        "settled_airframe": [r["law"] for r in settled],
        "within": within,
        "fraction_within": len(within) / len(settled) if settled else None,
        "laws": len(rows),
    }


def _met(m: dict[str, Any]) -> bool:
    return m["spearman"] is not None and m["spearman"] >= RHO_TARGET and m["fraction_within"] is not None and m["fraction_within"] >= FRACTION_TARGET


def _better(a: dict[str, Any], b: dict[str, Any]) -> bool:
    """Whether ``a`` predicts better than ``b``: no worse on ρ and on the fraction within, better on one."""
    ra, rb = (-2.0 if m["spearman"] is None else m["spearman"] for m in (a, b))
    fa, fb = (-1.0 if m["fraction_within"] is None else m["fraction_within"] for m in (a, b))
    return ra >= rb and fa >= fb and (ra > rb or fa > fb)


def prediction_agreement(rows: Sequence[dict[str, Any]]) -> dict[str, Any]:
    """The kinematic and the identified model held against the airframe, settling to ±2 m (and ±5 m), with the targets.

    Parameters
    ----------
    rows
        :func:`flight_row` rows, one per law.

    Returns
    -------
    dict
        ``bands``: ``{"2m" | "5m": {"kinematic" | "predicted": model_agreement}}``; ``target`` (ρ, tolerance,
        fraction); ``target_met`` (the identified model at ±2 m meets both), ``target_met_kinematic``,
        ``predicted_better`` (the identified model no worse than the kinematic on ρ and the fraction and better on
        one, at ±2 m) and a ``statement`` built from them.

    Examples
    --------
    >>> rows = [{"law": n, "kinematic_settling_time_2m_s": k, "predicted_settling_time_2m_s": p, "sixdof_settling_time_2m_s": a}
    ...         for n, k, p, a in (("a", 10.0, 12.0, 12.5), ("b", 9.0, 20.0, 21.0), ("c", 30.0, None, None))]
    >>> agreement = prediction_agreement(rows)
    >>> agreement["target_met"], agreement["predicted_better"], agreement["bands"]["2m"]["predicted"]["spearman"]
    (True, True, 1.0)
    """
    bands = {band: {m: model_agreement(rows, m, band) for m in MODELS} for band in ("2m", "5m")}
    b2 = bands["2m"]
    met, met_kin, better = _met(b2["predicted"]), _met(b2["kinematic"]), _better(b2["predicted"], b2["kinematic"])
    rho = lambda v: "undefined" if v is None else f"{v:.2f}"  # noqa: E731
    pct = lambda m: "—" if m["fraction_within"] is None else f"{len(m['within'])} ({100 * m['fraction_within']:.0f} %)"  # noqa: E731
    parts = []
    for band in ("2m", "5m"):
        p, k = bands[band]["predicted"], bands[band]["kinematic"]
        parts.append(
            f"settling to ±{band[0]} m, over the {p['laws']} laws (a run that never settles ranked last): Spearman ρ with the airframe "
            f"{rho(p['spearman'])} for the identified model, {rho(k['spearman'])} for the kinematic one; of the "
            f"{len(p['settled_airframe'])} laws that settle on the airframe, {pct(p)} settle within {100 * WITHIN:.0f} % of its time on "
            f"the identified model, {pct(k)} on the kinematic one"
        )
    verdict = (
        f"The target (ρ ≥ {RHO_TARGET:g} and ≥ {100 * FRACTION_TARGET:.0f} % within {100 * WITHIN:.0f} %, settling to ±2 m) is "
        + ("met" if met else "not met")
        + " by the identified model"
        + (" and " if met_kin == met else ", while it is ")
        + ("met" if met_kin else "not met")
        + " by the kinematic one; the identified model predicts "
        + ("better than" if better else "no better than")
        + " the kinematic one."
    )
    return {
        "bands": bands,
        "target": {"spearman": RHO_TARGET, "within": WITHIN, "fraction_within": FRACTION_TARGET, "band": "2m"},
        "target_met": met,
        "target_met_kinematic": met_kin,
        "predicted_better": better,
        "statement": "; ".join(parts) + ". " + verdict,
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
        One row per law (:func:`flight_row`: kinematic, predicted and 6-DoF metrics), the identification, the
        carry-over finding, the prediction's agreement (:func:`prediction_agreement`) and the figures
        ``sixdof_table1`` and ``sixdof_identify`` (the roll fit).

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
    ident = identify_roll(setup)
    runs = [fly(table1["path"], law, (x0, y0, math.radians(chi_deg)), setup, scale="auto", predicted=ident) for law in laws or law_names()]
    rows = [flight_row(r) for r in runs]
    data = {
        "scenario": {**table1, "scaled_path": runs[0].path, "scale": runs[0].scale, "notes": list(runs[0].notes)},
        "setup": setup.to_dict(),
        "identification": ident.to_dict(history=False),
        "rows": rows,
        "carry_over": carry_over(rows),
        "prediction": prediction_agreement(rows),
        "runs": [r.to_dict() for r in runs],
    }
    drawn = [r for r in runs if figure_laws is None or r.law in figure_laws] or runs[:1]
    figures = {"sixdof_table1": _figure(drawn), "sixdof_identify": ident.plot()}
    return StudyResult("sixdof_table1", data, rows, figures)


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


__all__ = [
    "COMPARED",
    "DURATION_S",
    "FIGURE_LAWS",
    "MODELS",
    "SEC6_DURATION_S",
    "carry_over",
    "flight_row",
    "model_agreement",
    "prediction_agreement",
    "rank_correlation",
    "sixdof_sec6",
    "sixdof_table1",
    "table1_setup",
]
