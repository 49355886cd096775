"""The derived program of a registered law on a path, kept on disk so a new process does not derive it again.

Deriving a law with a closest-point construction (``l1``, ``npfg``, ``carrot``) takes tenths of a second
of SymPy, and every worker process of a report or sweep derives the same laws on the same paths. The
program is stored in ``cache_dir()/programs`` keyed by the path's content (:func:`spec_fingerprint`: its
text, expression, direction, error mode, family parameters and, on a curve, what was computed when it was
parsed), the law's name and defaults, the package version and a digest of every source file the derivation
reads (``laws/``, ``geometry/``, ``paths/``, the program and symbol modules, the expression store) and the
SymPy version. An entry is used only when its checksum and key match and it rebuilds into a valid
:class:`~acvf_design.program.Program`; anything else is derived again and rewritten.
"""

from __future__ import annotations

import hashlib
import json
import platform
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path
from typing import Any

import sympy as sp

from acvf_design.codegen import expr_store
from acvf_design.errors import AcvfError
from acvf_design.fileio import cache_dir, read_checksummed, write_checksummed
from acvf_design.paths import DEFAULT_BOX, ExplicitPath, ImplicitCurve, ParametricCurve, PathSpec, trace_implicit, trace_parametric
from acvf_design.program import Param, Program
from acvf_design.version import __version__

#: Version of the on-disk format.
PROGRAM_CACHE_FORMAT = 2


@lru_cache(maxsize=1)
def source_digest() -> str:
    """Digest of every source file a derivation depends on (a change to any of them invalidates the cache).

    Returns
    -------
    str
        A SHA-256 in hex, computed once per process.

    Examples
    --------
    >>> len(source_digest())
    64
    """
    package = Path(__file__).resolve().parent.parent
    files = sorted(
        [*(package / "laws").glob("*.py"), *(package / "geometry").glob("*.py"), *(package / "paths").glob("*.py")]
        + [package / "program.py", package / "symbols.py", Path(expr_store.__file__).resolve()]
    )
    digest = hashlib.sha256()
    for path in files:
        digest.update(str(path.relative_to(package)).encode("utf-8") + b"\0")
        digest.update(path.read_bytes() + b"\0")
    return digest.hexdigest()


def spec_fingerprint(spec: PathSpec) -> str | None:
    """Everything of ``spec`` that its geometry and a law's program depend on, as text; ``None`` where content cannot tell.

    A curve carries what was computed when it was parsed: an implicit curve its trace (which decides the rotation
    sense in the program's header) and its critical points (the guards), a parametric curve its trace (the
    projection's samples and bounds). The critical-point report is written out in full (its fields are floats and
    strings); a trace is accepted when it is the one parsing makes (``trace_implicit``/``trace_parametric`` of the
    spec's own expression, memoised per process) or absent (the geometry then makes that same one), so it is
    fixed by the expression. A spec of another class, or one carrying another trace, has no fingerprint: it is
    derived every time.

    Parameters
    ----------
    spec
        A parsed path.

    Returns
    -------
    str or None
        The fingerprint.

    Examples
    --------
    >>> from acvf_design.paths import parse_path
    >>> spec_fingerprint(parse_path("0.008*x**2")).split("\\0")[:2]
    ['ExplicitPath', '0.008*x**2']
    """
    try:
        return _fingerprint(spec)
    except (AcvfError, TypeError):  # a hand-made trace that parsing could not make (or an unhashable box)
        return None


def _fingerprint(spec: PathSpec) -> str | None:
    kind = type(spec)
    head = [kind.__name__, spec.text, str(int(spec.direction)), spec.error_mode]
    if kind is ExplicitPath:
        assert isinstance(spec, ExplicitPath)
        body = [sp.srepr(spec.f), repr([(name, float(value).hex()) for name, value in spec.parameters])]
    elif kind is ImplicitCurve:
        assert isinstance(spec, ImplicitCurve)
        box = spec.options.box if spec.options is not None else DEFAULT_BOX
        if spec.trace is None:
            traced = "default box"  # describe() traces over DEFAULT_BOX
        elif spec.trace is trace_implicit(spec.phi, box):
            traced = repr(tuple(float(v).hex() for v in box))
        else:
            return None
        body = [sp.srepr(spec.phi), traced, repr(spec.critical)]
    elif kind is ParametricCurve:
        assert isinstance(spec, ParametricCurve)
        if spec.trace is not None and spec.trace is not trace_parametric(*spec.curve, *spec.domain):
            return None
        body = [sp.srepr(sp.Tuple(*spec.curve)), repr([float(v).hex() for v in spec.domain]), str(bool(spec.closed))]
    else:
        return None
    return "\0".join(head + body)


