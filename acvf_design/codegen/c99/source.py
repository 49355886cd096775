"""The C99 backend: a ``.c``/``.h`` pair with no allocation and no mutable globals."""

from __future__ import annotations

from acvf_design.codegen.c99.printer import C99Printer
from acvf_design.codegen.common import straight_line
from acvf_design.codegen.templating import render
from acvf_design.program import Program
from acvf_design.version import __version__


def c_sources(program: Program, header_file: str = "guidance.h", title: str | None = None) -> tuple[str, str]:
    """The ``(c_source, header_source)`` of the program.

    The function is ``void <name>(double <inputs>..., const <prefix>_params *p, <prefix>_terms *out)``
    with ``prefix`` the program name less ``_guidance`` (``acvf`` for ``acvf_guidance``).
    """
    printer = C99Printer()
    lines = straight_line(program)
    code = [{"name": line.name, "code": printer.doprint(line.expr)} for line in lines]
    used = set().union(*(line.expr.free_symbols for line in lines)) if lines else set()
    used_names = {s.name for s in used}
    prefix = program.name.removesuffix("_guidance") if program.name.endswith("_guidance") else program.name
    context = dict(
        title=title or f"{program.name}: generated guidance terms",
        version=__version__,
        header=program.header,
        params=program.params,
        param_names=program.param_names,
        used_params=[name for name in program.param_names if name in used_names],
        inputs=[s.name for s in program.inputs],
        unused_inputs=[s.name for s in program.inputs if s.name not in used_names],
        outputs=program.outputs,
        function=program.name,
        prefix=prefix,
        lines=code,
        header_file=header_file,
        guard=header_file.upper().replace(".", "_").replace("-", "_") + "_INCLUDED",
    )
    return render("guidance.c.j2", **context), render("guidance.h.j2", **context)
