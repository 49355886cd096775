"""Fly several laws on one scenario and tabulate their metrics beside the paper's published numbers.

:func:`compare` runs every law of a :class:`~acvf_design.sim.scenarios.Scenario` (or the ones asked for)
through the same fixed-step RK4 closed loop and returns a :class:`Comparison`: one :class:`CompareRow` per
law with its metrics, the paper's value where it publishes one, and the run itself for plotting. Every
run is :func:`acvf_design.sim.simulate.simulate`'s (the compiled kernel where it can fly it): runs that are
only tabulated keep their metrics alone, runs kept for plotting their history, every step or, with
``record_dt``, every ``record_dt`` seconds. A law that cannot be flown on the scenario (for example
a closest-point law on a non-explicit path) gives a row with its error message, never a missing row or
a NaN.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from acvf_design.errors import AcvfError, ParameterError
from acvf_design.fileio import jsonable
from acvf_design.laws import get_law
from acvf_design.sim.metrics import SETTLING_BAND, Metrics
from acvf_design.sim.results import SimResult
from acvf_design.sim.scenarios import Scenario, load_scenario
from acvf_design.sim.simulate import check_band, simulate
from acvf_design.workload import cap_jobs

#: Metric keys of a row, in table order.
ROW_METRICS = (
    "settled",
    "settling_time_s",
    "control_effort",
    "peak_accel",
    "final_error_m",
    "overshoot_m",
    "rms_error_after_settling_m",
    "duration_s",
    "peak_bank_deg",
    "bank_saturation_fraction",
)


@dataclass(repr=False)
class CompareRow:
    """One law on one scenario: its metrics (or why it could not be flown) and the paper's numbers.

    Attributes
    ----------
    law, title
        The law's registered name and its title.
    reconstruction
        Whether the law is a reconstruction (its published formula is not available).
    params
        The law's parameters as flown (or as asked for, when the run failed).
    metrics
        The run's metrics; ``None`` when it could not be flown.
    published
        The paper's values of this row (``{metric: value}``), empty where it publishes none.
    error
        Why the law could not be flown on the scenario, else ``None``.
    result
        The run itself (histories, for plotting); ``None`` when it failed.

    Examples
    --------
    >>> row = compare("table1", ["proposed"], duration=1.0).rows[0]
    >>> row.law, row.error is None, row.metrics is not None
    ('proposed', True, True)
    >>> sorted(row.differences()) == sorted(row.published)
    True
    >>> row.to_dict()["law"]
    'proposed'
    """

    law: str
    title: str
    reconstruction: bool
    params: dict[str, float]
    metrics: Metrics | None
    published: dict[str, float] = field(default_factory=dict)
    error: str | None = None
    result: SimResult | None = None

    def __repr__(self) -> str:
        if self.metrics is None:
            return f"CompareRow({self.law!r}: error {self.error!r})"
        m = self.metrics
        settle = f"settling {m.settling_time_s:.4g} s" if m.settled and m.settling_time_s is not None else "not settled"
        return f"CompareRow({self.law!r}: {settle}, effort {m.control_effort:.4g} m²/s³, peak |a_u| {m.peak_accel:.4g} m/s²)"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready row: the metric keys (``None`` where absent), the published values and the differences."""
        row: dict[str, Any] = {
            "law": self.law,
            "title": self.title,
            "reconstruction": self.reconstruction,
            "params": self.params,
            "error": self.error,
        }
        values = self.metrics.to_dict() if self.metrics is not None else {}
        for key in ROW_METRICS:
            row[key] = values.get(key)
        row["published"] = dict(self.published) or None
        row["difference"] = self.differences() or None
        return jsonable(row)

    def differences(self) -> dict[str, float | None]:
        """Toolkit minus paper for each published metric (``None`` where the toolkit has no value)."""
        out: dict[str, float | None] = {}
        values = self.metrics.to_dict() if self.metrics is not None else {}
        for key, paper in self.published.items():
            ours = values.get(key)
            out[key] = None if ours is None else float(ours) - float(paper)
        return out


