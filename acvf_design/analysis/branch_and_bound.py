"""A branch-and-bound sign prover on the rigorous enclosures of :mod:`acvf_design.analysis.interval`.

:func:`prove_negative` proves ``expr < 0`` on a box: a sub-box is proven when the upper bound of the
expression's enclosure on it is below zero, the whole box is refuted when the enclosure at the midpoint
of a sub-box is above zero (a witness), and otherwise the sub-box is bisected along its widest (relative)
side until a budget of boxes is spent (then: undecided).
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import sympy as sp

from acvf_design.analysis.interval import Interval, IntervalDomainError, interval, interval_eval

#: The statuses of :class:`ProofResult`.
PROOF_CERTIFIED, PROOF_REFUTED, PROOF_UNDECIDED = "certified", "refuted", "undecided"


@dataclass
class ProofResult:
    """Outcome of :func:`prove_negative` on one box.

    Attributes
    ----------
    status
        ``"certified"`` (every leaf proven), ``"refuted"`` (a point with a rigorously positive value
        was found: ``witness``) or ``"undecided"`` (budget spent; ``undecided`` leaves remain).
    boxes
        Number of boxes evaluated.
    proven
        Number of leaves proven negative.
    max_upper
        Largest upper bound over the proven leaves (negative when certified).
    undecided
        Up to 20 undecided leaves, each a list of ``(lo, hi)`` per variable.
    undecided_count
        Number of undecided leaves.
    witness, witness_lower
        A point (one value per variable) where the expression is rigorously positive, when refuted, and
        the lower bound of its enclosure there.
    seconds
        Wall-clock time of the proof (s).

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x")
    >>> proof = prove_negative(x**2 - 4, [x], [(-1.0, 1.0)])
    >>> proof.status == PROOF_CERTIFIED, proof.max_upper < 0, proof.undecided_count
    (True, True, 0)
    >>> sorted(proof.to_dict())[:4]
    ['boxes', 'max_upper_bound', 'proven', 'seconds']
    """

    status: str
    boxes: int
    proven: int
    max_upper: float | None
    undecided: list[list[tuple[float, float]]] = field(default_factory=list)
    undecided_count: int = 0
    witness: list[float] | None = None
    witness_lower: float | None = None
    seconds: float = 0.0

    def __repr__(self) -> str:
        return f"ProofResult({self.status!r}, {self.boxes} boxes, {self.proven} proven, {self.undecided_count} undecided)"

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {
            "status": self.status,
            "boxes": self.boxes,
            "proven": self.proven,
            "max_upper_bound": self.max_upper,
            "undecided_count": self.undecided_count,
            "undecided": [[list(side) for side in box] for box in self.undecided],
            "witness": self.witness,
            "witness_lower_bound": self.witness_lower,
            "seconds": round(self.seconds, 4),
        }


def prove_negative(
    expr: sp.Expr,
    variables: Sequence[sp.Symbol],
    box: Sequence[tuple[float, float]],
    constants: Mapping[sp.Symbol, float] | None = None,
    max_boxes: int = 20000,
    min_width: Sequence[float] | None = None,
) -> ProofResult:
    """Branch-and-bound proof that ``expr < 0`` on every point of ``box``.

    Parameters
    ----------
    expr
        The expression; its free symbols are ``variables`` and the keys of ``constants``.
    variables
        The symbols that range over ``box``.
    constants
        Values of the remaining symbols (gains ...), taken exactly as floats.
    max_boxes
        Budget: the number of interval evaluations before giving up.
    box
        One ``(lo, hi)`` per variable, ``lo <= hi``.
    min_width
        Per variable, the side below which a box is not split further (default: 1e-9 of the side).

    Returns
    -------
    ProofResult
        ``certified`` (every leaf proven negative), ``refuted`` (with a witness where the expression is
        rigorously positive) or ``undecided`` (the budget spent, or leaves too narrow to split).

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x")
    >>> prove_negative(x**2 - 4, [x], [(-1.0, 1.0)])
    ProofResult('certified', 1 boxes, 1 proven, 0 undecided)
    >>> prove_negative(x - 0.5, [x], [(0.0, 1.0)]).witness
    [0.75]
    """
    start = time.perf_counter()
    consts = {sym: interval(float(value)) for sym, value in (constants or {}).items()}
    widths = [hi - lo for lo, hi in box]
    floor = list(min_width) if min_width is not None else [max(w * 1e-9, 1e-300) for w in widths]
    scale = [w if w > 0 else 1.0 for w in widths]
    stack: list[list[tuple[float, float]]] = [[(float(lo), float(hi)) for lo, hi in box]]
    boxes = proven = 0
    max_upper: float | None = None
    undecided: list[list[tuple[float, float]]] = []

    def evaluate(current: Sequence[tuple[float, float]]) -> Interval:
        env = dict(consts)
        env.update({sym: interval(lo, hi) for sym, (lo, hi) in zip(variables, current, strict=True)})
        return interval_eval(expr, env)

    while stack:
        current = stack.pop()
        if boxes >= max_boxes:
            undecided.append(current)
            continue
        boxes += 1
        try:
            value = evaluate(current)
            if value.hi < 0:
                proven += 1
                max_upper = value.hi if max_upper is None else max(max_upper, value.hi)
                continue
        except IntervalDomainError:
            pass
        mid = [0.5 * (lo + hi) for lo, hi in current]
        try:
            at_mid = evaluate([(m, m) for m in mid])
        except IntervalDomainError:
            at_mid = None
        if at_mid is not None and at_mid.lo > 0:
            return ProofResult(
                PROOF_REFUTED, boxes, proven, max_upper, witness=mid, witness_lower=at_mid.lo, seconds=time.perf_counter() - start
            )
        side = max(range(len(current)), key=lambda i: (current[i][1] - current[i][0]) / scale[i])
        lo, hi = current[side]
        if hi - lo <= floor[side]:
            undecided.append(current)
            continue
        left, right = list(current), list(current)
        left[side], right[side] = (lo, 0.5 * (lo + hi)), (0.5 * (lo + hi), hi)
        stack += [right, left]
    status = PROOF_CERTIFIED if not undecided else PROOF_UNDECIDED
    return ProofResult(
        status,
        boxes,
        proven,
        max_upper,
        undecided=undecided[:20],
        undecided_count=len(undecided),
        seconds=time.perf_counter() - start,
    )


__all__ = ["PROOF_CERTIFIED", "PROOF_REFUTED", "PROOF_UNDECIDED", "ProofResult", "prove_negative"]
