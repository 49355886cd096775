"""Rigorous interval evaluation of SymPy expressions: an enclosure of every value an expression takes on a box.

An :class:`Interval` is a pair of floats ``[lo, hi]``. Every primitive is evaluated in
`python-flint <https://python-flint.readthedocs.io>`_'s ``arb`` ball arithmetic (each ball is
guaranteed to contain the exact value), and the ball's bounds are rounded outward to floats
(:func:`_down`, :func:`_up`), so an enclosure computed here contains every value the expression takes on
the input box. Nothing is printed or parsed as text: no ``lambdify``, no ``sympify``.

- ``+ - * /`` and integer powers: from the endpoints (each endpoint product or sum an arb ball);
- monotone functions (exp, expm1, log, log1p, sqrt, atan, asin, acos, tanh, sinh): arb at the two
  endpoints; cosh and the even powers from the endpoints and the minimum at 0;
- sin, cos, tan and real powers: arb on the ball that contains the interval (wider by a few ulps at
  most), sin and cos clipped to [-1, 1];
- atan2: from the four corners where the box avoids the cut (the closed half-line x <= 0, y = 0) and
  the origin — there atan2 is monotone in each argument — and the whole (-pi, pi] where it does not.

A node with no interval form raises :class:`IntervalUnsupported`; a node evaluated outside its domain
(``sqrt`` of a possibly negative interval, ``log`` of a non-positive one, a pole of ``tan``, an
overflow ...) raises :class:`IntervalDomainError` — the caller then splits the box or reports it
undecided.

The sign prover built on these enclosures, a separate algorithm, is
:func:`acvf_design.analysis.branch_and_bound.prove_negative`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import sympy as sp
from flint import arb
from sympy.codegen.cfunctions import expm1, log1p

#: What the enclosures are computed with (named in the certificates).
METHOD = "python-flint arb balls, bounds rounded outward to floats"


class IntervalUnsupported(NotImplementedError):
    """The expression has a node with no interval form here.

    Raised by :func:`interval_eval`; the expression cannot be bounded by this module at all (unlike
    :class:`IntervalDomainError`, splitting the box does not help).

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x")
    >>> try:
    ...     interval_eval(sp.gamma(x), {x: interval(1.0, 2.0)})
    ... except IntervalUnsupported:
    ...     print("no interval form")
    no interval form
    """


class IntervalDomainError(ArithmeticError):
    """A node was evaluated on an interval that leaves its domain (the box must be split).

    Raised by :func:`interval_eval` and the :class:`Interval` operations: ``sqrt`` of a possibly negative
    interval, ``log`` of a non-positive one, a division by an interval containing 0, an overflow ...

    Examples
    --------
    >>> try:
    ...     interval(1.0) / interval(-1.0, 1.0)
    ... except IntervalDomainError as error:
    ...     print(error)
    division by an interval that contains 0
    """


def _down(ball: arb) -> float:
    """The largest float at or below every point of ``ball``."""
    if not ball.is_finite():
        raise IntervalDomainError("an enclosure is not finite (a domain edge or an overflow)")
    bound = ball.lower()
    value = float(bound)
    for _ in range(4):
        if arb(value) <= bound:
            break
        value = math.nextafter(value, -math.inf)
    else:
        value = -math.inf
    if not math.isfinite(value):
        raise IntervalDomainError("an enclosure overflowed the float range")
    return value


def _up(ball: arb) -> float:
    """The smallest float at or above every point of ``ball``."""
    if not ball.is_finite():
        raise IntervalDomainError("an enclosure is not finite (a domain edge or an overflow)")
    bound = ball.upper()
    value = float(bound)
    for _ in range(4):
        if arb(value) >= bound:
            break
        value = math.nextafter(value, math.inf)
    else:
        value = math.inf
    if not math.isfinite(value):
        raise IntervalDomainError("an enclosure overflowed the float range")
    return value


@dataclass(frozen=True, slots=True)
class Interval:
    """The closed interval ``[lo, hi]`` of reals (finite float endpoints, ``lo <= hi``).

    The constructor does not check its endpoints; :func:`interval` does. ``+ - * /`` between intervals
    return enclosures rounded outward (a division by an interval containing 0 raises
    :class:`IntervalDomainError`).

    Attributes
    ----------
    lo
        The lower endpoint (a float at or below every value enclosed).
    hi
        The upper endpoint (a float at or above every value enclosed).

    Examples
    --------
    >>> a = Interval(1.0, 2.0)
    >>> a + Interval(-1.0, 1.0), a * Interval(-1.0, 3.0)
    (Interval(0.0, 3.0), Interval(-2.0, 6.0))
    >>> a.contains(1.5), a.is_point
    (True, False)
    """

    lo: float
    hi: float

    def __repr__(self) -> str:
        return f"Interval({self.lo!r}, {self.hi!r})"

    @staticmethod
    def of_balls(*balls: arb) -> Interval:
        """The hull of arb balls, rounded outward.

        Parameters
        ----------
        *balls
            One or more ``flint.arb`` balls.

        Returns
        -------
        Interval
            The smallest float interval containing them all.
        """
        return Interval(min(_down(b) for b in balls), max(_up(b) for b in balls))

    def ball(self) -> arb:
        """An arb ball containing the interval."""
        return arb(self.lo).union(arb(self.hi))

    def contains(self, value: float) -> bool:
        """Whether ``lo <= value <= hi``.

        Parameters
        ----------
        value
            A number.

        Returns
        -------
        bool
            True inside the interval (its ends included).
        """
        return self.lo <= value <= self.hi

    @property
    def is_point(self) -> bool:
        return self.lo == self.hi

    def __neg__(self) -> Interval:
        return Interval(-self.hi, -self.lo)

    def __add__(self, other: Interval) -> Interval:
        return Interval(_down(arb(self.lo) + arb(other.lo)), _up(arb(self.hi) + arb(other.hi)))

    def __sub__(self, other: Interval) -> Interval:
        return self + (-other)

    def __mul__(self, other: Interval) -> Interval:
        products = [arb(a) * arb(b) for a in (self.lo, self.hi) for b in (other.lo, other.hi)]
        return Interval.of_balls(*products)

    def __truediv__(self, other: Interval) -> Interval:
        if not (other.lo > 0 or other.hi < 0):
            raise IntervalDomainError("division by an interval that contains 0")
        quotients = [arb(a) / arb(b) for a in (self.lo, self.hi) for b in (other.lo, other.hi)]
        return Interval.of_balls(*quotients)


def interval(lo: float, hi: float | None = None) -> Interval:
    """The interval ``[lo, hi]`` (a point when ``hi`` is omitted); floats are taken exactly.

    Parameters
    ----------
    lo
        The lower endpoint.
    hi
        The upper endpoint; ``None`` for the point ``[lo, lo]``.

    Returns
    -------
    Interval
        The interval.

    Raises
    ------
    ValueError
        For a non-finite endpoint or ``hi < lo``.

    Examples
    --------
    >>> interval(1.0, 2.0), interval(0.5)
    (Interval(1.0, 2.0), Interval(0.5, 0.5))
    """
    lo = float(lo)
    hi = lo if hi is None else float(hi)
    if not (math.isfinite(lo) and math.isfinite(hi)) or hi < lo:
        raise ValueError(f"not an interval: [{lo!r}, {hi!r}]")
    return Interval(lo, hi)


def lower(v: Interval) -> float:
    """The lower endpoint of ``v``: a float at or below every value it encloses.

    Parameters
    ----------
    v
        An interval.

    Returns
    -------
    float
        ``v.lo``.

    Examples
    --------
    >>> lower(interval(1.0, 2.0))
    1.0
    """
    return v.lo


def upper(v: Interval) -> float:
    """The upper endpoint of ``v``: a float at or above every value it encloses.

    Parameters
    ----------
    v
        An interval.

    Returns
    -------
    float
        ``v.hi``.

    Examples
    --------
    >>> upper(interval(1.0, 2.0))
    2.0
    """
    return v.hi


def _monotone(fn: Callable[[arb], arb], v: Interval, increasing: bool = True) -> Interval:
    """Enclosure of a monotone ``fn`` on ``v`` from arb enclosures of its endpoint values."""
    at_lo = fn(arb(v.lo))
    at_hi = at_lo if v.is_point else fn(arb(v.hi))
    if increasing:
        return Interval(_down(at_lo), _up(at_hi))
    return Interval(_down(at_hi), _up(at_lo))


def _on_ball(fn: Callable[[arb], arb], v: Interval) -> Interval:
    """Enclosure of ``fn`` on ``v`` from arb on a ball containing ``v`` (no monotonicity needed)."""
    ball = arb(v.lo) if v.is_point else v.ball()
    return Interval.of_balls(fn(ball))


_PI = Interval.of_balls(arb.pi())
_WHOLE_CIRCLE = Interval(-_PI.hi, _PI.hi)


def _clip_unit(v: Interval) -> Interval:
    return Interval(max(v.lo, -1.0), min(v.hi, 1.0))


def _sin(v: Interval) -> Interval:
    return _clip_unit(_on_ball(arb.sin, v))


def _cos(v: Interval) -> Interval:
    return _clip_unit(_on_ball(arb.cos, v))


def _tan(v: Interval) -> Interval:
    cos = _cos(v)
    if not (cos.lo > 0 or cos.hi < 0):
        raise IntervalDomainError("tan of an interval that may contain a pole")
    return _monotone(arb.tan, v)


def _exp(v: Interval) -> Interval:
    return _monotone(arb.exp, v)


def _expm1(v: Interval) -> Interval:
    return _monotone(arb.expm1, v)


def _log(v: Interval) -> Interval:
    if not v.lo > 0:
        raise IntervalDomainError("log of an interval that may be non-positive")
    return _monotone(arb.log, v)


def _log1p(v: Interval) -> Interval:
    if not v.lo > -1:
        raise IntervalDomainError("log1p of an interval that may be <= -1")
    return _monotone(arb.log1p, v)


def _sqrt(v: Interval) -> Interval:
    if v.lo < 0:
        raise IntervalDomainError("sqrt of an interval that may be negative")
    return _monotone(arb.sqrt, v)


def _atan(v: Interval) -> Interval:
    return _monotone(arb.atan, v)


def _asin(v: Interval) -> Interval:
    if v.lo < -1 or v.hi > 1:
        raise IntervalDomainError("asin of an interval outside [-1, 1]")
    return _monotone(arb.asin, v)


def _acos(v: Interval) -> Interval:
    if v.lo < -1 or v.hi > 1:
        raise IntervalDomainError("acos of an interval outside [-1, 1]")
    return _monotone(arb.acos, v, increasing=False)


def _tanh(v: Interval) -> Interval:
    return _clip_unit(_monotone(arb.tanh, v))


def _sinh(v: Interval) -> Interval:
    return _monotone(arb.sinh, v)


def _cosh(v: Interval) -> Interval:
    if v.lo >= 0:
        return _monotone(arb.cosh, v)
    if v.hi <= 0:
        return _monotone(arb.cosh, v, increasing=False)
    return Interval(1.0, _up(arb.cosh(arb(max(-v.lo, v.hi)))))


def _abs(v: Interval) -> Interval:
    if v.lo >= 0:
        return v
    if v.hi <= 0:
        return -v
    return Interval(0.0, max(-v.lo, v.hi))


def _sign(v: Interval) -> Interval:
    lo = -1.0 if v.lo < 0 else (0.0 if v.lo == 0 else 1.0)
    hi = 1.0 if v.hi > 0 else (0.0 if v.hi == 0 else -1.0)
    return Interval(lo, hi)


def _min(values: Sequence[Interval]) -> Interval:
    return Interval(min(v.lo for v in values), min(v.hi for v in values))


def _max(values: Sequence[Interval]) -> Interval:
    return Interval(max(v.lo for v in values), max(v.hi for v in values))


def _atan2(y: Interval, x: Interval) -> Interval:
    """atan2(y, x) ∈ (-π, π]: corners where the box avoids the cut {x <= 0, y = 0} and the origin, else the whole circle.

    Off the cut and the origin atan2 is smooth with ∂/∂y = x/r² and ∂/∂x = -y/r², each of one sign on
    a box that lies in x > 0, y > 0 or y < 0 (and on y >= 0 away from the origin, where the upper
    half-plane includes the cut's value π continuously), so its extremes on the box are at corners.
    """
    if y.lo == 0 == y.hi and x.hi < 0:
        return _PI
    avoids_origin = x.lo > 0 or x.hi < 0 or y.lo > 0 or y.hi < 0
    if x.lo > 0 or y.hi < 0 or (y.lo >= 0 and avoids_origin):
        corners = [arb.atan2(arb(b), arb(a)) for b in (y.lo, y.hi) for a in (x.lo, x.hi)]
        result = Interval.of_balls(*corners)
        return Interval(max(result.lo, _WHOLE_CIRCLE.lo), min(result.hi, _WHOLE_CIRCLE.hi))
    return _WHOLE_CIRCLE


def _float_node(node: sp.Float) -> Interval:
    value = float(node)
    if sp.Float(value, precision=max(53, node._prec)) == node:
        return Interval(value, value)
    return Interval(math.nextafter(value, -math.inf), math.nextafter(value, math.inf))


def _rational(p: int, q: int) -> Interval:
    ball = arb(p) / arb(q)
    return Interval(_down(ball), _up(ball))


_UNARY: dict[Any, Callable[[Interval], Interval]] = {
    sp.sin: _sin,
    sp.cos: _cos,
    sp.exp: _exp,
    expm1: _expm1,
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


def _int_power(base: Interval, n: int) -> Interval:
    if n == 0:
        return Interval(1.0, 1.0)
    if n % 2 == 1:
        return _monotone(lambda p: p**n, base)
    if base.lo >= 0:
        return _monotone(lambda p: p**n, base)
    if base.hi <= 0:
        return _monotone(lambda p: p**n, base, increasing=False)
    return Interval(0.0, _up(arb(max(-base.lo, base.hi)) ** n))


def _power(base: Interval, exponent: sp.Expr) -> Interval:
    if exponent.is_Integer:
        n = int(exponent)
        if n >= 0:
            return _int_power(base, n)
        if not (base.lo > 0 or base.hi < 0):
            raise IntervalDomainError("negative power of an interval that contains 0")
        return Interval(1.0, 1.0) / _int_power(base, -n)
    if exponent == sp.Rational(1, 2):
        return _sqrt(base)
    if exponent == sp.Rational(-1, 2):
        root = _sqrt(base)
        if not root.lo > 0:
            raise IntervalDomainError("1/sqrt of an interval that contains 0")
        return Interval(1.0, 1.0) / root
    if exponent.is_Rational or exponent.is_Float:
        if not base.lo > 0:
            raise IntervalDomainError("non-integer power of an interval that may be non-positive")
        p = _rational(int(exponent.p), int(exponent.q)) if exponent.is_Rational else _float_node(exponent)
        return _exp(p * _log(base))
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
        An :class:`Interval` (see :func:`interval`) for every free symbol of ``expr``.
    memo
        Cache of sub-expression values shared between calls with the same ``env``.

    Returns
    -------
    Interval
        An enclosure: it contains every value of ``expr`` on the box (it may be wider than their range).

    Raises
    ------
    IntervalUnsupported
        For a node with no interval form.
    IntervalDomainError
        Where a node may leave its domain on the given intervals.

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x")
    >>> interval_eval(x**2 - 1, {x: interval(-1.0, 2.0)})
    Interval(-1.0, 3.0)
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
            result = _PI
        elif node is sp.E:
            result = _exp(Interval(1.0, 1.0))
        elif node.is_Integer:
            result = _rational(int(node), 1)
        elif node.is_Rational:
            result = _rational(int(node.p), int(node.q))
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


__all__ = [
    "METHOD",
    "Interval",
    "IntervalDomainError",
    "IntervalUnsupported",
    "interval",
    "interval_eval",
    "lower",
    "upper",
]
