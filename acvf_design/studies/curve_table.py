"""The general-curves table: the proposed law flown on each curve in each direction, one row per run, and its figure.

The circle and the ellipse start where the shipped scenarios ``curve_circle`` and ``curve_ellipse_parametric``
start (read with :func:`~acvf_design.sim.scenarios.load_scenario`, never repeated here); the Cassini oval and
the figure-eight have no shipped scenario. See :mod:`acvf_design.studies.general_curves` for the study.
"""

from __future__ import annotations

import functools
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from acvf_design.sim.scenarios import load_scenario

#: Horizon and RK4 step of the study (s), as the prototype's Table A and the shipped curve scenarios.
DURATION_S = 30.0
DT_S = 1e-3

#: The prototype's Table A rows for these starts: (settle s, effort m²/s³, peak m/s²) per direction.
PROTOTYPE_SOURCE = "docs/curves.md Table A (prototype, settle by the true distance)"


@dataclass(frozen=True)
class CurveCase:
    """One curve of the study: a label, its path text, a start ``(x, y, chi_deg)`` and prototype values.

    Attributes
    ----------
    label
        The curve's name in the table and the figure.
    path
        The path text (``"implicit: ..."`` or ``"parametric: ...; t in [a, b]"``), as :func:`~acvf_design.paths.parse_path` reads it.
    start
        The start: x (m), y (m), course χ (degrees, counter-clockwise from +x).
    prototype
        The prototype's Table A values per direction (``"ccw"``, ``"cw"``): settling time (s), control effort
        (m²/s³), peak acceleration (m/s²); ``None`` where the prototype has no row.

    Examples
    --------
    >>> case = CurveCase("circle R = 50 m", "implicit: x**2 + y**2 - 2500", (90.0, 40.0, 180.0))
    >>> case.start, case.prototype
    ((90.0, 40.0, 180.0), None)
    """

    label: str
    path: str
    start: tuple[float, float, float]
    prototype: dict[str, tuple[float, float, float]] | None = None

    @classmethod
    def from_scenario(
        cls, label: str, name: str, prototype: dict[str, tuple[float, float, float]] | None = None, path: str | None = None
    ) -> CurveCase:
        """The case of shipped scenario ``name``: its start (chi in degrees) and its path, or ``path``, another form of the same curve.

        Parameters
        ----------
        label
            The curve's name in the table.
        name
            A shipped scenario (:func:`~acvf_design.sim.scenarios.load_scenario`).
        prototype
            The prototype's values per direction (see the class).
        path
            Another form of the scenario's curve to fly instead of its own path text.

        Returns
        -------
        CurveCase
            The case.
        """
        scen = load_scenario(name)
        x, y, chi = scen.start
        return cls(label, path if path is not None else scen.path, (x, y, round(math.degrees(chi), 9)), prototype)


@functools.cache
def curve_cases() -> tuple[CurveCase, ...]:
    """The curves of the report section, with the starts used in ``docs/curves.md`` Table A.

    Built on first use (two of them read a shipped scenario), so importing this module does no work.

    Returns
    -------
    tuple of CurveCase
        The circle, the ellipse (its implicit form), the Cassini oval and the figure-eight.

    Examples
    --------
    >>> [case.label for case in curve_cases()][:2]
    ['circle R = 50 m', 'ellipse 80 x 40 m']
    """
    return (
        CurveCase.from_scenario("circle R = 50 m", "curve_circle", {"ccw": (14.68, 7, 1), "cw": (15.24, 12, 3)}),
        # The scenario flies the ellipse in parametric form (the closest-point laws); this table flies its implicit form.
        CurveCase.from_scenario(
            "ellipse 80 x 40 m",
            "curve_ellipse_parametric",
            {"ccw": (11.96, 36, 6), "cw": (15.38, 21, 5)},
            path="implicit: x**2/6400 + y**2/1600 - 1",
        ),
        CurveCase(
            "Cassini oval c = 40, a = 50",
            "implicit: (x**2 + y**2)**2 - 2*40**2*(x**2 - y**2) - (50**4 - 40**4)",
            (0.0, 80.0, 0.0),
            {"ccw": (15.49, 247, 16), "cw": (9.12, 146, 16)},
        ),
        CurveCase("figure-eight 60 x 30 m", "parametric: 60*sin(t), 30*sin(2*t); t in [0, 2*pi]", (90.0, 40.0, 180.0), None),
    )


