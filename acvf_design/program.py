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

    Examples
    --------
    >>> k = Param("k", 0.12, "vector-field gain, 1/m", "paper §IV")
    >>> k.symbol, k.symbol.is_positive
    (k, True)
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
        """``value`` as a float, checked against :attr:`constraint`.

        Parameters
        ----------
        value
            The value asked for.

        Returns
        -------
        float
            The value.

        Raises
        ------
        ParameterError
            For a value that is not a finite number or breaks the constraint.

        Examples
        --------
        >>> Param("k", 0.12, "gain", "example").check(-1)
        Traceback (most recent call last):
        ...
        acvf_design.errors.ParameterError: k must be positive, got -1
        """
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

    Raises
    ------
    ValueError
        If a step uses a name before it is assigned, or an output is not assigned.

    Examples
    --------
    >>> import sympy as sp
    >>> x, d, s = sp.symbols("x d s", real=True)
    >>> k = Param("k", 0.5, "gain, 1/m", "example")
    >>> program = Program("acvf_example", (x,), (k,), ((d, k.symbol * x), (s, d + 1)), ("d", "s"))
    >>> program.param_names, program.outputs
    (('k',), ('d', 's'))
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
        """The default value of every parameter.

        Returns
        -------
        dict
            ``{name: default}``.

        Examples
        --------
        >>> import sympy as sp
        >>> x, d, s = sp.symbols("x d s", real=True)
        >>> k = Param("k", 0.5, "gain, 1/m", "example")
        >>> program = Program("acvf_example", (x,), (k,), ((d, k.symbol * x), (s, d + 1)), ("d", "s"))
        >>> program.defaults()
        {'k': 0.5}
        """
        return {p.name: p.default for p in self.params}

    def resolve(self, values: Mapping[str, float] | None = None) -> dict[str, float]:
        """The parameters' values: the defaults overridden by ``values``, each checked.

        Parameters
        ----------
        values
            Values by name (``None``: the defaults).

        Returns
        -------
        dict
            ``{name: value}`` for every parameter.

        Raises
        ------
        ParameterError
            For an unknown name or a value :meth:`Param.check` refuses.

        Examples
        --------
        >>> import sympy as sp
        >>> x, d, s = sp.symbols("x d s", real=True)
        >>> k = Param("k", 0.5, "gain, 1/m", "example")
        >>> program = Program("acvf_example", (x,), (k,), ((d, k.symbol * x), (s, d + 1)), ("d", "s"))
        >>> program.resolve({"k": 2})
        {'k': 2.0}
        """
        values = dict(values or {})
        unknown = set(values) - set(self.param_names)
        if unknown:
            raise ParameterError(f"unknown parameter(s) {', '.join(sorted(unknown))}; this law takes {', '.join(self.param_names)}")
        return {p.name: p.check(values.get(p.name, p.default)) for p in self.params}

    def expression(self, name: str) -> sp.Expr:
        """The output ``name`` with every earlier assignment substituted (inputs and parameters only).

        Parameters
        ----------
        name
            A step's name.

        Returns
        -------
        sympy.Expr
            The expression.

        Raises
        ------
        KeyError
            If no step has that name.

        Examples
        --------
        >>> import sympy as sp
        >>> x, d, s = sp.symbols("x d s", real=True)
        >>> k = Param("k", 0.5, "gain, 1/m", "example")
        >>> program = Program("acvf_example", (x,), (k,), ((d, k.symbol * x), (s, d + 1)), ("d", "s"))
        >>> program.expression("s")
        k*x + 1
        """
        env: dict[sp.Symbol, sp.Expr] = {}
        for symbol, expr in self.steps:
            env[symbol] = expr.xreplace(env)
            if symbol.name == name:
                return env[symbol]
        raise KeyError(name)

    def subset(self, outputs: Sequence[str], name: str | None = None) -> Program:
        """The same program returning only ``outputs`` (steps no output needs are dropped).

        Parameters
        ----------
        outputs
            The outputs to keep, in order.
        name
            The new program's name (default: the same).

        Returns
        -------
        Program
            The smaller program.

        Examples
        --------
        >>> import sympy as sp
        >>> x, d, s = sp.symbols("x d s", real=True)
        >>> k = Param("k", 0.5, "gain, 1/m", "example")
        >>> program = Program("acvf_example", (x,), (k,), ((d, k.symbol * x), (s, d + 1)), ("d", "s"))
        >>> [symbol.name for symbol, _ in program.subset(["d"]).steps]
        ['d']
        """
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


__all__ = ["Param", "Program"]
