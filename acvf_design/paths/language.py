"""The safe path language: user text to checked SymPy expressions, never through ``eval``.

A path such as ``"0.008*x**2"`` is parsed with :mod:`ast` and every node is checked against an
allow-list (numbers, the path's variables, ``+ - * / **``, unary minus, ``pi``, ``E`` and a fixed
table of functions). The SymPy expression is built from the checked tree by this module; the text
itself is never handed to ``eval``, ``sympify``, ``parse_expr`` or ``lambdify``.

The text forms of a path are read here too: the ``implicit:``/``parametric:``/``explicit:`` prefix,
the ``X(t), Y(t); t in [A, B]`` form of a parametric curve, and a direction word (``ccw``/``cw``).
Error columns count from the start of the whole text the user typed.
"""

from __future__ import annotations

import ast
import math
import re
import warnings
from collections.abc import Callable, Mapping, Sequence

import numpy as np
import sympy as sp

from acvf_design import symbols as sym
from acvf_design.errors import ParameterError, PathSyntaxError

#: Longest path text accepted (characters).
MAX_TEXT_LENGTH = 1000
#: Deepest expression tree accepted.
MAX_DEPTH = 60
#: Largest number of tree nodes accepted.
MAX_NODES = 600
#: Largest magnitude of a constant sub-expression.
MAX_CONSTANT = 1e100
#: Largest magnitude of a constant exponent.
MAX_EXPONENT = 100
#: Largest total degree: exponents multiply through nesting (``(x**10)**10`` is 100) and add through
#: products and quotients, so that no nesting of allowed exponents builds a huge power.
MAX_DEGREE = 200

#: Names a path parameter may not take: the variables and inputs of the generated code, the language's
#: own names, and words of Python and C.
RESERVED_NAMES = frozenset(
    {"x", "y", "t", "chi", "v_g", "v_a", "w_prev", "w_star", "p", "out", "status", "north", "east", "wind_x", "wind_y"}
    | {"wind_n", "wind_e", "g", "e", "delta", "omega", "guard", "numpy", "math", "main", "inf", "nan", "INFINITY", "NAN"}
    | {"auto", "break", "case", "char", "const", "continue", "default", "do", "double", "else", "enum", "extern", "float"}
    | {"for", "goto", "if", "inline", "int", "long", "register", "restrict", "return", "short", "signed", "sizeof", "static"}
    | {"struct", "switch", "typedef", "union", "unsigned", "void", "volatile", "while", "and", "as", "assert", "async"}
    | {"await", "class", "def", "del", "elif", "except", "finally", "from", "global", "import", "in", "is", "lambda"}
    | {"nonlocal", "not", "or", "pass", "raise", "try", "with", "yield", "None", "True", "False"}
    | {"flags", "cross_wind", "crab_cos", "phi_raw", "wind_bad", "bank_limited", "bank_limit", "phi_c", "a_u", "course"}
    | {"inputs", "bad_in", "bad_out", "failed", "course_in", "chi_c", "chi_d", "chi_t", "chi_tilde"}
)
_PARAM_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,30}$")

#: The functions a path may use, with their SymPy and float implementations.
FUNCTIONS: dict[str, tuple[Callable[[sp.Expr], sp.Expr], Callable[[float], float]]] = {
    "sin": (sp.sin, math.sin),
    "cos": (sp.cos, math.cos),
    "tan": (sp.tan, math.tan),
    "asin": (sp.asin, math.asin),
    "acos": (sp.acos, math.acos),
    "atan": (sp.atan, math.atan),
    "sinh": (sp.sinh, math.sinh),
    "cosh": (sp.cosh, math.cosh),
    "tanh": (sp.tanh, math.tanh),
    "exp": (sp.exp, math.exp),
    "log": (sp.log, math.log),
    "sqrt": (sp.sqrt, math.sqrt),
    "abs": (sp.Abs, abs),
}

#: Named constants a path may use.
CONSTANTS: dict[str, tuple[sp.Expr, float]] = {"pi": (sp.pi, math.pi), "E": (sp.E, math.e)}

_BINARY = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}
#: Operators whose chains (``a + b - c + ...``, ``a * b / c``) are one level of nesting, not one per term.
_FAMILY = {ast.Add: "sum", ast.Sub: "sum", ast.Mult: "product", ast.Div: "product"}