@dataclass
class GeneralCurvesResult:
    """Rows (one per curve and direction), the runs themselves, and the figure.

    Attributes
    ----------
    rows
        One JSON-ready dict per curve and direction (settle s, effort m²/s³, peak m/s², flags, prototype values).
    runs
        The :class:`~acvf_design.sim.simulate.SimResult` of each row, in the same order.
    figure
        The trajectories (:func:`plot_general_curves`), or ``None``.
    cases
        The curves flown (what :meth:`plot` draws them over).
    metrics
        The :class:`~acvf_design.sim.metrics.Metrics` of each row at the study's step (those of ``runs``: a run
        recorded every ``history_dt`` keeps the metrics of its every step); empty: those of ``runs``.

    Examples
    --------
    >>> result = GeneralCurvesResult(rows=[{"settled": True}, {"settled": False}], runs=[])
    >>> result
    GeneralCurvesResult(2 runs, 1 settled)
    >>> result.to_dict()
    {'rows': [{'settled': True}, {'settled': False}]}
    """

    rows: list[dict[str, Any]]
    runs: list[Any] = field(repr=False)
    figure: Any = field(default=None, repr=False)
    cases: tuple[CurveCase, ...] = field(default=(), repr=False)
    metrics: list[Any] = field(default_factory=list, repr=False)

    def metrics_of(self, label: str) -> Any:
        """The metrics at the study's step of the run labelled ``label`` (``"<curve>, <direction>"``), or ``None``."""
        for i, run in enumerate(self.runs):
            if run.label == label:
                return self.metrics[i] if i < len(self.metrics) else run.metrics
        return None

    def __repr__(self) -> str:
        settled = sum(1 for row in self.rows if row["settled"])
        return f"GeneralCurvesResult({len(self.rows)} runs, {settled} settled)"

    def to_dict(self) -> dict[str, Any]:
        """The rows as strict JSON."""
        from acvf_design.fileio import jsonable

        return {"rows": jsonable(self.rows)}

    def plot(self, ax: Any = None) -> Any:
        """A new figure of the trajectories, one panel per curve (``ax`` is not used: the figure has several panels)."""
        return plot_general_curves(self.cases, self.runs)

    def markdown(self) -> str:
        """The rows as a Markdown table."""
        return rows_markdown(self.rows)


