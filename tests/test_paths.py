"""The safe path language: what it accepts, what it refuses and how, and the domain errors of evaluation."""

from __future__ import annotations

import math
import time
import warnings

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from acvf_design import symbols as sym
from acvf_design.errors import AcvfError, PathDomainError, PathSyntaxError
from acvf_design.paths import ExplicitPath, parse_path
from acvf_design.paths.language import FUNCTIONS, MAX_DEPTH, MAX_TEXT_LENGTH, parse_expression

x = sym.x


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("0.008*x**2", sp.Float(0.008) * x**2),
        ("0.0005*x**3 - 0.05*x**2 + 0.5*x", sp.Float(0.0005) * x**3 - sp.Float(0.05) * x**2 + sp.Float(0.5) * x),
        ("10*sin(0.05*x)", 10 * sp.sin(sp.Float(0.05) * x)),
        ("-x + +x/2", -x / 2),
        ("pi*x + E", sp.pi * x + sp.E),
        ("  (x + 1) ** 2  ", (x + 1) ** 2),
        ("abs(x) + sqrt(x**2 + 1)", sp.Abs(x) + sp.sqrt(x**2 + 1)),
        ("exp(log(2))*x", 2 * x),
        ("1e-3*x", sp.Float(1e-3) * x),
    ],
)
def test_accepted_expressions(text: str, expected: sp.Expr) -> None:
    assert sp.simplify(parse_expression(text) - expected) == 0


@pytest.mark.parametrize("name", sorted(FUNCTIONS))
def test_every_allowed_function(name: str) -> None:
    expr = parse_expression(f"{name}(0.01*x + 0.5)")
    assert expr.free_symbols == {x}
    spec = parse_path(f"{name}(0.01*x + 0.5)")
    values = spec.evaluate(np.array([1.0, 2.0]))
    assert all(np.all(np.isfinite(v)) for v in values.values())


def test_derivatives_of_the_paper_paths() -> None:
    spec = parse_path("0.0005*x**3 - 0.05*x**2 + 0.5*x")
    assert sp.simplify(spec.df - (sp.Float(0.0015) * x**2 - sp.Float(0.1) * x + sp.Float(0.5))) == 0
    assert sp.simplify(spec.d2f - (sp.Float(0.003) * x - sp.Float(0.1))) == 0
    values = parse_path("10*sin(0.05*x)").evaluate(np.array([0.0, 10.0]))
    assert np.allclose(values["f"], [0.0, 10 * math.sin(0.5)])
    assert np.allclose(values["df"], [0.5, 0.5 * math.cos(0.5)])
    assert np.allclose(values["d2f"], [0.0, -0.025 * math.sin(0.5)])


@pytest.mark.parametrize("text", ["abs(x)", "abs(log(x))", "abs(asin(0.01*x))", "sqrt(abs(x))", "abs(sin(0.1*x))"])
def test_abs_derivatives_are_printable(text: str) -> None:
    """|u|' = sign(u) u' whatever SymPy can prove about u: no DiracDelta, re, im or Derivative left over."""
    spec = parse_path(text)
    for expr in (spec.df, spec.d2f):
        assert not expr.has(sp.DiracDelta, sp.re, sp.im, sp.Derivative, sp.I), expr
    assert parse_path("abs(log(x))").df.equals(sp.sign(sp.log(x)) / x)


def _syntax_error(text: str) -> str:
    with pytest.raises(PathSyntaxError) as info:
        parse_path(text)
    message = str(info.value)
    assert "\n" not in message
    return message


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        ("y + q", ["unknown name 'y'", "column 1"]),
        ("x + q", ["unknown name 'q'", "column 5"]),
        ("   x + q", ["unknown name 'q'", "column 8"]),
        ("0.008*x**2 + foo(x)", ["unknown function 'foo'", "column 14"]),
        ("__import__('os').system('ls')", ["attribute access", "column 1"]),
        ("x.real", ["attribute access"]),
        ("(lambda: 1)()", ["lambda"]),
        ("'abc'", ["a string"]),
        ("x + 'abc'", ["a string", "column 5"]),
        ("exec('1')", ["unknown function 'exec'"]),
        ("eval('x')", ["unknown function 'eval'"]),
        ("(x + 1", ["syntax error", "never closed"]),
        ("x + 1)", ["syntax error"]),
        ("", ["empty"]),
        ("   ", ["empty"]),
        ("x" + "+x" * (MAX_TEXT_LENGTH // 2), ["limit is 1000"]),
        ("x " * 10_000, ["limit is 1000"]),
        ("9**9**9", ["exponent larger than"]),
        ("x**1e9", ["exponent larger than"]),
        ("10**400", ["exponent larger than"]),
        ("9" * 400, ["number too large"]),
        ("1e999", ["number too large"]),
        ("99**99", ["too large"]),
        ("-" * 200 + "x", ["nested deeper than"]),
        ("sin(" * (MAX_DEPTH + 5) + "x" + ")" * (MAX_DEPTH + 5), ["nested deeper than"]),
        ("(" * 300 + "x" + ")" * 300, ["syntax error"]),
        ("x·2", ["character '·' at column 2"]),
        ("é*x", ["character 'é' at column 1"]),
        ("x\n+1", ["character '\\n' at column 2"]),
        ("x if x else 1", ["conditional expression"]),
        ("[x]", ["a list"]),
        ("x[0]", ["subscripting"]),
        ("x < 1", ["comparison"]),
        ("x and 1", ["boolean operator"]),
        ("(y := 1)", ["assignment expression"]),
        ("x % 2", ["operator 'Mod'"]),
        ("x // 2", ["operator 'FloorDiv'"]),
        ("~x", ["operator 'Invert'"]),
        ("sin(x, x)", ["exactly one argument"]),
        ("sin(x=1)", ["exactly one argument"]),
        ("sin", ["without an argument"]),
        ("sin(*x)", ["unpacking"]),
        ("f'{x}'", ["a string"]),
        ("1j*x", ["the literal 1j"]),
        ("True*x", ["the literal True"]),
        ("x/0", ["division by zero"]),
        ("x/(1 - 1)", ["division by zero"]),
        ("log(0)*x", ["undefined"]),
        ("sqrt(-1)*x", ["undefined"]),
        ("asin(2) + x", ["undefined"]),
        ("(-8)**(1/3) + x", ["undefined"]),
        ("tan(pi/2) + x", ["not a finite real expression"]),
        ("(-1)**x", ["slope"]),
        ("x; import os", ["syntax error", "column 2"]),
        ("1if x else 2", ["syntax error", "invalid decimal literal"]),  # only a SyntaxWarning to Python
        ('"\\ "', ["syntax error", "invalid escape sequence"]),  # only a DeprecationWarning to Python 3.11
        ("import os", ["syntax error"]),
    ],
)
def test_refused_with_a_one_line_message(text: str, fragments: list[str]) -> None:
    message = _syntax_error(text)
    for fragment in fragments:
        assert fragment in message, (fragment, message)