_DESCRIBE = {
    ast.Attribute: "attribute access",
    ast.Lambda: "a lambda",
    ast.Subscript: "subscripting",
    ast.Compare: "a comparison",
    ast.BoolOp: "a boolean operator",
    ast.IfExp: "a conditional expression",
    ast.List: "a list",
    ast.Tuple: "a tuple",
    ast.Dict: "a dict",
    ast.Set: "a set",
    ast.ListComp: "a comprehension",
    ast.SetComp: "a comprehension",
    ast.DictComp: "a comprehension",
    ast.GeneratorExp: "a generator",
    ast.JoinedStr: "a string",
    ast.NamedExpr: "an assignment expression",
    ast.Starred: "unpacking",
    ast.Await: "await",
    ast.Yield: "yield",
    ast.YieldFrom: "yield",
}


def _snippet(text: str, node: ast.AST) -> str:
    segment = ast.get_source_segment(text, node) or ""
    return segment if len(segment) <= 30 else segment[:27] + "..."


class _Builder:
    """Walks a checked :mod:`ast` tree and builds the SymPy expression node by node.

    Each visit returns ``(expr, value, degree)`` where ``value`` is the float value of a constant
    sub-expression (``None`` where the sub-expression depends on a variable or a parameter), so that
    constant overflow, division by zero and huge exponents are caught before SymPy tries them, and
    ``degree`` bounds the total degree (see :data:`MAX_DEGREE`). ``depth`` counts true nesting: a
    chain of sums or of products is one level whatever its number of terms.
    """

    def __init__(self, text: str, variables: dict[str, sp.Symbol], offset: int) -> None:
        self.text = text
        self.variables = variables
        self.offset = offset
        self.nodes = 0

    def fail(self, node: ast.AST, message: str, hint: str = "") -> PathSyntaxError:
        column = getattr(node, "col_offset", 0) + 1 + self.offset
        tail = f"; {hint}" if hint else ""
        return PathSyntaxError(f"{message} at column {column}: {_snippet(self.text, node)!r}{tail}")

    def visit(self, node: ast.AST, depth: int) -> tuple[sp.Expr, float | None, float]:
        self.nodes += 1
        if depth > MAX_DEPTH:
            raise self.fail(node, f"expression nested deeper than {MAX_DEPTH} levels")
        if self.nodes > MAX_NODES:
            raise self.fail(node, f"expression has more than {MAX_NODES} parts")
        if isinstance(node, ast.Constant):
            return (*self.constant(node), 0.0)
        if isinstance(node, ast.Name):
            return self.name(node)
        if isinstance(node, ast.UnaryOp):
            return self.unary(node, depth)
        if isinstance(node, ast.BinOp):
            return self.binary(node, depth)
        if isinstance(node, ast.Call):
            return self.call(node, depth)
        what = _DESCRIBE.get(type(node), f"'{type(node).__name__}'")
        raise self.fail(node, f"{what} is not allowed in a path")

    def check_degree(self, node: ast.AST, degree: float) -> float:
        if degree > MAX_DEGREE:
            raise self.fail(node, f"total degree larger than {MAX_DEGREE} (exponents multiply through nesting and add through products)")
        return degree

    def constant(self, node: ast.Constant) -> tuple[sp.Expr, float]:
        value = node.value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            kind = "a string" if isinstance(value, (str, bytes)) else f"the literal {value!r}"
            raise self.fail(node, f"{kind} is not allowed in a path")
        if isinstance(value, int) and abs(value) > MAX_CONSTANT:  # before float(): a long literal overflows it
            raise self.fail(node, "number too large")
        if not math.isfinite(value) or abs(value) > MAX_CONSTANT:
            raise self.fail(node, "number too large")
        if isinstance(value, int):
            return sp.Integer(value), float(value)
        return sp.Float(value), value

    def name(self, node: ast.Name) -> tuple[sp.Expr, float | None, float]:
        if node.id in self.variables:
            return self.variables[node.id], None, 1.0
        if node.id in CONSTANTS:
            return (*CONSTANTS[node.id], 0.0)
        if node.id in FUNCTIONS:
            raise self.fail(node, f"function '{node.id}' used without an argument")
        allowed = ", ".join([*self.variables, *CONSTANTS])
        raise self.fail(node, f"unknown name '{node.id}'", f"allowed names: {allowed}")

    def unary(self, node: ast.UnaryOp, depth: int) -> tuple[sp.Expr, float | None, float]:
        if not isinstance(node.op, (ast.USub, ast.UAdd)):
            raise self.fail(node, f"operator '{type(node.op).__name__}' is not allowed")
        expr, value, degree = self.visit(node.operand, depth + 1)
        if isinstance(node.op, ast.UAdd):
            return expr, value, degree
        return -expr, (None if value is None else -value), degree

    def binary(self, node: ast.BinOp, depth: int) -> tuple[sp.Expr, float | None, float]:
        symbol = _BINARY.get(type(node.op))
        if symbol is None:
            raise self.fail(node, f"operator '{type(node.op).__name__}' is not allowed", "use + - * / **")
        family = _FAMILY.get(type(node.op))
        if family is None:
            return self.power(node, depth)
        # the left spine of one family (a + b - c + ...) iteratively: one level of nesting for the whole chain
        chain: list[ast.BinOp] = []
        head: ast.AST = node
        while isinstance(head, ast.BinOp) and _FAMILY.get(type(head.op)) == family:
            chain.append(head)
            head = head.left
            if len(chain) > 1:
                self.nodes += 1
                if self.nodes > MAX_NODES:
                    raise self.fail(node, f"expression has more than {MAX_NODES} parts")
        expr, value, degree = self.visit(head, depth + 1)
        for link in reversed(chain):
            op = _BINARY[type(link.op)]
            right, b, right_degree = self.visit(link.right, depth + 1)
            if op == "/" and b == 0:
                raise self.fail(link, "division by zero")
            folded = self.fold(link, op, value, b) if value is not None and b is not None else None
            if op == "+":
                expr = expr + right
            elif op == "-":
                expr = expr - right
            elif op == "*":
                expr = expr * right
            else:
                expr = expr / right
            degree = max(degree, right_degree) if family == "sum" else self.check_degree(link, degree + right_degree)
            value = folded
        return expr, value, degree

    def power(self, node: ast.BinOp, depth: int) -> tuple[sp.Expr, float | None, float]:
        left, a, base_degree = self.visit(node.left, depth + 1)
        right, b, exp_degree = self.visit(node.right, depth + 1)
        if b is not None and abs(b) > MAX_EXPONENT:
            raise self.fail(node, f"exponent larger than {MAX_EXPONENT}")
        value = self.fold(node, "**", a, b) if a is not None and b is not None else None
        if b is not None:
            degree = base_degree * abs(b)
        else:  # a variable exponent: at least as hard as exp() of it
            degree = max(1.0, base_degree + exp_degree)
        return left**right, value, self.check_degree(node, degree)

    def fold(self, node: ast.AST, symbol: str, a: float, b: float) -> float:
        try:
            if symbol == "**":
                if a < 0 and not float(b).is_integer():
                    raise ValueError
                value = math.pow(a, b)
            else:
                value = {"+": a + b, "-": a - b, "*": a * b, "/": a / b}[symbol]
        except (OverflowError, ZeroDivisionError, ValueError):
            raise self.fail(node, "constant is undefined or too large") from None
        if not math.isfinite(value) or abs(value) > MAX_CONSTANT:
            raise self.fail(node, "constant is too large")
        return value

    def call(self, node: ast.Call, depth: int) -> tuple[sp.Expr, float | None, float]:
        if not isinstance(node.func, ast.Name):
            what = _DESCRIBE.get(type(node.func), "calling an expression")
            raise self.fail(node.func, f"{what} is not allowed in a path")
        name = node.func.id
        if name not in FUNCTIONS:
            allowed = ", ".join(FUNCTIONS)
            raise self.fail(node.func, f"unknown function '{name}'", f"allowed functions: {allowed}")
        if node.keywords or len(node.args) != 1:
            raise self.fail(node, f"function '{name}' takes exactly one argument")
        arg, value, degree = self.visit(node.args[0], depth + 1)
        sym_fn, float_fn = FUNCTIONS[name]
        if value is not None:
            try:
                value = float_fn(value)
            except (OverflowError, ValueError):
                raise self.fail(node, f"'{name}' is undefined or too large at this constant") from None
            if not math.isfinite(value) or abs(value) > MAX_CONSTANT:
                raise self.fail(node, f"'{name}' of this constant is too large")
        return sym_fn(arg), value, (0.0 if value is not None else max(1.0, degree))


