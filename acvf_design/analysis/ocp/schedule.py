"""Running a multi-start plan: in this process, or on worker processes, in planned order, stopped by a rule.

The plan is an ordered list of warm starts: the law runs, their held-course starts and the caller's starts
(the *initial* starts), then perturbed copies, which are only worth solving once an initial start has converged (each failing
start costs seconds of restoration or the iteration limit, and the copies start from the same places).
Starts are handed out in planned order; results are taken in planned order too, so the outcome is the
shortest prefix of the plan that satisfies the :class:`~acvf_design.analysis.ocp.stopping.StoppingRule`
(or the whole plan, or the initial starts when none of them converged) — the same prefix whatever the
number of processes and the order they finished in.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from acvf_design.analysis.ocp.pool import WorkerPool
from acvf_design.analysis.ocp.solve import SolveOutcome
from acvf_design.analysis.ocp.stopping import StoppingRule
from acvf_design.analysis.ocp.transcription import Transcription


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
    """Whether the prefix ``done`` ends the run: the whole plan, the rule met, or no initial start converged."""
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

    With ``pool`` (and the NLP's packed ``description``) the starts are solved on its workers, as many at
    a time as it has; without, one after another on ``tr``. ``progress`` gets each label as it is handed out.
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
