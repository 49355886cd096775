"""The per-law Monte Carlo study: every law from the same random starts in calm air and in the stability map's winds.

:func:`acvf_design.analysis.montecarlo.monte_carlo_laws` on the Table I sinusoid (v_a = 10 m/s) or a
given path, from the stability map's start box (:data:`BOX`, seed :data:`SEED`), in calm air and in each wind of
:data:`WIND_SPEEDS` × :data:`WIND_DIRECTIONS_DEG`, once per model of :data:`MODELS` (the paper's, and a 45° bank
limit). Each start that has not settled by the horizon is flown to :data:`EXTEND` times the horizon and classified.
The report's Monte Carlo section calls :func:`monte_carlo_model` with these constants.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from acvf_design.analysis.montecarlo import LawsMonteCarlo, monte_carlo_laws
from acvf_design.paths import PathSpec
from acvf_design.sim.model import Model
from acvf_design.sim.scenarios import load_scenario
from acvf_design.studies.registry import StudyResult, register

#: Laws compared.
LAWS = ("proposed", "nelson", "npfg", "gvf", "l1")
#: The start box of the stability map: x and e (m), every course (rad).
BOX = {"x": (-100.0, 100.0), "e": (-40.0, 40.0), "chi": (-math.pi, math.pi)}
#: Seed of the scrambled Sobol starts.
SEED = 7
#: Starts per law and wind, and the horizon (s).
STARTS = 16
DURATION_S = 20.0
#: RK4 step (s) of these runs, and how many times the horizon an unsettled start is flown again.
DT = 5e-3
EXTEND = 3.0
#: Starts per law and wind whose failure is classified from their history (the rest are "unclassified").
HISTORIES = 1
#: Wind speeds (m/s) and directions (degrees, toward) of the study: calm air and each speed above 0 in each direction.
WIND_SPEEDS = (0.0, 5.0, 8.0)
WIND_DIRECTIONS_DEG = (0.0, 90.0, 180.0)
#: Bank limit (degrees) of the second model.
BANK_LIMIT_DEG = 45.0
#: The models: (key, label, bank limit in degrees or None).
MODELS: tuple[tuple[str, str, float | None], ...] = (
    ("paper", "the paper's model (no bank limit)", None),
    ("bank_limited", f"bank limit {BANK_LIMIT_DEG:g}°", BANK_LIMIT_DEG),
)


def winds(
    speeds: Sequence[float] = WIND_SPEEDS, directions_deg: Sequence[float] = WIND_DIRECTIONS_DEG, calm: bool = True
) -> list[tuple[float, float]]:
    """Calm air (with ``calm``) and every speed above 0 toward every direction, as (speed m/s, direction rad).

    Parameters
    ----------
    speeds
        Wind speeds (m/s); a 0 among them adds nothing beyond ``calm``.
    directions_deg
        Directions the air moves toward (degrees from +x).
    calm
        Put calm air first.

    Returns
    -------
    list of tuple of float
        ``(speed, direction)`` pairs, the direction in radians.

    Examples
    --------
    >>> winds((0.0, 5.0), (0.0, 180.0))
    [(0.0, 0.0), (5.0, 0.0), (5.0, 3.141592653589793)]
    """
    out = [(0.0, 0.0)] if calm else []
    return out + [(v, math.radians(d)) for v in speeds if v > 0 for d in directions_deg]


def monte_carlo_model(
    path: PathSpec | str,
    airspeed: float,
    laws: Sequence[str],
    wind_cases: Sequence[tuple[float, float]],
    bank_limit_deg: float | None,
    starts: int = STARTS,
    duration: float = DURATION_S,
    dt: float = DT,
) -> LawsMonteCarlo:
    """Every law of ``laws`` from the study's starts in every wind slower than ``airspeed``, in one vehicle model.

    Parameters
    ----------
    path
        The path (a spec or its text).
    airspeed
        Airspeed v_a (m/s); winds as fast or faster are left out.
    laws
        Law names, each flown with its own gains.
    wind_cases
        ``(speed m/s, direction rad)`` pairs, e.g. from :func:`winds`.
    bank_limit_deg
        Bank limit of the model (degrees), or None for the paper's model.
    starts
        Sobol starts per law and wind.
    duration
        Horizon (s).
    dt
        RK4 step (s).

    Returns
    -------
    LawsMonteCarlo
        The runs, their failure classes and what explains them.

    Examples
    --------
    >>> mc = monte_carlo_model("10*sin(0.05*x)", 10.0, ["proposed"], [(0.0, 0.0), (12.0, 0.0)], None, starts=1, duration=0.2)
    >>> mc.n, [r.wind.speed for r in mc.runs]  # the 12 m/s wind is faster than the airspeed: left out
    (1, [0.0])
    """
    model = Model(airspeed, 0.0, 0.0, bank_limit=math.radians(bank_limit_deg) if bank_limit_deg is not None else None)
    chosen = [w for w in wind_cases if w[0] < airspeed]
    return monte_carlo_laws(path, laws, model, chosen, BOX, n=starts, duration=duration, dt=dt, seed=SEED, extend=EXTEND, histories=HISTORIES)


@register("montecarlo_laws")
def montecarlo_laws_study(
    laws: Sequence[str] = LAWS,
    starts: int = STARTS,
    duration: float | None = None,
    dt: float | None = None,
    path: PathSpec | str | None = None,
    airspeed: float | None = None,
) -> StudyResult:
    """Every law from the same starts in the same winds, per model of :data:`MODELS`: fraction settled and why starts fail.

    Parameters
    ----------
    laws
        Law names.
    starts
        Sobol starts per law and wind.
    duration
        Horizon (s); default :data:`DURATION_S`.
    dt
        RK4 step (s); default :data:`DT`.
    path
        The path; default the Table I sinusoid.
    airspeed
        Airspeed (m/s); default the Table I scenario's.

    Returns
    -------
    StudyResult
        ``montecarlo_laws.json`` (``models``: each model's runs by key), one CSV row per model, law and wind, and one
        ECDF figure per model.

    Examples
    --------
    One row per model, law and wind of :func:`winds`:

    >>> len(MODELS) * len(winds())
    14
    """
    sc = load_scenario("table1")
    path = sc.path if path is None else path
    airspeed = sc.model.airspeed if airspeed is None else airspeed
    payload: dict[str, Any] = {"models": {}}
    figures: dict[str, Any] = {}
    rows = []
    for key, label, bank in MODELS:
        mc = monte_carlo_model(path, airspeed, laws, winds(), bank, starts, duration or DURATION_S, dt or DT)
        data = {**mc.to_dict(), "label": label}
        payload["models"][key] = data
        figures[f"montecarlo_laws_{key}"] = mc.plot()
        rows += [
            {
                "model": key,
                "law": r["law"],
                "wind": r["wind"]["label"],
                "settled_fraction": r["settled_fraction"],
                "unsettled": r["unsettled"],
                **{f"class_{c}": n for c, n in r["classes"].items()},
            }
            for r in data["runs"]
        ]
    return StudyResult("montecarlo_laws", payload, rows=rows, figures=figures)


__all__ = [
    "BANK_LIMIT_DEG",
    "BOX",
    "DT",
    "DURATION_S",
    "EXTEND",
    "HISTORIES",
    "LAWS",
    "MODELS",
    "SEED",
    "STARTS",
    "WIND_DIRECTIONS_DEG",
    "WIND_SPEEDS",
    "monte_carlo_model",
    "montecarlo_laws_study",
    "winds",
]