def check_path_parameters(parameters: Mapping[str, float] | None) -> dict[str, float]:
    """Path-family parameters ``{name: default}`` checked: identifiers, not reserved, finite defaults.

    Parameters
    ----------
    parameters
        ``{name: default}`` (``None``: no parameters).

    Returns
    -------
    dict of str to float
        The same names, with the defaults as floats.

    Raises
    ------
    ParameterError
        For a name that is not an identifier, clashes with a variable, function, constant or a word of
        Python or C, or a default that is not a finite number.

    Examples
    --------
    >>> check_path_parameters({"A": 10, "w": "0.05"})
    {'A': 10.0, 'w': 0.05}
    >>> check_path_parameters({"x": 1})
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: path parameter name 'x' is reserved; choose another
    """
    out: dict[str, float] = {}
    for name, value in (parameters or {}).items():
        if not isinstance(name, str) or not _PARAM_NAME.match(name):
            raise ParameterError(f"path parameter name {name!r} must be a letter then letters, digits or '_' (at most 31)")
        if name in RESERVED_NAMES or name in FUNCTIONS or name in CONSTANTS or name.startswith(("tmp", "acvf", "_", "g_")):
            raise ParameterError(f"path parameter name {name!r} is reserved; choose another")
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"path parameter {name} must be a number, got {value!r}") from None
        if not math.isfinite(number):
            raise ParameterError(f"path parameter {name} must be finite, got {value!r}")
        out[name] = number
    return out


