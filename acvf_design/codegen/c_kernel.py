"""The compiled kernels: the batched RK4 closed loop and the array evaluation of a program, in C.

The straight-line code is exactly what the C99 backend prints for the same program (same
common-subexpression pass, same printer); only the loops around it are new. Printed sources are kept
on disk in ``cache_dir()/kernel_sources``, keyed by the program, the arguments and a digest of the
printer and templates; an entry is used only if its checksum and key match.

:class:`ProgramKernel` is a drop-in for the generated NumPy function of the same program
(:func:`acvf_design.codegen.load.load_program`): ``kernel(x, y, chi, v_g, **params)``
returns ``{output: array}``, broadcasting its arguments, and agrees with NumPy to rounding. The
elements are split across threads (ctypes releases the GIL); the loop over elements is vectorised.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import platform
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from functools import lru_cache
from pathlib import Path
from typing import Any

import jinja2
import numpy as np
import sympy as sp

from acvf_design.codegen import expr_store
from acvf_design.codegen.c99 import printer as c99_printer
from acvf_design.codegen.c99.printer import C99Printer
from acvf_design.codegen.compiler import build_library, default_threads, kernel_flags, toolchain
from acvf_design.codegen.straight_line import straight_line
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


#: The third state of a closed loop: the course, or the heading in the heading form (a wind at or above the airspeed).
ANGLES = ("chi", "psi")
#: The bank states a closed loop with roll dynamics integrates: ``(input, rate output)`` pairs in state order
#: (the bank φ, then the Padé delay's state); a program has the first one or both.
ROLL_STATES = (("bank", "bank_dot"), ("bank_delay", "bank_delay_dot"))


def batch_arrays(stateful: bool = False, bank_states: Sequence[str] = (), angle: str = "chi") -> tuple[str, ...]:
    """Arrays of the batched kernel in pointer order: :data:`BATCH_ARRAYS`, :data:`STATE_ARRAY` when ``stateful``, then the bank states.

    Parameters
    ----------
    stateful
        Whether the program carries a caller-owned state (:func:`is_stateful_program`).
    bank_states
        The integrated bank states of a program with roll dynamics (:func:`bank_states`), in order.
    angle
        The third state: ``"chi"`` (the course) or, in the heading form, ``"psi"`` (the heading).

    Returns
    -------
    tuple of str
        The array names.

    Examples
    --------
    >>> batch_arrays(stateful=True)[-2:]
    ('sat_count', 'w')
    >>> batch_arrays(bank_states=("bank",))[-1]
    'bank'
    """
    arrays = BATCH_ARRAYS if angle == "chi" else tuple(angle if name == "chi" else name for name in BATCH_ARRAYS)
    return arrays + ((STATE_ARRAY,) if stateful else ()) + tuple(bank_states)


def _layout(program: Program) -> tuple[bool, tuple[str, ...]] | None:
    """``(stateful, bank state names)`` of a closed-loop program a batch kernel runs, ``None`` for another program."""
    inputs = tuple(s.name for s in program.inputs)
    outputs = tuple(program.outputs)
    angle = inputs[2] if len(inputs) > 2 and inputs[2] in ANGLES else "chi"
    expected = tuple(f"{angle}_dot" if name == "chi_dot" else name for name in BATCH_OUTPUTS)
    if inputs[:3] != ("x", "y", angle) or outputs[: len(BATCH_OUTPUTS)] != expected:
        return None
    stateful = inputs[3:4] == (STATE_INPUT,)
    if stateful != (outputs[len(BATCH_OUTPUTS) : len(BATCH_OUTPUTS) + 1] == (STATE_OUTPUT,)):
        return None
    banks = inputs[3 + stateful :]
    rates = outputs[len(BATCH_OUTPUTS) + stateful :]
    expected = ROLL_STATES[: len(banks)]
    if len(banks) > len(ROLL_STATES) or banks != tuple(n for n, _ in expected) or rates != tuple(r for _, r in expected):
        return None
    return stateful, banks


def is_stateful_program(program: Program) -> bool:
    """Whether a closed-loop program carries a caller-owned state (input ``w_prev`` after ``chi``, output ``w_star``).

    Parameters
    ----------
    program
        A closed-loop program.

    Returns
    -------
    bool
        True for the closed loop of a parametric curve.

    Examples
    --------
    >>> import sympy as sp
    >>> from acvf_design.program import Program
    >>> x, d = sp.symbols("x d", real=True)
    >>> program = Program("acvf_double", (x,), (), ((d, 2 * x),), ("d",))
    >>> is_stateful_program(program)
    False
    """
    layout = _layout(program)
    return bool(layout and layout[0])


def bank_states(program: Program) -> tuple[str, ...]:
    """The bank states a closed-loop program integrates (inputs from :data:`ROLL_STATES`): ``()`` for an instantaneous bank.

    Parameters
    ----------
    program
        A closed-loop program.

    Returns
    -------
    tuple of str
        ``()``, ``("bank",)`` or ``("bank", "bank_delay")``.

    Examples
    --------
    >>> import sympy as sp
    >>> from acvf_design.program import Program
    >>> x, y, chi, bank = sp.symbols("x y chi bank", real=True)
    >>> outputs = BATCH_OUTPUTS + ("bank_dot",)
    >>> steps = tuple((sp.Symbol(name, real=True), sp.Integer(0)) for name in outputs)
    >>> bank_states(Program("acvf_lagged", (x, y, chi, bank), (), steps, outputs))
    ('bank',)
    """
    layout = _layout(program)
    return layout[1] if layout else ()


#: Cases per block of the vectorised kernel: its arrays (about 27 doubles a case) stay in L1.
BLOCK = 64


class KernelPrinter(C99Printer):
    """The C99 backend's printer, with ``Min``/``Max`` as NaN-propagating selects (``acvf_min``/``acvf_max``).

    libm's ``fmin``/``fmax`` drop a NaN argument and are calls that stop vectorisation; the selects
    vectorise and propagate NaN as NumPy's ``minimum``/``maximum`` do, so a case that goes undefined
    is reported as failed on both paths.

    Parameters
    ----------
    settings
        SymPy printer settings (see :class:`sympy.printing.c.C99CodePrinter`).
    precision
        ``"double"`` or ``"float"`` (see :class:`~acvf_design.codegen.c99.printer.C99Printer`).

    Examples
    --------
    >>> import sympy as sp
    >>> x, y = sp.symbols("x y", real=True)
    >>> KernelPrinter().doprint(sp.Max(x, y, 0.5)), KernelPrinter().doprint(sp.sign(x))
    ('acvf_max(0.5, acvf_max(x, y))', 'acvf_sign(x)')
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
    codegen = Path(__file__).resolve().parent
    files = [Path(__file__).resolve(), Path(c99_printer.__file__).resolve(), codegen / "straight_line.py", codegen / "templating.py"]
    files += [codegen / "templates" / name for name in ("kernel_batch.c.j2", "kernel_program.c.j2")]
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
    """The batched RK4 kernel of a closed-loop program, as C source (kept on disk by its key).

    ``simd=False`` gives the scalar baseline: one case integrated at a time, no vector pragmas. A stateful
    program (inputs ``x, y, chi, w_prev``, outputs ending in ``w_star``) gets the per-case array ``w``
    (:func:`batch_arrays`), carried after each sample's first stage as :meth:`acvf_design.sim.loop.ClosedLoop.step` does.

    Parameters
    ----------
    program
        A closed-loop program with outputs :data:`BATCH_OUTPUTS` (and ``w_star`` after input ``w_prev``).
    simd
        Vectorise across cases (``omp simd`` blocks of ``block`` cases).
    simd_declarations
        The vector-math declarations of the toolchain (:meth:`~acvf_design.codegen.compiler.Toolchain.simd_declarations`).
    block
        Cases per vectorised block.

    Returns
    -------
    str
        The C translation unit.

    Raises
    ------
    ValueError
        If the program's outputs are not those of a closed loop.

    Examples
    --------
    >>> import sympy as sp
    >>> from acvf_design.program import Program
    >>> x, y, chi = sp.symbols("x y chi", real=True)
    >>> steps = tuple((sp.Symbol(name, real=True), sp.Integer(0)) for name in BATCH_OUTPUTS)
    >>> source = batch_source(Program("acvf_still", (x, y, chi), (), steps, BATCH_OUTPUTS))
    >>> "acvf_still: batched RK4 kernel" in source
    True
    """
    if _layout(program) is None:
        raise ValueError(
            f"a batch kernel needs outputs {BATCH_OUTPUTS} (then w_star after input w_prev, then the bank states' rates), got {program.outputs}"
        )
    options: list[object] = [bool(simd), list(simd_declarations), int(block)]
    return _cached_source("batch", program, options, lambda: _batch_source(program, simd, simd_declarations, block))


