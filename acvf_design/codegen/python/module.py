"""The Python backends: a standalone NumPy module (needs NumPy only) and a scalar ``math`` module, imported from the cache."""

from __future__ import annotations

import hashlib
import importlib.util
from collections.abc import Callable
from functools import lru_cache
from types import ModuleType

from acvf_design.codegen.common import straight_line
from acvf_design.codegen.python.printer import PythonMathPrinter, PythonNumpyPrinter
from acvf_design.codegen.templating import render
from acvf_design.fileio import atomic_write_text, cache_dir
from acvf_design.program import Program
from acvf_design.version import __version__

_LOADED: dict[str, ModuleType] = {}


def python_function_name(program: Program) -> str:
    """``acvf_guidance`` is printed as ``guidance``; other names lose the ``acvf_`` prefix too."""
    return program.name.removeprefix("acvf_")


def numpy_source(program: Program, title: str | None = None, module: str = "numpy", flight: Program | None = None) -> str:
    """Source of a Python module defining the program as a function of NumPy arrays (or of floats).

    ``module="math"`` prints a scalar version on the standard library, for fast single runs.
    ``flight`` (a :func:`~acvf_design.codegen.flight.flight_program`) adds ``command(...)``, the
    flight-stack outputs with a ``"status"`` word (NumPy module only).
    The output is deterministic: the same program gives byte-identical text.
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


def load_source(source: str, label: str = "program") -> ModuleType:
    """Import generated module ``source`` from the cache folder (written once, keyed by its hash)."""
    digest = hashlib.sha256(source.encode("utf-8")).hexdigest()[:20]
    if digest in _LOADED:
        return _LOADED[digest]
    path = cache_dir() / f"{label}_{digest}.py"
    if not path.exists() or path.read_text(encoding="utf-8") != source:
        atomic_write_text(path, source)
    spec = importlib.util.spec_from_file_location(f"acvf_generated_{label}_{digest}", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    _LOADED[digest] = module
    return module


@lru_cache(maxsize=128)
def python_function(program: Program, module: str = "numpy") -> Callable[..., dict]:
    """The program's generated NumPy (or, with ``module="math"``, scalar) function, imported in this process.

    Memoised per (program, module): printing a long program (a parametric curve's projection) is slow,
    and every simulation loads its law. Callers use :func:`acvf_design.codegen.load.load_program`.
    """
    loaded = load_source(numpy_source(program, module=module), label=module)
    return getattr(loaded, python_function_name(program))
