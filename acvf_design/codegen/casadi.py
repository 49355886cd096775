"""The CasADi backend: the program as a ``casadi.Function`` built from the symbolic tree (no text)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import sympy as sp
from sympy.codegen.cfunctions import expm1, log1p

from acvf_design.program import Program


def _casadi() -> Any:
    import casadi

    return casadi


def _unary(ca: Any) -> dict[type, Any]:
    return {
        sp.sin: ca.sin,
        sp.cos: ca.cos,
        sp.tan: ca.tan,
        sp.asin: ca.asin,
        sp.acos: ca.acos,
        sp.atan: ca.atan,
        sp.sinh: ca.sinh,
        sp.cosh: ca.cosh,
        sp.tanh: ca.tanh,
        sp.exp: ca.exp,
        sp.log: ca.log,
        sp.Abs: ca.fabs,
        sp.sign: ca.sign,
        sp.floor: ca.floor,
        expm1: ca.expm1,
        log1p: ca.log1p,
    }


def to_casadi(expr: sp.Expr, env: Mapping[sp.Symbol, Any], memo: dict[sp.Expr, Any] | None = None) -> Any:
    """A SymPy expression in CasADi (SX or MX), built node by node from the tree.

    Parameters
    ----------
    expr
        The expression (the functions and relations of the path language and the laws).
    env
        The CasADi value of each free symbol.
    memo
        Values of sub-expressions already converted, shared between calls (a program's steps).

    Returns
    -------
    casadi.SX or casadi.MX or float
        The expression's value.

    Raises
    ------
    NotImplementedError
        For a function with no CasADi form.

    Examples
    --------
    >>> import casadi
    >>> import sympy as sp
    >>> x = sp.Symbol("x", real=True)
    >>> to_casadi(sp.sin(x) + 1, {x: casadi.SX.sym("x")})
    SX((1+sin(x)))
    """
    ca = _casadi()
    memo = {} if memo is None else memo
    unary = _unary(ca)

    def walk(node: sp.Expr) -> Any:
        if node in memo:
            return memo[node]
        if node.is_Symbol:
            result = env[node]
        elif node is sp.pi:
            result = math.pi
        elif node is sp.E:
            result = math.e
        elif node.is_Number:
            result = float(node)
        elif node in (sp.true, sp.false):
            result = 1.0 if node == sp.true else 0.0
        elif node.is_Add:
            result = walk(node.args[0])
            for arg in node.args[1:]:
                result = result + walk(arg)
        elif node.is_Mul:
            result = walk(node.args[0])
            for arg in node.args[1:]:
                result = result * walk(arg)
        elif node.is_Pow:
            base, exponent = node.args
            if exponent == sp.Rational(1, 2):
                result = ca.sqrt(walk(base))
            elif exponent.is_Integer:
                result = walk(base) ** int(exponent)
            else:
                result = walk(base) ** walk(exponent)
        elif node.func in unary:
            result = unary[node.func](walk(node.args[0]))
        elif node.func == sp.atan2:
            result = ca.atan2(walk(node.args[0]), walk(node.args[1]))
        elif node.func in (sp.Min, sp.Max):
            fn = ca.fmin if node.func == sp.Min else ca.fmax
            result = walk(node.args[0])
            for arg in node.args[1:]:
                result = fn(result, walk(arg))
        elif isinstance(node, sp.Piecewise):
            *pairs, (last, _) = node.args
            result = walk(last)
            for value, cond in reversed(pairs):
                result = ca.if_else(walk(cond), walk(value), result)
        elif isinstance(node, sp.core.relational.Relational):
            lhs, rhs = walk(node.lhs), walk(node.rhs)
            ops = {"<": ca.lt, "<=": ca.le, ">": ca.gt, ">=": ca.ge, "==": ca.eq, "!=": ca.ne}
            result = ops[node.rel_op](lhs, rhs)
        elif isinstance(node, sp.And):
            result = walk(node.args[0])
            for arg in node.args[1:]:
                result = ca.logic_and(result, walk(arg))
        elif isinstance(node, sp.Or):
            result = walk(node.args[0])
            for arg in node.args[1:]:
                result = ca.logic_or(result, walk(arg))
        elif isinstance(node, sp.Not):
            result = ca.logic_not(walk(node.args[0]))
        else:
            raise NotImplementedError(f"no CasADi form for {node.func}")
        memo[node] = result
        return result

    return walk(expr)


def casadi_terms(program: Program, env: Mapping[str, Any]) -> dict[str, Any]:
    """The program's outputs evaluated on CasADi values (or floats).

    Parameters
    ----------
    program
        The program.
    env
        The value of every input and parameter, by name.

    Returns
    -------
    dict
        ``{output: value}``.

    Examples
    --------
    >>> import sympy as sp
    >>> from acvf_design.program import Program
    >>> x, d = sp.symbols("x d", real=True)
    >>> program = Program("acvf_double", (x,), (), ((d, 2 * x),), ("d",))
    >>> casadi_terms(program, {"x": 3.0})
    {'d': 6.0}
    """
    symbols: dict[sp.Symbol, Any] = {}
    for s in program.inputs:
        symbols[s] = env[s.name]
    for p in program.params:
        symbols[p.symbol] = env[p.name]
    memo: dict[sp.Expr, Any] = {}
    values: dict[str, Any] = {}
    for symbol, expr in program.steps:
        symbols[symbol] = to_casadi(expr, symbols, memo)
        values[symbol.name] = symbols[symbol]
    return {name: values[name] for name in program.outputs}


def casadi_function(program: Program) -> Any:
    """The program as ``casadi.Function(name, [inputs..., params...], [outputs...])`` on SX.

    Parameters
    ----------
    program
        The program.

    Returns
    -------
    casadi.Function
        Inputs and outputs named as in the program.

    Examples
    --------
    >>> import sympy as sp
    >>> from acvf_design.program import Program
    >>> x, d = sp.symbols("x d", real=True)
    >>> program = Program("acvf_double", (x,), (), ((d, 2 * x),), ("d",))
    >>> function = casadi_function(program)
    >>> function.name_in(), float(function(1.5))
    (['x'], 3.0)
    """
    ca = _casadi()
    names = [s.name for s in program.inputs] + list(program.param_names)
    env = {name: ca.SX.sym(name) for name in names}
    outputs = casadi_terms(program, env)
    return ca.Function(
        program.name,
        [env[name] for name in names],
        [outputs[name] for name in program.outputs],
        names,
        list(program.outputs),
    )


def casadi_command(flight: Program) -> Any:
    """A flight program as a ``casadi.Function`` with a ``status`` output.

    Parameters
    ----------
    flight
        A :func:`~acvf_design.codegen.flight.flight_program`.

    Returns
    -------
    casadi.Function
        Inputs: the flight inputs (frame, airspeed, wind, ``w_prev`` for curves) then the parameters;
        outputs: the flight outputs less ``flags``, then ``status`` (the bits of the C code; on a
        non-finite input or output the commands ``omega``, ``a_u``, ``phi_c`` are 0 and ``chi_c`` is the
        wrapped course input).

    Examples
    --------
    >>> from acvf_design.codegen.flight import FlightOptions, flight_program
    >>> from acvf_design.geometry import geometry
    >>> from acvf_design.laws import get_law
    >>> from acvf_design.paths import parse_path
    >>> guidance = get_law("proposed").program(geometry(parse_path("0.008*x**2")))
    >>> command = casadi_command(flight_program(guidance, FlightOptions()))
    >>> command.name_in()[:4], command.name_out()[-1]
    (['x', 'y', 'chi', 'v_g'], 'status')
    """
    ca = _casadi()
    names = [s.name for s in flight.inputs] + list(flight.param_names)
    env = {name: ca.SX.sym(name) for name in names}
    values = casadi_terms(flight, env)

    def finite(v: Any) -> Any:
        return ca.fabs(v) < ca.inf

    outputs = [name for name in flight.outputs if name != "flags"]
    ok_in = finite(env[flight.inputs[0].name])
    for s in flight.inputs[1:]:
        ok_in = ca.logic_and(ok_in, finite(env[s.name]))
    ok_out = finite(values["flags"])
    for name in outputs:
        ok_out = ca.logic_and(ok_out, finite(values[name]))
    bad = ca.logic_not(ca.logic_and(ok_in, ok_out))
    status = ca.if_else(bad, ca.if_else(ok_in, 0, 1) + ca.if_else(ok_out, 0, 2), values["flags"])
    course = env[flight.inputs[2].name]
    result = []
    for name in outputs:
        value = values[name]
        if name in ("omega", "a_u", "phi_c"):
            value = ca.if_else(bad, 0, value)
        elif name == "chi_c":
            value = ca.if_else(bad, ca.if_else(finite(course), ca.atan2(ca.sin(course), ca.cos(course)), 0), value)
        result.append(value)
    return ca.Function(flight.name, [env[n] for n in names], [*result, status], names, [*outputs, "status"])


__all__ = ["casadi_command", "casadi_function", "casadi_terms", "to_casadi"]