def test_refusal_is_fast_for_pathological_text() -> None:
    for text in ["9**9**9**9", "(" * 10_000, "x" * 20_000, "-" * 999 + "x", "2**2**2**2**2**2**2**2**2"]:
        start = time.perf_counter()
        with pytest.raises(AcvfError):
            parse_path(text)
        assert time.perf_counter() - start < 1.0, text
    start = time.perf_counter()
    assert parse_path("x**x**x**x**x**x").expr.free_symbols == {x}  # allowed, and quick
    assert time.perf_counter() - start < 1.0


@pytest.mark.parametrize(
    ("text", "where", "x_value"),
    [
        ("log(x)", -1.0, "x = -1"),
        ("log(x)", 0.0, "x = 0"),
        ("1/x", 0.0, "x = 0"),
        ("1/(x - 2)", 2.0, "x = 2"),
        ("sqrt(x)", -4.0, "x = -4"),
        ("x**1.5", -1.0, "x = -1"),
        ("asin(x)", 3.0, "x = 3"),
        ("exp(x)", 1000.0, "x = 1000"),
    ],
)
def test_domain_errors_name_x(text: str, where: float, x_value: str) -> None:
    spec = parse_path(text)
    with pytest.raises(PathDomainError) as info:
        spec.evaluate(np.array([0.5, where, 0.7]))
    assert x_value in str(info.value) and text in str(info.value)
    with pytest.raises(PathDomainError):
        spec.evaluate(where)


def test_domain_is_fine_where_defined() -> None:
    values = parse_path("log(x) + 1/x + sqrt(x)").evaluate(np.linspace(0.5, 4.0, 8))
    assert all(np.all(np.isfinite(v)) for v in values.values())


# --------------------------------------------------------------------------- fuzzing

TOKENS = [
    "x", "y", "q", "pi", "E", "0", "1", "2.5", "1e3", "1e308", "9" * 30, "-", "+", "*", "/", "**", "%", "(", ")", ",", ".",
    "sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "exp", "log", "sqrt", "abs",
    "__import__", "os", "system", "lambda", ":", "'s'", '"', "exec", "[", "]", "{", "}", "=", "==", "if", "else", " ", "\t", "é", "\\",
]  # fmt: skip


def _check_outcome(text: str) -> None:
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")  # a SyntaxWarning would be a second line on the command line's stderr
        try:
            expr = parse_expression(text)
        except PathSyntaxError as exc:
            assert "\n" not in str(exc)
            expr = None
    assert not caught, [str(w.message) for w in caught]
    if expr is not None:
        assert isinstance(expr, sp.Expr)
        assert expr.free_symbols <= {x}, expr
        assert not expr.has(sp.I, sp.zoo, sp.nan, sp.oo)
    assert time.perf_counter() - start < 2.0, text


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.text(alphabet=st.characters(codec="utf-8", max_codepoint=0x2FF), max_size=80))
def test_fuzz_random_text(text: str) -> None:
    _check_outcome(text)


@settings(max_examples=600, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.sampled_from(TOKENS), max_size=30))
def test_fuzz_token_sequences(tokens: list[str]) -> None:
    _check_outcome("".join(tokens))
    _check_outcome(" ".join(tokens))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.sampled_from(TOKENS[:35]), max_size=20))
def test_fuzz_parse_path(tokens: list[str]) -> None:
    """parse_path (which also differentiates) either gives a real explicit path or a PathSyntaxError."""
    try:
        spec = parse_path("".join(tokens))
    except PathSyntaxError:
        return
    assert isinstance(spec, ExplicitPath) and spec.expr.free_symbols <= {x}
    assert not spec.df.has(sp.I, sp.zoo, sp.nan)