def parameter_symbol(name: str) -> sp.Symbol:
    """The SymPy symbol of path parameter ``name`` (real; the same as the law program's ``Param`` symbol)."""
    return sp.Symbol(name, real=True)


def parse_expression(
    text: str, variables: Sequence[str] = ("x",), *, what: str = "path", parameters: Mapping[str, float] | None = None
) -> sp.Expr:
    """Parse ``text`` into a SymPy expression over ``variables`` using the safe allow-list.

    Parameters
    ----------
    text
        The user's expression, e.g. ``"0.008*x**2"``.
    variables
        Names the expression may use (from ``x``, ``y``, ``t``).
    what
        Word used in error messages ("path", "phi", ...).
    parameters
        Path-family parameters ``{name: default}`` the expression may name besides ``variables``
        (checked by :func:`check_path_parameters`); only these names are admitted.

    Returns
    -------
    sympy.Expr
        The expression, in the real symbols of :mod:`acvf_design.symbols` (and real parameter symbols).

    Raises
    ------
    PathSyntaxError
        For anything outside the language, naming the offending token and its 1-based column.
    ParameterError
        For a path parameter :func:`check_path_parameters` refuses.

    Examples
    --------
    >>> parse_expression("0.008*x**2")
    0.008*x**2
    >>> parse_expression("A*sin(w*x)", parameters={"A": 10, "w": 0.05})
    A*sin(w*x)
    >>> parse_expression("x + y")
    Traceback (most recent call last):
    ...
    acvf_design.errors.PathSyntaxError: unknown name 'y' at column 5: 'y'; allowed names: x, pi, E
    """
    if not isinstance(text, str):
        raise PathSyntaxError(f"{what} must be text, not {type(text).__name__}")
    if len(text) > MAX_TEXT_LENGTH:
        raise PathSyntaxError(f"{what} text is {len(text)} characters long; the limit is {MAX_TEXT_LENGTH}")
    for column, char in enumerate(text, start=1):
        if not (char.isascii() and (char.isprintable() or char == " ")):
            raise PathSyntaxError(f"character {char!r} at column {column} is not allowed in a {what}")
    stripped = text.lstrip()
    offset = len(text) - len(stripped)
    stripped = stripped.rstrip()
    if not stripped:
        raise PathSyntaxError(f"empty {what} expression")
    try:
        with warnings.catch_warnings():
            # "1if x else 2" and '"\ "' only warn (SyntaxWarning, DeprecationWarning) and would print a second
            # line on stderr: any warning from the parser refuses the text instead.
            warnings.simplefilter("error")
            tree = ast.parse(stripped, mode="eval")
    except SyntaxError as exc:
        column = (exc.offset or 1) + offset
        reason = (exc.msg or "invalid syntax").split("\n")[0]
        raise PathSyntaxError(f"syntax error in {what} at column {column}: {reason}") from None
    except (ValueError, RecursionError, MemoryError) as exc:
        raise PathSyntaxError(f"{what} cannot be parsed: {type(exc).__name__}") from None
    symbol_table = {"x": sym.x, "y": sym.y, "t": sym.t}
    names = {name: symbol_table[name] for name in variables}
    names.update({name: parameter_symbol(name) for name in check_path_parameters(parameters)})
    builder = _Builder(stripped, names, offset)
    expr, _, _ = builder.visit(tree.body, depth=0)
    if expr.has(sp.zoo, sp.nan, sp.oo, -sp.oo, sp.I):
        raise PathSyntaxError(f"{what} is not a finite real expression: {expr}")
    return expr


