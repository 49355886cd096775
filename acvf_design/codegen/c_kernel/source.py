"""C sources of the kernels, printed from a :class:`~acvf_design.program.Program` with the C99 backend's printer.

The straight-line code is exactly what :func:`acvf_design.codegen.c_sources` prints for the same
program (same common-subexpression pass, same printer); only the loops around it are new. Printed
sources are kept on disk in ``cache_dir()/kernel_sources``, keyed by the program, the arguments and
a digest of the printer and templates; an entry is used only if its checksum and key match.
"""

from __future__ import annotations

import hashlib
import json
import platform
from collections.abc import Callable, Sequence
from functools import lru_cache
from pathlib import Path

import jinja2
import sympy as sp

from acvf_design.codegen import expr_store
from acvf_design.codegen.c99 import printer as c99_printer
from acvf_design.codegen.c99.printer import C99Printer
from acvf_design.codegen.common import straight_line
from acvf_design.codegen.templating import render
from acvf_design.fileio import cache_dir, read_checksummed, write_checksummed
from acvf_design.program import Program
from acvf_design.version import __version__

#: Arrays of the batched RK4 kernel, one double per case each: state, metric accumulators, failure record.
BATCH_ARRAYS = (
    "x",
    "y",
    "chi",
    "J",
    "prev_abs",
    "prev_out",
    "settle",
    "sq_sum",
    "count",
    "peak",
    "init_sign",
    "overshoot",
    "last_e",
    "alive",
    "fail_t",
    "fail_x",
    "fail_y",
    "started",
    "peak_bank",
    "sat_count",
)

#: The array of a stateful program's caller-owned state (a parametric curve's closest-point parameter ``w``).
STATE_ARRAY = "w"
#: Input and output of that state in a closed-loop program.
STATE_INPUT, STATE_OUTPUT = "w_prev", "w_star"
#: Outputs of a closed-loop program that the batched kernel runs (a stateful one adds :data:`STATE_OUTPUT`).
BATCH_OUTPUTS = ("x_dot", "y_dot", "chi_dot", "j_dot", "e", "a_u", "phi", "bank_sat")


def batch_arrays(stateful: bool = False) -> tuple[str, ...]:
    """Arrays of the batched kernel in pointer order: :data:`BATCH_ARRAYS`, then :data:`STATE_ARRAY` when ``stateful``."""
    return BATCH_ARRAYS + ((STATE_ARRAY,) if stateful else ())


def is_stateful_program(program: Program) -> bool:
    """Whether a closed-loop program carries a caller-owned state (inputs ``x, y, chi, w_prev``, last output ``w_star``)."""
    return tuple(s.name for s in program.inputs) == ("x", "y", "chi", STATE_INPUT) and tuple(program.outputs) == BATCH_OUTPUTS + (STATE_OUTPUT,)


#: Cases per block of the vectorised kernel: its arrays (about 27 doubles a case) stay in L1.
BLOCK = 64


class KernelPrinter(C99Printer):
    """The C99 backend's printer, with ``Min``/``Max`` as NaN-propagating selects (``acvf_min``/``acvf_max``).

    libm's ``fmin``/``fmax`` drop a NaN argument and are calls that stop vectorisation; the selects
    vectorise and propagate NaN as NumPy's ``minimum``/``maximum`` do, so a case that goes undefined
    is reported as failed on both paths.
    """

    def _print_Min(self, expr: sp.Min) -> str:
        return self._nest("acvf_min", expr.args)

    def _print_Max(self, expr: sp.Max) -> str:
        return self._nest("acvf_max", expr.args)

    def _print_sign(self, expr: sp.sign) -> str:
        return f"acvf_sign({self._print(expr.args[0])})"

    def _nest(self, fn: str, args: tuple[sp.Expr, ...]) -> str:
        text = self._print(args[-1])
        for arg in reversed(args[:-1]):
            text = f"{fn}({self._print(arg)}, {text})"
        return text


def _lines(program: Program) -> tuple[list[dict[str, str]], set[str]]:
    printer = KernelPrinter()
    lines = straight_line(program)
    used = set().union(*(line.expr.free_symbols for line in lines)) if lines else set()
    return [{"name": line.name, "code": printer.doprint(line.expr)} for line in lines], {s.name for s in used}