@dataclass(repr=False)
class Comparison:
    """Every law's row on one scenario.

    Attributes
    ----------
    scenario
        The scenario flown.
    duration, dt
        Horizon and RK4 step used (s).
    rows
        One :class:`CompareRow` per law, in the order asked for.
    band
        Half-width of the settling band of the rows' metrics, m.

    Examples
    --------
    >>> comparison = compare("table1", ["proposed", "nelson"], duration=1.0, histories=["proposed"])
    >>> comparison
    Comparison(scenario='table1', 2 laws, 0 failed, 1 s at dt = 0.001 s)
    >>> [run.law for run in comparison.results()]  # the runs kept for plotting
    ['proposed']
    >>> sorted(comparison.to_dict())
    ['band_m', 'dt', 'duration', 'path', 'rows', 'scenario', 'setup', 'source', 'title']
    """

    scenario: Scenario
    duration: float
    dt: float
    rows: list[CompareRow]
    band: float = SETTLING_BAND

    def __repr__(self) -> str:
        failed = sum(row.metrics is None for row in self.rows)
        return (
            f"Comparison(scenario={self.scenario.name!r}, {len(self.rows)} laws, {failed} failed, "
            f"{self.duration:g} s at dt = {self.dt:g} s)"
        )

    def row(self, law: str) -> CompareRow:
        """The row of ``law``.

        Parameters
        ----------
        law
            The law's registered name, as in :attr:`CompareRow.law`.

        Returns
        -------
        CompareRow
            The first row of that law.

        Raises
        ------
        KeyError
            When no row is that law's.

        Examples
        --------
        >>> comparison = compare("table1", ["proposed", "nelson"], duration=1.0, histories=False)
        >>> comparison.row("nelson").law, comparison.row("nelson").metrics.duration_s
        ('nelson', 1.0)
        >>> comparison.row("l1")
        Traceback (most recent call last):
        ...
        KeyError: 'l1'
        """
        for row in self.rows:
            if row.law == law:
                return row
        raise KeyError(law)

    def results(self) -> list[SimResult]:
        """The runs that completed, in row order."""
        return [row.result for row in self.rows if row.result is not None]

    def to_dict(self) -> dict[str, Any]:
        """Strict-JSON comparison (no histories)."""
        return jsonable(
            {
                "scenario": self.scenario.name,
                "title": self.scenario.title,
                "source": self.scenario.source,
                "path": self.scenario.path,
                "duration": self.duration,
                "dt": self.dt,
                "band_m": self.band,
                "setup": self.scenario.to_dict(),
                "rows": [row.to_dict() for row in self.rows],
            }
        )

    def plot(self, ax: Any = None, laws: Sequence[str] | None = None, zoom: tuple[float, float] | None = (-0.5, 0.5)) -> Any:
        """The four panels of Figs. 3-5 with every completed run (or those of ``laws``) overlaid; returns the figure.

        Only rows that kept their run (:func:`compare`'s ``histories``) can be drawn; each is labelled
        with the law's name (``*`` after a reconstruction) and the figure is titled with the scenario's
        title. The matplotlib backend is left as it is.

        Parameters
        ----------
        ax
            The four matplotlib axes of an earlier figure to draw into (a 2x2 array or a sequence of
            four, in panel order); ``None`` opens a new 2x2 figure with :mod:`matplotlib.pyplot`.
        laws
            Names of the laws whose runs are drawn; ``None``: every run kept.
        zoom
            ``(low, high)`` limits (m) of the inset on the tracking error
            (:meth:`SimResult.plot <acvf_design.sim.results.SimResult.plot>`); ``None`` draws no inset.

        Returns
        -------
        matplotlib.figure.Figure
            The figure the panels belong to.

        Examples
        --------
        >>> from matplotlib.figure import Figure
        >>> comparison = compare("table1", ["proposed", "nelson"], duration=1.0)
        >>> fig = Figure()
        >>> comparison.plot(ax=fig.subplots(2, 2), laws=["proposed"]) is fig
        True
        >>> [text.get_text() for text in fig.legends[0].get_texts()]
        ['proposed', 'path y = 10*sin(0.05*x)']
        """
        from acvf_design.sim.plotting import plot_runs

        runs = [r for r in self.results() if laws is None or r.law in laws]
        labels = [_label(self.row(r.law)) for r in runs]
        return plot_runs(runs, axes=ax, labels=labels, zoom=zoom, title=self.scenario.title)

    def table(self) -> str:
        """A plain-text table (settling, effort, peak, final error; the paper's values where published)."""
        header = f"{'law':<16} {'settling (s)':>14} {'effort (m²/s³)':>15} {'peak |a_u|':>11} {'peak bank':>10} {'final e (m)':>12}   paper"
        model = self.scenario.model
        title = self.scenario.title
        if model.bank_limit is not None:
            title += f"; bank limited to {math.degrees(model.bank_limit):g} deg"
        if model.roll_tau > 0:
            title += f"; roll lag {model.roll_tau:g} s"
            if model.roll_rate_limit is not None:
                title += f", rate limit {math.degrees(model.roll_rate_limit):.4g} deg/s"
            if model.roll_delay > 0:
                title += f", delay {model.roll_delay:g} s"
        if self.band != SETTLING_BAND:
            title += f"; settling band ±{self.band:g} m"
        lines = [title, header, "-" * len(header)]
        for row in self.rows:
            if row.metrics is None:
                lines.append(f"{_label(row):<16} error: {row.error}")
                continue
            m = row.metrics
            settle = f"{m.settling_time_s:.2f}" if m.settled and m.settling_time_s is not None else f"> {m.duration_s:g} (no)"
            paper = ""
            if row.published:
                paper = ", ".join(f"{_SHORT.get(key, key)} {value:g}" for key, value in row.published.items())
            lines.append(
                f"{_label(row):<16} {settle:>14} {m.control_effort:>15.2f} {m.peak_accel:>11.2f} {_bank(m):>10} {m.final_error_m:>12.3g}   {paper}"
            )
        if any(row.reconstruction for row in self.rows):
            lines.append("* RECONSTRUCTION: the published formula of this law is not available; the paper's number is shown beside ours.")
        return "\n".join(lines)


