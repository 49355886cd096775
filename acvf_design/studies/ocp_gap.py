"""The OCP gap study: each law's effort beside the best-found minimum effort, and its Pareto front.

For a scenario (path, start, wind, horizon) every registered law is flown once; its closed-loop run
is both a point ``(settling time, effort)`` and a warm start. The minimum-effort problem
(:mod:`acvf_design.analysis.ocp`) is then solved over a grid of settle-by times that includes every law's own
settling time, giving

- the *front*: the best-found effort against the settle-by time (non-increasing: a solution for a
  shorter settle-by time is feasible for every longer one, and the sweep re-solves any point that
  came out above its left neighbour from that neighbour's solution);
- the *gap*: for each law that settles, its effort divided by the best-found effort at its own settling time —
  how far it is from the cheapest course-rate history that settles as fast.

Bounds are the best local optima found, not certified minima; a settle-by time where no start
converged is reported as infeasible with IPOPT's statuses, never as a number. "Settled" means |e| <= 0.2 m
from t_s on, nothing about where the path is joined, so the best-found trajectory may join the path elsewhere
than the laws do (the report says so where it does).

:func:`bound_at_settling` is the cheaper check of the other scenarios: one solve at the proposed law's own
settling time, warm-started from runs already flown.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from acvf_design.analysis.ocp import LawRun, OcpProblem, Transcription, law_runs, solve_ocp
from acvf_design.errors import InfeasibleError
from acvf_design.sim.plotting import law_color
from acvf_design.sim.scenarios import Scenario, load_scenario
from acvf_design.studies.paper import paper_scenarios
from acvf_design.studies.registry import StudyResult, register

#: Shooting intervals per second of horizon in the study (h = 0.04 s; the 2N check is reported).
INTERVALS_PER_SECOND = 25
#: Fractions of the horizon always on the settle-by grid (the laws' settling times are added).
DEFAULT_FRACTIONS = (0.2, 0.3, 0.5, 0.8)
#: Perturbed copies of each law start per point of a front.
FRONT_PERTURBATIONS = 1
#: Perturbed copies of each law start for :func:`bound_at_settling`.
BOUND_PERTURBATIONS = 0


def table1_scenario() -> Scenario:
    """The paper's §V comparison (Table I): y = 10 sin(0.05x) from (-100, -20, 90°), v_a = 10, wind 5 m/s toward 30°, 15 s.

    Returns
    -------
    Scenario
        The shipped ``table1`` scenario.

    Examples
    --------
    >>> table1_scenario().duration
    15.0
    """
    return load_scenario("table1")


def default_intervals(horizon: float) -> int:
    """Shooting intervals for a horizon: :data:`INTERVALS_PER_SECOND` per second, at least 2.

    Parameters
    ----------
    horizon
        The horizon (s).

    Returns
    -------
    int
        The number of intervals.

    Examples
    --------
    >>> default_intervals(15.0), default_intervals(0.01)
    (375, 2)
    """
    return max(2, int(round(INTERVALS_PER_SECOND * horizon)))


@dataclass
class FrontPoint:
    """One settle-by time on the front: the best-found effort there, or why there is none.

    Attributes
    ----------
    settle_by
        The settle-by time (s).
    bound
        The best-found effort (m²/s³), or None where no start converged.
    status
        IPOPT's status of the best start, or why the point has no bound.
    best_start
        The name of the start that gave the bound.
    iterations
        IPOPT iterations of that start.
    solve_time_s
        Wall time of the point's solves (s).
    starts
        Starts tried.
    w
        The solution's decision vector (the next point's warm start).

    Examples
    --------
    >>> FrontPoint(6.0, None, "not attempted", None, 0, 0.0, 0).to_dict()["bound"] is None
    True
    """

    settle_by: float
    bound: float | None
    status: str
    best_start: str | None
    iterations: int
    solve_time_s: float
    starts: int
    w: np.ndarray | None = field(default=None, repr=False)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record (without the decision vector).

        Returns
        -------
        dict
            ``settle_by_s``, ``bound``, ``status``, ``best_start``, ``iterations``, ``solve_time_s``, ``starts``.

        Examples
        --------
        >>> FrontPoint(6.0, 250.0, "Solve_Succeeded", "proposed", 12, 0.5, 3).to_dict()["settle_by_s"]
        6.0
        """
        return {
            "settle_by_s": self.settle_by,
            "bound": self.bound,
            "status": self.status,
            "best_start": self.best_start,
            "iterations": self.iterations,
            "solve_time_s": self.solve_time_s,
            "starts": self.starts,
        }


