"""The tuned comparison: every law tuned by :func:`~acvf_design.analysis.tune.tune` to the same settle-by time and
bank limit, beside its own (published) gains, and each law's Pareto front over its own gains against the OCP's.

- :func:`tuned_table` tunes each law on one scenario (its start and wind) and flies the law's own gains
  under the same limit: one row per law with both;
- :func:`law_front` tunes one law at a sequence of settle-by times (each warm-started from the previous
  point's gains): the law's front, settling time against effort — a best-found front over its gains;
- :func:`ocp_front` is the minimum-effort OCP's best-found front under the same bank limit
  (:func:`acvf_design.studies.ocp_gap.pareto_front`), warm-started from the tuned laws' runs;
- :func:`tuned_scenario` puts these together on one scenario of :data:`CASES`: what the report's Tuned
  comparison section shows and the ``tuned`` study writes.

Every point is a local optimum found by an optimiser (an upper bound on that law's, or any course-rate
history's, least effort at that settling time), never a proven minimum.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from acvf_design.analysis.tune import TuneResult, scenario_set, tune
from acvf_design.sim.scenarios import Scenario, load_scenario
from acvf_design.studies.registry import StudyResult, register

#: Laws of the tuned comparison.
TUNED_LAWS = ("proposed", "nelson", "npfg", "gvf", "l1")
#: RK4 step of the tuned laws' runs that warm-start the OCP (s): half the OCP's 40 ms node spacing (the OCP re-solves
#: every point from them).
WARM_START_DT = 2e-2
#: Settle-by time (s) of a scenario outside :data:`CASES`, and the bank limit of the comparison (degrees).
SETTLE_BY_S = 6.0
BANK_LIMIT_DEG = 45.0
#: (scenario, settle-by time in s, extra settle-by times of the law fronts) of the comparison.
CASES: tuple[tuple[str, float, tuple[float, ...]], ...] = (("table1", 6.0, (5.0, 8.0)), ("polynomial2", 20.0, ()))


@dataclass(frozen=True)
class Budget:
    """Optimiser budget of one tune.

    Attributes
    ----------
    popsize
        Differential evolution's population per gain.
    maxiter
        Generations.
    tol
        Relative convergence tolerance.
    dt
        RK4 step of the tuning runs (s); every result is flown again at 1 ms.
    seed
        Seed of the optimiser.

    Examples
    --------
    >>> Budget(popsize=5, maxiter=10)
    Budget(popsize=5, maxiter=10, tol=0.001, dt=0.002, seed=1)
    """

    popsize: int = 10
    maxiter: int = 40
    tol: float = 1e-3
    dt: float = 2e-3
    seed: int = 1

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form.

        Returns
        -------
        dict
            The fields by name.

        Examples
        --------
        >>> QUICK_BUDGET.to_dict()
        {'popsize': 3, 'maxiter': 3, 'tol': 0.01, 'dt': 0.005, 'seed': 1}
        """
        return dataclasses.asdict(self)


#: The comparison's budget: about 1/8 of ``acvf tune``'s default evaluations, tuned at 5 ms. A larger budget can only
#: find cheaper gains, so each tuned effort is an upper bound on what that law can do under these constraints.
BUDGET = Budget(popsize=5, maxiter=10, tol=1e-2, dt=5e-3, seed=1)
#: The quick report's minimal budget.
QUICK_BUDGET = Budget(popsize=3, maxiter=3, tol=1e-2, dt=5e-3, seed=1)


def limited(sc: Scenario, bank_limit_deg: float | None, roll_tau: float = 0.0) -> Scenario:
    """``sc`` with a bank limit and a roll lag in its model.

    Parameters
    ----------
    sc
        The scenario.
    bank_limit_deg
        Bank limit (degrees), or None for none.
    roll_tau
        Roll time constant (s); 0: the bank follows the command at once.

    Returns
    -------
    Scenario
        A copy of ``sc`` with the new model.

    Examples
    --------
    >>> round(math.degrees(limited(load_scenario("table1"), 45.0).model.bank_limit), 9)
    45.0
    """
    m = sc.model
    bank = math.radians(bank_limit_deg) if bank_limit_deg is not None else None
    return dataclasses.replace(sc, model=type(m)(m.airspeed, m.wind_speed, m.wind_direction, m.a_max, bank, roll_tau))


