"""The paper's reproduction: Table I and Figs. 3-5, as functions returning data and figures.

Each study returns a :class:`StudyResult` (JSON-ready data, rows for a CSV table, matplotlib figures)
that :meth:`StudyResult.write` saves atomically into a folder; the thin scripts in ``studies/`` and the
report call these functions. Every number comes from this toolkit's simulator; the paper's published
values are carried beside them (from the scenario files), never substituted for them.

:data:`STUDIES` names every study, including the sensitivity studies of :mod:`acvf_design.studies.sensitivity`
that explain the published numbers that do not reproduce.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from acvf_design.analysis.compare import Comparison, compare
from acvf_design.fileio import atomic_write_bytes, atomic_write_text
from acvf_design.sim.scenarios import load_scenario
from acvf_design.sim.simulate import SimResult, simulate

#: Tolerances of "reproduces" (the issue's acceptance: settling within 0.01 s, effort within 1 %).
SETTLING_TOLERANCE_S = 0.01
EFFORT_TOLERANCE = 0.01

#: History keys kept (every :data:`HISTORY_STRIDE_S`) in the data files of the figure studies.
FIGURE_KEYS = ("t", "x", "y", "chi", "e", "a_u")
HISTORY_STRIDE_S = 0.01


@dataclass
class StudyResult:
    """What one study produced.

    Attributes
    ----------
    name
        File stem of the data files (``NAME.json``, ``NAME.csv``).
    data
        JSON-ready results (no NaN: ``None`` where a value does not exist).
    rows
        Flat rows for the CSV table (may be empty).
    figures
        ``{file stem: matplotlib Figure}``, written as PNG.
    """

    name: str
    data: dict[str, Any]
    rows: list[dict[str, Any]] = field(default_factory=list)
    figures: dict[str, Any] = field(default_factory=dict)

    def write(self, out: str | Path, dpi: int = 120) -> list[Path]:
        """Write ``NAME.json``, ``NAME.csv`` (when there are rows) and one PNG per figure into ``out``."""
        folder = Path(out)
        written = [atomic_write_text(folder / f"{self.name}.json", json.dumps(_jsonable(self.data), indent=2, allow_nan=False) + "\n")]
        if self.rows:
            buffer = io.StringIO()
            keys = list(dict.fromkeys(key for row in self.rows for key in row))
            writer = csv.DictWriter(buffer, fieldnames=keys, lineterminator="\n")
            writer.writeheader()
            for row in self.rows:
                writer.writerow({key: _csv_value(row.get(key)) for key in keys})
            written.append(atomic_write_text(folder / f"{self.name}.csv", buffer.getvalue()))
        for stem, fig in self.figures.items():
            png = io.BytesIO()
            fig.savefig(png, format="png", dpi=dpi)
            written.append(atomic_write_bytes(folder / f"{stem}.png", png.getvalue()))
        return written

    def close(self) -> None:
        """Release the figures' memory."""
        import matplotlib.pyplot as plt

        for fig in self.figures.values():
            plt.close(fig)