def program_key(fingerprint: str, law_name: str, law_params: tuple[Param, ...]) -> str:
    """The cache key of the program of registered law ``law_name`` (with ``law_params``) on the path of ``fingerprint``.

    Parameters
    ----------
    fingerprint
        :func:`spec_fingerprint` of the path.
    law_name
        The registered law's name.
    law_params
        The law's parameters (their defaults, descriptions and sources are in the key).

    Returns
    -------
    str
        A SHA-256 in hex, which also covers the package, SymPy and Python versions and :func:`source_digest`.

    Examples
    --------
    >>> len(program_key("ExplicitPath 0.008*x**2", "proposed", ()))
    64
    """
    parts = [
        str(PROGRAM_CACHE_FORMAT),
        __version__,
        sp.__version__,
        platform.python_version(),
        source_digest(),
        fingerprint,
        law_name,
        repr([(p.name, float(p.default).hex(), p.description, p.source, p.constraint) for p in law_params]),
    ]
    return hashlib.sha256("\0".join(parts).encode("utf-8")).hexdigest()


def _path(key: str) -> Path:
    return cache_dir() / "programs" / f"{key[:40]}.json"


def _encode(program: Program, key: str) -> str | None:
    encoder = expr_store.Encoder()
    try:
        inputs = [encoder.add(s) for s in program.inputs]
        steps = [[encoder.add(s), encoder.add(e)] for s, e in program.steps]
    except expr_store.StoreError:
        return None
    if not expr_store.rebuilds_exactly(encoder, inputs + [i for pair in steps for i in pair]):
        return None  # a class the store cannot rebuild exactly: kept in this process only
    data = {
        "key": key,
        "name": program.name,
        "inputs": inputs,
        "params": [[p.name, float(p.default).hex(), p.description, p.source, p.constraint] for p in program.params],
        "steps": steps,
        "outputs": list(program.outputs),
        "header": list(program.header),
        **encoder.data(),
    }
    return json.dumps(data, separators=(",", ":"))


def _decode(body: str, key: str) -> Program | None:
    data: dict[str, Any] = json.loads(body)
    if data["key"] != key:
        return None
    nodes = expr_store.decode(data)

    def node(index: Any) -> sp.Basic:
        if not (isinstance(index, int) and 0 <= index < len(nodes)):
            raise expr_store.StoreError("bad node index")
        return nodes[index]

    inputs = tuple(node(i) for i in data["inputs"])
    steps = tuple((node(s), node(e)) for s, e in data["steps"])
    if not all(isinstance(s, sp.Symbol) for s in inputs) or not all(isinstance(s, sp.Symbol) for s, _ in steps):
        return None
    params = tuple(Param(str(n), float.fromhex(d), str(desc), str(src), str(c)) for n, d, desc, src, c in data["params"])
    # Program checks that every step uses only names assigned before it
    return Program(str(data["name"]), inputs, params, steps, tuple(map(str, data["outputs"])), tuple(map(str, data["header"])))


def _load(key: str) -> Program | None:
    """The cached program of ``key``, or ``None`` when missing, corrupted (checksum), stale (key) or invalid."""
    body = read_checksummed(_path(key))
    if body is None:
        return None
    try:
        return _decode(body, key)
    except (ValueError, KeyError, TypeError, IndexError):
        return None


def _store(key: str, program: Program) -> None:
    """Write ``program`` under ``key`` (atomically; a program that cannot be stored, or a read-only cache, is skipped)."""
    body = _encode(program, key)
    if body is not None:
        write_checksummed(_path(key), body)


def cached_program(key: str, build: Callable[[], Program]) -> Program:
    """The program of ``key`` from the cache, else ``build()`` (then stored).

    An entry is used only when its checksum and key match and it rebuilds into a valid program; a program
    that cannot be stored, or a read-only cache, costs only the derivation next time.

    Parameters
    ----------
    key
        :func:`program_key` of the program.
    build
        Derives the program.

    Returns
    -------
    Program
        The program.

    Examples
    --------
    >>> import sympy as sp
    >>> from acvf_design.program import Program
    >>> x, d = sp.symbols("x d", real=True)
    >>> key = program_key("an example path", "an example law", ())
    >>> cached_program(key, lambda: Program("acvf_example", (x,), (), ((d, 2 * x),), ("d",))).outputs
    ('d',)
    """
    program = _load(key)
    if program is None:
        program = build()
        _store(key, program)
    return program


__all__ = ["PROGRAM_CACHE_FORMAT", "cached_program", "program_key", "source_digest", "spec_fingerprint"]
