"""The Python printers: NumPy (element-wise ``Min``/``Max``/``Piecewise``) and scalar :mod:`math`, exact floats."""

from __future__ import annotations

import sympy as sp
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.pycode import PythonCodePrinter

from acvf_design.codegen.common import float_literal


class PythonNumpyPrinter(NumPyPrinter):
    """NumPy printer with exact floats and element-wise ``Min``/``Max``/``Piecewise``."""

    def _print_Float(self, expr: sp.Float) -> str:
        return float_literal(float(expr))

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
        return float_literal(float(expr))

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        # ``(-1.0)**1.5`` is a complex number in Python; ``math.pow`` raises ValueError like every other
        # math domain error, so only integer and ±1/2 exponents keep the operator form.
        base, exponent = expr.args
        if exponent.is_Integer or exponent in (sp.S.Half, -sp.S.Half):
            return super()._print_Pow(expr, rational=rational)
        return f"math.pow({self._print(base)}, {self._print(exponent)})"