@dataclass
class GapRow:
    """One law beside the best-found effort at its own settling time.

    Attributes
    ----------
    law
        The law's name.
    settled
        Whether it settled within the horizon.
    settling_time_s
        Its settling time (s), or None.
    control_effort
        Its effort (m²/s³), or None when it was not flown.
    bound_at_settling
        The best-found effort at its settling time, or None.
    ratio
        Effort over the best found, or None.
    note
        Why a value is missing.

    Examples
    --------
    >>> GapRow("proposed", True, 4.25, 342.7, 300.0, 342.7 / 300.0).to_dict()["effort_over_best_found"] > 1
    True
    """

    law: str
    settled: bool
    settling_time_s: float | None
    control_effort: float | None
    bound_at_settling: float | None
    ratio: float | None
    note: str = ""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record (the ratio as ``effort_over_best_found``).

        Returns
        -------
        dict
            The fields by name.

        Examples
        --------
        >>> sorted(GapRow("nelson", False, None, 30.0, None, None, "did not settle").to_dict())[:3]
        ['bound_at_settling', 'control_effort', 'effort_over_best_found']
        """
        return {
            "law": self.law,
            "settled": self.settled,
            "settling_time_s": self.settling_time_s,
            "control_effort": self.control_effort,
            "bound_at_settling": self.bound_at_settling,
            "effort_over_best_found": self.ratio,
            "note": self.note,
        }


@dataclass
class GapStudy:
    """The front and the gap table of one scenario.

    Attributes
    ----------
    scenario
        The scenario.
    intervals
        Shooting intervals of every solve.
    front
        The front's points, by increasing settle-by time.
    rows
        One :class:`GapRow` per law.
    runs
        The laws' runs (the warm starts).
    elapsed_s
        Wall time of the study (s).
    discretisation
        The 2N check at one law's settling time, or None.

    Examples
    --------
    >>> GapStudy(table1_scenario(), 375, [], [], []).to_dict()["intervals"]
    375
    """

    scenario: Scenario
    intervals: int
    front: list[FrontPoint]
    rows: list[GapRow]
    runs: list[LawRun] = field(repr=False)
    elapsed_s: float = 0.0
    discretisation: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary: the scenario, the grid, the front and the rows.

        Returns
        -------
        dict
            The summary (no runs, no decision vectors).

        Examples
        --------
        >>> GapStudy(table1_scenario(), 375, [], [], []).to_dict()["start"]
        {'x': -100.0, 'y': -20.0, 'chi_deg': 90.0}
        """
        sc = self.scenario
        return {
            "scenario": sc.name,
            "title": sc.title,
            "path": sc.path,
            "start": {"x": sc.start[0], "y": sc.start[1], "chi_deg": round(math.degrees(sc.start[2]), 9)},
            "airspeed": sc.model.airspeed,
            "wind": {"speed": sc.model.wind_speed, "direction_deg": round(math.degrees(sc.model.wind_direction), 9)},
            "horizon_s": sc.duration,
            "intervals": self.intervals,
            "bound_kind": "best local optimum found from the warm starts (not a certified minimum)",
            "discretisation": self.discretisation,
            "front": [p.to_dict() for p in self.front],
            "laws": [r.to_dict() for r in self.rows],
            "elapsed_s": self.elapsed_s,
        }

    def plot(self, ax: Any = None) -> Any:
        """The front (best-found effort against settle-by time) with every settled law as a point.

        Parameters
        ----------
        ax
            Axes to draw on (None: a new figure).

        Returns
        -------
        matplotlib.figure.Figure
            The figure.

        Examples
        --------
        >>> row = GapRow("proposed", True, 4.25, 342.7, None, None)
        >>> fig = GapStudy(table1_scenario(), 375, [FrontPoint(6.0, 250.0, "ok", "proposed", 1, 0.1, 1)], [row], []).plot()
        >>> import matplotlib.pyplot as plt; plt.close(fig)
        """
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(figsize=(8, 5.5))
        else:
            fig = ax.figure
        feasible = [p for p in self.front if p.bound is not None]
        if feasible:
            ax.plot([p.settle_by for p in feasible], [p.bound for p in feasible], "k.-", lw=1.5, label="minimum effort (best found)")
        infeasible = [p.settle_by for p in self.front if p.bound is None]
        if infeasible:
            ax.axvspan(
                0.0, max(infeasible), color="0.88", zorder=0, label=f"no feasible solution found (settle-by <= {max(infeasible):.3g} s)"
            )
        for row in self.rows:
            if row.settled and row.settling_time_s is not None and row.control_effort is not None:
                ax.plot(
                    row.settling_time_s,
                    row.control_effort,
                    "o",
                    ms=7,
                    color=law_color(row.law),
                    label=f"{row.law} ({row.ratio:.2f}× best found)" if row.ratio else row.law,
                )
        unsettled = [row.law for row in self.rows if not row.settled]
        if unsettled:
            ax.text(0.01, 0.01, "not settled within the horizon: " + ", ".join(unsettled), transform=ax.transAxes, fontsize=8, va="bottom")
        ax.set_yscale("log")
        ax.set_xlim(0.0, self.scenario.duration)
        ax.set(
            xlabel="settling time / settle-by time (s)",
            ylabel="control effort ∫a_u² dt (m²/s³)",
            title=f"{self.scenario.name}: effort against settling time, y = {self.scenario.path}",
        )
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        return fig


