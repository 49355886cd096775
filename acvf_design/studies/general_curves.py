"""The general-curves study: the proposed law on a circle, an ellipse, a Cassini oval and a figure-eight.

:func:`general_curves_table` flies each curve counter-clockwise and clockwise from a start outside it
(30 s, RK4 at 1 ms, v_a = 10 m/s, wind 5 m/s toward 30°, k = 0.12, eta = 1, eps = 1: the set-up of
``docs/curves.md``) and returns one row per run, with the prototype's Table A values beside
ours where it has them, and a figure of the trajectories over the curves.

Settling is measured on the error e the law itself uses (|e| <= 0.2 m from then on): for the implicit
curves that is the normalised error ``s phi/|grad phi|`` -- the first-order distance to the curve, not the
true distance -- and for the parametric figure-eight it is the signed distance to the closest point.
The prototype measured the true distance (a KD-tree on 400,000 curve points), so its settling times
are a sanity range, not a target.

:func:`curve_checks` adds what is not simulation: the best-found minimum effort (a local optimum of the OCP) beside the proposed law on the
circle and the ellipse (settle-by = the law's settling time, same 30 s effort), the verification verdicts
(φ²/2 on the three implicit curves, e²/2 on the figure-eight, the guard regions excluded and named, the
normalised e²/2 shown growing near the Cassini saddle) and the baselines flown on the curve scenarios.

The table is :mod:`acvf_design.studies.curve_table`, the checks :mod:`acvf_design.studies.curve_checks`; this module
registers the study (``general_curves``, :func:`general_curves`) and keeps their names importable from here.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from acvf_design.studies.curve_checks import BASELINE_SCENARIOS, OCP_CURVES, VERIFY_CURVES, CurveChecks, curve_checks, plot_curve_checks
from acvf_design.studies.curve_table import (
    DT_S,
    DURATION_S,
    PROTOTYPE_SOURCE,
    CurveCase,
    GeneralCurvesResult,
    curve_cases,
    general_curves_table,
    plot_general_curves,
    rows_markdown,
)
from acvf_design.studies.ocp_gap import default_intervals
from acvf_design.studies.registry import StudyResult, register

#: Spacing (s) of the recorded curve runs behind the figure, the flags and the warm starts (the metrics stay at every step).
HISTORY_DT = 0.01
#: Sobol samples of each verification check on curves.
VERIFY_SAMPLES = 2**14

#: Nested row fields written as ``key.field`` CSV columns (left out where ``None``).
_NESTED = ("start", "flags", "prototype")


@register("general_curves")
def general_curves(
    duration: float | None = None,
    dt: float | None = None,
    directions: Sequence[str] = ("ccw", "cw"),
    checks: bool = True,
    samples: int = VERIFY_SAMPLES,
    baselines: bool = True,
    progress: bool | None = None,
    history_dt: float | None = HISTORY_DT,
) -> StudyResult:
    """General curves: the proposed law on a circle, an ellipse, a Cassini oval and a figure-eight, and the checks on curves.

    The best-found effort uses :func:`~acvf_design.studies.ocp_gap.default_intervals` shooting intervals (750 over 30 s), as the report.

    Parameters
    ----------
    duration, dt
        Horizon and RK4 step (s); default :data:`~acvf_design.studies.curve_table.DURATION_S` and
        :data:`~acvf_design.studies.curve_table.DT_S`.
    directions
        ``"ccw"`` and/or ``"cw"``.
    checks
        Add :func:`curve_checks` (the best-found effort, the verification verdicts and, with ``baselines``, the baselines).
    samples
        Sobol samples of each verification check.
    baselines
        With ``checks``, also fly every law on the shipped curve scenarios.
    progress
        tqdm bars on stderr (default: when stderr is a terminal).
    history_dt
        Spacing (s) of the recorded histories (None: every step).

    Returns
    -------
    StudyResult
        ``general_curves.json`` (the rows and the checks), one CSV row per curve and direction, and the figures
        ``general_curves`` and ``general_curves_checks``.

    Examples
    --------
    >>> result = general_curves(duration=0.2, directions=("ccw",), checks=False, progress=False)
    >>> [row["curve"] for row in result.rows][:2]
    ['circle R = 50 m', 'ellipse 80 x 40 m']
    >>> result.close()
    """
    horizon = DURATION_S if duration is None else float(duration)
    step = DT_S if dt is None else float(dt)
    table = general_curves_table(directions=directions, duration=horizon, dt=step, progress=progress, history_dt=history_dt)
    figures: dict[str, Any] = {"general_curves": table.figure}
    data: dict[str, Any] = {"study": "general_curves", "duration": horizon, "dt": step, "rows": table.rows, "checks": None}
    if checks:
        result = curve_checks(
            table,
            directions=directions,
            intervals=default_intervals(horizon),
            samples=samples,
            baselines=baselines,
            duration=horizon,
            dt=step,
            progress=progress,
        )
        data["checks"] = result.to_dict()
        figures["general_curves_checks"] = result.figure
    return StudyResult("general_curves", data, [_flat(row) for row in table.rows], figures)


def _flat(row: dict[str, Any]) -> dict[str, Any]:
    """One CSV row: nested dicts (start, flags, prototype) as ``key.field`` columns."""
    out: dict[str, Any] = {}
    for key, value in row.items():
        if isinstance(value, dict):
            out.update({f"{key}.{name}": item for name, item in value.items()})
        elif not (value is None and key in _NESTED):
            out[key] = value
    return out


__all__ = [
    "BASELINE_SCENARIOS",
    "DT_S",
    "DURATION_S",
    "HISTORY_DT",
    "OCP_CURVES",
    "PROTOTYPE_SOURCE",
    "VERIFY_CURVES",
    "VERIFY_SAMPLES",
    "CurveCase",
    "CurveChecks",
    "GeneralCurvesResult",
    "curve_cases",
    "curve_checks",
    "general_curves",
    "general_curves_table",
    "plot_curve_checks",
    "plot_general_curves",
    "rows_markdown",
]
