"""Compiled batched kernels generated from the same symbolic law: closed-loop RK4, array evaluation, V̇ sampling.

The law's :class:`~acvf_design.program.Program` is printed as C (the C99 backend's printer) into
loops over structure-of-arrays, compiled at run time with the system C compiler and cached by the
hash of source, flags and machine (:mod:`~acvf_design.kernels.compiler`). The NumPy backend stays
the reference and the fallback.

- :mod:`~acvf_design.kernels.closed_loop` -- model plus law as one program.
- :mod:`~acvf_design.kernels.batch` -- RK4 over many cases with online metrics (``simulate_batch``).
- :mod:`~acvf_design.kernels.program_kernel` -- any program over arrays (``verify``'s evaluator).
- :mod:`~acvf_design.kernels.sampling` -- V̇ maximum over millions of states in constant memory.
- :mod:`~acvf_design.kernels.numba_engine` -- the same loop in numba (measured against, slower).

Environment: ``ACVF_CC`` the C compiler (empty: none, i.e. NumPy only), ``ACVF_THREADS`` the
number of threads, ``ACVF_VECTOR_MATH=0`` libm instead of libmvec in the vectorised loops (slower,
bit-for-bit closer to NumPy), ``ACVF_CACHE_DIR`` where builds are cached.
"""

from .batch import BatchKernel, batch_kernel, compiled_batch, run_batch
from .closed_loop import Unsupported, check_supported, closed_loop_program
from .compiler import CompilerUnavailable, compiler_available, toolchain
from .program_kernel import ProgramKernel, check_backend, program_function, program_kernel
from .sampling import SampleResult, sample_vdot, sampling_program

__all__ = [
    "BatchKernel",
    "CompilerUnavailable",
    "ProgramKernel",
    "SampleResult",
    "Unsupported",
    "batch_kernel",
    "check_backend",
    "check_supported",
    "closed_loop_program",
    "compiled_batch",
    "compiler_available",
    "program_function",
    "program_kernel",
    "run_batch",
    "sample_vdot",
    "sampling_program",
    "toolchain",
]
