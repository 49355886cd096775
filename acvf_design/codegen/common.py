"""What every backend shares: the common-subexpression pass and exact float literals.

Floats are printed with ``repr`` so every constant round-trips exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import sympy as sp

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


def float_literal(value: float) -> str:
    """``repr`` of a finite float (raises ValueError on NaN/inf, which generated code must not contain)."""
    text = repr(float(value))
    if not math.isfinite(float(value)):
        raise ValueError(f"non-finite constant {text} in generated code")
    return text
