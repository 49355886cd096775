"""Gain design by optimisation: scipy's differential evolution over a law's gains, each generation one batch.

Why differential evolution (``scipy.optimize.differential_evolution``) and not CMA-ES: the cost is a
simulation with a hard settling constraint, so it is flat (the penalty) over much of the space and only
piecewise smooth elsewhere; DE needs no gradient and no step-size adaptation, ranks penalised and
feasible candidates consistently, is in scipy (no extra dependency) and, with ``vectorized=True``, hands
over the whole population at once — which is what the compiled batched kernel wants: population x
scenarios runs in one call (:func:`~acvf_design.analysis.tune.objective.evaluate`). The law's own
(published) gains are put into the first population (``x0``), so when they are feasible the result is
never worse than them. ``updating="deferred"`` (required by ``vectorized``) and a seeded generator make
a run reproducible: the same ``seed`` gives the same gains (the batched runs are deterministic).

Tuning runs at a coarser step than the simulator's default (``dt``, 2 ms by default); the result is
then flown again at ``check_dt`` (1 ms, what ``acvf simulate`` uses; one batch, whose metrics equal the
single-run simulator's to 1e-12), and those are the metrics reported. The settling constraint keeps a small
margin (``settle_margin``) so the change of step does not move a boundary optimum past ``settle_by``.

What it returns is a :class:`TuneResult`: the tuned gains, their check on every scenario beside the law's
own gains (:class:`CaseCheck`), and the history of the search.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from acvf_design.analysis.tune.objective import TuneCase, TuneProblem, evaluate, peak_bank, run_batch
from acvf_design.analysis.tune.space import GainSpace, gain_space
from acvf_design.errors import ParameterError
from acvf_design.fileio import jsonable
from acvf_design.laws import Law
from acvf_design.laws.derive import Derivation
from acvf_design.paths import PathSpec
from acvf_design.sim.loop import resolve
from acvf_design.sim.metrics import SETTLING_BAND, Metrics
from acvf_design.sim.model import GRAVITY, Model, crab_cosine

#: Default step of the tuning runs (s); the result is checked at :data:`CHECK_DT`.
TUNE_DT = 2e-3
#: Step of the check runs (s): the simulator's default.
CHECK_DT = 1e-3


def tune(
    path: PathSpec | str | Derivation,
    law: Law | str,
    cases: Sequence[TuneCase],
    model: Model,
    settle_by: float,
    bank_limit: float | None = None,
    duration: float | None = None,
    robust: str = "worst",
    weight_settling: float = 0.0,
    seed: int = 0,
    popsize: int = 10,
    maxiter: int = 40,
    tol: float = 1e-3,
    dt: float = TUNE_DT,
    check_dt: float = CHECK_DT,
    settle_margin: float | None = None,
    bounds: Mapping[str, tuple[float, float]] | None = None,
    only: Sequence[str] | None = None,
    show_progress: bool = False,
    check: bool = True,
    initial: Mapping[str, float] | None = None,
    scheduler: str | None = None,
    connect_timeout: float = 30.0,
    band: float = SETTLING_BAND,
) -> TuneResult:
    """Tune ``law``'s gains on ``path`` for least effort over the scenario set ``cases`` (see the module docstring).

    Parameters
    ----------
    path
        The path (text or parsed spec), or a law already derived on it (then ``law`` is not used).
    law
        The law (a registered name or a :class:`~acvf_design.laws.Law`).
    cases
        Starts x winds (:func:`~acvf_design.analysis.tune.objective.scenario_set`).
    model
        Airspeed and the vehicle's limits; with ``bank_limit`` given and ``model.bank_limit`` unset the
        model gets the limit too, so the runs fly the bank-limited vehicle where the model supports it.
    settle_by
        Every scenario must settle (|e| <= ``band`` to the end of the horizon) by this time (s).
    bank_limit
        Largest bank allowed (radians); default the model's ``bank_limit`` (None: no bank constraint).
    duration
        Horizon (s); default the path's (15 s for y = f(x)), as :func:`~acvf_design.sim.simulate.simulate`.
    robust
        How the scenarios' costs combine: ``"worst"`` (the largest) or ``"mean"``.
    weight_settling
        Weight of the settling time added to the effort in the cost (0: effort alone).
    seed
        Seed of the optimiser's generator: the same seed gives the same gains.
    popsize
        Differential evolution's population multiplier (population = popsize x number of gains), >= 2.
    maxiter
        Generations after the initial population, >= 1.
    tol
        Differential evolution's relative convergence tolerance.
    dt
        RK4 step of the tuning runs (s).
    check_dt
        RK4 step of the final check runs (s), the metrics reported.
    settle_margin
        Margin of the settling constraint (s); default 1 % of ``settle_by`` (at least 0.01 s) when
        ``dt != check_dt``, else 0. ``settle_by`` must be above it.
    bounds
        ``{gain: (low, high)}`` replacing the search bounds of those gains (:func:`~acvf_design.analysis.tune.space.gain_space`).
    only
        Tune only these gains (the others keep the law's values); default every tunable gain.
    show_progress
        Show a progress bar over the generations.
    check
        Fly the tuned and the law's own gains again at ``check_dt`` (the reported metrics).
    initial
        Gains put into the first population (default the law's own); e.g. a neighbouring point of a front.
    scheduler
        ``"tcp://host:port"`` of a Dask scheduler: each generation is evaluated there in chunks
        (:class:`~acvf_design.analysis.tune.distributed.DaskEvaluator`; the same gains as locally for
        the same seed); ``None`` (default) evaluates it here as one batch.
    connect_timeout
        Seconds to wait for the scheduler.
    band
        Half-width of the settling band, m (default 0.2 m, the paper's).

    Returns
    -------
    TuneResult
        The best candidate found, feasible or not (``feasible``, ``violation``), and its check runs.

    Raises
    ------
    ParameterError
        For a settle-by at or below the settling margin, bad bounds, population or problem settings.

    Examples
    --------
    A tiny search (two candidates per gain, one generation, no check runs):

    >>> from acvf_design.analysis.tune import scenario_set, tune
    >>> from acvf_design.sim.model import Model
    >>> cases = scenario_set([(0.0, 30.0, 0.0)], [(0.0, 0.0)])
    >>> result = tune("10*sin(0.05*x)", "proposed", cases, Model(10.0), settle_by=8.0, duration=10.0,
    ...               popsize=2, maxiter=1, check=False)
    >>> sorted(result.gains), len(result.history)
    (['eps', 'eta', 'k'], 2)
    """
    from scipy.optimize import differential_evolution
    from tqdm import tqdm

    derivation = resolve(path, law)
    space = gain_space(derivation.law, bounds, only)
    if bank_limit is None:
        bank_limit = model.bank_limit
    elif model.bank_limit is None:
        model = dataclasses.replace(model, bank_limit=bank_limit)
    horizon = float(duration if duration is not None else derivation.spec.default_duration_s)
    if int(popsize) != popsize or popsize < 2 or int(maxiter) != maxiter or maxiter < 1:
        raise ParameterError(f"popsize must be >= 2 and maxiter >= 1 (whole numbers), got {popsize!r} and {maxiter!r}")
    if settle_margin is None:
        settle_margin = max(0.01 * settle_by, 0.01) if not math.isclose(dt, check_dt) else 0.0
    problem = TuneProblem(
        derivation,
        list(cases),
        model,
        float(settle_by),
        bank_limit,
        horizon,
        float(dt),
        robust,
        float(weight_settling),
        float(settle_margin),
        band=float(band),
    )
    history: list[dict[str, Any]] = []
    best: dict[str, Any] = {"cost": math.inf, "z": None}
    started = time.perf_counter()
    remote = None
    if scheduler is not None:
        from acvf_design.analysis.tune.distributed import DaskEvaluator

        remote = DaskEvaluator(problem, scheduler, connect_timeout)
    bar = tqdm(total=int(maxiter) + 1, desc=f"tune {derivation.law.name}", unit="gen", disable=not show_progress, leave=False)

    def objective(z: np.ndarray) -> np.ndarray:
        z = np.atleast_2d(np.asarray(z, dtype=float).T).T  # (n_gains, m)
        gains_z = space.gains(z)
        result = remote(gains_z) if remote is not None else evaluate(problem, gains_z)
        i = int(np.argmin(result.cost))
        if result.cost[i] < best["cost"]:
            best.update(
                cost=float(result.cost[i]),
                z=z[:, i].copy(),
                feasible=bool(result.feasible[i].all()),
                violation=[float(v) for v in np.maximum(result.violation[i], 0.0)],
            )
        best_gains = space.gains(best["z"])
        history.append(
            {
                "generation": len(history),
                "candidates": int(z.shape[1]),
                "runs": int(z.shape[1] * len(problem.cases)),
                "best_cost": best["cost"],
                "best_feasible": best["feasible"],
                "generation_best_cost": float(result.cost[i]),
                "feasible_fraction": float(np.mean(result.feasible.all(axis=1))),
                "best_gains": {k: float(v) for k, v in best_gains.items()},
                "elapsed_s": time.perf_counter() - started,
            }
        )
        bar.update(1)
        return result.cost

    rng = np.random.default_rng(seed)
    try:
        out = differential_evolution(
            objective,
            space.log_bounds,
            maxiter=int(maxiter),
            popsize=int(popsize),
            tol=tol,
            rng=rng,
            polish=False,
            updating="deferred",
            vectorized=True,
            x0=space.vector(dict(initial) if initial is not None else space.default_gains()),
            init="latinhypercube",
        )
    finally:
        bar.close()
        if remote is not None:
            remote.close()
    z_best = best["z"] if best["z"] is not None else out.x
    gains = {k: float(v) for k, v in space.gains(z_best).items()}
    elapsed = time.perf_counter() - started
    tuned_checks = paper_checks = None
    if check:
        tuned_checks = check_cases(problem, gains, check_dt)
        paper_checks = check_cases(problem, space.default_gains(), check_dt)
    return TuneResult(
        law=derivation.law.name,
        path=derivation.spec.text,
        space=space,
        gains=gains,
        paper_gains=space.default_gains(),
        cost=float(best["cost"]),
        feasible=bool(best.get("feasible", False)),
        violation=best.get("violation") or [],
        problem={**_problem_dict(problem, seed, popsize, maxiter, tol, check_dt), "evaluated_on": _where(remote)},
        history=history,
        tuned=tuned_checks,
        paper=paper_checks,
        message=str(out.message),
        evaluations=int(sum(h["candidates"] for h in history)),
        elapsed_s=elapsed,
    )


def check_cases(problem: TuneProblem, gains: Mapping[str, float], dt: float) -> list[CaseCheck]:
    """Fly ``gains`` on every case at ``dt`` and check the constraints (one batch; its metrics equal the single-run simulator's to 1e-12).

    Parameters
    ----------
    problem
        The tuning problem (its cases, model and constraints).
    gains
        The gains flown (the other parameters at the problem's fixed values or the law's defaults).
    dt
        RK4 step (s).

    Returns
    -------
    list of CaseCheck
        One check per case, in the problem's order.

    Examples
    --------
    >>> from acvf_design.analysis.tune import TuneProblem, scenario_set
    >>> from acvf_design.laws.derive import derive
    >>> from acvf_design.sim.model import Model
    >>> problem = TuneProblem(derive("10*sin(0.05*x)", "proposed"), scenario_set([(0.0, 30.0, 0.0)], [(0.0, 0.0)]),
    ...                       Model(10.0), settle_by=8.0, bank_limit=None, duration=10.0, dt=2e-3)
    >>> (check,) = check_cases(problem, {"k": 0.12}, dt=1e-3)
    >>> check.ok, round(check.metrics.settling_time_s, 2) < 8.0
    (True, True)
    """
    params = {**problem.fixed_params, **gains}
    starts = np.array([c.start for c in problem.cases], dtype=float)
    winds = np.array([c.wind for c in problem.cases], dtype=float)
    batch = run_batch(
        problem.derivation,
        problem.backend,
        starts=starts,
        model=problem.model,
        params=params,
        duration=problem.duration,
        dt=dt,
        wind=(winds[:, 0], winds[:, 1]),
        band=problem.band,
    )
    checks = []
    for case, m, failure in zip(problem.cases, batch.metrics, batch.failures, strict=True):
        if m is None:
            checks.append(CaseCheck(case, None, None, False, failure))
            continue
        bank, _ = peak_bank(m, case, problem.model.airspeed)
        ok = bool(m.settled and m.settling_time_s is not None and m.settling_time_s <= problem.settle_by)
        if problem.bank_limit is not None:
            ok = ok and bank <= problem.bank_limit + problem.bank_tolerance
        checks.append(CaseCheck(case, m, bank, ok))
    return checks


def realised_peak_bank(history: Mapping[str, np.ndarray], model: Model) -> float:
    """Largest |φ| (radians) of a recorded run: the bank of a coordinated turn that gives its course rate.

    φ = atan(v_g χ̇ / (g cos(χ − ψ))) inverts χ̇ = (g / v_g) tan φ cos(χ − ψ) exactly, so it is the bank
    flown whatever the model does to the command (limit, roll lag).

    Parameters
    ----------
    history
        The run's ``chi``, ``v_g`` and ``chi_dot`` samples.
    model
        Its airspeed and wind.

    Returns
    -------
    float
        The largest bank (radians).

    Examples
    --------
    >>> import numpy as np
    >>> from acvf_design.sim.model import GRAVITY, Model
    >>> history = {"chi": np.zeros(2), "v_g": np.full(2, 10.0), "chi_dot": np.array([0.0, GRAVITY / 10.0])}
    >>> round(float(np.degrees(realised_peak_bank(history, Model(10.0, 0.0, 0.0)))), 6)
    45.0
    """
    wx, wy = model.wind
    cos_crab = crab_cosine(history["chi"], model.airspeed, wx, wy)
    phi = np.arctan(history["v_g"] * history["chi_dot"] / (GRAVITY * cos_crab))
    return float(np.max(np.abs(phi)))


def _where(remote: Any) -> dict[str, Any]:
    """Where the generations were evaluated: here (one batch each) or on a Dask cluster (chunks)."""
    if remote is None:
        return {"scheduler": None, "batches": "one batch per generation, in this process"}
    return {**remote.describe(), "batches": "chunks of whole kernel blocks per generation, gathered in order"}


def _problem_dict(problem: TuneProblem, seed: int, popsize: int, maxiter: int, tol: float, check_dt: float) -> dict[str, Any]:
    m = problem.model
    return {
        "settle_by_s": problem.settle_by,
        "settle_margin_s": problem.settle_margin,
        "bank_limit_deg": math.degrees(problem.bank_limit) if problem.bank_limit is not None else None,
        "bank_tolerance_deg": math.degrees(problem.bank_tolerance),
        "model_bank_limit_deg": math.degrees(m.bank_limit) if m.bank_limit is not None else None,
        "roll_tau_s": m.roll_tau,
        "roll_rate_limit_deg_s": None if m.roll_rate_limit is None else math.degrees(m.roll_rate_limit),
        "roll_delay_s": m.roll_delay,
        "band_m": problem.band,
        "a_max": m.a_max,
        "airspeed": m.airspeed,
        "duration_s": problem.duration,
        "dt": problem.dt,
        "check_dt": check_dt,
        "robust": problem.robust,
        "weight_settling": problem.weight_settling,
        "objective": "effort ∫a_u² dt"
        + (" + weight x settling time" if problem.weight_settling else "")
        + f", {problem.robust} over the scenarios",
        "optimiser": "scipy.optimize.differential_evolution (vectorized, deferred updating, latin hypercube init, the law's gains in the first population)",
        "seed": seed,
        "popsize": popsize,
        "maxiter": maxiter,
        "tol": tol,
        "scenarios": [c.to_dict() for c in problem.cases],
    }


@dataclass
class CaseCheck:
    """One scenario flown at the check step: metrics, realised peak bank and whether it meets the constraints.

    Parameters
    ----------
    case
        The scenario.
    metrics
        Its run's metrics, ``None`` where it could not be flown.
    peak_bank
        The run's peak bank (radians), ``None`` where it could not be flown.
    ok
        It settled by the settle-by time within the bank limit.
    error
        Why it could not be flown, ``None`` when it was.

    Examples
    --------
    >>> from acvf_design.analysis.tune.objective import TuneCase
    >>> CaseCheck(TuneCase((0.0, 30.0, 0.0), 0.0, 0.0), None, None, False, "left the domain").to_dict()["error"]
    'left the domain'
    """

    case: TuneCase
    metrics: Metrics | None
    peak_bank: float | None
    ok: bool
    error: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: the case, the metrics (``None`` where it could not be flown), ``peak_bank_deg`` and ``meets_constraints``."""
        return {
            **self.case.to_dict(),
            **(self.metrics.to_dict() if self.metrics is not None else {}),
            "peak_bank_deg": math.degrees(self.peak_bank) if self.peak_bank is not None else None,
            "meets_constraints": self.ok,
            "error": self.error,
        }


def _worst(checks: list[CaseCheck] | None, key: str) -> float | None:
    if not checks or any(c.metrics is None for c in checks):
        return None
    if key == "settling_time_s":
        values = [c.metrics.settling_time_s for c in checks if c.metrics is not None]
        return None if any(v is None for v in values) else max(v for v in values if v is not None)
    if key == "peak_bank":
        return max(c.peak_bank for c in checks if c.peak_bank is not None)
    return max(float(getattr(c.metrics, key)) for c in checks if c.metrics is not None)


def _mean_effort(checks: list[CaseCheck] | None) -> float | None:
    if not checks or any(c.metrics is None for c in checks):
        return None
    return sum(c.metrics.control_effort for c in checks if c.metrics is not None) / len(checks)


@dataclass(repr=False)
class TuneResult:
    """The outcome of :func:`~acvf_design.analysis.tune.optimiser.tune`.

    Attributes
    ----------
    law, path
        The law's name and the path's text.
    space
        The gains searched and their bounds.
    gains
        The tuned gains (the best candidate found: a local optimum of the penalised cost, not a proven one).
    paper_gains
        The law's own gains (its published or flight-stack defaults), flown for comparison.
    cost, feasible
        The best penalised cost found at the tuning step, and whether it met every constraint there.
    violation
        The best candidate's relative constraint violation on each scenario at the tuning step (0 where it
        meets every constraint; see :mod:`~acvf_design.analysis.tune.objective`).
    problem
        Settings: settle-by, bank limit, horizon, steps, robust mode, optimiser settings, the scenarios.
    history
        One record per batch the optimiser evaluated (generation 0 = the initial population).
    tuned, paper
        The check runs (at ``check_dt``) of the tuned and the law's own gains, one per scenario; ``None`` unchecked.
    message
        The optimiser's stopping message.
    evaluations
        Candidates evaluated (each flies every scenario).
    elapsed_s
        Wall time of the optimisation (s).
    extra
        Further JSON fields the caller adds to :meth:`to_dict`.

    Examples
    --------
    >>> from acvf_design.analysis.tune import scenario_set, tune
    >>> from acvf_design.sim.model import Model
    >>> result = tune("10*sin(0.05*x)", "proposed", scenario_set([(0.0, 30.0, 0.0)], [(0.0, 0.0)]), Model(10.0),
    ...               settle_by=4.0, duration=5.0, popsize=2, maxiter=1)
    >>> result.law, len(result.tuned), "worst_effort" in result.summary()
    ('proposed', 1, True)
    """

    law: str
    path: str
    space: GainSpace
    gains: dict[str, float]
    paper_gains: dict[str, float]
    cost: float
    feasible: bool
    problem: dict[str, Any]
    history: list[dict[str, Any]]
    tuned: list[CaseCheck] | None
    paper: list[CaseCheck] | None
    violation: list[float] = field(default_factory=list)
    message: str = ""
    evaluations: int = 0
    elapsed_s: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def verified(self) -> bool:
        """True when every check run of the tuned gains meets the constraints."""
        return bool(self.tuned) and all(c.ok for c in self.tuned or [])

    @property
    def meets_constraints(self) -> bool:
        """True when the best candidate met every constraint at the tuning step and on every check run (where flown)."""
        return self.feasible and (self.tuned is None or self.verified)

    def infeasible_reason(self) -> str | None:
        """Why the tuned gains do not meet the constraints, in one line; ``None`` when they do."""
        if self.meets_constraints:
            return None
        gains = ", ".join(f"{k} = {v:.4g}" for k, v in self.gains.items())
        if not self.feasible:
            worst = max(self.violation, default=math.inf)
            return (
                f"no candidate met the constraints (settle by {self.problem.get('settle_by_s', math.nan):g} s"
                + (f", bank within {self.problem['bank_limit_deg']:g} deg" if self.problem.get("bank_limit_deg") is not None else "")
                + f") in {self.evaluations} candidates; the best found ({gains}) misses them by a relative violation of {worst:.3g}"
            )
        missed = sum(1 for c in self.tuned or [] if not c.ok)
        return (
            f"the best candidate ({gains}) met the constraints at the tuning step but misses them on {missed} of "
            f"{len(self.tuned or [])} check run(s) at the check step"
        )

    def at_bounds(self, tolerance: float = 0.01) -> list[str]:
        """The tuned gains within ``tolerance`` (in log10) of a search bound: widen those bounds (``--bounds``) to look further.

        Parameters
        ----------
        tolerance
            Distance to a bound that counts as at it, in log10.

        Returns
        -------
        list of str
            The gains at a bound.
        """
        out = []
        for name, lo, hi in zip(self.space.names, self.space.lower, self.space.upper, strict=True):
            z = math.log10(self.gains[name])
            if z - math.log10(lo) < tolerance or math.log10(hi) - z < tolerance:
                out.append(name)
        return out

    def summary(self, which: str = "tuned") -> dict[str, Any]:
        """Worst settling time, worst and mean effort, worst peak bank (deg) and whether all checks pass, of ``tuned`` or ``paper``.

        Parameters
        ----------
        which
            ``"tuned"`` (the tuned gains' check runs) or ``"paper"`` (the law's own gains').

        Returns
        -------
        dict
            The summary.
        """
        checks = self.tuned if which == "tuned" else self.paper
        bank = _worst(checks, "peak_bank")
        return {
            "worst_settling_time_s": _worst(checks, "settling_time_s"),
            "worst_effort": _worst(checks, "control_effort"),
            "mean_effort": _mean_effort(checks),
            "worst_peak_bank_deg": math.degrees(bank) if bank is not None else None,
            "all_settled": bool(checks) and all(c.metrics is not None and c.metrics.settled for c in checks or []),
            "meets_constraints": bool(checks) and all(c.ok for c in checks or []),
        }

    def __repr__(self) -> str:
        gains = ", ".join(f"{k} = {v:.4g}" for k, v in self.gains.items())
        s = self.summary()
        settle = f"{s['worst_settling_time_s']:.2f} s" if s["worst_settling_time_s"] is not None else "not settled"
        effort = f"{s['worst_effort']:.4g}" if s["worst_effort"] is not None else "-"
        return (
            f"TuneResult({self.law!r} on {self.path!r}: {gains}; worst settling {settle}, worst effort {effort} m²/s³, "
            f"{'meets' if self.verified else 'does NOT meet'} the constraints; {self.evaluations} candidates, {len(self.history)} batches)"
        )

    def to_dict(self) -> dict[str, Any]:
        """Strict-JSON form: ``gains``, ``scenarios`` (the tuned gains' check runs), ``history`` and the rest."""
        return jsonable(
            {
                "law": self.law,
                "path": self.path,
                "gains": self.gains,
                "paper_gains": self.paper_gains,
                "space": self.space.to_dict(),
                "scenarios": [c.to_dict() for c in self.tuned or []],
                "paper_scenarios": [c.to_dict() for c in self.paper or []],
                "tuned_summary": self.summary("tuned"),
                "paper_summary": self.summary("paper"),
                "feasible": self.meets_constraints,
                "violation": max(self.violation, default=None),
                "violation_by_scenario": self.violation,
                "verified": self.verified,
                "gains_at_bounds": self.at_bounds(),
                "cost_best_found": self.cost,
                "feasible_at_tuning_step": self.feasible,
                "label": "best found (a local optimum of the penalised cost, not a proven minimum)",
                "problem": self.problem,
                "history": self.history,
                "message": self.message,
                "evaluations": self.evaluations,
                "elapsed_s": self.elapsed_s,
                **self.extra,
            }
        )

    def plot(self, ax: Any = None) -> Any:
        """Two panels: the best cost per batch (log) and each scenario's (settling time, effort), tuned and the law's own gains.

        ``ax``: two axes to draw on (a new figure when None); returns the figure. The backend is left as it is.

        Parameters
        ----------
        ax
            Two axes to draw on; a new figure when ``None``.

        Returns
        -------
        matplotlib.figure.Figure
            The figure drawn on.
        """
        import matplotlib.pyplot as plt

        from acvf_design.sim.plotting import law_color

        if ax is None:
            fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        else:
            axes = list(ax)
            fig = axes[0].figure
        gens = [h["generation"] for h in self.history]
        costs = [h["best_cost"] for h in self.history]
        feasible = [h["best_feasible"] for h in self.history]
        axes[0].plot(gens, costs, "-", color=law_color(self.law))
        axes[0].plot(
            [g for g, f in zip(gens, feasible, strict=True) if f],
            [c for c, f in zip(costs, feasible, strict=True) if f],
            ".",
            color=law_color(self.law),
            label="best is feasible",
        )
        axes[0].set(yscale="log", xlabel="generation", ylabel="best penalised cost (m²/s³)", title=f"{self.law}: differential evolution")
        axes[0].grid(True, which="both", alpha=0.3)
        axes[0].legend(fontsize=8, loc="upper right")
        for checks, marker, label in ((self.paper, "x", "law's own gains"), (self.tuned, "o", "tuned")):
            points = [
                (c.metrics.settling_time_s, c.metrics.control_effort) for c in checks or [] if c.metrics is not None and c.metrics.settled
            ]
            if points:
                xs, ys = zip(*points, strict=True)
                axes[1].plot(xs, ys, marker, ls="none", color=law_color(self.law), ms=7, mfc="none" if marker == "o" else None, label=label)
        settle_by = self.problem.get("settle_by_s")
        if settle_by:
            axes[1].axvline(settle_by, color="0.4", ls="--", lw=1, label=f"settle-by {settle_by:g} s")
        bank = self.problem.get("bank_limit_deg")
        axes[1].set(
            xlabel="settling time (s)",
            ylabel="control effort ∫a_u² dt (m²/s³)",
            title="per scenario" + (f", bank limit {bank:g}°" if bank is not None else ""),
        )
        axes[1].grid(True, alpha=0.3)
        axes[1].legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        fig.tight_layout()
        return fig


__all__ = ["CHECK_DT", "TUNE_DT", "CaseCheck", "TuneResult", "tune"]
