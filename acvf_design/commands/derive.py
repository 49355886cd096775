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

from acvf_design.commands.options import PROPOSED, Choice, DirectionOption, JsonOption, LawOption, emit, value_of


class Frame(Choice):
    """The frame of the flight-stack code: x, y and course CCW from +x, or north, east and course CW from north."""

    xy = "xy"
    ned = "ned"


class Precision(Choice):
    """The C code's floating-point type (``float``: f-suffixed libm and literals)."""

    double = "double"
    float = "float"


def derive(
    expr: Annotated[
        str,
        typer.Option(
            "--path", help='Path y = f(x), e.g. "0.008*x**2"; or "implicit: PHI(x, y)" or "parametric: X(t), Y(t); t in [A, B]".'
        ),
    ],
    out: Annotated[Path | None, typer.Option("--out", help="Folder to write guidance.py, guidance.c, guidance.h, derivation.md.")] = None,
    law: LawOption = PROPOSED,
    direction: DirectionOption = None,
    path_param: Annotated[
        list[str] | None,
        typer.Option(
            "--path-param",
            metavar="NAME=DEFAULT",
            help="A path-family parameter, e.g. --path-param A=10 --path-param w=0.05 (repeatable); a run-time parameter of the code.",
        ),
    ] = None,
    frame: Annotated[
        Frame,
        typer.Option("--frame", case_sensitive=False, help="Frame of the flight-stack code: x, y, course CCW from +x; or north, east, course CW from north."),
    ] = Frame.xy,
    precision: Annotated[
        Precision, typer.Option("--precision", case_sensitive=False, help="C precision (float: f-suffixed libm and literals).")
    ] = Precision.double,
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
    law, direction, frame, precision = value_of(law), value_of(direction), value_of(frame), value_of(precision)
    check_output_folder(out, "--out")  # a file, /proc/..., a read-only parent: refused before any work
    options = FlightOptions(frame=frame.strip().lower(), precision=precision.strip().lower(), prefix=prefix, bank_limit_deg=bank_limit)
    family = _family(path_param)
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


def _family(items: list[str] | None) -> dict[str, float]:
    """``--path-param A=10 --path-param w=0.05`` as ``{name: default}``."""
    from acvf_design.errors import ParameterError

    out: dict[str, float] = {}
    for pair in items or []:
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
    """Add ``acvf derive`` to ``app``.

    Parameters
    ----------
    app
        The typer app; :data:`acvf_design.commands.cli.COMMANDS` lists the modules whose commands it has.

    Examples
    --------
    >>> app = typer.Typer()
    >>> register(app)
    >>> [command.callback.__name__ for command in app.registered_commands]
    ['derive']
    """
    app.command()(derive)


__all__ = ["register"]