#: Derivations of a law on a scenario's path in this process, by (path text, direction, law): a scenario's law is
#: derived once, not once per tune, front point and warm start (a :class:`~acvf_design.laws.derive.Derivation` is immutable).
_DERIVED: dict[tuple[str, str | None, str], Any] = {}


def derivation_on(sc: Scenario, law: str) -> Any:
    """``law`` derived on ``sc``'s path (in its direction), once per process.

    Parameters
    ----------
    sc
        The scenario.
    law
        The law's name.

    Returns
    -------
    Derivation
        The derivation, cached by (path, direction, law).

    Examples
    --------
    >>> derivation_on(load_scenario("table1"), "gvf") is derivation_on(load_scenario("table1"), "gvf")
    True
    """
    from acvf_design.laws.derive import derive

    key = (sc.path, sc.direction, law)
    if key not in _DERIVED:
        _DERIVED[key] = derive(sc.spec(), law)
    return _DERIVED[key]


def tune_on(sc: Scenario, law: str, settle_by: float, budget: Budget, initial: dict[str, float] | None = None) -> TuneResult:
    """Tune ``law`` on scenario ``sc`` (its start and wind, its model's limits) to settle by ``settle_by``.

    Parameters
    ----------
    sc
        The scenario.
    law
        The law's name.
    settle_by
        Settle-by time (s).
    budget
        Optimiser budget.
    initial
        Gains to start the search from (None: the law's own).

    Returns
    -------
    TuneResult
        The tuned gains, and the tuned and own gains flown again at 1 ms.

    Examples
    --------
    >>> sc = dataclasses.replace(limited(load_scenario("table1"), 45.0), duration=3.0)
    >>> sorted(tune_on(sc, "gvf", 2.0, Budget(popsize=2, maxiter=1, dt=2e-2)).gains)
    ['k_e', 'k_n']
    """
    cases = scenario_set([sc.start], [(sc.model.wind_speed, sc.model.wind_direction)])
    return tune(
        derivation_on(sc, law),
        law,
        cases,
        sc.model,
        settle_by,
        duration=sc.duration,
        seed=budget.seed,
        popsize=budget.popsize,
        maxiter=budget.maxiter,
        tol=budget.tol,
        dt=budget.dt,
        initial=initial,
    )


def row_of(result: TuneResult, best_found: float | None = None) -> dict[str, Any]:
    """One table row of a tuned law: tuned and own gains, their settling times and efforts, and effort / best found.

    Parameters
    ----------
    result
        The law's tune.
    best_found
        The OCP's best-found effort at the settle-by time (None: not solved).

    Returns
    -------
    dict
        JSON-ready row; ``effort_over_best_found`` is None where the tuned law misses the constraints or there is no bound.

    Examples
    --------
    >>> sc = dataclasses.replace(limited(load_scenario("table1"), 45.0), duration=3.0)
    >>> row = row_of(tune_on(sc, "gvf", 2.0, Budget(popsize=2, maxiter=1, dt=2e-2)))
    >>> row["law"], row["effort_over_best_found"]
    ('gvf', None)
    """
    t, p = result.summary("tuned"), result.summary("paper")
    effort = t["worst_effort"] if t["meets_constraints"] else None
    return {
        "law": result.law,
        "gains": result.gains,
        "paper_gains": result.paper_gains,
        "tuned": t,
        "paper": p,
        "settling_time_s": t["worst_settling_time_s"],
        "control_effort": t["worst_effort"],
        "paper_settling_time_s": p["worst_settling_time_s"],
        "paper_control_effort": p["worst_effort"],
        "meets_constraints": t["meets_constraints"],
        "paper_meets_constraints": p["meets_constraints"],
        "effort_change_vs_paper": (t["worst_effort"] / p["worst_effort"] - 1.0) if t["worst_effort"] and p["worst_effort"] else None,
        "best_found_at_settle_by": best_found,
        "effort_over_best_found": effort / best_found if effort is not None and best_found else None,
        "evaluations": result.evaluations,
        "elapsed_s": result.elapsed_s,
    }


