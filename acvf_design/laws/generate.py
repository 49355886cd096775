"""The files ``acvf derive --out`` writes: generated Python and C, and the derivation in LaTeX."""

from __future__ import annotations

from acvf_design.codegen.c99.source import c_sources
from acvf_design.codegen.python.module import numpy_source
from acvf_design.laws import REQUIRED_OUTPUTS
from acvf_design.laws.derive import Derivation


def generated_files(derivation: Derivation) -> dict[str, str]:
    """``{file name: text}`` for ``guidance.py``, ``guidance.c``, ``guidance.h`` and ``derivation.md``.

    The C files carry exactly the ``acvf_terms`` fields of the contract in ``docs/conventions.md``;
    the Python module also returns the law's extra terms (``e_dot``, ``omega``, ...).
    All text is produced before anything is written, and is byte-identical for the same input.
    """
    title = f"Guidance law '{derivation.law.name}' on the path {derivation.spec.text}"
    # curves add their state and flags (w_star, guard, ...) to the C contract's fields
    c_program = derivation.program.subset(REQUIRED_OUTPUTS + derivation.geometry.extra_outputs())
    c_text, h_text = c_sources(c_program, header_file="guidance.h", title=title)
    return {
        "guidance.py": numpy_source(derivation.program, title=title),
        "guidance.c": c_text,
        "guidance.h": h_text,
        "derivation.md": derivation.markdown(),
    }
