"""Solving from many starts: every law's run, perturbed copies of them, stopped by a rule, the best kept, the 2N check."""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from acvf_design.analysis.ocp.checks import curve_checks
from acvf_design.analysis.ocp.guesses import LawRun, guess_from_history, law_runs, perturbed_guess, straight_guess
from acvf_design.analysis.ocp.held import HOLD_FRACTION, held_guess, hold_intervals
from acvf_design.analysis.ocp.pool import NlpDescription, resolve_jobs, worker_pool
from acvf_design.analysis.ocp.problem import DEFAULT_MAX_ITER, OcpProblem
from acvf_design.analysis.ocp.result import OcpResult, law_gaps
from acvf_design.analysis.ocp.schedule import Plan, run_plan
from acvf_design.analysis.ocp.solve import SolveOutcome
from acvf_design.analysis.ocp.stopping import HELD_MARK, PERTURBED_MARK, StoppingRule, best_index, describe
from acvf_design.analysis.ocp.trajectory import replay
from acvf_design.analysis.ocp.transcription import Transcription
from acvf_design.errors import InfeasibleError, ParameterError

Start = tuple[str, np.ndarray]
#: The default stopping rule (:class:`StoppingRule`); ``stopping=None`` solves every planned start.
DEFAULT_STOPPING = StoppingRule()


def solve_ocp(
    problem: OcpProblem,
    runs: Sequence[LawRun] | None = None,
    laws: Sequence[str] | None = None,
    law_params: Mapping[str, Mapping[str, float]] | None = None,
    extra_starts: Sequence[Start] = (),
    perturbations: int = 1,
    perturbation_scale: float = 0.25,
    refine: bool = True,
    seed: int = 0,
    transcription: Transcription | None = None,
    max_iter: int = DEFAULT_MAX_ITER,
    progress: Callable[[str], None] | None = None,
    jobs: int = 1,
    stopping: StoppingRule | None = DEFAULT_STOPPING,
    hold: float | None = HOLD_FRACTION,
) -> OcpResult:
    """Solve the minimum-effort problem from every law's trajectory, held-course and perturbed copies; keep the best.

    The starts are planned in order — the first law's run and its held-course copy (:mod:`.held`), the
    other laws' runs, ``extra_starts``, the other laws' held-course copies, then ``perturbations`` copies
    of each law start — and solved until ``stopping`` says the best has been found often enough
    (:class:`StoppingRule`: by default once 3 laws' starts agree on it), on ``jobs`` processes. The
    result is that of the shortest prefix of the plan the rule accepts, the same for any ``jobs``.

    Parameters
    ----------
    problem
        The request.
    runs
        Law runs to warm-start from (default: :func:`law_runs` of ``laws``, every registered law when ``None``).
    law_params
        Per-law parameters for the default runs.
    extra_starts
        ``(label, w)`` decision vectors of this transcription's layout (e.g. a neighbour on a Pareto front).
    perturbations
        Perturbed copies of each law start (rollouts of its course rate plus seeded smooth noise),
        planned after the unperturbed starts; skipped when none of those converged.
    perturbation_scale
        Noise amplitude as a fraction of the start's RMS course rate.
    refine
        Solve again at ``2N`` from this solution and report the relative change.
    transcription
        A prebuilt :class:`Transcription` of the same path, model, horizon and grid (reused across calls;
        worker processes build their own from its path, model, grid and ``max_iter``).
    progress
        Called with each start's label when it is handed out to be solved.
    jobs
        Processes solving starts at once: 1 solves them here, one after another; 0 takes one per core. Never
        more than the planned starts or twice the usable cores (:func:`~.pool.resolve_jobs`); the result is the same.
        The workers are started once per process and kept (:mod:`.pool`).
    stopping
        When to stop before the end of the plan; ``None`` solves every planned start.
    hold
        Fraction of the settle-by time a held-course start flies straight before its law takes over
        (:data:`~acvf_design.analysis.ocp.held.HOLD_FRACTION`); ``None`` plans no held-course start.

    Raises
    ------
    InfeasibleError
        When no start converges to a feasible point; the message carries IPOPT's statuses.
    """
    if perturbations < 0:
        raise ParameterError(f"perturbations must be >= 0, got {perturbations}")
    if hold is not None and not (0.0 <= hold < 1.0):
        raise ParameterError(f"hold must be a fraction of the settle-by time in [0, 1), got {hold!r}")
    per_law = 1 + perturbations + (hold is not None)  # the law start, its perturbed copies, its held-course copy
    n_laws = len(runs) if runs is not None else len(laws) if laws is not None else len(_registered_laws())
    planned = n_laws * per_law + len(extra_starts)  # at most: a law that fails to fly plans none
    n_jobs = resolve_jobs(jobs, planned) if planned >= 2 else 1  # never more workers than starts; one start needs none
    pool = worker_pool(n_jobs) if n_jobs > 1 else None  # the workers start while the runs and the NLP are prepared
    if runs is None:
        runs = law_runs(problem.spec, problem.start, problem.model, problem.horizon, laws, law_params, jobs=n_jobs)
    description = NlpDescription.of(problem, max_iter).packed() if pool is not None else None
    if pool is not None and description is not None:
        pool.prepare(description)  # the workers build their NLP while this process builds its own
    tr = _transcription_for(problem, transcription, max_iter)
    bounds = tr.bounds(problem.start, problem.settle_by, problem.band, problem.model.a_max)
    _check_start_is_defined(tr, problem)
    starts = _initial_starts(tr, problem, runs, extra_starts)
    law_starts = [(label, w) for label, w in starts if any(label == r.law for r in runs)]
    held = _held_starts(tr, problem, runs, law_starts, hold)
    plan = _plan(tr, problem, starts, law_starts, perturbations, perturbation_scale, seed, held)
    t0 = time.perf_counter()
    outcomes = run_plan(tr, plan, bounds, stopping, pool, description, progress)
    wall = time.perf_counter() - t0
    best = best_index(outcomes)
    if best is None:
        skipped = len(plan.labels) - len(outcomes)
        note = f"; {skipped} perturbed start(s) not tried" if skipped and perturbations and law_starts else ""
        raise InfeasibleError(_infeasible_message(problem, outcomes, note))
    result = _result(tr, problem, runs, outcomes, outcomes[best], refine, max_iter)
    result.stopping_rule = describe(stopping)
    result.starts_planned = len(plan.labels)
    result.jobs = n_jobs
    result.multistart_wall_time_s = wall
    return result


