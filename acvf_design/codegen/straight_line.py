"""Straight-line code every backend prints: the program's steps after common-subexpression elimination, and exact float literals.

Floats are printed with ``repr`` so every constant round-trips exactly. The common-subexpression
pass is the slow part of printing any backend (seconds for a long law), so its result is kept per
process and on disk in ``cache_dir()/cse``, keyed by the program's steps, the package and SymPy
versions and this pass's own source; an entry is used only if its checksum and key match, and is
recomputed otherwise.
"""

from __future__ import annotations

import hashlib
import json
import math
import platform
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import sympy as sp

from acvf_design.codegen import expr_store
from acvf_design.fileio import cache_dir, read_checksummed, write_checksummed
from acvf_design.program import Program
from acvf_design.version import __version__

#: Prefix of the temporaries introduced by common-subexpression elimination.
TEMP_PREFIX = "tmp"


@dataclass(frozen=True)
class Line:
    """One assignment of generated code: ``name = expr``; ``output`` marks the program's named steps.

    Attributes
    ----------
    name
        The assigned name: a step of the program, or a temporary ``tmpN``.
    expr
        The right-hand side, in the inputs, the parameters and the names assigned before it.
    output
        True for the program's own steps, False for the temporaries of common subexpressions.

    Examples
    --------
    >>> import sympy as sp
    >>> from acvf_design.program import Program
    >>> x, d = sp.symbols("x d", real=True)
    >>> program = Program("acvf_example", (x,), (), ((d, sp.sin(x) ** 2 + sp.sin(x)),), ("d",))
    >>> [(line.name, line.output) for line in straight_line(program)]
    [('tmp0', False), ('d', True)]
    """

    name: str
    expr: sp.Expr
    output: bool


#: Version of the on-disk format of the common-subexpression cache.
CSE_CACHE_FORMAT = 1

#: Programs whose straight-line code is kept in memory (the oldest is dropped first).
MEMO_SIZE = 256

_MEMO: dict[tuple[tuple[sp.Symbol, sp.Expr], ...], tuple[Line, ...]] = {}


def straight_line(program: Program) -> list[Line]:
    """The program's steps with common subexpressions pulled out as numbered temporaries.

    Each step is eliminated on its own, with one running counter, so the result is deterministic
    and every temporary is assigned before its first use. Kept per process and on disk
    (:func:`cse_cache_path`); a cached result is the same lines, argument for argument.

    Parameters
    ----------
    program
        The program.

    Returns
    -------
    list of Line
        The assignments in order; ``output`` marks the program's own steps.

    Examples
    --------
    >>> import sympy as sp
    >>> from acvf_design.program import Program
    >>> x, d = sp.symbols("x d", real=True)
    >>> program = Program("acvf_example", (x,), (), ((d, sp.sin(x) ** 2 + sp.sin(x)),), ("d",))
    >>> [(line.name, str(line.expr)) for line in straight_line(program)]
    [('tmp0', 'sin(x)'), ('d', 'tmp0**2 + tmp0')]
    """
    steps = program.steps
    lines = _MEMO.get(steps)
    if lines is None:
        key = cse_cache_key(program)
        path = cse_cache_path(key)
        lines = _load_lines(path, key, steps)
        if lines is None:
            lines = tuple(_eliminate(program))
            _store_lines(path, key, lines)
        if len(_MEMO) >= MEMO_SIZE:
            _MEMO.pop(next(iter(_MEMO)))
        _MEMO[steps] = lines
    return list(lines)


#: Stand-ins for Min and Max while :func:`sympy.cse` rebuilds the trees: it rebuilds every node with its
#: arguments evaluated, and an evaluated Min/Max compares its arguments pairwise (symbolically), which is
#: slow and changes nothing (the lines are the same with the stand-ins).
_MIN, _MAX = sp.Function("acvf_cse_min", real=True), sp.Function("acvf_cse_max", real=True)


def _rebuild(expr: sp.Basic, swap: Callable[[sp.Basic, tuple[sp.Basic, ...]], sp.Basic | None], memo: dict[sp.Basic, sp.Basic]) -> sp.Basic:
    """``expr`` rebuilt bottom-up, each node replaced by ``swap(node, new_args)`` where that is not ``None``.

    Unlike :meth:`sympy.Basic.replace`, a node is built once, from arguments already swapped: a Min or Max
    is never rebuilt (and so never evaluated) on the way.
    """
    done = memo.get(expr)
    if done is not None:
        return done
    args = tuple(_rebuild(a, swap, memo) for a in expr.args)
    out = swap(expr, args)
    if out is None:
        out = expr if all(a is b for a, b in zip(args, expr.args, strict=True)) else expr.func(*args)
    memo[expr] = out
    return out


