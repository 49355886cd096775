"""The batched RK4 kernel in numba: the closed-loop program's straight-line code (scalar ``math`` printer) in a ``prange`` loop.

No fastmath, so the results agree with NumPy to rounding; ``acvf bench`` times it against the C kernel.
"""

from __future__ import annotations

from acvf_design.codegen.c_kernel import ROLL_STATES, bank_states, batch_arrays
from acvf_design.codegen.python import PythonMathPrinter
from acvf_design.codegen.straight_line import straight_line
from acvf_design.codegen.templating import render
from acvf_design.program import Program
from acvf_design.version import __version__


def batch_source(program: Program) -> str:
    """Python source of the numba batched RK4 kernel of a closed-loop ``program`` (numba is needed to run it, not to print it).

    Parameters
    ----------
    program
        A closed-loop program with the outputs of :data:`~acvf_design.codegen.c_kernel.BATCH_OUTPUTS` (and the
        rates of its bank states, :func:`~acvf_design.codegen.c_kernel.bank_states`, after them).

    Returns
    -------
    str
        The module's source.

    Examples
    --------
    >>> import sympy as sp
    >>> from acvf_design.codegen.c_kernel import BATCH_OUTPUTS
    >>> from acvf_design.program import Program
    >>> x, y, chi = sp.symbols("x y chi", real=True)
    >>> steps = tuple((sp.Symbol(name, real=True), sp.Integer(0)) for name in BATCH_OUTPUTS)
    >>> "prange" in batch_source(Program("acvf_still", (x, y, chi), (), steps, BATCH_OUTPUTS))
    True
    """
    printer = PythonMathPrinter({"fully_qualified_modules": True, "inline": True, "allow_unknown_functions": False})
    lines = [{"name": line.name, "code": printer.doprint(line.expr)} for line in straight_line(program)]
    banks = bank_states(program)
    return render(
        "kernel_batch_numba.py.j2",
        title=f"{program.name}: batched RK4 kernel (numba)",
        version=__version__,
        header=program.header,
        params=list(program.param_names),
        outputs=program.outputs,
        lines=lines,
        arrays=batch_arrays(False, banks, program.inputs[2].name),
        angle=program.inputs[2].name,
        banks=[{"name": name, "rate": rate} for name, rate in ROLL_STATES[: len(banks)]],
    )


__all__ = ["batch_source"]
