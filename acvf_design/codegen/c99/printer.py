"""The C99 printer: exact floats, numeric constants (C99 has no ``M_PI``), small integer powers as products."""

from __future__ import annotations

import math

import sympy as sp
from sympy.printing.c import C99CodePrinter

from acvf_design.codegen.common import float_literal


class C99Printer(C99CodePrinter):
    """C99 printer with exact floats, numeric constants and small integer powers as products."""

    #: No ``M_PI``/``M_LN2``/``M_SQRT2``...: they are POSIX, not C99 (``-std=c99`` rejects them).
    math_macros: dict = {}

    def _print_Float(self, expr: sp.Float) -> str:
        return float_literal(float(expr))

    def _print_Pi(self, expr: sp.Expr) -> str:
        return repr(math.pi)

    def _print_Exp1(self, expr: sp.Expr) -> str:
        return repr(math.e)

    def _print_Rational(self, expr: sp.Rational) -> str:
        return f"({float(expr.p)!r}/{float(expr.q)!r})"

    def _print_Integer(self, expr: sp.Integer) -> str:
        return repr(float(expr)) if abs(int(expr)) < 2**53 else super()._print_Integer(expr)

    def _print_Pow(self, expr: sp.Pow) -> str:
        base, exponent = expr.args
        if exponent.is_Integer and 2 <= int(exponent) <= 4:
            factor = f"({self._print(base)})"
            return "(" + "*".join([factor] * int(exponent)) + ")"
        if exponent == -1:
            return f"(1.0/({self._print(base)}))"
        return super()._print_Pow(expr)

    def _print_Piecewise(self, expr: sp.Piecewise) -> str:
        *pairs, (last, last_cond) = expr.args
        if last_cond != sp.true:
            raise ValueError("Piecewise needs a final (expr, True) branch for code generation")
        text = self._print(last)
        for value, cond in reversed(pairs):
            text = f"(({self._print(cond)}) ? ({self._print(value)}) : ({text}))"
        return text
