"""How long building and solving the Table I problem takes (``acvf bench``'s ``ocp`` entry)."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from acvf_design.analysis.ocp.guesses import guess_from_history, law_runs
from acvf_design.analysis.ocp.problem import DEFAULT_INTERVALS, OcpProblem
from acvf_design.analysis.ocp.transcription import Transcription
from acvf_design.errors import ParameterError
from acvf_design.sim.model import Model
from acvf_design.sim.simulate import TABLE1_START


def _spread(values: list[float]) -> dict[str, float]:
    arr = np.asarray(values)
    return {"median": float(np.median(arr)), "min": float(arr.min()), "max": float(arr.max())}


def ocp_benchmark(intervals: int = DEFAULT_INTERVALS, settle_by: float = 4.24, repeats: int = 5) -> dict[str, Any]:
    """Build and solve the Table I problem warm-started from the proposed law; times in s.

    The proposed law's closed-loop run (the warm start) is simulated once, outside the timing. Each
    repeat builds a fresh :class:`Transcription` and solves it once. Returns the median and spread of
    ``build_time_s``, ``solve_time_s`` and their sum over the repeats, the bound and IPOPT's status.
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