class _RealAbs(sp.Function):
    """``|u|`` for a real ``u``: d|u|/du = sign(u), whatever SymPy can prove about ``u``."""

    def fdiff(self, argindex: int = 1) -> sp.Expr:
        return _RealSign(self.args[0])


class _RealSign(sp.Function):
    """``sign(u)`` for a real ``u``, with derivative 0 (its value away from the jump)."""

    def fdiff(self, argindex: int = 1) -> sp.Expr:
        return sp.Integer(0)


def real_derivative(expr: sp.Expr, var: sp.Symbol) -> sp.Expr:
    """d expr / d var of a real-valued expression, with the delta of ``d|u|²/du²`` taken as 0.

    A path is real where it is defined, so ``abs`` and ``sign`` are differentiated as functions of a
    real argument (``|u|' = sign(u) u'``, ``sign' = 0``); SymPy's own rule would bring in ``re``,
    ``im`` and ``DiracDelta`` whenever it cannot prove ``u`` real (``abs(log(x))``), which no
    backend can print.

    Parameters
    ----------
    expr
        A real-valued SymPy expression.
    var
        The symbol to differentiate with respect to.

    Returns
    -------
    sympy.Expr
        The derivative.

    Examples
    --------
    >>> import sympy as sp
    >>> from acvf_design import symbols as sym
    >>> real_derivative(sp.Abs(sp.log(sym.x)), sym.x)
    sign(log(x))/x
    """
    real = expr.replace(sp.Abs, _RealAbs).replace(sp.sign, _RealSign)
    derivative = sp.diff(real, var).replace(_RealAbs, sp.Abs).replace(_RealSign, sp.sign)
    return derivative.replace(sp.DiracDelta, lambda *args: sp.Integer(0))


IMPLICIT_PREFIX = "implicit:"
PARAMETRIC_PREFIX = "parametric:"
EXPLICIT_PREFIX = "explicit:"

DIRECTIONS = {"ccw": 1, "cw": -1}


# ---------------------------------------------------------------------------------------------------------
# direction


def parse_direction(direction: str | int | None) -> str | int | None:
    """``"ccw"``/``"cw"`` (any case), ``+1``/``-1`` (the sign s or d itself) or ``None`` (the default).

    Parameters
    ----------
    direction
        A direction word (``"ccw"``, ``"cw"``, ``"+1"``, ``"-1"``; any case, spaces ignored), the sign
        ``+1``/``-1`` or ``None``.

    Returns
    -------
    str, int or None
        ``"ccw"`` or ``"cw"`` (lower case), ``+1`` or ``-1``, or ``None``.

    Raises
    ------
    ParameterError
        For anything else.

    Examples
    --------
    >>> parse_direction(" CW "), parse_direction(-1), parse_direction(None)
    ('cw', -1, None)
    """
    if direction is None:
        return None
    if isinstance(direction, str):
        word = direction.strip().lower()
        if word in DIRECTIONS:
            return word
        if word in ("+1", "1", "-1"):
            return int(word)
        raise ParameterError(f"direction must be 'ccw' or 'cw', got {direction!r}")
    if isinstance(direction, (int, np.integer)) and not isinstance(direction, bool) and int(direction) in (1, -1):
        return int(direction)
    raise ParameterError(f"direction must be 'ccw', 'cw', +1 or -1, got {direction!r}")


# ---------------------------------------------------------------------------------------------------------
# text


def split_kind(text: str) -> tuple[str, str]:
    """``(kind, body)`` of path text; ``body`` is the text with the ``kind:`` prefix blanked by spaces.

    Blanking (rather than cutting) keeps every column of an error message counted from the start
    of the text the user typed.

    Parameters
    ----------
    text
        Path text, with or without an ``implicit:``, ``parametric:`` or ``explicit:`` prefix (any case).

    Returns
    -------
    tuple of (str, str)
        ``"implicit"``, ``"parametric"`` or ``"explicit"`` (text without a prefix), and the body.

    Raises
    ------
    PathSyntaxError
        If ``text`` is not a string.

    Examples
    --------
    >>> split_kind("implicit: x**2 + y**2 - 1")
    ('implicit', '          x**2 + y**2 - 1')
    >>> split_kind("0.008*x**2")
    ('explicit', '0.008*x**2')
    """
    if not isinstance(text, str):
        raise PathSyntaxError(f"path must be text, not {type(text).__name__}")
    stripped = text.lstrip()
    lead = len(text) - len(stripped)
    for kind, prefix in (("implicit", IMPLICIT_PREFIX), ("parametric", PARAMETRIC_PREFIX), ("explicit", EXPLICIT_PREFIX)):
        if stripped[: len(prefix)].lower() == prefix:
            return kind, " " * (lead + len(prefix)) + stripped[len(prefix) :]
    return "explicit", text