def _csv_value(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return value


def _jsonable(value: Any) -> Any:
    """``value`` with NumPy scalars/arrays as Python types and non-finite floats as ``None``."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (np.floating, float)):
        number = float(value)
        return number if math.isfinite(number) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def history_sample(result: SimResult, stride_s: float = HISTORY_STRIDE_S, keys: Sequence[str] = FIGURE_KEYS) -> dict[str, list[float]]:
    """The run's histories every ``stride_s`` seconds (for redrawing a figure from the data file)."""
    stride = max(1, int(round(stride_s / result.dt)))
    return {key: result.history[key][::stride].tolist() for key in keys}


def _reproduces(metric: str, paper: float, ours: float | None) -> bool | None:
    if ours is None:
        return False
    if metric == "settling_time_s":
        return abs(ours - paper) <= SETTLING_TOLERANCE_S
    if metric == "control_effort":
        return abs(ours - paper) <= EFFORT_TOLERANCE * abs(paper)
    return None


def table1(duration: float | None = None, dt: float | None = None, laws: Sequence[str] | None = None) -> StudyResult:
    """Table I: for every law, the paper's value (where published), the toolkit's value and the difference.

    A row "reproduces" when the settling time is within 0.01 s and the effort within 1 % of the paper's.
    The arcsine row is a RECONSTRUCTION (its formula is not available); it is marked as such.
    """
    comparison = compare("table1", laws, duration=duration, dt=dt)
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
    from acvf_design.sim.plotting import _pyplot

    plt = _pyplot()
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
        ax.grid(True, axis="y", alpha=0.3)
    axes[0].legend(fontsize=8)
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
        )
        x, y, chi = scen.start
        label = f"{name}: ({x:g}, {y:g}) m, {math.degrees(chi):g}°"
        runs.append(result)
        labels.append(label)
        metrics = result.metrics.to_dict()
        cases.append({"scenario": scen.to_dict(), "metrics": metrics, "history": history_sample(result)})
        rows.append({"scenario": name, "law": law, **metrics})
    fig = plot_runs(runs, labels=labels)
    fig.suptitle(title, fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    data = {"study": study, "law": law, "cases": cases}
    return StudyResult(study, data, rows, {study: fig})


def fig3_parabolic(duration: float | None = None, dt: float | None = None, law: str = "proposed") -> StudyResult:
    """Fig. 3: the parabola y = 0.008 x² from the paper's two starts (trajectory, course, error, a_u)."""
    return _two_cases(("parabola1", "parabola2"), law, duration, dt, "fig3_parabolic", f"Fig. 3: parabola y = 0.008 x², law {law}")


def fig4_polynomial(duration: float | None = None, dt: float | None = None, law: str = "proposed") -> StudyResult:
    """Fig. 4: the cubic y = 0.0005 x³ − 0.05 x² + 0.5 x from the paper's two starts."""
    return _two_cases(("polynomial1", "polynomial2"), law, duration, dt, "fig4_polynomial", f"Fig. 4: cubic path, law {law}")


#: The paper's Fig. 5 compares these three laws.
FIG5_LAWS = ("proposed", "nelson", "arcsine")


def fig5_comparison(duration: float | None = None, dt: float | None = None, laws: Sequence[str] | None = None) -> StudyResult:
    """Fig. 5: the Table I sinusoid with the paper's three laws, and a second figure with every law.

    The arcsine law is a RECONSTRUCTION (marked ``*`` in the legend).
    """
    comparison = compare("table1", laws, duration=duration, dt=dt)
    figures = {"fig5_comparison": comparison.plot(laws=[name for name in FIG5_LAWS if any(r.law == name for r in comparison.rows)])}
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


def _studies() -> dict[str, Callable[..., StudyResult]]:
    from acvf_design.studies import sensitivity

    return {
        "table1": table1,
        "fig3_parabolic": fig3_parabolic,
        "fig4_polynomial": fig4_polynomial,
        "fig5_comparison": fig5_comparison,
        **sensitivity.SENSITIVITY_STUDIES,
    }


def study_names() -> list[str]:
    """Names of every study (reproduction and sensitivity)."""
    return list(_studies())


def run_study(name: str, out: str | Path | None = None, **options: Any) -> StudyResult:
    """Run study ``name`` with ``options`` (e.g. ``duration``) and, given ``out``, write its files there."""
    from acvf_design.errors import ParameterError

    studies = _studies()
    if name not in studies:
        raise ParameterError(f"unknown study {name!r}; known studies: {', '.join(studies)}")
    result = studies[name](**options)
    if out is not None:
        result.write(out)
    return result


def study_main(name: str, argv: Sequence[str] | None = None) -> int:
    """Command line of the thin scripts in ``studies/``: ``--out DIR [--duration S] [--dt S]``; returns the exit status.

    Bad input is one line on stderr and exit status 2 (never a traceback).
    """
    import argparse
    import sys

    from acvf_design.errors import AcvfError

    parser = argparse.ArgumentParser(prog=f"{name}.py", description=(_studies()[name].__doc__ or "").split("\n")[0])
    parser.add_argument("--out", required=True, help="folder for the figures and data files")
    parser.add_argument("--duration", type=float, default=None, help="override the horizon (s), e.g. a short run")
    parser.add_argument("--dt", type=float, default=None, help="override the RK4 step (s)")
    args = parser.parse_args(argv)
    options = {key: value for key, value in (("duration", args.duration), ("dt", args.dt)) if value is not None}
    try:
        result = run_study(name, **options)
        written = result.write(args.out)
    except AcvfError as exc:
        print(f"{name}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    result.close()
    for path in written:
        print(path)
    return 0


__all__ = [
    "FIG5_LAWS",
    "StudyResult",
    "fig3_parabolic",
    "fig4_polynomial",
    "fig5_comparison",
    "history_sample",
    "run_study",
    "study_main",
    "study_names",
    "table1",
]