def settle_grid(
    horizon: float, runs: Sequence[LawRun], extra: Sequence[float] = (), fractions: Sequence[float] = DEFAULT_FRACTIONS
) -> list[float]:
    """Settle-by times: ``fractions`` of the horizon, every settled law's settling time, and ``extra``; sorted, unique.

    A fraction within 1 µs of a law's settling time gives way to it (so each law's own time is on the grid).

    Parameters
    ----------
    horizon
        The horizon (s); only times strictly inside (0, horizon) are kept.
    runs
        The laws' runs.
    extra
        Further settle-by times (s).
    fractions
        Fractions of the horizon.

    Returns
    -------
    list of float
        The settle-by times (s).

    Examples
    --------
    >>> settle_grid(15.0, [], extra=(4.5,))
    [3.0, 4.5, 7.5, 12.0]
    """
    exact: set[float] = set(float(t) for t in extra)
    for run in runs:
        if run.sim is not None and run.sim.metrics.settled and run.sim.metrics.settling_time_s is not None:
            exact.add(float(run.sim.metrics.settling_time_s))
    times = set(exact)
    for f in fractions:
        t = round(f * horizon, 9)
        if all(abs(t - other) > 1e-6 for other in exact):
            times.add(t)
    return sorted(t for t in times if 0 < t < horizon)


