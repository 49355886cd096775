"""The ``acvf`` command line (typer). Every command takes ``--json``; bad input is one line and exit 2.

Commands delegate to the package; this module only parses options, prints and writes files.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path
from typing import Annotated, Any

import typer

from . import __version__
from .errors import AcvfError

app = typer.Typer(
    name="acvf",
    help=(
        "Design and check arccosine vector-field path-following guidance for UAVs.\n\n"
        "Paths are typed as expressions in x, e.g. \"0.008*x**2\" (y = f(x), flown toward +x). "
        "Angles on the command line are in degrees; wind SPEED,DIR is the direction the air moves toward."
    ),
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)

JsonOption = Annotated[bool, typer.Option("--json", help="Print one JSON object on stdout instead of text.")]


def emit(payload: dict[str, Any], as_json: bool, text: str) -> None:
    """Print ``payload`` as one JSON object, or ``text`` for people."""
    if as_json:
        typer.echo(json.dumps(payload, indent=2, sort_keys=False, allow_nan=False))
    else:
        typer.echo(text)


@app.callback()
def _root(
    version: Annotated[bool, typer.Option("--version", help="Print the version and exit.", is_eager=True)] = False,
) -> None:
    if version:
        typer.echo(f"acvf_design {__version__}")
        raise typer.Exit()


@app.command()
def derive(
    expr: Annotated[str, typer.Argument(help='Path y = f(x), e.g. "0.008*x**2".')],
    out: Annotated[Path | None, typer.Option("--out", help="Folder to write guidance.py, guidance.c, guidance.h, derivation.md.")] = None,
    law: Annotated[str, typer.Option("--law", help="Guidance law (see `acvf laws`).")] = "proposed",
    as_json: JsonOption = False,
) -> None:
    """Derive every term of a law on a path with SymPy, print them, and write the generated code."""
    from .derive import derive as derive_law
    from .generate import generated_files

    start = time.perf_counter()
    derivation = derive_law(expr, law)
    files = generated_files(derivation)
    written: list[str] = []
    if out is not None:
        from .fileio import atomic_write_text

        for name, text in files.items():
            written.append(str(atomic_write_text(out / name, text)))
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
    }
    width = max(len(key) for key in terms)
    text_lines = [f"path: {derivation.spec.describe()}", f"law:  {derivation.law.name} -- {derivation.law.title}", ""]
    for term in derivation.terms:
        eq = f"  ({term.equation})" if term.equation else ""
        text_lines.append(f"  {term.key:<{width}} = {term.expr}{eq}")
    if written:
        text_lines += ["", "wrote " + ", ".join(written)]
    emit(payload, as_json, "\n".join(text_lines))


@app.command()
def laws(as_json: JsonOption = False) -> None:
    """List the guidance laws with their parameters, defaults and sources."""
    from .laws import get_law, law_names

    rows = []
    for name in law_names():
        law = get_law(name)
        rows.append(
            {
                "name": law.name,
                "title": law.title,
                "citation": law.citation,
                "reconstruction": law.reconstruction,
                "parameters": [{"name": p.name, "default": p.default, "description": p.description, "source": p.source} for p in law.params],
            }
        )
    text = []
    for row in rows:
        flag = "  [reconstruction]" if row["reconstruction"] else ""
        text.append(f"{row['name']}: {row['title']}{flag}")
        for p in row["parameters"]:
            text.append(f"    {p['name']} = {p['default']:g}  {p['description']} ({p['source']})")
    emit({"laws": rows}, as_json, "\n".join(text))


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``acvf`` script: runs the app, turns user errors into one line and exit 2."""
    command = typer.main.get_command(app)
    args = sys.argv[1:] if argv is None else argv
    try:
        result = command.main(args=args, prog_name="acvf", standalone_mode=False)
    except AcvfError as exc:
        typer.echo(f"acvf: error: {' '.join(str(exc).split())}", err=True)
        return 2
    except typer.Exit as exc:
        return int(exc.exit_code or 0)
    except (typer.Abort, KeyboardInterrupt):
        typer.echo("acvf: interrupted", err=True)
        return 130
    except Exception as exc:
        if hasattr(exc, "format_message") and hasattr(exc, "exit_code"):  # click's usage errors
            typer.echo(f"acvf: error: {' '.join(exc.format_message().split())}", err=True)
            return 2
        if os.environ.get("ACVF_DEBUG"):
            raise
        typer.echo(f"acvf: internal error: {type(exc).__name__}: {' '.join(str(exc).split())} (set ACVF_DEBUG=1 for a traceback)", err=True)
        return 1
    return int(result or 0) if isinstance(result, int) else 0


if __name__ == "__main__":
    sys.exit(main())