def tuned_table(
    sc: Scenario, laws: Sequence[str] = TUNED_LAWS, settle_by: float = SETTLE_BY_S, budget: Budget = BUDGET
) -> dict[str, TuneResult]:
    """Each law tuned on ``sc`` (whose model carries the bank limit); a law that cannot be flown there is left out.

    Parameters
    ----------
    sc
        The scenario.
    laws
        The laws to tune.
    settle_by
        Settle-by time (s).
    budget
        Optimiser budget.

    Returns
    -------
    dict
        ``{law: TuneResult}``.

    Examples
    --------
    >>> sc = dataclasses.replace(limited(load_scenario("table1"), 45.0), duration=3.0)
    >>> list(tuned_table(sc, ["gvf"], 2.0, Budget(popsize=2, maxiter=1, dt=2e-2)))
    ['gvf']
    """
    from acvf_design.errors import AcvfError

    out: dict[str, TuneResult] = {}
    for law in laws:
        try:
            out[law] = tune_on(sc, law, settle_by, budget)
        except AcvfError:
            continue
    return out


def law_front(sc: Scenario, law: str, settle_bys: Sequence[float], budget: Budget, first: TuneResult | None = None) -> list[dict[str, Any]]:
    """``law`` tuned at each settle-by time, ascending, each from the previous point's gains: the law's front.

    Parameters
    ----------
    sc
        The scenario.
    law
        The law's name.
    settle_bys
        Settle-by times (s).
    budget
        Optimiser budget.
    first
        A tune whose gains start the first point (None: the law's own gains).

    Returns
    -------
    list of dict
        One point per time: settle-by time, gains, settling time, effort, whether the constraints are met.

    Examples
    --------
    >>> sc = dataclasses.replace(limited(load_scenario("table1"), 45.0), duration=3.0)
    >>> [p["settle_by_s"] for p in law_front(sc, "gvf", [2.5, 2.0], Budget(popsize=2, maxiter=1, dt=2e-2))]
    [2.0, 2.5]
    """
    points = []
    previous = first.gains if first is not None else None
    for t_s in sorted(settle_bys):
        result = tune_on(sc, law, t_s, budget, initial=previous)
        s = result.summary("tuned")
        points.append(
            {
                "settle_by_s": t_s,
                "gains": result.gains,
                "settling_time_s": s["worst_settling_time_s"],
                "control_effort": s["worst_effort"],
                "meets_constraints": s["meets_constraints"],
            }
        )
        if s["meets_constraints"]:
            previous = result.gains
    return points


def law_fronts(
    sc: Scenario, tuned: dict[str, TuneResult], settle_bys: Sequence[float], settle_by: float, budget: Budget
) -> dict[str, list[dict[str, Any]]]:
    """Each tuned law's front: tuned again at every time of ``settle_bys``, with its ``settle_by`` tune as one more point.

    Parameters
    ----------
    sc
        The scenario.
    tuned
        ``{law: TuneResult}`` at ``settle_by`` (see :func:`tuned_table`).
    settle_bys
        The other settle-by times (s).
    settle_by
        The settle-by time of ``tuned`` (s).
    budget
        Optimiser budget.

    Returns
    -------
    dict
        ``{law: points sorted by settle-by time}`` (see :func:`law_front`).

    Examples
    --------
    >>> sc = dataclasses.replace(limited(load_scenario("table1"), 45.0), duration=3.0)
    >>> budget = Budget(popsize=2, maxiter=1, dt=2e-2)
    >>> fronts = law_fronts(sc, tuned_table(sc, ["gvf"], 2.0, budget), [2.5], 2.0, budget)
    >>> [p["settle_by_s"] for p in fronts["gvf"]]
    [2.0, 2.5]
    """
    fronts = {law: law_front(sc, law, settle_bys, budget, result) for law, result in tuned.items()}
    for law, result in tuned.items():
        s = result.summary("tuned")
        fronts[law].append(
            {
                "settle_by_s": settle_by,
                "gains": result.gains,
                "settling_time_s": s["worst_settling_time_s"],
                "control_effort": s["worst_effort"],
                "meets_constraints": s["meets_constraints"],
            }
        )
        fronts[law].sort(key=lambda p: p["settle_by_s"])
    return fronts