def _bank(m: Metrics) -> str:
    return "" if m.peak_bank_deg is None else f"{m.peak_bank_deg:.1f}°"


_SHORT = {"settling_time_s": "settling", "control_effort": "effort", "peak_accel": "peak", "final_error_m": "final e"}


def _label(row: CompareRow) -> str:
    return f"{row.law}*" if row.reconstruction else row.law


#: A job of :func:`_run_one`: path, law, start, model, params, duration, dt and how to record (see :func:`compare`).
_Job = tuple[str, str, tuple[float, float, float], Any, dict[str, float], float, float, bool | float, float]


def _run_one(args: _Job) -> tuple[SimResult | None, Metrics | None, dict[str, float] | None, str | None]:
    """``(run, metrics, params as flown, error)``: ``record`` True = every step, a float = every that many s, False = metrics only."""
    path, law, start, model, params, duration, dt, record, band = args
    try:
        if record is False:  # the metrics alone: recorded at the first and last steps (and around the settling time)
            result = simulate(path, law, start, model, params, duration=duration, dt=dt, record_dt=duration, band=band)
            return None, result.metrics, dict(result.params), None
        record_dt = None if record is True else float(record)
        result = simulate(path, law, start, model, params, duration=duration, dt=dt, label=law, record_dt=record_dt, band=band)
        return result, result.metrics, dict(result.params), None
    except AcvfError as exc:
        return None, None, None, " ".join(str(exc).split())


def compare_workers(workers: int, laws: int) -> int:
    """Processes that fly ``laws`` laws for ``workers`` asked for: at most one per law and two per usable core.

    Parameters
    ----------
    workers
        The processes asked for (1: fly them in this process).
    laws
        The laws to fly.

    Returns
    -------
    int
        The processes to start (1: none, the laws are flown here).

    Raises
    ------
    ParameterError
        For fewer than one worker.

    Examples
    --------
    >>> compare_workers(1000, 2)
    2
    >>> compare_workers(1, 7)
    1
    """
    if isinstance(workers, bool) or int(workers) != workers or workers < 1:
        raise ParameterError(f"workers must be a whole number >= 1 (1: in this process), got {workers!r}")
    return cap_jobs(int(workers), laws, option="--workers")


