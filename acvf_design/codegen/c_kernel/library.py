"""A compiled kernel evaluating every output of a :class:`~acvf_design.program.Program` over arrays.

:class:`ProgramKernel` is a drop-in for the generated NumPy function of the same program
(:func:`acvf_design.codegen.load.load_program`): ``kernel(x, y, chi, v_g, **params)``
returns ``{output: array}``, broadcasting its arguments, and agrees with NumPy to rounding. The
elements are split across threads (ctypes releases the GIL); the loop over elements is vectorised.
"""

from __future__ import annotations

import ctypes
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np

from acvf_design.codegen.c_kernel.compiler import build_library, default_threads, kernel_flags, toolchain
from acvf_design.codegen.c_kernel.source import program_source
from acvf_design.program import Program

#: Elements below which one thread evaluates everything (thread start-up costs more than it saves).
PARALLEL_MIN = 16384

_EVAL_ARGTYPES = [ctypes.c_long, ctypes.c_long, ctypes.POINTER(ctypes.c_void_p), ctypes.POINTER(ctypes.c_void_p), ctypes.c_int]
_EVAL_ARGTYPES.append(ctypes.POINTER(ctypes.c_void_p))
_SAMPLE_ARGTYPES = [ctypes.c_long, ctypes.c_long, ctypes.c_uint64] + [ctypes.POINTER(ctypes.c_double)] * 3 + [ctypes.c_long]
_SAMPLE_ARGTYPES.append(ctypes.POINTER(ctypes.c_double))


class ProgramKernel:
    """The compiled array kernel of ``program``.

    Parameters
    ----------
    program
        Any straight-line program (inputs, parameters, outputs).
    native
        Compile for this CPU (``-march=native``).
    sampler
        Include :meth:`sample_max` (most of the build time: without it the library builds about six times
        faster, for callers that only evaluate, such as a flight's guidance).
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

    ``sampler=False`` asks only for evaluation: a kernel with the sampler already built here serves too.
    """
    kernel = _PROGRAM_KERNELS.get((program, native, True))
    if kernel is None and not sampler:
        kernel = _PROGRAM_KERNELS.get((program, native, False))
    if kernel is None:
        kernel = ProgramKernel(program, native, sampler)
        _PROGRAM_KERNELS[(program, native, sampler)] = kernel
    return kernel


def kernel_built(program: Program) -> bool:
    """Whether this process has already built a native kernel of ``program`` (with or without the sampler)."""
    return (program, True, True) in _PROGRAM_KERNELS or (program, True, False) in _PROGRAM_KERNELS


def check_backend(backend: str) -> None:
    """``backend`` must be ``"auto"``, ``"numpy"`` or ``"compiled"``."""
    from acvf_design.errors import ParameterError

    if backend not in ("auto", "numpy", "compiled"):
        raise ParameterError(f"backend must be 'auto', 'numpy' or 'compiled', got {backend!r}")