def _hide_min_max(expr: sp.Expr) -> sp.Expr:
    def swap(node: sp.Basic, args: tuple[sp.Basic, ...]) -> sp.Basic | None:
        if isinstance(node, (sp.Min, sp.Max)):
            return (_MIN if isinstance(node, sp.Min) else _MAX)(*args)
        return None

    return _rebuild(expr, swap, {})


def _restore_min_max(expr: sp.Expr) -> sp.Expr:
    def swap(node: sp.Basic, args: tuple[sp.Basic, ...]) -> sp.Basic | None:
        func = getattr(node, "func", None)
        if func in (_MIN, _MAX):
            return (sp.Min if func == _MIN else sp.Max)(*args, evaluate=False)
        return None

    return _rebuild(expr, swap, {})


def _eliminate(program: Program) -> list[Line]:
    lines: list[Line] = []
    counter = 0
    for symbol, expr in program.steps:
        names = sp.numbered_symbols(TEMP_PREFIX, start=counter, real=True)
        replacements, (reduced,) = sp.cse([_hide_min_max(expr)], symbols=names, optimizations=None, order="canonical")
        for temp, sub in replacements:
            lines.append(Line(temp.name, _restore_min_max(sub), False))
        counter += len(replacements)
        lines.append(Line(symbol.name, _restore_min_max(reduced), True))
    return lines


@lru_cache(maxsize=1)
def _pass_digest() -> str:
    """Digest of the source of this pass and of the expression store (a change to either invalidates the cache)."""
    digest = hashlib.sha256()
    for path in (Path(__file__), Path(expr_store.__file__)):
        digest.update(path.read_bytes())
    return digest.hexdigest()


def cse_cache_key(program: Program) -> str:
    """The cache key of ``program``'s straight-line code: its steps (:func:`~acvf_design.codegen.expr_store.digest`) and every version it depends on."""
    try:
        steps = expr_store.digest(item for step in program.steps for item in step)
    except expr_store.StoreError:
        steps = "srepr:" + hashlib.sha256(sp.srepr(program.steps).encode("utf-8")).hexdigest()
    text = "\0".join([str(CSE_CACHE_FORMAT), __version__, sp.__version__, platform.python_version(), _pass_digest(), TEMP_PREFIX, steps])
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def cse_cache_path(key: str) -> Path:
    """Where the straight-line code of cache key ``key`` is stored."""
    return cache_dir() / "cse" / f"{key[:40]}.json"


def _store_lines(path: Path, key: str, lines: tuple[Line, ...]) -> None:
    try:
        encoder = expr_store.Encoder()
        rows = [[line.name, encoder.add(line.expr), line.output] for line in lines]
    except expr_store.StoreError:
        return  # kept in this process only
    if not expr_store.round_trips(encoder, [line.expr for line in lines], [row[1] for row in rows]):
        return
    write_checksummed(path, json.dumps({"key": key, "lines": rows, **encoder.data()}, separators=(",", ":")))


def _load_lines(path: Path, key: str, steps: tuple[tuple[sp.Symbol, sp.Expr], ...]) -> tuple[Line, ...] | None:
    """The cached lines at ``path``, or ``None`` when missing, corrupted (checksum), stale (key) or inconsistent with ``steps``."""
    body = read_checksummed(path)
    if body is None:
        return None
    try:
        data = json.loads(body)
        if data["key"] != key:
            return None
        nodes = expr_store.decode(data)
        if not all(isinstance(row[1], int) and 0 <= row[1] < len(nodes) for row in data["lines"]):
            return None
        lines = tuple(Line(str(name), nodes[index], bool(output)) for name, index, output in data["lines"])
    except (ValueError, KeyError, TypeError, IndexError):
        return None
    if [line.name for line in lines if line.output] != [symbol.name for symbol, _ in steps]:
        return None
    if not all(line.name.startswith(TEMP_PREFIX) for line in lines if not line.output):
        return None
    return lines


def float_literal(value: float) -> str:
    """``repr`` of a finite float: the text that reads back as the same double.

    Parameters
    ----------
    value
        The constant.

    Returns
    -------
    str
        Its literal.

    Raises
    ------
    ValueError
        On NaN or infinity, which generated code must not contain.

    Examples
    --------
    >>> float_literal(0.1), float_literal(1e-300)
    ('0.1', '1e-300')
    """
    text = repr(float(value))
    if not math.isfinite(float(value)):
        raise ValueError(f"non-finite constant {text} in generated code")
    return text


__all__ = ["Line", "float_literal", "straight_line"]