def compare(
    scenario: Scenario | str,
    laws: Sequence[str] | None = None,
    *,
    duration: float | None = None,
    dt: float | None = None,
    params: Mapping[str, Mapping[str, float]] | None = None,
    workers: int = 1,
    progress: Callable[[str], None] | None = None,
    histories: bool | Sequence[str] = True,
    record_dt: float | None = None,
    band: float = SETTLING_BAND,
) -> Comparison:
    """Fly ``laws`` (default: the scenario's list) on ``scenario`` and collect one row per law.

    Each law is one :func:`~acvf_design.sim.simulate.simulate` run with the scenario's start, model and
    the law's parameter overrides; a law that cannot be flown gives a row with its one-line error.

    Parameters
    ----------
    scenario
        A :class:`~acvf_design.sim.scenarios.Scenario` or a scenario name / TOML path.
    laws
        Law names; unknown names are a :class:`ParameterError` before anything runs.
    duration, dt
        Override the scenario's horizon and step (e.g. a short horizon in tests).
    params
        Extra ``{law: {parameter: value}}`` overrides on top of the scenario's.
    workers
        Processes to run the laws in (1: in this process); never more than the laws or twice the usable cores
        (:func:`compare_workers`), which changes nothing but the run time.
    progress
        Called with each law's name as it completes.
    histories
        Which rows keep their run (for plotting): all (``True``), none (``False``) or these laws. A row
        without one keeps the run's metrics alone.
    record_dt
        Record the kept runs every ``record_dt`` s (:func:`~acvf_design.sim.simulate.simulate`'s
        ``record_dt``; the metrics are the full-resolution run's); ``None``: every step.
    band
        Half-width of the settling band of every row's metrics, m.

    Returns
    -------
    Comparison
        One :class:`CompareRow` per law, in the order asked for.

    Raises
    ------
    ParameterError
        For an unknown law, no laws, a non-positive duration, band or ``record_dt``, or fewer than one worker.

    Examples
    --------
    >>> result = compare("table1", ["proposed", "nelson"], duration=1.0, histories=False)
    >>> [row.law for row in result.rows]
    ['proposed', 'nelson']
    >>> result.row("proposed").metrics.duration_s
    1.0
    >>> result.row("nelson").result is None  # metrics alone: no history kept
    True
    >>> print(result.table().splitlines()[0])
    Table I / Fig. 5: sinusoid y = 10 sin(0.05 x), start (-100, -20) m at 90 deg, wind 5 m/s toward 30 deg
    """
    scen = load_scenario(scenario) if isinstance(scenario, str) else scenario
    names = list(laws) if laws is not None else list(scen.laws)
    if not names:
        raise ParameterError("no laws to compare")
    law_objs = [get_law(name) for name in names]
    band = check_band(band)
    horizon = float(duration if duration is not None else scen.duration)
    step = float(dt if dt is not None else scen.dt)
    if not (math.isfinite(horizon) and horizon > 0):
        raise ParameterError(f"duration must be positive, got {horizon:g} s")
    jobs = []
    path = scen.spec() if scen.direction else scen.path  # a curve scenario's direction travels with its parsed path
    if record_dt is not None and not (math.isfinite(record_dt) and record_dt > 0):
        raise ParameterError(f"record_dt must be positive, got {record_dt:g} s")
    kept = set(names) if histories is True else set() if histories is False else set(histories)
    for name in names:
        overrides = scen.law_params(name)
        overrides.update(dict((params or {}).get(name, {})))
        record: bool | float = (True if record_dt is None else float(record_dt)) if name in kept else False
        jobs.append((path, name, scen.start, scen.model, overrides, horizon, step, record, band))
    processes = compare_workers(workers, len(jobs))
    if processes > 1:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=processes) as pool:
            outcomes = []
            for name, outcome in zip(names, pool.map(_run_one, jobs), strict=True):
                outcomes.append(outcome)
                if progress is not None:
                    progress(name)
    else:
        outcomes = []
        for name, job in zip(names, jobs, strict=True):
            outcomes.append(_run_one(job))
            if progress is not None:
                progress(name)
    rows = []
    for law, job, (result, metrics, flown, error) in zip(law_objs, jobs, outcomes, strict=True):
        rows.append(
            CompareRow(
                law=law.name,
                title=law.title,
                reconstruction=law.reconstruction,
                params=flown if flown is not None else dict(job[4]),
                metrics=metrics,
                published=dict(scen.published.get(law.name, {})),
                error=error,
                result=result,
            )
        )
    return Comparison(scen, horizon, step, rows, band)


__all__ = ["ROW_METRICS", "CompareRow", "Comparison", "compare"]
