"""``acvf derive``: every term of a law on a path, printed, and the generated code written.

The files are :func:`acvf_design.laws.generate.generate_code`'s, and ``--out DIR`` is written as it writes
a folder: as a whole, swapped in at the end. ``DIR`` may be new, empty, or an earlier ``acvf derive``
output; any other non-empty folder is refused before anything is derived.
"""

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
    path_param: Annotated[
        list[str] | None, typer.Option("--path-param", help="A path-family parameter NAME=DEFAULT, e.g. A=10 (repeatable); a run-time parameter of the code.")
    ] = None,
    path_params: Annotated[str | None, typer.Option("--path-params", help="Path-family parameters NAME=DEFAULT,NAME=DEFAULT (e.g. A=10,w=0.05).")] = None,
    frame: Annotated[str, typer.Option("--frame", help="Frame of the flight-stack code: xy (x, y, course CCW from +x) or ned (north, east, course CW from north).")] = "xy",
    precision: Annotated[str, typer.Option("--precision", help="C precision: double or float (f-suffixed libm and literals).")] = "double",
    prefix: Annotated[
        str | None, typer.Option("--prefix", help="Prefix of every C symbol, the file names and the include guard (default: acvf_* in guidance.c/.h).")
    ] = None,
    bank_limit: Annotated[float | None, typer.Option("--bank-limit", help="Bank limit (deg) on phi_c, with a flag output when active; default none.")] = None,
    as_json: JsonOption = False,
) -> None:
    """Derive every term of a law on a path with SymPy, print them, and write the generated code and its test folder."""
    from acvf_design.codegen.flight import FlightOptions
    from acvf_design.laws.derive import derive as derive_law
    from acvf_design.laws.generate import check_replaceable, generate_code
    from acvf_design.paths import parse_path
    from acvf_design.workload import check_output_folder

    start = time.perf_counter()
    check_output_folder(out, "--out")  # a file, /proc/..., a read-only parent: refused before any work
    options = FlightOptions(frame=frame.strip().lower(), precision=precision.strip().lower(), prefix=prefix, bank_limit_deg=bank_limit)
    family = _family(path_param, path_params)
    spec = parse_path(expr, direction=direction, path_params=family)
    if out is not None:
        check_replaceable(out)
    derivation = derive_law(spec, law)
    folder = generate_code(
        derivation, out, frame=options.frame, precision=options.precision, prefix=options.prefix, bank_limit=options.bank_limit_deg
    )
    written = [str(out / name) for name in folder] if out is not None else []
    elapsed = time.perf_counter() - start
    terms = derivation.as_text()
    payload = {
        "path": derivation.spec.text,
        "path_description": derivation.spec.describe(),
        "law": derivation.law.name,
        "parameters": {p.name: p.default for p in derivation.law.params},
        "path_parameters": {p.name: p.default for p in derivation.spec.family_params()},
        "frame": options.frame,
        "precision": options.precision,
        "prefix": options.symbol_prefix,
        "terms": terms,
        "files": written,
        "derive_time_s": round(elapsed, 4),
        "inputs": [s.name for s in derivation.program.inputs],
        "outputs": list(derivation.program.outputs),
        "curve": derivation.spec.report(),
        "peak_turn_rate": folder.peak_turn_rate,
        "warnings": list(folder.warnings),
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
    lines += [f"warning: {warning}" for warning in folder.warnings]
    emit(payload, as_json, "\n".join(lines))


def _family(items: list[str] | None, joined: str | None) -> dict[str, float]:
    """``--path-param A=10 --path-param w=0.05`` and ``--path-params A=10,w=0.05`` as ``{name: default}``."""
    from acvf_design.errors import ParameterError

    pairs = list(items or []) + ([part for part in joined.split(",") if part.strip()] if joined else [])
    out: dict[str, float] = {}
    for pair in pairs:
        name, sep, value = pair.partition("=")
        if not sep:
            raise ParameterError(f"--path-param takes NAME=DEFAULT, got {pair!r}")
        name = name.strip()
        if name in out:
            raise ParameterError(f"path parameter {name} is given twice")
        try:
            out[name] = float(value)
        except ValueError:
            raise ParameterError(f"path parameter {name} needs a number, got {value.strip()!r}") from None
    return out


def register(app: typer.Typer) -> None:
    """Add ``derive`` to ``app``."""
    app.command()(derive)