def general_curves_table(
    cases: Sequence[CurveCase] | None = None,
    directions: Sequence[str] = ("ccw", "cw"),
    duration: float = DURATION_S,
    dt: float = DT_S,
    model: Any = None,
    params: dict[str, float] | None = None,
    law: str = "proposed",
    figure: bool = True,
    progress: bool | None = None,
    history_dt: float | None = None,
) -> GeneralCurvesResult:
    """Fly ``law`` on every curve in every direction and tabulate settle, effort, peak and the curve flags.

    Parameters
    ----------
    cases
        Curves and starts (default :func:`curve_cases`).
    directions
        ``"ccw"`` and/or ``"cw"``.
    duration, dt
        Simulated time and RK4 step (s).
    model
        The vehicle :class:`~acvf_design.sim.model.Model` (default 10 m/s, wind 5 m/s toward 30°).
    params
        Gains of the law (default: the law's).
    law
        The guidance law flown (a registered law name).
    figure
        Draw the trajectories (one panel per curve).
    progress
        tqdm bar on stderr (default: when stderr is a terminal).
    history_dt
        Spacing (s) of the recorded history behind the figure, the flags and the runs kept (``None``: ``dt``, every
        step). Each run is flown once at ``dt`` on the compiled kernel where it can
        (:func:`~acvf_design.sim.simulate.simulate` with ``record_dt``: the scalar loop's metrics and states to
        ~1e-12; the parametric curve's closest-point parameter is carried by the kernel), its history recorded
        every ``history_dt``; else by the single-run simulator, every step recorded. The flags are read from the
        recorded samples of that run, evenly spaced; each row says at which spacing (``flags_dt_s``).

    Returns
    -------
    GeneralCurvesResult
        One row and one run per curve and direction, in that order, and the figure (``None`` without ``figure``).

    Examples
    --------
    >>> result = general_curves_table(curve_cases()[:1], directions=("ccw",), duration=1.0, figure=False)
    >>> row = result.rows[0]
    >>> row["curve"], row["direction"], row["kind"], row["settled"]
    ('circle R = 50 m', 'ccw', 'implicit', False)
    """
    from tqdm import tqdm

    from acvf_design.laws.derive import derive
    from acvf_design.paths import parse_path
    from acvf_design.sim.model import Model
    from acvf_design.sim.simulate import simulate

    model = model or Model()
    cases = curve_cases() if cases is None else cases
    jobs = [(case, direction) for case in cases for direction in directions]
    show = sys.stderr.isatty() if progress is None else progress
    rows: list[dict[str, Any]] = []
    runs = []
    metrics: list[Any] = []
    for case, direction in tqdm(jobs, desc="general curves", disable=not show, file=sys.stderr):
        spec = parse_path(case.path, direction=direction)
        derivation = derive(spec, law)
        x0, y0, chi_deg = case.start
        start = (x0, y0, math.radians(chi_deg))
        label = f"{case.label}, {direction}"
        record_dt = dt if history_dt is None else max(history_dt, dt)
        result = simulate(derivation, law, start, model, params, duration=duration, dt=dt, label=label, record_dt=record_dt)
        m = result.metrics
        metrics.append(m)
        flags, flags_dt = _evenly_spaced_flags(result.history, dt, record_dt)
        proto = (case.prototype or {}).get(direction)
        rows.append(
            {
                "curve": case.label,
                "path": case.path,
                "kind": spec.kind,
                "direction": direction,
                "sign": spec.direction,
                "start": {"x": x0, "y": y0, "chi_deg": chi_deg},
                "settled": m.settled,
                "settling_time_s": m.settling_time_s,
                "control_effort": m.control_effort,
                "peak_accel": m.peak_accel,
                "final_error_m": m.final_error_m,
                "duration_s": m.duration_s,
                "error_measure": spec.error_description,
                "flags": flags,
                "flags_dt_s": flags_dt,
                "metrics_dt_s": dt,
                "prototype": None if proto is None else {"settling_time_s": proto[0], "control_effort": proto[1], "peak_accel": proto[2]},
            }
        )
        runs.append(result)
    fig = plot_general_curves(cases, runs) if figure else None
    return GeneralCurvesResult(rows=rows, runs=runs, figure=fig, cases=tuple(cases), metrics=metrics)


def _evenly_spaced_flags(history: dict[str, Any], dt: float, record_dt: float) -> tuple[dict[str, Any] | None, float]:
    """``(flags, spacing s)``: :func:`~acvf_design.paths.flag_summary` of the evenly spaced samples of a run's history.

    A run recorded every ``record_dt`` also keeps the two steps around its settling time and its last step;
    the flags (a time in the guard counts samples × spacing) are read from the samples every ``record_dt``
    alone. A history of every step (the single-run simulator's) is read at ``dt``.
    """
    from acvf_design.paths import flag_summary

    steps = np.rint(np.asarray(history["t"], dtype=float) / dt).astype(int)
    every_step = steps.size > 1 and bool(np.all(np.diff(steps) == 1))
    stride = 1 if every_step else max(1, int(round(record_dt / dt)))
    keep = steps % stride == 0
    return flag_summary({key: np.asarray(values)[keep] for key, values in history.items()}), stride * dt


def fmt_or_dash(value: float | None, digits: int) -> str:
    """``value`` with ``digits`` decimals, or "—" where there is none (the Markdown tables of the curve studies).

    Parameters
    ----------
    value
        The number, or ``None``.
    digits
        Decimals shown.

    Returns
    -------
    str
        The formatted number, or an em dash.

    Examples
    --------
    >>> fmt_or_dash(14.6789, 2), fmt_or_dash(None, 2)
    ('14.68', '—')
    """
    return "—" if value is None else f"{value:.{digits}f}"


