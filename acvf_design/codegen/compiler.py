"""Compile generated C at run time into a shared library, cached by the hash of source, flags and machine.

The C compiler is ``$ACVF_CC`` or the first of ``cc``, ``gcc``, ``clang`` on ``PATH``. Libraries live
in ``cache_dir()/kernels`` named by a digest of everything that changes the machine code (source,
flags, compiler version, CPU), and are written atomically; a per-library lock file makes processes that
need the same library at once build it once (the others wait and load it). Each build records the
SHA-256 of the library's bytes beside it (``NAME.so.sha256``); a library whose bytes do not match its
record, or that has none, is never loaded but built again. They are
loaded with :mod:`ctypes`, whose foreign calls release the GIL, so Python threads run them in parallel.

Flags: ``-O2 -fno-math-errno -ffp-contract=off -fopenmp-simd`` (``-O3`` is no faster on these kernels and
builds slower). No fast-math: every operation is
IEEE and in the source's order (``-ffp-contract=off`` forbids fused multiply-adds, which would round
differently from NumPy). ``-fno-math-errno`` only drops ``errno`` updates, which no result depends on.
On x86-64 glibc the vector variants of libm (libmvec) are declared so that ``omp simd`` loops call
them; a probe checks once that they load and agree with the scalar functions, else they are left out.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import math
import os
import platform
import shutil
import subprocess
import tempfile
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

from acvf_design.errors import AcvfError
from acvf_design.fileio import atomic_write_text, cache_dir

#: Flags of the batched kernels (:attr:`Toolchain.native_flags` are added where ``native`` is true).
KERNEL_FLAGS = ("-O2", "-fno-math-errno", "-ffp-contract=off", "-fopenmp-simd")
#: Flags of the scalar-C baseline of ``acvf bench``: plain ``-O3``.
BASELINE_FLAGS = ("-O3",)
_COMMON = ("-std=gnu99", "-fPIC", "-shared")

#: libm functions with vector variants in glibc's libmvec (2.35 and later), one or two arguments.
VECTOR_MATH_1 = (
    "sin",
    "cos",
    "tan",
    "exp",
    "log",
    "expm1",
    "log1p",
    "asin",
    "acos",
    "atan",
    "sinh",
    "cosh",
    "tanh",
    "asinh",
    "acosh",
    "atanh",
    "cbrt",
    "exp2",
    "log2",
    "log10",
)
VECTOR_MATH_2 = ("atan2", "pow", "hypot")
#: The older set (glibc 2.22-2.34).
VECTOR_MATH_OLD = ("sin", "cos", "exp", "log")


class CompilerUnavailable(AcvfError, RuntimeError):
    """No working C compiler (or a build failed): ``backend="auto"`` falls back to NumPy, ``"compiled"`` reports it.

    Parameters
    ----------
    *args
        The message (one line), as for :class:`Exception`.

    Examples
    --------
    >>> from acvf_design.errors import AcvfError
    >>> try:
    ...     raise CompilerUnavailable("no C compiler found (set ACVF_CC, or install gcc or clang)")
    ... except AcvfError as error:
    ...     print(isinstance(error, RuntimeError), error)
    True no C compiler found (set ACVF_CC, or install gcc or clang)
    """


@dataclass(frozen=True)
class Toolchain:
    """A C compiler and what it can do on this machine.

    Attributes
    ----------
    cc
        The compiler executable.
    version
        First line of ``cc --version`` (part of the cache key).
    machine
        CPU architecture and model (part of the cache key, since ``-march=native`` depends on it).
    vector_math
        libm functions whose libmvec variants the kernels may call (empty where there are none).
    native_flags
        The flags for this CPU that the compiler accepts (``-march=native`` and, on x86-64,
        ``-mprefer-vector-width=512``; empty where it accepts neither).

    Examples
    --------
    >>> tc = Toolchain("gcc", "gcc (GCC) 12.2.0", "x86_64", vector_math=("sin", "cos", "exp"))
    >>> tc.simd_flags()
    ('-fno-builtin-sin', '-fno-builtin-cos', '-fno-tree-sink')
    >>> Toolchain("cc", "cc 1.0", "aarch64").simd_flags()
    ()
    """

    cc: str
    version: str
    machine: str
    vector_math: tuple[str, ...] = field(default=())
    native_flags: tuple[str, ...] = field(default=())

    def simd_flags(self) -> tuple[str, ...]:
        """Extra flags where vector math is used (GCC), none of which changes a result.

        ``-fno-builtin-sin/cos``: no ``sincos`` fusion (GCC turns it into a complex ``cexpi`` that it
        cannot vectorise). ``-fno-tree-sink``: the RK4 stages stay out of the branch of the
        ``alive ? new : old`` select, where their vector calls could not be predicated.
        """
        if not self.vector_math:
            return ()
        return tuple(f"-fno-builtin-{name}" for name in ("sin", "cos") if name in self.vector_math) + ("-fno-tree-sink",)

    def simd_declarations(self) -> list[str]:
        """C declarations that give ``omp simd`` loops the vector variants of :attr:`vector_math`."""
        decls = []
        for name in self.vector_math:
            args = "double, double" if name in VECTOR_MATH_2 else "double"
            decls.append(f'double {name}({args}) __attribute__((const, __simd__("notinbranch")));')
        return decls


def _cpu_identity() -> str:
    model = ""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as handle:
            for line in handle:
                if line.startswith(("model name", "flags")):
                    model += line.split(":", 1)[1].strip() + ";"
                if line.startswith("flags"):
                    break
    except OSError:
        pass
    return f"{platform.machine()}|{hashlib.sha256(model.encode()).hexdigest()[:16]}"


def _find_cc() -> str | None:
    explicit = os.environ.get("ACVF_CC")
    if explicit is not None:
        return shutil.which(explicit) if explicit else None
    for name in ("cc", "gcc", "clang"):
        found = shutil.which(name)
        if found:
            return found
    return None


def _run(cmd: list[str], cwd: str | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=300, check=False)


_PROBE = """
#include <math.h>
{decls}
void probe(long n, const double *restrict a, const double *restrict b, double *restrict out)
{{
#pragma omp simd
    for (long i = 0; i < n; ++i)
        out[i] = {expr};
}}
"""


#: The CPU-specific flag sets :func:`_probe_native_flags` tries, longest first (a saved toolchain record may name only these).
_NATIVE_CANDIDATES = (("-march=native", "-mprefer-vector-width=512"), ("-march=native",))
_NATIVE_FLAG_SETS = (*_NATIVE_CANDIDATES, ())
_VECTOR_MATH_SETS = (VECTOR_MATH_1 + VECTOR_MATH_2, VECTOR_MATH_OLD, ())


def _probe_native_flags(cc: str) -> tuple[str, ...]:
    """The longest of the candidate CPU-specific flag sets that ``cc`` builds a shared library with."""
    candidates = [flags for flags in _NATIVE_CANDIDATES if "-mprefer-vector-width=512" not in flags or platform.machine() in ("x86_64", "AMD64")]
    with tempfile.TemporaryDirectory(prefix="acvf_probe_") as tmp:
        src, lib = Path(tmp) / "flags.c", Path(tmp) / "flags.so"
        src.write_text("double acvf_probe(double x) { return 2.0 * x; }\n", encoding="utf-8")
        for flags in candidates:
            if _run([cc, *_COMMON, *KERNEL_FLAGS, *flags, str(src), "-o", str(lib)]).returncode == 0:
                return flags
    return ()


def _probe_vector_math(cc: str, names: tuple[str, ...], native: tuple[str, ...] = ()) -> bool:
    """Whether an ``omp simd`` loop calling the libmvec variants of ``names`` builds, loads and agrees with libm."""
    decls = Toolchain(cc, "", "", names).simd_declarations()
    terms = []
    for name in names:
        if name in VECTOR_MATH_2:
            terms.append(f"{name}(a[i], b[i])")
        elif name in ("acosh",):
            terms.append(f"{name}(1.0 + b[i])")
        elif name in ("log", "log1p", "log2", "log10"):
            terms.append(f"{name}(b[i])")
        else:
            terms.append(f"{name}(0.5 * a[i])")
    source = _PROBE.format(decls="\n".join(decls), expr=" + ".join(terms))
    with tempfile.TemporaryDirectory(prefix="acvf_probe_") as tmp:
        src, lib = Path(tmp) / "probe.c", Path(tmp) / "probe.so"
        src.write_text(source, encoding="utf-8")
        result = _run([cc, *_COMMON, *KERNEL_FLAGS, *native, str(src), "-o", str(lib), "-lm"])
        if result.returncode != 0:
            return False
        try:
            handle = ctypes.CDLL(str(lib))
        except OSError:
            return False
        n = 64
        arr = ctypes.c_double * n
        a = arr(*[0.3 + 0.01 * i for i in range(n)])
        b = arr(*[0.5 + 0.02 * i for i in range(n)])
        out = arr()
        handle.probe(ctypes.c_long(n), a, b, out)
        fns = {name: getattr(math, name, None) for name in names}
        fns["exp2"] = lambda v: 2.0**v
        fns["cbrt"] = lambda v: math.copysign(abs(v) ** (1.0 / 3.0), v)
        for i in range(n):
            expected = 0.0
            for name in names:
                fn = fns[name]
                if name in VECTOR_MATH_2:
                    expected += fn(a[i], b[i])
                elif name == "acosh":
                    expected += fn(1.0 + b[i])
                elif name in ("log", "log1p", "log2", "log10"):
                    expected += fn(b[i])
                else:
                    expected += fn(0.5 * a[i])
            if not math.isclose(out[i], expected, rel_tol=1e-12, abs_tol=1e-12):
                return False
    return True


@lru_cache(maxsize=1)
def toolchain() -> Toolchain:
    """The compiler of this machine, its version and its vector-math support (probed once, then cached on disk).

    Returns
    -------
    Toolchain
        The compiler and what it can do; ``$ACVF_VECTOR_MATH=0`` leaves the vector math out.

    Raises
    ------
    CompilerUnavailable
        If there is no C compiler, or it cannot build a shared library.

    Examples
    --------
    >>> not compiler_available() or toolchain() is toolchain()
    True
    """
    cc = _find_cc()
    if cc is None:
        raise CompilerUnavailable("no C compiler found (set ACVF_CC, or install gcc or clang)")
    result = _run([cc, "--version"])
    if result.returncode != 0:
        raise CompilerUnavailable(f"{cc} --version failed: {result.stderr.strip()[:200]}")
    version = result.stdout.splitlines()[0].strip() if result.stdout else cc
    machine = _cpu_identity()
    key = hashlib.sha256(f"{cc}|{version}|{machine}|{KERNEL_FLAGS}".encode()).hexdigest()[:20]
    record = cache_dir() / "kernels" / f"toolchain_{key}.json"
    try:
        saved = json.loads(record.read_text(encoding="utf-8"))
        vector_math, native = tuple(saved["vector_math"]), tuple(saved["native_flags"])
        if vector_math not in _VECTOR_MATH_SETS or native not in _NATIVE_FLAG_SETS:
            raise ValueError("not a set this module probes")  # flags are passed to the compiler: only known ones
    except (OSError, ValueError, KeyError, TypeError):
        native = _probe_native_flags(cc)
        vector_math = ()
        gcc = "clang" not in version.lower() and ("gcc" in version.lower() or "free software foundation" in result.stdout.lower())
        if gcc and platform.machine() in ("x86_64", "AMD64") and platform.system() == "Linux":
            for names in (VECTOR_MATH_1 + VECTOR_MATH_2, VECTOR_MATH_OLD):
                if _probe_vector_math(cc, names, native):
                    vector_math = names
                    break
        info = {"cc": cc, "version": version, "machine": machine, "vector_math": list(vector_math), "native_flags": list(native)}
        atomic_write_text(record, json.dumps(info))
    if os.environ.get("ACVF_VECTOR_MATH", "1") == "0":
        vector_math = ()
    return Toolchain(cc, version, machine, vector_math, native)


def kernel_flags(native: bool = True, vector_math: bool = True) -> tuple[str, ...]:
    """Flags of the vectorised kernels on this toolchain.

    Without ``-march=native`` GCC vectorises for SSE2 only, which does not pay on these kernels; with
    it the loops use the CPU's widest vectors and libmvec's variants (``acvf bench`` measures both).

    Parameters
    ----------
    native
        Add :attr:`Toolchain.native_flags` (the flags for this CPU).
    vector_math
        Add :meth:`Toolchain.simd_flags` (where libmvec's variants are used).

    Returns
    -------
    tuple of str
        :data:`KERNEL_FLAGS` and the extras.

    Raises
    ------
    CompilerUnavailable
        Without a working C compiler.

    Examples
    --------
    >>> not compiler_available() or kernel_flags(native=False, vector_math=False) == KERNEL_FLAGS
    True
    """
    tc = toolchain()
    extra = tc.native_flags if native else ()
    return KERNEL_FLAGS + (tc.simd_flags() if vector_math else ()) + extra


def default_threads() -> int:
    """Threads for the kernels: ``$ACVF_THREADS`` or the CPUs this process may use.

    Returns
    -------
    int
        At least 1.

    Examples
    --------
    >>> default_threads() >= 1
    True
    """
    value = os.environ.get("ACVF_THREADS")
    if value:
        try:
            return max(1, int(value))
        except ValueError:
            pass
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def compiler_available() -> bool:
    """Whether a C compiler is usable here (the first call probes it).

    Returns
    -------
    bool
        False where :func:`toolchain` raises :class:`CompilerUnavailable`.

    Examples
    --------
    >>> isinstance(compiler_available(), bool)
    True
    """
    try:
        toolchain()
    except CompilerUnavailable:
        return False
    return True


_LOADED: dict[str, ctypes.CDLL] = {}


def build_library(source: str, flags: tuple[str, ...], label: str = "kernel") -> ctypes.CDLL:
    """Compile ``source`` with ``flags`` into a cached shared library and load it.

    Parameters
    ----------
    source
        Complete C translation unit.
    flags
        Optimisation flags (``-std=gnu99 -fPIC -shared`` are added).
    label
        Prefix of the cached file name.

    Returns
    -------
    ctypes.CDLL
        The loaded library (the same object for the same source and flags within a process).

    Raises
    ------
    CompilerUnavailable
        If there is no compiler or the build fails (the compiler's message is included).

    Examples
    --------
    >>> source = "double acvf_twice(double x) { return 2.0 * x; }"
    >>> if compiler_available():
    ...     import ctypes
    ...     twice = build_library(source, ("-O2",), label="example").acvf_twice
    ...     twice.restype, twice.argtypes = ctypes.c_double, [ctypes.c_double]
    ...     print(twice(1.5))
    ... else:
    ...     print(3.0)
    3.0
    """
    digest = _library_key(source, flags)
    if digest in _LOADED:
        return _LOADED[digest]
    tc = toolchain()
    lib = library_path(source, flags, label)
    folder = lib.parent
    folder.mkdir(parents=True, exist_ok=True)
    if not library_verified(lib, digest):
        with _build_lock(folder / f".{label}_{digest}.lock"):
            if not library_verified(lib, digest):  # another process may have built it while this one waited
                _compile(tc, source, flags, folder / f"{label}_{digest}.c", lib)
                _record_library(lib, digest)
    handle = ctypes.CDLL(str(lib))
    _LOADED[digest] = handle
    return handle


def _library_key(source: str, flags: tuple[str, ...]) -> str:
    tc = toolchain()
    return hashlib.sha256("\0".join([source, *flags, tc.cc, tc.version, tc.machine]).encode()).hexdigest()[:24]


def library_path(source: str, flags: tuple[str, ...], label: str = "kernel") -> Path:
    """Where :func:`build_library` keeps the library of ``source`` built with ``flags`` (``cache_dir()/kernels/LABEL_KEY.so``).

    Parameters
    ----------
    source, flags, label
        As for :func:`build_library`.

    Returns
    -------
    Path
        The library's path (it need not exist); the key is a digest of the source, the flags and the toolchain.

    Raises
    ------
    CompilerUnavailable
        If there is no C compiler.

    Examples
    --------
    >>> source = "double acvf_twice(double x) { return 2.0 * x; }"
    >>> if compiler_available():
    ...     lib = library_path(source, ("-O2",), label="example")
    ...     print(lib.parent.name, lib.name.startswith("example_"), lib.suffix)
    ... else:
    ...     print("kernels True .so")
    kernels True .so
    """
    return cache_dir() / "kernels" / f"{label}_{_library_key(source, flags)}.so"


def library_record(lib: Path) -> Path:
    """The file beside ``lib`` that records the SHA-256 of its bytes and the key that names it (``NAME.so.sha256``).

    Parameters
    ----------
    lib
        A cached shared library.

    Returns
    -------
    Path
        The record's path.

    Examples
    --------
    >>> from pathlib import Path
    >>> library_record(Path("kernels/program_0123.so")).name
    'program_0123.so.sha256'
    """
    return lib.with_name(lib.name + ".sha256")


def _file_sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _record_library(lib: Path, key: str) -> None:
    atomic_write_text(library_record(lib), json.dumps({"sha256": _file_sha256(lib), "key": key}) + "\n")


def library_verified(lib: Path, key: str) -> bool:
    """Whether ``lib`` exists and its bytes are those its record (:func:`library_record`) says were built under ``key``.

    Parameters
    ----------
    lib
        A cached shared library.
    key
        The digest of the source, flags and toolchain that names it.

    Returns
    -------
    bool
        False where the library or its record is missing, the record is unreadable or names another
        key, or the bytes differ: such a library must not be loaded.

    Examples
    --------
    >>> import hashlib
    >>> import json
    >>> import tempfile
    >>> from pathlib import Path
    >>> with tempfile.TemporaryDirectory() as folder:
    ...     lib = Path(folder) / "kernel_0123.so"
    ...     _ = lib.write_bytes(b"not really a library")
    ...     before = library_verified(lib, "0123")  # no record yet
    ...     record = {"sha256": hashlib.sha256(lib.read_bytes()).hexdigest(), "key": "0123"}
    ...     _ = library_record(lib).write_text(json.dumps(record))
    ...     print(before, library_verified(lib, "0123"), library_verified(lib, "4567"))
    False True False
    """
    try:
        record = json.loads(library_record(lib).read_text(encoding="utf-8"))
        return isinstance(record, dict) and record.get("key") == key and record.get("sha256") == _file_sha256(lib)
    except (OSError, ValueError, UnicodeDecodeError):
        return False


@contextmanager
def _build_lock(path: Path) -> Iterator[None]:
    """Hold an exclusive lock on ``path`` (POSIX ``flock``), so that processes needing the same library build it once."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: concurrent builds are still safe, only repeated
        yield
        return
    with open(path, "a", encoding="utf-8") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def _compile(tc: Toolchain, source: str, flags: tuple[str, ...], src: Path, lib: Path) -> None:
    """Write ``source`` to ``src`` and compile it into ``lib`` (atomically: a temporary file, then a rename)."""
    atomic_write_text(src, source)
    fd, tmp = tempfile.mkstemp(prefix=f".{lib.name}.", suffix=".tmp", dir=lib.parent)
    os.close(fd)
    try:
        result = _run([tc.cc, *_COMMON, *flags, str(src), "-o", tmp, "-lm"])
        if result.returncode != 0:
            raise CompilerUnavailable(f"{tc.cc} failed on {src}: {result.stderr.strip()[:2000]}")
        os.replace(tmp, lib)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


_WARNED: set[str] = set()


def warn_fallback(reason: str) -> None:
    """Warn once per reason, in one line, that the NumPy path is used instead of a compiled kernel.

    Parameters
    ----------
    reason
        Why no compiled kernel is used (its whitespace is collapsed to single spaces).

    Examples
    --------
    >>> import warnings
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     warn_fallback("an example reason")
    ...     warn_fallback("an example reason")
    >>> [str(w.message) for w in caught]
    ['acvf: compiled kernels unavailable (an example reason); using the NumPy path']
    """
    if reason in _WARNED:
        return
    _WARNED.add(reason)
    message = f"acvf: compiled kernels unavailable ({' '.join(reason.split())}); using the NumPy path"
    # warn_explicit with no source line: the warning prints as exactly one line
    warnings.warn_explicit(message, RuntimeWarning, filename="acvf_design.codegen.compiler", lineno=0)


__all__ = [
    "BASELINE_FLAGS",
    "KERNEL_FLAGS",
    "CompilerUnavailable",
    "Toolchain",
    "build_library",
    "compiler_available",
    "default_threads",
    "kernel_flags",
    "library_path",
    "library_record",
    "library_verified",
    "toolchain",
    "warn_fallback",
]
