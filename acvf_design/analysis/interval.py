"""Rigorous interval evaluation of SymPy expressions and a branch-and-bound sign prover.

:func:`interval_eval` walks a SymPy expression tree node by node and evaluates it in
:mod:`mpmath.iv` interval arithmetic (outward rounding), so the result encloses every value the
expression takes on the input box. Nothing is printed or parsed as text: no ``lambdify``, no
``sympify``. Functions without an mpmath interval form (``atan``, ``asin``, ``acos``, ``tanh`` ...)
are monotone and are enclosed from their values at the endpoints, each computed as a rigorous
interval itself. A node with no interval form raises :class:`IntervalUnsupported`; a node evaluated
outside its domain (``sqrt`` of a possibly negative interval, ``log`` of a non-positive one, ...)
raises :class:`IntervalDomainError` — the caller then splits the box or reports it undecided.

:func:`prove_negative` is a branch-and-bound: a box is proven when the upper bound of the
expression on it is below zero, refuted when the lower bound at a point of it is above zero, and
otherwise bisected along its widest (relative) side until a budget of boxes is spent.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import sympy as sp
from mpmath import iv
from sympy.codegen.cfunctions import expm1, log1p


class IntervalUnsupported(NotImplementedError):
    """The expression has a node with no interval form here."""


class IntervalDomainError(ArithmeticError):
    """A node was evaluated on an interval that leaves its domain (the box must be split)."""


Interval = Any  # an mpmath ``ivmpf``


def interval(lo: float, hi: float | None = None) -> Interval:
    """The interval ``[lo, hi]`` (a point when ``hi`` is omitted); floats are converted exactly."""
    return iv.mpf([lo, lo if hi is None else hi])


def lower(v: Interval) -> float:
    """Lower endpoint, rounded down to a float."""
    return _round_down(v.a)


def upper(v: Interval) -> float:
    """Upper endpoint, rounded up to a float."""
    return _round_up(v.b)


def _round_down(point: Interval) -> float:
    value = float(point.a)
    return value if iv.mpf(value) <= point else math.nextafter(value, -math.inf)


def _round_up(point: Interval) -> float:
    value = float(point.b)
    return value if iv.mpf(value) >= point else math.nextafter(value, math.inf)


def _hull(*values: Interval) -> Interval:
    lo = min((v.a for v in values), key=lambda p: p.a)
    hi = max((v.b for v in values), key=lambda p: p.b)
    return iv.mpf([lo, hi])


def _monotone(fn: Any, v: Interval, increasing: bool = True) -> Interval:
    """Enclosure of a monotone ``fn`` on ``v`` from rigorous enclosures of its endpoint values."""
    at_lo, at_hi = fn(v.a), fn(v.b)
    if increasing:
        return iv.mpf([at_lo.a, at_hi.b])
    return iv.mpf([at_hi.a, at_lo.b])


def _atan(v: Interval) -> Interval:
    return _monotone(lambda p: iv.atan2(p, iv.mpf(1)), v)


def _asin(v: Interval) -> Interval:
    if v.a < -1 or v.b > 1:
        raise IntervalDomainError("asin of an interval outside [-1, 1]")

    def point(p: Interval) -> Interval:
        if p == 1:
            return iv.pi / 2
        if p == -1:
            return -iv.pi / 2
        return iv.atan2(p, iv.sqrt(1 - p * p))

    return _monotone(point, v)


def _acos(v: Interval) -> Interval:
    return iv.pi / 2 - _asin(v)


def _sqrt(v: Interval) -> Interval:
    if v.a < 0:
        raise IntervalDomainError("sqrt of an interval that may be negative")
    return iv.sqrt(v)


def _log(v: Interval) -> Interval:
    if not v.a > 0:
        raise IntervalDomainError("log of an interval that may be non-positive")
    return iv.log(v)


def _log1p(v: Interval) -> Interval:
    if not v.a > -1:
        raise IntervalDomainError("log1p of an interval that may be <= -1")
    return iv.log1p(v)


def _tan(v: Interval) -> Interval:
    c = iv.cos(v)
    if not (c.a > 0 or c.b < 0):
        raise IntervalDomainError("tan of an interval that may contain a pole")
    return _monotone(lambda p: iv.sin(p) / iv.cos(p), v)


def _tanh(v: Interval) -> Interval:
    return _monotone(lambda p: iv.expm1(2 * p) / (iv.exp(2 * p) + 1), v)


def _sinh(v: Interval) -> Interval:
    return _monotone(lambda p: (iv.exp(p) - iv.exp(-p)) / 2, v)


def _cosh(v: Interval) -> Interval:
    if v.a >= 0:
        return _monotone(lambda p: (iv.exp(p) + iv.exp(-p)) / 2, v)
    if v.b <= 0:
        return _monotone(lambda p: (iv.exp(p) + iv.exp(-p)) / 2, v, increasing=False)
    top = _hull((iv.exp(v.a) + iv.exp(-v.a)) / 2, (iv.exp(v.b) + iv.exp(-v.b)) / 2)
    return iv.mpf([1, top.b])


def _abs(v: Interval) -> Interval:
    if v.a >= 0:
        return v
    if v.b <= 0:
        return -v
    return iv.mpf([0, max(-v.a, v.b, key=lambda p: p.b)])


def _sign(v: Interval) -> Interval:
    if v.a > 0:
        return iv.mpf(1)
    if v.b < 0:
        return iv.mpf(-1)
    if v.a == 0 and v.b == 0:
        return iv.mpf(0)
    return iv.mpf([0 if v.a == 0 else -1, 0 if v.b == 0 else 1])


def _min(values: Sequence[Interval]) -> Interval:
    lo = min((v.a for v in values), key=lambda p: p.a)
    hi = min((v.b for v in values), key=lambda p: p.b)
    return iv.mpf([lo, hi])


def _max(values: Sequence[Interval]) -> Interval:
    lo = max((v.a for v in values), key=lambda p: p.a)
    hi = max((v.b for v in values), key=lambda p: p.b)
    return iv.mpf([lo, hi])


def _atan2(y: Interval, x: Interval) -> Interval:
    # mpmath's atan2 is correct away from the branch cut; across it the hull is (-pi, pi].
    if x.b < 0 and not (y.a > 0 or y.b < 0):
        return iv.mpf([-iv.pi.b, iv.pi.b])
    return iv.atan2(y, x)


def _float_node(node: sp.Float) -> Interval:
    value = float(node)
    if sp.Float(value, precision=max(53, node._prec)) == node:
        return iv.mpf(value)
    return iv.mpf([math.nextafter(value, -math.inf), math.nextafter(value, math.inf)])


_UNARY = {
    sp.sin: iv.sin,
    sp.cos: iv.cos,
    sp.exp: iv.exp,
    expm1: iv.expm1,
    sp.log: _log,
    log1p: _log1p,
    sp.atan: _atan,
    sp.asin: _asin,
    sp.acos: _acos,
    sp.tan: _tan,
    sp.tanh: _tanh,
    sp.sinh: _sinh,
    sp.cosh: _cosh,
    sp.Abs: _abs,
    sp.sign: _sign,
}


def _power(base: Interval, exponent: sp.Expr) -> Interval:
    if exponent.is_Integer:
        n = int(exponent)
        if n >= 0:
            return base**n
        if not (base.a > 0 or base.b < 0):
            raise IntervalDomainError("negative power of an interval that contains 0")
        return 1 / (base ** (-n))
    if exponent == sp.Rational(1, 2):
        return _sqrt(base)
    if exponent == sp.Rational(-1, 2):
        root = _sqrt(base)
        if not root.a > 0:
            raise IntervalDomainError("1/sqrt of an interval that contains 0")
        return 1 / root
    if exponent.is_Rational or exponent.is_Float:
        if not base.a > 0:
            raise IntervalDomainError("non-integer power of an interval that may be non-positive")
        return iv.exp(interval_eval(exponent, {}) * iv.log(base))
    raise IntervalUnsupported(f"no interval form for the power {exponent}")


def interval_eval(expr: sp.Expr, env: Mapping[sp.Symbol, Interval], memo: dict[sp.Expr, Interval] | None = None) -> Interval:
    """An interval enclosing every value of ``expr`` when its symbols range over ``env``.

    Parameters
    ----------
    expr
        A SymPy expression built from numbers, ``pi``, ``E``, symbols, ``+ * **`` and the functions
        sin, cos, tan, exp, expm1, log, log1p, atan, asin, acos, sinh, cosh, tanh, Abs, sign,
        atan2, Min and Max.
    env
        An mpmath interval (see :func:`interval`) for every free symbol of ``expr``.
    memo
        Cache of sub-expression values shared between calls with the same ``env``.

    Raises
    ------
    IntervalUnsupported
        For a node with no interval form.
    IntervalDomainError
        Where a node may leave its domain on the given intervals.
    """
    memo = {} if memo is None else memo

    def walk(node: sp.Expr) -> Interval:
        cached = memo.get(node)
        if cached is not None:
            return cached
        if node.is_Symbol:
            try:
                result = env[node]
            except KeyError:
                raise IntervalUnsupported(f"no interval given for the symbol {node}") from None
        elif node is sp.pi:
            result = iv.pi
        elif node is sp.E:
            result = iv.e
        elif node.is_Integer:
            result = iv.mpf(int(node))
        elif node.is_Rational:
            result = iv.mpf(int(node.p)) / iv.mpf(int(node.q))
        elif node.is_Float:
            result = _float_node(node)
        elif node.is_Add:
            result = walk(node.args[0])
            for arg in node.args[1:]:
                result = result + walk(arg)
        elif node.is_Mul:
            result = walk(node.args[0])
            for arg in node.args[1:]:
                result = result * walk(arg)
        elif node.is_Pow:
            result = _power(walk(node.args[0]), node.args[1])
        elif node.func in _UNARY:
            result = _UNARY[node.func](walk(node.args[0]))
        elif node.func == sp.atan2:
            result = _atan2(walk(node.args[0]), walk(node.args[1]))
        elif node.func == sp.Min:
            result = _min([walk(a) for a in node.args])
        elif node.func == sp.Max:
            result = _max([walk(a) for a in node.args])
        else:
            raise IntervalUnsupported(f"no interval form for {node.func.__name__}")
        memo[node] = result
        return result

    return walk(expr)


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
    witness
        A point (one value per variable) where the expression is rigorously positive, when refuted.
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
        The symbols that range over ``box`` (one ``(lo, hi)`` per variable, ``lo <= hi``).
    constants
        Values of the remaining symbols (gains ...), taken exactly as floats.
    max_boxes
        Budget: the number of interval evaluations before giving up.
    min_width
        Per variable, the side below which a box is not split further (default: 1e-9 of the side).
    """
    start = time.perf_counter()
    consts = {sym: iv.mpf(float(value)) for sym, value in (constants or {}).items()}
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
            if value.b < 0:
                proven += 1
                bound = upper(value)
                max_upper = bound if max_upper is None else max(max_upper, bound)
                continue
        except IntervalDomainError:
            value = None
        mid = [0.5 * (lo + hi) for lo, hi in current]
        try:
            at_mid = evaluate([(m, m) for m in mid])
        except IntervalDomainError:
            at_mid = None
        if at_mid is not None and at_mid.a > 0:
            return ProofResult(
                "refuted", boxes, proven, max_upper, witness=mid, witness_lower=lower(at_mid), seconds=time.perf_counter() - start
            )
        side = max(range(len(current)), key=lambda i: (current[i][1] - current[i][0]) / scale[i])
        lo, hi = current[side]
        if hi - lo <= floor[side]:
            undecided.append(current)
            continue
        left, right = list(current), list(current)
        left[side], right[side] = (lo, 0.5 * (lo + hi)), (0.5 * (lo + hi), hi)
        stack += [right, left]
    status = "certified" if not undecided else "undecided"
    return ProofResult(
        status,
        boxes,
        proven,
        max_upper,
        undecided=undecided[:20],
        undecided_count=len(undecided),
        seconds=time.perf_counter() - start,
    )


__all__ = [
    "IntervalDomainError",
    "IntervalUnsupported",
    "ProofResult",
    "interval",
    "interval_eval",
    "lower",
    "prove_negative",
    "upper",
]