def _batch_source(program: Program, simd: bool, simd_declarations: Sequence[str], block: int) -> str:
    lines, used = _lines(program)
    stateful, banks = _layout(program)  # type: ignore[misc]
    angle = program.inputs[2].name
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
        arrays=batch_arrays(stateful, banks, angle),
        angle=angle,
        stateful=stateful,
        banks=[{"name": name, "rate": rate} for name, rate in ROLL_STATES[: len(banks)]],
        simd=simd,
        simd_decls=list(simd_declarations) if simd else [],
        block=block,
    )


def program_source(program: Program, simd_declarations: Sequence[str] = (), sampler: bool = True) -> str:
    """C source of a kernel evaluating every output of ``program`` over arrays (kept on disk by its key).

    Parameters
    ----------
    program
        Any straight-line program.
    simd_declarations
        The vector-math declarations of the toolchain.
    sampler
        Add ``acvf_sample_max``, which reduces one output to its maximum over sampled states
        (:meth:`ProgramKernel.sample_max`). Its loop is most of the build: callers that only evaluate
        leave it out.

    Returns
    -------
    str
        The C translation unit.

    Examples
    --------
    >>> import sympy as sp
    >>> from acvf_design.program import Program
    >>> x, d = sp.symbols("x d", real=True)
    >>> program = Program("acvf_double", (x,), (), ((d, 2 * x),), ("d",))
    >>> "acvf_sample_max" in program_source(program, sampler=False)
    False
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


#: Elements below which one thread evaluates everything (thread start-up costs more than it saves).
PARALLEL_MIN = 16384

_EVAL_ARGTYPES = [ctypes.c_long, ctypes.c_long, ctypes.POINTER(ctypes.c_void_p), ctypes.POINTER(ctypes.c_void_p), ctypes.c_int]
_EVAL_ARGTYPES.append(ctypes.POINTER(ctypes.c_void_p))
_SAMPLE_ARGTYPES = [ctypes.c_long, ctypes.c_long, ctypes.c_uint64] + [ctypes.POINTER(ctypes.c_double)] * 3 + [ctypes.c_long]
_SAMPLE_ARGTYPES.append(ctypes.POINTER(ctypes.c_double))


class ProgramKernel:
    """The compiled array kernel of ``program``: called like the generated NumPy function of the same program.

    Parameters
    ----------
    program
        Any straight-line program (inputs, parameters, outputs).
    native
        Compile for this CPU (``-march=native``).
    sampler
        Include :meth:`sample_max` (most of the build time; callers that only evaluate, such as a
        flight's guidance, leave it out).

    Raises
    ------
    CompilerUnavailable
        Without a working C compiler.

    Examples
    --------
    >>> import sympy as sp
    >>> from acvf_design.program import Program
    >>> x, d = sp.symbols("x d", real=True)
    >>> program = Program("acvf_double", (x,), (), ((d, 2 * x),), ("d",))
    >>> from acvf_design.codegen.compiler import compiler_available
    >>> print(ProgramKernel(program, sampler=False)([1.0, 2.5])["d"] if compiler_available() else "[2. 5.]")
    [2. 5.]
    """

    def __init__(self, program: Program, native: bool = True, sampler: bool = True) -> None:
        self.program = program
        self.sampler = sampler
        tc = toolchain()
        self.source = program_source(program, tc.simd_declarations(), sampler=sampler)
        self.flags = kernel_flags(native)
        self.library = build_library(self.source, self.flags, label="program")
        self._eval = self.library.acvf_eval
        self._eval.argtypes = _EVAL_ARGTYPES
        self._eval.restype = None
        self._sample = None
        if sampler:
            self._sample = self.library.acvf_sample_max
            self._sample.argtypes = _SAMPLE_ARGTYPES
            self._sample.restype = None
        expected = len(program.inputs) * 1000000 + len(program.params) * 1000 + len(program.outputs)
        if self.library.acvf_layout() != expected:
            raise RuntimeError("program kernel layout does not match its program")
        self.input_names = tuple(s.name for s in program.inputs)
        self.param_names = program.param_names

    def __call__(self, *inputs: Any, threads: int | None = None, **params: Any) -> dict[str, np.ndarray]:
        """Every output at ``inputs`` (positional, in program order) with ``params`` by name; arrays broadcast."""
        if len(inputs) != len(self.input_names):
            raise TypeError(f"{self.program.name} takes {len(self.input_names)} inputs {self.input_names}, got {len(inputs)}")
        missing = set(self.param_names) - set(params)
        unknown = set(params) - set(self.param_names)
        if missing or unknown:
            raise TypeError(f"{self.program.name} parameters: missing {sorted(missing)}, unknown {sorted(unknown)}")
        values = [np.asarray(v, dtype=float) for v in inputs]
        par = [np.asarray(params[name], dtype=float) for name in self.param_names]
        shape = np.broadcast_shapes(*(v.shape for v in values + par))
        n = int(np.prod(shape)) if shape else 1
        flat_in = [np.ascontiguousarray(np.broadcast_to(v, shape)).reshape(-1) for v in values]
        uniform = all(p.ndim == 0 for p in par)
        flat_par = [
            np.ascontiguousarray(p).reshape(-1) if uniform else np.ascontiguousarray(np.broadcast_to(p, shape)).reshape(-1) for p in par
        ]
        out = [np.empty(n) for _ in self.program.outputs]
        in_ptr = (ctypes.c_void_p * max(1, len(flat_in)))(*[a.ctypes.data for a in flat_in])
        par_ptr = (ctypes.c_void_p * max(1, len(flat_par)))(*[a.ctypes.data for a in flat_par])
        out_ptr = (ctypes.c_void_p * len(out))(*[a.ctypes.data for a in out])
        threads = threads or default_threads()
        fn = self._eval
        if threads <= 1 or n < PARALLEL_MIN:
            fn(0, n, in_ptr, par_ptr, int(uniform), out_ptr)
        else:
            # Thread boundaries on multiples of 64 elements: every element takes the same vector lane
            # (main loop or tail) whatever the number of threads, so the results do not depend on it.
            edges = [min(n, ((n * i // threads) // 64) * 64) for i in range(threads)] + [n]
            with ThreadPoolExecutor(threads) as pool:
                futures = [
                    pool.submit(fn, int(a), int(b), in_ptr, par_ptr, int(uniform), out_ptr)
                    for a, b in zip(edges[:-1], edges[1:], strict=True)
                    if b > a
                ]
                for future in futures:
                    future.result()
        return {name: arr.reshape(shape) for name, arr in zip(self.program.outputs, out, strict=True)}

    def sample_max(
        self,
        target: str,
        box: tuple[tuple[float, float], ...],
        params: dict[str, float],
        count: int,
        start: int = 0,
        seed: int = 0,
        threads: int | None = None,
        chunk: int = 1 << 16,
    ) -> dict[str, Any]:
        """The maximum of output ``target`` over ``count`` states drawn uniformly in ``box`` (one (lo, hi) per input).

        Samples ``start .. start + count - 1`` of a counter-based stream (splitmix64 of ``seed`` and the
        sample number), so the result does not depend on ``chunk`` or ``threads``; memory is constant.
        Returns ``max``, ``argmax`` (sample number), ``state`` (its inputs), ``nonfinite`` and ``positive`` counts.
        """
        if self._sample is None:
            raise RuntimeError("this kernel was built without its sampler (program_kernel(program, sampler=True) has it)")
        if target not in self.program.outputs:
            raise KeyError(target)
        if len(box) != len(self.input_names):
            raise ValueError(f"box needs one (lo, hi) per input {self.input_names}")
        index = self.program.outputs.index(target)
        lo = (ctypes.c_double * len(box))(*[float(b[0]) for b in box])
        hi = (ctypes.c_double * len(box))(*[float(b[1]) for b in box])
        par = (ctypes.c_double * max(1, len(self.param_names)))(*[float(params[name]) for name in self.param_names])
        chunk = max(256, -(-int(chunk) // 256) * 256)  # whole tiles: each sample takes the same vector lane whatever the chunking
        pieces = [(s, min(chunk, start + count - s)) for s in range(start, start + count, chunk)]
        seed_value = int(seed) % (1 << 64)
        width = 4 + len(self.input_names)

        def work(piece: tuple[int, int]) -> list[float]:
            result = (ctypes.c_double * width)()
            self._sample(piece[0], piece[1], seed_value, lo, hi, par, index, result)
            return list(result)

        threads = min(threads or default_threads(), len(pieces))
        if threads <= 1:
            results = [work(p) for p in pieces]
        else:
            with ThreadPoolExecutor(threads) as pool:
                results = list(pool.map(work, pieces))
        best = max((r for r in results if r[1] >= 0), key=lambda r: (r[0], -r[1]), default=None)
        return {
            "max": best[0] if best else None,
            "argmax": int(best[1]) if best else None,
            "state": dict(zip(self.input_names, best[4:], strict=True)) if best else None,
            "nonfinite": int(sum(r[2] for r in results)),
            "positive": int(sum(r[3] for r in results)),
            "samples": int(count),
        }


_PROGRAM_KERNELS: dict[tuple[Program, bool, bool], ProgramKernel] = {}


def program_kernel(program: Program, native: bool = True, sampler: bool = True) -> ProgramKernel:
    """The :class:`ProgramKernel` of ``program``, built once per process (and compiled once per machine).

    Parameters
    ----------
    program
        Any straight-line program.
    native
        Compile for this CPU.
    sampler
        Whether :meth:`ProgramKernel.sample_max` is needed; ``False`` asks only for evaluation, which a
        kernel with the sampler already built here serves too.

    Returns
    -------
    ProgramKernel
        The kernel.

    Raises
    ------
    CompilerUnavailable
        Without a working C compiler.

    Examples
    --------
    >>> import sympy as sp
    >>> from acvf_design.program import Program
    >>> x, d = sp.symbols("x d", real=True)
    >>> program = Program("acvf_double", (x,), (), ((d, 2 * x),), ("d",))
    >>> from acvf_design.codegen.compiler import compiler_available
    >>> not compiler_available() or program_kernel(program, sampler=False) is program_kernel(program, sampler=False)
    True
    """
    kernel = _PROGRAM_KERNELS.get((program, native, True))
    if kernel is None and not sampler:
        kernel = _PROGRAM_KERNELS.get((program, native, False))
    if kernel is None:
        kernel = ProgramKernel(program, native, sampler)
        _PROGRAM_KERNELS[(program, native, sampler)] = kernel
    return kernel


def kernel_built(program: Program) -> bool:
    """Whether this process has already built a native kernel of ``program`` (with or without the sampler).

    Parameters
    ----------
    program
        Any straight-line program.

    Returns
    -------
    bool
        True once :func:`program_kernel` has built it here.

    Examples
    --------
    >>> import sympy as sp
    >>> from acvf_design.program import Program
    >>> x, d = sp.symbols("x d", real=True)
    >>> program = Program("acvf_double", (x,), (), ((d, 2 * x),), ("d",))
    >>> kernel_built(Program("acvf_never_built", (x,), (), ((d, 3 * x),), ("d",)))
    False
    """
    return (program, True, True) in _PROGRAM_KERNELS or (program, True, False) in _PROGRAM_KERNELS


def check_backend(backend: str) -> None:
    """Refuse a kernel backend other than ``"auto"``, ``"numpy"`` or ``"compiled"``.

    Parameters
    ----------
    backend
        The backend asked for.

    Raises
    ------
    ParameterError
        For any other name.

    Examples
    --------
    >>> check_backend("auto")
    >>> check_backend("gpu")
    Traceback (most recent call last):
    ...
    acvf_design.errors.ParameterError: backend must be 'auto', 'numpy' or 'compiled', got 'gpu'
    """
    from acvf_design.errors import ParameterError

    if backend not in ("auto", "numpy", "compiled"):
        raise ParameterError(f"backend must be 'auto', 'numpy' or 'compiled', got {backend!r}")


__all__ = [
    "BATCH_ARRAYS",
    "BATCH_OUTPUTS",
    "ANGLES",
    "ROLL_STATES",
    "BLOCK",
    "STATE_ARRAY",
    "KernelPrinter",
    "ProgramKernel",
    "batch_arrays",
    "batch_source",
    "check_backend",
    "bank_states",
    "is_stateful_program",
    "kernel_built",
    "program_kernel",
    "program_source",
]
