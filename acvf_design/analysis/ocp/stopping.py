"""When a multi-start may stop: the best objective reached by several starts from different laws.

The starts are taken in their planned order — the first law's run and its held-course start (:mod:`.held`:
straight flight for a quarter of the settle-by time, then the law), the other laws' runs and the caller's
starts, the other laws' held-course starts, then the perturbed copies — and the rule is tested on each
*prefix* of that order: the run stops after the first prefix of at least ``min_starts`` starts in which
the best converged objective has been reached, within ``rtol``, by starts of ``agreement`` different
families (a law's run, its held-course start and its perturbed copies are one family, each caller's start
is its own) — or of ``agreement_several_optima`` families once some converged start of the prefix stopped
at another, worse local optimum (the problem has shown itself non-convex there, so agreement counts for
less). The result is then that prefix's, whatever order the starts finished in and however many processes
solved them, so ``jobs=1`` and ``jobs=2`` report the same best (ties broken by the start's index in the plan).

Why the held-course start comes second: every law's run turns onto the path at once, so the law runs (and
their perturbed copies, which stay near them) agree with one another even where a cheaper optimum joins
the path later. On ``y = 0.0005x³ - 0.05x² + 0.5x`` from (0, 50) heading east, settled by 20 s of 30 s
under a 45° bank limit, all 9 law runs and 7 of their 9 perturbed copies stop at 218.1 (npfg's copy fails,
carrot's, planned last, finds 34.62), and the rule without held-course starts stopped after 4 of them. The
warm starts' own costs do not tell them apart either: every start's initial objective lies between 230
and 621, that of the copy that found 34.62 at 289. Every held-course start finds 34.62, so the second start
of the plan shows two optima and the run goes on until 6 laws agree on 34.62 (15 of 27 starts). On Table I
all agree on 300.91 and it stops after 4.

It is a heuristic, not a guarantee: a local optimum reached by several families can still hide a better
one that only a later start would find (or none of the planned starts). The result stays a *best found*
bound either way; ``None`` (or ``--all-starts`` on the command line) solves every planned start.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from acvf_design.analysis.ocp.solve import SolveOutcome
from acvf_design.errors import ParameterError

#: Separator between a law's name and the index of a perturbed copy of its run.
PERTURBED_MARK = "+perturbed#"
#: Suffix of a law's held-course start (:mod:`.held`).
HELD_MARK = "+held"


def family(label: str) -> str:
    """The start's family: a perturbed copy ``"<law>+perturbed#i"`` and a held-course start ``"<law>+held"`` belong to ``<law>``."""
    label = label.split(PERTURBED_MARK, 1)[0]
    return label[: -len(HELD_MARK)] if label.endswith(HELD_MARK) else label


def best_index(outcomes: Sequence[SolveOutcome]) -> int | None:
    """Index of the lowest converged objective (the earliest on a tie), ``None`` when none converged."""
    good = [(o.objective, i) for i, o in enumerate(outcomes) if o.success and o.objective is not None]
    return min(good)[1] if good else None


@dataclass(frozen=True)
class StoppingRule:
    """Stop once the best objective has been reached by the starts of enough different families.

    Attributes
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
        """How many families reached the best converged objective of ``outcomes`` (0 when none converged)."""
        best = best_index(outcomes)
        if best is None:
            return 0
        limit = self._limit(float(outcomes[best].objective))  # type: ignore[arg-type]
        return len({family(o.label) for o in outcomes if o.success and o.objective is not None and o.objective <= limit})

    def several_optima(self, outcomes: Sequence[SolveOutcome]) -> bool:
        """Whether some converged start of ``outcomes`` stopped above the best (beyond ``rtol``)."""
        best = best_index(outcomes)
        if best is None:
            return False
        limit = self._limit(float(outcomes[best].objective))  # type: ignore[arg-type]
        return any(o.success and o.objective is not None and o.objective > limit for o in outcomes)

    def required(self, outcomes: Sequence[SolveOutcome]) -> int:
        """Families the best must be reached by after this prefix."""
        return self.agreement_several_optima if self.several_optima(outcomes) else self.agreement

    def met(self, outcomes: Sequence[SolveOutcome]) -> bool:
        """Whether the run may stop after this prefix of the plan."""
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
    """``rule.describe()``, or :data:`EVERY_START` when there is no rule."""
    return EVERY_START if rule is None else rule.describe()