def pareto_front(
    sc: Scenario,
    settle_times: Sequence[float],
    runs: Sequence[LawRun],
    intervals: int | None = None,
    perturbations: int = 0,
    progress: Callable[[float], None] | None = None,
    law_starts: str = "all",
    transcription: Transcription | None = None,
) -> list[FrontPoint]:
    """The best-found effort at each settle-by time, from the law runs and the neighbouring solutions.

    The sweep runs from the longest settle-by time to the shortest, each point warm-started from the
    laws and from the solution of the point after it; it stops at the first point where no start
    converges (shorter times are listed as not attempted). A second, increasing pass re-solves any
    point whose best-found effort exceeds its left neighbour's from that neighbour's (feasible) solution.
    The points plan no held-course copies (``solve_ocp(hold=None)``): the neighbours' solutions are the
    front's other warm starts.

    Parameters
    ----------
    sc
        The scenario (path, start, model, horizon).
    settle_times
        Settle-by times (s).
    runs
        The laws' runs (the warm starts).
    intervals
        Shooting intervals (None: :func:`default_intervals` of the horizon).
    perturbations
        Perturbed copies of each law start per point.
    progress
        Called with each settle-by time before it is solved.
    law_starts
        ``"all"``: every law run is a start at every point. ``"settled"``: only the laws that settle
        by that point's time (their runs are feasible points there), or every law where none does —
        cheaper on long horizons; each law's own settling time still starts from it.
    transcription
        A transcription of ``sc`` to reuse (None: built here).

    Returns
    -------
    list of FrontPoint
        One point per settle-by time, by increasing time.

    Examples
    --------
    >>> pareto_front(table1_scenario(), [], [], intervals=10)
    []
    """
    if law_starts not in ("all", "settled"):
        raise ValueError(f"law_starts must be 'all' or 'settled', got {law_starts!r}")
    intervals = intervals or default_intervals(sc.duration)
    tr = transcription or Transcription(_spec(sc), sc.model, sc.duration, intervals)
    order = sorted(set(float(t) for t in settle_times), reverse=True)
    points: dict[float, FrontPoint] = {}
    previous: np.ndarray | None = None
    stopped_at: float | None = None
    for t_s in order:
        if stopped_at is not None:
            points[t_s] = FrontPoint(t_s, None, f"not attempted: no solution was found at {stopped_at:g} s", None, 0, 0.0, 0)
            continue
        if progress is not None:
            progress(t_s)
        extra = [("front neighbour", previous)] if previous is not None else []
        chosen = list(runs) if law_starts == "all" else [r for r in runs if _settles_by(r, t_s)] or list(runs)
        points[t_s] = _solve_point(sc, tr, t_s, chosen, extra, perturbations, intervals)
        if points[t_s].bound is None:
            stopped_at = t_s
        else:
            previous = points[t_s].w
    ascending = sorted(points)
    for left, right in zip(ascending, ascending[1:], strict=False):
        a, b = points[left], points[right]
        if a.bound is None or a.w is None or (b.bound is not None and b.bound <= a.bound * (1 + 1e-9)):
            continue
        retry = _solve_point(sc, tr, right, [], [("front neighbour (shorter settle-by)", a.w)], 0, intervals)
        if retry.bound is not None and (b.bound is None or retry.bound < b.bound):
            retry.starts += b.starts
            retry.solve_time_s += b.solve_time_s
            points[right] = retry
    return [points[t] for t in ascending]


def _settles_by(run: LawRun, t_s: float) -> bool:
    m = run.sim.metrics if run.sim is not None else None
    return bool(m is not None and m.settled and m.settling_time_s is not None and m.settling_time_s <= t_s)


def _spec(sc: Scenario) -> Any:
    from acvf_design.paths import parse_path

    return parse_path(sc.path)


def _solve_point(
    sc: Scenario,
    tr: Transcription,
    t_s: float,
    runs: Sequence[LawRun],
    extra: Sequence[tuple[str, np.ndarray]],
    perturbations: int,
    intervals: int,
) -> FrontPoint:
    problem = OcpProblem(tr.spec, t_s, sc.start, sc.model, sc.duration, intervals)
    try:
        result = solve_ocp(
            problem, runs=list(runs), extra_starts=extra, perturbations=perturbations, refine=False, transcription=tr, hold=None
        )
    except InfeasibleError as exc:
        return FrontPoint(t_s, None, str(exc), None, 0, 0.0, 0)
    return FrontPoint(
        t_s,
        result.effort_best_found,
        result.solver_status,
        result.best_start,
        result.iterations,
        result.solve_time_s,
        len(result.starts),
        tr.pack(result.states, result.controls),
    )


def gap_rows(runs: Sequence[LawRun], front: Sequence[FrontPoint]) -> list[GapRow]:
    """Each law beside the best-found effort at its own settling time (looked up on ``front``).

    Parameters
    ----------
    runs
        The laws' runs.
    front
        The front's points.

    Returns
    -------
    list of GapRow
        One row per run, in order.

    Examples
    --------
    >>> from acvf_design.analysis.ocp import LawRun
    >>> gap_rows([LawRun("nelson", None, "no kernel")], [])[0].note
    'skipped: no kernel'
    """
    by_time = {p.settle_by: p for p in front}
    rows = []
    for run in runs:
        if run.sim is None:
            rows.append(GapRow(run.law, False, None, None, None, None, f"skipped: {run.error}"))
            continue
        m = run.sim.metrics
        if not m.settled or m.settling_time_s is None:
            rows.append(GapRow(run.law, False, None, m.control_effort, None, None, f"did not settle within {m.duration_s:g} s"))
            continue
        point = by_time.get(float(m.settling_time_s))
        if point is None or point.bound is None:
            note = point.status if point is not None else "settling time not on the front grid"
            rows.append(GapRow(run.law, True, m.settling_time_s, m.control_effort, None, None, note))
            continue
        rows.append(GapRow(run.law, True, m.settling_time_s, m.control_effort, point.bound, m.control_effort / point.bound))
    return rows