def ocp_front(
    sc: Scenario, settle_bys: Sequence[float], tuned: dict[str, TuneResult], intervals: int | None = None
) -> list[dict[str, Any]]:
    """The OCP's best-found front under ``sc``'s model (bank limit included), warm-started from the tuned laws' runs.

    Each tuned law is flown at :data:`WARM_START_DT` (the OCP re-solves every point from these runs on its own grid); a law
    that fails there is left out of the starts, with why.

    Parameters
    ----------
    sc
        The scenario.
    settle_bys
        Settle-by times (s).
    tuned
        ``{law: TuneResult}``: the warm starts.
    intervals
        Shooting intervals (None: 25 per second of horizon).

    Returns
    -------
    list of dict
        One point per settle-by time (see :class:`~acvf_design.studies.ocp_gap.FrontPoint`).

    Examples
    --------
    >>> ocp_front(load_scenario("table1"), [], {})
    []
    """
    from acvf_design.analysis.ocp import LawRun
    from acvf_design.sim.simulate import simulate
    from acvf_design.studies.ocp_gap import pareto_front

    # warm starts need no 1 ms accuracy: the OCP re-solves every point from them; each law flies its derivation of the tune,
    # on the compiled kernel where it can fly the run (every step recorded, as the scalar loop records them)
    runs = []
    for law, r in tuned.items():
        began = time.perf_counter()
        try:
            sim = simulate(derivation_on(sc, law), law, sc.start, sc.model, r.gains, duration=sc.duration, dt=WARM_START_DT)
        except Exception as exc:  # as law_runs: a law that fails here is skipped, with why
            runs.append(LawRun(law, None, f"{type(exc).__name__}: {' '.join(str(exc).split())}", time.perf_counter() - began))
            continue
        runs.append(LawRun(law, sim, None, time.perf_counter() - began))
    front = pareto_front(sc, settle_bys, runs, intervals, 0, None, "settled")
    return [p.to_dict() for p in front]


def front_at(front: Sequence[dict[str, Any]], t_s: float) -> float | None:
    """The OCP bound of ``front`` at settle-by time ``t_s``, else None.

    Parameters
    ----------
    front
        Points from :func:`ocp_front`.
    t_s
        The settle-by time (s).

    Returns
    -------
    float or None
        The bound of the point at that time.

    Examples
    --------
    >>> front_at([{"settle_by_s": 6.0, "bound": 250.0}], 6.0), front_at([], 6.0)
    (250.0, None)
    """
    for p in front:
        if abs(p["settle_by_s"] - t_s) < 1e-9:
            return p["bound"]
    return None