def _blank_except(text: str, start: int, stop: int) -> str:
    """``text`` with every character outside ``[start, stop)`` replaced by a space."""
    return " " * start + text[start:stop] + " " * (len(text) - stop)


def _split_top(text: str, sep: str, start: int, stop: int) -> list[tuple[int, int]]:
    """Spans of ``text[start:stop]`` between top-level (bracket depth 0) separators ``sep``."""
    spans: list[tuple[int, int]] = []
    depth = 0
    begin = start
    for i in range(start, stop):
        char = text[i]
        if char in "([":
            depth += 1
        elif char in ")]":
            depth -= 1
        elif char == sep and depth == 0:
            spans.append((begin, i))
            begin = i + 1
    spans.append((begin, stop))
    return spans


_DOMAIN = re.compile(r"^\s*t\s+in\s*\[(?P<inner>.*)\]\s*$", re.DOTALL)

PARAMETRIC_FORM = "parametric: X(t), Y(t); t in [A, B]"


def parse_parametric_text(body: str) -> tuple[sp.Expr, sp.Expr, float, float]:
    """``(X, Y, a, b)`` from the body of ``parametric: X(t), Y(t); t in [a, b]``.

    Parameters
    ----------
    body
        The text after the prefix (as :func:`split_kind` returns it, blanked prefix included).

    Returns
    -------
    tuple
        ``X`` and ``Y`` (SymPy expressions in ``t``) and the domain's bounds ``a < b`` (floats).

    Raises
    ------
    PathSyntaxError
        If the text does not have that form, an expression is outside the language, or the domain
        is not a finite interval with ``a < b``.

    Examples
    --------
    >>> parse_parametric_text("80*cos(t), 40*sin(t); t in [0, 2*pi]")
    (80*cos(t), 40*sin(t), 0.0, 6.283185307179586)
    """
    parts = _split_top(body, ";", 0, len(body))
    if len(parts) != 2:
        raise PathSyntaxError(f"a parametric path is written '{PARAMETRIC_FORM}' (one ';' before the domain)")
    (c0, c1), (d0, d1) = parts
    coords = _split_top(body, ",", c0, c1)
    if len(coords) != 2:
        raise PathSyntaxError(f"a parametric path needs two coordinates X(t), Y(t) separated by ',': '{PARAMETRIC_FORM}'")
    X, Y = (parse_expression(_blank_except(body, a, b), ("t",), what="parametric coordinate") for a, b in coords)
    if not (X.has(sym.t) or Y.has(sym.t)):
        raise PathSyntaxError("a parametric path must depend on t")
    match = _DOMAIN.match(body[d0:d1])
    if match is None:
        raise PathSyntaxError(f"the domain of a parametric path is written 't in [A, B]', got {body[d0:d1].strip()!r}")
    i0 = d0 + match.start("inner")
    bounds = _split_top(body, ",", i0, d0 + match.end("inner"))
    if len(bounds) != 2:
        raise PathSyntaxError("the domain 't in [A, B]' needs two bounds separated by ','")
    values = []
    for a, b in bounds:
        expr = parse_expression(_blank_except(body, a, b), (), what="domain bound")
        value = float(sp.N(expr))
        if not math.isfinite(value):
            raise PathSyntaxError(f"domain bound {body[a:b].strip()!r} is not finite")
        values.append(value)
    lo, hi = values
    if not hi > lo:
        raise PathSyntaxError(f"the domain [A, B] needs A < B, got [{lo:g}, {hi:g}]")
    return X, Y, lo, hi


__all__ = [
    "FUNCTIONS",
    "IMPLICIT_PREFIX",
    "MAX_DEGREE",
    "MAX_DEPTH",
    "MAX_TEXT_LENGTH",
    "PARAMETRIC_PREFIX",
    "check_path_parameters",
    "parse_direction",
    "parse_expression",
    "parse_parametric_text",
    "real_derivative",
    "split_kind",
]