def gap_study(
    sc: Scenario,
    intervals: int | None = None,
    laws: Sequence[str] | None = None,
    fractions: Sequence[float] = DEFAULT_FRACTIONS,
    extra_times: Sequence[float] = (),
    perturbations: int = 0,
    law_starts: str = "settled",
    show_progress: bool = True,
) -> GapStudy:
    """Fly every law on ``sc``, sweep the front over a settle-by grid that includes their settling times, tabulate the gap.

    The discretisation is checked at one point — the settling time of the proposed law (else of the
    first law that settles) — by solving again at 2N (``GapStudy.discretisation``).

    Parameters
    ----------
    sc
        The scenario.
    intervals
        Shooting intervals (None: :func:`default_intervals` of the horizon).
    laws
        The laws (None: the scenario's).
    fractions
        Fractions of the horizon on the settle-by grid (see :func:`settle_grid`).
    extra_times
        Further settle-by times (s).
    perturbations
        Perturbed copies of each law start per point of the front.
    law_starts
        Which law runs start each point (see :func:`pareto_front`).
    show_progress
        A tqdm bar over the front's points on stderr.

    Returns
    -------
    GapStudy
        The front, the gap rows, the runs and the 2N check.

    Examples
    --------
    >>> import dataclasses
    >>> sc = dataclasses.replace(table1_scenario(), duration=6.0)
    >>> study = gap_study(sc, intervals=30, laws=["proposed"], fractions=(), show_progress=False)
    >>> [(row.law, row.settled) for row in study.rows], len(study.front)
    ([('proposed', True)], 1)
    """
    from tqdm import tqdm

    from acvf_design.analysis.ocp import refine_solution

    t0 = time.perf_counter()
    intervals = intervals or default_intervals(sc.duration)
    names = list(laws) if laws is not None else (list(sc.laws) or None)
    runs = law_runs(sc.path, sc.start, sc.model, sc.duration, names, sc.params, sc.dt)
    grid = settle_grid(sc.duration, runs, extra_times, fractions)
    tr = Transcription(_spec(sc), sc.model, sc.duration, intervals)
    bar = tqdm(total=len(grid), desc=f"ocp front {sc.name}", unit="point", disable=not show_progress, leave=False)
    try:
        front = pareto_front(sc, grid, runs, intervals, perturbations, lambda t: bar.update(1), law_starts, tr)
    finally:
        bar.close()
    rows = gap_rows(runs, front)
    check = None
    reference = sorted((r for r in rows if r.bound_at_settling is not None), key=lambda r: r.law != "proposed")
    if reference:
        point = next(p for p in front if p.settle_by == reference[0].settling_time_s)
        assert point.w is not None and point.bound is not None
        problem = OcpProblem(tr.spec, point.settle_by, sc.start, sc.model, sc.duration, intervals)
        check = {
            "settle_by_s": point.settle_by,
            "law": reference[0].law,
            **refine_solution(problem, tr, tr.unpack(point.w)[1], point.bound),
        }
    return GapStudy(sc, intervals, front, rows, runs, time.perf_counter() - t0, check)


