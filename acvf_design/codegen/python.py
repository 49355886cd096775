"""The Python backends: a standalone NumPy module (needs NumPy only) and a scalar ``math`` module, with their printers.

The printers print floats exactly (``repr``) and ``Min``/``Max``/``Piecewise`` element-wise for NumPy.
A generated module is written to the cache folder (for reading, and for tracebacks) but never imported
from it: its source text is compiled in memory (:func:`module_from_source`), so no bytecode is read
from, or written to, a ``__pycache__`` beside it.
"""

from __future__ import annotations

import hashlib
import linecache
import sys
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path
from types import ModuleType

import sympy as sp
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.pycode import PythonCodePrinter

from acvf_design.codegen.straight_line import float_literal, straight_line
from acvf_design.codegen.templating import render
from acvf_design.fileio import cache_dir, write_text_if_changed
from acvf_design.program import Program
from acvf_design.version import __version__


class PythonNumpyPrinter(NumPyPrinter):
    """NumPy printer with exact floats and element-wise ``Min``/``Max``/``Piecewise``.

    Parameters
    ----------
    settings
        SymPy printer settings (see :class:`sympy.printing.numpy.NumPyPrinter`), e.g.
        ``{"fully_qualified_modules": True}``.

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x", real=True)
    >>> PythonNumpyPrinter({"fully_qualified_modules": True}).doprint(sp.Max(x, 0.1))
    'numpy.maximum(0.1, x)'
    """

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
    """Scalar Python printer on :mod:`math` with exact floats (``min``/``max``/conditional expressions).

    Parameters
    ----------
    settings
        SymPy printer settings (see :class:`sympy.printing.pycode.PythonCodePrinter`), e.g.
        ``{"fully_qualified_modules": True}``.

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x", real=True)
    >>> PythonMathPrinter({"fully_qualified_modules": True}).doprint(x**sp.Rational(3, 2))
    'math.pow(x, 3/2)'
    """

    def _print_Float(self, expr: sp.Float) -> str:
        return float_literal(float(expr))

    def _print_Pow(self, expr: sp.Pow, rational: bool = False) -> str:
        # ``(-1.0)**1.5`` is a complex number in Python; ``math.pow`` raises ValueError like every other
        # math domain error, so only integer and ±1/2 exponents keep the operator form.
        base, exponent = expr.args
        if exponent.is_Integer or exponent in (sp.S.Half, -sp.S.Half):
            return super()._print_Pow(expr, rational=rational)
        return f"math.pow({self._print(base)}, {self._print(exponent)})"


_LOADED: dict[str, ModuleType] = {}


def python_function_name(program: Program) -> str:
    """The name of ``program``'s function in a generated Python module: its name less the ``acvf_`` prefix.

    Parameters
    ----------
    program
        The program.

    Returns
    -------
    str
        ``"guidance"`` for ``acvf_guidance``.

    Examples
    --------
    >>> from acvf_design.program import Program
    >>> python_function_name(Program("acvf_guidance", (), (), (), ()))
    'guidance'
    """
    return program.name.removeprefix("acvf_")


def numpy_source(program: Program, title: str | None = None, module: str = "numpy", flight: Program | None = None) -> str:
    """Source of a Python module defining the program as a function of NumPy arrays (or of floats).

    The output is deterministic: the same program gives byte-identical text.

    Parameters
    ----------
    program
        The program to print.
    title
        The module docstring's first line (default: the program's name and "generated guidance terms").
    module
        ``"numpy"`` (arrays; needs NumPy only) or ``"math"`` (a scalar version on the standard library,
        for fast single runs).
    flight
        A :func:`~acvf_design.codegen.flight.flight_program` of the same guidance: adds ``command(...)``,
        the flight-stack outputs with a ``"status"`` word (NumPy module only).

    Returns
    -------
    str
        The module's source.

    Raises
    ------
    ValueError
        For ``flight`` with ``module="math"``.

    Examples
    --------
    >>> import sympy as sp
    >>> from acvf_design.program import Program
    >>> x, d = sp.symbols("x d", real=True)
    >>> source = numpy_source(Program("acvf_double", (x,), (), ((d, 2 * x),), ("d",)))
    >>> "def double(x):" in source
    True
    """
    settings = {"fully_qualified_modules": True, "inline": True, "allow_unknown_functions": False}
    printer = PythonNumpyPrinter(settings) if module == "numpy" else PythonMathPrinter(settings)
    lines = [{"name": line.name, "code": printer.doprint(line.expr)} for line in straight_line(program)]
    command = None
    if flight is not None:
        if module != "numpy":
            raise ValueError("the flight-stack command is generated for the NumPy module only")
        command = dict(
            inputs=[s.name for s in flight.inputs],
            params=flight.params,
            param_names=list(flight.param_names),
            outputs=[name for name in flight.outputs if name != "flags"],
            commands=[name for name in ("omega", "a_u", "phi_c") if name in flight.outputs],
            course=flight.inputs[2].name,
            lines=[{"name": line.name, "code": printer.doprint(line.expr)} for line in straight_line(flight)],
        )
    return render(
        "guidance.py.j2",
        title=title or f"{program.name}: generated guidance terms",
        version=__version__,
        header=program.header,
        params=program.params,
        param_names=program.param_names,
        inputs=[s.name for s in program.inputs],
        outputs=program.outputs,
        function=python_function_name(program),
        lines=lines,
        module=module,
        command=command,
    )