def rows_markdown(rows: Sequence[dict[str, Any]]) -> str:
    """Markdown table: curve, direction, start, settle / effort / peak (ours and the prototype's), flags.

    Parameters
    ----------
    rows
        Rows of :func:`general_curves_table` (:attr:`GeneralCurvesResult.rows`).

    Returns
    -------
    str
        A header, a rule and one line per row; an unsettled run's settle is ``> duration``.

    Examples
    --------
    >>> row = {"curve": "circle R = 50 m", "direction": "ccw", "start": {"x": 90.0, "y": 40.0, "chi_deg": 180.0},
    ...        "settled": True, "settling_time_s": 14.5, "duration_s": 30.0, "control_effort": 7.0, "peak_accel": 1.0,
    ...        "prototype": None, "flags": {"guard_samples": 0}}
    >>> print(rows_markdown([row]).splitlines()[-1])
    | circle R = 50 m | ccw | (90, 40, 180) | 14.500 | 7.00 | 1.00 | — | none |
    """
    lines = [
        "| curve | dir | start (x, y, χ0°) | settle (s) | effort (m²/s³) | peak (m/s²) | prototype settle / effort / peak | flags |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        st = row["start"]
        proto = row["prototype"]
        proto_text = "—" if proto is None else f"{proto['settling_time_s']:g} / {proto['control_effort']:g} / {proto['peak_accel']:g}"
        flags = row["flags"] or {}
        flag_text = []
        if flags.get("guard_samples"):
            flag_text.append(f"guard {flags['time_in_guard_s']:.3f} s")
        for key in ("reseeded", "jump", "evolute"):
            if flags.get(f"{key}_samples"):
                flag_text.append(f"{key} ×{flags[f'{key}_samples']}")
        settle = fmt_or_dash(row["settling_time_s"], 3) if row["settled"] else f"> {row['duration_s']:g}"
        lines.append(
            f"| {row['curve']} | {row['direction']} | ({st['x']:g}, {st['y']:g}, {st['chi_deg']:g}) | {settle} | "
            f"{row['control_effort']:.2f} | {row['peak_accel']:.2f} | {proto_text} | {', '.join(flag_text) or 'none'} |"
        )
    return "\n".join(lines)


def plot_general_curves(cases: Sequence[CurveCase], runs: Sequence[Any]) -> Any:
    """One panel per curve: the curve (dashed), each run's trajectory and start, equal axes.

    Parameters
    ----------
    cases
        The curves, one panel each.
    runs
        :class:`~acvf_design.sim.simulate.SimResult` of the runs (labelled ``"<curve>, <direction>"``);
        each is drawn in the panel of the curve it flew.

    Returns
    -------
    matplotlib.figure.Figure
        A new pyplot figure (the backend is left as it is).

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> fig = plot_general_curves(curve_cases()[:2], [])
    >>> [ax.get_title() for ax in fig.axes]
    ['circle R = 50 m', 'ellipse 80 x 40 m']
    >>> plt.close(fig)
    """
    import matplotlib.pyplot as plt

    from acvf_design.paths import parse_path

    fig, axes = plt.subplots(1, len(cases), figsize=(4.2 * len(cases), 4.4), squeeze=False)
    for ax, case in zip(axes[0], cases, strict=True):
        spec = parse_path(case.path)
        for k, line in enumerate(spec.polylines()):
            ax.plot(line[:, 0], line[:, 1], "k--", lw=1.0, label="curve" if k == 0 else None)
        for run in runs:
            if run.path != spec.text:
                continue
            h = run.history
            direction = run.label.rsplit(", ", 1)[-1]
            line = ax.plot(h["x"], h["y"], lw=1.2, label=direction)[0]
            ax.plot(h["x"][0], h["y"][0], "o", color=line.get_color(), ms=4)
        ax.set_title(case.label, fontsize=10)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set(xlabel="x (m)", ylabel="y (m)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


__all__ = [
    "DT_S",
    "DURATION_S",
    "PROTOTYPE_SOURCE",
    "CurveCase",
    "GeneralCurvesResult",
    "curve_cases",
    "fmt_or_dash",
    "general_curves_table",
    "plot_general_curves",
    "rows_markdown",
]