def non_dominated(points: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """The points (sorted by settling time) that no other point beats in both settling time and effort.

    Parameters
    ----------
    points
        Dicts with ``settling_time_s`` and ``control_effort``.

    Returns
    -------
    list of dict
        The non-dominated points.

    Examples
    --------
    >>> pts = [{"settling_time_s": 5.0, "control_effort": 300.0}, {"settling_time_s": 6.0, "control_effort": 310.0}]
    >>> non_dominated(pts) == pts[:1]
    True
    """
    out: list[dict[str, Any]] = []
    for p in sorted(points, key=lambda p: (p["settling_time_s"], p["control_effort"])):
        if not out or p["control_effort"] < out[-1]["control_effort"]:
            out.append(p)
    return out


def plot_fronts(fronts: dict[str, list[dict[str, Any]]], ocp: Sequence[dict[str, Any]], title: str, ax: Any = None) -> Any:
    """Each law's tuned front in its colour (dominated points hollow) and the OCP's best-found front in black.

    Parameters
    ----------
    fronts
        ``{law: points}`` (see :func:`law_fronts`).
    ocp
        The OCP's points (see :func:`ocp_front`).
    title
        The axes' title.
    ax
        Axes to draw on (None: a new figure).

    Returns
    -------
    matplotlib.figure.Figure
        The figure.

    Examples
    --------
    >>> fig = plot_fronts({"gvf": [{"settling_time_s": 5.0, "control_effort": 300.0, "meets_constraints": True}]}, [], "fronts")
    >>> import matplotlib.pyplot as plt; plt.close(fig)
    """
    import matplotlib.pyplot as plt

    from acvf_design.sim.plotting import law_color

    if ax is None:
        fig, ax = plt.subplots(figsize=(8, 5))
    else:
        fig = ax.figure
    feasible = [p for p in ocp if p.get("bound") is not None]
    if feasible:
        ax.plot([p["settle_by_s"] for p in feasible], [p["bound"] for p in feasible], "k.-", lw=1.5, label="OCP, best found")
    efforts = [p["bound"] for p in feasible]
    for law, points in fronts.items():
        ok = [p for p in points if p["meets_constraints"] and p["settling_time_s"] is not None]
        front = non_dominated(ok)
        if front:
            ax.plot(
                [p["settling_time_s"] for p in front],
                [p["control_effort"] for p in front],
                "o-",
                color=law_color(law),
                ms=5,
                label=f"{law}, tuned",
            )
        other = [p for p in ok if p not in front]
        if other:
            ax.plot(
                [p["settling_time_s"] for p in other],
                [p["control_effort"] for p in other],
                "o",
                color=law_color(law),
                ms=5,
                mfc="none",
                alpha=0.6,
            )
        efforts += [p["control_effort"] for p in ok]
    ax.set(xlabel="settling time (s)", ylabel="control effort ∫a_u² dt (m²/s³)", title=title)
    if efforts and max(efforts) > 10 * min(efforts):
        ax.set_yscale("log")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    return fig


def tuned_scenario(
    sc: Scenario,
    settle_by: float,
    extra: Sequence[float] = (),
    laws: Sequence[str] = TUNED_LAWS,
    budget: Budget = BUDGET,
    ocp: bool = True,
    fronts: bool | None = None,
) -> tuple[dict[str, Any], dict[str, TuneResult]]:
    """Every law tuned on ``sc`` to settle by ``settle_by``, the OCP's front there, and each law's front over ``extra``.

    Parameters
    ----------
    sc
        The scenario, its model carrying the bank limit (see :func:`limited`).
    settle_by
        Settle-by time of the tuned table (s).
    extra
        Further settle-by times of the fronts (s).
    laws
        Laws to tune.
    budget
        Optimiser budget of each tune.
    ocp
        Solve the OCP's front (at ``settle_by`` and ``extra``).
    fronts
        Tune each law's front over ``extra`` (None: with ``ocp``).

    Returns
    -------
    tuple
        The scenario's data (title, path, horizon, settle-by time, one row per law, the OCP front, the best found at the
        settle-by time and, where flown, ``fronts``), and the :class:`~acvf_design.analysis.tune.TuneResult` of each law.

    Examples
    --------
    >>> sc = dataclasses.replace(limited(load_scenario("table1"), BANK_LIMIT_DEG), duration=3.0)
    >>> data, tuned = tuned_scenario(sc, 2.0, laws=["gvf"], budget=Budget(popsize=2, maxiter=1, dt=2e-2), ocp=False)
    >>> [row["law"] for row in data["rows"]], "fronts" in data
    (['gvf'], False)
    """
    tuned = tuned_table(sc, laws, settle_by, budget)
    times = sorted({settle_by, *extra})
    ocp_points = ocp_front(sc, times, tuned) if ocp and tuned else []
    bound = front_at(ocp_points, settle_by)
    data: dict[str, Any] = {
        "title": sc.title,
        "path": sc.path,
        "horizon_s": sc.duration,
        "settle_by_s": settle_by,
        "rows": [row_of(r, bound) for r in tuned.values()],
        "ocp_front": ocp_points,
        "best_found_at_settle_by": bound,
    }
    if extra and (ocp if fronts is None else fronts):
        data["fronts"] = law_fronts(sc, tuned, extra, settle_by, budget)
    return data, tuned


def fronts_figure(name: str, data: dict[str, Any]) -> Any:
    """The figure of a :func:`tuned_scenario` result with fronts: each law's front against the OCP's.

    Parameters
    ----------
    name
        The scenario's name (for the title).
    data
        The scenario's data from :func:`tuned_scenario` (with ``fronts``).

    Returns
    -------
    matplotlib.figure.Figure
        See :func:`plot_fronts`.

    Examples
    --------
    >>> point = {"settle_by_s": 6.0, "settling_time_s": 5.9, "control_effort": 300.0, "meets_constraints": True}
    >>> fig = fronts_figure("table1", {"fronts": {"gvf": [point]}, "ocp_front": []})
    >>> fig.axes[0].get_title()
    'table1: each law tuned at several settle-by times, bank limit 45°'
    >>> import matplotlib.pyplot as plt; plt.close(fig)
    """
    return plot_fronts(data["fronts"], data["ocp_front"], f"{name}: each law tuned at several settle-by times, bank limit {BANK_LIMIT_DEG:g}°")


@register("tuned")
def tuned_study(
    cases: Sequence[tuple[str, float, Sequence[float]]] = CASES,
    laws: Sequence[str] = TUNED_LAWS,
    budget: Budget = BUDGET,
    ocp: bool = True,
    fronts: bool | None = None,
    duration: float | None = None,
    dt: float | None = None,
) -> StudyResult:
    """Every law tuned to each case's settle-by time under the bank limit, its front over its gains, and the OCP front.

    Parameters
    ----------
    cases
        ``(scenario, settle-by time s, extra settle-by times of the fronts)`` per scenario.
    laws
        Laws to tune.
    budget
        Optimiser budget of each tune.
    ocp
        Solve the OCP's front.
    fronts
        Tune each law's front (None: with ``ocp``).
    duration
        Override every scenario's horizon (s).
    dt
        Override the tuning step of ``budget`` (s).

    Returns
    -------
    StudyResult
        ``tuned.json`` (each scenario's data and tune results), one CSV row per scenario and law, and a front figure per
        scenario with fronts.

    Examples
    --------
    >>> result = tuned_study([("table1", 2.0, ())], ["gvf"], Budget(popsize=2, maxiter=1, dt=2e-2), ocp=False, duration=3.0)
    >>> [row["law"] for row in result.rows], sorted(result.figures)
    (['gvf'], [])
    """
    started = time.perf_counter()
    if dt is not None:
        budget = dataclasses.replace(budget, dt=dt)
    payload: dict[str, Any] = {"bank_limit_deg": BANK_LIMIT_DEG, "budget": budget.to_dict(), "scenarios": {}}
    figures: dict[str, Any] = {}
    rows = []
    for name, settle_by, extra in cases:
        sc = limited(load_scenario(name), BANK_LIMIT_DEG)
        if duration is not None:
            sc = dataclasses.replace(sc, duration=duration)
        data, tuned = tuned_scenario(sc, settle_by, extra, laws, budget, ocp, fronts)
        payload["scenarios"][name] = {**data, "tune": {law: r.to_dict() for law, r in tuned.items()}}
        rows += [{"scenario": name, "law": row["law"], **{k: v for k, v in row.items() if not isinstance(v, dict)}} for row in data["rows"]]
        if "fronts" in data:
            figures[f"tuned_front_{name}"] = fronts_figure(name, data)
    payload["elapsed_s"] = time.perf_counter() - started
    return StudyResult("tuned", payload, rows=rows, figures=figures)


__all__ = [
    "BANK_LIMIT_DEG",
    "BUDGET",
    "CASES",
    "QUICK_BUDGET",
    "SETTLE_BY_S",
    "TUNED_LAWS",
    "WARM_START_DT",
    "Budget",
    "derivation_on",
    "front_at",
    "fronts_figure",
    "law_front",
    "law_fronts",
    "limited",
    "non_dominated",
    "ocp_front",
    "plot_fronts",
    "row_of",
    "tune_on",
    "tuned_scenario",
    "tuned_study",
    "tuned_table",
]
