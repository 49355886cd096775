"""The C99 printer: exact floats, numeric constants (C99 has no ``M_PI``), small integer powers as products.

``precision="float"`` prints ``float`` code: the ``f``-suffixed libm functions (``sinf``, ``atan2f``) and
literals (the shortest text that reads back as the same ``float``), so nothing is promoted to double.
"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp
from sympy.codegen.ast import float32, real
from sympy.printing.c import C99CodePrinter

from acvf_design.codegen.straight_line import float_literal


def c_literal(value: float, precision: str = "double") -> str:
    """``value`` as a C literal: ``repr`` for double; the shortest round-tripping ``float`` text with ``f`` for float.

    Parameters
    ----------
    value
        The number.
    precision
        ``"double"`` or ``"float"``, the C type the literal is read as.

    Returns
    -------
    str
        The literal (a ``float`` one always has a ``.``, an exponent or ``nan``/``inf``, and the ``f`` suffix).

    Raises
    ------
    ValueError
        For a finite ``value`` that overflows ``float``.

    Examples
    --------
    >>> c_literal(0.1), c_literal(0.1, "float"), c_literal(2, "float")
    ('0.1', '0.1f', '2.0f')
    """
    text = float_literal(value)
    if precision == "double":
        return text
    single = str(np.float32(float(value)))
    if not math.isfinite(float(np.float32(float(value)))):
        raise ValueError(f"constant {text} overflows float")
    if not any(c in single for c in ".en"):
        single += ".0"
    return single + "f"


class C99Printer(C99CodePrinter):
    """C99 printer with exact floats, numeric constants and small integer powers as products.

    Parameters
    ----------
    settings
        SymPy printer settings (see :class:`sympy.printing.c.C99CodePrinter`).
    precision
        ``"double"`` or ``"float"``: with ``"float"`` the ``real`` type is ``float``, so the libm calls are
        the ``f``-suffixed ones and the literals end in ``f``.

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x", real=True)
    >>> C99Printer().doprint(sp.sin(x) ** 2 + sp.pi * x + sp.Rational(1, 3))
    '3.141592653589793*x + ((sin(x))*(sin(x))) + (1.0/3.0)'
    >>> C99Printer(precision="float").doprint(sp.sin(x) ** 2 + sp.Rational(1, 3))
    '((sinf(x))*(sinf(x))) + (1.0f/3.0f)'
    """

    #: No ``M_PI``/``M_LN2``/``M_SQRT2``...: they are POSIX, not C99 (``-std=c99`` rejects them).
    math_macros: dict = {}

    def __init__(self, settings: dict | None = None, precision: str = "double") -> None:
        settings = dict(settings or {})
        if precision == "float":
            settings.setdefault("type_aliases", {real: float32})
        super().__init__(settings)
        self.precision = precision

    def lit(self, value: float) -> str:
        """A literal of this printer's precision."""
        return c_literal(value, self.precision)

    def _print_Float(self, expr: sp.Float) -> str:
        return self.lit(float(expr))

    def _print_Pi(self, expr: sp.Expr) -> str:
        return self.lit(math.pi)

    def _print_Exp1(self, expr: sp.Expr) -> str:
        return self.lit(math.e)

    def _print_Rational(self, expr: sp.Rational) -> str:
        return f"({self.lit(float(expr.p))}/{self.lit(float(expr.q))})"

    def _print_Integer(self, expr: sp.Integer) -> str:
        return self.lit(float(expr)) if abs(int(expr)) < 2**53 else super()._print_Integer(expr)

    def _print_sign(self, expr: sp.Expr) -> str:
        if self.precision == "double":
            return super()._print_sign(expr)
        arg = self._print(expr.args[0])
        return f"(({arg}) > 0.0f ? 1.0f : (({arg}) < 0.0f ? -1.0f : 0.0f))"

    def _print_Pow(self, expr: sp.Pow) -> str:
        base, exponent = expr.args
        if exponent.is_Integer and 2 <= int(exponent) <= 4:
            factor = f"({self._print(base)})"
            return "(" + "*".join([factor] * int(exponent)) + ")"
        if exponent == -1:
            return f"({self.lit(1.0)}/({self._print(base)}))"
        return super()._print_Pow(expr)

    def _print_Piecewise(self, expr: sp.Piecewise) -> str:
        *pairs, (last, last_cond) = expr.args
        if last_cond != sp.true:
            raise ValueError("Piecewise needs a final (expr, True) branch for code generation")
        text = self._print(last)
        for value, cond in reversed(pairs):
            text = f"(({self._print(cond)}) ? ({self._print(value)}) : ({text}))"
        return text


__all__ = ["C99Printer", "c_literal"]
