"""The one loader: a :class:`~acvf_design.program.Program` to a callable, on the backend asked for.

``"numpy"`` -- the generated NumPy function (arrays; the reference every other backend is tested against);
``"math"`` -- the generated scalar function on the standard library (fast single runs);
``"compiled"`` -- the C array kernel (:class:`~acvf_design.codegen.c_kernel.ProgramKernel`);
``"auto"`` -- compiled where it pays and a compiler exists, else NumPy with a one-line warning.
Every callable takes the program's inputs positionally and its parameters by keyword, and returns
``{output: value}``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import sympy as sp

from acvf_design.codegen.c_kernel import kernel_built, program_kernel
from acvf_design.codegen.compiler import CompilerUnavailable, warn_fallback
from acvf_design.codegen.python import python_function
from acvf_design.errors import ParameterError
from acvf_design.program import Param, Program

#: ``backend="auto"`` builds an array kernel only for at least this many evaluations (below that the
#: generated NumPy function is cheaper than a first build; a build is then cached on disk).
AUTO_MIN_SAMPLES = 1 << 19

BACKENDS = ("numpy", "math", "compiled", "auto")


def load_program(program: Program, backend: str = "numpy", *, samples: int | None = None) -> Callable[..., dict[str, Any]]:
    """``program`` as a function on ``backend`` (see the module docstring).

    Parameters
    ----------
    program
        The program to load.
    backend
        ``"numpy"``, ``"math"``, ``"compiled"`` or ``"auto"``.
    samples
        For ``"auto"``: how many evaluations are expected (``None``: many); fewer than
        :data:`AUTO_MIN_SAMPLES` stay on NumPy unless the kernel is already built in this process.

    Returns
    -------
    Callable
        The program's inputs positionally, its parameters by keyword (defaults where omitted on the
        Python backends), returning ``{output: value}``.

    Raises
    ------
    ParameterError
        For an unknown backend.
    CompilerUnavailable
        For ``"compiled"`` without a working C compiler.

    Examples
    --------
    >>> import sympy as sp
    >>> from acvf_design.program import Program
    >>> x, d = sp.symbols("x d", real=True)
    >>> load_program(Program("acvf_double", (x,), (), ((d, 2 * x),), ("d",)), "math")(1.5)
    {'d': 3.0}
    """
    if backend not in BACKENDS:
        raise ParameterError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
    if backend in ("numpy", "math"):
        return python_function(program, backend)
    if backend == "auto" and samples is not None and samples < AUTO_MIN_SAMPLES and not kernel_built(program):
        return python_function(program, "numpy")
    try:
        return program_kernel(program, sampler=False)  # evaluation only: the sampler is most of a build
    except CompilerUnavailable as exc:
        if backend == "compiled":
            raise
        warn_fallback(str(exc))
        return python_function(program, "numpy")


def load_function(
    exprs: Mapping[str, sp.Expr], inputs: Sequence[sp.Symbol], params: Sequence[Param] = (), backend: str = "numpy"
) -> Callable[..., dict[str, Any]]:
    """A function returning ``{name: expr}`` evaluated at ``inputs``: a one-step-per-output program, loaded.

    Parameters
    ----------
    exprs
        The expressions, by output name.
    inputs
        The symbols the function takes, positionally.
    params
        Parameters it takes by keyword.
    backend
        As for :func:`load_program`.

    Returns
    -------
    Callable
        ``f(*inputs, **params) -> {name: value}``.

    Examples
    --------
    >>> from acvf_design import symbols as sym
    >>> float(load_function({"r2": sym.x**2 + sym.y**2}, (sym.x, sym.y))(3.0, 4.0)["r2"])
    25.0
    """
    steps = tuple((sp.Symbol(name, real=True), expr) for name, expr in exprs.items())
    return load_program(Program("acvf_terms", tuple(inputs), tuple(params), steps, tuple(exprs)), backend)


__all__ = ["AUTO_MIN_SAMPLES", "BACKENDS", "load_function", "load_program"]
