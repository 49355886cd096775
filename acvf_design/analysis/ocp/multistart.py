"""Solving from many starts: the plan of starts, the rule that stops it, the best kept, the 2N check, the result.

The plan is an ordered list of warm starts: the law runs, their held-course starts and the caller's starts
(the *initial* starts), then perturbed copies, which are only worth solving once an initial start has
converged (each failing start costs seconds of restoration or the iteration limit, and the copies start
from the same places). Starts are handed out in planned order; results are taken in planned order too, so
the outcome is the shortest prefix of the plan that satisfies the :class:`StoppingRule` (or the whole
plan, or the initial starts when none of them converged) — the same prefix whatever the number of
processes and the order they finished in.

**When a multi-start may stop.** The rule is tested on each *prefix* of the planned order — the first
law's run and its held-course start, the other laws' runs and the caller's starts, the other laws'
held-course starts, then the perturbed copies: the run stops after the first prefix of at least
``min_starts`` starts in which the best converged objective has been reached, within ``rtol``, by starts
of ``agreement`` different families (a law's run, its held-course start and its perturbed copies are one
family, each caller's start is its own) — or of ``agreement_several_optima`` families once some converged
start of the prefix stopped at another, worse local optimum (the problem has shown itself non-convex
there, so agreement counts for less). The result is then that prefix's, whatever order the starts
finished in and however many processes solved them, so ``jobs=1`` and ``jobs=2`` report the same best
(ties broken by the start's index in the plan).

The held-course start comes second because every law's run turns onto the path at once: the law runs
(and their perturbed copies, which stay near them) agree with one another even where a cheaper optimum
joins the path later, and the warm starts' own costs do not tell them apart. A held-course start early in
the plan shows the second optimum soon, and the rule then asks for more agreement.

It is a heuristic, not a guarantee: a local optimum reached by several families can still hide a better
one that only a later start would find (or none of the planned starts). The result stays a *best found*
bound either way; ``None`` (or ``--all-starts`` on the command line) solves every planned start.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from acvf_design.analysis.ocp.pool import NlpDescription, WorkerPool, resolve_jobs, worker_pool
from acvf_design.analysis.ocp.problem import DEFAULT_MAX_ITER, OcpProblem
from acvf_design.analysis.ocp.transcription import SolveOutcome, Transcription, curve_checks, replay
from acvf_design.analysis.ocp.warm_starts import (
    HOLD_FRACTION,
    LawRun,
    guess_from_history,
    held_guess,
    hold_intervals,
    law_runs,
    perturbed_guess,
    straight_guess,
)
from acvf_design.errors import InfeasibleError, ParameterError
from acvf_design.fileio import jsonable
from acvf_design.sim.simulate import SimResult

# --- when a multi-start may stop -----------------------------------------------------------------------


#: Separator between a law's name and the index of a perturbed copy of its run.
PERTURBED_MARK = "+perturbed#"
#: Suffix of a law's held-course start (:mod:`.warm_starts`).
HELD_MARK = "+held"


def family(label: str) -> str:
    """The start's family: a perturbed copy ``"<law>+perturbed#i"`` and a held-course start ``"<law>+held"`` belong to ``<law>``.

    Parameters
    ----------
    label
        A planned start's label.

    Returns
    -------
    str
        The law (or the caller's label) the start counts as, for the stopping rule.

    Examples
    --------
    >>> family("npfg+perturbed#2"), family("npfg+held"), family("my start")
    ('npfg', 'npfg', 'my start')
    """
    label = label.split(PERTURBED_MARK, 1)[0]
    return label[: -len(HELD_MARK)] if label.endswith(HELD_MARK) else label


def best_index(outcomes: Sequence[SolveOutcome]) -> int | None:
    """Index of the lowest converged objective (the earliest on a tie), ``None`` when none converged.

    Parameters
    ----------
    outcomes
        The solved starts, in planned order.

    Returns
    -------
    int or None
        The index into ``outcomes``.

    Examples
    --------
    >>> from acvf_design.analysis.ocp.transcription import SolveOutcome
    >>> runs = [SolveOutcome("a", "Solve_Succeeded", True, 3.0, 10, 0.1, 0.0),
    ...         SolveOutcome("b", "Infeasible_Problem_Detected", False, 1.0, 10, 0.1, 1.0),
    ...         SolveOutcome("c", "Solve_Succeeded", True, 3.0, 12, 0.1, 0.0)]
    >>> best_index(runs), best_index(runs[1:2])
    (0, None)
    """
    good = [(o.objective, i) for i, o in enumerate(outcomes) if o.success and o.objective is not None]
    return min(good)[1] if good else None


@dataclass(frozen=True)
class StoppingRule:
    """Stop once the best objective has been reached by the starts of enough different families.

    Parameters
    ----------
    agreement
        Families that must reach the best objective while every converged start agrees on it (>= 1).
    agreement_several_optima
        Families that must reach it once a converged start has stopped at a worse local optimum (>= ``agreement``).
    rtol
        Relative tolerance of "reached": ``J <= J_best + rtol max(J_best, 1 m²/s³)``.
    min_starts
        Never stop before this many planned starts (4: with two processes the fourth start runs beside
        the third, so it costs no extra wall time).

    Raises
    ------
    ParameterError
        For a count that is not a positive integer, ``agreement_several_optima < agreement`` or a negative ``rtol``.

    Examples
    --------
    >>> from acvf_design.analysis.ocp.transcription import SolveOutcome
    >>> rule = StoppingRule(agreement=2, min_starts=2)
    >>> done = [SolveOutcome("proposed", "Solve_Succeeded", True, 300.9, 20, 0.1, 0.0)]
    >>> rule.met(done)
    False
    >>> rule.met(done + [SolveOutcome("npfg", "Solve_Succeeded", True, 300.9, 25, 0.1, 0.0)])
    True
    """

    agreement: int = 3
    agreement_several_optima: int = 6
    rtol: float = 1e-6
    min_starts: int = 4

    def __post_init__(self) -> None:
        if isinstance(self.agreement, bool) or not isinstance(self.agreement, int) or self.agreement < 1:
            raise ParameterError(f"the stopping rule's agreement must be an integer >= 1, got {self.agreement!r}")
        several = self.agreement_several_optima
        if isinstance(several, bool) or not isinstance(several, int) or several < self.agreement:
            raise ParameterError(f"the stopping rule's agreement_several_optima must be an integer >= agreement, got {several!r}")
        if not (self.rtol >= 0):
            raise ParameterError(f"the stopping rule's rtol must be >= 0, got {self.rtol!r}")
        if isinstance(self.min_starts, bool) or not isinstance(self.min_starts, int) or self.min_starts < 1:
            raise ParameterError(f"the stopping rule's min_starts must be an integer >= 1, got {self.min_starts!r}")

    def _limit(self, j_best: float) -> float:
        return j_best + self.rtol * max(abs(j_best), 1.0)

    def agreeing_families(self, outcomes: Sequence[SolveOutcome]) -> int:
        """How many families reached the best converged objective of ``outcomes`` (0 when none converged).

        Parameters
        ----------
        outcomes
            The solved starts of a prefix of the plan, in planned order.

        Returns
        -------
        int
            The number of families.
        """
        best = best_index(outcomes)
        if best is None:
            return 0
        limit = self._limit(float(outcomes[best].objective))  # type: ignore[arg-type]
        return len({family(o.label) for o in outcomes if o.success and o.objective is not None and o.objective <= limit})

    def several_optima(self, outcomes: Sequence[SolveOutcome]) -> bool:
        """Whether some converged start of ``outcomes`` stopped above the best (beyond ``rtol``).

        Parameters
        ----------
        outcomes
            The solved starts of a prefix of the plan, in planned order.

        Returns
        -------
        bool
            True when a worse local optimum was reached.
        """
        best = best_index(outcomes)
        if best is None:
            return False
        limit = self._limit(float(outcomes[best].objective))  # type: ignore[arg-type]
        return any(o.success and o.objective is not None and o.objective > limit for o in outcomes)

    def required(self, outcomes: Sequence[SolveOutcome]) -> int:
        """Families the best must be reached by after this prefix.

        Parameters
        ----------
        outcomes
            The solved starts of a prefix of the plan, in planned order.

        Returns
        -------
        int
            ``agreement`` or ``agreement_several_optima``.
        """
        return self.agreement_several_optima if self.several_optima(outcomes) else self.agreement

    def met(self, outcomes: Sequence[SolveOutcome]) -> bool:
        """Whether the run may stop after this prefix of the plan.

        Parameters
        ----------
        outcomes
            The solved starts of a prefix of the plan, in planned order.

        Returns
        -------
        bool
            True when the rule is met.
        """
        return len(outcomes) >= self.min_starts and self.agreeing_families(outcomes) >= self.required(outcomes)

    def describe(self) -> str:
        """The rule in words (what the result's ``stopping_rule`` says)."""
        return (
            f"stop after the first {self.min_starts} or more starts, in planned order, in which the best objective has been "
            f"reached within a relative {self.rtol:g} by the starts of {self.agreement} different laws "
            f"({self.agreement_several_optima} once a converged start has stopped at a worse local optimum; "
            "a law's held-course start and perturbed copies count as that law)"
        )


#: What the result says when every planned start was solved.
EVERY_START = "every planned start (no early stop)"


def describe(rule: StoppingRule | None) -> str:
    """``rule.describe()``, or :data:`EVERY_START` when there is no rule.

    Parameters
    ----------
    rule
        The stopping rule in force, ``None`` for none.

    Returns
    -------
    str
        The rule in words.

    Examples
    --------
    >>> describe(None)
    'every planned start (no early stop)'
    """
    return EVERY_START if rule is None else rule.describe()


# --- the plan, run in order ----------------------------------------------------------------------------


@dataclass
class Plan:
    """The starts to solve, in order.

    Attributes
    ----------
    labels
        Every planned start's label.
    initial
        How many of them are initial starts (law runs, held-course starts, the caller's; the rest are perturbed copies).
    guess
        ``guess(i)`` -> the decision vector of start ``i``; called once per start, in increasing ``i``
        (the perturbed copies draw their noise from one seeded generator in that order; a held-course
        start flies its law when asked for).
    """

    labels: list[str]
    initial: int
    guess: Callable[[int], np.ndarray]


def finished(done: Sequence[SolveOutcome], plan: Plan, rule: StoppingRule | None) -> bool:
    """Whether the prefix ``done`` ends the run: the whole plan, the rule met, or no initial start converged.

    Parameters
    ----------
    done
        The outcomes of the plan's first starts, in planned order.
    plan
        The plan.
    rule
        The stopping rule, ``None`` to solve the whole plan.

    Returns
    -------
    bool
        True when no more starts are to be solved.

    Examples
    --------
    >>> plan = Plan(["a", "b"], 2, lambda i: None)
    >>> finished([], plan, None)
    False
    """
    if len(done) >= len(plan.labels):
        return True
    if len(done) == plan.initial and not any(o.success for o in done):
        return True
    return rule is not None and rule.met(done)


def run_plan(
    tr: Transcription,
    plan: Plan,
    bounds: Mapping[str, np.ndarray],
    rule: StoppingRule | None,
    pool: WorkerPool | None = None,
    description: tuple[str, bytes] | None = None,
    progress: Callable[[str], None] | None = None,
) -> list[SolveOutcome]:
    """Solve the plan's starts until :func:`finished`; returns the prefix's outcomes in planned order.

    Parameters
    ----------
    tr
        The NLP the starts are solved on (in this process).
    plan
        The starts, in order.
    bounds
        ``lbx, ubx, lbg, ubg`` of the problem (:meth:`Transcription.bounds`).
    rule
        When to stop before the end of the plan; ``None`` solves every start.
    pool
        Worker processes to solve on, as many starts at a time as it has workers; ``None`` solves them
        one after another on ``tr``.
    description
        The NLP's packed :class:`~.pool.NlpDescription` (needed with ``pool``).
    progress
        Called with each start's label as it is handed out.

    Returns
    -------
    list of SolveOutcome
        The shortest prefix of the plan that ends the run, in planned order.

    Raises
    ------
    RuntimeError
        When the workers stall with starts left to hand out (a bug, not a user error).

    Examples
    --------
    >>> from acvf_design.analysis.ocp.problem import OcpProblem
    >>> problem = OcpProblem("10*sin(0.05*x)", settle_by=8.0, intervals=20)
    >>> tr = Transcription(problem.spec, problem.model, problem.horizon, problem.intervals, max_iter=10)
    >>> plan = Plan(["straight flight"], 1, lambda i: straight_guess(tr, problem.start))
    >>> [o.label for o in run_plan(tr, plan, tr.bounds(problem.start, problem.settle_by), None)]
    ['straight flight']
    """
    done: list[SolveOutcome] = []
    if pool is None:
        while not finished(done, plan, rule):
            label = plan.labels[len(done)]
            if progress is not None:
                progress(label)
            done.append(tr.solve(plan.guess(len(done)), bounds, label))
        return done
    assert description is not None
    arrived: dict[int, SolveOutcome] = {}
    index_of: dict[int, int] = {}  # task id -> planned index
    handed_out = 0
    converged_initial = False
    try:
        while not finished(done, plan, rule):
            while pool.idle() and handed_out < len(plan.labels) and (handed_out < plan.initial or converged_initial):
                label = plan.labels[handed_out]
                if progress is not None:
                    progress(label)
                index_of[pool.solve(description, plan.guess(handed_out), bounds, label)] = handed_out
                handed_out += 1
            if not index_of:  # nothing running and nothing to hand out: cannot happen while not finished
                raise RuntimeError(f"multi-start stalled after {len(done)} of {len(plan.labels)} starts")
            for task_id, ok, value in pool.results():
                i = index_of.pop(task_id, None)
                if i is None:  # not one of this plan's starts
                    continue
                outcome = value if ok else SolveOutcome(plan.labels[i], f"error: {value}", False, None, 0, 0.0, None)
                arrived[i] = outcome
                converged_initial = converged_initial or (i < plan.initial and outcome.success)
            while len(done) in arrived and not finished(done, plan, rule):  # the rule is tested on every prefix
                done.append(arrived.pop(len(done)))
    finally:
        pool.forget()  # starts still running are not needed: their results are dropped
    return done


# --- solve_ocp -----------------------------------------------------------------------------------------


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

    The starts are planned in order — the first law's run and its held-course copy (:mod:`.warm_starts`), the
    other laws' runs, ``extra_starts``, the other laws' held-course copies, then ``perturbations`` copies
    of each law start — and solved until ``stopping`` says the best has been found often enough
    (:class:`StoppingRule`: by default once 3 laws' starts agree on it), on ``jobs`` processes. The
    result is that of the shortest prefix of the plan the rule accepts, the same for any ``jobs``.

    Parameters
    ----------
    problem
        The request.
    runs
        Law runs to warm-start from (default: :func:`~.warm_starts.law_runs` of ``laws``, their metrics
        measured with the problem's band). Under a roll lag they should fly the same lagged model.
    laws
        The laws flown for the default runs (every registered law when ``None``); not used with ``runs``.
    law_params
        Per-law parameters for the default runs, ``{"proposed": {"k": 0.12}}``.
    extra_starts
        ``(label, w)`` decision vectors of this transcription's layout (e.g. a neighbour on a Pareto front).
    perturbations
        Perturbed copies of each law start (rollouts of its course rate plus seeded smooth noise),
        planned after the unperturbed starts; skipped when none of those converged.
    perturbation_scale
        Noise amplitude as a fraction of the start's RMS course rate.
    refine
        Solve again at ``2N`` from this solution and report the relative change.
    seed
        Seed of the perturbed copies' noise (one generator, drawn in planned order).
    transcription
        A prebuilt :class:`Transcription` of the same path, model, horizon and grid (reused across calls;
        worker processes build their own from its path, model, grid and ``max_iter``).
    max_iter
        IPOPT's iteration limit per start.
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
        (:data:`~acvf_design.analysis.ocp.warm_starts.HOLD_FRACTION`); ``None`` plans no held-course start.

    Returns
    -------
    OcpResult
        The best converged start's solution, its replay and 2N check, every start tried and every law beside it.

    Raises
    ------
    InfeasibleError
        When no start converges to a feasible point; the message carries IPOPT's statuses.
    ParameterError
        For a negative ``perturbations``, a ``hold`` outside [0, 1), a start where the path's error is
        undefined, or a ``transcription`` built for another problem.

    Examples
    --------
    Table I's path on a coarse grid (60 intervals), warm-started from the proposed law alone:

    >>> from acvf_design.analysis.ocp import OcpProblem, solve_ocp
    >>> problem = OcpProblem("10*sin(0.05*x)", settle_by=8.0, intervals=60)
    >>> result = solve_ocp(problem, laws=["proposed"], perturbations=0, refine=False, hold=None)
    >>> result.solver_status, result.best_start, round(result.effort_best_found)
    ('Solve_Succeeded', 'proposed', 252)
    >>> result.laws[0].ratio_to_best_found > 1.0
    True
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
        runs = law_runs(problem.spec, problem.start, problem.model, problem.horizon, laws, law_params, jobs=n_jobs, band=problem.band)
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
    """Solve at ``2N`` from the ``N`` solution (each control held over two half-intervals, rolled out).

    Parameters
    ----------
    problem
        The request.
    tr
        The ``N``-interval transcription the solution came from.
    controls
        The solution's course rates ``(N,)`` (rad/s); the commanded banks under a roll lag (``(2, N)`` with a delay).
    bound
        Its effort (m²/s³), the reference of ``rel_diff``.
    max_iter
        IPOPT's iteration limit for the ``2N`` solve.

    Returns
    -------
    dict
        ``intervals`` (2N), ``bound`` (the 2N effort, ``None`` when it failed), ``rel_diff``, ``status``,
        ``iterations``, ``build_time_s`` and ``solve_time_s``.

    Examples
    --------
    >>> from acvf_design.analysis.ocp import OcpProblem, solve_ocp
    >>> problem = OcpProblem("10*sin(0.05*x)", settle_by=8.0, intervals=60)
    >>> result = solve_ocp(problem, laws=["proposed"], perturbations=0, refine=False, hold=None)
    >>> tr = Transcription(problem.spec, problem.model, problem.horizon, problem.intervals)
    >>> check = refine_solution(problem, tr, result.controls, result.effort_best_found)
    >>> check["intervals"], check["rel_diff"] < 0.05
    (120, True)
    """
    fine = Transcription(problem.spec, problem.model, problem.horizon, 2 * tr.intervals, problem.forward, max_iter)  # type: ignore[arg-type]
    fine_controls = np.repeat(controls, 2, axis=-1)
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


# --- the result ----------------------------------------------------------------------------------------


#: What the reported best-found effort is (an upper bound on the true minimum).
BOUND_KIND = "best local optimum found from the warm starts (not a certified minimum)"
#: How a roll lag is transcribed, by whether the model has a roll delay (the ``roll`` record of :meth:`OcpResult.to_dict`).
LAG_FORMULATIONS = {
    False: "exact: the bank a state with phi_dot = (phi_c - phi)/tau, the commanded bank the control, the rate limit "
    "as |phi_c - phi|/tau <= p_max at the start of every interval (the simulator's trajectories, controls held per interval)",
    True: "relaxation: the Pade delay state d and a second control v (the lag's target) between the bank and the delayed "
    "target 2d - phi_c; it contains every trajectory the simulator's model flies and may also roll more slowly, "
    "so its minimum is a lower bound on the simulator's",
}


@dataclass
class LawGap:
    """One law beside the best-found effort.

    Parameters
    ----------
    law
        The law's registered name.
    settled
        Whether its run settled within the band before the horizon.
    settling_time_s
        Its settling time (s), ``None`` when it did not settle.
    control_effort
        Its ``∫ a_u² dt`` (m²/s³).
    ratio_to_best_found
        ``control_effort`` / the best-found effort (a lower bound on the law's excess over the optimum).
    settles_by_deadline
        It settled by the problem's settle-by time (its run is then a feasible point, up to the discretisation).

    Examples
    --------
    >>> LawGap("proposed", True, 4.25, 342.7, 342.7 / 300.9, False).to_dict()["ratio_to_best_found"] > 1
    True
    """

    law: str
    settled: bool
    settling_time_s: float | None
    control_effort: float
    ratio_to_best_found: float
    settles_by_deadline: bool

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready record."""
        return jsonable(
            {
                "law": self.law,
                "settled": self.settled,
                "settling_time_s": self.settling_time_s,
                "control_effort": self.control_effort,
                "ratio_to_best_found": self.ratio_to_best_found,
                "settles_by_deadline": self.settles_by_deadline,
            }
        )


def law_gaps(runs: Sequence[LawRun], bound: float, settle_by: float) -> tuple[list[LawGap], dict[str, str]]:
    """Every law that flew beside the best-found effort ``bound``, and ``{law: why}`` for those that failed.

    Parameters
    ----------
    runs
        The law runs the starts came from.
    bound
        The best-found effort (m²/s³).
    settle_by
        The problem's settle-by time (s).

    Returns
    -------
    tuple of (list of LawGap, dict)
        One :class:`LawGap` per law that flew, and why each other law failed.

    Examples
    --------
    >>> law_gaps([LawRun("npfg", None, "ParameterError: off the domain")], 300.0, 4.0)
    ([], {'npfg': 'ParameterError: off the domain'})
    """
    gaps = []
    skipped = {}
    for run in runs:
        if run.sim is None:
            skipped[run.law] = run.error or "failed"
            continue
        m = run.sim.metrics
        in_time = bool(m.settled and m.settling_time_s is not None and m.settling_time_s <= settle_by)
        gaps.append(LawGap(run.law, m.settled, m.settling_time_s, m.control_effort, m.control_effort / bound, in_time))
    return gaps, skipped


@dataclass(repr=False)
class OcpResult:
    """The best minimum-effort solution found, how it was found, and every law beside it.

    Attributes
    ----------
    problem
        The request solved.
    effort_best_found
        The best objective ``J`` over the converged starts (m²/s³) — a local optimum, see :data:`BOUND_KIND`.
    solver_status, iterations
        IPOPT's status and iteration count for the start that gave it.
    build_time_s, solve_time_s
        Time to build the NLP, and IPOPT's time summed over every start (refinement excluded), in s.
    best_start
        Label of the winning start (a law name, ``"<law>+perturbed#i"``, or a caller's label).
    starts
        Every start tried, with its status and objective.
    trajectory
        The optimum replayed with RK4 at a step near 1 ms, as a :class:`SimResult`
        (law ``"ocp"``; ``chi_d = chi``, ``chi_tilde = 0``, ``chi_c = chi + chi_dot``, i.e. α = 1);
        its settling time is measured with the band widened by
        :data:`~acvf_design.analysis.ocp.transcription.REPLAY_BAND_TOLERANCE`.
    laws
        Every law that flew, with its effort / best found.
    skipped_laws
        ``{law: why}`` for the laws that failed to fly.
    refinement
        The 2N check: ``intervals``, ``bound``, ``rel_diff``, ``status``, ``iterations``,
        ``build_time_s``, ``solve_time_s`` (``None`` when not run).
    max_band_excursion_m
        The largest ``|e|`` of the replay after ``t_s`` (m).
    states, controls
        The optimum at the nodes: states ``(3, N+1)`` (x, y in m, chi in rad) and course rates ``(N,)`` (rad/s).
    curve
        What the optimum does near a curve's singular sets (``None`` for ``y = f(x)``; see
        :func:`~acvf_design.analysis.ocp.transcription.curve_checks`).
    stopping_rule, starts_planned
        When the multi-start stopped (:class:`~acvf_design.analysis.ocp.multistart.StoppingRule`, in words)
        and how many starts were planned; ``starts_run`` (the property) is ``len(starts)``.
    jobs, multistart_wall_time_s
        Processes that solved the starts, and the wall time of the multi-start (refinement excluded), in s.

    Examples
    --------
    :func:`solve_ocp` returns one; here Table I's path on a coarse grid (60 intervals), from the proposed
    law's start alone and without the 2N check:

    >>> from acvf_design.analysis.ocp import OcpProblem, solve_ocp
    >>> problem = OcpProblem("10*sin(0.05*x)", settle_by=8.0, intervals=60)
    >>> result = solve_ocp(problem, laws=["proposed"], perturbations=0, refine=False, hold=None)
    >>> result.best_start, result.starts_run, result.refinement is None
    ('proposed', 1, True)
    >>> result.states.shape, result.controls.shape, result.trajectory.law
    ((3, 61), (60,), 'ocp')
    >>> result.to_dict()["effort_best_found"] == result.effort_best_found > 0
    True
    """

    problem: OcpProblem
    effort_best_found: float
    solver_status: str
    iterations: int
    build_time_s: float
    solve_time_s: float
    best_start: str
    starts: list[SolveOutcome]
    trajectory: SimResult
    laws: list[LawGap]
    skipped_laws: dict[str, str]
    refinement: dict[str, Any] | None
    max_band_excursion_m: float
    states: np.ndarray = field(repr=False)
    controls: np.ndarray = field(repr=False)
    curve: dict[str, Any] | None = None
    stopping_rule: str = EVERY_START
    starts_planned: int = 0
    jobs: int = 1
    multistart_wall_time_s: float = 0.0

    @property
    def starts_run(self) -> int:
        """Starts whose outcome the result is made of (the planned ones the stopping rule left out are not)."""
        return len(self.starts)

    def __repr__(self) -> str:
        p = self.problem
        return (
            f"OcpResult(best_found={self.effort_best_found:.6g} m²/s³ on {p.spec.text!r}, settle_by={p.settle_by:.4g} s, "
            f"T={p.horizon:g} s, N={p.intervals}, {self.solver_status} in {self.iterations} iterations, "
            f"best start {self.best_start!r} of {len(self.starts)}, {len(self.laws)} laws)"
        )

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no histories, no NaN): what ``acvf ocp --json`` prints, less its ``law`` row."""
        p = self.problem
        traj = self.trajectory.metrics
        out = {
            "effort_best_found": self.effort_best_found,
            "bound_kind": BOUND_KIND,
            "solver_status": self.solver_status,
            "iterations": self.iterations,
            "build_time_s": self.build_time_s,
            "solve_time_s": self.solve_time_s,
            "best_start": self.best_start,
            "settle_by_s": p.settle_by,
            "horizon_s": p.horizon,
            "intervals": p.intervals,
            "band_m": p.band,
            "forward": p.forward,
            "a_max": p.model.a_max,
            "path": p.spec.text,
            "start": {"x": p.start[0], "y": p.start[1], "chi_deg": round(math.degrees(p.start[2]), 9)},
            "airspeed": p.model.airspeed,
            "wind": {"speed": p.model.wind_speed, "direction_deg": round(math.degrees(p.model.wind_direction), 9)},
            "discretisation": self.refinement,
            "trajectory": {
                "replay_effort": traj.control_effort,
                "settling_time_s": traj.settling_time_s,
                "peak_accel": traj.peak_accel,
                "max_band_excursion_m": self.max_band_excursion_m,
                "replay_dt": self.trajectory.dt,
            },
            "stopping_rule": self.stopping_rule,
            "starts_run": self.starts_run,
            "starts_planned": self.starts_planned,
            "jobs": self.jobs,
            "multistart_wall_time_s": self.multistart_wall_time_s,
            "starts": [s.to_dict() for s in self.starts],
            "laws": [g.to_dict() for g in self.laws],
            "skipped_laws": dict(self.skipped_laws),
            "curve": self.curve,
        }
        model = p.model
        if model.lagged:  # only under a roll lag: the keys of a run without one are as they were
            out["roll"] = {
                "time_constant_s": model.roll_tau,
                "rate_limit_deg_s": None if model.roll_rate_limit is None else math.degrees(model.roll_rate_limit),
                "delay_s": model.roll_delay,
                "bank_limit_deg": None if model.bank_limit is None else math.degrees(model.bank_limit),
                "formulation": LAG_FORMULATIONS[model.roll_delay > 0],
                "initial_bank_deg": 0.0,
            }
        return jsonable(out)

    def plot(self, ax: Any = None) -> Any:
        """The optimum's lateral acceleration ``a_u(t)`` with the settle-by time marked; returns the figure.

        Draws on ``ax`` when given (the current backend is left as it is).

        Parameters
        ----------
        ax
            Axes to draw on; a new figure when ``None``.

        Returns
        -------
        matplotlib.figure.Figure
            The figure drawn on.
        """
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(figsize=(8, 4))
        else:
            fig = ax.figure
        h = self.trajectory.history
        ax.plot(h["t"], h["a_u"], "k-", lw=1.2, label=f"minimum effort, J = {self.effort_best_found:.4g} m²/s³")
        ax.axvline(self.problem.settle_by, color="0.5", ls="--", lw=1.0, label=f"settle by {self.problem.settle_by:.4g} s")
        ax.set(xlabel="t (s)", ylabel="a_u (m/s²)", xlim=(0.0, float(h["t"][-1])))
        ax.set_title(f"best-found minimum effort on {self.problem.spec.text}", fontsize=9)
        ax.legend(fontsize=8)
        return fig


__all__ = ["BOUND_KIND", "DEFAULT_STOPPING", "LawGap", "OcpResult", "StoppingRule", "refine_solution", "solve_ocp"]
