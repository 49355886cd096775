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
    path_param: Annotated[
        list[str] | None, typer.Option("--path-param", help="A path-family parameter NAME=DEFAULT, e.g. A=10 (repeatable); a run-time parameter of the code.")
    ] = None,
    path_params: Annotated[str | None, typer.Option("--path-params", help="Path-family parameters NAME=DEFAULT,NAME=DEFAULT (e.g. A=10,w=0.05).")] = None,
    frame: Annotated[str, typer.Option("--frame", help="Frame of the flight-stack code: xy (x, y, course CCW from +x) or ned (north, east, course CW from north).")] = "xy",
    precision: Annotated[str, typer.Option("--precision", help="C precision: double or float (f-suffixed libm and literals).")] = "double",
    prefix: Annotated[str, typer.Option("--prefix", help="Prefix of every C symbol, the file names and the include guard.")] = "acvf",
    bank_limit: Annotated[float | None, typer.Option("--bank-limit", help="Bank limit (deg) on phi_c, with a flag output when active; default none.")] = None,
    as_json: JsonOption = False,
) -> None:
    """Derive every term of a law on a path with SymPy, print them, and write the generated code and its test folder."""
    from acvf_design.codegen.flight import FlightOptions
    from acvf_design.errors import ParameterError
    from acvf_design.fileio import atomic_write_text
    from acvf_design.laws.derive import derive as derive_law
    from acvf_design.laws.generate import generated_files
    from acvf_design.paths import parse_path

    start = time.perf_counter()
    options = FlightOptions(frame=frame.strip().lower(), precision=precision.strip().lower(), prefix=prefix, bank_limit_deg=bank_limit)
    family = _family(path_param, path_params)
    derivation = derive_law(parse_path(expr, direction=direction, path_params=family), law)
    files = generated_files(derivation, options)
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
        "path_parameters": {p.name: p.default for p in derivation.spec.family_params()},
        "frame": options.frame,
        "precision": options.precision,
        "prefix": options.prefix,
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
