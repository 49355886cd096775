"""``acvf derive``: every term of a law on a path, printed, and the generated code written."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from acvf_design.commands.common import DirectionOption, JsonOption, emit

ORDER = 10


def derive(
    expr: Annotated[
        str, typer.Argument(help='Path y = f(x), e.g. "0.008*x**2"; or "implicit: PHI(x, y)" or "parametric: X(t), Y(t); t in [A, B]".')
    ],
    out: Annotated[Path | None, typer.Option("--out", help="Folder to write guidance.py, guidance.c, guidance.h, derivation.md.")] = None,
    law: Annotated[str, typer.Option("--law", help="Guidance law (see `acvf laws`).")] = "proposed",
    direction: DirectionOption = None,
    as_json: JsonOption = False,
) -> None:
    """Derive every term of a law on a path with SymPy, print them, and write the generated code."""
    from acvf_design.errors import ParameterError
    from acvf_design.fileio import atomic_write_text
    from acvf_design.laws.derive import derive as derive_law
    from acvf_design.laws.generate import generated_files
    from acvf_design.paths import parse_path

    start = time.perf_counter()
    derivation = derive_law(parse_path(expr, direction=direction), law)
    files = generated_files(derivation)
    if out is not None and out.exists() and not out.is_dir():
        raise ParameterError(f"--out {out} exists and is not a folder")
    try:
        written = [str(atomic_write_text(out / name, text)) for name, text in files.items()] if out is not None else []
    except OSError as exc:
        raise ParameterError(f"cannot write to --out {out}: {exc.strerror or exc}") from None
    elapsed = time.perf_counter() - start
    terms = derivation.as_text()
    payload = {
        "path": derivation.spec.text,
        "path_description": derivation.spec.describe(),
        "law": derivation.law.name,
        "parameters": {p.name: p.default for p in derivation.law.params},
        "terms": terms,
        "files": written,
        "derive_time_s": round(elapsed, 4),
        "inputs": [s.name for s in derivation.program.inputs],
        "outputs": list(derivation.program.outputs),
        "curve": derivation.spec.report(),
    }
    width = max(len(key) for key in terms)
    lines = [
        f"path: {derivation.spec.describe()}",
        *derivation.spec.report_lines(),
        f"law:  {derivation.law.name} -- {derivation.law.title}",
        "",
    ]
    for term in derivation.terms:
        eq = f"  ({term.equation})" if term.equation else ""
        lines.append(f"  {term.key:<{width}} = {term.expr}{eq}")
    if written:
        lines += ["", "wrote " + ", ".join(written)]
    emit(payload, as_json, "\n".join(lines))


def register(app: typer.Typer) -> None:
    """Add ``derive`` to ``app``."""
    app.command()(derive)