def module_from_source(source: str, name: str, filename: str | Path, register: bool = False) -> ModuleType:
    """A new module ``name`` made by running ``source``, compiled in memory (no import system, no bytecode files).

    Parameters
    ----------
    source
        Python source of the module.
    name
        The module's ``__name__``.
    filename
        The name its code and tracebacks show (``__file__``); the file is not read, and tracebacks
        show ``source`` whatever the file holds.
    register
        Put the module in ``sys.modules`` under ``name`` while and after it runs (taken out again if it
        fails), for code that looks its module up by name (numba's cache).

    Returns
    -------
    ModuleType
        The module.

    Raises
    ------
    SyntaxError
        If ``source`` is not valid Python; anything ``source`` raises when it runs.

    Examples
    --------
    >>> module_from_source("ANSWER = 6 * 7", "acvf_example", "example.py").ANSWER
    42
    """
    filename = str(filename)
    code = compile(source, filename, "exec", dont_inherit=True)
    module = ModuleType(name)
    module.__file__ = filename
    linecache.cache[filename] = (len(source), None, source.splitlines(True), filename)  # no mtime: never re-read from disk
    if register:
        sys.modules[name] = module
    try:
        exec(code, module.__dict__)  # noqa: S102 - the package's own generated source, not input
    except BaseException:
        if register:
            sys.modules.pop(name, None)
        raise
    return module


def load_source(source: str, label: str = "program") -> ModuleType:
    """The generated module ``source``, written once to the cache folder (keyed by its hash) and run from the text itself.

    Parameters
    ----------
    source
        Python source of the module.
    label
        Prefix of the cached file's name and of the module's name.

    Returns
    -------
    ModuleType
        The module, the same object for the same source within a process.

    Examples
    --------
    >>> load_source("ANSWER = 42", label="example").ANSWER
    42
    """
    digest = hashlib.sha256(source.encode("utf-8")).hexdigest()[:20]
    if digest in _LOADED:
        return _LOADED[digest]
    path = cache_dir() / f"{label}_{digest}.py"
    write_text_if_changed(path, source)
    module = module_from_source(source, f"acvf_generated_{label}_{digest}", path)
    _LOADED[digest] = module
    return module


@lru_cache(maxsize=128)
def python_function(program: Program, module: str = "numpy") -> Callable[..., dict]:
    """The program's generated NumPy (or, with ``module="math"``, scalar) function, imported in this process.

    Memoised per (program, module): printing a long program (a parametric curve's projection) is slow,
    and every simulation loads its law. Callers use :func:`acvf_design.codegen.load.load_program`.

    Parameters
    ----------
    program
        The program.
    module
        ``"numpy"`` or ``"math"`` (see :func:`numpy_source`).

    Returns
    -------
    Callable
        The function: the program's inputs positionally, its parameters by keyword, returning ``{output: value}``.

    Examples
    --------
    >>> import sympy as sp
    >>> from acvf_design.program import Program
    >>> x, d = sp.symbols("x d", real=True)
    >>> python_function(Program("acvf_double", (x,), (), ((d, 2 * x),), ("d",)), "math")(1.5)
    {'d': 3.0}
    """
    loaded = load_source(numpy_source(program, module=module), label=module)
    return getattr(loaded, python_function_name(program))


__all__ = ["PythonMathPrinter", "PythonNumpyPrinter", "load_source", "module_from_source", "numpy_source", "python_function", "python_function_name"]