def _registered_laws() -> list[str]:
    from acvf_design.laws import law_names

    return law_names()


def _transcription_for(problem: OcpProblem, transcription: Transcription | None, max_iter: int) -> Transcription:
    """``transcription`` when it was built for this problem's path, model, grid and horizon, else a new one."""
    spec = problem.spec
    if transcription is None:
        return Transcription(spec, problem.model, problem.horizon, problem.intervals, problem.forward, max_iter)  # type: ignore[arg-type]
    tr = transcription
    wanted = (spec, problem.model, problem.intervals, problem.horizon, problem.forward)
    if (tr.spec, tr.model, tr.intervals, tr.horizon, tr.forward) != wanted:
        raise ParameterError("the transcription given was built for another path, model, grid or horizon")
    return tr


def _check_start_is_defined(tr: Transcription, problem: OcpProblem) -> None:
    """Refuse a start where the path's error is undefined (a critical point of an implicit curve's phi)."""
    e_start, chi_t_start = tr.path_values(np.asarray(problem.start, dtype=float).reshape(3, 1))
    if not (np.all(np.isfinite(e_start)) and np.all(np.isfinite(chi_t_start))):
        raise ParameterError(
            f"the path's error is undefined at the start ({problem.start[0]:g}, {problem.start[1]:g}) "
            "(a critical point of phi, where grad phi = 0): the optimal-control bound needs a start where it is defined"
        )


def _initial_starts(tr: Transcription, problem: OcpProblem, runs: Sequence[LawRun], extra_starts: Sequence[Start]) -> list[Start]:
    """Every law run that flew, then the caller's starts; straight flight when there is none."""
    starts: list[Start] = [(run.law, guess_from_history(tr, run.sim.history)) for run in runs if run.sim is not None]
    starts.extend((label, np.asarray(w, dtype=float)) for label, w in extra_starts)
    if not starts:  # no law flew: start from straight flight
        starts.append(("straight flight", straight_guess(tr, problem.start)))
    return starts


def _held_starts(
    tr: Transcription, problem: OcpProblem, runs: Sequence[LawRun], law_starts: Sequence[Start], hold: float | None
) -> list[tuple[str, Callable[[], np.ndarray]]]:
    """``(label, make)`` of each law start's held-course copy, built when first asked for (none when ``hold`` gives no interval)."""
    intervals = hold_intervals(tr, problem.settle_by, hold)
    if intervals < 1:
        return []
    run_of = {run.law: run for run in reversed(runs) if run.sim is not None}

    def make(run: LawRun) -> Callable[[], np.ndarray]:
        return lambda: held_guess(tr, problem, run, intervals)

    return [(f"{label}{HELD_MARK}", make(run_of[label])) for label, _ in law_starts]


