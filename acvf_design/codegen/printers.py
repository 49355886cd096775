"""Code printers for the generated backends, and the common-subexpression pass they share.

Floats are printed with ``repr`` so every constant round-trips exactly; ``pi`` and ``e`` are printed
as numbers (C99 has no ``M_PI``); ``Min``/``Max``/``Piecewise`` become element-wise NumPy calls.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.pycode import PythonCodePrinter

from acvf_design.program import Program

#: Prefix of the temporaries introduced by common-subexpression elimination.
TEMP_PREFIX = "tmp"


@dataclass(frozen=True)
class Line:
    """One assignment of generated code: ``name = expr``; ``output`` marks the program's named steps."""

    name: str
    expr: sp.Expr
    output: bool


def straight_line(program: Program) -> list[Line]:
    """The program's steps with common subexpressions pulled out as numbered temporaries.

    Each step is eliminated on its own, with one running counter, so the result is deterministic
    and every temporary is assigned before its first use.
    """
    lines: list[Line] = []
    counter = 0
    for symbol, expr in program.steps:
        names = sp.numbered_symbols(TEMP_PREFIX, start=counter, real=True)
        replacements, (reduced,) = sp.cse([expr], symbols=names, optimizations=None, order="canonical")
        for temp, sub in replacements:
            lines.append(Line(temp.name, sub, False))
        counter += len(replacements)
        lines.append(Line(symbol.name, reduced, True))
    return lines


def _float_literal(value: float) -> str:
    text = repr(float(value))
    if not math.isfinite(float(value)):
        raise ValueError(f"non-finite constant {text} in generated code")
    return text


class PythonNumpyPrinter(NumPyPrinter):
    """NumPy printer with exact floats and element-wise ``Min``/``Max``/``Piecewise``."""

    def _print_Float(self, expr: sp.Float) -> str:
        return _float_literal(float(expr))

    def _print_Min(self, expr: sp.Min) -> str:
        return self._nest("numpy.minimum", expr.args)

    def _print_Max(self, expr: sp.Max) -> str:
        return self._nest("numpy.maximum", expr.args)

    def _nest(self, fn: str, args: tuple[sp.Expr, ...]) -> str:
        text = self._print(args[-1])
        for arg in reversed(args[:-1]):
            text = f"{fn}({self._print(arg)}, {text})"
        return text

    def _print_Piecewise(self, expr: sp.Piecewise) -> str:
        *pairs, (last, last_cond) = expr.args
        if last_cond != sp.true:
            raise ValueError("Piecewise needs a final (expr, True) branch for code generation")
        text = self._print(last)
        for value, cond in reversed(pairs):
            text = f"numpy.where({self._print(cond)}, {self._print(value)}, {text})"
        return text

    def _print_sign(self, expr: sp.sign) -> str:
        return f"numpy.sign({self._print(expr.args[0])})"

    def _print_Abs(self, expr: sp.Abs) -> str:
        return f"numpy.abs({self._print(expr.args[0])})"


class PythonMathPrinter(PythonCodePrinter):
    """Scalar Python printer on :mod:`math` with exact floats (``min``/``max``/conditional expressions)."""

    def _print_Float(self, expr: sp.Float) -> str:
        return _float_literal(float(expr))

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        # ``(-1.0)**1.5`` is a complex number in Python; ``math.pow`` raises ValueError like every other
        # math domain error, so only integer and ±1/2 exponents keep the operator form.
        base, exponent = expr.args
        if exponent.is_Integer or exponent in (sp.S.Half, -sp.S.Half):
            return super()._print_Pow(expr, rational=rational)
        return f"math.pow({self._print(base)}, {self._print(exponent)})"


class C99Printer(C99CodePrinter):
    """C99 printer with exact floats, numeric constants and small integer powers as products."""

    #: No ``M_PI``/``M_LN2``/``M_SQRT2``...: they are POSIX, not C99 (``-std=c99`` rejects them).
    math_macros: dict = {}

    def _print_Float(self, expr: sp.Float) -> str:
        return _float_literal(float(expr))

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
