"""The paper's reproduction: Table I and Figs. 3-5, as functions returning data and figures.

Each study returns a :class:`~acvf_design.studies.registry.StudyResult` (JSON-ready data, rows for a CSV
table, matplotlib figures) that :meth:`~acvf_design.studies.registry.StudyResult.write` saves atomically into a
folder; ``acvf study NAME`` and the report's Reproduction section call these functions. Every number comes from this
toolkit's simulator; the paper's published values are carried beside them (from the scenario files), never
substituted for them.

Each study is registered in :mod:`acvf_design.studies.registry`; :mod:`acvf_design.studies.catalog` names every
study, including the sensitivity studies of :mod:`acvf_design.studies.sensitivity` that explain the published
numbers that do not reproduce.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from acvf_design.analysis.compare import Comparison, compare
from acvf_design.sim.scenarios import load_scenario
from acvf_design.sim.simulate import SimResult, simulate
from acvf_design.studies.paper import FIG5_LAWS
from acvf_design.studies.registry import StudyResult, register

#: Tolerances of "reproduces" (the issue's acceptance: settling within 0.01 s, effort within 1 %).
SETTLING_TOLERANCE_S = 0.01
EFFORT_TOLERANCE = 0.01

#: History keys kept (every :data:`HISTORY_STRIDE_S`) in the data files of the figure studies.
FIGURE_KEYS = ("t", "x", "y", "chi", "e", "a_u")
HISTORY_STRIDE_S = 0.01


def history_sample(result: SimResult, stride_s: float = HISTORY_STRIDE_S, keys: Sequence[str] = FIGURE_KEYS) -> dict[str, list[float]]:
    """The run's histories every ``stride_s`` seconds (for redrawing a figure from the data file).

    The stride is counted in the history's own samples (every RK4 step, or every few on the kernel).

    Parameters
    ----------
    result
        The run.
    stride_s
        Spacing of the samples kept (s).
    keys
        The histories kept.

    Returns
    -------
    dict
        ``{key: list of float}``.

    Examples
    --------
    >>> import acvf_design as acvf
    >>> run = acvf.simulate("10*sin(0.05*x)", "proposed", (-100.0, -20.0, 1.5707963267948966), duration=0.1)
    >>> len(history_sample(run, 0.05, ("t", "e"))["t"])
    3
    """
    t = result.history["t"]
    spacing = float(t[1] - t[0]) if t.size > 1 else result.dt
    stride = max(1, int(round(stride_s / spacing)))
    return {key: result.history[key][::stride].tolist() for key in keys}


def _reproduces(metric: str, paper: float, ours: float | None) -> bool | None:
    if ours is None:
        return False
    if metric == "settling_time_s":
        return abs(ours - paper) <= SETTLING_TOLERANCE_S
    if metric == "control_effort":
        return abs(ours - paper) <= EFFORT_TOLERANCE * abs(paper)
    return None


@register("table1")
def table1(duration: float | None = None, dt: float | None = None, laws: Sequence[str] | None = FIG5_LAWS) -> StudyResult:
    """Table I: for each law, the paper's value (where published), the toolkit's value and the difference.

    A row "reproduces" when the settling time is within 0.01 s and the effort within 1 % of the paper's.
    The arcsine row is a RECONSTRUCTION (its formula is not available); it is marked as such.

    Parameters
    ----------
    duration
        Horizon (s); default the scenario's 15 s.
    dt
        RK4 step (s); default the scenario's.
    laws
        The laws (default the paper's three; None: every law of the scenario).

    Returns
    -------
    StudyResult
        Two rows per law (settling time, effort) and the figure ``table1_paper_vs_toolkit``.

    Examples
    --------
    >>> result = table1(duration=1.0, laws=["proposed"])
    >>> [(row["metric"], row["reproduces"]) for row in result.rows]
    [('settling_time_s', False), ('control_effort', False)]
    >>> result.close()
    """
    comparison = compare("table1", laws, duration=duration, dt=dt, histories=False)
    rows: list[dict[str, Any]] = []
    for row in comparison.rows:
        values = row.metrics.to_dict() if row.metrics is not None else {}
        for metric in ("settling_time_s", "control_effort"):
            paper = row.published.get(metric)
            ours = values.get(metric)
            rows.append(
                {
                    "law": row.law,
                    "reconstruction": row.reconstruction,
                    "metric": metric,
                    "paper": paper,
                    "toolkit": ours,
                    "difference": None if paper is None or ours is None else ours - paper,
                    "relative_difference": None if paper is None or ours is None else (ours - paper) / paper,
                    "reproduces": None if paper is None else _reproduces(metric, paper, ours),
                    "settled": values.get("settled"),
                    "error": row.error,
                }
            )
    data = {
        "study": "table1",
        "scenario": comparison.scenario.to_dict(),
        "duration": comparison.duration,
        "dt": comparison.dt,
        "tolerances": {"settling_time_s": SETTLING_TOLERANCE_S, "control_effort_relative": EFFORT_TOLERANCE},
        "note": "arcsine is a RECONSTRUCTION of [19] (formula not available); the paper's row is kept beside it",
        "rows": rows,
        "comparison": comparison.to_dict(),
    }
    return StudyResult("table1", data, rows, {"table1_paper_vs_toolkit": _table1_figure(comparison)})


def _table1_figure(comparison: Comparison) -> Any:
    import matplotlib.pyplot as plt

    published = [row for row in comparison.rows if row.published]
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for ax, metric, label in zip(axes, ("settling_time_s", "control_effort"), ("settling time (s)", "control effort (m²/s³)"), strict=True):
        names = [f"{row.law}{'*' if row.reconstruction else ''}" for row in published]
        paper = [row.published.get(metric, np.nan) for row in published]
        ours = [
            np.nan if row.metrics is None or row.metrics.to_dict()[metric] is None else row.metrics.to_dict()[metric] for row in published
        ]
        pos = np.arange(len(names))
        ax.bar(pos - 0.2, paper, 0.4, label="paper (Table I)")
        ax.bar(pos + 0.2, ours, 0.4, label="acvf_design")
        ax.set_xticks(pos, names)
        ax.set_ylabel(label)
        ax.set_ylim(0.0, 1.3 * np.nanmax([*paper, *ours, 0.0]) or 1.0)  # room above the bars for the legend
        ax.grid(True, axis="y", alpha=0.3)
    axes[0].legend(fontsize=8, loc="upper center", ncol=2)
    fig.suptitle("Table I: paper vs toolkit (* = reconstruction, formula not available)", fontsize=9)
    fig.tight_layout()
    return fig


def _two_cases(names: Sequence[str], law: str, duration: float | None, dt: float | None, study: str, title: str) -> StudyResult:
    from acvf_design.sim.plotting import plot_runs

    runs: list[SimResult] = []
    labels: list[str] = []
    cases: list[dict[str, Any]] = []
    rows: list[dict[str, Any]] = []
    for name in names:
        scen = load_scenario(name)
        result = simulate(
            scen.path,
            law,
            scen.start,
            scen.model,
            scen.law_params(law),
            duration=duration if duration is not None else scen.duration,
            dt=dt if dt is not None else scen.dt,
            label=name,
            record_dt=HISTORY_STRIDE_S,
        )
        x, y, chi = scen.start
        label = f"{name}: ({x:g}, {y:g}) m, {math.degrees(chi):g}°"
        runs.append(result)
        labels.append(label)
        metrics = result.metrics.to_dict()
        cases.append({"scenario": scen.to_dict(), "metrics": metrics, "history": history_sample(result)})
        rows.append({"scenario": name, "law": law, **metrics})
    fig = plot_runs(runs, labels=labels, title=title)
    data = {"study": study, "law": law, "cases": cases}
    return StudyResult(study, data, rows, {study: fig})


@register("fig3_parabolic")
def fig3_parabolic(duration: float | None = None, dt: float | None = None, law: str = "proposed") -> StudyResult:
    """Fig. 3: the parabola y = 0.008 x² from the paper's two starts (trajectory, course, error, a_u).

    Parameters
    ----------
    duration
        Horizon (s); default each scenario's.
    dt
        RK4 step (s); default each scenario's.
    law
        The law flown.

    Returns
    -------
    StudyResult
        One row per start, the histories and the figure ``fig3_parabolic``.

    Examples
    --------
    >>> result = fig3_parabolic(duration=0.2)
    >>> [row["scenario"] for row in result.rows]
    ['parabola1', 'parabola2']
    >>> result.close()
    """
    return _two_cases(("parabola1", "parabola2"), law, duration, dt, "fig3_parabolic", f"Fig. 3: parabola y = 0.008 x², law {law}")


@register("fig4_polynomial")
def fig4_polynomial(duration: float | None = None, dt: float | None = None, law: str = "proposed") -> StudyResult:
    """Fig. 4: the cubic y = 0.0005 x³ − 0.05 x² + 0.5 x from the paper's two starts.

    Parameters
    ----------
    duration
        Horizon (s); default each scenario's.
    dt
        RK4 step (s); default each scenario's.
    law
        The law flown.

    Returns
    -------
    StudyResult
        One row per start, the histories and the figure ``fig4_polynomial``.

    Examples
    --------
    >>> result = fig4_polynomial(duration=0.2)
    >>> [row["scenario"] for row in result.rows]
    ['polynomial1', 'polynomial2']
    >>> result.close()
    """
    return _two_cases(("polynomial1", "polynomial2"), law, duration, dt, "fig4_polynomial", f"Fig. 4: cubic path, law {law}")


@register("fig5_comparison")
def fig5_comparison(duration: float | None = None, dt: float | None = None, laws: Sequence[str] | None = FIG5_LAWS) -> StudyResult:
    """Fig. 5: the Table I sinusoid with the paper's three laws, and, when others are flown, a second figure with every law.

    The arcsine law is a RECONSTRUCTION (marked ``*`` in the legend).

    Parameters
    ----------
    duration
        Horizon (s); default the scenario's 15 s.
    dt
        RK4 step (s); default the scenario's.
    laws
        The laws (default the paper's three; None: every law of the scenario, drawn in ``fig5_all_laws``).

    Returns
    -------
    StudyResult
        One row per law, the histories, the figure ``fig5_comparison`` and, with laws beyond the paper's, ``fig5_all_laws``.

    Examples
    --------
    >>> result = fig5_comparison(duration=0.2)
    >>> [row["law"] for row in result.rows], sorted(result.figures)
    (['proposed', 'nelson', 'arcsine'], ['fig5_comparison'])
    >>> result.close()
    """
    comparison = compare("table1", laws, duration=duration, dt=dt, record_dt=HISTORY_STRIDE_S)
    figures = {"fig5_comparison": comparison.plot(laws=[name for name in FIG5_LAWS if any(r.law == name for r in comparison.rows)])}
    if any(row.law not in FIG5_LAWS for row in comparison.rows):
        figures["fig5_all_laws"] = comparison.plot()
    rows = [
        {"law": row.law, "reconstruction": row.reconstruction, "error": row.error, **(row.metrics.to_dict() if row.metrics else {})}
        for row in comparison.rows
    ]
    data = {
        "study": "fig5_comparison",
        "comparison": comparison.to_dict(),
        "histories": {row.law: history_sample(row.result) for row in comparison.rows if row.result is not None},
    }
    return StudyResult("fig5_comparison", data, rows, figures)


__all__ = [
    "FIG5_LAWS",
    "StudyResult",
    "fig3_parabolic",
    "fig4_polynomial",
    "fig5_comparison",
    "history_sample",
    "table1",
]
