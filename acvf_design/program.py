"""A guidance law as a straight-line symbolic program: the one definition every backend is generated from.

A :class:`Program` is an ordered list of assignments ``name = expr`` where each expression uses the
inputs, the parameters and the names assigned before it. Laws build one; the NumPy, C and CasADi
backends print or evaluate it; nothing is typed twice.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import sympy as sp

from acvf_design.errors import ParameterError


@dataclass(frozen=True)
class Param:
    """A named constant of a law (a gain, a time constant, ...).

    Attributes
    ----------
    name
        Identifier used in generated code and on the command line.
    default
        The value used when none is given.
    description
        What it does, with its unit.
    source
        Where the default comes from (paper, flight stack, ...).
    constraint
        ``"positive"``, ``"nonnegative"`` or ``"real"``.
    """

    name: str
    default: float
    description: str
    source: str
    constraint: str = "positive"

    @property
    def symbol(self) -> sp.Symbol:
        """The SymPy symbol of this parameter."""
        if self.constraint == "positive":
            return sp.Symbol(self.name, positive=True)
        if self.constraint == "nonnegative":
            return sp.Symbol(self.name, nonnegative=True)
        return sp.Symbol(self.name, real=True)

    def check(self, value: float) -> float:
        """``value`` as a float, or a :class:`ParameterError` saying why it is not allowed."""
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"{self.name} must be a number, got {value!r}") from None
        if not math.isfinite(number):
            raise ParameterError(f"{self.name} must be finite, got {value!r}")
        if self.constraint == "positive" and number <= 0:
            raise ParameterError(f"{self.name} must be positive, got {number:g}")
        if self.constraint == "nonnegative" and number < 0:
            raise ParameterError(f"{self.name} must be non-negative, got {number:g}")
        return number


@dataclass(frozen=True)
class Program:
    """Ordered symbolic assignments from inputs and parameters to named outputs.

    Attributes
    ----------
    name
        Function name in generated code (``acvf_guidance``).
    inputs
        Positional inputs, in call order.
    params
        Keyword parameters of the law.
    steps
        ``(symbol, expression)`` assignments in evaluation order.
    outputs
        Names of the assigned symbols that are returned, in order.
    header
        Lines that describe the program (source expression, law, ...), printed into generated files.
    """

    name: str
    inputs: tuple[sp.Symbol, ...]
    params: tuple[Param, ...]
    steps: tuple[tuple[sp.Symbol, sp.Expr], ...]
    outputs: tuple[str, ...]
    header: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        known = {s.name for s in self.inputs} | {p.name for p in self.params}
        for symbol, expr in self.steps:
            unknown = {s.name for s in expr.free_symbols} - known
            if unknown:
                raise ValueError(f"step {symbol} uses {sorted(unknown)} before they are assigned")
            known.add(symbol.name)
        missing = set(self.outputs) - {s.name for s, _ in self.steps}
        if missing:
            raise ValueError(f"outputs {sorted(missing)} are not assigned")

    @property
    def param_names(self) -> tuple[str, ...]:
        """Names of the parameters, in order."""
        return tuple(p.name for p in self.params)

    def defaults(self) -> dict[str, float]:
        """The default value of every parameter."""
        return {p.name: p.default for p in self.params}

    def resolve(self, values: Mapping[str, float] | None = None) -> dict[str, float]:
        """Defaults overridden by ``values``, each checked; unknown names are an error."""
        values = dict(values or {})
        unknown = set(values) - set(self.param_names)
        if unknown:
            raise ParameterError(f"unknown parameter(s) {', '.join(sorted(unknown))}; this law takes {', '.join(self.param_names)}")
        return {p.name: p.check(values.get(p.name, p.default)) for p in self.params}

    def expression(self, name: str) -> sp.Expr:
        """The output ``name`` with every earlier assignment substituted (inputs and parameters only)."""
        env: dict[sp.Symbol, sp.Expr] = {}
        for symbol, expr in self.steps:
            env[symbol] = expr.xreplace(env)
            if symbol.name == name:
                return env[symbol]
        raise KeyError(name)

    def subset(self, outputs: Sequence[str], name: str | None = None) -> Program:
        """The same program returning only ``outputs`` (steps no output needs are dropped)."""
        needed = set(outputs)
        kept: list[tuple[sp.Symbol, sp.Expr]] = []
        for symbol, expr in reversed(self.steps):
            if symbol.name in needed:
                kept.append((symbol, expr))
                needed |= {s.name for s in expr.free_symbols}
        return Program(
            name=name or self.name,
            inputs=self.inputs,
            params=self.params,
            steps=tuple(reversed(kept)),
            outputs=tuple(outputs),
            header=self.header,
        )
