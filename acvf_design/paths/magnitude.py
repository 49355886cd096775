"""The value of an expression at a point beside the size of its terms: what "zero" is measured against.

Evaluating a sum of large terms that cancel leaves a rounding error of about ``eps * size``, where
``size`` is the sum of the terms' magnitudes at that point. So a value is zero when ``|value| <= tol *
size`` there, whatever the function's scale elsewhere (a polynomial whose gradient is 1e13 on its curve
can still be -1, plainly non-zero, at the origin). Evaluated in mpmath at 30 digits, so nothing
overflows.
"""

from __future__ import annotations

import math
from typing import Any

import sympy as sp

from acvf_design import symbols as S


def value_and_size(expr: sp.Expr, x: float, y: float) -> tuple[float, float]:
    """``(value, size)`` of ``expr`` at ``(x, y)``: size is the sum of the magnitudes of its terms (mpmath, no overflow).

    A sum's size is the sum of its terms' sizes, a product's the product of its factors', a positive
    integer power's the power of its base's; a function ``g(u)`` (``sin``, ``exp``, ``u**-1``, ...) has
    size ``|g(u)| + |g'(u)| size(u)``: its own magnitude plus what the rounding of its argument moves
    it by. Rounding in evaluating ``expr`` is about ``eps * size``, so "zero" means ``|value| <= tol *
    size`` (relative to the terms at that point, whatever the scale elsewhere).
    """
    return values_and_sizes((expr,), x, y)[0]


def values_and_sizes(exprs: tuple[sp.Expr, ...], x: float, y: float) -> list[tuple[float, float]]:
    """:func:`value_and_size` of several expressions at one point, sharing their common sub-expressions.

    In floats first; where anything overflows or is not finite, again in mpmath at 30 digits.
    """
    import mpmath

    try:
        memo: dict = {S.x: (float(x), abs(float(x))), S.y: (float(y), abs(float(y)))}
        out = [_walk(e, memo, _FLOATS) for e in exprs]
        if all(math.isfinite(v) and math.isfinite(m) for v, m in out):
            return [(float(v), float(m)) for v, m in out]
    except (OverflowError, ZeroDivisionError):
        pass
    memo = {S.x: (mpmath.mpf(x), abs(mpmath.mpf(x))), S.y: (mpmath.mpf(y), abs(mpmath.mpf(y)))}
    with mpmath.workdps(30):
        return [(float(v), float(m)) for v, m in (_walk(e, memo, mpmath) for e in exprs)]


class _Floats:
    """The few mpmath names :func:`_walk` uses, on Python floats (fast; overflow raises and falls back to mpmath)."""

    sin, cos, tan, asin, acos, atan = math.sin, math.cos, math.tan, math.asin, math.acos, math.atan
    sinh, cosh, tanh, exp, log, sqrt = math.sinh, math.cosh, math.tanh, math.exp, math.log, math.sqrt
    fsum, fprod = staticmethod(math.fsum), staticmethod(math.prod)
    mpf, mpc = float, complex
    pi, e, nan = math.pi, math.e, math.nan

    @staticmethod
    def nstr(value: float, digits: int) -> str:
        return repr(value)


_FLOATS = _Floats()


def _slopes(mp: Any) -> dict[str, tuple[Any, Any]]:
    """``name: (g, g')`` for the functions of the path language."""
    return {
        "sin": (mp.sin, mp.cos),
        "cos": (mp.cos, mp.sin),
        "tan": (mp.tan, lambda u: 1 + mp.tan(u) ** 2),
        "asin": (mp.asin, lambda u: 1 / mp.sqrt(1 - u * u)),
        "acos": (mp.acos, lambda u: 1 / mp.sqrt(1 - u * u)),
        "atan": (mp.atan, lambda u: 1 / (1 + u * u)),
        "sinh": (mp.sinh, mp.cosh),
        "cosh": (mp.cosh, mp.sinh),
        "tanh": (mp.tanh, lambda u: 1 - mp.tanh(u) ** 2),
        "exp": (mp.exp, mp.exp),
        "log": (mp.log, lambda u: 1 / u),
        "Abs": (abs, lambda u: 1),
    }


def _number(expr: sp.Expr, mp: Any) -> Any:
    if expr.is_Rational:
        return mp.mpf(int(expr.p)) / int(expr.q)
    if expr is sp.pi:
        return +mp.pi
    if expr is sp.E:
        return +mp.e
    return mp.mpf(str(sp.Float(expr, 30)))


def _walk(expr: sp.Expr, memo: dict, mp: Any) -> tuple[Any, Any]:
    """``(value, size)`` of ``expr``, memoised on sub-expressions (a derivative repeats its factors many times)."""
    hit = memo.get(expr)
    if hit is not None:
        return hit
    out = _node(expr, memo, mp)
    memo[expr] = out
    return out


def _node(expr: sp.Expr, memo: dict, mp: Any) -> tuple[Any, Any]:
    if expr.is_Number or expr.is_NumberSymbol:
        v = _number(expr, mp)
        return v, abs(v)
    if expr.is_Add or expr.is_Mul:
        parts = [_walk(a, memo, mp) for a in expr.args]
        if expr.is_Add:
            return mp.fsum(p[0] for p in parts), mp.fsum(p[1] for p in parts)
        return mp.fprod(p[0] for p in parts), mp.fprod(p[1] for p in parts)
    if expr.is_Pow and expr.exp.is_Integer and expr.exp > 0:
        v, m = _walk(expr.base, memo, mp)
        n = int(expr.exp)
        return v**n, m**n
    # a function g of one argument u: its own magnitude plus what the argument's rounding moves it by
    name = type(expr).__name__
    table = _slopes(mp)
    if expr.is_Pow and expr.exp.is_Number:
        e = _number(expr.exp, mp)
        fn, slope, arg = (lambda u: u**e), (lambda u: e * u ** (e - 1)), expr.base
    elif len(expr.args) == 1 and name in table:
        (fn, slope), arg = table[name], expr.args[0]
    else:
        subs = {k: sp.Float(mp.nstr(v[0], 30), 30) for k, v in memo.items() if isinstance(k, sp.Symbol)}
        z = complex(sp.N(expr.subs(subs), 30))
        real = mp.mpf(z.real) if abs(z.imag) <= 1e-12 * max(1.0, abs(z.real)) else mp.nan
        return real, abs(real)
    u, m = _walk(arg, memo, mp)
    try:
        value = fn(u)
        rate = slope(u) if m > 0 else 0
    except (ValueError, ZeroDivisionError, TypeError):
        return mp.nan, mp.nan
    if isinstance(value, mp.mpc) or isinstance(rate, mp.mpc):
        return mp.nan, mp.nan
    return value, abs(value) + abs(rate) * m


__all__ = ["value_and_size", "values_and_sizes"]
