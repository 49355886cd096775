"""How long building and solving the Table I problem takes, once and as a multi-start (``acvf bench``'s ``ocp`` entry)."""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from acvf_design.analysis.ocp.problem import DEFAULT_INTERVALS, OcpProblem
from acvf_design.analysis.ocp.transcription import Transcription
from acvf_design.analysis.ocp.warm_starts import guess_from_history, law_runs
from acvf_design.errors import ParameterError
from acvf_design.sim.model import Model
from acvf_design.sim.simulate import DEFAULT_DT, TABLE1_START


def _spread(values: list[float]) -> dict[str, float]:
    arr = np.asarray(values)
    return {"median": float(np.median(arr)), "min": float(arr.min()), "max": float(arr.max())}


def ocp_benchmark(intervals: int = DEFAULT_INTERVALS, settle_by: float = 4.24, repeats: int = 5) -> dict[str, Any]:
    """Build and solve the Table I problem warm-started from the proposed law; times in s.

    The proposed law's closed-loop run (the warm start) is simulated once, outside the timing. Each
    repeat builds a fresh :class:`Transcription` and solves it once.

    Parameters
    ----------
    intervals
        ``N``, the number of shooting intervals.
    settle_by
        The settle-by time (s).
    repeats
        How many times the NLP is built and solved (>= 1).

    Returns
    -------
    dict
        The median and spread of ``build_time_s``, ``solve_time_s`` and their sum over the repeats, the
        time of the warm start's run, the bound, IPOPT's status and iteration count.

    Raises
    ------
    ParameterError
        For ``repeats < 1``.

    Examples
    --------
    >>> out = ocp_benchmark(intervals=20, repeats=1)
    >>> out["solver_status"], sorted(out["solve_time_s"])
    ('Solve_Succeeded', ['max', 'median', 'min'])
    """
    if repeats < 1:
        raise ParameterError(f"repeats must be >= 1, got {repeats}")
    problem = OcpProblem("10*sin(0.05*x)", settle_by, TABLE1_START, Model.from_degrees(10.0, 5.0, 30.0), 15.0, intervals)
    t0 = time.perf_counter()
    (run,) = law_runs(problem.spec, problem.start, problem.model, problem.horizon, ["proposed"])
    warm_time = time.perf_counter() - t0
    if run.sim is None:
        raise RuntimeError(f"the proposed law failed on Table I: {run.error}")
    builds, solves, totals = [], [], []
    outcome = None
    for _ in range(repeats):
        t1 = time.perf_counter()
        tr = Transcription(problem.spec, problem.model, problem.horizon, intervals)  # type: ignore[arg-type]
        built = time.perf_counter() - t1
        outcome = tr.solve(guess_from_history(tr, run.sim.history), tr.bounds(problem.start, settle_by))
        builds.append(built)
        solves.append(outcome.solve_time_s)
        totals.append(time.perf_counter() - t1)
    assert outcome is not None
    return {
        "intervals": intervals,
        "settle_by_s": settle_by,
        "repeats": repeats,
        "build_time_s": _spread(builds),
        "solve_time_s": _spread(solves),
        "build_plus_solve_s": _spread(totals),
        "warm_start_simulation_s": warm_time,
        "effort_best_found": outcome.objective,
        "solver_status": outcome.status,
        "iterations": outcome.iterations,
    }


#: The multi-start's wall-time goal, in single solves.
MULTISTART_GOAL = 5.0


def _timed_multistart(problem: OcpProblem, runs: list[Any], jobs: int, stopping: Any) -> dict[str, Any]:
    from acvf_design.analysis.ocp.multistart import solve_ocp

    t0 = time.perf_counter()
    result = solve_ocp(problem, runs=runs, perturbations=1, refine=False, jobs=jobs, stopping=stopping)
    return {
        "wall_s": time.perf_counter() - t0,
        "multistart_wall_s": result.multistart_wall_time_s,
        "ipopt_time_s": result.solve_time_s,
        "starts_run": result.starts_run,
        "starts_planned": result.starts_planned,
        "jobs": result.jobs,
        "effort_best_found": result.effort_best_found,
        "best_start": result.best_start,
        "stopping_rule": result.stopping_rule,
    }