def _plan(
    tr: Transcription,
    problem: OcpProblem,
    starts: Sequence[Start],
    law_starts: Sequence[Start],
    perturbations: int,
    scale: float,
    seed: int,
    held: Sequence[tuple[str, Callable[[], np.ndarray]]] = (),
) -> Plan:
    """The first start and its held-course copy, the other starts, their held copies, then the perturbed copies.

    ``held`` are the law starts' held-course copies, in the order of ``law_starts`` (the first law start
    is ``starts[0]``). The perturbed copies (``perturbations`` seeded copies of each law start,
    :func:`perturbed_guess`) are rolled out when first asked for, in planned order, from one generator
    seeded with ``seed``: the same vectors whichever process solves them, and none computed for a start
    never tried; a held-course copy is flown when first asked for too.
    """
    initial: list[tuple[str, Callable[[], np.ndarray]]] = [(label, _fixed(w)) for label, w in starts]
    if held:
        initial = [initial[0], held[0], *initial[1:], *held[1:]]
    labels = [label for label, _ in initial]
    copies = [(label, w) for label, w in law_starts for _ in range(perturbations)]
    labels += [f"{label}{PERTURBED_MARK}{i % perturbations + 1}" for i, (label, _) in enumerate(copies)]
    rng = np.random.default_rng(seed)
    expected = [len(initial)]  # the next copy's planned index

    def guess(i: int) -> np.ndarray:
        if i < len(initial):
            return initial[i][1]()
        if i != expected[0]:
            raise RuntimeError(f"perturbed start {i} asked for out of order (expected {expected[0]})")
        expected[0] += 1
        return perturbed_guess(tr, problem.start, copies[i - len(initial)][1], rng, scale)

    return Plan(labels, len(initial), guess)


def _fixed(w: np.ndarray) -> Callable[[], np.ndarray]:
    return lambda: w


def _infeasible_message(problem: OcpProblem, outcomes: Sequence[SolveOutcome], note: str = "") -> str:
    counts: dict[str, int] = {}
    for o in outcomes:
        counts[o.status] = counts.get(o.status, 0) + 1
    statuses = ", ".join(f"{status} x{count}" for status, count in counts.items()) or "no start could be formed"
    limit = f" with |a_u| <= {problem.model.a_max:g} m/s^2" if problem.model.a_max is not None else ""
    return (
        f"infeasible: no converged solution settles within {problem.band:g} m by {problem.settle_by:g} s{limit} "
        f"(IPOPT status from {len(outcomes)} start(s): {statuses}{note}); no bound is reported"
    )


def _result(
    tr: Transcription,
    problem: OcpProblem,
    runs: Sequence[LawRun],
    outcomes: list[SolveOutcome],
    best: SolveOutcome,
    refine: bool,
    max_iter: int,
) -> OcpResult:
    """The :class:`OcpResult` of the best outcome: its replay, curve checks, 2N check and the laws beside it."""
    assert best.w is not None and best.objective is not None
    states, controls = tr.unpack(best.w)
    trajectory, excursion = replay(tr, problem, controls)
    curve = curve_checks(tr, problem, best.w, trajectory)
    refinement = refine_solution(problem, tr, controls, best.objective, max_iter) if refine else None
    gaps, skipped = law_gaps(runs, best.objective, problem.settle_by)
    return OcpResult(
        problem=problem,
        effort_best_found=best.objective,
        solver_status=best.status,
        iterations=best.iterations,
        build_time_s=tr.build_time_s,
        solve_time_s=sum(o.solve_time_s for o in outcomes),
        best_start=best.label,
        starts=outcomes,
        trajectory=trajectory,
        laws=gaps,
        skipped_laws=skipped,
        refinement=refinement,
        max_band_excursion_m=excursion,
        states=states,
        controls=controls,
        curve=curve,
    )


def refine_solution(
    problem: OcpProblem, tr: Transcription, controls: np.ndarray, bound: float, max_iter: int = DEFAULT_MAX_ITER
) -> dict[str, Any]:
    """Solve at ``2N`` from the ``N`` solution (each control held over two half-intervals, rolled out)."""
    fine = Transcription(problem.spec, problem.model, problem.horizon, 2 * tr.intervals, problem.forward, max_iter)  # type: ignore[arg-type]
    fine_controls = np.repeat(controls, 2)
    fine_states, _ = fine.rollout(problem.start, fine_controls)
    bounds = fine.bounds(problem.start, problem.settle_by, problem.band, problem.model.a_max)
    outcome = fine.solve(fine.pack(fine_states, fine_controls), bounds, "2N")
    rel = abs(outcome.objective - bound) / bound if outcome.success and outcome.objective is not None and bound > 0 else None
    return {
        "intervals": fine.intervals,
        "bound": outcome.objective if outcome.success else None,
        "rel_diff": rel,
        "status": outcome.status,
        "iterations": outcome.iterations,
        "build_time_s": fine.build_time_s,
        "solve_time_s": outcome.solve_time_s,
    }
