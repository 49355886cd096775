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
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from acvf_design.analysis.tune.objective import TuneCase, TuneProblem, evaluate, peak_bank, run_batch
from acvf_design.analysis.tune.result import CaseCheck, TuneResult
from acvf_design.analysis.tune.space import GainSpace, gain_space
from acvf_design.errors import ParameterError
from acvf_design.laws import Law
from acvf_design.laws.derive import Derivation
from acvf_design.paths import PathSpec
from acvf_design.sim.loop import resolve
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
) -> TuneResult:
    """Tune ``law``'s gains on ``path`` over the scenario set ``cases`` (see the module docstring).

    Parameters
    ----------
    cases
        Starts x winds (:func:`~acvf_design.analysis.tune.objective.scenario_set`).
    model
        Airspeed and the vehicle's limits; with ``bank_limit`` given and ``model.bank_limit`` unset the
        model gets the limit too, so the runs fly the bank-limited vehicle where the model supports it.
    settle_by
        Every scenario must settle (|e| <= 0.2 m to the end of the horizon) by this time (s).
    bank_limit
        Largest bank allowed (radians); default the model's ``bank_limit`` (None: no bank constraint).
    duration
        Horizon (s); default the path's (15 s for y = f(x)), as :func:`~acvf_design.sim.simulate.simulate`.
    popsize, maxiter, tol
        Differential evolution's population multiplier (population = popsize x number of gains),
        generations and relative convergence tolerance.
    dt, check_dt
        RK4 step of the tuning runs and of the final check (s).
    settle_margin
        Margin of the settling constraint (s); default 1 % of ``settle_by`` (at least 0.01 s) when
        ``dt != check_dt``, else 0. ``settle_by`` must be above it.

    Returns
    -------
    TuneResult
        The best candidate found, feasible or not (``feasible``, ``violation``), and its check runs.

    Raises
    ------
    ParameterError
        For a settle-by at or below the settling margin, bad bounds, population or problem settings.
    check
        Fly the tuned and the law's own gains again at ``check_dt`` (the reported metrics).
    initial
        Gains put into the first population (default the law's own); e.g. a neighbouring point of a front.
    scheduler, connect_timeout
        ``"tcp://host:port"`` of a Dask scheduler: each generation is evaluated there in chunks
        (:class:`~acvf_design.analysis.tune.distributed.DaskEvaluator`; the same gains as locally for
        the same seed); ``None`` (default) evaluates it here as one batch. Seconds to wait for the scheduler.
    """
    from scipy.optimize import differential_evolution
    from tqdm import tqdm

    derivation = resolve(path, law)
    space = gain_space(derivation.law, bounds, only)
    if bank_limit is None:
        bank_limit = model.bank_limit
    elif model.bank_limit is None:
        model = Model(model.airspeed, model.wind_speed, model.wind_direction, model.a_max, bank_limit, model.roll_tau)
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
    """Fly ``gains`` on every case at ``dt`` and check the constraints (one batch; its metrics equal the single-run simulator's to 1e-12)."""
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


__all__ = ["CHECK_DT", "TUNE_DT", "GainSpace", "check_cases", "realised_peak_bank", "tune"]