def multistart_benchmark(
    intervals: int = DEFAULT_INTERVALS,
    jobs: int = 2,
    repeats: int = 3,
    all_starts: bool = True,
    dt: float = DEFAULT_DT,
    laws: Sequence[str] | None = None,
) -> dict[str, Any]:
    """Wall time of ``acvf ocp``'s multi-start on Table I, in single solves; times in s.

    The problem is the command's default: every registered law (or ``laws``) flown at ``dt`` (1 ms; outside the timing), the
    settle-by time the proposed law's own settling time, ``intervals`` shooting intervals, one perturbed
    copy per law. ``one_solve_s`` is the median IPOPT time of the proposed law's start over ``repeats``
    solves. Each variant times :func:`solve_ocp` end to end (NLP build, plan, solves; no 2N check):

    - ``sequential_all_starts``: every planned start, one after another (the behaviour without a rule;
      skipped when ``all_starts`` is false);
    - ``sequential_stopped``: the default stopping rule, ``jobs=1``;
    - ``parallel_stopped_cold``: the rule on ``jobs`` worker processes started inside the timing;
    - ``parallel_stopped``: the same, the workers started beforehand but with no NLP built (what
      ``acvf ocp`` sees: its workers start while the laws are flown);
    - ``parallel_stopped_warm``: the same again, each worker's NLP built (a Pareto front's later points).

    Parameters
    ----------
    intervals
        ``N``, the number of shooting intervals.
    jobs
        Worker processes of the parallel variants.
    repeats
        Solves of the proposed law's start that ``one_solve_s`` is the median of (>= 1).
    all_starts
        Also time the run without a stopping rule.
    dt
        RK4 step of the law runs (s).
    laws
        The laws flown (every registered law when ``None``; it must include ``proposed``).

    Returns
    -------
    dict
        Each variant's ``wall_s``, ``multistart_wall_s`` (the solves alone), ``ratio_to_one_solve``
        (``wall_s`` / ``one_solve_s``), ``meets_goal`` (that ratio <= :data:`MULTISTART_GOAL`), ``starts_run``,
        ``starts_planned``, ``jobs``, ``effort_best_found`` and ``best_start``; ``same_best`` says whether
        they all found the same objective (relative 1e-6).

    Raises
    ------
    ParameterError
        For ``repeats < 1``.
    RuntimeError
        When the proposed law does not settle on Table I.

    Examples
    --------
    A run starts a worker process and solves every variant (seconds, even at a small ``N``), so only
    the check of the arguments is run here:

    >>> multistart_benchmark(intervals=20, repeats=0)
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: repeats must be >= 1, got 0
    """
    from acvf_design.analysis.ocp.multistart import DEFAULT_STOPPING
    from acvf_design.analysis.ocp.pool import close_pool, resolve_jobs, worker_pool
    from acvf_design.workload import usable_cores

    if repeats < 1:
        raise ParameterError(f"repeats must be >= 1, got {repeats}")
    model = Model.from_degrees(10.0, 5.0, 30.0)
    t0 = time.perf_counter()
    runs = law_runs("10*sin(0.05*x)", TABLE1_START, model, 15.0, laws, dt=dt)
    warm_time = time.perf_counter() - t0
    proposed = next((r for r in runs if r.law == "proposed"), None)
    if proposed is None or proposed.sim is None or proposed.sim.metrics.settling_time_s is None:
        raise RuntimeError("the proposed law does not settle on Table I")
    problem = OcpProblem("10*sin(0.05*x)", float(proposed.sim.metrics.settling_time_s), TABLE1_START, model, 15.0, intervals)
    tr = Transcription(problem.spec, problem.model, problem.horizon, intervals)  # type: ignore[arg-type]
    bounds = tr.bounds(problem.start, problem.settle_by)
    w0 = guess_from_history(tr, proposed.sim.history)
    one = [tr.solve(w0, bounds).solve_time_s for _ in range(repeats)]
    one_solve = float(np.median(one))
    variants: dict[str, dict[str, Any]] = {}
    if all_starts:
        variants["sequential_all_starts"] = _timed_multistart(problem, runs, 1, None)
    variants["sequential_stopped"] = _timed_multistart(problem, runs, 1, DEFAULT_STOPPING)
    close_pool()  # a cold start: the workers are started inside the timing
    variants["parallel_stopped_cold"] = _timed_multistart(problem, runs, jobs, DEFAULT_STOPPING)
    close_pool()
    worker_pool(resolve_jobs(jobs)).wait_ready()  # started, no NLP built
    variants["parallel_stopped"] = _timed_multistart(problem, runs, jobs, DEFAULT_STOPPING)
    variants["parallel_stopped_warm"] = _timed_multistart(problem, runs, jobs, DEFAULT_STOPPING)
    for v in variants.values():
        v["ratio_to_one_solve"] = v["wall_s"] / one_solve
        v["meets_goal"] = bool(v["ratio_to_one_solve"] <= MULTISTART_GOAL)
    efforts = [v["effort_best_found"] for v in variants.values()]
    parallel = variants["parallel_stopped"]
    return {
        "intervals": intervals,
        "settle_by_s": problem.settle_by,
        "jobs": parallel["jobs"],
        "usable_cores": usable_cores(),
        "one_solve_s": one_solve,
        "one_solve_spread_s": _spread(one),
        "warm_start_simulation_s": warm_time,
        "stopping_rule": parallel["stopping_rule"],
        "variants": variants,
        "same_best": bool(max(efforts) - min(efforts) <= 1e-6 * max(abs(min(efforts)), 1.0)),
        "goal_ratio": MULTISTART_GOAL,
    }


__all__ = ["MULTISTART_GOAL", "multistart_benchmark", "ocp_benchmark"]