@lru_cache(maxsize=1)
def _printer_digest() -> str:
    """Digest of everything that prints a kernel besides the program: this module, the printers, the templates, the versions."""
    here = Path(__file__).resolve().parent
    codegen = here.parent
    files = [Path(__file__).resolve(), Path(c99_printer.__file__).resolve(), codegen / "common.py", codegen / "templating.py"]
    files += sorted((here / "templates").glob("*.j2"))
    digest = hashlib.sha256("\0".join([__version__, sp.__version__, jinja2.__version__, platform.python_version()]).encode("utf-8"))
    for path in files:
        digest.update(path.name.encode("utf-8") + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()


def _source_key(kind: str, program: Program, options: list[object]) -> str | None:
    try:
        steps = expr_store.digest([*program.inputs, *(item for step in program.steps for item in step)])
    except expr_store.StoreError:
        return None
    params = [[p.name, float(p.default).hex(), p.constraint] for p in program.params]
    text = json.dumps([kind, _printer_digest(), steps, program.name, list(program.header), params, list(program.outputs), options])
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _cached_source(kind: str, program: Program, options: list[object], make: Callable[[], str]) -> str:
    """``make()``, or its earlier result from the disk cache (used only when its checksum and key match)."""
    key = _source_key(kind, program, options)
    if key is None:
        return make()
    path = cache_dir() / "kernel_sources" / f"{kind}_{key[:40]}.json"
    body = read_checksummed(path)
    if body is not None:
        try:
            data = json.loads(body)
            if data["key"] == key and isinstance(data["source"], str):
                return data["source"]
        except (ValueError, KeyError, TypeError):
            pass
    source = make()
    write_checksummed(path, json.dumps({"key": key, "source": source}))
    return source


def batch_source(program: Program, simd: bool = True, simd_declarations: Sequence[str] = (), block: int = BLOCK) -> str:
    """The batched RK4 kernel of a closed-loop program (outputs ``x_dot, y_dot, chi_dot, j_dot, e, a_u, phi, bank_sat``).

    ``simd=False`` gives the scalar baseline: one case integrated at a time, no vector pragmas. A stateful
    program (inputs ``x, y, chi, w_prev``, outputs ending in ``w_star``) gets the per-case array ``w``
    (:func:`batch_arrays`), carried after each sample's first stage as :meth:`acvf_design.sim.loop.ClosedLoop.step` does.
    """
    if tuple(program.outputs) != BATCH_OUTPUTS and not is_stateful_program(program):
        raise ValueError(f"a batch kernel needs outputs {BATCH_OUTPUTS} (and w_star after input w_prev), got {program.outputs}")
    options: list[object] = [bool(simd), list(simd_declarations), int(block)]
    return _cached_source("batch", program, options, lambda: _batch_source(program, simd, simd_declarations, block))


def _batch_source(program: Program, simd: bool, simd_declarations: Sequence[str], block: int) -> str:
    lines, used = _lines(program)
    stateful = is_stateful_program(program)
    return render(
        "kernel_batch.c.j2",
        title=f"{program.name}: batched RK4 kernel" + ("" if simd else " (scalar baseline)"),
        version=__version__,
        header=program.header,
        params=list(program.param_names),
        unused_params=[name for name in program.param_names if name not in used],
        unused_inputs=[s.name for s in program.inputs if s.name not in used],
        outputs=program.outputs,
        lines=lines,
        arrays=batch_arrays(stateful),
        stateful=stateful,
        simd=simd,
        simd_decls=list(simd_declarations) if simd else [],
        block=block,
    )


def program_source(program: Program, simd_declarations: Sequence[str] = (), sampler: bool = True) -> str:
    """A kernel evaluating every output of ``program`` over arrays, and (``sampler``) a sampler reducing one output to its maximum.

    Without the sampler the library compiles in about a sixth of the time (the sampler's loop is most of it).
    """
    options: list[object] = [list(simd_declarations)] if sampler else [list(simd_declarations), "no sampler"]
    return _cached_source("program", program, options, lambda: _program_source(program, simd_declarations, sampler))


def _program_source(program: Program, simd_declarations: Sequence[str], sampler: bool = True) -> str:
    lines, used = _lines(program)
    inputs = [s.name for s in program.inputs]
    params = list(program.param_names)
    return render(
        "kernel_program.c.j2",
        arg_decl=", ".join(f"double {name}" for name in inputs + params) or "void",
        call_uniform=", ".join([f"in_{name}[j]" for name in inputs] + [f"pu_{name}" for name in params]),
        call_per_element=", ".join([f"in_{name}[j]" for name in inputs] + [f"par_{name}[j]" for name in params]),
        call_sample=", ".join([f"st_{name}" for name in inputs] + [f"pu_{name}" for name in params]),
        title=f"{program.name}: array kernel",
        version=__version__,
        header=program.header,
        inputs=[s.name for s in program.inputs],
        params=list(program.param_names),
        unused_params=[name for name in program.param_names if name not in used],
        unused_inputs=[s.name for s in program.inputs if s.name not in used],
        outputs=program.outputs,
        lines=lines,
        simd_decls=list(simd_declarations),
        sampler=sampler,
    )