def bound_at_settling(sc: Scenario, runs: Sequence[LawRun], law: str = "proposed", perturbations: int = BOUND_PERTURBATIONS) -> dict[str, Any]:
    """The best-found effort at ``law``'s own settling time on ``sc``, warm-started from ``runs``, with the 2N check.

    Parameters
    ----------
    sc
        The scenario.
    runs
        Every law's run on ``sc`` (the warm starts; ``law``'s among them).
    law
        The law whose settling time is the settle-by time.
    perturbations
        Perturbed copies of each run as further starts (no held-course starts).

    Returns
    -------
    dict
        The OCP result's record without its starts, ``starts_tried``, the law's settling time, effort and effort over
        the best found (under ``proposed``), and where each trajectory is along x at the settle-by time
        (``join_x_bound_m``, ``join_x_proposed_m``).

    Raises
    ------
    InfeasibleError
        When ``law`` was not flown or did not settle within the horizon.

    Examples
    --------
    >>> bound_at_settling(table1_scenario(), [])
    Traceback (most recent call last):
        ...
    acvf_design.errors.InfeasibleError: the proposed law could not be flown on table1: not flown
    """
    chosen = next((r for r in runs if r.law == law), None)
    if chosen is None or chosen.sim is None:
        raise InfeasibleError(f"the {law} law could not be flown on {sc.name}: {chosen.error if chosen else 'not flown'}")
    m = chosen.sim.metrics
    horizon = float(chosen.sim.history["t"][-1])
    if not m.settled or m.settling_time_s is None:
        raise InfeasibleError(f"the {law} law did not settle within {m.duration_s:g} s on {sc.name}, so there is no settle-by time to solve for")
    t_s = float(m.settling_time_s)
    problem = OcpProblem(sc.spec(), t_s, sc.start, sc.model, horizon, default_intervals(horizon))
    result = solve_ocp(problem, runs=list(runs), perturbations=perturbations, refine=True, hold=None)
    data = result.to_dict()
    data.pop("starts", None)
    data["starts_tried"] = len(result.starts)
    data["proposed"] = {
        "settling_time_s": t_s,
        "control_effort": m.control_effort,
        "effort_over_best_found": m.control_effort / result.effort_best_found,
    }
    data["join_x_bound_m"] = float(np.interp(t_s, result.trajectory.history["t"], result.trajectory.history["x"]))
    data["join_x_proposed_m"] = float(np.interp(t_s, chosen.sim.history["t"], chosen.sim.history["x"]))
    return data


@register("ocp_gap")
def gap_studies(
    scenarios: Sequence[str] | None = None,
    intervals: int | None = None,
    laws: Sequence[str] | None = None,
    show_progress: bool = False,
) -> StudyResult:
    """The gap study on each scenario (default: every shipped paper scenario): ``ocp_gap.json`` and ``ocp_gap_<scenario>.png``.

    Each front has :data:`DEFAULT_FRACTIONS` and :data:`FRONT_PERTURBATIONS`, as the report's Table I front.

    Parameters
    ----------
    scenarios
        Scenario names (None: :func:`~acvf_design.studies.paper.paper_scenarios`).
    intervals
        Shooting intervals (None: 25 per second of each horizon).
    laws
        The laws (None: each scenario's).
    show_progress
        A tqdm bar per scenario on stderr.

    Returns
    -------
    StudyResult
        Each scenario's :meth:`GapStudy.to_dict` and its figure.

    Examples
    --------
    >>> result = gap_studies(["table1"], intervals=30, laws=["proposed"])
    >>> [item["scenario"] for item in result.data["scenarios"]], sorted(result.figures)
    (['table1'], ['ocp_gap_table1'])
    >>> result.close()
    """
    payload: dict[str, Any] = {"scenarios": []}
    figures: dict[str, Any] = {}
    for name in scenarios or paper_scenarios():
        study = gap_study(load_scenario(name), intervals, laws, perturbations=FRONT_PERTURBATIONS, show_progress=show_progress)
        figures[f"ocp_gap_{name}"] = study.plot()
        payload["scenarios"].append({**study.to_dict(), "figure": f"ocp_gap_{name}.png"})
    return StudyResult("ocp_gap", payload, figures=figures)


__all__ = [
    "BOUND_PERTURBATIONS",
    "DEFAULT_FRACTIONS",
    "FRONT_PERTURBATIONS",
    "INTERVALS_PER_SECOND",
    "FrontPoint",
    "GapRow",
    "GapStudy",
    "bound_at_settling",
    "default_intervals",
    "gap_rows",
    "gap_studies",
    "gap_study",
    "pareto_front",
    "settle_grid",
    "table1_scenario",
]
