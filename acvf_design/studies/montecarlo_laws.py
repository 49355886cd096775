"""The per-law Monte Carlo study: every law from the same random starts in calm air and in the stability map's winds.

:func:`acvf_design.analysis.montecarlo.monte_carlo_laws` on the Table I sinusoid (v_a = 10 m/s), the
stability map's start box (x ∈ [−100, 100] m, e ∈ [−40, 40] m, every course; seed 7), winds 0 and 5 and
8 m/s toward 0°, 90° and 180°, once in the paper's model and once with a 45° bank limit. Writes
``montecarlo_laws.json`` and one ECDF figure per model.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from acvf_design.analysis.montecarlo import monte_carlo_laws
from acvf_design.sim.model import Model
from acvf_design.sim.scenarios import load_scenario
from acvf_design.studies.registry import StudyResult, register

#: Laws, start box, seed and winds (speed m/s, direction deg) of the study.
LAWS = ("proposed", "nelson", "npfg", "gvf", "l1")
BOX = {"x": (-100.0, 100.0), "e": (-40.0, 40.0), "chi": (-math.pi, math.pi)}
SEED = 7
WINDS = ((0.0, 0.0), (5.0, 0.0), (5.0, 90.0), (5.0, 180.0), (8.0, 0.0), (8.0, 90.0), (8.0, 180.0))


@register("montecarlo_laws")
def montecarlo_laws_study(
    laws: Sequence[str] = LAWS,
    starts: int = 16,
    duration: float | None = None,
    dt: float | None = None,
    bank_limits_deg: Sequence[float | None] = (None, 45.0),
) -> StudyResult:
    """Every law from the same starts in the same winds, per model (no bank limit, 45°): fraction settled and why starts fail."""
    sc = load_scenario("table1")
    winds = [(v, math.radians(d)) for v, d in WINDS]
    payload: dict[str, Any] = {"models": []}
    figures: dict[str, Any] = {}
    rows = []
    for bank in bank_limits_deg:
        model = Model(sc.model.airspeed, 0.0, 0.0, bank_limit=math.radians(bank) if bank is not None else None)
        mc = monte_carlo_laws(sc.path, laws, model, winds, BOX, n=starts, duration=duration or 20.0, dt=dt or 2e-3, seed=SEED)
        key = "paper" if bank is None else f"bank_{bank:g}"
        data = mc.to_dict()
        payload["models"].append({"key": key, **data})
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


__all__ = ["BOX", "LAWS", "SEED", "WINDS", "montecarlo_laws_study"]
